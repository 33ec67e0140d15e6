"""A De Groote unit as a whole: its states' rates and its MT force from its MT length, written once.

The curves are `degroote`'s (De Groote et al. 2016, as OpenSim 4.6's
DeGrooteFregly2016Muscle); this module composes them into the unit the
Controller drives: a massless fibre, at a pennation angle of constant
thickness, in series with a nonlinear, tension-only tendon. The compiled
callback, its numpy twin and the scipy reference all call `rates_kernel`, so
the three share one law; `rest_fiber_length` finds the fibre length at which
a unit starts in force equilibrium at qpos0.

The state is the fibre length, as the change Delta L_f from that rest length
(the unit actuator's second state; 0 at the start), not the normalised tendon force:
with the fibre length known, a slack tendon (force 0 over a whole range of
tendon lengths) is still a definite state, and the fibre's velocity follows
from the force balance; with the tendon force as the state, a slack tendon
leaves the fibre length undetermined (docs/model.md, "The De Groote law").

Sign convention: the fibre rate is a LENGTHENING velocity (m/s, positive
when the fibre lengthens), `degroote`'s; the paper law's CE state is a
length change too, so its rate is minus `muscle`'s shortening velocity.
"""

from __future__ import annotations

import math

import numba

from hillmt_mj.params import CHOICES
from hillmt_mj.physics import degroote, mujoco_activation, muscle, passive

#: Normalised fibre speed cap (in v_max L_opt per second), the paper law's
#: MAX_LENGTHENING_SPEED: beyond it a massless fibre at a tiny active force
#: would move without bound; the cap keeps the ODE Lipschitz.
MAX_SPEED_NORM = muscle.MAX_LENGTHENING_SPEED
#: Index of the De Groote law, and of each activation law, among their names (params.CHOICES):
#: the paper's Eq. 7 (0), De Groote's and MuJoCo's muscle's (`mujoco_activation`).
LAW_DEGROOTE = CHOICES["law"].index("degroote2016")
ACTIVATION_PAPER = CHOICES["activation_dynamics"].index("paper")
ACTIVATION_DEGROOTE = CHOICES["activation_dynamics"].index("degroote2016")
ACTIVATION_MUJOCO = CHOICES["activation_dynamics"].index("mujoco")
#: Newton iterations of the damped force balance (it converges in 4 to 6).
_NEWTON_ITERATIONS = 40

_kernel = numba.njit(cache=True, nogil=True, error_model="numpy")


@_kernel
def _balance(v, active, damping, residual):
    """active f_V(v) + damping v - residual: increasing in v."""
    return active * degroote.force_velocity_kernel(v) + damping * v - residual


@_kernel
def fiber_velocity_norm_kernel(residual, active, damping):
    """The normalised lengthening velocity v (1) at which active f_V(v) + damping v = residual.

    residual is the force the fibre must give beyond its passive force, over
    F_max (the tendon's along the fibre less f_PE); active is a f_L (>= 0).
    Without damping, the closed form (the inverse force-velocity curve); with
    it, Newton's method on the increasing balance, bracketed. Clipped to
    +-MAX_SPEED_NORM.
    """
    if damping == 0.0:
        v = degroote.inverse_force_velocity_kernel(residual / active)
    else:
        lo, hi = -MAX_SPEED_NORM, MAX_SPEED_NORM
        if _balance(lo, active, damping, residual) >= 0.0:
            return lo
        if _balance(hi, active, damping, residual) <= 0.0:
            return hi
        v = 0.0
        for _ in range(_NEWTON_ITERATIONS):
            g = _balance(v, active, damping, residual)
            if g > 0.0:
                hi = v
            else:
                lo = v
            step = 1e-7
            slope = (
                _balance(v + step, active, damping, residual) - _balance(v - step, active, damping, residual)
            ) / (2.0 * step)
            new = v - g / slope
            if not lo < new < hi:
                new = 0.5 * (lo + hi)  # Newton left the bracket: bisect
            if abs(new - v) <= 1e-15 * (1.0 + abs(v)):
                v = new
                break
            v = new
    return min(max(v, -MAX_SPEED_NORM), MAX_SPEED_NORM)


