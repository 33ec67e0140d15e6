"""The figure scripts under analysis/ draw from a small but real table set.

The fixture runs the paper grid (shortened to 0.3 s), its +10% sensitivity
runs and the five trace conditions on the MuJoCo engine, and writes them in the
layout the figure scripts read: `sweep_{engine}.csv` and `traces/{engine}_{key}.csv`.
"""

from __future__ import annotations

import importlib
import math
import pathlib

import matplotlib.colors
import numpy as np
import pandas as pd
import pytest

from hillmt_mj.analysis import common
from hillmt_mj.params import paper_grid
from hillmt_mj.physics import muscle
from hillmt_mj.sim.metrics import NAMES
from hillmt_mj.sim.runs import run_many
from hillmt_mj.sweeps import sweep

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
    assert sorted(pathlib.Path(p).suffix for p in paths) == [".pdf", ".png"]
    for p in map(pathlib.Path, paths):
        assert p.is_file() and p.parent == tmp_path
        assert (
            p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
            if p.suffix == ".png"
            else p.read_bytes()[:5] == b"%PDF-"
        )


# ---------------------------------------------------------------------------------------------
# What is drawn: the data read back from the matplotlib artists equals the tables'.


def _grid_rows(tables) -> pd.DataFrame:
    table = pd.read_csv(tables / "sweep_mujoco.csv")
    return table[(table["set"] == "grid") & (table["status"] == "ok")]


def _pick(rows: pd.DataFrame, **cond) -> pd.DataFrame:
    mask = np.ones(len(rows), dtype=bool)
    for name, value in cond.items():
        mask &= np.isclose(rows[name].to_numpy(dtype=float), value, rtol=1e-9)
    return rows[mask]


def _lines(ax, label: str) -> list:
    return [line for line in ax.get_lines() if line.get_label() == label]


def _line(ax, label: str):
    (line,) = _lines(ax, label)
    return line


def _filled(ax, label: str) -> np.ndarray:
    """The (x, y) edge of a fill_between against zero: its vertices after the first, one per sample."""
    (fill,) = [c for c in ax.collections if c.get_label() == label]
    vertices = fill.get_paths()[0].vertices
    n = (len(vertices) - 3) // 2
    return vertices[1 : n + 1]


def _assert_xy(line, x, y) -> None:
    np.testing.assert_allclose(line.get_xydata(), np.column_stack([x, y]), rtol=1e-12, atol=0.0)


def _panel(fig, title_start: str):
    (ax,) = [a for a in fig.axes if a.get_title(loc="left").startswith(title_start)]
    return ax


def _trace(tables, key: str) -> pd.DataFrame:
    return pd.read_csv(tables / "traces" / f"mujoco_{key}.csv")


def _sweep(tables) -> pd.DataFrame:
    """The whole sweep table, its failed run included: draw() must leave that out itself."""
    return pd.read_csv(tables / "sweep_mujoco.csv")


def _condition(key: str) -> dict:
    m, beta, ema = common.FIGURE_RUNS[key]
    return {"mass_kg": m, "beta_kg_per_m": beta, "ema": ema}


def test_fig2_draws_the_xenopus_trace(tables):
    fig = _script("fig2").draw(_trace(tables, "fig2"))
    frame, t_ms = _trace(tables, "fig2"), _trace(tables, "fig2")["time_s"] * 1e3
    a, b, c, d = (_panel(fig, letter) for letter in "ABCD")
    _assert_xy(_line(a, "excitation"), t_ms, frame["excitation"])
    _assert_xy(_line(a, "activation"), t_ms, frame["activation"])
    _assert_xy(_line(b, "CE force (= MT force)"), t_ms, frame["mt_force_N"])
    see = [line for ax in fig.axes for line in _lines(ax, "SEE displacement")]
    _assert_xy(see[0], t_ms, frame["see_length_m"] * 1e3)
    _assert_xy(_line(c, "CE"), t_ms, frame["ce_length_m"] * 1e3)
    _assert_xy(_line(c, "MT"), t_ms, frame["mt_length_m"] * 1e3)
    load = [line for ax in fig.axes for line in _lines(ax, "load (right axis)")]
    _assert_xy(load[0], t_ms, frame["load_position_m"] * 1e3)
    _assert_xy(_line(d, "CE"), t_ms, frame["ce_velocity_m_per_s"] * 1e3)
    _assert_xy(_line(d, "MT"), t_ms, frame["mt_velocity_m_per_s"] * 1e3)
    np.testing.assert_allclose(
        _filled(d, "SEE"), np.column_stack([t_ms, frame["see_velocity_m_per_s"] * 1e3])
    )
    # The run drawn is the Xenopus condition's: its drawn peak force is that grid row's.
    (row,) = _pick(_grid_rows(tables), **_condition("fig2")).itertuples()
    assert _line(b, "CE force (= MT force)").get_ydata().max() == pytest.approx(row.peak_force_N, rel=1e-12)


