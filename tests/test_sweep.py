"""Sweeps through the real console script, grid files, and the claims report."""

import json
import pathlib
import shutil

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.analysis import common
from hillmt_mj.model import files
from hillmt_mj.sim.metrics import AGREEMENT_RTOL, NAMES
from hillmt_mj.studies.check import against, compare
from hillmt_mj.studies.replication import inconsistency, replicate, report, sampling
from hillmt_mj.sweeps import provenance, sweep
from hillmt_mj.sweeps.folder import SweepFolder, read_table
from tests.helpers import ENERGY, as_committed_before_energy, cells_as_committed_before_energy, hillmt

#: The sensitivity runs' derived column, 100 (a/b - 1) of two peak MT powers (%).
POWER_CHANGE = "mt_power_change_pct"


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
RUN_SPECIFIC = ("git_commit", "git_dirty", "command", "table_sha256", "timestep_choice_source")
#: The replication's tables of the MuJoCo engine alone: deterministic, the same bytes anywhere.
ENGINE_TABLES = ("sweep_mujoco.csv", "sweep_mujoco_10ms.csv", "sampling_readings.csv", "power_force.csv")
#: Where metadata.json holds errors scaled against the reference (the timestep choice's).
SCALED_ERRORS = ("worst_scaled_error", "tried")


def _without_provenance(meta):
    kept = {k: v for k, v in meta.items() if k not in RUN_SPECIFIC}
    kept["sweeps"] = {
        name: {k: v for k, v in entry.items() if k not in RUN_SPECIFIC}
        for name, entry in meta["sweeps"].items()
    }
    return kept


def _same_metadata(made, committed, *, noise, where="metadata.json"):
    """Equal, but for the scaled errors, which may differ by `noise` (the reference's, carried through)."""
    assert type(made) is type(committed), (where, made, committed)
    if isinstance(committed, dict):
        assert sorted(made) == sorted(committed), (where, sorted(made), sorted(committed))
        for key in committed:
            if key in SCALED_ERRORS:
                _same_scaled(made[key], committed[key], noise=noise, where=f"{where}.{key}")
            else:
                _same_metadata(made[key], committed[key], noise=noise, where=f"{where}.{key}")
    elif isinstance(committed, list):
        assert len(made) == len(committed), (where, made, committed)
        for i, (a, b) in enumerate(zip(made, committed, strict=True)):
            _same_metadata(a, b, noise=noise, where=f"{where}[{i}]")
    else:
        assert made == committed, (where, made, committed)


def _same_scaled(made, committed, *, noise, where):
    if isinstance(committed, list):  # "tried": [step (s), its worst scaled error], each step exact
        assert len(made) == len(committed), (where, made, committed)
        for (step, error), (step0, error0) in zip(made, committed, strict=True):
            assert step == step0, (where, made, committed)
            assert abs(error - error0) <= noise, (where, error, error0, noise)
    else:
        assert abs(made - committed) <= noise, (where, made, committed, noise)


def _cells_as_committed(made_path, committed_path) -> bool:
    """The made table is the committed one, byte for byte.

    A table committed before the energy balance (issue 40) lacks `energy_residual_1`: the made
    one's column is checked against the tolerance instead, and the rest compared cell for cell.
    """
    made, committed = made_path.read_text(), committed_path.read_text()
    if ENERGY in committed.partition("\n")[0].split(","):
        return made == committed  # a table with the column: byte for byte
    made_cells, committed_cells = cells_as_committed_before_energy(made, committed)
    return made_cells == committed_cells


def _assert_reference_tables_agree(made, committed, tolerance):
    """Each metric within the reference's own tolerance (`against`'s, floors scaled alike), all else equal.

    A committed table without `energy_residual_1` (made before issue 40): the made one's is checked
    against the energy tolerance and left out.
    """
    floors = against.reference_floors(tolerance)
    inexact = [n for n in NAMES if pd.api.types.is_numeric_dtype(committed[n])]
    made = as_committed_before_energy(made, committed)
    assert list(made.columns) == list(committed.columns)
    rest = [c for c in committed.columns if c not in inexact and c != POWER_CHANGE]
    pd.testing.assert_frame_equal(made[rest], committed[rest], check_exact=True)
    worst = {}
    for n in inexact:
        pairs = [
            (a, b) for a, b in zip(made[n], committed[n], strict=True) if not (np.isnan(a) and np.isnan(b))
        ]
        worst[n] = max(compare.scaled(a, b, rtol=tolerance, floor=floors.get(n, 0.0)) for a, b in pairs)
    if POWER_CHANGE in committed:
        # 100 (a/b - 1) of two metrics each within the tolerance: within 2 tolerance (100 + |change|).
        pairs = [(a, b) for a, b in zip(made[POWER_CHANGE], committed[POWER_CHANGE], strict=True) if b == b]
        assert all(a == a for a, _ in pairs)
        worst[POWER_CHANGE] = max(abs(a - b) / (2 * tolerance * (100 + abs(b))) for a, b in pairs)
    assert max(worst.values()) <= 1.0, worst


