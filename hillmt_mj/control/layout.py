"""Where the compiled callback finds MuJoCo's arrays: byte offsets in the mjData and mjModel structs.

Found once per process from probe models and MuJoCo's own field lists, and
checked on a second probe of other sizes, so a MuJoCo whose layout differs
fails at once with a one-line RuntimeError instead of reading the wrong memory.
"""

from __future__ import annotations

import ctypes
import functools

import mujoco
from mujoco.introspect import structs

#: mjData's arrays that the callback reads or writes, in the plan's offset order (at most 16).
DATA_FIELDS = (
    "ctrl",
    "act",
    "actuator_length",
    "cvel",
    "subtree_com",
    "site_xpos",
    "xipos",
    "xfrc_applied",
    "sensordata",
    "site_xmat",
    "actuator_velocity",
    "userdata",
    "act_dot",
)
#: What makes an unregistered model a copy of a registered one: these sizes
#: and arrays equal (the plan's ids follow from them; the numerics are the units').
MODEL_SIZES = ("nq", "nv", "nu", "na", "nbody", "nsite", "nsensordata", "nnumericdata", "nuserdata")
MODEL_ARRAYS = ("numeric_data", "actuator_gainprm", "actuator_biasprm")
#: mjModel's arrays the unit actuators' callbacks (`see`) read: where each one's states and words are.
CALLBACK_ARRAYS = ("actuator_actadr", "actuator_dynprm")


@functools.cache
def data_offsets() -> tuple[int, ...]:
    """Byte offsets of DATA_FIELDS' pointers in the mjData struct, found and checked once.

    Found from a probe mjData's struct and MuJoCo's own field list, checked on
    a second probe of another size; `check_data` checks them on any mjData.
    Written into the table.

    Raises:
        RuntimeError: the layout is not what the callback relies on.
    """
    # mjData's arrays are one run of pointers, in MuJoCo's field order from
    # qpos on: find qpos's and check every field at its place in that run.
    # (Scanning for each address alone is fooled by empty arrays, which share
    # the next array's address.)
    order = [f.name for f in structs.STRUCTS["mjData"].fields]
    places = {f: 8 * (order.index(f) - order.index("qpos")) for f in DATA_FIELDS}
    probes = [mujoco.MjData(_probe_model(n)) for n in (1, 3)]
    d = probes[0]
    found = None
    for offset in range(0, 1 << 22, 8):
        if _pointer_at(d, offset) == d.qpos.ctypes.data and all(
            _pointer_at(d, offset + p) == getattr(d, f).ctypes.data for f, p in places.items()
        ):
            found = {f: offset + p for f, p in places.items()}
            break
    if found is None:
        raise RuntimeError("hillmt_mj.compiled: cannot find mjData's array pointers")
    for d in probes:
        if any(_pointer_at(d, found[f]) != getattr(d, f).ctypes.data for f in DATA_FIELDS):
            raise RuntimeError("hillmt_mj.compiled: mjData's array pointers move between mjData")
    return tuple(found[f] for f in DATA_FIELDS)


@functools.cache
def time_offset() -> int:
    """Byte offset of mjData's `time` (a double in the struct), found on a probe by its value and checked.

    The implicit unit step reads it under RK4, beside the clock sensor's
    step-start time, to tell the step's later stages from its first.

    Raises:
        RuntimeError: the layout is not what the callback relies on.
    """
    probes = [mujoco.MjData(_probe_model(n)) for n in (1, 3)]
    marks = (1234.5678901234567, -9876.54321098765)
    probes[0].time = marks[0]
    found = None
    for offset in range(0, 1 << 22, 8):
        if ctypes.c_double.from_address(probes[0]._address + offset).value == marks[0]:
            found = offset
            break
    if found is None:
        raise RuntimeError("hillmt_mj.compiled: cannot find mjData.time")
    for d, mark in zip(probes, marks, strict=True):
        d.time = mark
        if ctypes.c_double.from_address(d._address + found).value != mark:
            raise RuntimeError("hillmt_mj.compiled: mjData.time is not where the compiled callback reads it")
    return found


