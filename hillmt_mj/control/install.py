"""Installing the Controller: `installed` for one block, `shared` for threads that each run their own.

mjcb_control and mjcb_act_dyn are MuJoCo globals, shared by every thread of
the process, so one installation holds them at a time. `installed` takes
them for its block and gives them back after. A runner whose threads each
step their own models under their own Controller holds one `shared`
installation around all of them instead: the compiled callback is installed
once, and each thread's `installed` block only registers its models into it
(the native callback finds any registered model from any thread, with no
GIL) and takes them out again after.
"""

from __future__ import annotations

import contextlib
import threading

import mujoco

# One installation at a time, process-wide: a Controller's, or a shared one.
_INSTALL_LOCK = threading.Lock()
_holder: list = [None]


class InstallationError(RuntimeError):
    """A Controller installed while another is, or while mjcb_act_dyn belongs to someone else."""


class _Shared:
    """The holder of a `shared` installation: the Controllers joined now, each with its thread and depth."""

    def __init__(self) -> None:
        self.joined: dict[int, list] = {}


@contextlib.contextmanager
def shared():
    """Install the compiled callback once for a block in which threads each run their own Controllers.

    Inside, an `installed(controller, ...)` block of a compiled Controller
    with no `then`, from any thread, registers the controller's models into
    this installation and unregisters them after, rather than installing
    the callbacks itself; two threads then step at once, neither taking the
    other's callback away. The sweep runner holds one around its threads
    (`sweeps.execute`, `--workers threads`).

    The native callback's counters are this installation's, reset once at
    its start: a block's high-activation warning covers every thread's
    models since then. Neither the drag record (which other threads' mjData
    fill) nor the calls with an unregistered model are checked: any MuJoCo
    call that runs the control callback on a model no block has registered
    yet (`mj_setConst` while another thread builds its batch, a layout
    probe) counts there, and is left alone as before, doing nothing. The
    runner names every mjData it steps, and registers every model it
    steps before its first step.

    Raises:
        InstallationError: at entry, a Controller or another shared
            installation is installed, or mjcb_act_dyn belongs to someone
            else; inside, a Controller that runs from Python (numpy, or a
            `then`) is installed, which would need mjcb_control for itself.
    """
    from hillmt_mj.control import compiled, see

    # The pointers first, made in this thread: making them compiles probe models.
    act_dyn = see.native_act_dyn()
    control = compiled.native_callback()
    act_bias = see.native_see_bias()
    holder = _Shared()
    with _INSTALL_LOCK:
        _refuse_if_taken(_holder[0])
        _holder[0] = holder
    previous = mujoco.get_mjcb_control()
    try:
        compiled.reset_counters()
        mujoco.set_mjcb_control(control)
        mujoco.set_mjcb_act_dyn(act_dyn)
        mujoco.set_mjcb_act_bias(act_bias)
        yield
    finally:
        mujoco.set_mjcb_act_bias(None)
        mujoco.set_mjcb_act_dyn(None)
        mujoco.set_mjcb_control(previous)
        with _INSTALL_LOCK:
            _holder[0] = None


def is_installed(callback) -> bool:
    """Whether callback is installed now (`installed`), alone or joined to a `shared` installation."""
    holder = _holder[0]
    if isinstance(holder, _Shared):
        return id(callback) in holder.joined
    return holder is not None and holder[0] is callback


def _refuse_if_taken(holder) -> None:
    """Raise InstallationError where the callbacks are taken (call under _INSTALL_LOCK)."""
    if holder is not None:
        by = "a shared installation" if isinstance(holder, _Shared) else f"thread {holder[2]!r}"
        raise InstallationError(
            f"another hillmt_mj Controller is installed (by {by}); install one at a time:"
            " one Controller drives any number of models, and mujoco.rollout(nthread=...) runs threads"
            " under one installation"
        )
    if mujoco.get_mjcb_act_dyn() is not None:
        raise InstallationError(
            "mjcb_act_dyn is installed by something else; hillmt_mj's units need it for their states"
        )
    if mujoco.get_mjcb_act_bias() is not None:
        raise InstallationError(
            "mjcb_act_bias is installed by something else; hillmt_mj's units need it for their MT force"
        )


@contextlib.contextmanager
def _joined(callback, holder: _Shared):
    """An `installed` block inside a shared installation: the Controller's models registered, then not."""
    me = threading.get_ident()
    with _INSTALL_LOCK:
        entry = holder.joined.get(id(callback))
        if entry is not None and entry[0] != me:
            raise InstallationError(
                "this Controller is installed by another thread of the shared installation: give each"
                " thread its own"
            )
        if entry is None:
            try:
                joined = callback._join()
            except BaseException:
                callback._uninstall(shared=True)  # whatever it registered before it failed
                raise
            if joined is callback:
                callback._uninstall(shared=True)
                raise InstallationError(
                    "a Controller that runs from Python (compiled=False, or a then) cannot join a shared"
                    " installation: it needs mjcb_control for itself"
                )
            entry = holder.joined[id(callback)] = [me, 0]
        entry[1] += 1
    if entry[1] > 1:  # again in the same thread (a block around `record`): the outer block takes it out
        try:
            yield callback
        finally:
            with _INSTALL_LOCK:
                entry[1] -= 1
        return
    problem = None
    try:
        yield callback
    finally:
        with _INSTALL_LOCK:
            del holder.joined[id(callback)]
            try:
                problem = callback._uninstall(shared=True)
            finally:
                callback.release()
    if problem is not None:
        raise problem