@_kernel
def rates_kernel(
    mt_length,
    activation,
    fiber_change,
    excitation,
    f_max,
    v_max,
    optimal_fiber_length,
    tendon_slack_length,
    tendon_stiffness,
    passive_strain,
    pennation_at_optimal,
    damping,
    min_activation,
    activation_law,
    act_a,
    act_b,
    tau_a,
    tau_d,
    fiber_length0,
    mt_offset,
    passive_curve,
    passive_lmax,
    passive_fpmax,
):
    """A De Groote unit's (activation rate (1/s), fibre lengthening rate (m/s), MT force (N)).

    Args:
        mt_length: the unit's tendon's length as MuJoCo measures it (m); the MT
            length is that plus mt_offset.
        activation: activation a (1).
        fiber_change: the fibre state, L_f - fiber_length0 (m).
        excitation: u (1), within its ctrlrange.
        f_max: F_max (N).
        v_max: the fibre's maximum shortening speed (m/s): OpenSim's
            max_contraction_velocity times L_opt.
        optimal_fiber_length, tendon_slack_length: L_opt, L_s (m).
        tendon_stiffness: kT (1), `degroote.tendon_stiffness_kernel`.
        passive_strain: the passive curve's strain at F_max (1).
        pennation_at_optimal: alpha_opt (rad).
        damping: fibre damping (1).
        min_activation: the activation floor of the active force (1).
        activation_law: ACTIVATION_PAPER (0) for Eq. 7 (a, b),
            ACTIVATION_DEGROOTE for De Groote's (tau_a, tau_d; smoothing
            `degroote`'s default), ACTIVATION_MUJOCO for MuJoCo's muscle's
            (tau_a, tau_d, the smoothing width in act_a's place).
        act_a, act_b: Eq. 7's a (s) and b (1); under ACTIVATION_MUJOCO, act_a
            is MuJoCo's smoothing width (1, its dynprm[2]) instead (`parameters`).
        tau_a, tau_d: De Groote's or MuJoCo's time constants (s).
        fiber_length0: the fibre's rest length (m), `rest_fiber_length`.
        mt_offset: the MT length less the tendon's (m), `at_rest`: 0 on a
            host's tendon, which is the MT; on joints or the paper's load, the
            MT length at qpos0 less the unit's own tendon's.
        passive_curve: the passive fibre curve, `passive.DEGROOTE` (its strain
            passive_strain) or `passive.MUJOCO` (MuJoCo's muscle's, with
            passive_lmax and passive_fpmax, both (1)).
    """
    fiber_rate, force, _ = fiber_rate_kernel(
        mt_length, activation, fiber_change, f_max, v_max, optimal_fiber_length, tendon_slack_length,
        tendon_stiffness, passive_strain, pennation_at_optimal, damping, min_activation, fiber_length0,
        mt_offset, passive_curve, passive_lmax, passive_fpmax,
    )  # fmt: skip
    return (
        activation_rate_kernel(excitation, activation, activation_law, act_a, act_b, tau_a, tau_d),
        (fiber_rate),
        force,
    )


@_kernel
def activation_rate_kernel(excitation, activation, activation_law, act_a, act_b, tau_a, tau_d):
    """d activation / dt (1/s) of a De Groote unit by its activation law (`rates_kernel`'s args).

    The one place the activation laws are told apart: the engine (explicit
    rates and `unit_step`'s implicit map), the compiled callback and the
    scipy reference all come here.
    """
    if activation_law == ACTIVATION_DEGROOTE:
        return degroote.activation_rate_kernel(
            excitation, activation, tau_a, tau_d, degroote.DEFAULT_ACTIVATION_SMOOTHING
        )
    if activation_law == ACTIVATION_MUJOCO:
        return mujoco_activation.activation_rate_kernel(excitation, activation, tau_a, tau_d, act_a)
    return muscle.activation_rate_kernel(excitation, activation, act_a, act_b)


