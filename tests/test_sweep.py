"""Sweeps through the real console script, grid files, and the claims report."""

import json
import pathlib

import pandas as pd
import pytest

from hillmt_mj.analysis import common
from hillmt_mj.studies.replication import report
from hillmt_mj.sweeps import sweep
from tests.helpers import hillmt


def _read(path):
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def test_paper_sweep_writes_45_rows_with_the_documented_columns(tmp_path):
    out = hillmt("sweep", "--out", str(tmp_path), "--no-progress")
    assert out.returncode == 0, out.stderr
    table = _read(tmp_path / "sweep_mujoco.csv")
    assert list(table.columns) == list(sweep.COLUMNS)
    assert len(table) == 45 and (table.status == "ok").all()
    meta = json.loads((tmp_path / "metadata.json").read_text())
    for key in ("mujoco_version", "scipy_version", "mjcf_sha256", "git_commit", "grid", "command"):
        assert key in meta
    # The automatic step is recorded with every row and explained in the metadata.
    chosen = meta["sweeps"]["mujoco"]["timestep_choice"]
    assert (table.timestep_s == chosen["timestep_s"]).all()
    assert chosen["worst_scaled_error"] <= 1.0
    assert sorted(p.name for p in (tmp_path / "traces").iterdir()) == [
        f"mujoco_{k}.csv" for k in sorted(common.FIGURE_RUNS)
    ]


@pytest.mark.slow
def test_sensitivity_sweep_writes_180_rows(tmp_path):
    out = hillmt("sweep", "--sensitivity", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "run/s" in out.stderr  # the progress bar
    table = _read(tmp_path / "sweep_mujoco.csv")
    assert len(table) == 180
    sens = table[table.set.str.startswith("sensitivity_")]
    assert len(sens) == 135 and sens.mt_power_change_pct.notna().all()
    # Fig. 7 draws a bar for each of the table's sensitivity sets.
    from hillmt_mj.analysis import common

    assert set(sens.set) == set(common.SENSITIVITY_SETS)
    assert table[table.set == "grid"].mt_power_change_pct.isna().all()


def test_toml_grid(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text(
        "[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = {logspace = [2.5e-4, 2.5, 3]}\nema = [0.1, 0.05]\n"
    )
    out = hillmt("sweep", "--grid", str(grid), "--engine", "reference", "--out", str(tmp_path / "o"))
    assert out.returncode == 0, out.stderr
    table = _read(tmp_path / "o" / "sweep_reference.csv")
    assert len(table) == 6
    assert sorted(set(table.beta_kg_per_m)) == pytest.approx([2.5e-4, 2.5e-2, 2.5])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[grid]\nmass_kg = []\n", "empty list"),
        ("[grid]\nwingspan = [1]\n", "unknown parameter"),
        ("[grid\nmass_kg = [1]\n", "not valid TOML"),
        ("[grid]\nema = [2.0]\n", "ema"),
    ],
)
def test_bad_grid_files(tmp_path, text, message):
    grid = tmp_path / "grid.toml"
    grid.write_text(text)
    out = hillmt("sweep", "--grid", str(grid), "--out", str(tmp_path / "o"))
    assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr


def test_missing_grid_file(tmp_path):
    out = hillmt("sweep", "--grid", str(tmp_path / "nope.toml"), "--out", str(tmp_path))
    assert out.returncode == 2 and "does not exist" in out.stderr


COMMITTED = pathlib.Path(__file__).resolve().parent.parent / "docs" / "replication"


def test_committed_report_lists_every_claim():
    text = (COMMITTED / "REPLICATION.md").read_text()
    for claim in report.CLAIMS:
        assert claim.claim in text


#: metadata.json fields that differ between the committed replication and a rerun of the same
#: code: where it ran, from which commit, in which tree, whether the timestep choice came from
#: the user's cache (and the tables' hashes: the tables themselves are compared).
RUN_SPECIFIC = ("git_commit", "git_dirty", "command", "mjcf", "table_sha256", "timestep_choice_source")


def _without_provenance(meta):
    kept = {k: v for k, v in meta.items() if k not in RUN_SPECIFIC}
    kept["sweeps"] = {
        name: {k: v for k, v in entry.items() if k not in RUN_SPECIFIC}
        for name, entry in meta["sweeps"].items()
    }
    return kept


@pytest.mark.slow
def test_committed_replication_is_what_the_code_produces(tmp_path):
    out = hillmt("replicate", "--out", str(tmp_path), "--no-progress")
    assert out.returncode == 0, out.stderr
    for name in ("sweep_mujoco.csv", "sweep_reference.csv"):
        pd.testing.assert_frame_equal(_read(tmp_path / name), _read(COMMITTED / name))
    assert (tmp_path / "REPLICATION.md").read_text() == (COMMITTED / "REPLICATION.md").read_text()
    made, committed = (json.loads((d / "metadata.json").read_text()) for d in (tmp_path, COMMITTED))
    assert _without_provenance(made) == _without_provenance(committed)
    for png in (COMMITTED / "figures").glob("*.png"):
        assert (tmp_path / "figures" / png.name).stat().st_size > 10_000


@pytest.mark.slow
def test_paper_claims_that_the_report_marks_reproduced_hold():
    table = _read(COMMITTED / "sweep_mujoco.csv")
    claims = report.evaluate(table, _read(COMMITTED / "sweep_reference.csv"))
    text = (COMMITTED / "REPLICATION.md").read_text()
    assert int(claims.reproduced.sum()) > 0
    n = int(claims.reproduced.sum())
    headline = f"**{n} of {len(claims)} claims reproduced** under the faithful reading"
    assert headline in text
    grid = table[table.set == "grid"]
    assert (grid.classification == "amplifying").sum() == 6


def test_parquet_copy_equals_the_csv(tmp_path):
    assert hillmt("sweep", "--dt", "2.5e-4", "--out", str(tmp_path), "--no-progress").returncode == 0
    pd.testing.assert_frame_equal(
        pd.read_parquet(tmp_path / "sweep_mujoco.parquet"), _read(tmp_path / "sweep_mujoco.csv")
    )
