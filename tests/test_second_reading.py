"""The second reading of REPLICATION.md: the claims read from 10 ms samples (issue 24, part 2).

The committed report and claims.csv are what the code writes from the
committed tables; the 10 ms reading's key values agree with the reference
read the same way.
"""

from __future__ import annotations

import pathlib

import pandas as pd
import pytest

from hillmt_mj.params import Params
from hillmt_mj.sim.runs import run
from hillmt_mj.studies.replication import inconsistency, readings, replicate, report, sampling

ROOT = pathlib.Path(__file__).resolve().parent.parent
COMMITTED = ROOT / "docs" / "replication"


def _read(path):
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def _tables():
    return [_read(COMMITTED / f"sweep_{n}.csv") for n in ("mujoco", "reference", sampling.SECOND_TABLE)]


def _markdown_claims(text: str) -> pd.DataFrame:
    """REPLICATION.md's claims table, as strings."""
    lines = text.split("## Claims\n\n", 1)[1].split("\n\n", 1)[0].splitlines()
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines]
    return pd.DataFrame(cells[2:], columns=cells[0])


def test_claims_csv_agrees_with_replication_md_row_by_row():
    csv = pd.read_csv(COMMITTED / replicate.CLAIMS_CSV, dtype=str, keep_default_na=False)
    md = _markdown_claims((COMMITTED / "REPLICATION.md").read_text())
    assert list(csv.columns) == list(replicate.CLAIMS_CSV_COLUMNS)
    assert len(csv) == len(md) == len(report.CLAIMS)
    named = {"engine_10ms": "engine, 10 ms", "verdict_10ms": "verdict, 10 ms"}
    for column in replicate.CLAIMS_CSV_COLUMNS:
        assert list(csv[column]) == list(md[named.get(column, column)]), column
    # The claims keep their names.
    assert list(csv["claim"]) == [c.claim for c in report.CLAIMS]


def test_committed_claims_csv_and_readings_are_what_the_code_writes():
    engine, reference, sampled = _tables()
    assert replicate.claims_csv(engine, reference, sampled) == (COMMITTED / replicate.CLAIMS_CSV).read_text()
    by_reading = sampling.read_readings(COMMITTED / sampling.READINGS_CSV)
    assert list(by_reading["10 ms"]) == [v for v, _ in sampling.score(sampled)]
    csv = pd.read_csv(COMMITTED / replicate.CLAIMS_CSV, dtype=str, keep_default_na=False)
    assert list(by_reading["10 ms: verdict"]) == list(csv["verdict_10ms"])
    assert list(by_reading["every step: verdict"]) == list(csv["verdict"])


def test_the_headline_gives_both_counts():
    text = (COMMITTED / "REPLICATION.md").read_text()
    engine, reference, sampled = _tables()
    claims = replicate.claims_table(engine, reference, sampled)
    n, n10 = int(claims.reproduced.sum()), int(claims.reproduced_10ms.sum())
    assert n10 != n  # the reading matters; else the section would say nothing
    assert f"**{n} of {len(claims)} claims reproduced** under the faithful reading;" in text
    assert f"**{n10} of {len(claims)}** read from 10 ms samples" in text
    # The section counts the same claims as the headline and the table.
    assert f"Read from 10 ms samples, {n10} of {len(claims)} claims are reproduced" in text
    assert "## The 10 ms reading" in text


@pytest.mark.parametrize(
    ("params", "metric"),
    [
        (Params(mass_kg=0.3e-3, beta_kg_per_m=2.5e-4, ema=0.1), "peak_mt_power_W"),  # the lowest-power run
        (Params(mass_kg=30e-3, beta_kg_per_m=2.5e-4, ema=0.1), "amplification"),  # the largest amplification
    ],
    ids=["lowest-power run", "largest amplification"],
)
def test_the_10ms_reading_agrees_with_the_reference_read_the_same_way(params, metric):
    sampled = _read(COMMITTED / f"sweep_{sampling.SECOND_TABLE}.csv")
    row = readings._at(sampled, params.mass_kg * 1e3, params.beta_kg_per_m, params.ema)
    truth = run(params.replace(sample_interval_s=0.01), engine_name="reference", timestep_s=1e-3).metrics
    assert float(row[metric]) == pytest.approx(getattr(truth, metric), rel=5e-3)
    # And the reading is not the faithful one: the true peak falls between samples.
    faithful = run(params, engine_name="reference", timestep_s=1e-3).metrics
    assert getattr(truth, metric) < getattr(faithful, metric)


def test_the_specificity_table_reads_the_readings_table():
    by_reading = pd.DataFrame(
        {
            "claim": [c.claim for c in report.CLAIMS],
            "every step": ["x"] * len(report.CLAIMS),
            "every step: verdict": ["not reproduced"] * len(report.CLAIMS),
            "10 ms": ["y"] * len(report.CLAIMS),
            "10 ms: verdict": ["reproduced"] * len(report.CLAIMS),
        }
    )
    table = sampling.specificity(by_reading)
    assert list(table.reading) == ["paper", "every step", "10 ms"]
    n = len(report.CLAIMS)
    assert list(table["claims reproduced"]) == ["", f"0 of {n}", f"{n} of {n}"]
    gained, lost, neither = sampling.changed(by_reading, "10 ms")
    assert len(gained) == len(report.CLAIMS) and lost == [] and neither == []


