"""A De Groote unit's passive fibre curve, behind one interface: De Groote's or MuJoCo's muscle's.

`force_kernel` is the passive fibre force over F_max at the fibre's
normalised length l = L_f / L_opt, the one place the curves are told apart:
`unit_law.fiber_rate_kernel` (the force balance of the compiled callback, its
numpy twin, the implicit unit step, the scipy reference, the rest length and
`equilibrate`) calls it. `energy_J` is the energy the curve stores, for a run's
energy balance (`laws.DeGrooteLaw.passive_work_J`). A third curve is a branch
in each of the two and a name in `hillmt_mj.parameter.CHOICES["passive_curve"]`.

- "degroote2016": `degroote.passive_force_length_kernel` (OpenSim 4.6's
  DeGrooteFregly2016Muscle), its strain at F_max the unit's
  passive_strain_at_f_max; 0.018 at l = 1 (strain 0.6), 0 at l = 0.2.
- "mujoco": MuJoCo's muscle's passive force (`mju_muscleBias`,
  src/engine/engine_util_misc.c; tests/test_passive.py checks it against
  MuJoCo's own, 4.2.0 here), in the
  fibre's normalised length where MuJoCo's rigid tendon puts the whole MT's:
  with b = (1 + lmax) / 2, 0 up to l = 1, half a quadratic fpmax x^2 / 2,
  x = (l - 1) / (b - 1), up to the knee b (fpmax / 2 there), then the tangent
  line fpmax (1/2 + (l - b) / (b - 1)) beyond (1.5 fpmax at l = lmax, not the
  fpmax "at lmax" of MuJoCo's documentation, whose FLV.m plot script draws a
  cubic, 0.25 fpmax x^3 then 0.25 fpmax (1 + 3x), that reaches it; the engine
  does not). MuJoCo divides by max(mjMINVAL, b - 1);
  `Muscle` takes lmax > 1, so b - 1 > 0 and the guard never acts.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hillmt_mj.params import CHOICES
from hillmt_mj.physics import degroote

#: Index of each curve among its names (params.CHOICES["passive_curve"]), as a unit's parameters hold it.
DEGROOTE = CHOICES["passive_curve"].index("degroote2016")
MUJOCO = CHOICES["passive_curve"].index("mujoco")

_kernel = numba.njit(cache=True, nogil=True, error_model="numpy")


@_kernel
def mujoco_force_and_slope_kernel(fiber_length_norm, lmax, fpmax):
    """MuJoCo's muscle passive force over F_max (1) at l = L_f / L_opt (`mju_muscleBias`, less -force),
    and its slope d f / d l (1)."""
    knee = 0.5 * (1.0 + lmax)
    if fiber_length_norm <= 1.0:
        return 0.0, 0.0
    if fiber_length_norm <= knee:
        x = (fiber_length_norm - 1.0) / (knee - 1.0)
        return fpmax * 0.5 * x * x, fpmax * x / (knee - 1.0)
    x = (fiber_length_norm - knee) / (knee - 1.0)
    return fpmax * (0.5 + x), fpmax / (knee - 1.0)


@_kernel
def mujoco_force_kernel(fiber_length_norm, lmax, fpmax):
    """MuJoCo's muscle passive force over F_max (1) at l = L_f / L_opt (`mju_muscleBias`, less -force)."""
    return mujoco_force_and_slope_kernel(fiber_length_norm, lmax, fpmax)[0]


@_kernel
def force_and_slope_kernel(fiber_length_norm, curve, strain_at_one_norm_force, lmax, fpmax):
    """(f_PE (1), d f_PE / d l (1)) at l = L_f / L_opt, by the unit's curve (DEGROOTE, MUJOCO).

    strain_at_one_norm_force is De Groote's (unused by MuJoCo's); lmax and
    fpmax MuJoCo's (unused by De Groote's).
    """
    if curve == MUJOCO:
        return mujoco_force_and_slope_kernel(fiber_length_norm, lmax, fpmax)
    return degroote.passive_force_length_and_slope_kernel(fiber_length_norm, strain_at_one_norm_force)


@_kernel
def force_kernel(fiber_length_norm, curve, strain_at_one_norm_force, lmax, fpmax):
    """The passive fibre force over F_max (1) at l = L_f / L_opt (`force_and_slope_kernel`'s force)."""
    return force_and_slope_kernel(fiber_length_norm, curve, strain_at_one_norm_force, lmax, fpmax)[0]


def curve_parameters(m) -> tuple[float, float, float]:
    """A `Muscle`'s (or Params') curve, lmax and fpmax as `force_kernel` takes them (the strain is apart)."""
    return (
        float(CHOICES["passive_curve"].index(m.passive_curve)),
        float(m.passive_lmax),
        float(m.passive_fpmax),
    )


def energy_J(m, fiber_length_m) -> np.ndarray:
    """Energy (J) stored in a unit's passive element at fibre lengths (m), any shape: F_max L_opt int f_PE.

    Each from the curve's own zero: De Groote's from 0.2 L_opt (where it is 0),
    [(e0 / kPE) exp(kPE (x - 1) / e0) - c x] / (exp(kPE) - c), c its offset;
    MuJoCo's from L_opt, (b - 1) fpmax x^3 / 6 up to the knee and
    (b - 1) fpmax (1/6 + x/2 + x^2/2) beyond it (x as in `mujoco_force_kernel`).
    Only differences of it enter a run's balance.
    """
    x = np.asarray(fiber_length_m, dtype=float) / m.optimal_fiber_length_m
    scale = m.f_max_N * m.optimal_fiber_length_m
    if m.passive_curve == "mujoco":
        knee, fpmax = 0.5 * (1.0 + m.passive_lmax), m.passive_fpmax
        width = knee - 1.0
        rising = np.clip((x - 1.0) / width, 0.0, 1.0)
        beyond = np.maximum((x - knee) / width, 0.0)
        return scale * fpmax * width * (rising**3 / 6.0 + 0.5 * beyond + 0.5 * beyond**2)
    k, e0, low = degroote._KPE, m.passive_strain_at_f_max, degroote.MIN_FIBER_LENGTH_NORM
    offset = math.exp(k * (low - 1.0) / e0)

    def primitive(y):
        return ((e0 / k) * np.exp(k * (y - 1.0) / e0) - offset * y) / (math.exp(k) - offset)

    return scale * (primitive(x) - primitive(low))