def _pointer_at(d: mujoco.MjData, offset: int) -> int:
    return ctypes.c_uint64.from_address(d._address + offset).value


def check_data(d: mujoco.MjData) -> None:
    """Raise RuntimeError unless d's struct holds its arrays where the callback reads them."""
    for f, offset in zip(DATA_FIELDS, data_offsets(), strict=True):
        array = getattr(d, f)
        # An empty array's address means nothing (it may be the next array's): nothing is read there.
        if array.size and _pointer_at(d, offset) != array.ctypes.data:
            raise RuntimeError(f"hillmt_mj.compiled: mjData.{f} is not where the compiled callback reads it")


def _probe_model(n: int) -> mujoco.MjModel:
    """A small model with every array the callback reads non-empty (n bodies)."""
    bodies = "".join(
        f'<body name="b{i}"><joint name="j{i}"/><geom size=".1"/><site name="s{i}"/></body>' for i in range(n)
    )
    actuators = "".join(f'<general joint="j{i}" dyntype="integrator"/>' for i in range(n))
    sensors = "".join(f'<clock name="c{i}"/>' for i in range(n))
    numerics = "".join(f'<numeric name="n{i}" data="{i}"/>' for i in range(n))
    return mujoco.MjModel.from_xml_string(
        f'<mujoco><size nuserdata="{n}"/><worldbody>{bodies}</worldbody><actuator>{actuators}</actuator>'
        f"<sensor>{sensors}</sensor><custom>{numerics}</custom></mujoco>"
    )


@functools.cache
def model_offsets() -> tuple[int, ...]:
    """Byte offsets in mjModel of MODEL_SIZES, then of MODEL_ARRAYS' and CALLBACK_ARRAYS' pointers.

    Found once per process.

    The sizes are the struct's first fields, one int64 each in MuJoCo's field
    order; each array's pointer is found by its value in a probe model. Both
    are checked on a second probe of other sizes.

    Raises:
        RuntimeError: the layout is not what the callback relies on.
    """
    fields = structs.STRUCTS["mjModel"].fields
    order = [f.name for f in fields]
    sizes = {}
    for name in MODEL_SIZES:
        if any(str(f.type) != "mjtSize" for f in fields[: order.index(name) + 1]):
            raise RuntimeError(f"hillmt_mj.compiled: mjModel.{name} is not among its leading int64 sizes")
        sizes[name] = 8 * order.index(name)
    probes = [_probe_model(n) for n in (1, 3)]
    m = probes[0]
    # Each array's pointer is found by its value: the first word that holds it, read one word
    # at a time from the first array's (qpos0's) on, so that the scan stops inside the struct.
    base = _find_word(m._address, m.qpos0.ctypes.data, start=0)
    if base is None:
        raise RuntimeError("hillmt_mj.compiled: cannot find mjModel's array pointers")
    arrays = {}
    for name in MODEL_ARRAYS + CALLBACK_ARRAYS:
        offset = _find_word(m._address, getattr(m, name).ctypes.data, start=base)
        if offset is None:
            raise RuntimeError(f"hillmt_mj.compiled: cannot find mjModel.{name}'s pointer")
        arrays[name] = offset
    for m in probes:
        for name, offset in sizes.items():
            if ctypes.c_int64.from_address(m._address + offset).value != getattr(m, name):
                raise RuntimeError(f"hillmt_mj.compiled: mjModel.{name} is not where the callback reads it")
        for name, offset in arrays.items():
            if ctypes.c_uint64.from_address(m._address + offset).value != getattr(m, name).ctypes.data:
                raise RuntimeError(f"hillmt_mj.compiled: mjModel.{name} is not where the callback reads it")
    return tuple(sizes[n] for n in MODEL_SIZES) + tuple(arrays[n] for n in MODEL_ARRAYS + CALLBACK_ARRAYS)


def _find_word(address: int, value: int, *, start: int, limit: int = 1 << 16) -> int | None:
    """The first byte offset from `start` (a multiple of 8) at which the struct at `address` holds `value`."""
    for offset in range(start, limit, 8):
        if ctypes.c_uint64.from_address(address + offset).value == value:
            return offset
    return None
