"""One host step of a unit's states, stable at any step: the map the implicit unit step lands on.

A massless CE (or fibre) relaxes onto its tendon's force at a rate that grows
as 1/activation (`muscle.ce_relaxation_rate_per_s`): up to ~10^4 /s in a
converted myoLeg, so that an explicit step of a host's size (Euler at 2 ms)
rings and diverges. `step_kernel` advances a unit over one host step h with

- the activation integrated exactly for the step's excitation, held over the
  step as MuJoCo holds ctrl: Eq. 7 in closed form, De Groote's or MuJoCo's muscle's
  nonlinear law by RK4 on [0, gamma h] and [gamma h, h], three steps each
  (at h = 2 ms from rest, within 1e-6 of the activation);
- the fibre by Alexander's (1977) two-stage SDIRK method, gamma = 1 - 1/sqrt 2:
  L-stable (a stiff mode at any rate x step is damped, never amplified) and
  second order, each stage a scalar Newton solve of the law's own force
  balance (`fiber_velocity_kernel`), bracketed by the law's speed caps;
- the MT length over the step taken as L + V tau from the step's start (V:
  MuJoCo's actuator_velocity), second order like the scheme;
- the CE work of shortening deactivation (the paper law's extension) by the
  same stages, explicitly: it is never stiff.

`Controller(unit_step="implicit")` returns (Phi_h(y) - y) / h as the states'
rate, so that a host's Euler, implicit and implicitfast integrators (act +=
h rate) land exactly on this map, and under RK4 the rate is held over the
step's four stages (read at its first, `control/`), so that RK4 lands there too.

A unit's parameters are one float block (`compiled`'s per-unit floats), read
through the indices below; `law` is 0 for the paper's, `unit_law.LAW_DEGROOTE`.
"""

from __future__ import annotations

import math

import numba

from hillmt_mj.physics import muscle, unit_law

# The per-unit float block (compiled.pack writes it in this order).
F_MAX, V_MAX, STIFFNESS, ACT_A, ACT_B = 0, 1, 2, 3, 4
#: Where the muscle extensions' 6 values start (muscle.EXTENSION_FIELDS less f_max).
EXTENSIONS = 5
MT_REST = 11
U_LO, U_HI = 12, 13
#: Where the De Groote law's `unit_law.parameters` start.
LAW = 14
BLOCK = LAW + unit_law.N_PARAMETERS

#: Alexander's SDIRK2 gamma: both stages' diagonal, and the first stage's time.
GAMMA = 1.0 - 1.0 / math.sqrt(2.0)
#: The largest activation change (1) one SDIRK2 step takes; a host step with more is cut (`step_kernel`).
MAX_ACTIVATION_CHANGE = 0.05
MAX_SUBSTEPS = 8
#: RK4 steps per stage of a nonlinear activation law: at a 2 ms step from rest, 5e-7 of the
#: activation (one step: 4e-5; `tests/test_unit_step.py` against Radau).
_RK4_STEPS = 3
#: Newton iterations at most per stage (a stage takes 1 to 4 law evaluations on myoLeg).
_ITERATIONS = 60
#: RK4's stability limit on the real axis: an explicit step h holds a mode of rate r while r h <= this.
RK4_STABILITY_LIMIT = 2.785
#: Eq. 8's inverse's steepest slope, |g'| at F = 0 (1 + c_s = 5, `muscle.inverse_force_velocity_slope`).
_STEEPEST_SLOPE = abs(muscle.INVERSE_SLOPE_AT_ZERO_FORCE)

_kernel = numba.njit(cache=True, nogil=True, error_model="numpy")


