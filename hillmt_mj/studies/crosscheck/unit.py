"""The crosscheck's unit, trajectories and loads: one definition that both sides read.

The unit is a De Groote (2016) muscle (`hillmt_mj.physics.degroote`) with the
paper's F_max and V_max (Richards & Sawicki 2012, section 2.1) and a tendon as
stiff at F_max as the paper's linear SEE is: a stretch of F_max / k = 8 mm at
OpenSim's 4.9% strain gives the slack length. Pennation, fibre damping and the
activation constants are OpenSim's defaults, so that OpenSim's function-local
statics for the activation constants (DeGrooteFregly2016Muscle.cpp,
computeStateVariableDerivatives) can never hold another muscle's values.

Neither OpenSim's explicit DeGroote mode nor its `equilibrateMuscles` runs at
activation 0 (the fibre velocity is the inverse force-velocity curve of
F / (a f_L)): both sides hold the excitation at ACTIVATION_FLOOR outside the
bursts, and start at that activation, in force equilibrium.
"""

from __future__ import annotations

import dataclasses
import math

from hillmt_mj.params import PAPER_BETAS_KG_PER_M, PAPER_EMAS, PAPER_MASSES_KG, Muscle

#: The excitation outside the bursts and the starting activation (1), on both sides.
ACTIVATION_FLOOR = 0.01
#: Every output sample, on both sides (s): OpenSim's cost is in its reporting (docs/crosscheck).
SAMPLE_INTERVAL_S = 1e-3


@dataclasses.dataclass(frozen=True, kw_only=True)
class Unit:
    """The unit's parameters, in SI units, as both sides take them.

    Attributes:
        f_max_N: maximum isometric force (N): the paper's.
        optimal_fiber_length_m: L_opt (m): the project's default L_opt.
        max_contraction_velocity_L_opt_per_s: v_max (L_opt/s): the paper's
            V_max = 0.18 m/s over L_opt.
        tendon_slack_length_m: (m): stretched by F_max / k = 8 mm at F_max.
        tendon_strain_at_f_max: (1): OpenSim's default.
        passive_strain_at_f_max: (1): OpenSim's default.
        pennation_at_optimal_rad, fiber_damping: OpenSim's defaults (0).
    """

    f_max_N: float = Muscle.f_max_N
    optimal_fiber_length_m: float = Muscle.optimal_length_m
    max_contraction_velocity_L_opt_per_s: float = Muscle.v_max_m_per_s / Muscle.optimal_length_m
    tendon_slack_length_m: float = (Muscle.f_max_N / Muscle.stiffness_N_per_m) / 0.049
    tendon_strain_at_f_max: float = 0.049
    passive_strain_at_f_max: float = 0.6
    pennation_at_optimal_rad: float = 0.0
    fiber_damping: float = 0.0

    @property
    def rest_mt_length_m(self) -> float:
        """The MT length with the fibre at L_opt and the tendon at its slack length (m)."""
        return (
            self.optimal_fiber_length_m * math.cos(self.pennation_at_optimal_rad) + self.tendon_slack_length_m
        )


@dataclasses.dataclass(frozen=True, kw_only=True)
class Trajectory:
    """A prescribed MT length L(t) with its excitation bursts.

    L(t) = rest + step_m S((t - step_start) / (step_end - step_start))
    + amplitude (1 - cos(2 pi f t)), S the quintic smooth step 10x^3 - 15x^4 + 6x^5
    clamped to [0, 1] (OpenSim's StepFunction, SimTK::Function::Step). Each
    starts at rest with no speed, where both sides start in equilibrium (OpenSim's
    equilibrateMuscles would otherwise split an initial speed between fibre and tendon).

    Attributes:
        name: its label in the tables.
        bursts: (onset_s, duration_s) pairs of excitation 1.
        t_end_s: simulated time (s).
        step_m, step_start_s, step_end_s: the ramp (m, s); 0: none.
        amplitude_m, frequency_Hz: the sinusoid (m, Hz); 0: none.
    """

    name: str
    bursts: tuple[tuple[float, float], ...]
    t_end_s: float
    step_m: float = 0.0
    step_start_s: float = 0.0
    step_end_s: float = 1.0
    amplitude_m: float = 0.0
    frequency_Hz: float = 0.0

    def length_m(self, t_s, rest_m: float):
        """L(t) (m) at times t (s): floats or numpy arrays."""
        import numpy as np

        x = np.clip(
            (np.asarray(t_s, dtype=float) - self.step_start_s) / (self.step_end_s - self.step_start_s), 0, 1
        )
        smooth = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
        wave = self.amplitude_m * (
            1.0 - np.cos(2.0 * math.pi * self.frequency_Hz * np.asarray(t_s, dtype=float))
        )
        return rest_m + self.step_m * smooth + wave


#: The prescribed-length settings: an isometric twitch, a lengthening ramp under a
#: tetanus (20% of L_opt over 100 ms), and a 2 Hz sinusoid of 20% L_opt peak to peak under bursts.
TRAJECTORIES = (
    Trajectory(name="twitch", bursts=((0.05, 0.02),), t_end_s=0.4),
    Trajectory(
        name="ramp", bursts=((0.05, 0.45),), t_end_s=0.6, step_m=0.004, step_start_s=0.25, step_end_s=0.35
    ),
    Trajectory(
        name="sine",
        bursts=((0.1, 0.1), (0.35, 0.1), (0.6, 0.1)),
        t_end_s=1.0,
        amplitude_m=0.002,
        frequency_Hz=2.0,
    ),
)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Load:
    """One of the paper's 45 loads (section 2.2) with the crosscheck's burst.

    On the muscle line the plate of mass m behind a pulley of EMA = r/R is a
    slider of mass m / EMA^2 with drag (beta / EMA^3) v |v| (docs/crosscheck):
    the plate moves x = y / EMA for an MT shortening y, so its kinetic energy
    m x'^2 / 2 and drag power beta |x'|^3 are m/EMA^2 y'^2 / 2 and
    beta/EMA^3 |y'|^3.

    Attributes:
        mass_kg, beta_kg_per_m, ema: the paper's load.
        onset_s, duration_s, t_end_s: the excitation burst and the run (s): the paper's 100 ms burst,
            from t = 0 so that the floor's force cannot pull a light load away before it.
    """

    mass_kg: float
    beta_kg_per_m: float
    ema: float
    onset_s: float = 0.0
    duration_s: float = 0.1
    t_end_s: float = 0.5

    @property
    def slider_mass_kg(self) -> float:
        return self.mass_kg / self.ema**2

    @property
    def slider_drag_kg_per_m(self) -> float:
        return self.beta_kg_per_m / self.ema**3

    @property
    def label(self) -> str:
        return f"m={self.mass_kg * 1e3:g}g beta={self.beta_kg_per_m:g} ema={self.ema:g}"


def paper_loads() -> tuple[Load, ...]:
    """The paper's 3 x 5 x 3 grid of loads, in the order of `hillmt_mj.params.paper_grid`."""
    return tuple(
        Load(mass_kg=m, beta_kg_per_m=b, ema=e)
        for m in PAPER_MASSES_KG
        for b in PAPER_BETAS_KG_PER_M
        for e in PAPER_EMAS
    )
