"""The misuse a new user finds (issue 40), through the real console script and the public API.

Each test reproduces one held-out check of the issue: the exact misuse, and
now a one-line refusal (exit 2 for bad input, 1 for a failed run, no
traceback) with nothing written before it, or the right result.
"""

import contextlib
import http.server
import pathlib
import subprocess
import sys
import threading
import time
import tracemalloc

import mujoco
import numpy as np
import pandas as pd
import pytest

import hillmt_mj
from hillmt_mj import cli
from hillmt_mj.sweeps import batch, sweep, timestep
from tests.helpers import CONDITIONS, HILLMT, crank_host, hillmt


def _one_line_error(out, *needles, status=2):
    assert out.returncode == status, (out.returncode, out.stderr)
    assert "Traceback" not in out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, out.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


def _grid(tmp_path, text, name="grid.toml"):
    path = tmp_path / name
    path.write_text("[grid]\n" + text)
    return str(path)


@pytest.mark.slow
def test_a_grid_no_automatic_step_fits_is_refused_before_the_folder_is_touched(tmp_path):
    # Item 1: a 1e6-1e7 N/m tendon is too stiff for every step of the ladder.
    grid = _grid(
        tmp_path, "mass_kg = [0.003]\nbeta_kg_per_m = [0.025]\nema = [0.1]\nstiffness_N_per_m = [1e6, 1e7]\n"
    )
    out = tmp_path / "o"
    _one_line_error(
        hillmt("sweep", "--grid", grid, "--out", str(out), "--jobs", "1", "--no-progress"),
        "--dt",
        "no step",
        "give a timestep",
    )
    assert not out.exists()
    # A folder already there is left as it was.
    out.mkdir()
    _one_line_error(
        hillmt("sweep", "--grid", grid, "--out", str(out), "--jobs", "1", "--no-progress"), "--dt"
    )
    assert list(out.iterdir()) == []


@contextlib.contextmanager
def _http_server():
    """A plain HTTP server on a free loopback port, for the block: its address as tcp://HOST:PORT."""
    server = http.server.HTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


