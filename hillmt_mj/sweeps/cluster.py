"""Sending sweep batches to a Dask distributed cluster.

Imported only when a scheduler address is given, so Dask stays an optional
extra (`pip install 'hillmt_mj[distributed]'`). Workers need only the installed package (a wheel).
"""

from __future__ import annotations

from collections.abc import Callable


def _call(function: Callable, args: tuple):
    return function(*args)


def run(function: Callable, args: list[tuple], address: str):
    """Yield `function(*a)` for each batch's arguments `a`, in order, run on the cluster at `address`.

    Args:
        function: the batch function (`execute.run_batch`); a module-level
            function, so that the workers import it by name.
        args: one argument tuple per batch.
        address: a Dask scheduler address ("tcp://host:8786"), or a
            `distributed.LocalCluster` / `Client`-compatible address object.
    """
    try:
        from distributed import Client
    except ImportError:
        raise RuntimeError(
            "--scheduler needs Dask distributed: pip install 'hillmt_mj[distributed]'"
            " (or -e '.[distributed]' in a checkout)"
        ) from None
    with Client(address) as client:
        futures = client.map(_call, [function] * len(args), args, pure=False)
        try:
            for f in futures:
                yield f.result()
        finally:
            client.cancel(futures)
