"""Timing helpers of the benchmark, and the machine's own two-process ceiling."""

from __future__ import annotations

import time

from hillmt_mj.params import paper_grid
from hillmt_mj.sim import mjstep

#: The LSODA baseline's tolerance (issue: "scipy's LSODA at rtol = 1e-8").
BASELINE_RTOL = 1e-8
#: Timings are the best of this many interleaved repeats.
REPEATS = 3


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def _ceiling_work(_=None) -> float:
    """A fixed engine workload; returns its wall time (s)."""
    conditions = paper_grid()[:32]
    _, seconds = _timed(lambda: mjstep.simulate(conditions, timestep_s=1.25e-4))
    return seconds


def machine_ceiling() -> float:
    """How much faster two processes do twice the work than one does once.

    Shared machines rarely give a second core's full speed; this is the
    speed-up any two-job run can reach here, measured beside it.
    """
    import concurrent.futures
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
        list(pool.map(_ceiling_work, range(2)))  # start both workers first
        one = pool.submit(_ceiling_work).result()
        _, both = _timed(lambda: list(pool.map(_ceiling_work, range(2))))
    return 2.0 * one / both