def test_a_scheduler_address_where_an_http_server_listens_is_one_line_in_bounded_time(tmp_path):
    # Item 2: Dask's own connect timeout never ends a handshake the peer does not answer.
    grid = _grid(tmp_path, "mass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    out = tmp_path / "o"
    with _http_server() as address:
        start = time.monotonic()
        done = hillmt("sweep", "--grid", grid, "--out", str(out), "--scheduler", address, "--no-progress")
        elapsed_s = time.monotonic() - start
    _one_line_error(done, "--scheduler", "no Dask scheduler answers", address)
    # CONNECT_TIMEOUT_S (5 s) and GRACE_S (1 s), and the process's start; it hung 100 s and more.
    assert elapsed_s < 30.0, elapsed_s
    assert not out.exists()


# --- item 3: a grid is counted before it is expanded ------------------------------------------

#: 1000 values on each of mass, beta and EMA: a billion runs (the issue's 1000^3 logspace grid).
BILLION = (
    "mass_kg = {logspace = [3e-4, 0.3, 1000]}\n"
    "beta_kg_per_m = {logspace = [2.5e-4, 2.5, 1000]}\n"
    "ema = {logspace = [0.01, 1.0, 1000]}\n"
)


def _peak_rss_kb(*args) -> tuple[subprocess.CompletedProcess, int]:
    """Run `hillmt ARGS` from a fresh interpreter: the process and its peak resident memory (kB)."""
    probe = (
        "import resource, subprocess, sys\n"
        "done = subprocess.run(sys.argv[1:], capture_output=True, text=True, timeout=300)\n"
        "sys.stdout.write(done.stdout + '\\n' + str(done.returncode) + '\\n'"
        " + str(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss))\n"
        "sys.stderr.write(done.stderr)\n"
    )
    run = subprocess.run([sys.executable, "-c", probe, HILLMT, *args], capture_output=True, text=True)
    *_, status, peak = run.stdout.splitlines()
    return subprocess.CompletedProcess(args, int(status), "", run.stderr), int(peak)


@pytest.mark.slow
def test_a_billion_run_grid_is_refused_with_its_count_at_flat_memory(tmp_path):
    # Item 3: the grid grew RSS 180 MB/s in silence (3.9 GB after 15 s), with no output and no folder.
    grid = _grid(tmp_path, BILLION)
    out = tmp_path / "o"
    done, peak_kb = _peak_rss_kb("sweep", "--grid", grid, "--out", str(out), "--jobs", "2", "--no-progress")
    _one_line_error(
        done,
        "--grid: 1,000,000,000 runs (1000 x 1000 x 1000) is more than 100,000",
        "a first batch of 128 runs",
        "of CPU time",
        "at --jobs 2",
        "of tables on disk",
        "give --yes to run it",
    )
    assert not out.exists()
    # The interpreter, MuJoCo, pandas and one 128-copy model: about 0.4 GB; a held grid is 100s of GB.
    assert peak_kb < 1_000_000, peak_kb
    # check --grid counts it the same way.
    _one_line_error(hillmt("check", "--grid", grid), "1,000,000,000 runs", "--yes")


def test_a_grid_is_made_one_job_at_a_time_in_the_order_of_the_list(tmp_path):
    values = {"mass_kg": [3e-4, 3e-3, 0.03], "beta_kg_per_m": [2.5e-4, 0.025], "ema": [0.025, 0.1]}
    for extra in ({}, {"sensitivity": True}, {"stiffnesses": (40.0, 400.0)}):
        listed = sweep.grid_jobs(values, **extra)
        made = sweep.GridJobs(values, **extra)
        assert len(made) == len(listed) == sweep.grid_size(values, **extra)
        assert list(made) == listed
        assert [made[i] for i in range(-len(listed), len(listed))] == listed + listed
        assert made[2:9:3] == listed[2:9:3]
        with pytest.raises(IndexError):
            made[len(listed)]
    # A billion runs are counted, and any one of them made, without expanding the others.
    # The paper's largest mass, beta and EMA at the last index, so that every point is plausible.
    scales = {"mass_kg": 0.03, "beta_kg_per_m": 2.5, "ema": 1.0}
    billion = sweep.GridJobs(
        {name: [top * (k + 1) / 1000 for k in range(1000)] for name, top in scales.items()}
    )
    assert len(billion) == 10**9
    last = billion[10**9 - 1]
    assert (last.run, last.params.mass_kg, last.params.beta_kg_per_m, last.params.ema) == (
        10**9 - 1,
        0.03,
        2.5,
        1.0,
    )
    job = billion[123_456_789]  # mass index 123, beta 456, EMA 789: the last the fastest
    assert (job.params.mass_kg, job.params.beta_kg_per_m, job.params.ema) == (
        0.03 * 124 / 1000,
        2.5 * 457 / 1000,
        0.79,
    )


def test_a_sweeps_passes_over_a_grid_hold_no_more_than_a_batch():
    # What a sweep does with its jobs before and while it runs them: their columns, the corners the
    # timestep is chosen on, and the batches. A list of the grid's jobs is held whole; a GridJobs is not.
    values = {"mass_kg": list(np.geomspace(3e-4, 0.03, 10)), "beta_kg_per_m": list(np.geomspace(1e-3, 1, 10))}
    values["ema"] = list(np.linspace(0.02, 0.2, 50))  # 5,000 runs

    def peak_bytes(make):
        tracemalloc.start()
        try:
            jobs = make()
            sweep.columns(jobs)
            timestep.corners(sweep.conditions_of(jobs))
            for _ in batch.batches(jobs, 128):
                pass
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    held = peak_bytes(lambda: sweep.grid_jobs(values))
    streamed = peak_bytes(lambda: sweep.GridJobs(values))
    assert held > 5e6, held  # the whole grid: about 1 kB a job
    assert streamed < 1e6, streamed  # a batch of 128 jobs and the axes


def test_a_large_grid_runs_with_yes(tmp_path, monkeypatch, capsys):
    # The refusal, and --yes past it, at a threshold lowered to a grid this test can run.
    monkeypatch.setattr(sweep, "LARGE_GRID_RUNS", 1)
    grid = _grid(tmp_path, "mass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1, 0.05]\n")
    out = tmp_path / "o"
    argv = ["sweep", "--grid", grid, "--out", str(out), "--dt", "5e-4", "--no-progress"]
    assert cli.main(argv) == 2
    assert "2 runs (1 x 1 x 2) is more than 1;" in capsys.readouterr().err
    assert not out.exists()
    assert cli.main([*argv, "--yes"]) == 0
    assert "2 runs, 0 failed" in capsys.readouterr().out
    assert len(pd.read_csv(out / "sweep_mujoco.csv")) == 2


# --- item 4: a Controller outside its block, and installed() given no controller --------------


def _cranks():
    """One crank per helper condition, each with its unit and the drag at its rim; model and data."""
    m = crank_host(CONDITIONS).compile()
    d = mujoco.MjData(m)
    d.qvel[:] = 3.0  # rad/s: the rims move, so their drag is not zero
    mujoco.mj_forward(m, d)
    return m, d


def test_a_controller_called_outside_its_block_is_refused_and_leaves_no_drag():
    # Item 4: it returned None and left 0.06-0.25 N of drag in xfrc_applied for later plain mj_step calls.
    m, d = _cranks()
    for compiled in (True, False):
        controller = hillmt_mj.Controller(m, compiled=compiled)
        with pytest.raises(
            hillmt_mj.InstallationError, match=r"only inside its block.*installed\(controller, d\)"
        ):
            controller(m, d)
        assert not d.xfrc_applied.any()
        # Inside the block the same call writes the drag, and the block takes it back out.
        with hillmt_mj.installed(controller, d):
            controller(m, d)
            assert np.abs(d.xfrc_applied).max() > 0.0
        assert not d.xfrc_applied.any()


@pytest.mark.parametrize(
    ("callback", "data", "needle"),
    [
        (None, "d", "installed needs a hillmt_mj.Controller (or a control callable f(m, d)), got None"),
        ("x", None, "got str 'x'"),
        ("controller", "m", "each of data must be a mujoco.MjData the block steps, got MjModel"),
    ],
)
def test_installed_without_a_controller_is_refused_before_anything_is_installed(callback, data, needle):
    # Item 4: installed(None, d) was accepted in silence; installed("x") gave MuJoCo's TypeError.
    m, d = _cranks()
    callback = hillmt_mj.Controller(m) if callback == "controller" else callback
    data = {"d": (d,), "m": (m,), None: ()}[data]
    with pytest.raises(ValueError) as refused, hillmt_mj.installed(callback, *data):
        pass
    assert needle in str(refused.value)
    assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_act_dyn() is None
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):  # the next block installs as ever
        pass


