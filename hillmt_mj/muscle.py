"""The constitutive laws of the muscle-tendon unit, written once.

Richards & Sawicki (2012), Eqs. 2, 6-8 and 10. Both the MuJoCo engine's control
callback and the scipy reference call these functions, so the two paths share
their physics and differ only in how they integrate it.

Every function takes floats or numpy arrays (broadcast elementwise). Velocities
of the contractile element (CE) are *shortening* velocities: positive when the
CE shortens, as in the paper's Eq. 8.
"""

from __future__ import annotations

import numpy as np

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


def force_velocity(speed_ratio):
    """Hill's force-velocity law, Eq. 8a (shortening) and 8b (lengthening).

    Args:
        speed_ratio: CE shortening velocity over V_max (dimensionless);
            negative when the CE lengthens.

    Returns:
        f(v): CE force over F_max * activation (dimensionless); 1 at v = 0,
        0 at v = V_max, rising to 1.8265 as lengthening grows without bound.
    """
    x = np.asarray(speed_ratio, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):  # each branch off its domain
        shortening = (1.0 - x) / (1.0 + _SHORTENING_CURVATURE * x)
        lengthening = 1.8 - 0.8 * (1.0 + x) / (1.0 - _LENGTHENING_CURVATURE * x)
    return np.where(x >= 0.0, shortening, lengthening)


def inverse_force_velocity(force_ratio):
    """Inverse of `force_velocity`: the speed at which the CE gives a force.

    Args:
        force_ratio: CE force over F_max * activation (dimensionless, >= 0).

    Returns:
        CE shortening velocity over V_max (dimensionless), in
        [-MAX_LENGTHENING_SPEED, 1].
    """
    f = np.asarray(force_ratio, dtype=float)
    shortening = (1.0 - f) / (1.0 + _SHORTENING_CURVATURE * f)
    # Past the asymptote the denominator is <= 0: flooring it sends the ratio
    # to -inf, which the cap then clips. (No np.errstate: it costs more than
    # the arithmetic at four callback calls per step.)
    denominator = np.maximum(0.8 + _LENGTHENING_CURVATURE * (1.8 - f), 1e-300)
    lengthening = np.maximum((1.0 - f) / denominator, -MAX_LENGTHENING_SPEED)
    return np.where(f <= 1.0, shortening, lengthening)


def ce_shortening_velocity(force_N, activation, *, f_max_N, v_max_m_per_s):
    """CE shortening velocity of a massless CE carrying `force_N` (Eqs. 5, 6).

    The two singular points are resolved by their limits: with no activation
    and no force the CE rests (0/0 at t = 0); with no activation and some
    force it yields at the lengthening cap.

    Args:
        force_N: force the CE carries, equal to the SEE force (N, >= 0).
        activation: the activation state act (dimensionless, >= 0).
        f_max_N: maximum isometric force F_max (N).
        v_max_m_per_s: maximum shortening velocity V_max (m/s).

    Returns:
        CE shortening velocity (m/s); negative when the CE lengthens.
    """
    force = np.asarray(force_N, dtype=float)
    capacity = f_max_N * np.asarray(activation, dtype=float)
    active = capacity > 0.0
    speed = inverse_force_velocity(force / np.where(active, capacity, 1.0))
    passive = np.where(force > 0.0, -MAX_LENGTHENING_SPEED, 0.0)
    return v_max_m_per_s * np.where(active, speed, passive)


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
    return (np.asarray(excitation, dtype=float) - b * np.asarray(activation)) / a


def see_force(stretch_m, *, stiffness_N_per_m):
    """Linear, tension-only series elastic element, Eq. 10.

    Args:
        stretch_m: SEE length minus its slack length (m).
        stiffness_N_per_m: SEE stiffness k (N/m).

    Returns:
        SEE tension (N, >= 0); zero while the SEE is slack.
    """
    return stiffness_N_per_m * np.maximum(np.asarray(stretch_m, dtype=float), 0.0)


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
    v = np.asarray(velocity_m_per_s, dtype=float)
    if axis is None:
        return -beta_kg_per_m * v * np.abs(v)
    speed = np.sqrt(np.sum(v * v, axis=axis, keepdims=True))
    # (-beta v) |v|, in the line form's order: along one axis both are bit-equal.
    return (-np.expand_dims(np.asarray(beta_kg_per_m, dtype=float), axis) * v) * speed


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
    x = (np.sqrt(5.0) - 1.0) / 4.0
    power = f_max_N * v_max_m_per_s * x * float(force_velocity(x))
    return float(power), float(x)
