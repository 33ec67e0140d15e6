"""Each unit law behind one interface: what the traces, the metrics and the energy balance ask of it.

A law here is the metric side of a unit's law (the rates themselves are
`muscle`'s kernels and `unit_law.rates_kernel`, which the integrators call):

- `ce_power_limit`: the CE's power limit at full activation (W), which the
  amplification and the class of a run divide by;
- `unit_traces`: the unit's force, CE velocity, SEE stretch and elastic
  energy from its states on the paper's load;
- `active_ce_power_W` and `passive_work_J`: the terms of a run's energy
  balance (`hillmt_mj.sim.energy`) that belong to the law.

`law_of(params)` picks a `Params`' or `Muscle`'s law by its name; a third law
is one class here and one name in `hillmt_mj.parameter.LAWS`.

Signs, SI units: CE and fibre velocities are length-change rates (m/s,
negative when shortening), powers positive when the element delivers work.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from hillmt_mj.physics import degroote, muscle, passive, unit_law


@dataclasses.dataclass(frozen=True, kw_only=True)
class UnitTraces:
    """A unit's traces on the paper's load; every array has the states' shape (n_samples,).

    Attributes:
        force_N: MT force = SEE (tendon) force (N).
        ce_velocity_m_per_s: the CE's length-change rate along the MT (m/s,
            negative when shortening): for a pennate fibre, its projection's.
        see_stretch_m: SEE stretch (m): beyond the slack length for De Groote.
        elastic_energy_J: energy stored in the SEE (J).
    """

    force_N: np.ndarray
    ce_velocity_m_per_s: np.ndarray
    see_stretch_m: np.ndarray
    elastic_energy_J: np.ndarray


class PaperLaw:
    """Richards & Sawicki (2012)'s law (Eqs. 6-10), with the muscle extensions: no passive element."""

    name = "paper"

    def ce_power_limit(self, *, f_max_N: float, v_max_m_per_s: float) -> tuple[float, float]:
        """(W, v / V_max): F_max V_max max_x x f(x) of Eq. 8a, at x = (sqrt 5 - 1) / 4 = 0.309."""
        return muscle.ce_power_limit(f_max_N=f_max_N, v_max_m_per_s=v_max_m_per_s)

    def unit_traces(self, p, *, mt_length_m, ce_length_m, activation, excitation, ce_work_J) -> UnitTraces:
        """The traces from the states: the SEE force k (L_MT - L_CE), the CE's velocity from Eq. 8.

        ce_work_J: the shortening-deactivation work state (J), or 0.0 where that is off.
        """
        stretch = mt_length_m - ce_length_m
        force = muscle.see_force(stretch, stiffness_N_per_m=p.stiffness_N_per_m)
        # The CE force law with the extensions' factor (exactly 1 while they are off).
        scale = muscle.capacity_scale(ce_length_m, ce_work_J, **muscle.extension_arguments(p))
        ce_velocity = -muscle.ce_shortening_velocity(
            force, activation, f_max_N=p.f_max_N, v_max_m_per_s=p.v_max_m_per_s, capacity_scale=scale
        )
        return UnitTraces(
            force_N=force,
            ce_velocity_m_per_s=ce_velocity,
            see_stretch_m=stretch,
            elastic_energy_J=force**2 / (2.0 * p.stiffness_N_per_m),
        )

    def active_ce_power_W(self, p, *, force_N, ce_length_m, ce_velocity_m_per_s, activation) -> np.ndarray:
        """The CE's power (W): the SEE force times the CE shortening velocity (the CE carries F)."""
        return -np.asarray(force_N) * np.asarray(ce_velocity_m_per_s)

    def passive_work_J(self, p, *, time_s, ce_length_m, ce_velocity_m_per_s) -> np.ndarray:
        """Zeros (J): the paper's CE has no parallel element."""
        return np.zeros(np.shape(time_s))


