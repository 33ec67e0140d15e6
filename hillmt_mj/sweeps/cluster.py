"""Sending sweep batches to a Dask distributed cluster.

Imported only when a scheduler address is given, so Dask stays an optional
extra (`pip install 'hillmt_mj[distributed]'`). Workers need only the installed package (a wheel).
"""

from __future__ import annotations

import collections
import itertools
import threading
from collections.abc import Callable, Iterable

#: How long a connection to the scheduler may take (s): an address with nothing behind it fails
#: in this time, not Dask's default 30 s.
CONNECT_TIMEOUT_S = 5.0
#: Batches in flight on the cluster per worker thread it has when the sweep starts, and at least
#: MIN_IN_FLIGHT (workers that join later get batches from the window's next ones).
IN_FLIGHT_PER_THREAD = 2
MIN_IN_FLIGHT = 8
#: How long past CONNECT_TIMEOUT_S a connection that Dask's timeout does not end is waited for (s).
GRACE_S = 1.0


class ClusterError(RuntimeError):
    """A scheduler address that is malformed, or with no scheduler reachable behind it."""


def probe(address: str, *, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Check a scheduler address before any work: well formed, and a scheduler answers there.

    Raises:
        ClusterError: a malformed address, or no scheduler's handshake within `timeout_s` seconds.
    """
    from distributed.comm.addressing import get_address_host_port, parse_address

    try:
        if parse_address(address)[0] in ("tcp", "tls"):
            get_address_host_port(address)  # host and port, or a ValueError naming what is missing
    except ValueError as err:
        raise ClusterError(f"{address!r} is not a scheduler address ({err}); give tcp://HOST:PORT") from None
    _connect(address, timeout_s).close()


def _connect(address, timeout_s: float):
    """A Client of the scheduler at `address`, or a ClusterError saying why there is none.

    Dask's own timeout does not cover every server: a peer that accepts the
    connection and never answers the handshake (an HTTP server) held Client()
    for 100 s and more. So the Client is made on a thread that is given up
    after `timeout_s` and a grace of GRACE_S.
    """
    from distributed import Client

    made: dict = {}

    def connect():
        try:
            made["client"] = Client(address, timeout=timeout_s)
        # Whatever answers at the address (nothing, a refusal, another server's bytes) is the cluster's
        # side of the seam: each is one line, not Dask's chained tracebacks.
        except Exception as err:
            made["error"] = err

    thread = threading.Thread(target=connect, name="hillmt-dask-connect", daemon=True)
    thread.start()
    thread.join(timeout_s + GRACE_S)
    if "client" in made:
        return made["client"]
    err = made.get("error")
    if err is None:
        reason = "something accepts the connection but does not answer as a Dask scheduler"
    else:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
    raise ClusterError(
        f"no Dask scheduler answers at {address!r} within {timeout_s:g} s ({reason});"
        " start one (dask scheduler) or check the address"
    )


def _call(function: Callable, args: tuple):
    return function(*args)


def run(function: Callable, args: Iterable[tuple], address: str):
    """Yield `function(*a)` for each batch's arguments `a`, in order, run on the cluster at `address`.

    Args:
        function: the batch function (`execute.run_batch`); a module-level
            function, so that the workers import it by name.
        args: one argument tuple per batch, taken as the cluster has room: a few batches per
            worker thread are in flight (IN_FLIGHT_PER_THREAD), so that the batches' jobs are
            never all held here at once.
        address: a Dask scheduler address ("tcp://host:8786"), or a
            `distributed.LocalCluster` / `Client`-compatible address object.

    Raises:
        ClusterError: no connection to the scheduler within CONNECT_TIMEOUT_S.
    """
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise RuntimeError(
            "--scheduler needs Dask distributed: pip install 'hillmt_mj[distributed]'"
            " (or -e '.[distributed]' in a checkout)"
        ) from None
    with _connect(address, CONNECT_TIMEOUT_S) as client:
        todo = iter(args)
        room = max(MIN_IN_FLIGHT, IN_FLIGHT_PER_THREAD * sum(client.nthreads().values()))
        window = collections.deque(
            client.submit(_call, function, a, pure=False) for a in itertools.islice(todo, room)
        )
        try:
            while window:
                result = window.popleft().result()
                following = next(todo, None)
                if following is not None:
                    window.append(client.submit(_call, function, following, pure=False))
                yield result
                del result
        finally:
            client.cancel(list(window))