@_kernel
def fiber_velocity_kernel(law, p, length, activation, mt_length, work):
    """(lengthening rate of the CE state (m/s), MT force (N), CE shortening velocity (m/s), rate's slope).

    The paper law's state is the CE length change (its rate minus Eq. 8's
    shortening velocity); De Groote's the fibre length change. The slope is
    d rate / d length (1/s) at the MT length, activation and work held, in
    closed form (De Groote's: `unit_law.fiber_rate_kernel`; 0 where the speed is capped), for
    `_stage`'s Newton solve.
    """
    if law == unit_law.LAW_DEGROOTE:
        rate, force, slope = unit_law.fiber_rate_kernel(
            mt_length, activation, length,
            p[LAW], p[LAW + 1], p[LAW + 2], p[LAW + 3], p[LAW + 4], p[LAW + 5], p[LAW + 6],
            p[LAW + 7], p[LAW + 8], p[LAW + 14], p[LAW + 15], p[LAW + 16], p[LAW + 17], p[LAW + 18],
        )  # fmt: skip
        return rate, force, -rate, slope
    stretch = mt_length - p[MT_REST] - length
    force = muscle.see_force_kernel(stretch, p[STIFFNESS])
    e = EXTENSIONS
    scale = muscle.capacity_scale_kernel(
        length, work, p[e], p[e + 1], p[e + 2], p[e + 3], p[e + 4], p[e + 5], p[F_MAX]
    )
    shortening = muscle.ce_shortening_velocity_kernel(force, activation, p[F_MAX], p[V_MAX], scale)
    slope = 0.0
    capacity = p[F_MAX] * activation * scale
    if capacity > 0.0:
        # d(F / C) / dL_CE: F = k stretch falls by k while taut; Thelen's f_L in C moves by
        # -2 (lambda - 1) / (gamma L_opt) of itself (1 - D depends on the work only).
        ratio = force / capacity
        scale_slope = 0.0
        if p[e] != 0.0:
            optimal = p[e + 1]
            scale_slope = -2.0 * ((p[e + 3] * optimal + length) / optimal - 1.0) / (p[e + 2] * optimal)
        ratio_slope = ((-p[STIFFNESS] if stretch > 0.0 else 0.0) - ratio * capacity * scale_slope) / capacity
        slope = -p[V_MAX] * muscle.inverse_force_velocity_slope_kernel(ratio) * ratio_slope
    return -shortening, force, shortening, slope


@_kernel
def _speed_caps(law, p):
    """The fastest shortening and lengthening of the state (m/s): the bracket of every stage's root."""
    if law == unit_law.LAW_DEGROOTE:
        cap = unit_law.MAX_SPEED_NORM * p[LAW + 1]
        return cap, cap
    return p[V_MAX], muscle.MAX_LENGTHENING_SPEED * p[V_MAX]


@_kernel
def _at_cap(law, p, v):
    """Whether a state's rate v (m/s) sits at one of the law's speed caps."""
    shortening, lengthening = _speed_caps(law, p)
    return v <= -shortening * (1.0 - 1e-9) or v >= lengthening * (1.0 - 1e-9)


@_kernel
def _activation_rate(law, p, u, a):
    if law == unit_law.LAW_DEGROOTE:
        q = LAW
        return unit_law.activation_rate_kernel(u, a, p[q + 9], p[q + 10], p[q + 11], p[q + 12], p[q + 13])
    return muscle.activation_rate_kernel(u, a, p[ACT_A], p[ACT_B])


@_kernel
def _rk4(law, p, u, a, h):
    """The activation after h (s) under excitation u, by RK4 in `_RK4_STEPS` steps."""
    dt = h / _RK4_STEPS
    for _ in range(_RK4_STEPS):
        k1 = _activation_rate(law, p, u, a)
        k2 = _activation_rate(law, p, u, a + 0.5 * dt * k1)
        k3 = _activation_rate(law, p, u, a + 0.5 * dt * k2)
        k4 = _activation_rate(law, p, u, a + dt * k3)
        a = a + dt * (k1 + 2.0 * k2 + 2.0 * k3 + k4) / 6.0
    return a


@_kernel
def activation_at_kernel(law, p, u, a0, h):
    """The activation at the first stage (gamma h) and at the step's end (h) for excitation u held."""
    eq7 = law != unit_law.LAW_DEGROOTE or p[LAW + 9] == unit_law.ACTIVATION_PAPER
    if eq7:
        a_s, b = (p[ACT_A], p[ACT_B]) if law != unit_law.LAW_DEGROOTE else (p[LAW + 10], p[LAW + 11])
        # Eq. 7, a da/dt + b act = u, in closed form: it relaxes onto u/b at rate b/a.
        target = u / b
        return (
            target + (a0 - target) * math.exp(-b * GAMMA * h / a_s),
            target + (a0 - target) * math.exp(-b * h / a_s),
        )
    first = _rk4(law, p, u, a0, GAMMA * h)
    return first, _rk4(law, p, u, first, (1.0 - GAMMA) * h)


