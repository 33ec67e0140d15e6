"""The control callback compiled to native code, from the laws in `muscle`.

`apply` is the whole of the numpy `_Plan.__call__` (every unit's activation
and CE rates, every drag site's world-frame drag written into xfrc_applied),
compiled by numba with no GIL and cached on disk. It reads a plan, two flat
arrays that `pack` builds from an engine `_Plan`, and reaches the mjData
arrays through the raw mjData pointer: each array's pointer sits at a fixed
offset in the mjData struct, which `data_offsets` finds once per process (and
checks against MuJoCo's own field order).

Two ways in:

- `apply(ints, floats, data_address)` from Python, for one plan (the
  Controller's slower path, which a user's `then` needs);
- `native_callback()`, a C function pointer for `mujoco.set_mjcb_control`.
  It is called with raw mjModel*/mjData* pointers, so it looks the model up in
  a process-wide table of registered models (`register`). Any mjData of a
  registered model works, in any thread, with no registration. A model that
  is not registered gets no control: the table counts those calls
  (`unknown_calls`), and `install.installed` raises after the block.

Drag rows are written per mjData, which the table records by address
(`written_data`), so that the Python side can take them out afterwards.
"""

from __future__ import annotations

import functools
import threading

import llvmlite.binding as llvm
import mujoco
import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from hillmt_mj.control import layout, schedule
from hillmt_mj.physics import muscle, unit_law, unit_step

#: Models the native callback can hold at once.
MAX_MODELS = 64
#: mjData addresses whose drag rows the table records.
MAX_DATA = 64

# The table's layout (int64 words).
_OFFSETS = 0  # byte offset in mjData of each DATA_FIELDS pointer (room for 16)
_MODEL_OFFSETS = 16  # byte offsets in mjModel of MODEL_SIZES, then of MODEL_ARRAYS' pointers
_N_SIZES = len(layout.MODEL_SIZES)
_UNKNOWN = 32  # calls with an unregistered model
_LAST_UNKNOWN = 33  # the last such model's address
_N_DATA = 34  # mjData addresses recorded
_DATA_OVERFLOW = 35  # drag writes to an mjData past MAX_DATA
_HIGH_ACTIVATION = 36  # set once a unit's activation passes HIGH_ACTIVATION
_COPIES = 37  # calls with an unregistered copy of a registered model
_TIME = 38  # byte offset of mjData's time (layout.time_offset)
_SLOTS = 40  # MAX_MODELS slots: model address, ints address, ints length, floats address, floats length
_SLOT = 5
_DATA = _SLOTS + _SLOT * MAX_MODELS
TABLE_LEN = _DATA + MAX_DATA

# The plan's header (ints); then _UNIT ints per unit, 3 per drag, the drag rows.
# n_units, n_drags, shared, n_rows, nu, na, nbody, nsite, nsensordata, nuserdata, then whether
# any unit takes the implicit step (`unit_step`) and whether the host is RK4. The plan's last
# float is the host's timestep (s).
_HEADER = 12
# Per unit, ints: its actuator, its first word in userdata (`files.STORE_WORDS`: the three
# states' rates, then its actuator's bias, minus the MT force), its states' addresses in act
# (activation, CE length change, CE work), clock_adr (its clock sensor in sensordata), schedule
# kind, its first float, its length, the law (0: the paper's, unit_law.LAW_DEGROOTE), its step
# (1: implicit, `unit_step`; 0: the explicit rates);
# floats: the unit's block (`unit_step.block`): f_max, v_max, k, a, b, the extensions
# (muscle.EXTENSION_FIELDS less f_max), MT rest length, the excitation's ctrlrange (lo, hi),
# then the De Groote law's `unit_law.parameters`. Schedules' floats come last.
_UNIT = 11
_LAW_FLOATS = unit_law.N_PARAMETERS
_UNIT_FLOATS = unit_step.BLOCK
#: An activation above this is reported once per Controller: the paper's law
#: settles at u/b = 1.6 under sustained excitation (docs/reuse.md).
HIGH_ACTIVATION = 1.05
_DRAG = 3  # site, body, root body
_DRAG_FLOATS = 4  # beta, then a blade's unit normal in the site's frame (zeros: every direction)

