"""The verdict rules of REPLICATION.md, that every miss it reports is explained, and the reports' headers."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.studies import generated
from hillmt_mj.studies.replication import inconsistency, readings, replicate, report, sampling
from hillmt_mj.sweeps import sweep

ROOT = pathlib.Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "docs" / "replication"
#: Every generated report the repository keeps, and the `hillmt` command that writes it.
REPORTS = {
    "docs/replication/REPLICATION.md": "replicate",
    "docs/extensions/EXTENSIONS.md": "extensions",
    "docs/extensions/phasemap/PHASEMAP.md": "phasemap",
    "docs/frog/FROG.md": "swim-study",
    "docs/crosscheck/CROSSCHECK.md": "crosscheck",
    "docs/myo/MYO.md": "myo",
    "docs/myo/VALIDATION.md": "myo --validate",
}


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


@pytest.mark.parametrize(("value", "ok"), [(5.5, True), (4.5, True), (5.51, False), (4.49, False)])
def test_about_x_is_within_half_the_paper_s_last_digit_where_that_is_wider(value, ok):
    # "~5%": 4.5 to 5.5, wider than 5% of 5.
    assert report._verdict(5.0, value, half_digit=0.5)[0] is ok
    assert report._verdict(-1.0, (-1.5, -1.2), half_digit=0.5)[0]
    assert not report._verdict(-1.0, (-1.51, -1.2), half_digit=0.5)[0]
    # Where 5% is wider (1.19, one unit of its last digit 0.01), 5% holds.
    assert report._verdict(1.19, 1.19 * 1.049, half_digit=0.005)[0]
    assert "last digit" in report._verdict(5.0, 5.37, half_digit=0.5)[1]


def test_every_about_x_claim_gives_the_paper_s_last_digit():
    for c in report.CLAIMS:
        if isinstance(c.paper, float) and "(~" in c.claim and "1/3" not in c.claim:
            assert c.digit is not None, c.claim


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


def test_committed_report_is_what_render_writes_from_the_committed_tables():
    # The slow tests rerun the whole replication; this renders the committed tables alone.
    engine, reference, sampled = (
        _read(COMMITTED / f"sweep_{n}.csv") for n in ("mujoco", "reference", sampling.SECOND_TABLE)
    )
    by_reading = sampling.read_readings(COMMITTED / sampling.READINGS_CSV)
    figures = [f"{name}.{ext}" for name in replicate.FIGURES for ext in ("png", "pdf")]
    power_force = _read(COMMITTED / inconsistency.POWER_FORCE_CSV)
    text = replicate.render(
        engine, reference, figures, sampled_table=sampled, by_reading=by_reading, power_force=power_force
    )
    assert text == (COMMITTED / "REPLICATION.md").read_text()


@pytest.mark.parametrize(("path", "command"), sorted(REPORTS.items()))
def test_every_generated_report_and_folder_says_what_writes_it(path, command):
    folder = pathlib.Path(path).parent
    first = (ROOT / path).read_text().splitlines()[0]
    assert first == generated.header(command, folder.as_posix())
    assert first.startswith("<!-- Generated by `hillmt ") and "do not edit by hand" in first
    # The tables and figures beside it cannot carry a header: the folder's README says it for them.
    readme = (ROOT / folder / "README.md").read_text()
    assert f"hillmt {command} --out {folder.as_posix()}" in readme and "do not edit by hand" in readme
