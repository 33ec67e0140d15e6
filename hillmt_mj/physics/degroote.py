"""The De Groote (2016) muscle law, written once, as OpenSim 4.6 evaluates it.

De Groote, Kinney, Rao & Fregly (2016), "Evaluation of direct collocation
optimal control problem formulations for solving the muscle redundancy
problem", Ann. Biomed. Eng. 44(10), and its supplement; every constant is the
one OpenSim 4.6's `DeGrooteFregly2016Muscle` uses (opensim-core, tag 4.6,
OpenSim/Actuators/DeGrooteFregly2016Muscle.{h,cpp}; "the header" below),
which retunes a few published values so the curves pass through their key
points. Each law is a scalar numba kernel (`*_kernel`), the convention of
`hillmt_mj.physics.muscle`, shared by the compiled callback, its numpy twin
and the scipy reference; the public functions below are its numpy-broadcasting
forms, in SI units.

Sign convention: fibre velocities here are *lengthening* velocities (positive
when the fibre lengthens), OpenSim's convention, normalised by
max_contraction_velocity * L_opt. The paper's law in `muscle.py` uses
shortening-positive velocities: a velocity crossing the two modules changes
sign.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hillmt_mj.physics.muscle import _apply, maximum_kernel

#: Tendon strain at one normalised force: the header's default for
#: tendon_strain_at_one_norm_force (De Groote et al. published kT = 35, i.e. 0.0474).
DEFAULT_TENDON_STRAIN_AT_F_MAX = 0.049
#: Passive fibre strain at one normalised force (the header's passive_fiber_strain_at_one_norm_force).
DEFAULT_PASSIVE_STRAIN_AT_F_MAX = 0.6
#: Shortest and longest normalised fibre lengths of the curves' domain (the header's
#: m_minNormFiberLength, m_maxNormFiberLength); the passive curve is 0 at the shortest.
MIN_FIBER_LENGTH_NORM = 0.2
MAX_FIBER_LENGTH_NORM = 1.8
#: The header's activation_time_constant, deactivation_time_constant (s) and
#: activation_dynamics_smoothing (the published 0.1; OpenSim recommends 10).
DEFAULT_ACTIVATION_TIME_CONSTANT_S = 0.015
DEFAULT_DEACTIVATION_TIME_CONSTANT_S = 0.060
DEFAULT_ACTIVATION_SMOOTHING = 0.1
#: OpenSim Muscle's default max_contraction_velocity, in optimal fibre lengths per second.
DEFAULT_MAX_CONTRACTION_VELOCITY_L_OPT_PER_S = 10.0

# Active force-length: three Gaussian-like terms b1 exp(-(x - b2)^2 / (2 (b3 + b4 x)^2)).
# The header's b11..b43, from simtk.org/projects/optcntrlmuscle rather than the
# supplement, with b11 retuned so that f_L(1) = 1.
_B11, _B21, _B31, _B41 = 0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465
_B12, _B22, _B32, _B42 = 0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188
_B13, _B23, _B33, _B43 = 0.1, 1.0, 0.353553390593274, 0.0  # b33 = 0.5 sqrt(0.5)
# Passive force-length: the exponential shape factor kPE (the header's kPE = 4).
_KPE = 4.0
# Tendon: f_T = c1 exp(kT (l_T - c2)) - c3. The header's c1 = 0.2, c2 = 1, c3 = 0.2
# (published 0.2, 0.995, 0.25): with c2 = 1 and c3 = c1 the curve passes through (1, 0).
_C1, _C2, _C3 = 0.2, 1.0, 0.2
# Force-velocity: f_V = d1 log(d2 v + d3 + sqrt((d2 v + d3)^2 + 1)) + d4. The header's d1..d4:
# d2, d3 published; d1, d4 re-solved so that f_V(-1) = 0 and f_V(0) = 1.
_D1, _D2, _D3, _D4 = -0.3211346127989808, -8.149, -0.374, 0.8825327733249912

_kernel = numba.njit(cache=True, nogil=True, error_model="numpy")


@_kernel
def _gaussian_like(x, b1, b2, b3, b4):
    """(value, slope in x) of the header's calcGaussianLikeCurve (the supplement's denominator, squared)."""
    d = b3 + b4 * x
    y = b1 * math.exp(-0.5 * (x - b2) * (x - b2) / (d * d))
    q = (x - b2) / d
    return y, -y * q * (1.0 - b4 * q) / d


@_kernel
def active_force_length_and_slope_kernel(fiber_length_norm):
    """(f_L (1), d f_L / d l (1)) at l = fibre length / L_opt, sharing the three exponentials."""
    x = fiber_length_norm
    y1, s1 = _gaussian_like(x, _B11, _B21, _B31, _B41)
    y2, s2 = _gaussian_like(x, _B12, _B22, _B32, _B42)
    y3, s3 = _gaussian_like(x, _B13, _B23, _B33, _B43)
    return y1 + y2 + y3, s1 + s2 + s3


@_kernel
def active_force_length_kernel(fiber_length_norm):
    """Active force-length multiplier f_L (1) at l = fibre length / L_opt: 1 at l = 1."""
    return active_force_length_and_slope_kernel(fiber_length_norm)[0]


@_kernel
def passive_force_length_kernel(fiber_length_norm, strain_at_one_norm_force):
    """Passive fibre force f_PE (1) at l: OpenSim's curve, 0 at l = 0.2, 1 at l = 1 + strain.

    The header's calcPassiveForceMultiplier: the supplement's exponential
    (exp(kPE (l - 1) / e0) - 1) / (exp(kPE) - 1) with its offset moved from
    l = 1 to l = MIN_FIBER_LENGTH_NORM, so it is small but positive at l = 1
    (0.0118 at e0 = 0.6) and negative only below l = 0.2, as in OpenSim.
    """
    return passive_force_length_and_slope_kernel(fiber_length_norm, strain_at_one_norm_force)[0]


@_kernel
def passive_force_length_and_slope_kernel(fiber_length_norm, strain_at_one_norm_force):
    """(f_PE (1), d f_PE / d l (1)) at l (`passive_force_length_kernel`), sharing the exponential."""
    e0 = strain_at_one_norm_force
    offset = math.exp(_KPE * (MIN_FIBER_LENGTH_NORM - 1.0) / e0)
    grow = math.exp(_KPE * (fiber_length_norm - 1.0) / e0)
    scale = math.exp(_KPE) - offset
    return (grow - offset) / scale, (_KPE / e0) * grow / scale


@_kernel
def force_velocity_kernel(velocity_norm):
    """Force-velocity multiplier f_V (1) at v = fibre LENGTHENING velocity / (v_max L_opt).

    Positive v lengthens (OpenSim's sign; `muscle.force_velocity` takes
    shortening-positive ratios). f_V(-1) = 0, f_V(0) = 1, f_V(1) = 1.794.
    """
    t = _D2 * velocity_norm + _D3
    return _D1 * math.log(t + math.sqrt(t * t + 1.0)) + _D4


#: d f_V / d v = FORCE_VELOCITY_SLOPE / sqrt(t^2 + 1), t = `force_velocity_argument_kernel(v)` (d1 d2 > 0).
FORCE_VELOCITY_SLOPE = _D1 * _D2


@_kernel
def force_velocity_argument_kernel(velocity_norm):
    """t = d2 v + d3 (1): f_V = d1 asinh(t) + d4, so d f_V / d v = d1 d2 / sqrt(t^2 + 1)."""
    return _D2 * velocity_norm + _D3


@_kernel
def inverse_force_velocity_kernel(force_velocity_multiplier):
    """The normalised lengthening velocity v (1) at which f_V(v) equals the multiplier.

    Closed form (the header's calcForceVelocityInverseCurve: the supplement's
    version lacks the - d3). Defined for every multiplier: below 0 it gives
    v < -1, above 1.794 it gives v > 1, as OpenSim does.
    """
    return (math.sinh((force_velocity_multiplier - _D4) / _D1) - _D3) / _D2


@_kernel
def tendon_stiffness_kernel(tendon_strain_at_one_norm_force):
    """kT (1): the header's getTendonStiffnessParameter, log((1 + c3) / c1) / (1 + strain - c2).

    At the default strain 0.049, kT = log(6) / 0.049 = 36.57 (De Groote's 35
    belongs to their c2 = 0.995, c3 = 0.25).
    """
    return math.log((1.0 + _C3) / _C1) / (1.0 + tendon_strain_at_one_norm_force - _C2)


@_kernel
def tendon_force_length_kernel(tendon_length_norm, tendon_stiffness):
    """Tendon force f_T (1) at l_T = tendon length / slack length; 0 when slack.

    c1 exp(kT (l_T - c2)) - c3 from l_T = 1 up (0 at l_T = 1, 1 at 1 + strain).
    OpenSim's curve goes on below l_T = 1, negative, to -0.2: a compressive
    tendon. Here it is clamped at 0 (tension only, as the paper's Eq. 10), so
    the two differ only while the tendon is shorter than its slack length.
    """
    return tendon_force_length_and_slope_kernel(tendon_length_norm, tendon_stiffness)[0]


@_kernel
def tendon_force_length_and_slope_kernel(tendon_length_norm, tendon_stiffness):
    """(f_T (1), d f_T / d l_T (1)) at l_T (`tendon_force_length_kernel`, the slope kernel's), one exp."""
    grow = math.exp(tendon_stiffness * (tendon_length_norm - _C2))
    slope = 0.0 if tendon_length_norm < 1.0 else _C1 * tendon_stiffness * grow
    return maximum_kernel(_C1 * grow - _C3, 0.0), slope


@_kernel
def inverse_tendon_force_length_kernel(tendon_force_norm, tendon_stiffness):
    """l_T (1) at which the tendon carries f_T (the header's calcTendonForceLengthInverseCurve).

    1 at f_T = 0; for -0.2 < f_T < 0 it gives OpenSim's compressive branch.
    """
    return math.log((tendon_force_norm + _C3) / _C1) / tendon_stiffness + _C2


@_kernel
def tendon_force_length_slope_kernel(tendon_length_norm, tendon_stiffness):
    """d f_T / d l_T (1) above slack (the header's calcTendonForceMultiplierDerivative); 0 when slack."""
    if tendon_length_norm < 1.0:
        return 0.0
    return _C1 * tendon_stiffness * math.exp(tendon_stiffness * (tendon_length_norm - _C2))


@_kernel
def cos_pennation_kernel(fiber_length_m, optimal_fiber_length_m, pennation_at_optimal_rad):
    """cos(alpha) (1) at constant fibre thickness h = L_opt sin(alpha_opt); 1 when alpha_opt = 0.

    sin(alpha) = h / l (OpenSim's MuscleFixedWidthPennationModel); 0 when l <= h.
    """
    if pennation_at_optimal_rad == 0.0:
        return 1.0
    s = optimal_fiber_length_m * math.sin(pennation_at_optimal_rad) / fiber_length_m
    return math.sqrt(maximum_kernel(1.0 - s * s, 0.0))


@_kernel
def fiber_length_from_along_tendon_kernel(
    fiber_length_along_tendon_m, optimal_fiber_length_m, pennation_at_optimal_rad
):
    """Fibre length l (m) whose projection on the tendon is l cos(alpha): sqrt(x^2 + h^2), as OpenSim."""
    if pennation_at_optimal_rad == 0.0:
        return fiber_length_along_tendon_m
    h = optimal_fiber_length_m * math.sin(pennation_at_optimal_rad)
    x = fiber_length_along_tendon_m
    return math.sqrt(x * x + h * h)


@_kernel
def activation_rate_kernel(
    excitation, activation, activation_time_constant_s, deactivation_time_constant_s, smoothing
):
    """d activation / dt (1/s): De Groote 2016's smooth first-order dynamics, as OpenSim evaluates it.

    f = 0.5 tanh(b (e - a)), z = 0.5 + 1.5 a,
    da/dt = [(f + 0.5) / (tau_a z) + (0.5 - f) z / tau_d] (e - a)
    (the header's computeStateVariableDerivatives, term for term).
    """
    z = 0.5 + 1.5 * activation
    f = 0.5 * math.tanh(smoothing * (excitation - activation))
    rate = (f + 0.5) / (activation_time_constant_s * z) + (0.5 - f) * z / deactivation_time_constant_s
    return rate * (excitation - activation)


@_kernel
def fiber_force_kernel(
    activation, fiber_length_norm, velocity_norm, f_max, passive_strain_at_one_norm_force, fiber_damping
):
    """Fibre force (N) along the fibre: F_max (a f_L f_V + f_PE + damping v) (the header's calcFiberForce).

    velocity_norm is lengthening-positive (see `force_velocity_kernel`).
    """
    active = activation * active_force_length_kernel(fiber_length_norm) * force_velocity_kernel(velocity_norm)
    passive = passive_force_length_kernel(fiber_length_norm, passive_strain_at_one_norm_force)
    return f_max * (active + passive + fiber_damping * velocity_norm)


@_kernel
def explicit_velocity_norm_kernel(fiber_force_norm, activation, fiber_length_norm, passive_strain):
    """Normalised lengthening velocity (1) of a fibre carrying fiber_force_norm = F / F_max.

    OpenSim's explicit mode (calcFiberVelocityInfoHelper): f_V = (F - f_PE) / (a f_L),
    then the inverse force-velocity curve. It ignores fibre damping, as OpenSim does.
    """
    active_fl = active_force_length_kernel(fiber_length_norm)
    passive = passive_force_length_kernel(fiber_length_norm, passive_strain)
    return inverse_force_velocity_kernel((fiber_force_norm - passive) / (activation * active_fl))


# The array forms: one compiled loop per kernel over flat float64 arrays, cached like muscle.py's.
@_kernel
def _active_force_length_loop(out, x):
    for i in range(out.size):
        out[i] = active_force_length_kernel(x[i])


@_kernel
def _passive_force_length_loop(out, x, e0):
    for i in range(out.size):
        out[i] = passive_force_length_kernel(x[i], e0[i])


@_kernel
def _force_velocity_loop(out, v):
    for i in range(out.size):
        out[i] = force_velocity_kernel(v[i])


@_kernel
def _inverse_force_velocity_loop(out, f):
    for i in range(out.size):
        out[i] = inverse_force_velocity_kernel(f[i])


@_kernel
def _tendon_stiffness_loop(out, e):
    for i in range(out.size):
        out[i] = tendon_stiffness_kernel(e[i])


@_kernel
def _tendon_force_length_loop(out, x, k):
    for i in range(out.size):
        out[i] = tendon_force_length_kernel(x[i], k[i])


@_kernel
def _inverse_tendon_force_length_loop(out, f, k):
    for i in range(out.size):
        out[i] = inverse_tendon_force_length_kernel(f[i], k[i])


@_kernel
def _cos_pennation_loop(out, length, optimal, angle):
    for i in range(out.size):
        out[i] = cos_pennation_kernel(length[i], optimal[i], angle[i])


@_kernel
def _activation_rate_loop(out, e, a, tau_a, tau_d, b):
    for i in range(out.size):
        out[i] = activation_rate_kernel(e[i], a[i], tau_a[i], tau_d[i], b[i])


@_kernel
def _fiber_force_loop(out, a, x, v, f_max, e0, damping):
    for i in range(out.size):
        out[i] = fiber_force_kernel(a[i], x[i], v[i], f_max[i], e0[i], damping[i])


def active_force_length(fiber_length_m, *, optimal_fiber_length_m):
    """Active force-length multiplier f_L (1) of a fibre of length `fiber_length_m` (m)."""
    return _apply(
        active_force_length_kernel,
        _active_force_length_loop,
        np.divide(fiber_length_m, optimal_fiber_length_m),
    )


def passive_force_length(
    fiber_length_m, *, optimal_fiber_length_m, strain_at_one_norm_force=DEFAULT_PASSIVE_STRAIN_AT_F_MAX
):
    """Passive fibre force over F_max (1) at fibre length `fiber_length_m` (m)."""
    return _apply(
        passive_force_length_kernel,
        _passive_force_length_loop,
        np.divide(fiber_length_m, optimal_fiber_length_m),
        strain_at_one_norm_force,
    )


def _velocity_scale(optimal_fiber_length_m, max_contraction_velocity_L_opt_per_s):
    return np.multiply(optimal_fiber_length_m, max_contraction_velocity_L_opt_per_s)


def force_velocity(
    fiber_lengthening_velocity_m_per_s,
    *,
    optimal_fiber_length_m,
    max_contraction_velocity_L_opt_per_s=DEFAULT_MAX_CONTRACTION_VELOCITY_L_OPT_PER_S,
):
    """Force-velocity multiplier f_V (1) at a fibre lengthening velocity (m/s; < 0 shortening)."""
    scale = _velocity_scale(optimal_fiber_length_m, max_contraction_velocity_L_opt_per_s)
    return _apply(
        force_velocity_kernel, _force_velocity_loop, np.divide(fiber_lengthening_velocity_m_per_s, scale)
    )


def inverse_force_velocity(
    force_velocity_multiplier,
    *,
    optimal_fiber_length_m,
    max_contraction_velocity_L_opt_per_s=DEFAULT_MAX_CONTRACTION_VELOCITY_L_OPT_PER_S,
):
    """Fibre lengthening velocity (m/s) at which the force-velocity multiplier is reached."""
    scale = _velocity_scale(optimal_fiber_length_m, max_contraction_velocity_L_opt_per_s)
    return np.multiply(
        _apply(inverse_force_velocity_kernel, _inverse_force_velocity_loop, force_velocity_multiplier), scale
    )


def tendon_stiffness(tendon_strain_at_f_max=DEFAULT_TENDON_STRAIN_AT_F_MAX):
    """The tendon curve's exponent kT (1) for a tendon strained by `tendon_strain_at_f_max` at F_max."""
    return _apply(tendon_stiffness_kernel, _tendon_stiffness_loop, tendon_strain_at_f_max)


def tendon_force(
    tendon_length_m, *, tendon_slack_length_m, f_max_N, tendon_strain_at_f_max=DEFAULT_TENDON_STRAIN_AT_F_MAX
):
    """Tendon force (N, >= 0) at tendon length `tendon_length_m` (m); 0 below the slack length."""
    k = _apply(tendon_stiffness_kernel, _tendon_stiffness_loop, tendon_strain_at_f_max)
    norm = _apply(
        tendon_force_length_kernel,
        _tendon_force_length_loop,
        np.divide(tendon_length_m, tendon_slack_length_m),
        k,
    )
    return np.multiply(norm, f_max_N)


def tendon_length(
    tendon_force_N, *, tendon_slack_length_m, f_max_N, tendon_strain_at_f_max=DEFAULT_TENDON_STRAIN_AT_F_MAX
):
    """Tendon length (m) at which the tendon carries `tendon_force_N` (N, >= 0)."""
    k = _apply(tendon_stiffness_kernel, _tendon_stiffness_loop, tendon_strain_at_f_max)
    norm = _apply(
        inverse_tendon_force_length_kernel,
        _inverse_tendon_force_length_loop,
        np.divide(tendon_force_N, f_max_N),
        k,
    )
    return np.multiply(norm, tendon_slack_length_m)


def cos_pennation(fiber_length_m, *, optimal_fiber_length_m, pennation_at_optimal_rad):
    """cos of the pennation angle (1) of a fibre of length `fiber_length_m` (m) at constant thickness."""
    return _apply(
        cos_pennation_kernel,
        _cos_pennation_loop,
        fiber_length_m,
        optimal_fiber_length_m,
        pennation_at_optimal_rad,
    )


def activation_rate(
    excitation,
    activation,
    *,
    activation_time_constant_s=DEFAULT_ACTIVATION_TIME_CONSTANT_S,
    deactivation_time_constant_s=DEFAULT_DEACTIVATION_TIME_CONSTANT_S,
    smoothing=DEFAULT_ACTIVATION_SMOOTHING,
):
    """De Groote 2016's d activation / dt (1/s) at an excitation and an activation (both 1)."""
    return _apply(
        activation_rate_kernel,
        _activation_rate_loop,
        excitation,
        activation,
        activation_time_constant_s,
        deactivation_time_constant_s,
        smoothing,
    )


def fiber_force(
    activation,
    fiber_length_m,
    fiber_lengthening_velocity_m_per_s,
    *,
    f_max_N,
    optimal_fiber_length_m,
    max_contraction_velocity_L_opt_per_s=DEFAULT_MAX_CONTRACTION_VELOCITY_L_OPT_PER_S,
    passive_strain_at_f_max=DEFAULT_PASSIVE_STRAIN_AT_F_MAX,
    fiber_damping=0.0,
):
    """Fibre force (N) along the fibre: F_max (a f_L f_V + f_PE + damping v_norm).

    Args:
        activation: activation (1).
        fiber_length_m: fibre length (m).
        fiber_lengthening_velocity_m_per_s: fibre lengthening velocity (m/s; < 0 shortening).
        f_max_N: maximum isometric force (N).
        optimal_fiber_length_m: L_opt (m).
        max_contraction_velocity_L_opt_per_s: v_max (L_opt/s); OpenSim's default 10.
        passive_strain_at_f_max: the passive curve's strain at F_max (1).
        fiber_damping: OpenSim's fiber_damping (1), on the normalised velocity.
    """
    scale = _velocity_scale(optimal_fiber_length_m, max_contraction_velocity_L_opt_per_s)
    return _apply(
        fiber_force_kernel,
        _fiber_force_loop,
        activation,
        np.divide(fiber_length_m, optimal_fiber_length_m),
        np.divide(fiber_lengthening_velocity_m_per_s, scale),
        f_max_N,
        passive_strain_at_f_max,
        fiber_damping,
    )