@_kernel
def _stage(law, p, base, gh, activation, mt_length, work, guess):
    """The root x of x = base + gh V(x) (V: `fiber_velocity_kernel`), and V(x) there.

    V falls as x grows wherever the tendon is taut (a longer CE, a slacker
    tendon, a slower lengthening), so g(x) = x - base - gh V(x) rises; its root
    lies within base + gh [-shortening cap, +lengthening cap]. Newton's method
    on the law's own slope, one law evaluation an iteration, kept inside a
    bracket that each iterate narrows: a step that would leave it (at the
    tendon's slack kink, say), or a slope <= 0 (a descending limb), bisects instead.

    It stops where |g| is within the tolerance, or where the iterate a step
    would give is estimated to be (Hairer & Wanner 1996, IV.8, eq. 8.10:
    theta / (1 - theta) |step|, theta the steps' contraction, an upper estimate
    for an iteration that converges faster than linearly): that iterate is
    taken without evaluating the law there, its V from the stage's own
    relation, V = (x - base) / gh.
    """
    shortening, lengthening = _speed_caps(law, p)
    lo, hi = base - gh * shortening, base + gh * lengthening
    # 1e-10 of the bracket: ~1e-12 m at a 2 ms step, a force error below 1e-9 F_max on a stiff tendon.
    tolerance = 1e-10 * (hi - lo) + 1e-300
    x = min(max(guess, lo), hi)
    v, _, _, dv = fiber_velocity_kernel(law, p, x, activation, mt_length, work)
    g = x - base - gh * v
    last = math.inf
    for _ in range(_ITERATIONS):
        if abs(g) <= tolerance:
            break
        if g > 0.0:
            hi = x
        else:
            lo = x
        slope = 1.0 - gh * dv
        new = x - g / slope if slope > 0.0 else 0.5 * (lo + hi)
        if not lo < new < hi:
            new = 0.5 * (lo + hi)
        step = abs(new - x)
        theta = step / last
        if last < math.inf and theta < 1.0 and theta / (1.0 - theta) * step <= tolerance:
            return new, (new - base) / gh
        last = step
        v, _, _, dv = fiber_velocity_kernel(law, p, new, activation, mt_length, work)
        x, g = new, new - base - gh * v
        if hi - lo <= tolerance:
            break
    return x, v


def block(
    muscle_, *, mt_rest_length_m: float, u_lo: float, u_hi: float, fiber_length0_m: float, mt_offset_m: float
) -> list[float]:
    """A unit's float block (this module's layout, BLOCK floats): its law's parameters and ctrlrange.

    Args:
        muscle_: the unit's `Muscle` parameters.
        mt_rest_length_m: the MT length (m) at which a paper unit's tendon is slack with dL_CE = 0.
        u_lo, u_hi: the excitation's ctrlrange (1; +-inf where unlimited).
        fiber_length0_m, mt_offset_m: a De Groote unit's fibre length and MT length offset at
            its states' zero (m; `unit_law.parameters`).
    """
    m = muscle_
    out = [m.f_max_N, m.v_max_m_per_s, m.stiffness_N_per_m, m.act_a_s, m.act_b]
    out += [float(getattr(m, name)) for name in muscle.EXTENSION_FIELDS[:-1]]
    out += [mt_rest_length_m, u_lo, u_hi]
    if m.law == "degroote2016":
        return out + list(unit_law.parameters(m, fiber_length0_m, mt_offset_m))
    return out + [0.0] * unit_law.N_PARAMETERS


