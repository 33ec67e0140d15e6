"""Worker processes: one spawned pool a command can share between its stages.

Starting a spawned worker costs its interpreter and imports (1-5 s on the
shared 2-core machine, docs/performance.md). `hillmt replicate` runs two
sweeps, the timestep choice's reference solves and seven figures: it starts
one pool with `shared(n)` and passes it to each of them, which use it through
`workers(n, executor)`. A stage handed no pool starts its own for its block.
The engine's batches can run on `threads(n)` instead (`--workers threads`):
no start-up and no pickling, under one shared installation of the compiled
callback (`sweeps.execute`).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import os
import signal
import warnings

#: What `--workers` runs the engine's batches on at --jobs > 1: "threads" of
#: this process under one installation of the compiled callback
#: (`control.install.shared`), or spawned "processes". The reference's batches
#: always go to processes: its right-hand side is Python, under the GIL.
WORKERS = ("threads", "processes")
DEFAULT_WORKERS = "threads"


def default_jobs() -> int:
    """The commands' default --jobs: the cores this process may run on (at least 1)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # no affinity mask on this platform
        return max(1, os.cpu_count() or 1)


def ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stops the command cleanly, and its warnings to it too.

    A condition's `PlausibilityWarning` is the parent's to give, once: each worker would repeat it
    in Python's raw two lines, as it reads the condition back from its model.
    """
    from hillmt_mj.params import PlausibilityWarning

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    warnings.simplefilter("ignore", PlausibilityWarning)


@contextlib.contextmanager
def _started(n: int):
    spawn = multiprocessing.get_context("spawn")
    executor = concurrent.futures.ProcessPoolExecutor(
        max_workers=n, mp_context=spawn, initializer=ignore_sigint
    )
    try:
        yield executor
    finally:
        executor.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def shared(n: int, executor: concurrent.futures.Executor | None = None):
    """The pool a command's stages share, to pass to each: None where n <= 1 and none is given.

    Args:
        n: worker processes to start for the block.
        executor: a pool already started (the caller's shared one): handed
            back as it is, and not shut down here.
    """
    if executor is not None or n <= 1:
        yield executor
        return
    with _started(n) as started:
        yield started


@contextlib.contextmanager
def workers(n: int, executor: concurrent.futures.Executor | None = None):
    """A pool for the block: `executor` where one is passed in, else n spawned workers started for it."""
    if executor is not None:
        yield executor
        return
    with _started(n) as started:
        yield started


@contextlib.contextmanager
def threads(n: int):
    """n threads of this process for the block, shut down after the running batches end.

    The block waits for its threads on the way out, so that whatever it holds
    around them (the shared installation of the callback) outlives their runs.
    """
    executor = concurrent.futures.ThreadPoolExecutor(max_workers=n, thread_name_prefix="hillmt-batch")
    try:
        yield executor
    finally:
        executor.shutdown(wait=True, cancel_futures=True)
