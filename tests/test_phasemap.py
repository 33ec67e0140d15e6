"""`hillmt phasemap`: the claim check, the inertial-only search, the figure, the committed run."""

import math
import pathlib

import numpy as np
import pandas as pd
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.contour import ContourSet

from hillmt_mj.analysis import phasemap as figure
from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep, reference
from hillmt_mj.sim.metrics import summarize
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies import phasemap
from tests.helpers import hillmt

COMMITTED = pathlib.Path(__file__).resolve().parents[1] / "docs" / "extensions" / "phasemap"


def _row(mass, beta, ema, amp, ratio, cls, *, set_="grid", status="ok"):
    return {
        "run": 0,
        "set": set_,
        "base_run": 0,
        "mass_kg": mass,
        "beta_kg_per_m": beta,
        "ema": ema,
        "timestep_s": 2.5e-4,
        "status": status,
        "amplification": amp,
        "inertial_drag_ratio": ratio,
        "classification": cls,
    }


def _synthetic():
    """A 2 x 3 map at one EMA, one failed point, and three inertial-only runs."""
    rows = [
        _row(1e-3, 1e-3, 0.1, 1.10, 1.2, "amplifying"),  # amplifies below the threshold
        _row(1e-3, 1e-2, 0.1, 0.90, 0.4, "between"),
        _row(1e-3, 1e-1, 0.1, 0.30, 0.1, "attenuating"),
        _row(1e-2, 1e-3, 0.1, 1.05, 8.0, "amplifying"),
        _row(1e-2, 1e-2, 0.1, 0.95, 2.0, "between"),  # above the threshold, not amplifying
        _row(1e-2, 1e-1, 0.1, math.nan, math.nan, "", status="failed"),
        _row(1e-3, 1e-9, 0.1, 1.15, 1e7, "amplifying", set_=phasemap.INERTIAL_SET),
        _row(1e-2, 1e-9, 0.1, 1.18, 1e8, "amplifying", set_=phasemap.INERTIAL_SET),
        _row(1e-2, 1e-9, 0.05, 1.16, 1e7, "amplifying", set_=phasemap.INERTIAL_SET),
    ]
    return pd.DataFrame(rows)


def test_claim_check_counts_violations_by_hand():
    check = phasemap.check_claim(_synthetic())
    assert (check.runs, check.failed, check.amplifying) == (6, 1, 2)
    assert not check.holds
    assert [(p.mass_kg, p.beta_kg_per_m) for p in check.violations] == [(1e-3, 1e-3)]
    assert check.smallest.inertial_drag_ratio == 1.2
    assert check.per_ema == {0.1: (2, 1)}
    assert check.above_not_amplifying == 1  # the 2.0 run; the failed one is not counted


def test_claim_holds_when_every_amplifying_run_is_above_the_threshold():
    table = _synthetic()
    assert phasemap.check_claim(table, threshold=1.0).holds
    text = phasemap.report(
        table.assign(inertial_drag_ratio=table["inertial_drag_ratio"] * 2), engine="x", figures=[]
    )
    assert "**It holds**" in text and "2.4" in text  # the smallest ratio, doubled


def test_inertial_only_search_and_its_edge():
    best = phasemap.inertial_only(_synthetic())
    assert best.best.amplification == 1.18 and best.best.mass_kg == 1e-2 and best.best.ema == 0.1
    # m/EMA^2 spans 0.1 (1 g at 0.1) to 4 kg (10 g at 0.05); the best, 1 kg, is inside.
    assert best.span_kg == pytest.approx((0.1, 4.0))
    assert not best.at_edge
    assert best.per_ema[0.05].amplification == 1.16
    edge = phasemap.inertial_only(_synthetic().drop(index=8))
    assert edge.at_edge  # now 1 kg is the largest m/EMA^2 searched


def test_report_numbers_come_from_the_table():
    text = phasemap.report(_synthetic(), engine="mujoco", figures=["phase_ema0.1.png"])
    assert "**It fails** at 1 of the 2 amplifying runs" in text
    assert "**1.1800**" in text and "15.7% below it" in text  # 1.18 / 1.4 - 1
    assert "docs/extensions/EXTENSIONS.md" in text
    # with drag the best is 1.10; without, 1.18: 0.08 of the 0.30 gap to 1.4
    assert "raises it by 0.0800 (27% of the gap to 1.4)" in text and "explains little" in text
    assert "largest amplification among the failures is 1.1000" in text