def test_fig3_draws_peak_force_of_every_grid_point(tables):
    fig = _script("fig3").draw(_sweep(tables))
    rows = _grid_rows(tables)
    for letter, mass in zip("ABC", (0.3e-3, 3e-3, 30e-3), strict=True):
        ax = _panel(fig, f"({letter})")
        assert f"{mass * 1e3:g} g" in ax.get_title(loc="left")
        for ema in (0.1, 0.05, 0.025):
            series = _pick(rows, mass_kg=mass, ema=ema).sort_values("beta_kg_per_m")
            assert len(series) == 5
            _assert_xy(_line(ax, f"EMA = {ema:g}"), series["beta_kg_per_m"], series["peak_force_N"])


def test_fig4_draws_every_power_and_marks_the_right_runs(tables):
    fig = _script("fig4").draw(_sweep(tables))
    rows = _grid_rows(tables)
    lowest = rows.loc[rows["peak_mt_power_W"].idxmin()]
    highest = rows.loc[rows["peak_mt_power_W"].idxmax()]
    limit_mW = 1e3 * muscle.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)[0]
    xenopus = _condition("fig2")
    for i, mass in enumerate((0.3e-3, 3e-3, 30e-3)):
        for k, column in enumerate(("peak_mt_power_W", "peak_ce_power_W", "peak_see_power_W")):
            ax = _panel(fig, f"{'ABC'[i]}{k + 1}")
            for ema in (0.1, 0.05, 0.025):
                series = _pick(rows, mass_kg=mass, ema=ema).sort_values("beta_kg_per_m")
                _assert_xy(_line(ax, f"EMA = {ema:g}"), series["beta_kg_per_m"], series[column] * 1e3)
            assert _line(ax, "CE power limit").get_ydata()[0] == pytest.approx(limit_mW, rel=1e-9)
            boxes = _lines(ax, "Xenopus condition")
            if np.isclose(mass, xenopus["mass_kg"]):
                (row,) = _pick(rows, **xenopus).itertuples()
                _assert_xy(boxes[0], [xenopus["beta_kg_per_m"]], [getattr(row, column) * 1e3])
            else:
                assert boxes == []
            for label, marked in (("lowest MT power", lowest), ("highest MT power", highest)):
                circles = _lines(ax, label)
                if k == 0 and np.isclose(marked["mass_kg"], mass):
                    _assert_xy(circles[0], [marked["beta_kg_per_m"]], [marked["peak_mt_power_W"] * 1e3])
                else:
                    assert circles == []


