"""The reference: the paper's equations as an ODE solved by scipy, and any unit on a prescribed MT length.

State y = [act, l_ce, x, v]: activation, CE length change (m), plate position
(m) and velocity (m/s); with shortening deactivation on, a fifth state w, the
CE work done while shortening (J). (Off, the state stays four long: the
solver's error norm averages over the states, so a fifth, even at rest, would
change its steps.) The MT length change is -EMA x (Eq. 11), the SEE
force k (L_mt - l_ce) (Eqs. 9-10), and the plate obeys m x'' = EMA F - beta
v |v| (Eq. 1), with m the virtual mass and, on the crank of the dynamic-EMA
extension, the length change and EMA of `hillmt_mj.load`. The integration
restarts at the excitation's edges so that the solver never steps across a
discontinuity.

`simulate_unit` drives one unit of any law on any host instead: its MT
length L_MT(t) recorded from a MuJoCo run is the load, so what is checked is
the unit's own ODE and how MuJoCo integrates it.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

from hillmt_mj.params import Params
from hillmt_mj.physics import load, muscle, unit_law
from hillmt_mj.sim.states import MIN_LENGTH_RATIO, States, excitation, sample_times, steps_in

#: The solver: LSODA switches to BDF where the problem is stiff. On the 45
#: paper conditions it agrees with Radau at the same tolerance to 2e-6 of the
#: engine's 0.5% tolerance, and is 12 times faster (docs/performance.md).
DEFAULT_METHOD = "LSODA"
#: Tolerances at which the reference is taken as the truth for the engine.
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = (1e-12, 1e-14, 1e-13, 1e-12)  # act (1), l_ce (m), x (m), v (m/s)
#: Absolute tolerance of the CE work state (J), where shortening deactivation adds it:
#: the l_ce tolerance times F_max's scale (10 N) over ten.
WORK_ATOL_J = 1e-14
#: Sample interval of the reference's traces (s), the engine's default step.
DEFAULT_SAMPLE_DT_S = 1e-4


class ReferenceError(RuntimeError):
    """The ODE solver failed."""


def rhs(t: float, y: np.ndarray, params: Params, u: float) -> np.ndarray:
    """dy/dt of the muscle-tendon-load ODE under a constant excitation u.

    Args:
        t: time (s), unused: the system is autonomous between edges.
        y: [act, l_ce (m), x (m), v (m/s)], and w (J) with shortening
            deactivation on; shape (4,) or (5,), or those by n.
        params: the condition.
        u: excitation over this segment.
    """
    if np.ndim(y) == 1:
        return compiled_rhs(params)(t, y, params, u)
    return _rhs_on_arrays(y, params, u)


def _rhs_on_arrays(y: np.ndarray, params: Params, u: float) -> np.ndarray:
    """`rhs` for states by n (shape (4 or 5, n)): the laws' array forms."""
    act, l_ce, x, v = y[:4]
    work = y[4] if params.shortening_deactivation else 0.0
    if params.dynamic_ema:
        # The crank (hillmt_mj.load): Delta L_MT = L(phi0 - x/R) - L(phi0), load force EMA(x) F.
        mt_length, ema = load.mt_length_change(x, params), load.ema_at(x, params)
    else:
        mt_length, ema = -params.ema * x, params.ema
    if params.law == "degroote2016":
        # The fibre on the MT length change (`unit_law.on_paper_load`), the tendon's force on the load.
        rate, fiber_rate, force = unit_law.rates_kernel(mt_length, act, l_ce, u, *_on_paper_load(params))
        drag = muscle.drag_force(v, beta_kg_per_m=params.beta_kg_per_m)
        return np.array([rate, fiber_rate, v, (ema * force + drag) / params.virtual_mass_kg])
    force = muscle.see_force(mt_length - l_ce, stiffness_N_per_m=params.stiffness_N_per_m)
    scale = muscle.capacity_scale(l_ce, work, **muscle.extension_arguments(params))
    shortening = muscle.ce_shortening_velocity(
        force, act, f_max_N=params.f_max_N, v_max_m_per_s=params.v_max_m_per_s, capacity_scale=scale
    )
    rates = [
        muscle.activation_rate(u, act, a=params.act_a_s, b=params.act_b),
        -shortening,
        v,
        (ema * force + muscle.drag_force(v, beta_kg_per_m=params.beta_kg_per_m)) / params.virtual_mass_kg,
    ]
    if params.shortening_deactivation:
        rates.append(muscle.shortening_work_rate(force, shortening))
    return np.array(rates)


