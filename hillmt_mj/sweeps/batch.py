"""One batch of a sweep where it is sent: its runs, their table rows and the traces kept.

A batch's runs are summarized one at a time: each run's trace (some twenty
arrays of its samples) becomes its row and is dropped before the next is
derived, and each run's States are copied out of the batch's recording only
when reached (`mjstep.each`), so a batch holds its recording and one run's
States and trace rather than all of them (docs/performance.md, issue 21).
"""

from __future__ import annotations

import ctypes
import functools
import itertools
import math
import sys
from collections.abc import Iterator, Sequence

from hillmt_mj.sim import energy, integrate, mjstep
from hillmt_mj.sim.metrics import read_at, summarize
from hillmt_mj.sim.states import domain_error
from hillmt_mj.sim.traces import derive
from hillmt_mj.sweeps import csvtext, timestep
from hillmt_mj.sweeps.sweep import INPUT_COLUMNS, OPTIONAL_PARAMETERS, Job


def step_of(timestep_s: float | timestep.Steps):
    """params -> the engine's step (s): one for all, or each group's (`timestep.Steps`)."""
    if isinstance(timestep_s, timestep.Steps):
        return timestep_s.step_for
    return lambda params: timestep_s


def batches(jobs: Sequence[Job], size: int, timestep_s: float | timestep.Steps | None = None) -> Batches:
    """Consecutive batches of at most `size` jobs, each of one step (a batched model has one clock).

    With one step for all (or None), every batch but the last holds `size` jobs.
    """
    return Batches(jobs, size, timestep_s)


class Batches:
    """A sweep's batches (`batches`), made one at a time on each pass over them.

    Each batch is a list of its jobs; none is kept between passes, so that a
    grid of jobs made one at a time (`sweep.GridJobs`) stays unexpanded.
    """

    def __init__(self, jobs: Sequence[Job], size: int, timestep_s: float | timestep.Steps | None = None):
        self._jobs, self._size, self._timestep_s = jobs, size, timestep_s

    def __bool__(self) -> bool:
        return len(self._jobs) > 0

    def __iter__(self) -> Iterator[list[Job]]:
        size = self._size
        if not isinstance(self._timestep_s, timestep.Steps):
            for i in range(0, len(self._jobs), size):
                yield list(self._jobs[i : i + size])
            return
        step = step_of(self._timestep_s)
        for _, run in itertools.groupby(self._jobs, key=lambda j: step(j.params)):
            while chunk := list(itertools.islice(run, size)):
                yield chunk


def run_batch(
    jobs: list[Job],
    engine_name: str,
    timestep_s: float,
    keep: dict[int, str],
    model_path: str | None = None,
    readings: tuple[tuple[float, float], ...] = (),
):
    """Run one batch where it is sent: a worker process, a Dask worker or here.

    Args:
        readings: (interval s, offset s) of each further reading of the runs
            (`metrics.read_at`), taken from the same traces as the rows.

    Returns:
        (rows, traces, read): one table row per job, in order; the CSV text
        of the trace tables of the jobs named in `keep` (run -> name); and,
        for each job whose row is ok, run -> {reading: its metrics' dict}
        (empty without `readings`).
    """
    options = {
        "integrator": engine_name,
        "timestep_s": timestep_s,
        "model_path": model_path,
        # A sweep's step is checked against the reference on its own grid
        # (--dt auto) or is the user's explicit --dt, recorded in every row.
        "warn_unvalidated": False,
        # A sweep's batches share their size and step: attach the copies once, write each batch in.
        "reuse_model": True,
    }
    finished = _in_one(jobs, engine_name, timestep_s, keep, options, readings)
    if finished is None:
        # A run (or its trace) failed: rerun one condition at a time, as `integrate.simulate_each` does.
        rows, traces, read = [], {}, {}
        for job, outcome in zip(jobs, _each(jobs, options), strict=True):
            _finish(job, engine_name, timestep_s, outcome, keep, rows, traces, readings, read)
        finished = rows, traces, read
    release_freed_memory()
    return finished


