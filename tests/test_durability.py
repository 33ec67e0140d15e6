"""Durable sweep folders, through the real console script.

Each damaged-folder case ends with the final table compared byte for byte
with the table of an undisturbed run of the same sweep.
"""

import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys

import pandas as pd
import pytest

import hillmt_mj
from hillmt_mj.sweeps import parts, sweep
from tests.helpers import HILLMT, hillmt, stop_with_recorded_parts

#: Console-script integration runs of whole sweeps: the slow tier (CI runs it).
pytestmark = pytest.mark.slow

# 12 runs in 4 parts of 3: quick, and enough parts to damage one among others.
GRID = "[grid]\nmass_kg = [0.0003, 0.03]\nbeta_kg_per_m = {logspace = [2.5e-4, 2.5, 3]}\nema = [0.1, 0.025]\n"
N_RUNS, BATCH = 12, 3
DAMAGED = "runs_00000003_00000005.csv"  # the second part: runs 3-5
REPO = pathlib.Path(__file__).resolve().parent.parent


def _args(grid, out, *extra):
    return [
        "sweep",
        "--grid",
        str(grid),
        "--dt",
        "2e-4",
        "--batch-size",
        str(BATCH),
        "--out",
        str(out),
        "--no-progress",
        *extra,
    ]


@pytest.fixture(scope="module")
def undisturbed(tmp_path_factory):
    """(grid file, folder) of one undisturbed sweep."""
    root = tmp_path_factory.mktemp("undisturbed")
    grid = root / "grid.toml"
    grid.write_text(GRID)
    done = hillmt(*_args(grid, root / "out"))
    assert done.returncode == 0, done.stderr
    return grid, root / "out"


def _table(folder):
    return (folder / "sweep_mujoco.csv").read_bytes()


def _copy(undisturbed, tmp_path):
    grid, folder = undisturbed
    out = tmp_path / "out"
    shutil.copytree(folder, out)
    (out / "sweep_mujoco.csv").unlink()  # a stale table must not stand in for the assembled one
    return grid, out


def _resume(grid, out):
    done = hillmt(*_args(grid, out, "--resume"))
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    return done


def _part(out, name=DAMAGED):
    return out / "parts" / "mujoco" / name


def _damage_then_resume(undisturbed, tmp_path, damage):
    grid, out = _copy(undisturbed, tmp_path)
    path = _part(out)
    path.write_bytes(damage(path.read_bytes()))
    done = _resume(grid, out)
    assert _table(out) == _table(undisturbed[1])
    # Only the damaged part was rerun; the other three were verified and kept.
    assert f"{N_RUNS} runs, 0 failed, {N_RUNS - BATCH} kept from before" in done.stdout
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"hillmt: part runs 3-5 ({DAMAGED}): ")
    assert lines[0].endswith(", rerunning")
    return lines[0]


def test_a_part_cut_mid_row_is_rerun(undisturbed, tmp_path):
    line = _damage_then_resume(undisturbed, tmp_path, lambda data: data[: len(data) - 25])
    assert "cut off mid-row (2 of 3 rows whole)" in line


def test_a_part_with_rows_deleted_is_rerun(undisturbed, tmp_path):
    # The header and the first of three rows, ending cleanly on a newline.
    line = _damage_then_resume(
        undisturbed, tmp_path, lambda data: b"".join(data.splitlines(keepends=True)[:2])
    )
    assert ": 1 row of 3, rerunning" in line


def test_a_part_replaced_by_garbage_is_rerun(undisturbed, tmp_path):
    line = _damage_then_resume(undisturbed, tmp_path, lambda data: bytes(range(256)) * 8)
    assert "not a part table" in line


def test_a_part_edited_by_hand_is_rerun(undisturbed, tmp_path):
    # Same rows, same columns, one digit changed: only the checksum can tell.
    def edit(data):
        header, first, rest = data.split(b"\n", 2)
        cells = first.split(b",")
        i = header.split(b",").index(b"peak_mt_power_W")
        cells[i] = cells[i][:-1] + (b"1" if cells[i][-1:] != b"1" else b"2")
        return b"\n".join([header, b",".join(cells), rest])

    line = _damage_then_resume(undisturbed, tmp_path, edit)
    assert "checksum differs" in line


def test_a_resume_at_another_batch_size_says_so_and_reruns(undisturbed, tmp_path):
    # Parts of 3 runs resumed at batches of 4 (a sweep begun under another default, or --jobs).
    grid, out = _copy(undisturbed, tmp_path)
    args = _args(grid, out, "--resume")
    args[args.index("--batch-size") + 1] = "4"
    done = hillmt(*args)
    assert done.returncode == 0, done.stderr
    assert _table(out) == _table(undisturbed[1])
    assert "kept from before" not in done.stdout
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert lines == [
        "hillmt: --resume: 4 finished parts were cut at --batch-size 3, this run at 4;"
        " their runs rerun (resume with --batch-size 3 to keep them)"
    ]


