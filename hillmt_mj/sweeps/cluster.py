"""Sending sweep batches to a Dask distributed cluster.

Imported only when a scheduler address is given, so Dask stays an optional
extra (`pip install 'hillmt_mj[distributed]'`). Workers need only the installed package (a wheel).
"""

from __future__ import annotations


def _run(args):
    from hillmt_mj.sweeps.execute import run_batch

    return run_batch(*args)


def run(args: list[tuple], address: str):
    """Yield each batch's result in order, run on the cluster at `address`.

    Args:
        args: one (jobs, engine_name, timestep_s, keep, model_path) tuple per batch.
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
        futures = client.map(_run, args, pure=False)
        try:
            for f in futures:
                yield f.result()
        finally:
            client.cancel(futures)
