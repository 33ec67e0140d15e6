"""A sweep folder's paths, its one atomic write, its one table reader, and its lock taken once."""

import pathlib

import numpy as np
import pytest

from hillmt_mj.sweeps import folder, lock
from hillmt_mj.sweeps.folder import SweepFolder


def test_the_folder_names_every_file_of_a_sweep(tmp_path):
    out = SweepFolder(str(tmp_path))
    assert out.root == tmp_path
    assert out.table("mujoco") == tmp_path / "sweep_mujoco.csv"
    assert out.parquet("reference") == tmp_path / "sweep_reference.parquet"
    assert out.trace("mujoco", "fig2") == tmp_path / "traces" / "mujoco_fig2.csv"
    assert out.parts("mujoco") == tmp_path / "parts" / "mujoco"
    assert out.manifest("mujoco") == tmp_path / "parts" / "mujoco" / "manifest.json"
    assert out.metadata == tmp_path / "metadata.json"


def test_a_table_keeps_its_text_and_reads_empty_cells_as_nan(tmp_path):
    out = SweepFolder(tmp_path)
    out.write("sweep_mujoco.csv", "run,status,error,peak_mt_power_W\n0,ok,,1.5\n1,failed,NA,\n")
    table = out.read_table("mujoco")
    assert table["error"].tolist()[1] == "NA"  # pandas' default would read it as missing
    assert np.isnan(table["error"].tolist()[0]) and np.isnan(table["peak_mt_power_W"].iloc[1])
    assert folder.read_table(out.table("mujoco")).equals(table)


def test_an_atomic_write_leaves_the_old_file_whole_when_it_fails(tmp_path):
    path = tmp_path / "REPORT.md"
    folder.write_atomically(path, "old\n")
    with pytest.raises(RuntimeError), folder.atomic(path) as tmp:
        pathlib.Path(tmp).write_text("half of the new")
        raise RuntimeError("killed mid-write")
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["REPORT.md"]  # no temporary file left


def test_an_atomic_write_replaces_the_file_whole(tmp_path):
    path = tmp_path / "metadata.json"
    folder.write_atomically(path, "old\n")
    folder.write_atomically(path, b"new\n")
    assert path.read_bytes() == b"new\n"
    assert [p.name for p in tmp_path.iterdir()] == ["metadata.json"]


def test_the_lock_is_taken_once(tmp_path):
    with lock.hold(tmp_path):
        with pytest.raises(lock.FolderInUseError), lock.hold(tmp_path):
            pass  # a nested hold is a second writer, in this process or another
    with lock.hold(tmp_path):  # released whole
        pass
    assert not (tmp_path / lock.LOCK_NAME).exists()


def test_remove_takes_what_the_patterns_name_and_nothing_else(tmp_path):
    out = SweepFolder(tmp_path)
    for name in (
        "sweep_mujoco.csv",
        "sweep_mujoco.csv.123.abcd1234.tmp",
        "notes.txt",
        "traces/mujoco_fig2.csv",
    ):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text("x\n")
    (tmp_path / "parts" / "mujoco").mkdir(parents=True)
    (tmp_path / "parts" / "mujoco" / "runs_00000000_00000000.csv").write_text("x\n")
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "fig5.png").write_text("x\n")
    (tmp_path / "figures" / "mine.png").write_text("x\n")
    elsewhere = tmp_path.parent / f"{tmp_path.name}_elsewhere"
    elsewhere.mkdir()
    (elsewhere / "keep.csv").write_text("x\n")
    (tmp_path / "linked").symlink_to(elsewhere, target_is_directory=True)
    patterns = ("sweep_mujoco.csv", "traces/*.csv", "parts/", "figures/fig5.png", "linked/")
    assert [p.relative_to(tmp_path).as_posix() for p in out.matching(patterns)] == [
        "figures/fig5.png",
        "linked",
        "parts",
        "sweep_mujoco.csv",
        "sweep_mujoco.csv.123.abcd1234.tmp",  # an atomic write's leftover, beside its file
        "traces/mujoco_fig2.csv",
    ]
    out.remove(patterns)
    left = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*"))
    assert left == ["figures", "figures/mine.png", "notes.txt"]  # traces/ emptied and gone; figures/ kept
    assert (elsewhere / "keep.csv").exists()  # a link is unlinked, never followed