def test_the_paper_s_lowest_run_lies_outside_the_band_the_model_reaches():
    runs = _read(COMMITTED / inconsistency.POWER_FORCE_CSV)
    lo, hi = inconsistency.band(runs)
    assert len(runs) == 2 * len(inconsistency.TIME_CONSTANTS_S) * len(inconsistency.MASS_FACTORS)
    force = inconsistency.paper_force_N()
    assert force == pytest.approx(0.632, abs=1e-3)
    # The paper's 25 mW at the force its 0.16 mJ needs is below the least power the force gives.
    assert inconsistency.PAPER_POWER_W / force < lo < hi
    text = (COMMITTED / "REPLICATION.md").read_text()
    assert "## What neither reading explains" in text and "![power_force](figures/power_force.png)" in text


def test_the_power_force_figure_draws_the_paper_s_point():
    from hillmt_mj.analysis import power_force

    engine, _, sampled = _tables()
    fig = power_force.draw(engine, sampled, _read(COMMITTED / inconsistency.POWER_FORCE_CSV))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "paper: 25 mW, 0.16 mJ" in labels


def test_the_k_claim_fails_over_the_45_points_under_both_readings():
    engine, _, sampled = _tables()
    points = inconsistency.stiffness_points(engine, sampled)
    assert set(points.reading) == set(inconsistency.READINGS)
    assert (points["points within 1.5% of -1%"] < 23).all()
    assert (points["points that rise"] > points["points that fall"]).all()


def _two_stiffness_sweep():
    """Four paper points at k = 1250 and 5000 N/m, a given step each (no choice is computed)."""
    from hillmt_mj.sweeps import sweep, timestep

    values = {"mass_kg": [0.3e-3, 3e-3], "beta_kg_per_m": [0.25], "ema": [0.05, 0.1]}
    jobs = sweep.grid_jobs(values, stiffnesses=(5000.0,))

    def given(dt):
        return timestep.Choice(timestep_s=dt, worst_scaled_error=0.5, checked=1, tried=((dt, 0.5),))

    steps = timestep.Steps(((1250.0, given(2.5e-4)), (5000.0, given(1.25e-4))))
    return values, jobs, steps


def test_a_step_per_stiffness_runs_each_group_at_its_step_and_records_it(tmp_path):
    import json

    from hillmt_mj.sweeps import execute

    values, jobs, steps = _two_stiffness_sweep()
    assert all(len({steps.step_for(j.params) for j in b}) == 1 for b in execute.batches(jobs, 3, steps))
    assert [len(b) for b in execute.batches(jobs, 3, steps)] == [3, 1, 3, 1]
    outcome = execute.run_sweep(
        jobs, tmp_path, engine_name="mujoco", timestep_s=steps, grid=values, command=["test"], progress=False
    )
    table = pd.read_csv(outcome.table_path)
    assert list(table.timestep_s) == [steps.step_for(j.params) for j in jobs] == [2.5e-4] * 4 + [1.25e-4] * 4
    entry = json.loads((tmp_path / "metadata.json").read_text())["sweeps"]["mujoco"]
    assert entry["timestep_s"] == [[1250.0, 2.5e-4], [5000.0, 1.25e-4]]
    assert [g["timestep_s"] for g in entry["timestep_choice"]["groups"]] == [2.5e-4, 1.25e-4]
    # The same runs alone at one step: the group's rows are those runs' rows.
    alone = execute.run_sweep(
        jobs[4:], tmp_path / "alone", engine_name="mujoco", timestep_s=1.25e-4, grid=values,
        command=["test"], progress=False,
    )  # fmt: skip
    pd.testing.assert_frame_equal(
        table.iloc[4:].drop(columns=["run", "base_run", "mt_power_change_pct"]).reset_index(drop=True),
        pd.read_csv(alone.table_path).drop(columns=["run", "base_run", "mt_power_change_pct"]),
    )


def test_the_sweep_s_own_readings_are_a_second_stepping_s_bit_for_bit(tmp_path):
    """The 10 ms reading taken from the sweep's own traces (issue 29) is what stepping again gives."""
    from hillmt_mj.sweeps import execute

    values, jobs, steps = _two_stiffness_sweep()
    outcome = execute.run_sweep(
        jobs, tmp_path, engine_name="mujoco", timestep_s=steps, grid=values, command=["test"],
        progress=False, readings=sampling.READINGS, batch_size=3,
    )  # fmt: skip
    assert sorted(outcome.readings) == [j.run for j in jobs]
    taken = sampling.reading_tables(jobs, steps, read=outcome.readings)
    again = sampling.reading_tables(jobs, steps)  # every run stepped again, in batches of its own
    assert list(taken) == list(again) == list(sampling.READINGS)
    for reading in sampling.READINGS:
        pd.testing.assert_frame_equal(taken[reading], again[reading], check_exact=True)
    # A resume keeps its parts and steps nothing: the readings it lacks are stepped again.
    resumed = execute.run_sweep(
        jobs, tmp_path, engine_name="mujoco", timestep_s=steps, grid=values, command=["test"],
        progress=False, readings=sampling.READINGS, batch_size=3, resume=True,
    )  # fmt: skip
    assert resumed.readings == {} and resumed.skipped == len(jobs)
    partial = {run: r for run, r in outcome.readings.items() if run % 2}
    mixed = sampling.reading_tables(jobs, steps, read=partial)
    for reading in sampling.READINGS:
        pd.testing.assert_frame_equal(mixed[reading], again[reading], check_exact=True)
