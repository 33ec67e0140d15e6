"""Time traces of a run: every force, length, velocity and power, from its states.

Sign conventions (paper, Fig. 2): length changes and velocities are negative
when shortening; powers are positive when the element delivers work (MT and
CE when shortening under load, SEE during recoil) and drag power is the power
the fluid absorbs.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd

from hillmt_mj.params import Params
from hillmt_mj.physics import laws, load, muscle
from hillmt_mj.sim.states import States


@dataclasses.dataclass(frozen=True)
class Trace:
    """Derived time traces of one run. Every array has shape (n_samples,).

    Attributes:
        params: the condition.
        engine: "mujoco" or "reference".
        timestep_s: the engine's step (s); NaN for the reference.
        time_s: sample times (s).
        excitation, activation: u and act (dimensionless).
        mt_force_N: MT force = SEE force = CE force (N).
        load_force_N: force the transmission puts on the plate, EMA F (N);
            EMA(x) F on the crank of the dynamic-EMA extension.
        inertial_force_N: m a at the plate, m the virtual mass (N).
        drag_force_N: drag magnitude beta v^2, opposing motion (N).
        ce_length_m, see_length_m, mt_length_m: length changes (m).
        load_position_m: plate displacement (m).
        ce_velocity_m_per_s, see_velocity_m_per_s, mt_velocity_m_per_s: rates
            of the length changes (m/s).
        load_velocity_m_per_s: plate velocity (m/s).
        mt_power_W, ce_power_W, see_power_W: power delivered (W).
        drag_power_W: power absorbed by drag (W).
        elastic_energy_J: energy stored in the SEE, F^2 / 2k (J).
        end_reason: why the run ended (`states.END_REASONS`), its States'.
    """

    params: Params
    engine: str
    timestep_s: float
    time_s: np.ndarray
    excitation: np.ndarray
    activation: np.ndarray
    mt_force_N: np.ndarray
    load_force_N: np.ndarray
    inertial_force_N: np.ndarray
    drag_force_N: np.ndarray
    ce_length_m: np.ndarray
    see_length_m: np.ndarray
    mt_length_m: np.ndarray
    load_position_m: np.ndarray
    ce_velocity_m_per_s: np.ndarray
    see_velocity_m_per_s: np.ndarray
    mt_velocity_m_per_s: np.ndarray
    load_velocity_m_per_s: np.ndarray
    mt_power_W: np.ndarray
    ce_power_W: np.ndarray
    see_power_W: np.ndarray
    drag_power_W: np.ndarray
    elastic_energy_J: np.ndarray
    end_reason: str = "t_end"

    @property
    def ended_at_s(self) -> float:
        """The time of the run's last sample (s), which the metrics cover up to."""
        return float(self.time_s[-1])

    def to_frame(self) -> pd.DataFrame:
        """The traces as a table, one row per sample, one column per trace."""
        skip = {"params", "engine", "timestep_s", "end_reason"}
        return pd.DataFrame(
            {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name not in skip}
        )


def derive(states: States) -> Trace:
    """Compute every trace of a run from its sampled states."""
    p = states.params
    unit = laws.law_of(p).unit_traces(
        p,
        mt_length_m=states.mt_length_m,
        ce_length_m=states.ce_length_m,
        activation=states.activation,
        excitation=states.excitation,
        ce_work_J=_ce_work(states),
    )
    force, ce_velocity, stretch = unit.force_N, unit.ce_velocity_m_per_s, unit.see_stretch_m
    v = states.load_velocity_m_per_s
    drag = muscle.drag_force(v, beta_kg_per_m=p.beta_kg_per_m)
    load_force = load.ema_at(states.load_position_m, p) * force
    mt_velocity = states.mt_velocity_m_per_s
    mt_power = -force * mt_velocity
    ce_power = -force * ce_velocity
    return Trace(
        params=p,
        engine=states.engine,
        timestep_s=states.timestep_s,
        time_s=states.time_s,
        excitation=states.excitation,
        activation=states.activation,
        mt_force_N=force,
        load_force_N=load_force,
        inertial_force_N=load_force + drag,
        drag_force_N=np.abs(drag),
        ce_length_m=states.ce_length_m,
        see_length_m=stretch,
        mt_length_m=states.mt_length_m,
        load_position_m=states.load_position_m,
        ce_velocity_m_per_s=ce_velocity,
        see_velocity_m_per_s=mt_velocity - ce_velocity,
        mt_velocity_m_per_s=mt_velocity,
        load_velocity_m_per_s=v,
        mt_power_W=mt_power,
        ce_power_W=ce_power,
        see_power_W=mt_power - ce_power,
        drag_power_W=-drag * v,
        elastic_energy_J=unit.elastic_energy_J,
        end_reason=states.end_reason,
    )


def _ce_work(states: States) -> np.ndarray | float:
    """The CE work state (J) the deactivation factor reads; 0 where deactivation is off."""
    if not states.params.shortening_deactivation:
        return 0.0
    if states.ce_work_J is None:
        raise ValueError("these States carry no ce_work_J, which shortening deactivation needs")
    return states.ce_work_J


def sampled(trace: Trace, interval_s: float, *, offset_s: float = 0.0) -> Trace:
    """The trace at the times offset_s, offset_s + interval_s, ... only: a log of the run.

    Each kept sample's values are the run's own at that time (velocities and
    powers from the states there, not differenced between samples), so the
    metrics of the result are those a recorder sampling every interval_s
    would give. A trace ended early keeps its samples up to its end.

    Args:
        trace: the run's full-resolution trace.
        interval_s: the sample interval (s), > 0, a whole number of the
            trace's steps.
        offset_s: the first sample's time (s), >= 0, on the trace's steps.

    Raises:
        ValueError: a sample time that is not one of the trace's times.
    """
    if not interval_s > 0.0 or not offset_s >= 0.0:
        raise ValueError(f"sampling needs interval_s > 0 and offset_s >= 0, got {interval_s!r}, {offset_s!r}")
    t = trace.time_s
    n = int(np.floor((t[-1] - offset_s) / interval_s * (1.0 + 1e-12))) + 1
    wanted = offset_s + np.arange(max(n, 0)) * interval_s
    at = np.clip(np.searchsorted(t, wanted - 1e-9 * interval_s), 0, len(t) - 1)
    # A tolerance of a billionth of the interval: the times are sums of float steps.
    off = np.flatnonzero(np.abs(t[at] - wanted) > 1e-9 * max(interval_s, 1.0))
    if off.size:
        raise ValueError(
            f"a sample interval of {interval_s!r} s (offset {offset_s!r} s) is not on this run's time base:"
            f" t = {wanted[off[0]]:.6g} s is not a sample; use an interval that is a whole number of steps"
        )
    kept = {
        f.name: getattr(trace, f.name)[at]
        for f in dataclasses.fields(trace)
        if isinstance(getattr(trace, f.name), np.ndarray)
    }
    return dataclasses.replace(trace, **kept)