def test_figure_draws_the_table():
    fig = figure.draw(_synthetic(), ema=0.1)
    ax_a, ax_b = (ax for ax in fig.axes if ax.get_xlabel())
    (amp,) = [c for c in ax_a.collections if isinstance(c, QuadMesh)]
    (cls,) = [c for c in ax_b.collections if isinstance(c, QuadMesh)]
    # rows: beta 1e-3, 1e-2, 1e-1; columns: mass 1 g, 10 g; the failed point is masked.
    want = np.ma.masked_invalid([[1.10, 1.05], [0.90, 0.95], [0.30, np.nan]])
    got = amp.get_array().reshape(3, 2)
    assert np.array_equal(got.mask, want.mask)
    assert np.allclose(got.compressed(), want.compressed(), rtol=0, atol=0)
    codes = cls.get_array().reshape(3, 2)
    assert codes.compressed().tolist() == [2, 2, 1, 1, 0]
    # cell centres (geometric midpoints of the edges) are the table's masses (g) and betas
    xy = amp.get_coordinates()
    centres_x = np.sqrt(xy[0, 1:, 0] * xy[0, :-1, 0])
    centres_y = np.sqrt(xy[1:, 0, 1] * xy[:-1, 0, 1])
    assert np.allclose(centres_x, [1.0, 10.0]) and np.allclose(centres_y, [1e-3, 1e-2, 1e-1])
    for ax in (ax_a, ax_b):
        levels = [list(c.levels) for c in ax.collections if isinstance(c, ContourSet)]
        assert [math.log10(1.5)] in levels
    assert [1.0] in [list(c.levels) for c in ax_a.collections if isinstance(c, ContourSet)]


def test_figure_draws_what_the_study_passes_in():
    # The figure imports no study: the study passes its set and threshold, and the
    # command line's defaults are the study's.
    assert (figure.DEFAULT_MAP_SET, figure.DEFAULT_RATIO_THRESHOLD) == (
        phasemap.MAP_SET,
        phasemap.PAPER_RATIO_THRESHOLD,
    )
    table = _synthetic().replace({"set": {"grid": "other"}})
    fig = figure.draw(table, ema=0.1, map_set="other", ratio_threshold=3.0)
    ax_a = next(ax for ax in fig.axes if ax.get_xlabel())
    assert [math.log10(3.0)] in [list(c.levels) for c in ax_a.collections if isinstance(c, ContourSet)]
    assert figure.emas(table, map_set="other") == [0.1] and figure.emas(table) == []


def test_grid_spans_the_papers_range_and_refuses_bad_input():
    values = phasemap.grid_values()
    assert len(values["mass_kg"]) == len(values["beta_kg_per_m"]) == 60
    assert values["mass_kg"][0] == pytest.approx(0.3e-3) and values["mass_kg"][-1] == pytest.approx(30e-3)
    assert values["beta_kg_per_m"][0] == pytest.approx(2.5e-4) and values["beta_kg_per_m"][
        -1
    ] == pytest.approx(2.5)
    jobs = phasemap.jobs(phasemap.grid_values(resolution=3, emas=[0.1, 0.05]))
    assert len(jobs) == 3 * 3 * 2 + 3 * 2 and [j.run for j in jobs] == list(range(len(jobs)))
    assert {j.params.beta_kg_per_m for j in jobs if j.set == phasemap.INERTIAL_SET} == {1e-9}
    with pytest.raises(ValueError, match="resolution"):
        phasemap.grid_values(resolution=1)


def test_without_drag_only_mass_over_ema_squared_matters():
    """Physics: with beta -> 0, m x'' = F EMA and x_MT = EMA x give (m / EMA^2) x_MT'' = F."""
    beta = phasemap.INERTIAL_ONLY_BETA_KG_PER_M
    a = summarize(derive(reference.simulate(Params(mass_kg=3e-3, beta_kg_per_m=beta, ema=0.05))))
    b = summarize(derive(reference.simulate(Params(mass_kg=12e-3, beta_kg_per_m=beta, ema=0.1))))
    assert a.amplification == pytest.approx(b.amplification, rel=1e-6)
    assert a.peak_force_N == pytest.approx(b.peak_force_N, rel=1e-6)


# ---------------------------------------------------------------------------------------------
# The committed run (docs/extensions/phasemap).


def _committed_table():
    return pd.read_csv(COMMITTED / "sweep_mujoco.csv", keep_default_na=False, na_values=[""])


def test_committed_report_is_what_the_code_makes_of_the_committed_table():
    table = _committed_table()
    figures = sorted(p.name for p in COMMITTED.glob("phase_*"))
    text = (COMMITTED / phasemap.REPORT).read_text()
    assert text == phasemap.report(table, engine="mujoco", figures=_figure_order(table))
    assert set(_figure_order(table)) == set(figures)