@_kernel
def fiber_rate_kernel(
    mt_length,
    activation,
    fiber_change,
    f_max,
    v_max,
    optimal_fiber_length,
    tendon_slack_length,
    tendon_stiffness,
    passive_strain,
    pennation_at_optimal,
    damping,
    min_activation,
    fiber_length0,
    mt_offset,
    passive_curve,
    passive_lmax,
    passive_fpmax,
):
    """A De Groote unit's (fibre lengthening rate (m/s), MT force (N), the rate's slope (1/s)).

    The rate from the force balance; its slope is d rate / d fiber_change at
    the MT length and activation held, in closed form from the curves' own
    slopes (0 at the speed caps), for `unit_step`'s Newton solve. The
    arguments are `rates_kernel`'s, less the excitation and the activation law's.
    """
    fiber, cos_alpha, tendon_norm = _geometry_kernel(
        mt_length, fiber_change, optimal_fiber_length, tendon_slack_length, pennation_at_optimal,
        fiber_length0, mt_offset,
    )  # fmt: skip
    length_norm = fiber / optimal_fiber_length
    tendon_force, tendon_slope = degroote.tendon_force_length_and_slope_kernel(tendon_norm, tendon_stiffness)
    passive_force, passive_slope = passive.force_and_slope_kernel(
        length_norm, passive_curve, passive_strain, passive_lmax, passive_fpmax
    )
    residual = tendon_force / cos_alpha - passive_force
    floor = muscle.maximum_kernel(activation, min_activation)
    active_fl, active_fl_slope = degroote.active_force_length_and_slope_kernel(length_norm)
    active = floor * active_fl
    velocity = fiber_velocity_norm_kernel(residual, active, damping)
    slope = 0.0
    if abs(velocity) < MAX_SPEED_NORM:
        # d/dL of the balance active f_V(v) + damping v = residual, L the fibre length:
        # sin(alpha) = h / L gives d cos / dL = sin^2 / (L cos), so d l_T / dL = -1 / (L_s cos).
        # Arranged for few divisions: this is the inner loop of `unit_step`'s Newton solve.
        sin_squared = 1.0 - cos_alpha * cos_alpha
        along = tendon_slope / tendon_slack_length + tendon_force * sin_squared / (fiber * cos_alpha)
        tendon_slope = along / (cos_alpha * cos_alpha)
        # f_V(v) is residual / active exactly without damping; d f_V / dv = d1 d2 / sqrt(t^2 + 1).
        multiplier = residual / active if damping == 0.0 else degroote.force_velocity_kernel(velocity)
        length_slope = (passive_slope + multiplier * floor * active_fl_slope) / optimal_fiber_length
        root = math.sqrt(1.0 + degroote.force_velocity_argument_kernel(velocity) ** 2)
        balance_slope = -v_max * (tendon_slope + length_slope)
        if damping == 0.0:
            slope = balance_slope * root / (active * degroote.FORCE_VELOCITY_SLOPE)
        else:
            slope = balance_slope / (active * degroote.FORCE_VELOCITY_SLOPE / root + damping)
    return velocity * v_max, f_max * tendon_force, slope


@_kernel
def tendon_force_kernel(mt_length, fiber_change, f_max, optimal_fiber_length, tendon_slack_length,
                        tendon_stiffness, pennation_at_optimal, fiber_length0, mt_offset):  # fmt: skip
    """A De Groote unit's MT force (N): `fiber_rate_kernel`'s, without the force balance."""
    tendon_norm = _geometry_kernel(
        mt_length, fiber_change, optimal_fiber_length, tendon_slack_length, pennation_at_optimal,
        fiber_length0, mt_offset,
    )[2]  # fmt: skip
    return f_max * degroote.tendon_force_length_kernel(tendon_norm, tendon_stiffness)


@_kernel
def _geometry_kernel(mt_length, fiber_change, optimal_fiber_length, tendon_slack_length,
                     pennation_at_optimal, fiber_length0, mt_offset):  # fmt: skip
    """(fibre length (m), cos pennation (1), tendon length / slack length (1)) at a fibre state."""
    fiber = fiber_length0 + fiber_change
    cos_alpha = degroote.cos_pennation_kernel(fiber, optimal_fiber_length, pennation_at_optimal)
    return fiber, cos_alpha, ((mt_length + mt_offset) - fiber * cos_alpha) / tendon_slack_length


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _rates_loop(out, args):
    for i in range(out.shape[0]):
        a = args[i]
        r = rates_kernel(
            a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10],
            a[11], a[12], a[13], a[14], a[15], a[16], a[17], a[18], a[19], a[20], a[21], a[22],
        )  # fmt: skip
        out[i, 0], out[i, 1], out[i, 2] = r[0], r[1], r[2]


