"""Bad input, failed runs, interruption and resumption, through the real console script."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time

import mujoco
import numpy as np
import pandas as pd
import pytest

from hillmt_mj.model import files
from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep
from tests.helpers import HILLMT, hillmt, stop_with_recorded_parts

#: Console-script integration runs of whole sweeps: the slow tier (CI runs it).
pytestmark = pytest.mark.slow

LOAD = ["--mass", "0.003", "--beta", "0.25", "--ema", "0.1"]


def _one_line_error(out, *needles):
    assert out.returncode == 2, (out.returncode, out.stderr)
    assert "Traceback" not in out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, out.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--mass", "-1", "--beta", "0.25", "--ema", "0.1"], ["--mass", "-1", "> 0"]),
        (["--mass", "inf", "--beta", "0.25", "--ema", "0.1"], ["--mass", "inf"]),
        (["--mass", "0.003", "--beta", "0", "--ema", "0.1"], ["--beta", "'0'"]),
        (["--mass", "0.003", "--beta", "0.25", "--ema", "0"], ["--ema", "(0, 1]"]),
        (["--mass", "0.003", "--beta", "0.25", "--ema", "nan"], ["--ema"]),
        ([*LOAD, "--stiffness", "-5"], ["--stiffness", "-5"]),
        ([*LOAD, "--f-max", "ten"], ["--f-max", "'ten'", "number"]),
        ([*LOAD, "--v-max", "0"], ["--v-max"]),
        ([*LOAD, "--dt", "nan"], ["--dt", "nan"]),
        ([*LOAD, "--dt", "0.0003"], ["--dt", "whole number"]),
        ([*LOAD, "--duration", "-0.1"], ["--duration"]),
        ([*LOAD, "--onset", "nan"], ["--onset"]),
        ([*LOAD, "--duration", "0.7"], ["t_end_s", "duration_s"]),
        ([*LOAD, "--engine", "ode45"], ["--engine", "mujoco", "reference"]),
        ([*LOAD, "--model", "/no/such/model.xml"], ["--model", "does not exist"]),
        ([*LOAD, "--plot", "/etc/passwd/p.png"], ["--plot"]),
    ],
)
def test_simulate_refuses_bad_input(args, needles):
    _one_line_error(hillmt("simulate", *args), *needles)


def test_simulate_refuses_a_model_of_another_kind(tmp_path):
    other = tmp_path / "arm.xml"
    other.write_text("<mujoco><worldbody><body><joint/><geom size='0.1'/></body></worldbody></mujoco>")
    _one_line_error(hillmt("simulate", *LOAD, "--model", str(other)), "--model", "not a hillmt_mj")


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--grid", "fine"], ["--grid", "'fine'"]),
        (["--grid", "/no/such/grid.toml"], ["--grid", "does not exist"]),
        (["--engine", "euler"], ["--engine"]),
        (["--dt", "-1"], ["--dt"]),
        (["--jobs", "0"], ["--jobs"]),
        (["--batch-size", "many"], ["--batch-size"]),
    ],
)
def test_sweep_refuses_bad_input(tmp_path, args, needles):
    _one_line_error(hillmt("sweep", *args, "--out", str(tmp_path)), *needles)


def test_sweep_refuses_an_unwritable_or_unreadable_place(tmp_path):
    _one_line_error(hillmt("sweep", "--out", "/etc/passwd/out"), "--out", "cannot create")
    # A directory where the grid file should be cannot be read as one.
    _one_line_error(hillmt("sweep", "--grid", str(tmp_path) + ".toml", "--out", str(tmp_path)), "--grid")
    (tmp_path / "dir.toml").mkdir()
    _one_line_error(
        hillmt("sweep", "--grid", str(tmp_path / "dir.toml"), "--out", str(tmp_path)), "cannot be read"
    )


def _grid(tmp_path, text):
    path = tmp_path / "grid.toml"
    path.write_text(text)
    return str(path)


def test_failed_runs_are_flagged_and_the_sweep_goes_on(tmp_path):
    grid = _grid(tmp_path, "[grid]\nmass_kg = [0.0003, 0.03]\nbeta_kg_per_m = [2.5e-4]\nema = [0.1]\n")
    # 0.05 s steps are far too long for both plates. The 0.3 g plate's unit, stiff at that step, takes
    # the implicit step (`control.plan.implicit_units`) and survives it, and so does the 30 g one: the
    # energy books of neither close (`sim.energy`), each failure in its own row. (MuJoCo's own warning
    # on a blown-up run: test_timestep_cache, test_perf_paths.)
    out = hillmt("sweep", "--grid", grid, "--dt", "0.05", "--out", str(tmp_path / "o"), "--no-progress")
    assert out.returncode == 1, out.stderr
    assert "2 runs, 2 failed" in out.stdout
    assert "Traceback" not in out.stderr
    table = pd.read_csv(tmp_path / "o" / "sweep_mujoco.csv", keep_default_na=False, na_values=[""])
    for row in (table.iloc[0], table.iloc[1]):
        assert row.status == "failed" and row.error.startswith("energy balance off by"), row.error
        assert np.isnan(row.peak_mt_power_W) and pd.isna(row.classification)  # empty cells
        assert np.isnan(row.energy_residual_1)
    # At 1 ms the 30 g plate's run checks out beside the 0.3 g one's, which still does not.
    out = hillmt("sweep", "--grid", grid, "--dt", "0.001", "--out", str(tmp_path / "p"), "--no-progress")
    assert out.returncode == 1 and "2 runs, 1 failed" in out.stdout, out.stdout + out.stderr
    table = pd.read_csv(tmp_path / "p" / "sweep_mujoco.csv", keep_default_na=False, na_values=[""])
    failed, ok = table.iloc[0], table.iloc[1]
    assert failed.status == "failed" and failed.error.startswith("energy balance off by")
    assert ok.status == "ok" and np.isfinite(ok.peak_mt_power_W) and abs(ok.energy_residual_1) <= 5e-3


def _sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


RESUME_GRID = (
    "[grid]\nmass_kg = [0.0003, 0.003, 0.03]\n"
    "beta_kg_per_m = {logspace = [2.5e-4, 2.5, 8]}\nema = [0.1, 0.025]\n"
)


def _sweep_args(grid, out, *, dt="2e-4"):
    return ["sweep", "--grid", grid, "--dt", dt, "--batch-size", "4", "--out", str(out), "--no-progress"]


#: A step ten times finer for the kill tests: with the compiled callback a
#: batch at 2e-4 s takes ~0.05 s, so the sweep could finish before the signal.
KILL_DT = "2e-5"


def test_same_command_gives_a_bit_identical_table(tmp_path):
    grid = _grid(tmp_path, RESUME_GRID)
    for name in ("a", "b"):
        assert hillmt(*_sweep_args(grid, tmp_path / name)).returncode == 0
    assert _sha256(tmp_path / "a" / "sweep_mujoco.csv") == _sha256(tmp_path / "b" / "sweep_mujoco.csv")
    table = pd.read_csv(tmp_path / "a" / "sweep_mujoco.csv")
    assert list(table.run) == list(range(48))


def _start(args):
    # A shell's background job (CI's, say) inherits SIGINT ignored, and Python
    # then never turns it into KeyboardInterrupt: give the child the default,
    # as a terminal's Ctrl-C finds it.
    return subprocess.Popen(
        [HILLMT, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """(grid file, its table's sha256): the kill tests' grid swept whole at KILL_DT, once for both signals."""
    root = tmp_path_factory.mktemp("uninterrupted")
    grid = _grid(root, RESUME_GRID)
    done = hillmt(*_sweep_args(grid, root / "whole", dt=KILL_DT))
    assert done.returncode == 0, done.stderr
    return grid, _sha256(root / "whole" / "sweep_mujoco.csv")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_killed_sweep_resumes_to_the_same_table(tmp_path, uninterrupted, sig):
    grid, whole_sha256 = uninterrupted
    out = tmp_path / "killed"
    proc = _start(_sweep_args(grid, out, dt=KILL_DT))
    # Signalled while stopped with two parts recorded and the table not yet written.
    recorded = stop_with_recorded_parts(out / "parts" / "mujoco", 2, proc)
    assert len(recorded) < 12 and not (out / "sweep_mujoco.csv").exists()
    os.kill(proc.pid, sig)
    os.kill(proc.pid, signal.SIGCONT)  # a stopped process handles SIGINT once it runs again
    _, stderr = proc.communicate(timeout=60)
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and "--resume" in stderr and "Traceback" not in stderr, stderr
    assert not (out / "sweep_mujoco.csv").exists()
    kept = list((out / "parts" / "mujoco").glob("runs_*.csv"))
    assert 2 <= len(kept) < 12
    for part in kept:  # every part on disk is whole
        assert len(pd.read_csv(part)) == 4

    resumed = hillmt(*_sweep_args(grid, out, dt=KILL_DT), "--resume")
    assert resumed.returncode == 0, resumed.stderr
    assert "kept from before" in resumed.stdout
    assert _sha256(out / "sweep_mujoco.csv") == whole_sha256


def test_resume_refuses_a_different_sweep(tmp_path):
    grid = _grid(tmp_path, "[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    out = tmp_path / "o"
    assert hillmt("sweep", "--grid", grid, "--dt", "2e-4", "--out", str(out)).returncode == 0
    other = _grid(tmp_path, "[grid]\nmass_kg = [0.03]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    _one_line_error(
        hillmt("sweep", "--grid", other, "--dt", "2e-4", "--out", str(out), "--resume"), "--resume", "grid"
    )


def test_plain_model_afterwards_is_untouched():
    mjstep.simulate([Params(t_end_s=0.25)])
    assert mujoco.get_mjcb_control() is None
    plain = mujoco.MjModel.from_xml_path(str(files.MODEL_XML))
    d = mujoco.MjData(plain)
    values = np.arange(1.0, plain.nu + 1.0)  # one per actuator: excitation, activation, CE, CE work
    d.ctrl[:] = values
    mujoco.mj_step(plain, d, 10)
    np.testing.assert_array_equal(d.ctrl, values)
    np.testing.assert_array_equal(d.xfrc_applied, 0.0)


# -- no traceback where one was (issue 29) ------------------------------------------------


def _refused_before_the_run(out, *needles):
    """One line, exit 2, and nothing on stdout: the run (which prints its metrics first) never began."""
    _one_line_error(out, *needles)
    assert out.stdout == ""


def test_a_trace_or_plot_it_cannot_write_is_refused_before_the_run(tmp_path):
    for given in (str(tmp_path) + "/", str(tmp_path)):  # a directory, with and without its slash
        _refused_before_the_run(hillmt("simulate", *LOAD, "--trace", given), "--trace", "is a directory")
    _refused_before_the_run(
        hillmt("simulate", *LOAD, "--plot", str(tmp_path / "x.jpgg")), "--plot", "'jpgg'", "png"
    )
    _refused_before_the_run(hillmt("swim", "--plot", str(tmp_path / "x.jpgg")), "--plot", "'jpgg'")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("address", "needles"),
    [
        ("notanaddress", ["--scheduler", "'notanaddress'", "tcp://HOST:PORT"]),
        ("tcp://127.0.0.1:1", ["--scheduler", "no Dask scheduler"]),
    ],
)
def test_a_scheduler_it_cannot_reach_is_one_line_before_any_work(tmp_path, address, needles):
    grid = _grid(tmp_path, "[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    start = time.monotonic()
    out = hillmt("sweep", "--grid", grid, "--out", str(tmp_path / "o"), "--scheduler", address)
    elapsed_s = time.monotonic() - start
    _refused_before_the_run(out, *needles)
    # Dask's own connect waits 30 s; the check's is bounded (sweeps.cluster.CONNECT_TIMEOUT_S = 5 s).
    assert elapsed_s < 25.0, elapsed_s
    assert not (tmp_path / "o" / "sweep_mujoco.csv").exists()


def _into_a_closed_pipe(*args):
    """Run `hillmt ARGS...` with its stdout a pipe whose reader has gone (`| head` after its lines)."""
    read, write = os.pipe()
    os.close(read)
    try:
        return subprocess.run([HILLMT, *args], stdout=write, stderr=subprocess.PIPE, text=True, timeout=300)
    finally:
        os.close(write)


def test_a_reader_that_closes_the_pipe_ends_the_command_quietly(tmp_path):
    grid = _grid(tmp_path, "[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    for args in (
        ["swim", "--strokes", "1"],
        ["sweep", "--grid", grid, "--dt", "2e-4", "--out", str(tmp_path / "o"), "--no-progress"],
        ["simulate", *LOAD, "--json"],
    ):
        out = _into_a_closed_pipe(*args)
        assert out.returncode == 128 + signal.SIGPIPE, (args, out.stderr)
        assert out.stderr == "", (args, out.stderr)


def _analysis_scripts():
    """Every module of hillmt_mj.analysis with a command line (`common.main_for`: --tables)."""
    import importlib
    import pkgutil

    import hillmt_mj.analysis as analysis

    names = [m.name for m in pkgutil.iter_modules(analysis.__path__)]
    return [n for n in names if hasattr(importlib.import_module(f"hillmt_mj.analysis.{n}"), "main")]


def _analysis(name, tables):
    import sys

    command = [sys.executable, "-m", f"hillmt_mj.analysis.{name}", "--tables", str(tables)]
    return subprocess.run(command, capture_output=True, text=True, timeout=300)


def test_every_analysis_script_takes_a_missing_tables_folder_in_one_line(tmp_path):
    scripts = _analysis_scripts()
    assert {"fig2", "fig4", "fig8", "phasemap", "extensions", "power_force"} <= set(scripts)
    for name in scripts:
        _one_line_error(_analysis(name, tmp_path / "MISSING"), "--tables", "MISSING' is not a directory")
    # A folder without the sweep table, or without the traces (Fig. 5), as well.
    (tmp_path / "empty").mkdir()
    _one_line_error(_analysis("fig4", tmp_path / "empty"), "--tables", "no sweep table")
    _one_line_error(_analysis("fig5", tmp_path / "empty"), "--tables", "no trace table")


def test_a_step_that_makes_the_run_unstable_is_one_readable_line():
    out = hillmt("simulate", *LOAD, "--dt", "0.05")
    assert out.returncode == 1, out.stderr
    assert out.stdout == "" and "Traceback" not in out.stderr
    (line,) = out.stderr.splitlines()
    assert line.startswith("hillmt: run failed: the run went unstable at --dt 0.05 s"), line
    assert "use a smaller --dt" in line and "0.00025" in line


def test_an_edited_mass_numeric_alone_is_refused(tmp_path):
    text = files.MODEL_XML.read_text()
    edited = text.replace(
        '<numeric name="hillmt_mass" data="0.003"/>', '<numeric name="hillmt_mass" data="0.03"/>'
    )
    assert edited != text
    (tmp_path / "heavy.xml").write_text(edited)
    (tmp_path / files.MUSCLE_XML.name).write_bytes(files.MUSCLE_XML.read_bytes())  # its include
    out = hillmt("simulate", *LOAD, "--model", str(tmp_path / "heavy.xml"))
    _refused_before_the_run(out, "--model", "heavy.xml", "mass", "0.003", "0.03")
    # The same file, unedited beside it, runs: what is refused is the contradiction.
    (tmp_path / "same.xml").write_text(text)
    assert hillmt("simulate", *LOAD, "--model", str(tmp_path / "same.xml")).returncode == 0


# -- plausibility warnings: one line each, and the work runs (issue 29) ---------------------


def _one_warning(out, *needles):
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr
    (line,) = out.stderr.splitlines()
    assert line.startswith("hillmt: warning: "), line
    for needle in needles:
        assert needle in line, line
    return line


def test_a_load_far_outside_the_paper_s_grid_is_one_warning_and_runs():
    out = hillmt("simulate", "--mass", "3", "--beta", "0.25", "--ema", "0.1", "--json")
    _one_warning(out, "mass_kg = 3 kg", "--mass", "10x", "0.03 kg", "3 g is 0.003")
    assert json.loads(out.stdout)["mass_kg"] == 3.0
    # Within 10x of the grid: no word.
    quiet = hillmt("simulate", "--mass", "0.25", "--beta", "20", "--ema", "0.005")
    assert quiet.returncode == 0 and quiet.stderr == "", quiet.stderr


def test_an_option_without_its_switch_is_one_warning():
    _one_warning(
        hillmt("simulate", *LOAD, "--optimal-length", "0.03"), "--optimal-length 0.03", "--force-length"
    )
    _one_warning(hillmt("simulate", *LOAD, "--origin-distance", "0.02"), "--origin-distance", "--dynamic-ema")
    with_switch = hillmt("simulate", *LOAD, "--optimal-length", "0.03", "--force-length")
    assert with_switch.returncode == 0 and with_switch.stderr == "", with_switch.stderr


def test_a_step_outside_the_validated_range_is_one_warning(tmp_path):
    _one_warning(hillmt("simulate", *LOAD, "--dt", "1e-3"), "--dt 0.001 s", "validated", "0.00025")
    grid = _grid(tmp_path, "[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    out = hillmt("sweep", "--grid", grid, "--dt", "1e-3", "--out", str(tmp_path / "o"), "--no-progress")
    _one_warning(out, "--dt 0.001 s")
    # The reference's --dt is a sample interval only.
    reference = hillmt("simulate", *LOAD, "--dt", "1e-3", "--engine", "reference")
    assert reference.returncode == 0 and reference.stderr == "", reference.stderr


def test_a_grid_that_leaves_out_a_load_or_a_switch_is_warned_of(tmp_path):
    grid = _grid(tmp_path, "[grid]\nmass_kg = [0.003]\nema = [0.1]\n")
    out = hillmt("sweep", "--grid", grid, "--dt", "2e-4", "--out", str(tmp_path / "a"), "--no-progress")
    _one_warning(out, "leaves out beta_kg_per_m", "0.25 kg/m")
    grid = _grid(
        tmp_path, "[grid]\nmass_kg = [3.0]\nbeta_kg_per_m = [0.25]\nema = [0.1]\noptimal_length_m = [0.03]\n"
    )
    out = hillmt("sweep", "--grid", grid, "--dt", "2e-4", "--out", str(tmp_path / "b"), "--no-progress")
    assert out.returncode == 0 and "Traceback" not in out.stderr, out.stderr
    lines = out.stderr.splitlines()
    assert len(lines) == 2 and all(line.startswith("hillmt: warning: ") for line in lines), lines
    assert "optimal_length_m changes no run" in lines[0] and "force_length" in lines[0]
    assert "mass_kg = 3 kg" in lines[1]
    assert "1 runs, 0 failed" in out.stdout


#: A command whose MuJoCo call takes a Ctrl-C inside pybind11's argument conversion, which
#: swallows the KeyboardInterrupt and raises a TypeError (measured: a sweep signalled at the
#: start of a batch ended so, in a traceback, 1 time in 8 under load).
_INTERRUPTED_IN_PYBIND11 = """
import os, signal, sys
import mujoco
import numpy as np
from hillmt_mj import cli

class Size:
    def __array__(self, dtype=None, copy=None):
        if {interrupt}:
            os.kill(os.getpid(), signal.SIGINT)  # the handler runs inside the conversion
        raise ValueError("not a size")

def command(args):
    mujoco.MjSpec().worldbody.add_geom().size = Size()

cli.COMMANDS["simulate"] = command
sys.exit(cli.main(["simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1"]))
"""


@pytest.mark.parametrize("interrupt", [True, False])
def test_a_ctrl_c_that_mujoco_turns_into_another_error_is_an_interruption(interrupt):
    script = _INTERRUPTED_IN_PYBIND11.format(interrupt=interrupt)
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    if interrupt:
        assert done.returncode == 130, done.stderr
        assert done.stderr.strip().splitlines() == [
            "hillmt: interrupted; a sweep keeps every batch it finished: rerun the same command with --resume"
        ]
    else:  # the same error without a Ctrl-C is not taken for one
        assert done.returncode == 1 and "TypeError: (): incompatible function arguments" in done.stderr
