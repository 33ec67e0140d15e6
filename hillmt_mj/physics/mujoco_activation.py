"""MuJoCo's own muscle activation dynamics, as its engine evaluates them (mjDYN_MUSCLE).

A unit with ``activation_dynamics="mujoco"`` activates by the law of the
native `muscle` actuator it replaces (`make_compliant`), with that muscle's
dynprm: (tau_act, tau_deact, tausmooth). Written term for term from MuJoCo's
src/engine/engine_util_misc.c (`mju_muscleDynamics`,
`mju_muscleDynamicsTimescale`, `mju_sigmoid`):

- the control clamped to [0, 1], and the activation clamped to [0, 1] where
  it sets the time constants (not in the excess excitation);
- tau_act = dynprm[0] (0.5 + 1.5 act), tau_deact = dynprm[1] / (0.5 + 1.5 act)
  (Millard et al. 2013);
- with dctrl = ctrl - act: tau = tau_act where dctrl > 0, else tau_deact,
  when the smoothing width dynprm[2] < mjMINVAL; otherwise
  tau = tau_deact + (tau_act - tau_deact) sigmoid(dctrl / width + 0.5), the
  quintic sigmoid 6x^5 - 15x^4 + 10x^3 clipped to [0, 1];
- the rate dctrl / max(mjMINVAL, tau).
"""

from __future__ import annotations

import numba
import numpy as np

#: MuJoCo's mjMINVAL (include/mujoco/mjtype.h, double precision): the least denominator.
MINVAL = 1e-15
#: MuJoCo's default tausmooth (dynprm[2]): the time constants switch as a step.
DEFAULT_SMOOTHING_WIDTH = 0.0

_kernel = numba.njit(cache=True, nogil=True, error_model="numpy")


@_kernel
def sigmoid_kernel(x):
    """MuJoCo's `mju_sigmoid`: 0 at x <= 0, 1 at x >= 1, 6x^5 - 15x^4 + 10x^3 between."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * x * (3.0 * x * (2.0 * x - 5.0) + 10.0)


@_kernel
def timescale_kernel(dctrl, tau_act_s, tau_deact_s, smoothing_width):
    """MuJoCo's `mju_muscleDynamicsTimescale`: the time constant (s) at an excess excitation dctrl (1)."""
    if smoothing_width < MINVAL:
        return tau_act_s if dctrl > 0.0 else tau_deact_s
    return tau_deact_s + (tau_act_s - tau_deact_s) * sigmoid_kernel(dctrl / smoothing_width + 0.5)


@_kernel
def activation_rate_kernel(
    excitation, activation, activation_time_constant_s, deactivation_time_constant_s, smoothing_width
):
    """d activation / dt (1/s): MuJoCo's `mju_muscleDynamics(ctrl, act, dynprm)`.

    Args:
        excitation: the control (1), clamped to [0, 1] here as MuJoCo clamps it.
        activation: the activation (1).
        activation_time_constant_s, deactivation_time_constant_s: dynprm[0], dynprm[1] (s).
        smoothing_width: dynprm[2], MuJoCo's tausmooth (1, in excitation less
            activation); below mjMINVAL the time constants switch as a step.
    """
    ctrl = min(max(excitation, 0.0), 1.0)
    act = min(max(activation, 0.0), 1.0)
    tau_act = activation_time_constant_s * (0.5 + 1.5 * act)
    tau_deact = deactivation_time_constant_s / (0.5 + 1.5 * act)
    dctrl = ctrl - activation
    tau = timescale_kernel(dctrl, tau_act, tau_deact, smoothing_width)
    return dctrl / max(MINVAL, tau)


@_kernel
def _activation_rate_loop(out, e, a, tau_a, tau_d, width):
    for i in range(out.size):
        out[i] = activation_rate_kernel(e[i], a[i], tau_a[i], tau_d[i], width[i])


def activation_rate(
    excitation,
    activation,
    *,
    activation_time_constant_s,
    deactivation_time_constant_s,
    smoothing_width=DEFAULT_SMOOTHING_WIDTH,
):
    """MuJoCo's muscle d activation / dt (1/s) over arrays (broadcast), `activation_rate_kernel`'s."""
    arrays = np.broadcast_arrays(
        *(
            np.asarray(v, dtype=float)
            for v in (
                excitation,
                activation,
                activation_time_constant_s,
                deactivation_time_constant_s,
                smoothing_width,
            )
        )
    )
    flat = [np.ascontiguousarray(v).reshape(-1) for v in arrays]
    out = np.empty(flat[0].size)
    _activation_rate_loop(out, *flat)
    out = out.reshape(arrays[0].shape)
    return out if out.shape else float(out)
