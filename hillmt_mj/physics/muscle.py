"""The constitutive laws of the muscle-tendon unit, written once.

Richards & Sawicki (2012), Eqs. 2, 6-8 and 10, and the two muscle
extensions beyond the paper, off by default: Thelen's (2003) force-length
law and work-dependent shortening deactivation (docs/model.md,
"Extensions"). Each law is written once, as a
scalar kernel (`*_kernel`) that numba compiles to native code (`numba.njit`,
cached on disk, no GIL). Three callers share these kernels, so every path has
the same physics and differs only in how it integrates it:

- the public functions below, which call a kernel on floats (the scipy
  reference's right-hand side) or a compiled loop of it over numpy arrays
  (the numpy Controller, the traces);
- the compiled control callback (`hillmt_mj.compiled`), which calls the
  kernels directly, one unit and one drag site at a time.

Every public function takes floats or numpy arrays (broadcast elementwise).
Velocities of the contractile element (CE) are *shortening* velocities:
positive when the CE shortens, as in the paper's Eq. 8.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from hillmt_mj.params import fields

#: Force ratio f(v) that the lengthening branch (Eq. 8b) tends to as the
#: lengthening velocity goes to infinity: 1.8 + 0.8 / 30.24.
LENGTHENING_FORCE_ASYMPTOTE = 1.8 + 0.8 / 30.24

#: Largest lengthening velocity, in units of V_max, that the inverse law returns.
#: Eq. 8b reaches it at f = 1.8237, 0.15% below its asymptote; above it the
#: massless CE would yield infinitely fast. The cap keeps the ODE Lipschitz.
MAX_LENGTHENING_SPEED = 10.0

# Eq. 8b's 7.56 / 0.25: the curvature of the lengthening branch.
_LENGTHENING_CURVATURE = 7.56 / 0.25
# Eq. 8a's 1 / 0.25: Hill's a/F_max = 0.25.
_SHORTENING_CURVATURE = 1.0 / 0.25
#: `inverse_force_velocity_slope` at f = 0, Eq. 8's steepest (1): a constant, so importing calls no kernel.
INVERSE_SLOPE_AT_ZERO_FORCE = -(1.0 + _SHORTENING_CURVATURE)

# Native scalar kernels: IEEE division (inf, nan), not Python's ZeroDivisionError, and no
# fast-math, so that results are the bits numpy's own arithmetic gives.
_kernel = numba.njit(cache=True, nogil=True, error_model="numpy")


@_kernel
def maximum_kernel(x, y):
    """np.maximum on two floats: x if x is NaN, else the larger; y on ties (numpy's 0.0 for -0.0, 0.0)."""
    return x if (x > y or x != x) else y


@_kernel
def force_velocity_kernel(x):
    """Eq. 8a (x >= 0) and 8b (x < 0): f(v) at speed ratio x = v / V_max."""
    if x >= 0.0:
        return (1.0 - x) / (1.0 + _SHORTENING_CURVATURE * x)
    return 1.8 - 0.8 * (1.0 + x) / (1.0 - _LENGTHENING_CURVATURE * x)


@_kernel
def inverse_force_velocity_kernel(f):
    """The speed ratio at which the CE gives force ratio f (see `inverse_force_velocity`)."""
    if f <= 1.0:
        return (1.0 - f) / (1.0 + _SHORTENING_CURVATURE * f)
    # Past the asymptote the denominator is <= 0: flooring it sends the ratio
    # to -inf, which the cap then clips.
    denominator = maximum_kernel(0.8 + _LENGTHENING_CURVATURE * (1.8 - f), 1e-300)
    return maximum_kernel((1.0 - f) / denominator, -MAX_LENGTHENING_SPEED)


@_kernel
def inverse_force_velocity_slope_kernel(f):
    """d(speed ratio) / d(force ratio) of `inverse_force_velocity_kernel` (`inverse_force_velocity_slope`)."""
    if f <= 1.0:
        return -(1.0 + _SHORTENING_CURVATURE) / (1.0 + _SHORTENING_CURVATURE * f) ** 2
    if inverse_force_velocity_kernel(f) <= -MAX_LENGTHENING_SPEED:
        return 0.0  # the lengthening cap holds the speed
    return -0.8 * (1.0 + _LENGTHENING_CURVATURE) / (0.8 + _LENGTHENING_CURVATURE * (1.8 - f)) ** 2


@_kernel
def ce_shortening_velocity_kernel(force, activation, f_max, v_max, capacity_scale):
    """CE shortening velocity (m/s) of a massless CE (see `ce_shortening_velocity`)."""
    # capacity_scale is exactly 1.0 with the extensions off: the same bits as F_max act.
    capacity = f_max * activation * capacity_scale
    if capacity > 0.0:
        return v_max * inverse_force_velocity_kernel(force / capacity)
    return v_max * (-MAX_LENGTHENING_SPEED if force > 0.0 else 0.0)


@_kernel
def force_length_kernel(length_ratio, shape):
    """Thelen's (2003) active force-length law f_L at lambda = L_CE / L_opt (see `force_length`)."""
    d = length_ratio - 1.0
    return math.exp(-(d * d) / shape)


@_kernel
def deactivation_kernel(work, coefficient, f_max, optimal_length):
    """1 - D of work-dependent shortening deactivation (see `deactivation_factor`)."""
    return maximum_kernel(1.0 - coefficient * (work / (f_max * optimal_length)), 0.0)


@_kernel
def capacity_scale_kernel(
    ce_length, work, force_length, optimal_length, shape, start_ratio, deactivation, coefficient, f_max
):
    """f_L (if force_length) times 1 - D (if deactivation); 1.0 with both off (see `capacity_scale`)."""
    scale = 1.0
    if force_length != 0.0:
        scale = force_length_kernel((start_ratio * optimal_length + ce_length) / optimal_length, shape)
    if deactivation != 0.0:
        scale = scale * deactivation_kernel(work, coefficient, f_max, optimal_length)
    return scale


@_kernel
def shortening_work_rate_kernel(force, shortening_velocity):
    """Rate (W) of the CE work done while shortening: F max(v, 0) (see `shortening_work_rate`)."""
    return force * maximum_kernel(shortening_velocity, 0.0)


@_kernel
def activation_rate_kernel(excitation, activation, a, b):
    """Eq. 7's d act / dt (1/s)."""
    return (excitation - b * activation) / a


@_kernel
def see_force_kernel(stretch, stiffness):
    """Eq. 10's tension-only SEE force (N)."""
    return stiffness * maximum_kernel(stretch, 0.0)


@_kernel
def see_bias_kernel(ce_change, mt_length, rest, stiffness):
    """Eq. 10 as a unit's bias (N, <= 0) in MuJoCo's affine arithmetic, as before one actuator a unit."""
    return min(stiffness * ce_change + (stiffness * rest + -stiffness * mt_length), 0.0)


@_kernel
def drag_kernel(velocity, speed, beta):
    """One component of Eq. 2's drag, (-beta v) |v| (N), given the speed |v| (m/s)."""
    return (-beta * velocity) * speed


# The array forms: one loop per law over flat float64 arrays, compiled on
# first use (and cached), calling the same kernels.
@_kernel
def _force_velocity_loop(out, x):
    for i in range(out.size):
        out[i] = force_velocity_kernel(x[i])


@_kernel
def _inverse_force_velocity_loop(out, f):
    for i in range(out.size):
        out[i] = inverse_force_velocity_kernel(f[i])


@_kernel
def _ce_shortening_velocity_loop(out, force, activation, f_max, v_max, capacity_scale):
    for i in range(out.size):
        out[i] = ce_shortening_velocity_kernel(force[i], activation[i], f_max[i], v_max[i], capacity_scale[i])


@_kernel
def _force_length_loop(out, length_ratio, shape):
    for i in range(out.size):
        out[i] = force_length_kernel(length_ratio[i], shape[i])


@_kernel
def _deactivation_loop(out, work, coefficient, f_max, optimal_length):
    for i in range(out.size):
        out[i] = deactivation_kernel(work[i], coefficient[i], f_max[i], optimal_length[i])


@_kernel
def _capacity_scale_loop(
    out, ce_length, work, force_length, optimal_length, shape, start_ratio, deact, c, f_max
):
    for i in range(out.size):
        out[i] = capacity_scale_kernel(
            ce_length[i],
            work[i],
            force_length[i],
            optimal_length[i],
            shape[i],
            start_ratio[i],
            deact[i],
            c[i],
            f_max[i],
        )


@_kernel
def _shortening_work_rate_loop(out, force, shortening_velocity):
    for i in range(out.size):
        out[i] = shortening_work_rate_kernel(force[i], shortening_velocity[i])


@_kernel
def _activation_rate_loop(out, excitation, activation, a, b):
    for i in range(out.size):
        out[i] = activation_rate_kernel(excitation[i], activation[i], a[i], b[i])


@_kernel
def _see_force_loop(out, stretch, stiffness):
    for i in range(out.size):
        out[i] = see_force_kernel(stretch[i], stiffness[i])


@_kernel
def _drag_loop(out, velocity, speed, beta):
    for i in range(out.size):
        out[i] = drag_kernel(velocity[i], speed[i], beta[i])


def _apply(kernel, loop, *args):
    """kernel on floats (a numpy float64), or loop over the broadcast arrays (an array)."""
    if all(isinstance(a, float | int) for a in args):  # the reference's scalar calls: no arrays made
        return np.float64(kernel(*map(float, args)))
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in args))
    out = np.empty(arrays[0].shape)
    if out.size:
        loop(out.reshape(-1), *(np.ascontiguousarray(a).reshape(-1) for a in arrays))
    return out[()] if out.ndim == 0 else out  # a numpy float64 for 0-d input, as numpy gives