#: How many parameters follow the four states in `rates_kernel`, and where among them the fibre's
#: rest length, the MT offset and the passive curve's three sit.
N_PARAMETERS = 19
FIBER_LENGTH0, MT_OFFSET, PASSIVE = 14, 15, 16


def parameters(m, fiber_length0_m: float, mt_offset_m: float = 0.0) -> tuple[float, ...]:
    """`rates_kernel`'s arguments after the states, from a `Muscle` (or Params) and its fibre's rest (m).

    The activation law's code is its index among the names; under MuJoCo's law
    the smoothing width takes Eq. 7's a's place (Eq. 7 is not used there), so the block keeps
    its N_PARAMETERS floats, which the compiled callback unpacks one by one.
    """
    code = CHOICES["activation_dynamics"].index(m.activation_dynamics)
    return (
        float(m.f_max_N),
        float(m.v_max_m_per_s),
        float(m.optimal_fiber_length_m),
        float(m.tendon_slack_length_m),
        float(degroote.tendon_stiffness_kernel(m.tendon_strain_at_f_max)),
        float(m.passive_strain_at_f_max),
        float(m.pennation_at_optimal_rad),
        float(m.fiber_damping),
        float(m.min_activation),
        float(code),
        float(m.activation_smoothing_width if code == ACTIVATION_MUJOCO else m.act_a_s),
        float(m.act_b),
        float(m.activation_time_constant_s),
        float(m.deactivation_time_constant_s),
        float(fiber_length0_m),
        float(mt_offset_m),
        *passive.curve_parameters(m),
    )


def rates(mt_length_m, activation, fiber_change_m, excitation, parameters_) -> tuple:
    """`rates_kernel` over arrays: (activation rate, fibre rate, force) arrays of the states' shape.

    Args:
        mt_length_m, activation, fiber_change_m, excitation: the states (arrays of one shape,
            or floats).
        parameters_: `parameters(...)` of one unit, or an array (n, N_PARAMETERS), a row an element.
    """
    import numpy as np

    states = np.broadcast_arrays(
        *(np.asarray(s, dtype=float) for s in (mt_length_m, activation, fiber_change_m, excitation))
    )
    shape = states[0].shape
    n = int(np.prod(shape)) if shape else 1
    table = np.empty((n, 4 + N_PARAMETERS))
    for k in range(4):
        table[:, k] = states[k].reshape(-1)
    table[:, 4:] = np.broadcast_to(np.asarray(parameters_, dtype=float), (n, N_PARAMETERS))
    out = np.empty((n, 3))
    _rates_loop(out, table)
    return tuple(out[:, k].reshape(shape) for k in range(3))


def at_rest(m, tendon_length0_m: float, *, own_tendon: bool) -> tuple[float, float]:
    """A unit's fibre rest length (m) and MT offset (m, `rates_kernel`'s mt_offset).

    On a host's tendon (own_tendon False) the tendon is the MT: offset 0. On the
    unit's own tendon (joints, the paper's load), whose length is a length
    change, the MT length at qpos0 is `mt_length_at_rest_m`, by default the
    tendon at its slack length plus the fibre at L_opt along it,
    L_s + L_opt cos(alpha_opt).

    Raises:
        NoEquilibriumError: `rest_fiber_length`'s.
    """
    mt_length0 = tendon_length0_m
    if own_tendon:
        mt_length0 = m.mt_length_at_rest_m
        if mt_length0 is None:
            optimal = m.optimal_fiber_length_m or m.optimal_length_m
            mt_length0 = m.tendon_slack_length_m + optimal * math.cos(m.pennation_at_optimal_rad)
    return rest_fiber_length(m, mt_length0), mt_length0 - tendon_length0_m