def _figure_order(table, engine="mujoco"):
    suffix = "" if engine == "mujoco" else f"_{engine}"
    return [f"{figure.name(e)}{suffix}.{x}" for e in figure.emas(table) for x in ("png", "pdf")]


def test_committed_table_is_the_default_map():
    table = _committed_table()
    grid = table[table["set"] == phasemap.MAP_SET]
    want = phasemap.grid_values()
    for column in ("mass_kg", "beta_kg_per_m", "ema"):
        assert np.allclose(sorted(grid[column].unique()), sorted(want[column]), rtol=1e-12)
    assert len(grid) == 60 * 60 * 3
    inert = table[table["set"] == phasemap.INERTIAL_SET]
    assert len(inert) == 60 * 3 and set(inert["beta_kg_per_m"]) == {phasemap.INERTIAL_ONLY_BETA_KG_PER_M}
    assert (table["status"] == "ok").all()


def test_committed_rows_are_what_the_engine_gives_now():
    """Re-run the map's least-ratio amplifying run, the inertial-only best and two others."""
    table = _committed_table()
    check, inert = phasemap.check_claim(table), phasemap.inertial_only(table)
    picks = [check.smallest, inert.best]
    rows = []
    for p in picks:
        at = np.isclose(table["mass_kg"], p.mass_kg, rtol=1e-12) & np.isclose(
            table["beta_kg_per_m"], p.beta_kg_per_m, rtol=1e-12
        )
        rows.append(table[at & np.isclose(table["ema"], p.ema)].iloc[0])
    rows += [table.iloc[123], table.iloc[7777]]
    dt = float(rows[0]["timestep_s"])
    conditions = [Params(mass_kg=r["mass_kg"], beta_kg_per_m=r["beta_kg_per_m"], ema=r["ema"]) for r in rows]
    states = mjstep.simulate(conditions, timestep_s=dt, warn_unvalidated=False)
    for r, s in zip(rows, states, strict=True):
        m = summarize(derive(s))
        assert m.amplification == pytest.approx(float(r["amplification"]), rel=1e-9)
        assert m.inertial_drag_ratio == pytest.approx(float(r["inertial_drag_ratio"]), rel=1e-9)
        assert m.classification == r["classification"]


# ---------------------------------------------------------------------------------------------
# The console script.


@pytest.mark.parametrize(
    "args, message",
    [
        (["--resolution", "1"], "--resolution must be >= 2"),
        (["--resolution", "x"], "--resolution must be a whole number"),
        (["--ema", "0"], "--ema must be in (0, 1]"),
        (["--ema", "1.5"], "--ema must be in (0, 1]"),
        (["--ema", "0.1", "0.1"], "--ema must not repeat"),
        (["--engine", "bullet"], "--engine must be one of"),
    ],
)
def test_bad_input_is_one_line_and_status_2(tmp_path, args, message):
    out = hillmt("phasemap", "--out", str(tmp_path / "o"), *args)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and message in out.stderr, out.stderr
    assert not (tmp_path / "o" / "sweep_mujoco.csv").exists()


@pytest.mark.slow
def test_cli_writes_table_figures_and_report(tmp_path):
    out = hillmt(
        "phasemap", "--out", str(tmp_path), "--resolution", "3", "--ema", "0.1", "0.025", "--no-progress"
    )
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(tmp_path / "sweep_mujoco.csv", keep_default_na=False, na_values=[""])
    assert len(table) == 3 * 3 * 2 + 3 * 2
    for ema in ("0.1", "0.025"):
        assert (tmp_path / f"phase_ema{ema}.png").stat().st_size > 0
    text = (tmp_path / "PHASEMAP.md").read_text()
    assert text == phasemap.report(table, engine="mujoco", figures=_figure_order(table))


def test_cli_on_the_reference_at_a_given_step(tmp_path):
    out = hillmt(
        "phasemap",
        "--out",
        str(tmp_path),
        "--resolution",
        "2",
        "--ema",
        "0.05",
        "--engine",
        "reference",
        "--dt",
        "2.5e-4",
        "--no-progress",
    )
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(tmp_path / "sweep_reference.csv", keep_default_na=False, na_values=[""])
    assert len(table) == 2 * 2 + 2 and set(table["timestep_s"]) == {2.5e-4}
    assert (tmp_path / "phase_ema0.05_reference.png").stat().st_size > 0
    text = (tmp_path / "PHASEMAP.md").read_text()
    assert text == phasemap.report(table, engine="reference", figures=_figure_order(table, "reference"))
