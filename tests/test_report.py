"""The verdict rules of REPLICATION.md, and that every miss it reports is explained."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.studies.replication import readings, report
from hillmt_mj.sweeps import sweep

COMMITTED = pathlib.Path(__file__).resolve().parent.parent / "docs" / "replication"


def _read(path):
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


@pytest.mark.parametrize(
    ("value", "ok"),
    [((80e-3, 100e-3), True), ((79.99e-3, 90e-3), False), ((85e-3, 100.01e-3), False), (0.1, True)],
)
def test_a_range_allows_no_slack(value, ok):
    assert report._verdict((80e-3, 100e-3), value)[0] is ok


@pytest.mark.parametrize(
    ("bound", "value", "ok"), [((140.0, math.inf), 140.0, True), ((140.0, math.inf), 139.9, False)]
)
def test_a_bound_allows_no_slack(bound, value, ok):
    assert report._verdict(bound, (value, 200.0))[0] is ok


@pytest.mark.parametrize(("value", "ok"), [(5.25, True), (4.75, True), (5.26, False), (4.74, False)])
def test_about_x_is_within_five_percent(value, ok):
    assert report._verdict(5.0, value)[0] is ok


def test_about_x_over_a_set_of_runs_needs_every_run_within_five_percent():
    assert report._verdict(1 / 3, (0.32, 0.345))[0]
    assert not report._verdict(1 / 3, (0.30, 0.34))[0]


def test_places_and_names_must_be_equal():
    assert report._verdict("ema", "ema") == (True, "same")
    assert report._verdict("ema", "mass_kg")[0] is False


def test_no_claim_is_a_figure_scale():
    """Fig. 7's 14.2% is the height of a cell of its grid, which the paper does not give as a bound."""
    assert not any("14.2" in c.claim or c.paper == (0.0, 14.2) for c in report.CLAIMS)


def test_abstract_claims_are_checked():
    names = " ".join(c.claim for c in report.CLAIMS)
    assert "~80%" in names and "~1/3 V_max" in names


def test_attenuation_is_one_minus_amplification_of_the_named_run():
    table = pd.DataFrame(
        {
            "set": ["grid", "grid"],
            "status": ["ok", "ok"],
            "mass_kg": [0.3e-3, 3e-3],
            "beta_kg_per_m": [2.5, 2.5],
            "ema": [0.025, 0.025],
            "amplification": [0.2, 0.9],
        }
    )
    assert readings._attenuation_pct(table) == pytest.approx(80.0)


def test_committed_report_explains_every_miss():
    engine, reference = (_read(COMMITTED / f"sweep_{n}.csv") for n in ("mujoco", "reference"))
    claims = report.evaluate(engine, reference)
    text = (COMMITTED / "REPLICATION.md").read_text()
    missed = [c for c, ok in zip(report.CLAIMS, claims.reproduced, strict=True) if not ok]
    assert missed and "No explanation found" not in text
    for claim in missed:
        assert claim.why is not None, claim.claim
        assert claim.why(engine) in text


def test_sensitivity_counts_read_the_sensitivity_rows():
    sets = list(sweep.SENSITIVITY_SETS.values())
    rows = []
    for base, changes in enumerate(([+1.0, -2.0, 3.0], [0.5, -0.1, -0.2])):
        rows += [
            {"set": s, "status": "ok", "base_run": base, "mt_power_change_pct": c}
            for s, c in zip(sets, changes, strict=True)
        ]
    table = pd.DataFrame(rows)
    assert readings._ema_wins(table) == 1.0  # point 0: EMA's 3%; point 1: mass's 0.5%
    assert readings._beta_lowers(table) == 2.0
    assert np.isclose(readings.largest_effect_pct(table), 3.0)