# The table lives in this process's memory; compiled code finds it through a
# symbol resolved when the code is loaded, so the cached code holds no address.
_SYMBOL = "hillmt_mj_control_table_v2"
_TABLE = np.zeros(TABLE_LEN, dtype=np.int64)
llvm.add_symbol(_SYMBOL, _TABLE.ctypes.data)
_LOCK = threading.Lock()


@intrinsic
def _table_address(typingctx):
    def codegen(context, builder, signature, args):
        table = builder.module.globals.get(_SYMBOL)
        if table is None:
            table = ir.GlobalVariable(builder.module, ir.IntType(64), name=_SYMBOL)
            table.linkage = "external"
        return builder.ptrtoint(table, ir.IntType(64))

    return types.int64(), codegen


@intrinsic
def _f64(typingctx, address):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return types.CPointer(types.float64)(types.int64), codegen


@intrinsic
def _i64(typingctx, address):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return types.CPointer(types.int64)(types.int64), codegen


@intrinsic
def _address(typingctx, pointer):
    def codegen(context, builder, signature, args):
        return builder.ptrtoint(args[0], ir.IntType(64))

    return types.int64(types.voidptr), codegen


_native = numba.njit(cache=True, nogil=True, error_model="numpy")


@_native
def _field(data, table, k, n):
    """mjData's k-th DATA_FIELDS array, n doubles, from the struct's pointer."""
    pointer = numba.carray(_i64(data + table[_OFFSETS + k]), (1,))[0]
    return numba.carray(_f64(pointer), (n,))


