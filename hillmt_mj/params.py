"""Parameters of one muscle-tendon-load simulation, in SI units.

Defaults are the paper's (Richards & Sawicki 2012, sections 2.1-2.2) and its
Xenopus condition: 3 g, beta = 0.25 kg/m, EMA = 0.1.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

from hillmt_mj.physics import load

#: The paper's factorial grid (section 2.2).
PAPER_MASSES_KG = (0.3e-3, 3e-3, 30e-3)
PAPER_BETAS_KG_PER_M = (2.5e-4, 2.5e-3, 2.5e-2, 2.5e-1, 2.5)
PAPER_EMAS = (0.1, 0.05, 0.025)


#: The fields of Params that belong to the muscle-tendon unit, not its load.
#: The muscle's extensions beyond the paper (docs/model.md), off by default.
MUSCLE_EXTENSION_FIELDS = (
    "force_length",
    "optimal_length_m",
    "fl_shape",
    "start_length_ratio",
    "shortening_deactivation",
    "deactivation_coefficient",
)
MUSCLE_FIELDS = (
    "f_max_N",
    "v_max_m_per_s",
    "stiffness_N_per_m",
    "act_a_s",
    "act_b",
) + MUSCLE_EXTENSION_FIELDS
#: The load's extensions beyond the paper (docs/model.md), off by default.
LOAD_EXTENSION_FIELDS = (
    "dynamic_ema",
    "origin_distance_m",
    "insertion_angle_rad",
    "added_mass_coefficient",
    "fluid_density_kg_per_m3",
    "foot_volume_m3",
)
#: The muscle fields that switch an extension on (bools); the rest are numbers.
MUSCLE_SWITCHES = ("force_length", "shortening_deactivation")
#: The muscle's numbers that must be > 0 (the deactivation coefficient may be 0).
_POSITIVE_MUSCLE_FIELDS = tuple(
    f for f in MUSCLE_FIELDS if f not in MUSCLE_SWITCHES and f != "deactivation_coefficient"
)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Muscle:
    """The parameters of a muscle-tendon unit alone (SI units; see `Params`).

    This is what a unit attached to a host's own joint carries: there the
    host's bodies are the load, so mass, drag and EMA do not apply.

    Two extensions beyond the paper, both off by default (docs/model.md,
    "Extensions"): the force-length law (Thelen 2003) and work-dependent
    shortening deactivation (Josephson & Stokes 1999; Herzog et al. 2000;
    McGowan et al. 2010). Off, the model is the paper's, bit for bit.

    Attributes:
        force_length: scale the CE force by f_L(L_CE / L_opt).
        optimal_length_m: CE optimal length L_opt (m); the PL rest length.
        fl_shape: Thelen's shape factor gamma of f_L (dimensionless).
        start_length_ratio: lambda0, the CE length at rest over L_opt.
        shortening_deactivation: scale the CE force by 1 - D, D growing with
            the CE work done while shortening.
        deactivation_coefficient: c of D = c W / (F_max L_opt)
            (dimensionless, >= 0).
    """

    f_max_N: float = 10.0
    v_max_m_per_s: float = 0.18
    stiffness_N_per_m: float = 1250.0
    act_a_s: float = 0.0625
    act_b: float = 0.625
    force_length: bool = False
    optimal_length_m: float = 0.02
    fl_shape: float = 0.45
    start_length_ratio: float = 1.0
    shortening_deactivation: bool = False
    deactivation_coefficient: float = 1.0

    def __post_init__(self):
        _check_muscle(self)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Params:
    """One condition of the muscle-tendon-load model.

    Attributes:
        mass_kg: plate (virtual) mass m (kg).
        beta_kg_per_m: drag multiplier beta of F_drag = beta v^2 (kg/m).
        ema: effective mechanical advantage r / R (dimensionless, in (0, 1]).
        f_max_N: CE maximum isometric force F_max (N).
        v_max_m_per_s: CE maximum shortening velocity V_max (m/s).
        stiffness_N_per_m: SEE stiffness k (N/m).
        act_a_s: Eq. 7's coefficient a (s).
        act_b: Eq. 7's coefficient b (dimensionless).
        force_length, optimal_length_m, fl_shape, start_length_ratio,
        shortening_deactivation, deactivation_coefficient: the muscle's
            extensions, off by default (see `Muscle`).
        in_lever_m: in-lever radius r (m); the out-lever is R = r / ema. Only
            the ratio enters the dynamics.
        onset_s: time the square-wave excitation switches on (s).
        duration_s: how long the excitation stays on (s).
        t_end_s: simulated time (s).
        dynamic_ema: the in-lever is a crank, so the EMA varies with the
            pulley angle (section 4.4; `hillmt_mj.load`); off by default.
        origin_distance_m: with dynamic_ema, the MT origin's distance D from
            the pulley axis (m), > in_lever_m; default 3 r.
        insertion_angle_rad: with dynamic_ema, phi0, the angle at the axis
            between the origin and the insertion at rest (rad), in (0, pi).
            The default 2.45 rad lies beyond the tangent (arccos(r/D) = 1.23
            rad), where the moment arm is 0.50 r: it rises to r over the first
            1.22 rad of the stroke, then falls to 0 at phi = 0.
        added_mass_coefficient: C_a of the foot's added mass (1), >= 0.
        fluid_density_kg_per_m3: rho of the fluid (kg/m^3), > 0; water.
        foot_volume_m3: V_foot (m^3), >= 0; 0 (default) leaves the added
            mass out, as the paper does (section 2.1).
    """

    mass_kg: float = 3e-3
    beta_kg_per_m: float = 0.25
    ema: float = 0.1
    # The muscle's defaults are Muscle's: one source for both.
    f_max_N: float = Muscle.f_max_N
    v_max_m_per_s: float = Muscle.v_max_m_per_s
    stiffness_N_per_m: float = Muscle.stiffness_N_per_m
    act_a_s: float = Muscle.act_a_s
    act_b: float = Muscle.act_b
    force_length: bool = Muscle.force_length
    optimal_length_m: float = Muscle.optimal_length_m
    fl_shape: float = Muscle.fl_shape
    start_length_ratio: float = Muscle.start_length_ratio
    shortening_deactivation: bool = Muscle.shortening_deactivation
    deactivation_coefficient: float = Muscle.deactivation_coefficient
    in_lever_m: float = 0.005
    onset_s: float = 0.1
    duration_s: float = 0.1
    t_end_s: float = 0.6
    dynamic_ema: bool = False
    origin_distance_m: float = 0.015
    insertion_angle_rad: float = 2.45
    added_mass_coefficient: float = 1.0
    fluid_density_kg_per_m3: float = 1000.0
    foot_volume_m3: float = 0.0

    def __post_init__(self):
        _require_positive(self, ("mass_kg", "beta_kg_per_m"))
        _check_muscle(self)
        _require_positive(self, ("in_lever_m", "duration_s", "t_end_s"))
        if not _is_real(self.ema) or not 0.0 < self.ema <= 1.0:
            raise ValueError(f"ema must be in (0, 1], got {self.ema!r}")
        if not _is_real(self.onset_s) or self.onset_s < 0.0:
            raise ValueError(f"onset_s must be a finite number >= 0, got {self.onset_s!r}")
        # A tolerance: 0.1 + 0.2 > 0.3 in floating point, yet the burst ends at t_end.
        if self.onset_s + self.duration_s > self.t_end_s * (1.0 + 1e-12):
            raise ValueError(
                f"the excitation (onset_s={self.onset_s!r} + duration_s={self.duration_s!r})"
                f" must end within t_end_s={self.t_end_s!r}"
            )
        self._check_load_extensions()

    def _check_load_extensions(self) -> None:
        if not isinstance(self.dynamic_ema, bool):
            raise ValueError(f"dynamic_ema must be True or False, got {self.dynamic_ema!r}")
        _require_positive(self, ("origin_distance_m", "fluid_density_kg_per_m3"))
        # Checked only when on: the insertion radius is in_lever_m, which hosts scale freely.
        if self.dynamic_ema and not self.origin_distance_m > self.in_lever_m:
            raise ValueError(
                f"origin_distance_m must exceed the insertion radius in_lever_m={self.in_lever_m!r} m,"
                f" got {self.origin_distance_m!r}"
            )
        phi0 = self.insertion_angle_rad
        if not _is_real(phi0) or not 0.0 < phi0 < math.pi:
            raise ValueError(f"insertion_angle_rad must be in (0, pi) rad, got {phi0!r}")
        for name in ("added_mass_coefficient", "foot_volume_m3"):
            value = getattr(self, name)
            if not _is_real(value) or value < 0.0:
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")

    @property
    def out_lever_m(self) -> float:
        """Out-lever radius R = h0 / EMA (m): h0 = r, or the crank's moment arm at rest."""
        if not self.dynamic_ema:
            return self.in_lever_m / self.ema
        return load.rest_moment_arm_m(self) / self.ema

    @property
    def added_mass_kg(self) -> float:
        """The foot's added mass C_a rho V_foot (kg); 0 when off."""
        return self.added_mass_coefficient * self.fluid_density_kg_per_m3 * self.foot_volume_m3

    @property
    def virtual_mass_kg(self) -> float:
        """The mass the load's dynamics see, m + C_a rho V_foot (kg); m itself when V_foot = 0."""
        if self.foot_volume_m3 == 0.0:
            return self.mass_kg
        return self.mass_kg + self.added_mass_kg

    @property
    def offset_s(self) -> float:
        """Time the excitation switches off (s)."""
        return self.onset_s + self.duration_s

    @property
    def muscle(self) -> Muscle:
        """The muscle-tendon unit's own parameters, without the load's."""
        return Muscle(**{f: getattr(self, f) for f in MUSCLE_FIELDS})

    def replace(self, **changes) -> Params:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)


def _check_muscle(obj) -> None:
    """The muscle fields' checks, shared by Muscle and Params."""
    for name in MUSCLE_SWITCHES:
        value = getattr(obj, name)
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false, got {value!r}")
    _require_positive(obj, _POSITIVE_MUSCLE_FIELDS)
    c = obj.deactivation_coefficient
    if not _is_real(c) or c < 0.0:
        raise ValueError(f"deactivation_coefficient must be a finite number >= 0, got {c!r}")


def _require_positive(obj, names) -> None:
    for name in names:
        value = getattr(obj, name)
        if not _is_real(value) or not value > 0.0:
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


def is_real(value) -> bool:
    """A finite real number, numpy scalars included (np.float32(10.0) is one); a bool is not."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


_is_real = is_real


def paper_grid(**common) -> list[Params]:
    """The 45 conditions of the paper's factorial study, mass-major order."""
    return [
        Params(mass_kg=m, beta_kg_per_m=beta, ema=ema, **common)
        for m in PAPER_MASSES_KG
        for beta in PAPER_BETAS_KG_PER_M
        for ema in PAPER_EMAS
    ]