def force_velocity(speed_ratio):
    """Hill's force-velocity law, Eq. 8a (shortening) and 8b (lengthening).

    Args:
        speed_ratio: CE shortening velocity over V_max (dimensionless);
            negative when the CE lengthens.

    Returns:
        f(v): CE force over F_max * activation (dimensionless); 1 at v = 0,
        0 at v = V_max, rising to 1.8265 as lengthening grows without bound.
    """
    return _apply(force_velocity_kernel, _force_velocity_loop, speed_ratio)


def inverse_force_velocity(force_ratio):
    """Inverse of `force_velocity`: the speed at which the CE gives a force.

    Args:
        force_ratio: CE force over F_max * activation (dimensionless, >= 0).

    Returns:
        CE shortening velocity over V_max (dimensionless), in
        [-MAX_LENGTHENING_SPEED, 1].
    """
    return _apply(inverse_force_velocity_kernel, _inverse_force_velocity_loop, force_ratio)


def inverse_force_velocity_slope(force_ratio):
    """d(speed ratio)/d(force ratio) of `inverse_force_velocity` (dimensionless, <= 0).

    Shortening (f <= 1): -(1 + c_s) / (1 + c_s f)^2, c_s = 4 (-5 at f = 0).
    Lengthening (Eq. 8b): -0.8 (1 + c) / (0.8 + c (1.8 - f))^2, c = 30.24
    (-39.05 at f = 1.8, lengthening at V_max), and 0 where the lengthening
    cap holds the speed. At the isometric kink, f = 1, the steeper shortening
    side (-0.2; the lengthening side's is -0.04), so that a stiffness read
    from it errs stiff. The linearised CE is stiffest where it is steepest:
    see `ce_relaxation_rate_per_s`.

    Args:
        force_ratio: CE force over F_max * activation (dimensionless, >= 0).
    """
    # The kernel's formula, element by element: written once (`inverse_force_velocity_slope_kernel`).
    return np.vectorize(inverse_force_velocity_slope_kernel, otypes=[float])(
        np.asarray(force_ratio, dtype=float)
    )