@_native
def _apply(ints, floats, data, table):
    n_units, n_drags, shared, n_rows = ints[0], ints[1], ints[2], ints[3]
    nu, na, nbody, nsite, nsensor, nuser = ints[4], ints[5], ints[6], ints[7], ints[8], ints[9]
    if n_units:
        ctrl = _field(data, table, 0, nu)
        act = _field(data, table, 1, na)
        length = _field(data, table, 2, nu)
        sensordata = _field(data, table, 8, nsensor)
        velocity = _field(data, table, 10, nu)
        store = _field(data, table, 11, nuser)
        implicit = ints[10] != 0
        h = floats[floats.shape[0] - 1]
        # Under RK4 the implicit rate, read at the step's first stage, is held over its later three
        # (d.time is past the clock's step-start time there), so that RK4 lands on the map too.
        later = False
        if implicit and ints[11] != 0 and n_units:
            time = numba.carray(_f64(data + table[_TIME]), (1,))[0]
            later = time - sensordata[ints[_HEADER + 5]] > 0.25 * h
        for j in range(n_units):
            i, f = _HEADER + _UNIT * j, _UNIT_FLOATS * j
            actuator, w, a = ints[i], ints[i + 1], ints[i + 2]
            activation = act[a]
            if activation > HIGH_ACTIVATION:
                table[_HIGH_ACTIVATION] = 1
            if ints[i + 6] != schedule.NONE:
                # The step's start time: the clock sensor, computed once per step.
                start = ints[i + 7]
                ctrl[actuator] = schedule.value_kernel(
                    ints[i + 6], floats[start : start + ints[i + 8]], sensordata[ints[i + 5]]
                )
            # The excitation within its actuator's ctrlrange, as MuJoCo would clamp it.
            u = min(max(ctrl[actuator], floats[f + 12]), floats[f + 13])
            if ints[i + 10] != 0:
                _implicit(ints[i + 9], floats[f : f + _UNIT_FLOATS], store, w, act, a, length[actuator],
                          velocity[actuator], u, h, later)  # fmt: skip
                continue
            if ints[i + 9] == unit_law.LAW_DEGROOTE:
                _degroote(floats, f + 14, store, w, act[a + 1], length[actuator], activation, u)
                continue
            # The actuator's length is the MT tendon's (gear 1), less its rest length.
            stretch = length[actuator] - floats[f + 11] - act[a + 1]
            force = muscle.see_force_kernel(stretch, floats[f + 2])
            store[w] = muscle.activation_rate_kernel(u, activation, floats[f + 3], floats[f + 4])
            scale = muscle.capacity_scale_kernel(
                act[a + 1],
                act[a + 2],
                floats[f + 5],
                floats[f + 6],
                floats[f + 7],
                floats[f + 8],
                floats[f + 9],
                floats[f + 10],
                floats[f],
            )
            shortening = muscle.ce_shortening_velocity_kernel(
                force, activation, floats[f], floats[f + 1], scale
            )
            store[w + 1] = -shortening
            work_rate = 0.0
            if floats[f + 9] != 0.0:
                work_rate = muscle.shortening_work_rate_kernel(force, shortening)
            store[w + 2] = work_rate
            store[w + 3] = muscle.see_bias_kernel(act[a + 1], length[actuator], floats[f + 11], floats[f + 2])
    if n_drags:
        cvel = _field(data, table, 3, 6 * nbody)
        com = _field(data, table, 4, 3 * nbody)
        site_xpos = _field(data, table, 5, 3 * nsite)
        xipos = _field(data, table, 6, 3 * nbody)
        xfrc = _field(data, table, 7, 6 * nbody)
        xmat = _field(data, table, 9, 9 * nsite)
        rows = _HEADER + _UNIT * n_units + _DRAG * n_drags
        if shared:  # sites that share a body add up
            for r in range(n_rows):
                for c in range(6):
                    xfrc[6 * ints[rows + r] + c] = 0.0
        for j in range(n_drags):
            i = _HEADER + _UNIT * n_units + _DRAG * j
            s, b, root = 3 * ints[i], ints[i + 1], 3 * ints[i + 2]
            w0, w1, w2 = cvel[6 * b], cvel[6 * b + 1], cvel[6 * b + 2]
            # cvel is [angular; linear at the subtree com of the root], world frame:
            # move the linear part to the site.
            a0 = site_xpos[s] - com[root]
            a1 = site_xpos[s + 1] - com[root + 1]
            a2 = site_xpos[s + 2] - com[root + 2]
            v0 = cvel[6 * b + 3] + (w1 * a2 - w2 * a1)
            v1 = cvel[6 * b + 4] + (w2 * a0 - w0 * a2)
            v2 = cvel[6 * b + 5] + (w0 * a1 - w1 * a0)
            g = _UNIT_FLOATS * n_units + _DRAG_FLOATS * j
            beta, n0, n1, n2 = floats[g], floats[g + 1], floats[g + 2], floats[g + 3]
            if n0 == 0.0 and n1 == 0.0 and n2 == 0.0:
                speed = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
                f0 = muscle.drag_kernel(v0, speed, beta)
                f1 = muscle.drag_kernel(v1, speed, beta)
                f2 = muscle.drag_kernel(v2, speed, beta)
            else:
                # A blade meets only the velocity along its normal, turned with its site.
                x = 3 * s  # site_xmat is 9 a site, row-major; s is 3 a site
                e0 = xmat[x] * n0 + xmat[x + 1] * n1 + xmat[x + 2] * n2
                e1 = xmat[x + 3] * n0 + xmat[x + 4] * n1 + xmat[x + 5] * n2
                e2 = xmat[x + 6] * n0 + xmat[x + 7] * n1 + xmat[x + 8] * n2
                along = v0 * e0 + v1 * e1 + v2 * e2
                f = muscle.drag_kernel(along, abs(along), beta)
                f0, f1, f2 = f * e0, f * e1, f * e2
            r0 = site_xpos[s] - xipos[3 * b]
            r1 = site_xpos[s + 1] - xipos[3 * b + 1]
            r2 = site_xpos[s + 2] - xipos[3 * b + 2]
            out = (f0, f1, f2, r1 * f2 - r2 * f1, r2 * f0 - r0 * f2, r0 * f1 - r1 * f0)
            for c in range(6):
                if shared:
                    xfrc[6 * b + c] += out[c]
                else:
                    xfrc[6 * b + c] = out[c]
        _record(data, table)


@_native
def _implicit(law, p, store, w, act, a, mt_length, mt_velocity, u, h, later):
    """A unit's implicit step rates (`unit_step.step_rates_kernel`) and its MT force at this stage."""
    activation, state, work = act[a], act[a + 1], act[a + 2]
    if not later:
        r = unit_step.step_rates_kernel(law, p, h, u, activation, state, work, mt_length, mt_velocity)
        store[w] = r[0]
        store[w + 1] = r[1]
        store[w + 2] = r[2]
    store[w + 3] = unit_step.bias_kernel(law, p, state, activation, mt_length, work)


