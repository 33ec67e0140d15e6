"""An output folder is never silently overwritten (issue 29), through the installed console script.

A command refuses a folder that holds another command's or another grid's
results (one line, exit 2, nothing written) unless given --resume (the same
command and grid) or --overwrite, which removes what hillmt wrote there and
nothing else. The fast tier has the issue's two data-loss cases, the
overwrite, the resume and what each command owns; the slow tier the rest
(each command, each committed folder, old folders).
"""

import json
import pathlib
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from hillmt_mj.cli import folders
from hillmt_mj.studies import phasemap
from hillmt_mj.studies.check import report as check_report
from hillmt_mj.studies.extensions import catalog
from hillmt_mj.studies.frog import frog_study
from hillmt_mj.studies.replication import inconsistency, replicate, sampling
from hillmt_mj.sweeps.folder import OWNER, SweepFolder
from tests.helpers import hillmt

DOCS = pathlib.Path(__file__).resolve().parents[1] / "docs"
ONE_RUN = "[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n"  # the fig2 run
# The two runs Fig. 5 traces (0.3 g at beta 2.5e-4, EMA 0.1; 30 g at beta 2.5, EMA 0.025), in 8.
FIG5_RUNS = "[grid]\nmass_kg = [0.0003, 0.03]\nbeta_kg_per_m = [2.5e-4, 2.5]\nema = [0.1, 0.025]\n"
DT = "2.5e-4"
#: Each committed folder, the command that writes it, and what in it is not that command's.
COMMITTED = {
    "replication": ("replicate", {"README.md"}),
    "extensions": ("extensions", {"README.md"}),
    "extensions/phasemap": ("phasemap", {"README.md"}),
    "frog": ("swim-study", {"README.md", "SOURCES.md", "frog.png"}),
}