@functools.lru_cache(maxsize=256)
def _on_paper_load(params: Params) -> tuple[float, ...]:
    """`unit_law.on_paper_load`, once per condition (its rest length is a bisection)."""
    return unit_law.on_paper_load(params)


# The constants `_rates_kernel` reads, by index, in the order `_constants` writes them.
_K, _FMAX, _VMAX, _FL, _LOPT, _SHAPE, _START, _SD, _COEFF, _A, _B, _BETA, _MASS, _EMA = range(14)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _rates_kernel(y, u, c, mt_length, ema):
    """dy/dt of one state vector y from the laws' scalar kernels: `_rhs_on_arrays`, bit for bit.

    c: `_constants`; mt_length, ema: the crank's at y's x, or NaN for the
    constant EMA (computed here from c).
    """
    act, l_ce, x, v = y[0], y[1], y[2], y[3]
    sd = c[_SD] != 0.0
    work = y[4] if sd else 0.0
    if mt_length != mt_length:  # NaN: the constant EMA
        ema = c[_EMA]
        mt_length = -ema * x
    force = muscle.see_force_kernel(mt_length - l_ce, c[_K])
    scale = muscle.capacity_scale_kernel(
        l_ce, work, c[_FL], c[_LOPT], c[_SHAPE], c[_START], c[_SD], c[_COEFF], c[_FMAX]
    )
    shortening = muscle.ce_shortening_velocity_kernel(force, act, c[_FMAX], c[_VMAX], scale)
    out = np.empty(5 if sd else 4)
    out[0] = muscle.activation_rate_kernel(u, act, c[_A], c[_B])
    out[1] = -shortening
    out[2] = v
    out[3] = (ema * force + muscle.drag_kernel(v, abs(v), c[_BETA])) / c[_MASS]
    if sd:
        out[4] = muscle.shortening_work_rate_kernel(force, shortening)
    return out


def _constants(params: Params) -> np.ndarray:
    """The condition's constants as `_rates_kernel` reads them (switches as 1.0 or 0.0)."""
    ext = muscle.extension_arguments(params)
    return np.array(
        [
            params.stiffness_N_per_m,
            params.f_max_N,
            params.v_max_m_per_s,
            float(ext["force_length"]),
            ext["optimal_length_m"],
            ext["fl_shape"],
            ext["start_length_ratio"],
            float(ext["shortening_deactivation"]),
            ext["deactivation_coefficient"],
            params.act_a_s,
            params.act_b,
            params.beta_kg_per_m,
            params.virtual_mass_kg,
            params.ema,
        ],
        dtype=float,
    )


def compiled_rhs(params: Params):
    """`rhs` for one condition and 1-D states, its constants read once: f(t, y, params, u) -> dy/dt.

    One call of a compiled function per evaluation, where `rhs` on arrays
    calls a law at a time through numba's type dispatch (which took 45 s of
    a profiled `hillmt replicate`; issue 29). The same kernels, the same bits.
    """
    if params.law != "paper":
        # The De Groote unit: its own compiled kernel (`unit_law.rates_kernel`) on the 1-D state.
        def f(t, y, params, u):
            return _rhs_on_arrays(y, params, u)

        return f
    c = _constants(params)
    if not params.dynamic_ema:
        nan = float("nan")

        def f(t, y, params, u):
            return _rates_kernel(y, u, c, nan, nan)

    else:

        def f(t, y, params, u):
            x = y[2]
            return _rates_kernel(
                y, u, c, float(load.mt_length_change(x, params)), float(load.ema_at(x, params))
            )

    return f


def n_states(params: Params) -> int:
    """How many states the reference integrates for a condition: 4, or 5 with shortening deactivation."""
    return 5 if params.shortening_deactivation else 4


def _walls(params: Params) -> list:
    """Terminal events at the model's edges (`states.within_run`), none for the paper's.

    Where force-length is on, the CE's length lambda0 L_opt + l_ce reaching its minimum,
    MIN_LENGTH_RATIO L_opt (the sarcomere gives no active force there); where the crank is,
    its angle phi0 - x/R reaching dead centre. Each event's name is the run's `end_reason`.
    """
    events = []
    if params.force_length:

        def min_length(t, y, params, u):
            return (params.start_length_ratio - MIN_LENGTH_RATIO) * params.optimal_length_m + y[1]

        events.append(min_length)
    if params.dynamic_ema:

        def dead_centre(t, y, params, u):
            return params.insertion_angle_rad - y[2] / params.out_lever_m

        events.append(dead_centre)
    for event in events:
        event.terminal = True
        event.direction = -1.0
    return events


