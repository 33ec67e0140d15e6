"""`hillmt myo --validate`'s run: the validation simulated, then its tables, figure and VALIDATION.md.

The folder it writes (docs/myo in the repository), beside `hillmt myo`'s own files:

- `validation.csv`: a row per myoLeg muscle, its parameters, errors at both steps and verdict;
- `validation_traces.csv`: the traced muscles' forces on both sides over the gait;
- `validation_timing.csv`: each part's seconds, and the host's step;
- `myo_validation.png` (`hillmt_mj.analysis.myo_validation`, from those tables alone);
- VALIDATION.md (`validate_report.render`, from the tables alone).
"""

from __future__ import annotations

import pathlib

import pandas as pd

from hillmt_mj.analysis import myo_validation as figure
from hillmt_mj.studies.crosscheck.compare import FORCE_TOL_OF_PEAK
from hillmt_mj.studies.myo import validate, validate_report
from hillmt_mj.studies.myo.validate import REPORT, TABLE, TIMING, TRACES, Result


def write_tables(result: Result, out) -> None:
    """The result's three tables into `out` (TABLE, TRACES, TIMING)."""
    out = pathlib.Path(out)
    result.table.to_csv(out / TABLE, index=False, float_format="%.6g")
    result.traces.to_csv(out / TRACES, index=False, float_format="%.6g")
    pd.DataFrame([result.seconds]).to_csv(out / TIMING, index=False, float_format="%.3g")


def run(out, *, muscles: str = "*", progress=print) -> pathlib.Path:
    """Run the validation and write its tables, figure and report into `out`; returns the report's path."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_tables(validate.simulate(muscles, progress=progress), out)
    figure.make(out, out, target_of_peak=FORCE_TOL_OF_PEAK)
    path = out / REPORT
    path.write_text(validate_report.render(out))
    return path
