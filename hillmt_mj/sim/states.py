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
        end_reason: why the run ended, one of END_REASONS: at t_end, or
            earlier at one of the model's edges (`within_run`).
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
    end_reason: str = "t_end"

    @property
    def ended_at_s(self) -> float:
        """The time of the run's last sample (s): t_end, or the last sample before its edge."""
        return float(self.time_s[-1])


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


#: Why a run ended: at t_end, at the crank's dead centre (`stroke_samples`), or at the CE's
#: minimum length (`length_samples`).
END_REASONS = ("t_end", "dead_centre", "min_length")

#: Sarcomere lengths (m) of Gordon, Huxley & Julian (1966, J Physiol 184:170), frog
#: semitendinosus fibres: active force is on its plateau from 2.0 to 2.25 um; below about
#: 1.65 um, where the thick filaments (1.6 um) meet the Z-discs, it falls steeply and
#: extrapolates to zero at 1.27 um. L_opt is taken at the plateau's middle, 2.125 um (an assumption:
#: Thelen's curve has one optimum where the sarcomere has a plateau).
SARCOMERE_ZERO_FORCE_LENGTH_M = 1.27e-6
SARCOMERE_OPTIMAL_LENGTH_M = 2.125e-6
#: The CE's minimum length over L_opt, 1.27 / 2.125 = 0.598: with force-length on, a
#: contraction ends where the sarcomere can give no active force, so the muscle can shorten
#: no further (`length_samples`). Thelen's f_L never reaches zero (0.70 there at gamma 0.45).
MIN_LENGTH_RATIO = SARCOMERE_ZERO_FORCE_LENGTH_M / SARCOMERE_OPTIMAL_LENGTH_M


class DomainError(RuntimeError):
    """A run that left the model's domain: its numbers would mean nothing."""


def domain_error(run) -> str | None:
    """Why a run left the model's domain, or None.

    With force-length on, the CE has a length, L_CE = lambda0 L_opt + dL_CE, and Thelen's law
    means nothing at zero. Both integrators end a run at the CE's minimum length before that
    (`within_run`), so this is a guard: it refuses only States that were not cut there.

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
    """The states cut at the crank's dead centre only (`stroke_samples`); unchanged without the crank."""
    return _cut(states, stroke_samples(states.params, states.load_position_m), "dead_centre")


def length_ratio(params: Params, ce_length_m) -> np.ndarray:
    """L_CE / L_opt = lambda0 + dL_CE / L_opt (1), from the CE length change dL_CE (m)."""
    return params.start_length_ratio + np.asarray(ce_length_m) / params.optimal_length_m


def length_samples(params: Params, ce_length_m: np.ndarray) -> int:
    """How many samples lie before the CE's minimum length (all where force-length is off).

    With force-length on, a contraction ends where the CE reaches MIN_LENGTH_RATIO L_opt:
    there the sarcomere gives no active force (Gordon et al. 1966), so the muscle can shorten
    no further. (The paper's massless CE, unloaded behind a coasting plate, would shorten on
    at V_max whatever its activation.) The samples kept are those with L_CE / L_opt above it.
    """
    if not params.force_length:
        return len(ce_length_m)
    below = np.flatnonzero(length_ratio(params, ce_length_m) <= MIN_LENGTH_RATIO)
    return int(below[0]) if below.size else len(ce_length_m)


def within_run(states: States) -> States:
    """The states cut at the first of the model's edges: the crank's dead centre, the CE's minimum length.

    Both integrators end a run this way (`reference` at its terminal events), and `end_reason`
    says which edge ended it; a run that meets neither is unchanged and ends at t_end.
    """
    p = states.params
    stroke = stroke_samples(p, states.load_position_m)
    length = length_samples(p, states.ce_length_m)
    if length < stroke:
        return _cut(states, length, "min_length")
    return _cut(states, stroke, "dead_centre")


def _cut(states: States, n: int, reason: str) -> States:
    """The states' first n samples, ended for `reason`; unchanged where n keeps them all."""
    if n == len(states.time_s):
        return states
    cut = {
        f.name: getattr(states, f.name)[:n]
        for f in dataclasses.fields(states)
        if isinstance(getattr(states, f.name), np.ndarray)
    }
    return dataclasses.replace(states, **cut, end_reason=reason)
