"""The SEE's force as MuJoCo's `mjcb_act_bias`: a unit's series elastic element pulls under a Controller only.

A unit's CE actuator (``hillmt_ce``, mjcf/hillmt_muscle.xml) has no gain and a
user bias, whose parameters are those of the affine SEE and its stiffness:
biasprm = [k rest, -k, 0, k]. This callback, installed with the Controller
(`install.installed`, `install.shared`, `install.open_loop`), returns

    bias = k l_CE + (k rest - k L + 0 V)  (N; -k times the SEE stretch),

the very operations MuJoCo's fixed gain k times act plus an affine bias
performs, so the force is the same to the bit. With no callback installed
MuJoCo's user bias is 0, so the unit applies no force: the unit is inert in
plain MuJoCo, its CE frozen (its state is dyntype="user") and its SEE slack.

A unit on a host's tendon, or with the De Groote law, has instead a force
actuator (``hillmt_force``, model/tendons.py): no state, no gain, a user
bias that is its ctrl, the MT force the control callback writes at each
stage. The same callback serves both, told apart by the state: every
actuator of a model with biastype="user" is taken for a unit's CE (with a
state) or force actuator (without) while a Controller is installed, as every
dyntype="user" state is by `compiled.native_act_dyn`.
"""

from __future__ import annotations

import functools

import mujoco
import numba
from numba import types
from numba.extending import intrinsic

from hillmt_mj.control import compiled, layout

#: Where the callback's arrays sit in the compiled table's offsets.
_CTRL = compiled._OFFSETS + layout.DATA_FIELDS.index("ctrl")
_ACT = compiled._OFFSETS + layout.DATA_FIELDS.index("act")
_LENGTH = compiled._OFFSETS + layout.DATA_FIELDS.index("actuator_length")
_VELOCITY = compiled._OFFSETS + layout.DATA_FIELDS.index("actuator_velocity")
_BIASPRM = compiled._MODEL_OFFSETS + len(layout.MODEL_SIZES) + layout.MODEL_ARRAYS.index("actuator_biasprm")
_ACTADR = compiled._MODEL_OFFSETS + len(layout.MODEL_SIZES) + len(layout.MODEL_ARRAYS)
#: MuJoCo's biasprm per actuator (mjNBIAS).
NBIAS = 10
#: biasprm's slot that holds the SEE's stiffness k (N/m); slots 0-2 are the affine bias's.
STIFFNESS_SLOT = 3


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
def _see_bias(model, data, i):
    table = numba.carray(compiled._i64(compiled._table_address()), (compiled.TABLE_LEN,))
    prm = compiled._f64(_array(model, table, _BIASPRM) + 8 * NBIAS * i)  # this actuator's biasprm
    adr = _i32(_array(model, table, _ACTADR))[i]
    if adr < 0:
        # No state: a unit's force actuator (model/tendons.py), whose bias is its ctrl, the MT
        # force (N, negative: tension) the control callback wrote at this stage.
        return compiled._f64(_array(data, table, _CTRL))[i]
    length = compiled._f64(_array(data, table, _LENGTH))[i]
    velocity = compiled._f64(_array(data, table, _VELOCITY))[i]
    # MuJoCo's affine bias, term for term: prm[0] + prm[1]*length + prm[2]*velocity.
    bias = prm[0] + prm[1] * length + prm[2] * velocity
    # MuJoCo's fixed gain times act, then plus the bias.
    return prm[STIFFNESS_SLOT] * compiled._f64(_array(data, table, _ACT))[adr] + bias


@functools.cache
def native_see_bias():
    """mjcb_act_bias as a ctypes function pointer: the SEE's force for the units' CE actuators."""
    compiled.data_offsets()  # the table must hold the offsets before any call
    compiled.model_offsets()

    @numba.cfunc(
        types.float64(types.voidptr, types.voidptr, types.int32), nogil=True, cache=True, error_model="numpy"
    )
    def see_bias(model, data, i):
        return _see_bias(compiled._address(model), compiled._address(data), i)

    return see_bias.ctypes


def installed() -> bool:
    """Whether the SEE's callback is MuJoCo's mjcb_act_bias now: inside a Controller's block."""
    current = mujoco.get_mjcb_act_bias()
    return current is not None and native_see_bias.cache_info().currsize > 0 and current is native_see_bias()