def explicit_rate_bound_per_s(law: int, p) -> float:
    """The paper law's CE relaxation rate (1/s), fully active and unloaded: what RK4 must hold explicitly.

    k V_max |g'(0)| / (F_max a_max), a_max = u_hi / b the steady activation at the
    largest excitation, |g'(0)| = 5 Eq. 8's steepest slope
    (`muscle.ce_relaxation_rate_per_s`). Measured on the paper's pulley (m = 3 g,
    beta = 0.25 kg/m, EMA = 0.1; docs/model.md): explicit RK4 matches the
    reference to 2e-6 while this rate x h <= 2.8, and is 50-140% off at 4.2
    and above. Lower activations give faster rates still, but there the CE's
    speed saturates at its caps and the explicit step holds. De Groote's law
    has no bound here (0.0: under RK4 its units keep the explicit rates). Its
    fibre's stiffness grows as 1 / (a f_L), and measured both ways it is a
    trade (docs/model.md): on the crosscheck's 45 loads at the default 1e-4 s
    the explicit rates chatter between the speed caps on two (their class
    flips) and the implicit step gives 45 of 45, but on the myo study's
    triceps at RK4 2.5e-4 s the implicit step's second order leaves CE power
    0.60% off the reference against the explicit rates' 0.37%.

    Args:
        law: 0 for the paper's law, `unit_law.LAW_DEGROOTE`.
        p: the unit's float block.
    """
    if law == unit_law.LAW_DEGROOTE:
        return 0.0
    # An unlimited excitation is read at 1, the paper's full excitation.
    steady = (p[U_HI] if p[U_HI] < math.inf else 1.0) / p[ACT_B]
    return p[STIFFNESS] * p[V_MAX] * _STEEPEST_SLOPE / (p[F_MAX] * steady) if steady > 0.0 else 0.0


@_kernel
def step_kernel(law, p, h, u, a0, l0, w0, mt_length, mt_velocity):
    """A unit's states after one host step h (s): (activation (1), CE/fibre state (m), CE work (J)).

    Where the activation changes by more than MAX_ACTIVATION_CHANGE over the
    step (the steps just after an excitation changes), the step is cut into
    that many SDIRK2 substeps (at most MAX_SUBSTEPS), each with the activation
    exact at its own ends: the fibre's error concentrates there, and nowhere
    else does the cost grow.

    Args:
        law: 0 for the paper's law, `unit_law.LAW_DEGROOTE`.
        p: the unit's float block (see the module's indices).
        h: the host's timestep (s), > 0.
        u: the excitation (1), within its ctrlrange, held over the step.
        a0, l0, w0: the states at the step's start: activation (1), the CE
            (fibre) length change (m), the CE work of shortening deactivation (J).
        mt_length: the unit's tendon's length at the step's start (m), as its
            actuator measures it; mt_velocity: its rate (m/s).
    """
    a1, a2 = activation_at_kernel(law, p, u, a0, h)
    n = min(1 + int(abs(a2 - a0) / MAX_ACTIVATION_CHANGE), MAX_SUBSTEPS)
    if n == 1:
        return _sdirk2(law, p, h, a0, a1, a2, l0, w0, mt_length, mt_velocity)
    a, x, w = a0, l0, w0
    for k in range(n):
        first, end = activation_at_kernel(law, p, u, a, h / n)
        start = mt_length + (k * h / n) * mt_velocity
        a, x, w = _sdirk2(law, p, h / n, a, first, end, x, w, start, mt_velocity)
    return a, x, w


@_kernel
def _sdirk2(law, p, h, a0, a1, a2, l0, w0, mt_length, mt_velocity):
    """One SDIRK2 step of h (s): (activation, CE state, CE work) at its end.

    `step_kernel`'s arguments, the activation given at the step's start (a0),
    first stage (a1, at gamma h) and end (a2).
    """
    deactivation = law != unit_law.LAW_DEGROOTE and p[EXTENSIONS + 4] != 0.0
    gh = GAMMA * h
    # Stage 1, at gamma h: x1 = l0 + gamma h V1.
    w1 = w0
    if deactivation:
        _, force, shortening, _ = fiber_velocity_kernel(law, p, l0, a0, mt_length, w0)
        w1 = w0 + gh * muscle.shortening_work_rate_kernel(force, shortening)
    x1, v1 = _stage(law, p, l0, gh, a1, mt_length + gh * mt_velocity, w1, l0)
    # Stage 2, at h: x2 = l0 + (1 - gamma) h V1 + gamma h V2; the step ends there (stiffly accurate).
    p1 = 0.0
    w2 = w0
    if deactivation:
        _, force, shortening, _ = fiber_velocity_kernel(law, p, x1, a1, mt_length + gh * mt_velocity, w1)
        p1 = muscle.shortening_work_rate_kernel(force, shortening)
        w2 = w0 + h * p1
    base = l0 + (1.0 - GAMMA) * h * v1
    guess = x1 + (1.0 - GAMMA) * h * v1
    x2, v2 = _stage(law, p, base, gh, a2, mt_length + h * mt_velocity, w2, guess)
    if _at_cap(law, p, v2):
        # Stage 1's mean speed carried a transient that stage 2 could cancel only beyond the law's
        # speed cap (a tendon far from its balance, or going slack): the linear theory behind
        # L-stability fails there, and a backward-Euler step from stage 1 lands instead.
        x2 = _stage(law, p, x1, (1.0 - GAMMA) * h, a2, mt_length + h * mt_velocity, w2, x1)[0]
    if deactivation:
        _, force, shortening, _ = fiber_velocity_kernel(law, p, x2, a2, mt_length + h * mt_velocity, w2)
        w2 = w0 + h * ((1.0 - GAMMA) * p1 + GAMMA * muscle.shortening_work_rate_kernel(force, shortening))
    return a2, x2, w2