def ce_relaxation_rate_per_s(
    force_N, activation, *, f_max_N, v_max_m_per_s, stiffness_N_per_m, capacity_scale=1.0
):
    """How fast a massless CE's length relaxes onto its SEE's force (1/s): the unit's stiff mode.

    With F = k (L - L_CE) and dL_CE/dt = -V_max g(F / C), C = F_max act s the
    capacity, the linearised rate is k V_max |g'(F / C)| / C: it grows as
    1 / activation, steepest where a stretched, almost inactive CE yields.
    An explicit step dt holds it while rate x dt stays inside its stability
    limit (RK4: 2.785). Where C = 0 the CE's speed does not follow its force
    smoothly (it rests, or yields at the cap: `ce_shortening_velocity`) and
    the rate is 0.

    Args:
        force_N: the MT force (N, >= 0); activation: act (1).
        f_max_N, v_max_m_per_s, stiffness_N_per_m: F_max (N), V_max (m/s), k (N/m).
        capacity_scale: the extensions' factor s (1).
    """
    capacity = f_max_N * np.asarray(activation, dtype=float) * capacity_scale
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.abs(inverse_force_velocity_slope(np.asarray(force_N) / capacity))
        return np.where(capacity > 0.0, stiffness_N_per_m * v_max_m_per_s * slope / capacity, 0.0)