def _grid(tmp_path, text, name="grid.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _sweep(grid, out, *extra):
    return hillmt("sweep", "--grid", grid, "--dt", DT, "--out", str(out), "--no-progress", *extra)


def _ok(done):
    assert done.returncode == 0, done.stderr
    return done


def _snapshot(folder):
    return {
        str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.read_bytes())
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _refused(done, *needles):
    """The one line a refusal gets, exit status 2, no stdout."""
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stdout == "" and "Traceback" not in done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, done.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def _files(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


# --- Data loss 1: a sweep into a finished replicate folder ---------------------------------


def _replicate_folder(tmp_path):
    """A finished `hillmt replicate` folder: the committed one (315 rows a table), with its README."""
    out = tmp_path / "rep"
    shutil.copytree(DOCS / "replication", out)
    assert len(pd.read_csv(out / "sweep_mujoco.csv")) == 315
    return out


def test_a_sweep_into_a_finished_replicate_folder_is_refused_and_writes_nothing(tmp_path):
    out = _replicate_folder(tmp_path)
    before = _snapshot(out)
    line = _refused(
        _sweep(_grid(tmp_path, ONE_RUN), out),
        f"--out {str(out)!r} holds another command's results, from `hillmt replicate --out docs/replication",
        "REPLICATION.md",
        "figures/ (16 files)",
        "--overwrite",
    )
    assert line.startswith("hillmt: error: ")
    assert _snapshot(out) == before


def test_overwrite_replaces_a_replicate_folder_whole_and_keeps_the_users_files(tmp_path):
    out = _replicate_folder(tmp_path)
    (out / "notes.txt").write_text("mine\n")
    (out / "figures" / "sketch.png").write_bytes(b"not hillmt's")
    _ok(_sweep(_grid(tmp_path, ONE_RUN), out, "--overwrite"))
    assert len(pd.read_csv(out / "sweep_mujoco.csv")) == 1
    # Nothing of the replicate run is left out of step with the new table; the user's files stay.
    assert _files(out) == sorted(
        [
            "README.md",
            "notes.txt",
            "figures/sketch.png",
            OWNER,
            "metadata.json",
            "sweep_mujoco.csv",
            "sweep_mujoco.parquet",
            "traces/mujoco_fig2.csv",
            "parts/mujoco/fingerprint.json",
            "parts/mujoco/manifest.json",
            "parts/mujoco/runs_00000000_00000000.csv",
        ]
    )
    assert (out / "README.md").read_bytes() == (DOCS / "replication" / "README.md").read_bytes()
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["engines"] == ["mujoco"] and sorted(meta["sweeps"]) == ["mujoco"]
    assert json.loads((out / OWNER).read_text())["subcommand"] == "sweep"


# --- Data loss 2: two sweeps of different grids into one folder ----------------------------


def test_a_second_grid_is_refused_and_overwrite_leaves_no_stale_traces_or_figures(tmp_path):
    out = tmp_path / "o"
    first = _grid(tmp_path, FIG5_RUNS, "fig5.toml")
    _ok(_sweep(first, out))
    assert sorted(p.name for p in (out / "traces").iterdir()) == ["mujoco_fig5a.csv", "mujoco_fig5b.csv"]
    drawn = subprocess.run(
        [sys.executable, "-m", "hillmt_mj.analysis.fig5", "--tables", str(out)],
        capture_output=True,
        text=True,
    )
    assert drawn.returncode == 0, drawn.stderr
    before = _snapshot(out)
    assert "figures/fig5.png" in before

    second = _grid(tmp_path, ONE_RUN, "one.toml")
    _refused(
        _sweep(second, out),
        "holds another grid's results, from `hillmt sweep --grid",
        "fig5.toml",
        "traces/ (2 files)",
        "figures/ (2 files)",
    )
    _refused(_sweep(second, out, "--resume"), "--resume: ", "another grid's", "same command and grid")
    assert _snapshot(out) == before

    _ok(_sweep(second, out, "--overwrite"))
    assert sorted(p.name for p in (out / "traces").iterdir()) == ["mujoco_fig2.csv"]
    assert not (out / "figures").exists()  # Fig. 5 of the first grid is gone, and its folder with it
    drawn = subprocess.run(
        [sys.executable, "-m", "hillmt_mj.analysis.fig5", "--tables", str(out)],
        capture_output=True,
        text=True,
    )
    assert drawn.returncode != 0  # no old traces to draw Fig. 5 from
    assert not (out / "figures" / "fig5.png").exists()


def test_the_same_grid_may_write_again_on_either_engine_and_resume(tmp_path):
    grid = _grid(tmp_path, ONE_RUN)
    out = tmp_path / "o"
    _ok(_sweep(grid, out))
    table = (out / "sweep_mujoco.csv").read_bytes()
    _ok(_sweep(grid, out, "--engine", "reference"))  # the folder's other table, same grid
    assert "1 kept from before" in _ok(_sweep(grid, out, "--resume")).stdout
    assert (out / "sweep_mujoco.csv").read_bytes() == table
    assert sorted(json.loads((out / "metadata.json").read_text())["sweeps"]) == ["mujoco", "reference"]
    # --sensitivity changes the runs: another grid.
    _refused(_sweep(grid, out, "--sensitivity"), "another grid's results")


def test_overwrite_with_resume_is_refused(tmp_path):
    _refused(
        _sweep(_grid(tmp_path, ONE_RUN), tmp_path / "o", "--resume", "--overwrite"), "--overwrite", "--resume"
    )
    assert not (tmp_path / "o" / OWNER).exists()


def test_an_empty_folder_or_one_of_the_users_files_alone_needs_no_flag(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    _ok(_sweep(_grid(tmp_path, ONE_RUN), out))
    assert (out / "notes.txt").read_text() == "mine\n"


# --- folders written before the record ----------------------------------------------------


@pytest.mark.slow
def test_a_folder_without_a_record_is_read_from_its_metadata(tmp_path):
    grid = _grid(tmp_path, ONE_RUN)
    out = tmp_path / "o"
    _ok(_sweep(grid, out))
    (out / OWNER).unlink()  # as a folder written before the record existed
    _ok(_sweep(grid, out))  # the same command and grid, from its metadata.json
    (out / OWNER).unlink()
    assert "1 kept from before" in _ok(_sweep(grid, out, "--resume")).stdout
    (out / OWNER).unlink()
    _refused(_sweep(_grid(tmp_path, FIG5_RUNS, "other.toml"), out), "another grid's", "grid.toml")


@pytest.mark.slow
def test_parts_that_nothing_names_resume_but_are_not_overwritten_silently(tmp_path):
    grid = _grid(tmp_path, ONE_RUN)
    out = tmp_path / "o"
    _ok(_sweep(grid, out))
    for name in (OWNER, "metadata.json", "sweep_mujoco.csv", "sweep_mujoco.parquet"):
        (out / name).unlink()  # as an old sweep killed before its table
    _refused(_sweep(grid, out), "holds hillmt results that no record names", "parts/ (3 files)", "--resume")
    assert "1 kept from before" in _ok(_sweep(grid, out, "--resume")).stdout  # its fingerprint matches


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(COMMITTED))
def test_each_committed_folder_names_its_command(tmp_path, name):
    command, _ = COMMITTED[name]
    out = tmp_path / "copy"
    shutil.copytree(DOCS / name, out, ignore=shutil.ignore_patterns("phasemap", "parts", "traces", "*.lock"))
    before = _snapshot(out)
    _refused(_sweep(_grid(tmp_path, ONE_RUN), out), f"another command's results, from `hillmt {command}")
    assert _snapshot(out) == before


# --- every command that writes a folder ---------------------------------------------------

OTHERS = {
    "replicate": ["replicate", "--no-progress"],
    "extensions": ["extensions", "--no-progress"],
    "phasemap": ["phasemap", "--resolution", "2", "--ema", "0.1", "--dt", DT, "--no-progress"],
    "swim-study": ["swim-study"],
    "check": ["check", "--grid", "GRID", "--dt", DT],
}


@pytest.fixture(scope="module")
def one_sweep(tmp_path_factory):
    """(grid file, folder) of a finished one-run sweep."""
    root = tmp_path_factory.mktemp("one_sweep")
    grid = _grid(root, ONE_RUN)
    _ok(_sweep(grid, root / "o"))
    return grid, root / "o"


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(OTHERS))
def test_every_command_refuses_a_sweep_folder_before_any_work(tmp_path, one_sweep, command):
    grid, folder = one_sweep
    out = tmp_path / "o"
    shutil.copytree(folder, out)
    (out / "notes.txt").write_text("mine\n")
    before = _snapshot(out)
    args = [grid if a == "GRID" else a for a in OTHERS[command]]
    _refused(hillmt(*args, "--out", str(out)), "another command's results, from `hillmt sweep --grid")
    assert _snapshot(out) == before


@pytest.mark.slow
def test_check_into_its_own_folder_again_and_another_grid(tmp_path):
    grid = _grid(tmp_path, ONE_RUN)
    out = tmp_path / "o"
    _ok(hillmt("check", "--grid", grid, "--dt", DT, "--out", str(out)))
    _ok(hillmt("check", "--grid", grid, "--dt", DT, "--out", str(out)))  # the same grid: its report again
    other = _grid(tmp_path, "[grid]\nmass_kg = [0.03]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n", "b.toml")
    _refused(hillmt("check", "--grid", other, "--dt", DT, "--out", str(out)), "another grid's", "CHECK.md")
    _ok(hillmt("check", "--grid", other, "--dt", DT, "--out", str(out), "--overwrite"))
    assert pd.read_csv(out / "check.csv")["mass_kg"].tolist() == [0.03]


# --- what each command owns ---------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(COMMITTED))
def test_what_a_command_owns_is_every_file_it_wrote_in_its_committed_folder(name):
    command, others = COMMITTED[name]
    root = DOCS / name
    owned = SweepFolder(root).matching(folders.OWNS[command].patterns)
    covered = {q for p in owned for q in ([p] if p.is_file() else p.rglob("*"))}
    nested = root / "phasemap"  # docs/extensions holds the phase map's own folder
    files = {p for p in root.rglob("*") if p.is_file() and nested not in p.parents}
    assert {p.name for p in files - covered} == others  # the hand-written files are no command's
    assert (root / folders.OWNS[command].report).is_file()


def test_the_owned_names_are_the_studies_own():
    owns = folders.OWNS
    assert owns["replicate"].report == "REPLICATION.md" and owns["phasemap"].report == phasemap.REPORT
    assert owns["extensions"].report == catalog.REPORT and owns["check"].report == check_report.REPORT
    names = {
        replicate.CLAIMS_CSV,
        sampling.READINGS_CSV,
        inconsistency.POWER_FORCE_CSV,
        f"sweep_{sampling.SECOND_TABLE}.csv",
    }
    assert names <= set(owns["replicate"].patterns)
    assert {f"figures/{f}.png" for f in replicate.FIGURES} <= set(owns["replicate"].patterns)
    assert {check_report.TABLE, check_report.REPORT} <= set(owns["check"].patterns)
    assert {f"traces_{b}.csv" for b in frog_study.BODY_NAMES} <= set(owns["swim-study"].patterns)


@pytest.mark.slow
def test_a_phasemap_owns_every_file_it_writes_and_overwrite_removes_them_all(tmp_path):
    out = tmp_path / "o"
    args = ["phasemap", "--resolution", "2", "--ema", "0.1", "--dt", DT, "--no-progress", "--out", str(out)]
    _ok(hillmt(*args))
    written = {p for p in out.rglob("*") if p.is_file()}
    owned = SweepFolder(out).matching(folders.OWNS["phasemap"].patterns + (OWNER,))
    assert written == {q for p in owned for q in ([p] if p.is_file() else p.rglob("*")) if q.is_file()}
    (out / "notes.txt").write_text("mine\n")
    _ok(_sweep(_grid(tmp_path, ONE_RUN), out, "--overwrite"))
    assert not list(out.glob("phase_ema*")) and not (out / phasemap.REPORT).exists()
    assert (out / "notes.txt").read_text() == "mine\n"