@pytest.mark.parametrize(("name", "keys"), [("fig5", ("fig5a", "fig5b")), ("fig6", ("fig6a", "fig6b"))])
def test_figs_5_and_6_draw_the_named_runs_traces(tables, name, keys):
    traces = {key: _trace(tables, key) for key in keys}
    fig = _script(name).draw(traces, _sweep(tables)) if name == "fig6" else _script(name).draw(traces)
    rows = _grid_rows(tables)
    limit_mW = 1e3 * muscle.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)[0]
    for c, key in enumerate(keys):
        frame = _trace(tables, key)
        t_ms = frame["time_s"] * 1e3
        force, velocity, power = (fig.axes[r * len(keys) + c] for r in range(3))
        _assert_xy(_line(force, "total = EMA × MT force"), t_ms, frame["load_force_N"])
        _assert_xy(_line(force, "inertial m a"), t_ms, frame["inertial_force_N"])
        np.testing.assert_allclose(
            _filled(force, "drag β v²"), np.column_stack([t_ms, frame["drag_force_N"]])
        )
        _assert_xy(_line(velocity, "MT"), t_ms, frame["mt_velocity_m_per_s"] * 1e3)
        _assert_xy(_line(velocity, "CE"), t_ms, frame["ce_velocity_m_per_s"] * 1e3)
        np.testing.assert_allclose(
            _filled(velocity, "SEE"), np.column_stack([t_ms, frame["see_velocity_m_per_s"] * 1e3])
        )
        _assert_xy(_line(power, "MT"), t_ms, frame["mt_power_W"] * 1e3)
        _assert_xy(_line(power, "CE"), t_ms, frame["ce_power_W"] * 1e3)
        np.testing.assert_allclose(
            _filled(power, "drag"), np.column_stack([t_ms, frame["drag_power_W"] * 1e3])
        )
        np.testing.assert_allclose(_filled(power, "SEE"), np.column_stack([t_ms, frame["see_power_W"] * 1e3]))
        limits = _lines(power, "CE power limit")
        if name == "fig6":
            assert limits[0].get_ydata()[0] == pytest.approx(limit_mW, rel=1e-9)
        else:
            assert limits == []
        # The run drawn is the named condition's: its drawn peak MT power is that grid row's.
        (row,) = _pick(rows, **_condition(key)).itertuples()
        assert _line(power, "MT").get_ydata().max() == pytest.approx(1e3 * row.peak_mt_power_W, rel=1e-12)


def test_fig7_bars_are_the_sensitivity_changes_at_their_grid_points(tables):
    script = _script("fig7")
    fig = script.draw(_sweep(tables))
    table = pd.read_csv(tables / "sweep_mujoco.csv")
    rows = _grid_rows(tables).set_index("run")
    positions = script._layout(sorted(rows["beta_kg_per_m"].unique()), sorted(rows["ema"].unique())[::-1])
    colours = {matplotlib.colors.to_rgba(c): s for s, (_, c) in _script("common").SENSITIVITY_SETS.items()}
    for letter, mass in zip("ABC", (0.3e-3, 3e-3, 30e-3), strict=True):
        ax = _panel(fig, f"({letter})")
        drawn = {}
        for bar in ax.patches:
            set_name = colours[bar.get_facecolor()]
            offset = list(colours.values()).index(set_name) - 1
            drawn[(set_name, round(bar.get_x() + bar.get_width() / 2 - offset * script.BAR_W, 9))] = (
                bar.get_height()
            )
        expected = {}
        for set_name in colours.values():
            sens = table[(table["set"] == set_name) & (table["status"] == "ok")]
            for _, s in sens.iterrows():
                base = rows.loc[s["base_run"]]
                if np.isclose(base["mass_kg"], mass):
                    x = positions[(base["beta_kg_per_m"], base["ema"])]
                    expected[(set_name, round(x, 9))] = s["mt_power_change_pct"]
        assert len(expected) == 45
        assert drawn.keys() == expected.keys()
        for key, height in expected.items():
            assert drawn[key] == pytest.approx(height, rel=1e-12), key


def test_fig8_draws_every_series_and_rings_the_amplifying_runs(tables):
    common = _script("common")
    fig = _script("fig8").draw(_sweep(tables))
    rows = _grid_rows(tables)
    amplifying = rows[rows["classification"] == "amplifying"]
    assert len(amplifying) > 0
    panels = (("A", "peak_see_power_W", 1e3), ("B", "peak_mt_power_W", 1e3), ("C", "recoil_onset_s", 1e3))
    for letter, column, scale in panels:
        ax = _panel(fig, f"({letter})")
        lines = ax.get_lines()
        k = 0
        for mass in (0.3e-3, 3e-3, 30e-3):
            for ema in (0.1, 0.05, 0.025):
                series = _pick(rows, mass_kg=mass, ema=ema).sort_values("beta_kg_per_m")
                line = lines[k]
                assert line.get_color() == common.mass_color(mass)
                assert line.get_linewidth() == common.ema_line(ema)["linewidth"]
                _assert_xy(line, series["peak_elastic_energy_J"] * 1e3, series[column] * scale)
                k += 1
        rings = lines[k]
        assert rings.get_linestyle() == "None"
        _assert_xy(rings, amplifying["peak_elastic_energy_J"] * 1e3, amplifying[column] * scale)
    limit_mW = 1e3 * muscle.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)[0]
    assert _line(_panel(fig, "(B)"), "CE power limit").get_ydata()[0] == pytest.approx(limit_mW, rel=1e-9)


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