#: How long after the onset the implicit solve starts (s); see `_leave_rest`.
ONSET_STEP_S = 1e-9


def _leave_rest(params, t0: float, y: np.ndarray, u: float):
    """Step the resting state across the singular point at the excitation onset.

    At rest act = 0 and F = 0, where the CE velocity is 0/0: the law gives 0
    at act = 0 and V_max for any act > 0. An implicit solver's Newton
    iteration cannot start on that jump, so the activation is advanced
    analytically (Eq. 7 under constant u) by ONSET_STEP_S, over which the
    other states move at most V_max * ONSET_STEP_S (< 1 nm).
    """
    rate = params.act_b / params.act_a_s
    act = (u / params.act_b) * -np.expm1(-rate * ONSET_STEP_S)
    return t0 + ONSET_STEP_S, np.array([act, *y[1:]])


def simulate(
    params: Params,
    *,
    sample_dt_s: float = DEFAULT_SAMPLE_DT_S,
    method: str = DEFAULT_METHOD,
    rtol: float = DEFAULT_RTOL,
    atol=DEFAULT_ATOL,
) -> States:
    """Solve one condition and sample it on the common time base.

    Args:
        params: the condition.
        sample_dt_s: sample interval (s); onset, duration and end time must be
            whole numbers of it.
        method: a stiff-capable `solve_ivp` method ("LSODA", "Radau", "BDF").
        rtol, atol: solver tolerances; atol per state (see DEFAULT_ATOL).

    Raises:
        ReferenceError: the solver failed on a segment.
    """
    # Imported here, not at the top: scipy.integrate costs about 0.25 s to
    # import, which the engine's sweeps (that import this module for its
    # constants and timestep check) need not pay (docs/performance.md).
    from scipy.integrate import solve_ivp

    time_s = sample_times(params, sample_dt_s)
    steps_in(params.onset_s, sample_dt_s, "onset_s")
    steps_in(params.duration_s, sample_dt_s, "duration_s")
    edges = [0.0, params.onset_s, params.offset_s, params.t_end_s]
    n = n_states(params)
    if np.ndim(atol) == 1 and len(atol) < n:
        atol = (*atol, WORK_ATOL_J)
    walls = _walls(params)
    fun = compiled_rhs(params)
    end_reason = "t_end"
    y = np.zeros(n)
    out = np.empty((n, time_s.size))
    out[:, 0] = y
    tol = 1e-9 * sample_dt_s
    for t0, t1, u in zip(edges[:-1], edges[1:], (0.0, 1.0, 0.0), strict=True):
        if t1 <= t0:
            continue
        mask = (time_s > t0 + tol) & (time_s <= t1 + tol)
        t_eval = np.clip(time_s[mask], t0, t1)
        if u > 0.0 and y[0] == 0.0 and params.law == "paper":  # De Groote's floor has no 0/0
            t0, y = _leave_rest(params, t0, y, u)
        sol = solve_ivp(
            fun,
            (t0, t1),
            y,
            method=method,
            t_eval=t_eval,
            args=(params, u),
            rtol=rtol,
            atol=atol,
            events=walls or None,
        )
        if sol.status == 1:
            # An edge of the model: the run ends at the last sample before it (`states.within_run`).
            hit = next(k for k, times in enumerate(sol.t_events) if len(times))
            end_reason = walls[hit].__name__
            kept = int(np.flatnonzero(mask)[0]) + sol.y.shape[1]
            out[:, int(np.flatnonzero(mask)[0]) : kept] = sol.y
            time_s, out = time_s[:kept], out[:, :kept]
            break
        if sol.status != 0:
            raise ReferenceError(f"{method} failed on [{t0}, {t1}] s: {sol.message}")
        out[:, mask] = sol.y
        y = sol.y[:, -1]  # t1 is a sample time, so the last one
    return States(
        params=params,
        time_s=time_s,
        excitation=excitation(params, time_s),
        activation=out[0],
        ce_length_m=out[1],
        mt_length_m=load.mt_length_change(out[2], params),
        mt_velocity_m_per_s=-load.ema_at(out[2], params) * out[3],
        load_position_m=out[2],
        load_velocity_m_per_s=out[3],
        engine="reference",
        timestep_s=float("nan"),
        ce_work_J=out[4] if n == 5 else np.zeros(time_s.size),
        end_reason=end_reason,
    )