@_native
def _degroote(floats, g, store, w, fiber, mt_length, activation, u):
    """A De Groote unit's rates and MT force (`unit_law.rates_kernel`), its parameters at floats[g:]."""
    rate, fiber_rate, force = unit_law.rates_kernel(
        mt_length, activation, fiber, u,
        floats[g], floats[g + 1], floats[g + 2], floats[g + 3], floats[g + 4], floats[g + 5],
        floats[g + 6], floats[g + 7], floats[g + 8], floats[g + 9], floats[g + 10], floats[g + 11],
        floats[g + 12], floats[g + 13], floats[g + 14], floats[g + 15], floats[g + 16], floats[g + 17],
        floats[g + 18],
    )  # fmt: skip
    store[w] = rate
    store[w + 1] = fiber_rate
    store[w + 2] = 0.0
    store[w + 3] = -force


@_native
def _record(data, table):
    """Note an mjData this plan wrote drag rows to."""
    n = table[_N_DATA]
    for k in range(n):
        if table[_DATA + k] == data:
            return
    if n < MAX_DATA:
        table[_DATA + n] = data
        table[_N_DATA] = n + 1
    else:
        table[_DATA_OVERFLOW] += 1


@_native
def _size(model, table, k):
    return numba.carray(_i64(model + table[_MODEL_OFFSETS + k]), (1,))[0]


@_native
def _same_structure(a, b, table):
    """Whether model a is a copy of model b: MODEL_SIZES and MODEL_ARRAYS equal."""
    for k in range(_N_SIZES):
        if _size(a, table, k) != _size(b, table, k):
            return False
    lengths = (_size(b, table, 7), 10 * _size(b, table, 2), 10 * _size(b, table, 2))
    for k in range(3):
        offset = table[_MODEL_OFFSETS + _N_SIZES + k]
        x = numba.carray(_f64(numba.carray(_i64(a + offset), (1,))[0]), (lengths[k],))
        y = numba.carray(_f64(numba.carray(_i64(b + offset), (1,))[0]), (lengths[k],))
        for i in range(lengths[k]):
            if x[i] != y[i]:
                return False
    return True


@_native
def _slot_apply(table, slot, data):
    ints = numba.carray(_i64(table[slot + 1]), (table[slot + 2],))
    floats = numba.carray(_f64(table[slot + 3]), (table[slot + 4],))
    _apply(ints, floats, data, table)


@_native
def _control(model, data):
    table = numba.carray(_i64(_table_address()), (TABLE_LEN,))
    for k in range(MAX_MODELS):
        slot = _SLOTS + _SLOT * k
        if table[slot] == model:
            _slot_apply(table, slot, data)
            return
    # A copy of a registered model (copy, deepcopy, pickle, rollout's models)
    # has its structure, so its plan: drive it with that, read afresh each call.
    for k in range(MAX_MODELS):
        slot = _SLOTS + _SLOT * k
        if table[slot] != 0 and _same_structure(model, table[slot], table):
            table[_COPIES] += 1
            _slot_apply(table, slot, data)
            return
    table[_UNKNOWN] += 1
    table[_LAST_UNKNOWN] = model


@_native
def _apply_one(ints, floats, data):
    _apply(ints, floats, data, numba.carray(_i64(_table_address()), (TABLE_LEN,)))


def apply(ints: np.ndarray, floats: np.ndarray, data: mujoco.MjData) -> None:
    """Run one packed plan on an MjData (the compiled `_Plan.__call__`)."""
    data_offsets()  # the table must hold the offsets before any call (a direct call may come first)
    _apply_one(ints, floats, data._address)


@functools.cache
def native_callback():
    """The compiled callback as a ctypes function pointer for `mujoco.set_mjcb_control`."""
    data_offsets()  # the table must hold the offsets before any call
    model_offsets()

    @numba.cfunc(types.void(types.voidptr, types.voidptr), nogil=True, cache=True, error_model="numpy")
    def control(model, data):
        _control(_address(model), _address(data))

    return control.ctypes