def test_a_missing_manifest_reruns_every_part(undisturbed, tmp_path):
    grid, out = _copy(undisturbed, tmp_path)
    (out / "parts" / "mujoco" / parts.MANIFEST).unlink()
    done = _resume(grid, out)
    assert _table(out) == _table(undisturbed[1])
    assert "kept from before" not in done.stdout  # nothing unverifiable is trusted
    assert f"{N_RUNS} runs, 0 failed" in done.stdout
    assert "manifest.json is missing: its 4 parts cannot be verified; rerunning them" in done.stderr


@pytest.mark.parametrize("name", [parts.FINGERPRINT, parts.MANIFEST])
def test_a_garbled_fingerprint_or_manifest_reruns_every_part(undisturbed, tmp_path, name):
    grid, out = _copy(undisturbed, tmp_path)
    (out / "parts" / "mujoco" / name).write_bytes(b'{"parts": [1, 2')
    done = _resume(grid, out)
    assert _table(out) == _table(undisturbed[1])
    assert "kept from before" not in done.stdout
    assert f"{name} cannot be read" in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_garbled_metadata_is_rewritten(undisturbed, tmp_path):
    grid, out = _copy(undisturbed, tmp_path)
    (out / "metadata.json").write_text("{not json")
    done = _resume(grid, out)
    assert _table(out) == _table(undisturbed[1])
    assert "metadata.json cannot be read" in done.stderr and "rewriting it" in done.stderr
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["sweeps"]["mujoco"]["runs"] == N_RUNS


def test_a_table_short_of_rows_is_never_written(undisturbed, tmp_path):
    _, out = _copy(undisturbed, tmp_path)
    folder = out / "parts" / "mujoco"
    jobs = sweep.grid_jobs(sweep.read_grid(undisturbed[0]))
    batches = [jobs[i : i + BATCH] for i in range(0, N_RUNS, BATCH)]
    manifest = json.loads((folder / parts.MANIFEST).read_text())["parts"]
    del manifest[DAMAGED]
    with pytest.raises(parts.IncompleteTableError, match="runs 3-5.*not in the manifest"):
        parts.assemble(folder, batches, manifest, out / "sweep_mujoco.csv")
    assert not (out / "sweep_mujoco.csv").exists()
    assert not list(out.glob("*.tmp"))


