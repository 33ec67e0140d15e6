"""The figure scripts under analysis/ draw from a small but real table set.

The fixture runs the paper grid (shortened to 0.3 s), its +10% sensitivity
runs and the five trace conditions on the MuJoCo engine, and writes them in the
layout the figure scripts read: `sweep_{engine}.csv` and `traces/{engine}_{key}.csv`.
"""

from __future__ import annotations

import importlib
import math
import pathlib

import numpy as np
import pandas as pd
import pytest

from hillmt_mj import sweep
from hillmt_mj.metrics import NAMES
from hillmt_mj.params import paper_grid
from hillmt_mj.runs import run_many

FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8")
T_END_S = 0.3
PARAM_COLUMNS = sweep.INPUT_COLUMNS
PERTURBED = {name: parameter for parameter, name in sweep.SENSITIVITY_SETS.items()}


def _script(name: str):
    return importlib.import_module(f"hillmt_mj.analysis.{name}")


def _row(run: int, set_name: str, base_run: int, result, *, change_pct: float = math.nan) -> dict:
    p = result.trace.params
    row = {"run": run, "set": set_name, "base_run": base_run}
    row.update({name: getattr(p, name) for name in PARAM_COLUMNS})
    row.update(engine="mujoco", timestep_s=result.trace.timestep_s, status="ok", error="")
    row.update(result.metrics.as_dict())
    row["mt_power_change_pct"] = change_pct
    return row


def build_tables(directory: pathlib.Path) -> pathlib.Path:
    """Write a sweep table and the five trace tables, from real runs, into `directory`."""
    grid = [p.replace(t_end_s=T_END_S) for p in paper_grid()]
    perturbed = [
        (set_name, i, p.replace(**{field: getattr(p, field) * 1.1}))
        for set_name, field in PERTURBED.items()
        for i, p in enumerate(grid)
    ]
    stiff = grid[10].replace(stiffness_N_per_m=2 * grid[10].stiffness_N_per_m)
    results = run_many(grid + [p for _, _, p in perturbed] + [stiff], engine_name="mujoco")
    base, rest = results[: len(grid)], results[len(grid) :]

    rows = [_row(i, "grid", i, r) for i, r in enumerate(base)]
    for (set_name, i, _), r in zip(perturbed, rest, strict=False):
        change = 100.0 * (r.metrics.peak_mt_power_W / base[i].metrics.peak_mt_power_W - 1.0)
        rows.append(_row(len(rows), set_name, i, r, change_pct=change))
    rows.append(_row(len(rows), "stiffness", 10, rest[-1]))
    # A failed run, which every figure must ignore.
    failed = dict(rows[0], run=len(rows), set="grid", base_run=len(rows), status="failed", error="boom")
    failed.update(dict.fromkeys(NAMES, math.nan), classification="")
    rows.append(failed)
    table = pd.DataFrame(rows)
    table.to_csv(directory / "sweep_mujoco.csv", index=False)
    # The reference table: the same numbers relabelled, to exercise --engine.
    table.assign(engine="reference").to_csv(directory / "sweep_reference.csv", index=False)

    figures = _script("common")
    (directory / "traces").mkdir(exist_ok=True)
    for key, cond in figures.TRACE_CONDITIONS.items():
        i = next(
            j
            for j, p in enumerate(grid)
            if all(math.isclose(getattr(p, k), v, rel_tol=1e-9) for k, v in cond.items())
        )
        frame = base[i].trace.to_frame()
        frame.to_csv(directory / "traces" / f"mujoco_{key}.csv", index=False)
        frame.to_csv(directory / "traces" / f"reference_{key}.csv", index=False)
    return directory


@pytest.fixture(scope="session")
def tables(tmp_path_factory):
    return build_tables(tmp_path_factory.mktemp("tables"))


def test_fixture_follows_the_contract(tables):
    table = pd.read_csv(tables / "sweep_mujoco.csv")
    assert (table["set"] == "grid").sum() == 46  # 45 ok + 1 failed
    assert set(table["set"]) == {
        "grid",
        "sensitivity_mass",
        "sensitivity_beta",
        "sensitivity_ema",
        "stiffness",
    }
    sens = table[table["set"].str.startswith("sensitivity")]
    assert np.isfinite(sens["mt_power_change_pct"]).all()
    assert table.loc[table["set"] == "grid", "mt_power_change_pct"].isna().all()


@pytest.mark.parametrize("name", FIGURES)
def test_make_writes_png_and_pdf(tables, tmp_path, name):
    paths = _script(name).make(tables, tmp_path)
    suffixes = sorted(pathlib.Path(p).suffix for p in paths)
    assert suffixes == [".pdf", ".png"]
    for p in map(pathlib.Path, paths):
        assert p.is_file() and p.parent == tmp_path
        assert p.stat().st_size > 10_000, f"{p} is suspiciously small"


def test_main_default_out_dir(tables):
    paths = _script("fig4").main(["--tables", str(tables)])
    assert {pathlib.Path(p).name for p in paths} == {"fig4.png", "fig4.pdf"}
    assert all(pathlib.Path(p).parent == tables / "figures" for p in paths)


def test_main_engine_and_out(tables, tmp_path):
    paths = _script("fig6").main(["--tables", str(tables), "--out", str(tmp_path), "--engine", "reference"])
    assert {pathlib.Path(p).name for p in paths} == {"fig6_reference.png", "fig6_reference.pdf"}
    assert all(pathlib.Path(p).is_file() for p in paths)


def test_missing_tables_fail_clearly(tmp_path):
    with pytest.raises(FileNotFoundError, match="sweep_mujoco.csv"):
        _script("fig3").make(tmp_path, tmp_path / "figures")