def _check_arguments(callback, data) -> None:
    """Refuse, before anything is installed, a callback that is none and data that are not mjData."""
    if not callable(callback):
        got = "None" if callback is None else f"{type(callback).__name__} {callback!r}"
        raise ValueError(
            f"installed needs a hillmt_mj.Controller (or a control callable f(m, d)), got {got}:"
            " installed(hillmt_mj.Controller(m), d)"
        )
    for d in data:
        if not isinstance(d, mujoco.MjData):
            raise ValueError(
                f"installed(controller, *data): each of data must be a mujoco.MjData the block steps,"
                f" got {type(d).__name__}"
            )


@contextlib.contextmanager
def installed(callback, *data: mujoco.MjData):
    """Install `callback` as mjcb_control for a block; restore the old one after.

    Args:
        callback: a `Controller` (or any control callable).
        *data: the mjData the block steps (`Controller.bind`): a Controller
            reads their models before the first step, and takes its drag
            forces back out of them when the block ends. The compiled
            callback cannot find either by itself inside MuJoCo; the plain
            path finds every mjData it drives.

    A `Controller` comes with the units' `mjcb_act_dyn` (their states move
    only while it is installed), one at a time in the whole process: a second
    `installed` block, from any thread, raises `InstallationError` at entry.
    (Drive several models from one Controller, or several threads under one
    block: `mujoco.rollout(nthread=...)`; or let each thread install its
    own compiled Controller inside one `shared` installation.) The previous callbacks come back
    even when the block raises, and the Controller takes its drag forces out
    of xfrc_applied, so that none is left behind. A compiled `Controller`
    goes in as its native function pointer, and raises `UnknownModelError`
    after the block if that met a model it had not read. Any other callable
    is simply installed as mjcb_control for the block.

    Raises:
        ValueError: at entry, callback is not callable (None, a string) or
            one of data is not an mjData; nothing is installed.
    """
    _check_arguments(callback, data)
    install = getattr(callback, "_install", None)
    if install is None:
        previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(callback)
        try:
            yield callback
        finally:
            mujoco.set_mjcb_control(previous)
        return
    from hillmt_mj.control import see

    for d in data:
        callback.bind(d)
    me = threading.get_ident()
    with _INSTALL_LOCK:
        holder = _holder[0]
        if isinstance(holder, _Shared):
            nested = "shared"
        elif holder is not None and holder[0] is callback and holder[1] == me:
            # The same Controller again in the same thread (a block around `record`,
            # which installs it too): it is in place already, and the outer block takes it out.
            nested = "again"
        else:
            _refuse_if_taken(holder)
            _holder[0] = (callback, me, threading.current_thread().name)
            nested = None
    if nested == "shared":
        with _joined(callback, holder):
            yield callback
        return
    if nested:
        yield callback
        return
    previous = mujoco.get_mjcb_control()
    problem = None
    try:
        # The pointers first: making them compiles probe models, which calls any installed callback.
        act_dyn = see.native_act_dyn()
        act_bias = see.native_see_bias()
        control = install()
        mujoco.set_mjcb_control(control)
        mujoco.set_mjcb_act_dyn(act_dyn)
        # The units' MT force (control/see.py).
        mujoco.set_mjcb_act_bias(act_bias)
        yield callback
    finally:
        mujoco.set_mjcb_act_bias(None)
        mujoco.set_mjcb_act_dyn(None)
        mujoco.set_mjcb_control(previous)
        try:
            problem = callback._uninstall()
            callback.release()
        finally:
            with _INSTALL_LOCK:
                _holder[0] = None
    if problem is not None:
        raise problem


@contextlib.contextmanager
def open_loop():
    """A block in which the units' states integrate the rates in their words of userdata, with no Controller.

    For replaying recorded ctrl and userdata open loop (the benchmark's
    floor): only the units' actuator callbacks (`see.native_act_dyn`, d(act)/dt
    = the recorded rates, which is what a dyntype="integrator" state would do
    with them in ctrl, and `see.native_see_bias`, the recorded MT force) are
    installed.

    Raises:
        RuntimeError: mjcb_act_dyn is installed already (a Controller's block, say).
    """
    from hillmt_mj.control import see

    if mujoco.get_mjcb_act_dyn() is not None:
        raise RuntimeError("open_loop: mjcb_act_dyn is installed already (inside a Controller's block?)")
    mujoco.set_mjcb_act_dyn(see.native_act_dyn())
    mujoco.set_mjcb_act_bias(see.native_see_bias())
    try:
        yield
    finally:
        mujoco.set_mjcb_act_bias(None)
        mujoco.set_mjcb_act_dyn(None)