def pack(plan, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """A `_Plan`'s indices and parameters as the flat (int64, float64) arrays `apply` reads."""
    header = [len(plan.units), len(plan.drags), int(plan.drag_shared), len(plan.drag_rows)]
    ints = header + [model.nu, model.na, model.nbody, model.nsite, model.nsensordata, model.nuserdata]
    ints += [int(plan.implicit), int(model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4)]
    floats = []
    tail = []  # the schedules' floats, placed after the drags'
    tail_start = _UNIT_FLOATS * len(plan.units) + _DRAG_FLOATS * len(plan.drags)
    for j, u in enumerate(plan.units):
        kind, data = plan.schedule_codes[j]
        ints += [u.actuator, u.store_adr, u.activation_adr, u.ce_adr, u.work_adr]
        ints += [u.clock_adr, kind, tail_start + len(tail), len(data)]
        ints += [int(plan.laws[j]), int(plan.implicit_units[j])]
        tail += data
        floats += list(plan.blocks[j])
    for d in plan.drags:
        ints += [d.site, d.body, int(model.body_rootid[d.body])]
        floats += [d.beta_kg_per_m, *(d.normal or (0.0, 0.0, 0.0))]
    ints += [int(r) for r in plan.drag_rows]
    floats += tail + [float(model.opt.timestep)]  # the host's step, last
    return np.array(ints, dtype=np.int64), np.array(floats, dtype=np.float64)


@functools.cache
def data_offsets() -> tuple[int, ...]:
    """`layout.data_offsets`, written once into the table the compiled code reads."""
    offsets = layout.data_offsets()
    _TABLE[_OFFSETS : _OFFSETS + len(offsets)] = offsets
    _TABLE[_TIME] = layout.time_offset()
    return offsets


@functools.cache
def model_offsets() -> tuple[int, ...]:
    """`layout.model_offsets`, written once into the table the compiled code reads."""
    offsets = layout.model_offsets()
    _TABLE[_MODEL_OFFSETS : _MODEL_OFFSETS + len(offsets)] = offsets
    return offsets


check_data = layout.check_data


# Registration of models for the native callback: refcounted, so nested or
# repeated installs of the same model share one slot.
_held: dict[int, list] = {}


def register(model: mujoco.MjModel, ints: np.ndarray, floats: np.ndarray) -> None:
    """Let the native callback drive `model` with a packed plan (kept alive while registered)."""
    data_offsets()
    model_offsets()
    with _LOCK:
        address = model._address
        if address in _held:
            _held[address][3] += 1
            return
        free = [k for k in range(MAX_MODELS) if _TABLE[_SLOTS + _SLOT * k] == 0]
        if not free:
            raise RuntimeError(f"hillmt_mj.compiled: more than {MAX_MODELS} models registered at once")
        slot = _SLOTS + _SLOT * free[0]
        _TABLE[slot + 1 : slot + 5] = (ints.ctypes.data, ints.size, floats.ctypes.data, floats.size)
        _TABLE[slot] = address  # last: a reader sees the model only once its plan is in place
        _held[address] = [model, ints, floats, 1, slot]


def unregister(model: mujoco.MjModel) -> None:
    """Undo one `register` of `model`; the slot empties with the last."""
    with _LOCK:
        entry = _held.get(model._address)
        if entry is None:
            return
        entry[3] -= 1
        if entry[3] == 0:
            _TABLE[entry[4]] = 0
            del _held[model._address]


def reset_counters() -> None:
    """Zero the unknown-model and copy counts, the record of mjData written and the high-activation flag."""
    _TABLE[_UNKNOWN : _COPIES + 1] = 0
    _TABLE[_DATA:] = 0


def copy_calls() -> int:
    """Calls of the native callback, since `reset_counters`, with a copy of a registered model."""
    return int(_TABLE[_COPIES])


def high_activation() -> bool:
    """Whether a unit's activation passed HIGH_ACTIVATION since `reset_counters`."""
    return bool(_TABLE[_HIGH_ACTIVATION])


def unknown_calls() -> int:
    """Calls of the native callback, since `reset_counters`, with a model not registered."""
    return int(_TABLE[_UNKNOWN])


def written_data() -> tuple[set[int], int]:
    """mjData addresses given drag rows since `reset_counters`, and how many writes went unrecorded."""
    n = int(_TABLE[_N_DATA])
    return {int(a) for a in _TABLE[_DATA : _DATA + n]}, int(_TABLE[_DATA_OVERFLOW])