@_kernel
def step_rates_kernel(law, p, h, u, a0, l0, w0, mt_length, mt_velocity):
    """(Phi_h(y) - y) / h for each state: the rates on which act += h rate lands on `step_kernel`."""
    a, x, w = step_kernel(law, p, h, u, a0, l0, w0, mt_length, mt_velocity)
    return (a - a0) / h, (x - l0) / h, (w - w0) / h


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _step_rates_loop(out, laws, blocks, h, u, a, x, w, mt_length, mt_velocity):
    for i in range(out.shape[0]):
        r = step_rates_kernel(laws[i], blocks[i], h, u[i], a[i], x[i], w[i], mt_length[i], mt_velocity[i])
        out[i, 0], out[i, 1], out[i, 2] = r[0], r[1], r[2]


def step_rates(laws, blocks, h, u, a, x, w, mt_length, mt_velocity):
    """`step_rates_kernel` over units: an (n, 3) array of (activation, CE state, CE work) rates.

    Args:
        laws: (n,) int law codes; blocks: (n, BLOCK) float blocks; h: the step (s);
        u, a, x, w, mt_length, mt_velocity: (n,) floats, `step_kernel`'s.
    """
    import numpy as np

    n = len(laws)
    out = np.empty((n, 3))
    if n:
        _step_rates_loop(
            out, np.asarray(laws, dtype=np.int64), np.ascontiguousarray(blocks, dtype=float), float(h),
            *(np.ascontiguousarray(v, dtype=float) for v in (u, a, x, w, mt_length, mt_velocity)),
        )  # fmt: skip
    return out


@_kernel
def bias_kernel(law, p, length, activation, mt_length, work):
    """A unit actuator's bias at its states (N, <= 0): minus its MT force.

    The paper law's in MuJoCo's affine arithmetic (`muscle.see_bias_kernel`),
    De Groote's its tendon force (`unit_law.tendon_force_kernel`, `fiber_velocity_kernel`'s).
    """
    if law == unit_law.LAW_DEGROOTE:
        q = LAW
        return -unit_law.tendon_force_kernel(
            mt_length, length, p[q], p[q + 2], p[q + 3], p[q + 4], p[q + 6], p[q + 14], p[q + 15]
        )
    return muscle.see_bias_kernel(length, mt_length, p[MT_REST], p[STIFFNESS])


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _biases_loop(out, laws, blocks, x, a, mt_length, w):
    for i in range(out.shape[0]):
        out[i] = bias_kernel(laws[i], blocks[i], x[i], a[i], mt_length[i], w[i])


def biases(laws, blocks, x, a, mt_length, w):
    """Each unit actuator's bias at its states (N, <= 0: minus the MT force): (n,) floats, `bias_kernel`'s."""
    import numpy as np

    out = np.empty(len(laws))
    if len(laws):
        _biases_loop(
            out, np.asarray(laws, dtype=np.int64), np.ascontiguousarray(blocks, dtype=float),
            *(np.ascontiguousarray(v, dtype=float) for v in (x, a, mt_length, w)),
        )  # fmt: skip
    return out
