"""The frog's period sweep (docs/frog/periods.csv): its definitions, its figure, the periods served."""

from __future__ import annotations

import math
import os
import pathlib
import shutil
import subprocess

import pandas as pd
import pytest

from hillmt_mj.studies.frog import anatomy, frog, outputs, period_study
from tests.helpers import HILLMT

ROOT = pathlib.Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "docs" / "frog"


@pytest.fixture(scope="module")
def table():
    return period_study.read(COMMITTED)


def test_the_committed_sweep_has_a_row_per_period(table):
    assert tuple(table["period_s"]) == period_study.PERIODS_S
    assert (table["strokes"] == period_study.STROKES).all()
    assert (table["steady_strokes"] == period_study.STEADY_STROKES).all()
    assert math.isclose(period_study.PERIODS_S[0], 0.23) and math.isclose(period_study.PERIODS_S[-1], 0.76)
    for period_s in period_study.PERIODS_S:  # each a whole number of the frog's steps
        frog.Frog(period_s=period_s)


def test_the_served_range_is_what_the_committed_table_shows(table):
    """Every swept period inside SERVED_PERIODS_S swims, every one outside does not."""
    lo, hi = period_study.SERVED_PERIODS_S
    shown = period_study.served(table, default_s=anatomy.PERIOD_S)
    assert shown == (lo, hi), f"the table shows {shown}: set period_study.SERVED_PERIODS_S to it"
    assert lo <= anatomy.PERIOD_S <= hi
    for r in table.itertuples():
        assert (lo - 1e-9 <= r.period_s <= hi + 1e-9) == r.swims, r.period_s


def test_the_committed_rows_keep_their_definitions(table):
    for r in table.itertuples():
        assert pd.isna(r.first_backward_stroke) == r.every_stroke_forward, r.period_s
        if not r.every_stroke_forward:
            assert r.swims == (r.first_backward_stroke == 1), r.period_s
        assert r.steady == (abs(r.stroke_length_change) <= period_study.STEADY_TOLERANCE), r.period_s
        assert math.isclose(r.mean_speed_m_per_s, r.steady_stroke_length_m / r.period_s, rel_tol=1e-8)
        if r.steady_stroke_length_m > 0:
            cost = r.positive_ce_work_J / (
                period_study.FROG_MASS_KG * r.steady_stroke_length_m * r.steady_strokes
            )
            assert math.isclose(r.cost_of_transport_J_per_kg_m, cost, rel_tol=1e-8), r.period_s


def _stroke(k: int, displacement_m: float, impulse_N_s: float, period_s: float = 0.4) -> dict:
    return {
        "start_s": k * period_s,
        "end_s": (k + 1) * period_s,
        "displacement_m": displacement_m,
        "peak_speed_m_per_s": 0.1 * (k + 1),
        "thrust_impulse_N_s": impulse_N_s,
    }


class _Swim:
    frog = frog.Frog(period_s=0.4, strokes=4)


def test_a_coasting_stroke_does_not_move_the_body_forward(monkeypatch):
    """Drag of beta v^2 never stops a coasting body: a stroke with no net thrust does not count."""
    strokes = [_stroke(0, 0.1, 0.02), _stroke(1, 0.05, 1e-3)]
    strokes += [_stroke(2, 0.04, -1e-5), _stroke(3, 0.039, -1e-5)]  # coasting
    monkeypatch.setattr(outputs, "strokes", lambda swim: strokes)
    monkeypatch.setattr(period_study, "positive_ce_work_J", lambda swim, start, end: 0.06)
    row = period_study.row(_Swim())
    assert (row["every_stroke_forward"], row["swims"], row["first_backward_stroke"]) == (False, False, 3)
    assert row["steady_stroke_length_m"] == pytest.approx(0.0395)
    assert row["stroke_length_change"] == pytest.approx(-0.025) and row["steady"]
    assert row["mean_speed_m_per_s"] == pytest.approx(0.079 / 0.8)
    assert row["peak_speed_m_per_s"] == pytest.approx(0.4)
    assert row["cost_of_transport_J_per_kg_m"] == pytest.approx(0.06 / (0.030 * 0.079))
    assert row["min_thrust_impulse_after_first_N_s"] == -1e-5

    strokes[2], strokes[3] = _stroke(2, 0.06, 1e-3), _stroke(3, 0.07, 1e-3)
    strokes[0] = _stroke(0, -0.01, -1e-3)  # a first stroke that goes backwards does not stop a swimmer
    row = period_study.row(_Swim())
    assert (row["every_stroke_forward"], row["swims"], row["first_backward_stroke"]) == (False, True, 1)
    assert not row["steady"]  # 0.07 is 17% longer than 0.06


def test_the_figure_and_section_are_drawn_from_the_table_alone(tmp_path, monkeypatch):
    def no_simulation(*args, **kwargs):
        raise AssertionError("a figure simulated")

    monkeypatch.setattr(frog, "simulate", no_simulation)
    shutil.copy(COMMITTED / period_study.TABLE, tmp_path / period_study.TABLE)
    written = period_study.draw(tmp_path)
    assert [pathlib.Path(p).name for p in written] == [period_study.FIGURE]
    assert (tmp_path / period_study.FIGURE).stat().st_size > 10_000
    text = "\n".join(period_study.section(tmp_path, default_s=anatomy.PERIOD_S))
    assert text.startswith("## Steady swimming across the published periods")
    assert f"]({period_study.FIGURE})" in text


def test_swim_study_owns_the_sweeps_files():
    """--overwrite removes them with the rest of the study's files (folders.OWNS)."""
    from hillmt_mj.cli import folders

    assert {period_study.TABLE, period_study.FIGURE} <= set(folders.OWNS["swim-study"].patterns)


def _unserved() -> list[float]:
    lo, hi = period_study.SERVED_PERIODS_S
    inside = [p for p in period_study.PERIODS_S if not lo - 1e-9 <= p <= hi + 1e-9]
    return inside or [pytest.param(None, marks=pytest.mark.skip(reason="every published period is served"))]


@pytest.mark.parametrize("period_s", _unserved())
def test_swim_refuses_a_period_the_model_cannot_serve_in_one_line(period_s):
    command = [HILLMT, "swim", "--period", f"{period_s:g}"]
    done = subprocess.run(command, capture_output=True, text=True, env=os.environ, timeout=120)
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert f"--period {period_s:g}" in done.stderr
    assert f"swims only at {period_study.served_text()}" in done.stderr


@pytest.mark.slow
def test_a_rerun_of_one_period_matches_its_committed_row(table):
    period_s = period_study.PERIODS_S[0]  # the shortest run
    committed = table[table["period_s"] == period_s].iloc[0]
    row = period_study.simulate_row(period_s, strokes=int(committed["strokes"]))
    assert list(row) == list(table.columns)
    for name, value in row.items():
        if value is None or isinstance(value, bool):
            assert pd.isna(committed[name]) if value is None else bool(committed[name]) == value, name
        elif isinstance(value, int) or name == "first_backward_stroke":
            assert value == committed[name], name
        else:
            # The table keeps 10 significant digits.
            assert math.isclose(value, committed[name], rel_tol=1e-8, abs_tol=1e-12), name