# --- item 5: the mistake named, not an AttributeError or a KeyError ---------------------------


def _elbow():
    spec = mujoco.MjSpec()
    arm = spec.worldbody.add_body(name="arm")
    arm.add_joint(name="elbow", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    arm.add_geom(size=[0.01, 0, 0], mass=0.01, pos=[0.05, 0.0, 0.0])
    return spec


#: A native muscle on a spatial tendon, for make_compliant.
_NATIVE = """
<mujoco>
  <worldbody>
    <site name="origin"/>
    <body pos="0 0 -0.5">
      <joint name="hinge" type="hinge" axis="0 1 0" range="-1 1"/>
      <geom size="0.05" mass="1"/>
      <site name="insertion" pos="0.1 0 0"/>
    </body>
  </worldbody>
  <tendon><spatial name="path"><site site="origin"/><site site="insertion"/></spatial></tendon>
  <actuator><muscle name="flexor" tendon="path" scale="200"/></actuator>
</mujoco>
"""


@pytest.mark.parametrize(
    ("misuse", "message"),
    [
        (  # was AttributeError: 'dict' object has no attribute 'law'
            lambda: hillmt_mj.attach(
                _elbow(), prefix="m/", params={"f_max_N": 3}, joint="elbow", moment_arm_m=0.01
            ),
            "params must be a hillmt_mj.Params or a hillmt_mj.Muscle, got dict: Params(**{'f_max_N': 3})"
            " or Muscle(**{'f_max_N': 3})",
        ),
        (  # the paper unit: was AttributeError: 'dict' object has no attribute 'muscle'
            lambda: hillmt_mj.attach(mujoco.MjSpec(), prefix="m/", params={"f_max_N": 3}),
            "params must be a hillmt_mj.Params or a hillmt_mj.Muscle, got dict: Params(**{'f_max_N': 3})"
            " or Muscle(**{'f_max_N': 3})",
        ),
        (  # was AttributeError: 'NoneType' object has no attribute 'nnumeric'
            lambda: hillmt_mj.Controller(None),
            "expected a compiled mujoco.MjModel, got None",
        ),
        (  # was AttributeError: 'MjSpec' object has no attribute 'nnumeric'
            lambda: hillmt_mj.Controller(mujoco.MjSpec()),
            "expected a compiled mujoco.MjModel, got MjSpec: compile it first (spec.compile())",
        ),
        (  # was KeyError, from MjModel.actuator
            lambda: hillmt_mj.make_compliant(mujoco.MjSpec.from_string(_NATIVE).compile(), muscles="flexor"),
            "spec must be the host's mujoco.MjSpec (make_compliant edits it before it is compiled), got"
            " MjModel: pass the MjSpec it was compiled from, and the MjModel as model=",
        ),
        (  # was "must give one moment arm (m) per joint of ('elbow',)": one was given
            lambda: hillmt_mj.attach(_elbow(), prefix="m/", joint="elbow", moment_arm_m=float("nan")),
            "moment_arm_m must be finite, nonzero numbers (m), got nan",
        ),
        (
            lambda: hillmt_mj.attach(_elbow().compile(), prefix="m/", joint="elbow", moment_arm_m=0.01),
            "spec must be a mujoco.MjSpec (the host before it is compiled), got MjModel",
        ),
    ],
)
def test_a_wrong_argument_is_named_in_one_line(misuse, message):
    with pytest.raises(ValueError) as refused:
        misuse()
    assert str(refused.value) == message
    assert "\n" not in str(refused.value)


# --- item 6: --overwrite removes only what hillmt wrote ---------------------------------------

ONE_RUN = "mass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n"  # the fig2 run: traced
#: The user's files in a sweep folder's traces/ and parts/ (the issue's two), and in a part folder.
USERS = {
    "traces/my_run.csv": "t,x\n0,1\n",
    "parts/README.txt": "mine\n",
    "parts/mujoco/notes.txt": "mine too\n",
}


def _sweep(grid, out, *extra):
    return hillmt("sweep", "--grid", grid, "--dt", "5e-4", "--out", str(out), "--no-progress", *extra)


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def test_overwrite_and_a_rerun_remove_only_what_hillmt_wrote(tmp_path):
    # Item 6: --overwrite deleted a user's traces/my_run.csv and parts/README.txt.
    out = tmp_path / "o"
    first = _grid(tmp_path, "mass_kg = [0.03]\nbeta_kg_per_m = [2.5]\nema = [0.025, 0.1]\n", "two.toml")
    done = _sweep(first, out)
    assert done.returncode == 0, done.stderr
    written = set(_tree(out))
    for name, text in USERS.items():
        (out / name).write_text(text)
    # The same grid again: its parts start afresh, the user's file among them stays.
    done = _sweep(first, out)
    assert done.returncode == 0, done.stderr
    assert set(_tree(out)) == written | set(USERS)
    # Another grid, over the first: everything the first wrote is replaced, the user's files stay.
    done = _sweep(_grid(tmp_path, ONE_RUN, "one.toml"), out, "--overwrite")
    assert done.returncode == 0, done.stderr
    assert _tree(out) == sorted(
        [
            *USERS,
            "hillmt-folder.json",
            "metadata.json",
            "sweep_mujoco.csv",
            "sweep_mujoco.parquet",
            "traces/mujoco_fig2.csv",
            "parts/mujoco/fingerprint.json",
            "parts/mujoco/manifest.json",
            "parts/mujoco/runs_00000000_00000000.csv",
        ]
    )
    assert all((out / name).read_text() == text for name, text in USERS.items())
    # The user's files alone are not hillmt results: a folder holding only them needs no flag.
    alone = tmp_path / "alone"
    for name, text in USERS.items():
        (alone / name).parent.mkdir(parents=True, exist_ok=True)
        (alone / name).write_text(text)
    assert _sweep(_grid(tmp_path, ONE_RUN, "one.toml"), alone).returncode == 0


def test_the_files_a_folder_owns_are_the_names_its_writers_give():
    from hillmt_mj.analysis.traced import FIGURE_RUNS
    from hillmt_mj.cli import folders
    from hillmt_mj.studies.crosscheck import report
    from hillmt_mj.studies.crosscheck.unit import TRAJECTORIES
    from hillmt_mj.sweeps import parts

    assert set(folders.TRACE_FILES) == {
        f"traces/{e}_{k}.csv" for e in ("mujoco", "reference") for k in FIGURE_RUNS
    }
    assert set(folders.PART_FILES) == {
        f"parts/{e}/{n}" for e in ("mujoco", "reference") for n in parts.OWN_FILES
    }
    loads = pd.DataFrame(
        {"peak_mt_power_error": [0.1, 0.2, 0.3], "class_opensim": ["amplifying", "between", "attenuating"]}
    )
    picked = {f"traces/{name}.csv" for name in report.figured_loads(loads)}
    assert set(folders.CROSSCHECK_TRACES) == {f"traces/{t.name}.csv" for t in TRAJECTORIES} | picked
    # A part's name matches its glob, and a user's file beside it does not.
    job = sweep.Job(0, "grid", 0, hillmt_mj.Params())
    assert pathlib.PurePath(parts.name([job])).match(parts.PART_GLOB)
    assert not pathlib.PurePath("runs_notes.csv").match(parts.PART_GLOB)


# --- item 8: output that says what is so --------------------------------------------------------

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_swim_help_names_the_periods_its_refusal_allows(capsys):
    # It said 0.23-0.76 in --help and refused 0.25 with "0.3-0.76 s".
    from hillmt_mj.studies.frog import period_study

    served = period_study.served_text()
    shown = hillmt("swim", "--help")
    assert shown.returncode == 0
    assert f"within {served}: the periods the frog swims at" in " ".join(shown.stdout.split())
    assert cli.main(["swim", "--period", "0.25"]) == 2
    assert f"--period 0.25: the frog swims only at {served}" in capsys.readouterr().err


def test_a_plot_path_without_an_extension_is_written_as_given(tmp_path):
    # `--plot noext` wrote noext.png.
    import matplotlib.figure

    from hillmt_mj.analysis import plotting

    fig = matplotlib.figure.Figure()
    fig.add_subplot().plot([0, 1], [0, 1])
    assert plotting.save(fig, tmp_path / "noext") == [str(tmp_path / "noext")]
    assert [p.name for p in tmp_path.iterdir()] == ["noext"]
    assert (tmp_path / "noext").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_phasemap_resolution_has_one_minimum():
    # --resolution 0 said ">= 1", --resolution 1 said ">= 2".
    from hillmt_mj.studies import phasemap

    for value in ("0", "1", "-3"):
        done = hillmt("phasemap", "--resolution", value, "--out", "never-made")
        _one_line_error(done, f"--resolution must be >= {phasemap.MIN_RESOLUTION}, got '{value}'")
    assert not pathlib.Path("never-made").exists()


def test_the_swim_plot_title_counts_its_strokes():
    # It said "1 strokes".
    import argparse

    from hillmt_mj.cli import swim

    one = argparse.Namespace(body="free", strokes=1, period=0.5, ema=0.07)
    assert swim.plot_title(one) == "Xenopus, body free: 1 stroke of 0.5 s, plantaris EMA 0.07"
    three = argparse.Namespace(body="fixed", strokes=3, period=0.4, ema=0.05)
    assert swim.plot_title(three) == "Xenopus, body fixed: 3 strokes of 0.4 s, plantaris EMA 0.05"


@pytest.mark.slow
def test_the_swims_stiff_modes_are_printed_without_json_too():
    # The stiff-mode report was in --json alone.
    import json

    text = hillmt("swim", "--strokes", "1")
    assert text.returncode == 0, text.stderr
    modes = json.loads(hillmt("swim", "--strokes", "1", "--json").stdout)["stiff_modes"]
    (line,) = [s for s in text.stdout.splitlines() if s.startswith("stiff_modes worst_rate_times_step")]
    assert f" {modes['worst_rate_times_step']:.6g} ({modes['worst_unit']}; RK4's limit 2.785: " in line
    past = modes["worst_rate_times_step"] > modes["rk4_limit"]
    assert ("past it at" in line) == past and ("within it" in line) == (not past)


def test_the_docs_list_every_folder_owning_command_and_what_it_owns():
    # The README's list lacked crosscheck and myo; reliability.md's swim-study row joints.csv and path.csv.
    from hillmt_mj.cli import folders

    readme = " ".join((ROOT / "README.md").read_text().split())
    listed = readme.split("Every command that writes a folder (", 1)[1].split(")", 1)[0]
    assert {name.strip("` ").removesuffix(" --out") for name in listed.split(",")} == set(folders.OWNS)
    rows = {
        line.split("|")[1].strip().strip("`"): line
        for line in (ROOT / "docs" / "reliability.md").read_text().splitlines()
        if line.startswith("| `") and line.count("|") == 3
    }
    assert set(folders.OWNS) <= set(rows)
    for name in folders.OWNS["swim-study"].patterns:
        assert f"`{name}`" in rows["swim-study"], name


def test_the_readme_does_not_claim_every_frog_joint_stays_in_its_range():
    # The knee runs 0.041 rad past its range; tests/test_frog.py bounds it at 0.05 rad, 5% of the swim.
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert "every joint turns inside its range." not in readme
    assert "every joint turns inside its range or at most 0.05 rad past it" in readme


# --- item 9: swim-study --resume ----------------------------------------------------------------


def _fake_study(monkeypatch, calls):
    """The study with each step's physics replaced by a row of its name (the tables and the record real)."""
    from hillmt_mj.studies.frog import frog_study, period_study

    def swim(out, ema, body, outputs):
        calls.append(("swim", ema, body))
        written = []
        if np.isclose(ema, frog_study.TRACE_EMA):
            (out / f"traces_{body}.csv").write_text(f"t,{body}\n0,{ema!r}\n")
            written.append(f"traces_{body}.csv")
            if body == "free":
                (out / "budget_free.csv").write_text("t,J\n0,1\n")
                written.append("budget_free.csv")
        row = {"ema": ema, "body": body, "x": 0.1 + ema}
        return {"row": row, "strokes": [{"ema": ema, "stroke": 1}]}, tuple(written)

    def joints(ema, body, **options):  # the joints' swim, and the feet's acceleration reaction's
        reaction = options.get("acceleration_reaction", False)
        calls.append(("reaction",) if reaction else ("joints",))
        return ({"ema": ema, "strokes": options.get("strokes", 3), "reaction": reaction},)

    def period(period_s):
        calls.append(("period", period_s))
        if period_s == 0.6 and ("stop",) in calls:
            raise KeyboardInterrupt  # the study stopped midway
        return {"period_s": period_s, "first_backward_stroke": None, "swims": True, "np": np.float64(1 / 3)}

    monkeypatch.setattr(frog_study, "_swim", swim)
    monkeypatch.setattr(frog_study, "simulate_row", joints)
    monkeypatch.setattr(period_study, "simulate_row", period)
    monkeypatch.setattr(frog_study, "draw", lambda out: [])
    monkeypatch.setattr(frog_study, "report", lambda out: None)
    return lambda out, **kw: frog_study.run(out, emas=(0.05, 0.07), periods=(0.5, 0.6), **kw)


def test_a_stopped_swim_study_resumes_from_its_finished_steps(tmp_path, monkeypatch):
    # Item 9: the study runs past 5 min, and a stopped one started over.
    from hillmt_mj.studies.frog import steps

    calls = []
    run = _fake_study(monkeypatch, calls)
    whole = tmp_path / "whole"
    run(whole)
    tables = {p.name: p.read_bytes() for p in whole.iterdir()}
    assert steps.STEPS_FILE not in tables  # a finished study leaves no record
    assert len(calls) == 4 + 1 + 1 + 2

    calls[:] = [("stop",)]
    out = tmp_path / "o"
    with pytest.raises(KeyboardInterrupt):
        run(out)
    assert (out / steps.STEPS_FILE).is_file()
    calls[:] = []
    warned = []
    run(out, resume=True, warn=warned.append)
    assert calls == [("period", 0.6)]  # the four swims, the joints, the reaction, the 0.5 s period kept
    assert warned == ["--resume: 7 of 8 steps kept from before"]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == tables

    # A table a kept step wrote that has changed since: that step runs again; a plain run runs all.
    calls[:] = [("stop",)]
    with pytest.raises(KeyboardInterrupt):
        run(out)
    (out / "traces_free.csv").write_text("edited\n")
    calls[:] = []
    run(out, resume=True, warn=warned.append)
    assert calls == [("swim", 0.07, "free"), ("period", 0.6)]
    assert {p.name: p.read_bytes() for p in out.iterdir()} == tables


def test_a_swim_study_record_of_other_code_is_not_resumed(tmp_path, monkeypatch):
    from hillmt_mj.studies.frog import steps

    calls = [("stop",)]
    run = _fake_study(monkeypatch, calls)
    out = tmp_path / "o"
    with pytest.raises(KeyboardInterrupt):
        run(out)
    monkeypatch.setattr(steps, "fingerprint", lambda: {"package_sources_sha256": "edited"})
    calls[:], warned = [], []
    run(out, resume=True, warn=warned.append)
    assert len(calls) == 8
    assert warned == [f"--resume: {out / steps.STEPS_FILE} was written by other code; every step runs"]


@pytest.mark.slow
def test_a_kept_swim_row_is_the_row_itself():
    # What a resumed study puts in its tables is what the swim gave, to the bit (JSON's float repr).
    import json

    from hillmt_mj.studies.frog import frog_study, steps

    row = frog_study.simulate_row(frog_study.TRACE_EMA, "free", strokes=1)[0]
    kept = json.loads(json.dumps(steps._plain(row)))
    assert pd.DataFrame([kept]).to_csv(index=False) == pd.DataFrame([row]).to_csv(index=False)
    assert kept.keys() == row.keys() and all(type(kept[k]) is type(row[k]) or kept[k] == row[k] for k in row)


def test_swim_study_takes_resume_or_overwrite_not_both(tmp_path):
    _one_line_error(
        hillmt("swim-study", "--out", str(tmp_path / "o"), "--resume", "--overwrite"),
        "--overwrite: not allowed with argument --resume",
    )
    assert not (tmp_path / "o").exists()