def unit_rhs(t: float, y: np.ndarray, unit, mt_length, u: float) -> np.ndarray:
    """dy/dt of one unit (any law) on a prescribed MT length: y = [act, Delta L_CE (m)], and w (J).

    Args:
        t: time (s).
        y: activation, the CE (fibre) state, and with shortening deactivation
            on, the CE work (J).
        unit: the `readback.Unit` (its muscle, rest lengths).
        mt_length: L_MT(t) (m), a callable.
        u: the excitation over this segment, within its ctrlrange.
    """
    m = unit.muscle
    act, change = y[0], y[1]
    length = float(mt_length(t))
    if m.law == "degroote2016":
        rate, fiber_rate, _ = unit_law.rates_kernel(
            length, act, change, u, *unit_law.parameters(m, unit.fiber_length0_m, unit.mt_offset_m)
        )
        return np.array([rate, fiber_rate])
    work = y[2] if m.shortening_deactivation else 0.0
    force = muscle.see_force(length - unit.mt_rest_length_m - change, stiffness_N_per_m=m.stiffness_N_per_m)
    scale = muscle.capacity_scale(change, work, **muscle.extension_arguments(m))
    shortening = muscle.ce_shortening_velocity(
        force, act, f_max_N=m.f_max_N, v_max_m_per_s=m.v_max_m_per_s, capacity_scale=scale
    )
    rates = [muscle.activation_rate(u, act, a=m.act_a_s, b=m.act_b), -shortening]
    if m.shortening_deactivation:
        rates.append(muscle.shortening_work_rate(force, shortening))
    return np.array(rates)


def simulate_unit(
    unit,
    *,
    time_s: np.ndarray,
    mt_length_m: np.ndarray,
    excitation: np.ndarray,
    start: np.ndarray | None = None,
    method: str = DEFAULT_METHOD,
    rtol: float = DEFAULT_RTOL,
    atol=DEFAULT_ATOL[:2],
) -> np.ndarray:
    """Integrate one unit's ODE on a prescribed MT length L_MT(t), recorded from a MuJoCo run.

    L_MT(t) is the cubic spline through the samples; the excitation is held
    over each sample interval, as ctrl over a step, and the solve restarts at
    each change of it. Any law, any host: the load is wherever L_MT came from.

    Args:
        unit: the unit (`readback.Unit`).
        time_s: the sample times (s), increasing, shape (n,).
        mt_length_m: L_MT at each sample (m), shape (n,).
        excitation: the excitation over [t_k, t_k+1) (1), within its ctrlrange, shape (n,).
        start: the states at time_s[0]; default: at rest (zeros).
        method, rtol, atol: the solver's; atol per state (act, the CE state).

    Returns:
        The states at each sample, shape (n_states, n): activation, CE state (m), and
        with shortening deactivation, work (J).

    Raises:
        ReferenceError: the solver failed on a segment.
    """
    from scipy.integrate import solve_ivp
    from scipy.interpolate import CubicSpline

    time_s = np.asarray(time_s, dtype=float)
    n = 3 if unit.muscle.law == "paper" and unit.muscle.shortening_deactivation else 2
    if np.ndim(atol) == 1 and len(atol) < n:
        atol = (*atol, WORK_ATOL_J)
    spline = CubicSpline(time_s, np.asarray(mt_length_m, dtype=float))
    u = np.asarray(excitation, dtype=float)
    edges = [0, *(np.flatnonzero(np.diff(u)) + 1), time_s.size - 1]
    out = np.empty((n, time_s.size))
    y = np.zeros(n) if start is None else np.asarray(start, dtype=float)
    out[:, 0] = y
    for k0, k1 in zip(edges[:-1], edges[1:], strict=True):
        if k1 <= k0:
            continue
        t0, t1, level = time_s[k0], time_s[k1], float(u[k0])
        if unit.muscle.law == "paper" and level > 0.0 and y[0] == 0.0:
            t0, y = _leave_rest(unit.muscle, t0, y, level)
        sol = solve_ivp(
            unit_rhs,
            (t0, t1),
            y,
            method=method,
            t_eval=np.clip(time_s[k0 + 1 : k1 + 1], t0, t1),
            args=(unit, spline, level),
            rtol=rtol,
            atol=atol,
        )
        if sol.status != 0:
            raise ReferenceError(f"{method} failed on [{t0}, {t1}] s: {sol.message}")
        out[:, k0 + 1 : k1 + 1] = sol.y
        y = sol.y[:, -1]
    return out
