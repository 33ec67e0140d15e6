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
from hillmt_mj.studies.replication import readings, replicate, report, sampling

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


def test_the_headline_gives_both_counts():
    text = (COMMITTED / "REPLICATION.md").read_text()
    engine, reference, sampled = _tables()
    claims = replicate.claims_table(engine, reference, sampled)
    n, n10 = int(claims.reproduced.sum()), int(claims.reproduced_10ms.sum())
    assert n10 != n  # the reading matters; else the section would say nothing
    assert f"**{n} of {len(claims)} claims reproduced** under the faithful reading;" in text
    assert f"**{n10} of {len(claims)}** read from 10 ms samples" in text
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