class NoEquilibriumError(ValueError):
    """No fibre length puts a unit in force equilibrium at its MT length at rest."""


def rest_fiber_length(m, mt_length_m: float, *, activation: float = 0.0) -> float:
    """The fibre length (m) at which a unit with a slack length starts in force equilibrium.

    The paper law has no passive fibre force, so at activation 0 its
    equilibrium is the SEE at its slack length: L_f = L_MT - L_s. The De
    Groote law's is the fibre length at which its rate is 0 at `activation`
    (OpenSim's equilibrateMuscles), found by bisection between the shortest
    fibre (degroote.MIN_FIBER_LENGTH_NORM L_opt, or just past the pennation's
    thickness) and the fibre that leaves the tendon at its slack length.

    Raises:
        NoEquilibriumError: the MT length is shorter than the slack length
            plus the shortest fibre (along the tendon); the message names the lengths.
    """
    slack = m.tendon_slack_length_m
    if m.law != "degroote2016":
        fiber = mt_length_m - slack
        if not fiber > 0.0:
            raise NoEquilibriumError(
                f"no equilibrium at qpos0: the MT length {mt_length_m:.6g} m is not longer than the tendon"
                f" slack length {slack:.6g} m, so the fibre would have no length"
            )
        return fiber
    l_opt, alpha = m.optimal_fiber_length_m, m.pennation_at_optimal_rad
    thickness = l_opt * math.sin(alpha)
    shortest = max(degroote.MIN_FIBER_LENGTH_NORM * l_opt, thickness * (1.0 + 1e-9))
    along = shortest * float(degroote.cos_pennation_kernel(shortest, l_opt, alpha))
    args = parameters(m, 0.0, 0.0)

    def rate(fiber):
        return rates_kernel(mt_length_m, activation, fiber, 0.0, *args)[1]

    if not mt_length_m - along > slack or not rate(shortest) > 0.0:
        raise NoEquilibriumError(
            f"no equilibrium at qpos0: the MT length {mt_length_m:.6g} m is shorter than the tendon slack"
            f" length {slack:.6g} m plus the shortest fibre along the tendon, {along:.6g} m"
            f" ({degroote.MIN_FIBER_LENGTH_NORM:g} L_opt)"
        )
    lo = shortest
    hi = float(degroote.fiber_length_from_along_tendon_kernel(mt_length_m - slack, l_opt, alpha))
    return bisect_falling(rate, lo, hi)


def bisect_falling(rate, lo: float, hi: float, *, iterations: int = 200) -> float:
    """The root of a falling `rate` bracketed by rate(lo) > 0 > rate(hi), by bisection to the last bit.

    Returns the end of the final bracket where |rate| is the smaller.
    """
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if rate(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return lo if abs(rate(lo)) <= abs(rate(hi)) else hi


def on_paper_load(m) -> tuple[float, ...]:
    """`rates_kernel`'s parameters of a unit on the paper's load (a `Params`), whose MT length is a change.

    The kernel then takes the MT length change (m, 0 at rest) for its tendon
    length: its offset is the MT length at rest (`at_rest` on a tendon of length 0).
    """
    fiber0, offset = at_rest(m, 0.0, own_tendon=True)
    return parameters(m, fiber0, offset)


def tendon_energy(m, tendon_length_m):
    """Elastic energy of the tendon (J) at a length (m): F_max L_s times the integral of f_T from slack.

    16-point Gauss-Legendre on the smooth exponential branch (exact to
    rounding over a tendon's strains); 0 when slack.
    """
    import numpy as np

    nodes, weights = np.polynomial.legendre.leggauss(16)
    length = np.asarray(tendon_length_m, dtype=float)
    stretch = np.maximum(length - m.tendon_slack_length_m, 0.0)
    points = m.tendon_slack_length_m + stretch[..., None] * (nodes + 1.0) / 2.0
    force = degroote.tendon_force(
        points,
        tendon_slack_length_m=m.tendon_slack_length_m,
        f_max_N=m.f_max_N,
        tendon_strain_at_f_max=m.tendon_strain_at_f_max,
    )
    return np.sum(force * weights, axis=-1) * stretch / 2.0
