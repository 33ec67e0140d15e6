"""The committed frog study (docs/frog): its report is what its tables give, and a rerun matches its table."""

from __future__ import annotations

import math
import pathlib

import pandas as pd
import pytest

from hillmt_mj.studies.frog import frog_study, period_study

ROOT = pathlib.Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "docs" / "frog"


def test_the_committed_report_is_what_the_committed_tables_give():
    assert (COMMITTED / "FROG.md").read_text() == frog_study.render(COMMITTED)


def test_the_study_covers_both_bodies_at_every_ema():
    study = pd.read_csv(COMMITTED / "study.csv")
    assert sorted(zip(study["ema"], study["body"], strict=True)) == sorted(
        (ema, body) for ema in frog_study.EMAS for body in frog_study.BODY_NAMES
    )


@pytest.mark.slow
def test_a_rerun_matches_its_committed_row():
    ema, body = frog_study.TRACE_EMA, "free"
    study = pd.read_csv(COMMITTED / "study.csv")
    committed = study[(study["body"] == body) & (study["ema"] == ema)].iloc[0]
    row, *_ = frog_study.simulate_row(ema, body, strokes=int(committed["strokes"]))
    assert set(row) == set(study.columns)
    for name, value in row.items():
        if isinstance(value, str):
            assert value == committed[name], name
        else:
            # The table keeps 10 significant digits.
            assert math.isclose(value, committed[name], rel_tol=1e-8, abs_tol=1e-12), name


def test_the_study_shows_a_bar_a_swim_at_a_time(tmp_path, monkeypatch, capfd):
    """swim-study's swims take minutes: a bar names each, and each period of the sweep, and counts them."""
    swum = []

    def simulate_row(ema, body, *, strokes=3, plantaris_path=True, acceleration_reaction=False):
        swum.append((ema, body, plantaris_path, acceleration_reaction))
        return {"ema": ema, "body": body}, None, {"strokes": [], "power_strokes": []}, None

    def simulate_period(period_s):
        swum.append(period_s)
        return {"period_s": period_s, "first_backward_stroke": None}

    monkeypatch.setattr(frog_study, "simulate_row", simulate_row)
    monkeypatch.setattr(period_study, "simulate_row", simulate_period)
    monkeypatch.setattr(frog_study, "draw", lambda out: [])
    monkeypatch.setattr(frog_study, "report", lambda out: out / "FROG.md")
    frog_study.run(tmp_path, emas=(0.05,), periods=(0.3, 0.5), progress=True)
    err = capfd.readouterr().err
    # The two bodies, the plantaris on its joints once, the feet's acceleration reaction once, the periods.
    assert swum == [
        (0.05, "free", True, False),
        (0.05, "fixed", True, False),
        (0.07, "free", False, False),
        (0.07, "free", True, True),
        0.3,
        0.5,
    ]
    assert "swim study" in err and "7/7" in err and "EMA 0.05, body fixed" in err and "period 0.5 s" in err
    assert len(pd.read_csv(tmp_path / "study.csv")) == 2
    assert list(pd.read_csv(tmp_path / period_study.TABLE)["period_s"]) == [0.3, 0.5]
    frog_study.run(tmp_path, emas=(0.05,), periods=(0.3,))
    assert capfd.readouterr().err == ""  # no bar unless asked