def ce_shortening_velocity(force_N, activation, *, f_max_N, v_max_m_per_s, capacity_scale=1.0):
    """CE shortening velocity of a massless CE carrying `force_N` (Eqs. 5, 6).

    The CE force is F_max act f(v) s, with s the extensions' `capacity_scale`
    (f_L and 1 - D; 1 in the paper's model), so the inverse law runs on the
    capacity F_max act s. The two singular points are resolved by their
    limits: with no capacity and no force the CE rests (0/0 at t = 0); with
    no capacity and some force it yields at the lengthening cap.

    Args:
        force_N: force the CE carries, equal to the SEE force (N, >= 0).
        activation: the activation state act (dimensionless, >= 0).
        f_max_N: maximum isometric force F_max (N).
        v_max_m_per_s: maximum shortening velocity V_max (m/s).
        capacity_scale: the extensions' factor s (dimensionless, >= 0); see
            `capacity_scale`.

    Returns:
        CE shortening velocity (m/s); negative when the CE lengthens.
    """
    return _apply(
        ce_shortening_velocity_kernel, _ce_shortening_velocity_loop, force_N, activation, f_max_N,
        v_max_m_per_s, capacity_scale,
    )  # fmt: skip


def force_length(length_ratio, *, shape):
    """Thelen's (2003) active force-length law: f_L = exp(-(lambda - 1)^2 / gamma).

    Args:
        length_ratio: lambda = L_CE / L_opt (dimensionless).
        shape: gamma (dimensionless, > 0); Thelen's 0.45.

    Returns:
        f_L (dimensionless): 1 at lambda = 1, 1/e at lambda = 1 +- sqrt(gamma).
    """
    return _apply(force_length_kernel, _force_length_loop, length_ratio, shape)


def deactivation_factor(work_J, *, coefficient, f_max_N, optimal_length_m):
    """Work-dependent shortening deactivation: the force factor 1 - D.

    D = c W / (F_max L_opt): the force depression grows in proportion to the
    CE work W done while shortening (Josephson & Stokes 1999; Herzog,
    Leonard & Wu 2000; in a Hill model, McGowan, Neptune & Herzog 2010),
    the work normalised by F_max L_opt so that c is dimensionless and
    carries across muscle sizes. Floored at 0: a muscle cannot push.

    Args:
        work_J: CE work done while shortening since rest (J, >= 0).
        coefficient: c (dimensionless, >= 0).
        f_max_N: F_max (N).
        optimal_length_m: L_opt (m).

    Returns:
        1 - D (dimensionless, in [0, 1]).
    """
    return _apply(deactivation_kernel, _deactivation_loop, work_J, coefficient, f_max_N, optimal_length_m)


#: The fields of a `Muscle` (or `Params`) that `capacity_scale` takes, in its kernel's order:
#: the registry's muscle extensions, then F_max, which normalizes the deactivation's work.
EXTENSION_FIELDS = (*fields("muscle_extension"), "f_max_N")


def extension_arguments(muscle) -> dict:
    """The keyword arguments of `capacity_scale` from a `Muscle` or `Params`."""
    return {name: getattr(muscle, name) for name in EXTENSION_FIELDS}


