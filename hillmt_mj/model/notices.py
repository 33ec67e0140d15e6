"""MuJoCo's notice of an empty attach prefix, silenced around the project's own calls that cause it.

MuJoCo says "Attaching a spec with an empty prefix may prevent the model from
being saved correctly" twice: printed on stderr (and logged to
MUJOCO_LOG.TXT) by its warning handler at the attach itself, whatever
Python's warning filters say, and as a Python UserWarning at each compile of
the spec. The project attaches with an empty prefix on purpose (the paper's
unit keeps its file's names: `pulley.build_model`), and myo-sim composes
myoLeg that way (`myo_sim.load_spec("myolegs")`): 31 printed lines per `hillmt
myo`. `empty_prefix_quiet` drops that one message, in both forms, inside its
block only; every other MuJoCo warning goes on as before.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import warnings
from collections.abc import Iterator

import mujoco

#: The start of MuJoCo's notice (engine's user/user_model.cc, its attach).
EMPTY_PREFIX = "Attaching a spec with an empty prefix"

_LOCK = threading.Lock()
_depth = 0
_before = None


def _handler(message: str) -> None:
    """MuJoCo's warning handler inside a block: the notice dropped, anything else passed on."""
    if message.startswith(EMPTY_PREFIX):
        return
    if _before is not None:
        _before(message)
        return
    # No handler was set: what MuJoCo's own does (engine_util_errmem.c, mju_warning).
    sys.stderr.write(f"WARNING: {message}\n\n")
    mujoco.mju_writeLog("WARNING", message)


@contextlib.contextmanager
def empty_prefix_quiet() -> Iterator[None]:
    """Silence MuJoCo's empty-prefix notice (printed and warned) inside the block.

    MuJoCo's warning handler is one for the process: the first block to open
    installs the filtering one, the last to close puts back the one before
    (blocks in several threads share it). Python's filter is this thread's
    `warnings.catch_warnings`.
    """
    global _depth, _before
    with _LOCK:
        if _depth == 0:
            _before = mujoco.get_mju_user_warning()
            mujoco.set_mju_user_warning(_handler)
        _depth += 1
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=EMPTY_PREFIX)
            yield
    finally:
        with _LOCK:
            _depth -= 1
            if _depth == 0:
                mujoco.set_mju_user_warning(_before)
                _before = None
