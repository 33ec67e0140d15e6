"""The unit actuators' MuJoCo callbacks: `mjcb_act_dyn` moves their states, `mjcb_act_bias` pulls.

A unit is one actuator (``hillmt_mtu``, mjcf/hillmt_muscle.xml, or a host's
muscle in its place): user dynamics with three states, no gain, a user bias.
Its four words of mjData.userdata, from its dynprm[0] on (`files.STORE_WORDS`),
hold what the Controller's mjcb_control computed at this stage: the rates of
its activation, CE length change and CE work, then its bias, minus the MT
force (N). These callbacks, installed with the Controller
(`install.installed`, `install.shared`, `install.open_loop`), only copy them:

- `native_act_dyn`: act_dot of the three states = the three rates;
- `native_see_bias`: the bias = the fourth word (tension-only through the
  actuator's forcerange), so actuator_force is the MT force.

With no callbacks installed MuJoCo's user dynamics leave act still and its
user bias is 0: the unit is inert in plain MuJoCo, its CE frozen and its SEE
slack. Every actuator of a model with dyntype="user" (biastype="user") is
taken for a unit's while a Controller is installed; one whose words would lie
outside userdata is left still (and pulls not).
"""

from __future__ import annotations

import functools

import mujoco
import numba
from numba import types
from numba.extending import intrinsic

from hillmt_mj.control import compiled, layout
from hillmt_mj.model.files import BIAS_WORD, STORE_WORDS

#: Where the callbacks' arrays sit in the compiled table's offsets.
_USERDATA = compiled._OFFSETS + layout.DATA_FIELDS.index("userdata")
_ACT_DOT = compiled._OFFSETS + layout.DATA_FIELDS.index("act_dot")
_NUSERDATA = compiled._MODEL_OFFSETS + layout.MODEL_SIZES.index("nuserdata")
_CALLBACK = compiled._MODEL_OFFSETS + len(layout.MODEL_SIZES) + len(layout.MODEL_ARRAYS)
_ACTADR = _CALLBACK + layout.CALLBACK_ARRAYS.index("actuator_actadr")
_DYNPRM = _CALLBACK + layout.CALLBACK_ARRAYS.index("actuator_dynprm")
#: MuJoCo's dynprm per actuator (mjNDYN).
NDYN = 10


@intrinsic
def _i32(typingctx, address):
    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return types.CPointer(types.int32)(types.int64), codegen


@compiled._native
def _array(struct, table, k):
    """The address of the array whose pointer sits at the table's k-th offset in a struct."""
    return compiled._i64(struct + table[k])[0]


@compiled._native
def _words(model, data, table, i):
    """The address of actuator i's first word in userdata; 0 where its words lie outside it."""
    first = compiled._f64(_array(model, table, _DYNPRM))[NDYN * i]
    n = compiled._i64(model + table[_NUSERDATA])[0]
    if not (first >= 0.0 and first + STORE_WORDS <= n and first == int(first)):
        return 0
    return _array(data, table, _USERDATA) + 8 * int(first)


@compiled._native
def _act_dyn(model, data, i):
    table = numba.carray(compiled._i64(compiled._table_address()), (compiled.TABLE_LEN,))
    words = _words(model, data, table, i)
    if words == 0:
        return 0.0
    adr = _i32(_array(model, table, _ACTADR))[i]
    act_dot = compiled._f64(_array(data, table, _ACT_DOT))
    rates = compiled._f64(words)
    for k in range(3):
        act_dot[adr + k] = rates[k]
    return 0.0


@compiled._native
def _bias(model, data, i):
    table = numba.carray(compiled._i64(compiled._table_address()), (compiled.TABLE_LEN,))
    words = _words(model, data, table, i)
    if words == 0:
        return 0.0
    return compiled._f64(words)[BIAS_WORD]


@functools.cache
def native_act_dyn():
    """mjcb_act_dyn as a ctypes function pointer: a unit actuator's three rates, from its words."""
    compiled.data_offsets()  # the table must hold the offsets before any call
    compiled.model_offsets()

    @numba.cfunc(
        types.float64(types.voidptr, types.voidptr, types.int32), nogil=True, cache=True, error_model="numpy"
    )
    def act_dyn(model, data, i):
        return _act_dyn(compiled._address(model), compiled._address(data), i)

    return act_dyn.ctypes


@functools.cache
def native_see_bias():
    """mjcb_act_bias as a ctypes function pointer: a unit actuator's bias, -(MT force), from its words."""
    compiled.data_offsets()  # the table must hold the offsets before any call
    compiled.model_offsets()

    @numba.cfunc(
        types.float64(types.voidptr, types.voidptr, types.int32), nogil=True, cache=True, error_model="numpy"
    )
    def see_bias(model, data, i):
        return _bias(compiled._address(model), compiled._address(data), i)

    return see_bias.ctypes


def installed() -> bool:
    """Whether the SEE's callback is MuJoCo's mjcb_act_bias now: inside a Controller's block."""
    current = mujoco.get_mjcb_act_bias()
    return current is not None and native_see_bias.cache_info().currsize > 0 and current is native_see_bias()