class DeGrooteLaw:
    """De Groote et al. (2016)'s unit (`unit_law`): an active fibre, a passive one and damping, pennate."""

    name = "degroote2016"

    def ce_power_limit(self, *, f_max_N: float, v_max_m_per_s: float) -> tuple[float, float]:
        """(W, v / v_max): F_max v_max max_x x f_V(-x), at the optimal length (f_L = 1), at x = 0.364.

        v_max is the fibre's maximum shortening speed (m/s), OpenSim's
        max_contraction_velocity times L_opt, as `unit_law.rates_kernel` takes it.
        """
        x = _degroote_power_speed_ratio()
        return float(f_max_N * v_max_m_per_s * x * degroote.force_velocity_kernel(-x)), x

    def unit_traces(self, p, *, mt_length_m, ce_length_m, activation, excitation, ce_work_J) -> UnitTraces:
        """The traces from `unit_law.rates` on the paper's load (the states' CE length: the fibre's change).

        The CE velocity is the fibre's rate projected on the tendon, v_f / cos(alpha); the excitation is
        the one held over each step.
        """
        args = unit_law.on_paper_load(p)
        _, fiber_rate, force = unit_law.rates(mt_length_m, activation, ce_length_m, excitation, args)
        fiber = args[unit_law.FIBER_LENGTH0] + ce_length_m
        cos_alpha = self._cos(p, fiber)
        tendon = mt_length_m + args[unit_law.MT_OFFSET] - fiber * cos_alpha
        return UnitTraces(
            force_N=force,
            ce_velocity_m_per_s=fiber_rate / cos_alpha,
            see_stretch_m=tendon - p.tendon_slack_length_m,
            elastic_energy_J=unit_law.tendon_energy(p, tendon),
        )

    def active_ce_power_W(self, p, *, force_N, ce_length_m, ce_velocity_m_per_s, activation) -> np.ndarray:
        """The active element's power (W): F_max max(a, a_min) f_L f_V(v) times the fibre's shortening.

        From the curves at the traced fibre length and velocity, not from the
        tendon force: it equals the tendon's share only where the fibre's
        force balance was solved (`unit_law.fiber_velocity_norm_kernel`).
        """
        fiber, fiber_rate = self._fiber(p, ce_length_m, ce_velocity_m_per_s)
        level = np.maximum(np.asarray(activation, dtype=float), p.min_activation)
        active = (
            p.f_max_N
            * level
            * degroote.active_force_length(fiber, optimal_fiber_length_m=p.optimal_fiber_length_m)
            * degroote.force_velocity(
                fiber_rate,
                optimal_fiber_length_m=p.optimal_fiber_length_m,
                max_contraction_velocity_L_opt_per_s=p.v_max_m_per_s / p.optimal_fiber_length_m,
            )
        )
        return -active * fiber_rate

    def passive_work_J(self, p, *, time_s, ce_length_m, ce_velocity_m_per_s) -> np.ndarray:
        """Work done on the fibre's passive element and damping since the first sample (J), shape (n,).

        E_PE(l(t)) - E_PE(l(t_0)), E_PE(l) = F_max L_opt int^(l / L_opt) f_PE of the
        unit's passive curve in closed form (`passive.energy_J`), plus what the damping
        F_max d v / v_max has dissipated, F_max d v^2 / v_max integrated by the trapezoid rule.
        """
        fiber, fiber_rate = self._fiber(p, ce_length_m, ce_velocity_m_per_s)
        stored = passive.energy_J(p, fiber) - passive.energy_J(p, fiber[0])
        damping = p.f_max_N * p.fiber_damping * fiber_rate**2 / p.v_max_m_per_s
        return stored + cumulative(damping, time_s)

    @staticmethod
    def _cos(p, fiber_m):
        return degroote.cos_pennation(
            fiber_m,
            optimal_fiber_length_m=p.optimal_fiber_length_m,
            pennation_at_optimal_rad=p.pennation_at_optimal_rad,
        )

    def _fiber(self, p, ce_length_m, ce_velocity_m_per_s):
        """The fibre's length (m) and lengthening rate (m/s) from the traced CE length change and velocity."""
        fiber = unit_law.on_paper_load(p)[unit_law.FIBER_LENGTH0] + np.asarray(ce_length_m, dtype=float)
        return fiber, np.asarray(ce_velocity_m_per_s, dtype=float) * self._cos(p, fiber)


def cumulative(rate, time_s) -> np.ndarray:
    """int_t0^t rate dt at each sample (the trapezoid rule), 0 at the first; shape (n,)."""
    rate, t = np.asarray(rate, dtype=float), np.asarray(time_s, dtype=float)
    steps = 0.5 * (rate[1:] + rate[:-1]) * np.diff(t)
    return np.concatenate(([0.0], np.cumsum(steps)))


@functools.cache
def _degroote_power_speed_ratio() -> float:
    """The shortening speed over v_max at which x f_V(-x) is largest (1): 0.364."""
    from scipy import optimize

    res = optimize.minimize_scalar(
        lambda x: -x * degroote.force_velocity_kernel(-x),
        bounds=(0.0, 1.0),
        method="bounded",
        options={"xatol": 1e-12},
    )
    return float(res.x)


#: Every law by its name (`hillmt_mj.parameter.LAWS`).
BY_NAME = {law.name: law for law in (PaperLaw(), DeGrooteLaw())}


def law_of(m) -> PaperLaw | DeGrooteLaw:
    """The law of a `Params` or a `Muscle` (its `law` field)."""
    return BY_NAME[m.law]
