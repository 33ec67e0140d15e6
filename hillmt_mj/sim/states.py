"""The state history of a run: what the engine or the reference integrates.

Both integrators return `States` on a common time base, and everything else
(forces, velocities, powers, metrics) is derived from them by `traces`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hillmt_mj.params import Params


@dataclasses.dataclass(frozen=True)
class States:
    """Sampled states of one run. Every array has shape (n_samples,).

    Attributes:
        params: the condition.
        time_s: sample times from 0 to t_end (s).
        excitation: neural excitation u over the step that starts at each
            sample (dimensionless).
        activation: CE activation act (dimensionless).
        ce_length_m: CE length change from rest (m); negative when shortened.
        mt_length_m: MT length change from rest (m); negative when shortened.
        mt_velocity_m_per_s: its rate (m/s); negative when shortening.
        load_position_m: plate displacement along its slide (m).
        load_velocity_m_per_s: plate velocity (m/s).
        engine: "mujoco" or "reference".
        timestep_s: the engine's integration step (s); NaN for the adaptive
            reference.
        ce_work_J: CE work done while shortening since rest (J), the state
            of shortening deactivation; zeros while that is off, None where
            the maker of the States did not record it.
    """

    params: Params
    time_s: np.ndarray
    excitation: np.ndarray
    activation: np.ndarray
    ce_length_m: np.ndarray
    mt_length_m: np.ndarray
    mt_velocity_m_per_s: np.ndarray
    load_position_m: np.ndarray
    load_velocity_m_per_s: np.ndarray
    engine: str
    timestep_s: float
    ce_work_J: np.ndarray | None = None


def sample_times(params: Params, sample_dt_s: float) -> np.ndarray:
    """The common time base: 0, dt, ..., t_end (s), shape (n_samples,)."""
    n = steps_in(params.t_end_s, sample_dt_s, "t_end_s")
    return np.arange(n + 1) * sample_dt_s


def steps_in(duration_s: float, dt_s: float, what: str) -> int:
    """How many steps of dt_s fill duration_s exactly.

    Raises:
        ValueError: duration_s is not a whole number of steps.
    """
    n = round(duration_s / dt_s)
    if not np.isclose(n * dt_s, duration_s, rtol=1e-9, atol=1e-12):
        raise ValueError(f"{what}={duration_s!r} s is not a whole number of {dt_s!r} s steps")
    return int(n)


def excitation(params: Params, time_s: np.ndarray) -> np.ndarray:
    """The square-wave excitation u(t): 1 on [onset, onset + duration), else 0."""
    t = np.asarray(time_s)
    tol = 1e-9 * max(params.t_end_s, 1.0)
    return ((t >= params.onset_s - tol) & (t < params.offset_s - tol)).astype(float)


class DomainError(RuntimeError):
    """A run that left the model's domain: its numbers would mean nothing."""


def domain_error(run) -> str | None:
    """Why a run left the model's domain, or None.

    With force-length on, the CE has a length, L_CE = lambda0 L_opt + dL_CE: a
    run whose CE length reaches zero (the paper's model, with its infinite
    sarcomeres, shortens the CE by up to ~85 mm against the PL's 20 mm) has left
    the domain of Thelen's law. Both integrators report it the same way
    (`reference` stops there).

    Args:
        run: `States` or `traces.Trace`: its params, time_s (s), ce_length_m
            (dL_CE, m) and load_position_m (m).
    """
    params = run.params
    if params.force_length:
        ratio = params.start_length_ratio + np.asarray(run.ce_length_m) / params.optimal_length_m
        below = np.flatnonzero(ratio <= 0.0)
        if below.size:
            return zero_length_message(float(run.time_s[below[0]]))
    return None


def zero_length_message(time_s: float) -> str:
    """The one-line reason of a run whose CE length reached zero at time_s (s)."""
    return (
        f"force-length: the CE's length reached zero (L_CE / L_opt = 0) at t = {time_s:.4g} s, where"
        " Thelen's law and the CE have no meaning; the run is not counted"
    )


def stroke_samples(params: Params, load_position_m: np.ndarray) -> int:
    """How many samples lie within the crank's stroke: before its dead centre (all without the crank).

    With the dynamic-EMA crank, a run ends where the crank reaches dead centre
    (phi = phi0 - x/R = 0, EMA 0): past it the gearing reverses, which a
    joint's range excludes, and a coasting plate would turn the crank on and
    re-stretch the SEE with its own kinetic energy. The samples kept are those
    with phi > 0.
    """
    if not params.dynamic_ema:
        return len(load_position_m)
    phi = params.insertion_angle_rad - np.asarray(load_position_m) / params.out_lever_m
    past = np.flatnonzero(phi <= 0.0)
    return int(past[0]) if past.size else len(load_position_m)


def within_stroke(states: States) -> States:
    """The states cut at the crank's dead centre (`stroke_samples`); unchanged without the crank."""
    if not states.params.dynamic_ema:
        return states
    n = stroke_samples(states.params, states.load_position_m)
    if n == len(states.time_s):
        return states
    cut = {
        f.name: getattr(states, f.name)[:n]
        for f in dataclasses.fields(states)
        if isinstance(getattr(states, f.name), np.ndarray)
    }
    return dataclasses.replace(states, **cut)
