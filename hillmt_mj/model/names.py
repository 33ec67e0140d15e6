"""Name lookups in a compiled model through a table built once per model.

MuJoCo's named accessors (`MjModel.numeric(name)`, `.actuator(name)`, ...)
are cheap on a name the model holds, but on one it lacks they raise a
KeyError whose message lists every name of that kind: about 420 us a call
on a 128-copy batch (2,816 numerics), growing with the model. Reading a
unit's optional numerics and elements back asks for many names a model
lacks (issue 40: 103,000 lookups, 9 s of a 1,000-condition sweep). Here a
kind's names are read once per model into a dict, kept while the model
lives; a compiled model's names never change.
"""

from __future__ import annotations

import threading
import weakref

import mujoco

#: Per model, per object kind, each name's id.
_TABLES: weakref.WeakKeyDictionary[mujoco.MjModel, dict[int, dict[str, int]]] = weakref.WeakKeyDictionary()
#: Sweeps read models back on threads: one table built at a time.
_LOCK = threading.Lock()

#: How many elements a model holds of each kind a unit's read-back looks up.
_COUNTS = {
    mujoco.mjtObj.mjOBJ_NUMERIC: "nnumeric",
    mujoco.mjtObj.mjOBJ_ACTUATOR: "nu",
    mujoco.mjtObj.mjOBJ_BODY: "nbody",
    mujoco.mjtObj.mjOBJ_JOINT: "njnt",
    mujoco.mjtObj.mjOBJ_SENSOR: "nsensor",
    mujoco.mjtObj.mjOBJ_SITE: "nsite",
    mujoco.mjtObj.mjOBJ_TENDON: "ntendon",
}


def table(model: mujoco.MjModel, kind: mujoco.mjtObj) -> dict[str, int]:
    """Every name of one kind in `model`, to its id; built on the first call per model and kind.

    Args:
        model: a compiled model.
        kind: one of the kinds in `_COUNTS` (numeric, actuator, body, joint,
            sensor, site, tendon).

    Returns:
        name -> id; unnamed elements are left out. Do not modify it: it is shared.
    """
    kinds = _TABLES.get(model)
    found = None if kinds is None else kinds.get(kind)
    if found is not None:
        return found
    with _LOCK:
        kinds = _TABLES.setdefault(model, {})
        found = kinds.get(kind)
        if found is None:
            found = {}
            for i in range(getattr(model, _COUNTS[kind])):
                name = mujoco.mj_id2name(model, kind, i)
                if name:
                    found[name] = i
            kinds[kind] = found
    return found


def find(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    """The id of the element of this kind named `name`, or -1 where `model` has none."""
    return table(model, kind).get(name, -1)


def numeric(model: mujoco.MjModel, name: str) -> float | None:
    """The first value of the numeric `name` (read from the model now), or None where it has none."""
    i = table(model, mujoco.mjtObj.mjOBJ_NUMERIC).get(name)
    if i is None:
        return None
    # A compiled numeric holds at least one value (MuJoCo refuses a size of 0).
    return float(model.numeric_data[model.numeric_adr[i]])