@pytest.mark.slow
def test_committed_replication_is_what_the_code_produces(tmp_path):
    """The committed replication against a fresh one, as a user would compare them on another machine.

    The engine's tables are the same bytes. The reference's (LSODA) agree to its
    own tolerance: another machine's round-off changes its steps. The report and
    claims.csv are what the code writes from the committed tables. metadata.json
    is the same but for provenance and the reference's noise in the timestep
    choice's scaled errors.
    """
    out = hillmt("replicate", "--out", str(tmp_path), "--no-progress")
    assert out.returncode == 0, out.stderr
    for name in ENGINE_TABLES:
        assert _cells_as_committed(tmp_path / name, COMMITTED / name), name
    made, committed = (json.loads((d / "metadata.json").read_text()) for d in (tmp_path, COMMITTED))
    tolerance = against.reference_tolerance(committed)
    tables = SweepFolder(COMMITTED)
    reference_table = tables.read_table("reference")
    _assert_reference_tables_agree(SweepFolder(tmp_path).read_table("reference"), reference_table, tolerance)
    # A scaled error is a difference over AGREEMENT_RTOL x the reference's value.
    noise = tolerance / AGREEMENT_RTOL
    _same_metadata(_without_provenance(made), _without_provenance(committed), noise=noise)

    engine_table, second = tables.read_table("mujoco"), tables.read_table(sampling.SECOND_TABLE)
    claims = replicate.claims_csv(engine_table, reference_table, second)
    assert claims == (COMMITTED / replicate.CLAIMS_CSV).read_text()
    figures = [str(p) for n in replicate.FIGURES for p in sorted((COMMITTED / "figures").glob(f"{n}.*"))]
    text = replicate.render(
        engine_table,
        reference_table,
        figures,
        sampled_table=second,
        by_reading=sampling.read_readings(COMMITTED / sampling.READINGS_CSV),
        power_force=read_table(COMMITTED / inconsistency.POWER_FORCE_CSV),
    )
    assert text == (COMMITTED / "REPLICATION.md").read_text()
    for png in (COMMITTED / "figures").glob("*.png"):
        assert (tmp_path / "figures" / png.name).stat().st_size > 10_000


def test_committed_metadata_holds_no_path_of_the_machine_that_made_it():
    docs = COMMITTED.parent
    found = sorted(docs.rglob("metadata.json"))
    assert len(found) >= 3
    for path in found:
        meta = json.loads(path.read_text())
        assert meta["mjcf"] == provenance.PACKAGE_MODEL, path
        for value in _strings(meta):
            assert not pathlib.PurePosixPath(value).is_absolute(), (path, value)
            assert not pathlib.PureWindowsPath(value).is_absolute(), (path, value)


def _strings(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from _strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v)
    elif isinstance(value, str):
        yield value


def test_a_model_of_the_users_is_named_relative_to_the_folder(tmp_path):
    models = tmp_path / "models"
    shutil.copytree(files.MJCF_DIR, models, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    out = tmp_path / "runs" / "mine"
    args = ("--model", str(models / "hillmt.xml"), "--dt", "2.5e-4", "--out", str(out), "--no-progress")
    done = hillmt("sweep", "--grid", str(_one_point(tmp_path)), *args)
    assert done.returncode == 0, done.stderr
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["mjcf"] == "../../models/hillmt.xml"
    assert (out / meta["mjcf"]).resolve() == (models / "hillmt.xml").resolve()
    assert (
        provenance.model_name(None, out)
        == provenance.model_name(files.MODEL_XML, out)
        == "hillmt_mj.mjcf/hillmt.xml"
    )


def _one_point(tmp_path):
    grid = tmp_path / "one.toml"
    grid.write_text("[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    return grid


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
