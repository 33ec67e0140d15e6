"""Worker processes: one spawned pool a command can share between its stages.

Starting a spawned worker costs its interpreter and imports (1-5 s on the
shared 2-core machine, docs/performance.md). `hillmt replicate` runs two
sweeps, the timestep choice's reference solves and seven figures: with
`shared(n)` around them they all use one pool of n workers, started once.
Outside `shared`, `workers(n)` starts a pool for the block, as before.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import multiprocessing
import signal

_SHARED: dict[int, concurrent.futures.ProcessPoolExecutor] = {}


def ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stops the command cleanly."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _start(n: int) -> concurrent.futures.ProcessPoolExecutor:
    spawn = multiprocessing.get_context("spawn")
    return concurrent.futures.ProcessPoolExecutor(max_workers=n, mp_context=spawn, initializer=ignore_sigint)


@contextlib.contextmanager
def shared(n: int):
    """Within the block, `workers(n)` hands out one pool of n workers; n <= 1: nothing is started."""
    if n <= 1 or n in _SHARED:
        yield
        return
    pool = _SHARED[n] = _start(n)
    try:
        yield
    finally:
        del _SHARED[n]
        pool.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def workers(n: int):
    """A pool of n spawned workers for the block: the shared one if there is one, else a new one."""
    if n in _SHARED:
        yield _SHARED[n]
        return
    with _start(n) as pool:
        yield pool


def current() -> concurrent.futures.ProcessPoolExecutor | None:
    """The shared pool of the enclosing `shared` block, if any (the widest)."""
    return _SHARED[max(_SHARED)] if _SHARED else None
