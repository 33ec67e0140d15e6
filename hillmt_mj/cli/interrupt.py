"""Ctrl-C noted as it arrives, so that it ends a command as an interruption whatever it lands in.

Python raises KeyboardInterrupt at whatever bytecode runs when SIGINT comes.
Inside a pybind11 call's argument conversion (MuJoCo's `MjSpec` setters,
say) pybind11 swallows it and raises a TypeError instead ("incompatible
function arguments"), which would end the command in a traceback with exit
status 1. The handler here notes the signal before it raises, and the
command's end (`cli.main`) reports any failure after it as the interruption:
one line and exit status 130.
"""

from __future__ import annotations

import contextlib
import signal
import threading

_received = threading.Event()


def _note_and_interrupt(signum, frame):
    _received.set()
    signal.default_int_handler(signum, frame)  # raises KeyboardInterrupt


@contextlib.contextmanager
def watched():
    """Note SIGINT inside the block (none noted yet), where Python's default handler is in place.

    Only in the main thread, where Python runs signal handlers. A SIGINT
    ignored (a shell's background job) or handled by the host program stays
    as it is; the handler before the block is put back after it.
    """
    _received.clear()
    mine = threading.current_thread() is threading.main_thread()
    mine = mine and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    if mine:
        signal.signal(signal.SIGINT, _note_and_interrupt)
    try:
        yield
    finally:
        if mine:
            signal.signal(signal.SIGINT, signal.default_int_handler)


def received() -> bool:
    """Whether SIGINT has come inside the last `watched` block."""
    return _received.is_set()