def capacity_scale(
    ce_length_m,
    work_J,
    *,
    force_length,
    optimal_length_m,
    fl_shape,
    start_length_ratio,
    shortening_deactivation,
    deactivation_coefficient,
    f_max_N,
):
    """The extensions' factor s on the CE force: f_L if on, times 1 - D if on; 1 with both off.

    Args:
        ce_length_m: CE length change from rest, Delta L_CE (m; < 0 when
            shortened): L_CE = lambda0 L_opt + Delta L_CE.
        work_J: CE work done while shortening (J); unused unless deactivation is on.
        force_length, shortening_deactivation: the switches (bools, or 0/1).
        optimal_length_m: L_opt (m).
        fl_shape: gamma (dimensionless).
        start_length_ratio: lambda0 (dimensionless).
        deactivation_coefficient: c (dimensionless).
        f_max_N: F_max (N).

    Returns:
        s (dimensionless); exactly 1.0 where both are off.
    """
    return _apply(
        capacity_scale_kernel, _capacity_scale_loop, ce_length_m, work_J, force_length, optimal_length_m,
        fl_shape, start_length_ratio, shortening_deactivation, deactivation_coefficient, f_max_N,
    )  # fmt: skip


def shortening_work_rate(force_N, shortening_velocity_m_per_s):
    """Rate of the CE work done while shortening, F max(v, 0) (W): the deactivation state's rate.

    Args:
        force_N: CE force (N, >= 0).
        shortening_velocity_m_per_s: CE shortening velocity (m/s).
    """
    return _apply(
        shortening_work_rate_kernel, _shortening_work_rate_loop, force_N, shortening_velocity_m_per_s
    )


def activation_rate(excitation, activation, *, a, b):
    """First-order excitation-activation coupling, Eq. 7: a act' + b act = u.

    Args:
        excitation: neural excitation u(t) (dimensionless, 0 or 1 here).
        activation: activation act (dimensionless).
        a: Eq. 7's time coefficient (s); 0.0625 in the paper.
        b: Eq. 7's gain coefficient (dimensionless); 0.625 in the paper.

    Returns:
        d act / dt (1/s).
    """
    return _apply(activation_rate_kernel, _activation_rate_loop, excitation, activation, a, b)


def see_force(stretch_m, *, stiffness_N_per_m):
    """Linear, tension-only series elastic element, Eq. 10.

    Args:
        stretch_m: SEE length minus its slack length (m).
        stiffness_N_per_m: SEE stiffness k (N/m).

    Returns:
        SEE tension (N, >= 0); zero while the SEE is slack.
    """
    return _apply(see_force_kernel, _see_force_loop, stretch_m, stiffness_N_per_m)


def drag_force(velocity_m_per_s, *, beta_kg_per_m, axis=None):
    """Quadratic fluid drag, Eq. 2, opposing motion: F = -beta |v| v.

    Args:
        velocity_m_per_s: velocity through still fluid (m/s): along a line
            (axis=None, any shape), or vectors along `axis` (e.g. shape (n, 3)
            with axis=-1).
        beta_kg_per_m: drag multiplier beta = Cd rho A / 2 (kg/m), broadcast
            against the velocity (one per vector when axis is given).
        axis: the axis holding vector components; None for motion along a line.

    Returns:
        Drag force (N), the velocity's shape: along the line of travel, or the
        force vectors.
    """
    v = velocity_m_per_s
    if not isinstance(v, float | int):
        v = np.asarray(v, dtype=float)
    if axis is None:
        return _apply(drag_kernel, _drag_loop, v, abs(v), beta_kg_per_m)
    speed = np.sqrt(np.sum(v * v, axis=axis, keepdims=True))
    return _apply(
        drag_kernel, _drag_loop, v, speed, np.expand_dims(np.asarray(beta_kg_per_m, dtype=float), axis)
    )


def ce_power_limit(*, f_max_N, v_max_m_per_s):
    """The CE power limit: max over v of F_max v f(v) at unit activation.

    Args:
        f_max_N: maximum isometric force F_max (N).
        v_max_m_per_s: maximum shortening velocity V_max (m/s).

    Returns:
        (power_W, speed_ratio): the limit (W) and the v/V_max at which it
        occurs, (sqrt(5) - 1) / 4 = 0.309.
    """
    # d/dx [x (1 - x) / (1 + 4x)] = 0  <=>  4x^2 + 2x - 1 = 0.
    x = (math.sqrt(5.0) - 1.0) / 4.0
    power = f_max_N * v_max_m_per_s * x * float(force_velocity(x))
    return float(power), float(x)