def release_freed_memory() -> None:
    """Hand the heap's free pages back to the system (glibc's malloc_trim); nothing elsewhere.

    Without it a sweep's process kept about 130 kB more resident per 256-copy
    batch (freed, not returned: 50 MB over the 391 batches of 100,000
    conditions); with it, none (docs/performance.md, issue 21).
    """
    trim = _malloc_trim()
    if trim is not None:
        trim(0)


@functools.cache
def _malloc_trim():
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):  # not glibc (musl has no malloc_trim)
        return None


def _in_one(jobs, engine_name, timestep_s, keep, options, readings=()):
    """The batch's (rows, traces) from one batched run, each trace dropped once summarized; None on a failure.

    The same rows as `integrate.simulate_each(..., then=derive)` gives, one run's trace at a time.
    """
    if options["integrator"] == "reference" and len(jobs) > 1:
        return None
    conditions = [j.params for j in jobs]
    try:
        if options["integrator"] == "mujoco":
            # Each run's States copied out of the batch's recording as it is reached (`mjstep.each`).
            mujoco_options = {k: v for k, v in options.items() if k != "integrator"}
            states = mjstep.each(conditions, **mujoco_options)
        else:
            states = iter(integrate.simulate(conditions, **options))
    except integrate.FAILURES:
        return None
    rows, traces, read = [], {}, {}
    for job in jobs:
        try:
            outcome = derive(next(states))
        except integrate.FAILURES:
            return None
        _finish(job, engine_name, timestep_s, outcome, keep, rows, traces, readings, read)
        del outcome
    return rows, traces, read


def _each(jobs: list[Job], options: dict) -> list:
    """Each job's trace, run alone, or the reason (str) it failed."""
    return [o for j in jobs for o in integrate.simulate_each([j.params], then=derive, **options)]


def _finish(
    job: Job,
    engine_name: str,
    timestep_s: float,
    outcome,
    keep,
    rows: list,
    traces: dict,
    readings=(),
    read: dict | None = None,
) -> None:
    rows.append(_row(job, engine_name, timestep_s, outcome))
    if readings and rows[-1]["status"] == "ok":
        # From the trace in hand: a further reading costs no second stepping (issue 29).
        # The run's energy balance is its own, whatever the reading.
        residual = {energy.ENERGY: rows[-1][energy.ENERGY]}
        read[job.run] = {r: read_at(outcome, *r).as_dict() | residual for r in readings}
    if job.run in keep and not isinstance(outcome, str):
        # Formatted here, so that workers share the cost (a trace is 9,601 rows at dt = 6.25e-5 s).
        traces[keep[job.run]] = csvtext.float_frame_csv(outcome.to_frame(), float_format="%.10g")


def _row(job: Job, engine_name: str, timestep_s: float, outcome) -> dict:
    row = {"run": job.run, "set": job.set, "base_run": job.base_run}
    row.update({c: getattr(job.params, c) for c in INPUT_COLUMNS + OPTIONAL_PARAMETERS})
    row.update({"engine": engine_name, "timestep_s": timestep_s})
    if isinstance(outcome, str):
        return {**row, "status": "failed", "error": outcome}
    domain = domain_error(outcome)
    if domain:
        return {**row, "status": "failed", "error": domain}
    try:
        metrics = summarize(outcome).as_dict()
    except ValueError as err:  # a sample interval off the run's time base
        return {**row, "status": "failed", "error": str(err)}
    bad = [k for k, v in metrics.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        return {**row, "status": "failed", "error": f"non-finite {', '.join(bad)}"}
    residual = energy.residual_1(outcome)
    off = energy.problem(residual)
    if off:  # the run does not check out: its numbers are not written
        return {**row, "status": "failed", "error": off}
    ended = {"end_reason": outcome.end_reason, "ended_at_s": outcome.ended_at_s}
    return {**row, "status": "ok", "error": "", **ended, **metrics, energy.ENERGY: residual}