def _start(args):
    return subprocess.Popen([HILLMT, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _snapshot(folder):
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns, p.read_bytes())
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


@pytest.mark.slow
def test_a_second_writer_is_refused_and_writes_nothing(undisturbed, tmp_path):
    grid, _ = undisturbed
    out = tmp_path / "out"
    first = _start(_args(grid, out, "--batch-size", "1"))
    try:
        # Frozen with a part recorded, so that nothing changes the folder but the second.
        stop_with_recorded_parts(out / "parts" / "mujoco", 1, first)
        before = _snapshot(out)
        assert (out / "hillmt.lock").read_text().strip() == str(first.pid)
        for command in (
            _args(grid, out, "--dt", "1e-4"),  # another step into the same folder
            _args(grid, out, "--engine", "reference"),  # the other table of the folder
            ["replicate", "--out", str(out), "--no-progress"],
        ):
            second = hillmt(*command)
            assert second.returncode == 2, second.stderr
            assert second.stdout == ""
            lines = second.stderr.strip().splitlines()
            assert len(lines) == 1 and "Traceback" not in second.stderr
            assert repr(str(out.resolve())) in lines[0] and f"PID {first.pid}" in lines[0]
            assert _snapshot(out) == before
    finally:
        os.kill(first.pid, signal.SIGCONT)
        first.communicate(timeout=300)
    assert first.returncode == 0
    assert _table(out) == _table(undisturbed[1])
    meta = json.loads((out / "metadata.json").read_text())
    assert sorted(meta["sweeps"]) == ["mujoco"] and meta["sweeps"]["mujoco"]["timestep_s"] == 2e-4
    assert not (out / "hillmt.lock").exists()  # a finished sweep takes its lock file away


@pytest.mark.slow
def test_a_lock_left_by_a_killed_sweep_does_not_block(undisturbed, tmp_path):
    grid, _ = undisturbed
    out = tmp_path / "out"
    first = _start(_args(grid, out, "--batch-size", "1"))
    # Killed only once a part is in the manifest (a part file alone is rerun, not kept) and the lock is taken.
    kept = stop_with_recorded_parts(out / "parts" / "mujoco", 1, first)
    assert (out / "hillmt.lock").read_text().strip() == str(first.pid)
    os.kill(first.pid, signal.SIGKILL)
    first.communicate(timeout=60)
    assert (out / "hillmt.lock").read_text().strip() == str(first.pid)  # left behind
    done = hillmt(*_args(grid, out, "--batch-size", "1", "--resume"))
    assert done.returncode == 0, done.stderr
    assert f"{len(kept)} kept from before" in done.stdout
    assert _table(out) == _table(undisturbed[1])
    assert not (out / "hillmt.lock").exists()


def test_metadata_describes_each_table_beside_it(undisturbed, tmp_path):
    grid, out = _copy(undisturbed, tmp_path)
    assert _resume(grid, out).returncode == 0
    # The folder's other table: the same grid on the reference, at another step.
    done = hillmt("sweep", "--grid", str(grid), "--engine", "reference", "--dt", "1e-4", "--out", str(out))
    assert done.returncode == 0, done.stderr
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["engines"] == ["mujoco", "reference"]
    for engine, step in (("mujoco", 2e-4), ("reference", 1e-4)):
        entry = meta["sweeps"][engine]
        table = pd.read_csv(out / entry["table"])
        assert entry["runs"] == len(table) and entry["engine"] == engine and entry["timestep_s"] == step
        assert (table.timestep_s == entry["timestep_s"]).all() and (table.engine == engine).all()
        assert entry["grid"] == sweep.read_grid(grid)
        assert entry["mujoco_version"] == meta["mujoco_version"]
    # Another grid's table would leave the folder out of step: refused, the metadata untouched.
    other = tmp_path / "other.toml"
    other.write_text("[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    before = (out / "metadata.json").read_bytes()
    done = hillmt("sweep", "--grid", str(other), "--engine", "reference", "--dt", "1e-4", "--out", str(out))
    assert done.returncode == 2 and "another grid's results" in done.stderr, done.stderr
    assert (out / "metadata.json").read_bytes() == before
    # A table changed behind the folder's back loses its description.
    (out / "sweep_reference.csv").write_text("edited\n")
    done = _resume(grid, out)
    assert "dropping the reference entry: its table" in done.stderr
    assert sorted(json.loads((out / "metadata.json").read_text())["sweeps"]) == ["mujoco"]


def _git(*args):
    return subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True, check=True).stdout.strip()


def test_metadata_records_the_commit_and_whether_the_tree_was_changed(undisturbed):
    if not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    meta = json.loads((undisturbed[1] / "metadata.json").read_text())
    assert meta["package_version"] == hillmt_mj.__version__
    assert meta["git_commit"] == _git("rev-parse", "HEAD")
    assert meta["git_dirty"] is bool(_git("status", "--porcelain", "--untracked-files=no"))
    assert meta["sweeps"]["mujoco"]["git_commit"] == meta["git_commit"]


@pytest.mark.parametrize("inside_a_repo", [False, True])
def test_provenance_outside_a_checkout_is_null(tmp_path, inside_a_repo):
    # A copy of the package, as a wheel installs it: no git checkout of its own.
    copy = tmp_path / "site"
    # numba's caches travel with it (keyed by each source's name and stamp, which copytree keeps), so
    # the copy does not compile every kernel again; the bytecode does not.
    shutil.copytree(REPO / "hillmt_mj", copy / "hillmt_mj", ignore=shutil.ignore_patterns("*.pyc"))
    if (REPO / "mjcf").is_dir():
        shutil.copytree(REPO / "mjcf", copy / "mjcf")
    if inside_a_repo:  # e.g. a venv inside some other project's checkout
        git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
        subprocess.run([*git, "init", "-q", str(tmp_path)], check=True)
        (tmp_path / "README").write_text("other project\n")
        subprocess.run([*git, "-C", str(tmp_path), "add", "README"], check=True)
        subprocess.run([*git, "-C", str(tmp_path), "commit", "-q", "-m", "x"], check=True)
    env = {**os.environ, "PYTHONPATH": str(copy)}
    probe = "import json, hillmt_mj.sweeps.provenance as s; print(json.dumps([s.__file__, s.provenance()]))"
    out = subprocess.run(
        [sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True, check=True
    )
    where, found = json.loads(out.stdout)
    assert where.startswith(str(copy))
    assert found == {"git_commit": None, "git_dirty": None}
    # The whole command runs from the copy and records the nulls.
    grid = tmp_path / "grid.toml"
    grid.write_text("[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    run = subprocess.run(
        [sys.executable, "-m", "hillmt_mj.cli", *_args(grid, tmp_path / "o")],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    meta = json.loads((tmp_path / "o" / "metadata.json").read_text())
    assert meta["git_commit"] is None and meta["git_dirty"] is None
