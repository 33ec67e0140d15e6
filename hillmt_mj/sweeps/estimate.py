"""What a large grid will cost, predicted from a first batch of its runs: time and disk.

A command asks for `--yes` before it runs a grid of more than
`sweep.LARGE_GRID_RUNS` runs (`cli.checks.grid_jobs`). Its refusal names the
count and what a first batch of FIRST_BATCH runs, stepped here and written
to nothing, predicts for the whole grid: CPU time (the batch's own model
build included, which a sweep's later batches of the same size reuse, so the
prediction errs long) and the bytes of its part files and table (the Parquet
copy is smaller than either and is not counted).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

from hillmt_mj.sweeps.sweep import Job

#: Runs of the first batch that the prediction times: a sweep's own batch (`execute.DEFAULT_BATCH_SIZE`);
#: a 16-run batch cost 4 times as much a run at dt 5e-4 s, its model's build spread over fewer runs.
FIRST_BATCH = 128


@dataclasses.dataclass(frozen=True, kw_only=True)
class Prediction:
    """A grid's cost as a first batch predicts it.

    Attributes:
        runs: the grid's runs.
        sampled: the first batch's runs.
        batch_s: the first batch's wall time here, every engine's together (s).
        timestep_s: the step it was stepped at (s).
        row_bytes: one row's bytes in a part file (B).
        copies: how many files hold each row (a sweep's part and table: 2).
    """

    runs: int
    sampled: int
    batch_s: float
    timestep_s: float
    row_bytes: float
    copies: int

    @property
    def cpu_s(self) -> float:
        """Predicted CPU time of all the runs on one worker (s)."""
        return self.batch_s / self.sampled * self.runs

    @property
    def disk_bytes(self) -> float:
        """Predicted bytes the runs' rows take on disk (B)."""
        return self.row_bytes * self.runs * self.copies

    def line(self, n_jobs: int, *, largest_step: bool = False) -> str:
        """The prediction in words, for a refusal: the batch, CPU time, wall time at n_jobs, disk.

        largest_step: the batch ran at the largest step the automatic choice may take: a
        smaller one costs more (a run's stepping grows as 1/dt).
        """
        wall = f", {duration(self.cpu_s / n_jobs)} at --jobs {n_jobs}" if n_jobs > 1 else ""
        step = f"dt {self.timestep_s:g} s" + (" (the largest --dt auto may choose)" if largest_step else "")
        more = " (more at a smaller step)" if largest_step else ""
        return (
            f"a first batch of {self.sampled} runs at {step} took {self.batch_s:.1f} s here, which predicts"
            f" {duration(self.cpu_s)} of CPU time{wall}{more} and {size(self.disk_bytes)} of tables on disk"
        )


def first_batch(
    jobs: Sequence[Job],
    *,
    engines: tuple[str, ...],
    timestep_s: float,
    copies: int,
    model_path: str | None = None,
    n: int = FIRST_BATCH,
) -> Prediction:
    """Step the first n jobs on each engine, here and writing nothing, and predict the whole grid.

    Raises:
        ValueError: one of those jobs is not a valid condition.
    """
    from hillmt_mj.sweeps import parts
    from hillmt_mj.sweeps.batch import run_batch

    batch = list(jobs[:n])
    start = time.perf_counter()
    rows = []
    for engine in engines:
        rows, _, _ = run_batch(batch, engine, timestep_s, {}, model_path)
    batch_s = time.perf_counter() - start
    return Prediction(
        runs=len(jobs),
        sampled=len(batch),
        batch_s=batch_s,
        timestep_s=timestep_s,
        row_bytes=(len(parts.encode(rows)) - len(parts.encode([]))) / max(len(rows), 1),  # less the header
        copies=copies,
    )


def duration(seconds: float) -> str:
    """A time in the unit that reads best: s, min, h or days."""
    for unit, span in (("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * span:
            return (
                f"{seconds / span:,.0f} {unit}" if seconds >= 100 * span else f"{seconds / span:.1f} {unit}"
            )
    return f"{seconds:.0f} s"


def size(n_bytes: float) -> str:
    """A size in the unit that reads best: kB, MB, GB or TB (powers of 1000)."""
    for unit, span in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n_bytes >= span:
            return f"{n_bytes / span:.1f} {unit}"
    return f"{n_bytes / 1e3:.0f} kB"
