"""A run's energy balance, from its traces: the check every run makes of itself.

Over a run from t_0 to t_end, the work the contractile element does ends up
in the load's kinetic energy, the SEE's elastic energy, the fluid and, where
the law has one, the CE's parallel (passive) element:

    W_CE = Delta KE + Delta E_SEE + W_drag + W_passive,

from the first sample to each later one, each term in J, from `traces.Trace`
(SI units, the traces' signs):

- W_CE = int P_CE dt, P_CE the law's active CE power (`laws`; W, positive when
  the CE shortens under load): the paper's CE carries the SEE force, De
  Groote's active element F_max a f_L f_V, from its curves;
- Delta KE = m_v (v_end^2 - v_0^2) / 2, m_v the virtual mass (the pulley and
  the plate each carry half: docs/model.md), v the plate's velocity;
- Delta E_SEE = E_SEE(t_end) - E_SEE(t_0), the traced elastic energy;
- W_drag = int beta |v|^3 dt >= 0, the traced drag power: what the fluid takes;
- W_passive = work done on the CE's passive element and damping (0 for the
  paper's law; `laws.DeGrooteLaw.passive_work_J`).

The integrals are the trapezoid rule over the trace's samples (every engine
step); the energies are read from the states at each sample, so the balance
holds only where the integrator kept them consistent. `residual_1` is what is
left where it is largest, over the largest CE work.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hillmt_mj.physics import laws
from hillmt_mj.sim.traces import Trace

#: Beyond this |energy_residual_1| a run fails (its sweep row is failed, `hillmt simulate` exits 1):
#: the books closed to the 0.5% the engine is held to against the reference (metrics.AGREEMENT_RTOL).
#: Measured (docs/reliability.md, "A run checks itself"): on the paper's 45 conditions at the default
#: step (1e-4 s) at most 4.6e-5 on the engine and 4.0e-6 on the reference (paper law), 3.5e-5 and
#: 4.8e-6 with the De Groote law but for two engine runs whose fibre chatters at its speed cap
#: (0.26 and 2.4); at the largest step the automatic choice tries (2.5e-4 s) 2.9e-4 on the engine.
#: The residual falls as dt^2 (the trapezoid rule, RK4's error): the extensions' 0.03 g inertial-only
#: crank reads 1.8e-3 at 1e-4 s, its metrics still within 0.4% of the reference. So 5e-3: 17 times
#: the paper grid's worst at 2.5e-4 s, 2.8 times the worst accurate run measured, and some 50 times
#: below the least of the chattering runs.
ENERGY_RESIDUAL_TOL = 5e-3
#: The column a run's residual goes under in a sweep's table (`hillmt simulate` prints it so too).
ENERGY = "energy_residual_1"


@dataclasses.dataclass(frozen=True, kw_only=True)
class Balance:
    """One run's energy balance: its terms from the first sample to each later one (J), shape (n,).

    Attributes:
        time_s: the samples' times (s).
        ce_work_J: W_CE, the net work the CE has done (J).
        kinetic_energy_change_J: Delta KE of the load (J).
        elastic_energy_change_J: Delta E_SEE (J).
        drag_work_J: W_drag, the work the fluid has absorbed (J, >= 0).
        passive_work_J: W_passive, the work done on the CE's passive element (J).
    """

    time_s: np.ndarray
    ce_work_J: np.ndarray
    kinetic_energy_change_J: np.ndarray
    elastic_energy_change_J: np.ndarray
    drag_work_J: np.ndarray
    passive_work_J: np.ndarray

    @property
    def left_J(self) -> np.ndarray:
        """W_CE - Delta KE - Delta E_SEE - W_drag - W_passive at each sample (J): 0 where the books close."""
        return (
            self.ce_work_J
            - self.kinetic_energy_change_J
            - self.elastic_energy_change_J
            - self.drag_work_J
            - self.passive_work_J
        )

    @property
    def residual_1(self) -> float:
        """The run's energy_residual_1 (1): `left_J` where it is largest in size, over max |W_CE|.

        Signed (positive: the CE's work exceeds what the rest took up). Read at
        every sample, not only at the end: mid-run the SEE holds much of the
        work (up to 86% on the paper's grid, section 3.3), at the end almost none.
        0 for a run at rest; a run whose CE did no work while the rest moved reads inf.
        """
        left = self.left_J
        worst = float(left[int(np.argmax(np.abs(left)))])
        scale = float(np.max(np.abs(self.ce_work_J)))
        if scale == 0.0:
            return 0.0 if worst == 0.0 else math.copysign(math.inf, worst)
        return worst / scale


def balance(trace: Trace) -> Balance:
    """The energy balance of a run on the paper's load (a `traces.derive` trace), at every sample."""
    p, t = trace.params, trace.time_s
    law = laws.law_of(p)
    ce_power = law.active_ce_power_W(
        p,
        force_N=trace.mt_force_N,
        ce_length_m=trace.ce_length_m,
        ce_velocity_m_per_s=trace.ce_velocity_m_per_s,
        activation=trace.activation,
    )
    v = trace.load_velocity_m_per_s
    return Balance(
        time_s=t,
        ce_work_J=laws.cumulative(ce_power, t),
        kinetic_energy_change_J=0.5 * p.virtual_mass_kg * (v**2 - v[0] ** 2),
        elastic_energy_change_J=trace.elastic_energy_J - trace.elastic_energy_J[0],
        drag_work_J=laws.cumulative(trace.drag_power_W, t),
        passive_work_J=law.passive_work_J(
            p, time_s=t, ce_length_m=trace.ce_length_m, ce_velocity_m_per_s=trace.ce_velocity_m_per_s
        ),
    )


def residual_1(trace: Trace) -> float:
    """`balance(trace).residual_1`: the run's energy_residual_1 (1)."""
    return balance(trace).residual_1


def problem(residual: float) -> str | None:
    """Why a run with this energy_residual_1 fails, or None within ENERGY_RESIDUAL_TOL."""
    if abs(residual) <= ENERGY_RESIDUAL_TOL:
        return None
    return (
        f"energy balance off by {residual:.3g} of the CE work"
        f" (|energy_residual_1| > {ENERGY_RESIDUAL_TOL:g}): the CE's work is not the kinetic, elastic,"
        " drag and passive work it went to; try a smaller --dt"
    )
