"""Parameters of one muscle-tendon-load simulation, in SI units.

Defaults are the paper's (Richards & Sawicki 2012, sections 2.1-2.2) and its
Xenopus condition: 3 g, beta = 0.25 kg/m, EMA = 0.1.

Each field's metadata is its entry in the parameter registry, `PARAMETERS`:
unit, MJCF numeric, CLI option and help, grid name, table column. Every list
of parameters elsewhere (the CLI's options and defaults, a grid's names and
switches, the MJCF numerics, the table columns) is derived from it, so that a
new parameter is one field here (tests/test_registry.py checks every list).
"""

from __future__ import annotations

import dataclasses
import math
import warnings

from hillmt_mj.parameter import (  # noqa: F401 (re-exported: the registry's entries and bounds)
    BOUNDS,
    CHOICES,
    KINDS,
    LAWS,
    PLAUSIBLE_FACTOR,
    Parameter,
    PlausibilityWarning,
    activation_field,
    entry,
    is_real,
    law_field,
    passive_field,
    require_positive,
)
from hillmt_mj.physics import load

#: The paper's factorial grid (section 2.2).
PAPER_MASSES_KG = (0.3e-3, 3e-3, 30e-3)
PAPER_BETAS_KG_PER_M = (2.5e-4, 2.5e-3, 2.5e-2, 2.5e-1, 2.5)
PAPER_EMAS = (0.1, 0.05, 0.025)
#: The lines Params has warned of: once each, however many copies are made (replace, a model
#: read back). Python's own "once" cannot: each filter change anywhere resets its registries.
_WARNED: set[str] = set()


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

    f_max_N: float = entry(
        10.0, kind="muscle", unit="N", help="CE max isometric force (N)", numeric="f_max",
        flag="--f-max", metavar="N", grid=True, column=4,
    )
    v_max_m_per_s: float = entry(
        0.18, kind="muscle", unit="m/s", help="CE max shortening velocity (m/s)", numeric="v_max",
        flag="--v-max", metavar="M_PER_S", grid=True, column=5,
    )
    stiffness_N_per_m: float = entry(
        1250.0, kind="muscle", unit="N/m", help="SEE stiffness k (N/m)", numeric="stiffness",
        flag="--stiffness", metavar="N_PER_M", grid=True, column=3,
    )
    act_a_s: float = entry(0.0625, kind="muscle", unit="s", help="Eq. 7's coefficient a (s)", numeric="act_a")
    act_b: float = entry(0.625, kind="muscle", unit="1", help="Eq. 7's coefficient b (1)", numeric="act_b")
    force_length: bool = entry(
        False, kind="muscle_extension", unit="", help="scale the CE force by Thelen's f_L",
        numeric="force_length", flag="--force-length", grid=True,
    )
    optimal_length_m: float = entry(
        0.02, kind="muscle_extension", unit="m", help="CE optimal length L_opt (m)",
        numeric="optimal_length", flag="--optimal-length", metavar="M", grid=True,
        acts_with=("force_length", "shortening_deactivation"),  # f_L's scale; D's work scale
    )
    fl_shape: float = entry(
        0.45, kind="muscle_extension", unit="1", help="force-length shape factor gamma",
        numeric="fl_shape", flag="--fl-shape", metavar="GAMMA", grid=True, acts_with=("force_length",),
    )
    start_length_ratio: float = entry(
        1.0, kind="muscle_extension", unit="1", help="CE rest length over L_opt",
        numeric="start_length_ratio", flag="--start-length-ratio", metavar="RATIO", grid=True,
        acts_with=("force_length",),
    )
    shortening_deactivation: bool = entry(
        False, kind="muscle_extension", unit="", help="work-dependent shortening deactivation",
        numeric="shortening_deactivation", flag="--shortening-deactivation", grid=True,
    )
    deactivation_coefficient: float = entry(
        1.0, kind="muscle_extension", unit="1", help="c of D = c W / (F_max L_opt)",
        numeric="deactivation_coefficient", flag="--deactivation-coefficient", metavar="C",
        bound=">= 0", grid=True, acts_with=("shortening_deactivation",),
    )
    # The unit's law and a modeller's lengths (docs/model.md, "The De Groote law"); the defaults are
    # OpenSim 4.6's DeGrooteFregly2016Muscle's (physics/degroote.py; tests/test_tendon_unit.py).
    # Each has an option and a grid name; each acts only with the De Groote law (the time constants:
    # with its activation dynamics).
    law: str = law_field(
        "paper", "name", "the unit's law: 'paper' or 'degroote2016' (De Groote et al. 2016)", "law", "NAME",
        bound=None, acts_with=(),
    )
    optimal_fiber_length_m: float | None = law_field(
        None, "m", "De Groote: optimal fibre length (m)", "optimal_fiber_length", "M"
    )
    tendon_slack_length_m: float | None = law_field(
        None, "m", "De Groote: tendon slack length (m)", "tendon_slack_length", "M"
    )
    # A unit on joints or on the paper's load: its own tendon gives length changes only.
    mt_length_at_rest_m: float | None = law_field(
        None, "m", "De Groote: MT length at rest (m), where not given slack + L_opt cos(pennation)",
        "mt_length_at_rest", "M",
    )
    tendon_strain_at_f_max: float = law_field(
        0.049, "1", "De Groote: tendon strain at F_max", "tendon_strain_at_f_max", "RATIO"
    )
    passive_strain_at_f_max: float = law_field(
        0.6, "1", "De Groote: fibre strain at F_max", "passive_strain_at_f_max", "RATIO"
    )
    # The passive fibre curve: De Groote's (its strain above) or MuJoCo's muscle's (lmax, fpmax).
    passive_curve: str = law_field(
        "degroote2016", "name", "passive fibre curve: 'degroote2016' or 'mujoco' (MuJoCo's muscle's)",
        "passive_curve", "NAME", bound=None,
    )
    passive_lmax: float = passive_field(1.6, "MuJoCo passive curve's lmax (1), > 1", "lmax")
    passive_fpmax: float = passive_field(1.3, "MuJoCo passive curve's fpmax (1), >= 0", "fpmax", bound=">= 0")
    pennation_at_optimal_rad: float = law_field(
        0.0, "rad", "De Groote: pennation at L_opt (rad), in [0, pi/2)", "pennation_at_optimal", "RAD",
        bound=">= 0",
    )
    fiber_damping: float = law_field(
        0.0, "1", "De Groote: fibre damping (1)", "fiber_damping", "RATIO", bound=">= 0"
    )
    min_activation: float = law_field(
        0.01, "1", "De Groote: activation floor (1)", "min_activation", "RATIO", bound=">= 0"
    )
    activation_dynamics: str = law_field(
        "paper", "name", "activation law: 'paper' (Eq. 7), 'degroote2016' or 'mujoco' (MuJoCo's muscle's)",
        "activation_dynamics", "NAME", bound=None,
    )
    activation_time_constant_s: float = activation_field(
        0.015, "s", "De Groote's/MuJoCo's activation time constant (s)", "activation_time_constant", "S"
    )
    deactivation_time_constant_s: float = activation_field(
        0.060, "s", "De Groote's/MuJoCo's deactivation time constant (s)", "deactivation_time_constant", "S"
    )
    activation_smoothing_width: float = activation_field(
        0.0, "1", "MuJoCo's tausmooth (1, of u - a; 0: step)", "activation_smoothing_width", "W", bound=">= 0"
    )

    def __post_init__(self):
        _check_muscle(self)

    @property
    def lengths_given(self) -> bool:
        """Whether a tendon slack length is given (the unit then starts in equilibrium at qpos0)."""
        return self.tendon_slack_length_m is not None


def _muscle_field(name: str):
    """Muscle's field `name`, default and metadata, as a field of Params."""
    field = Muscle.__dataclass_fields__[name]
    return dataclasses.field(default=field.default, metadata=field.metadata)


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
        sample_interval_s: read the metrics from the traces sampled every
            this many seconds on t = 0, dt, 2 dt, ... (s), as from a log of
            the run; 0 (default): every step. A reading of the traces, never
            a change to the run (docs/replication/REPLICATION.md, "The 10 ms
            reading").
    """

    mass_kg: float = entry(
        3e-3, kind="load", unit="kg", help="plate virtual mass m (kg)", numeric="mass",
        flag="--mass", metavar="KG", grid=True, column=0, paper=PAPER_MASSES_KG,
    )
    # Held by the plate's drag element, not a numeric of the unit's own.
    beta_kg_per_m: float = entry(
        0.25, kind="load", unit="kg/m", help="drag multiplier beta (kg/m)",
        flag="--beta", metavar="KG_PER_M", grid=True, column=1, paper=PAPER_BETAS_KG_PER_M,
        warn_small=False,
    )
    # The files hold the out-lever R instead: EMA = r / R.
    ema: float = entry(
        0.1, kind="load", unit="1", help="effective mechanical advantage r/R, in (0, 1]",
        flag="--ema", metavar="RATIO", bound="(0, 1]", grid=True, column=2, paper=PAPER_EMAS,
    )
    # The muscle's defaults and metadata are Muscle's: one source for both.
    f_max_N: float = _muscle_field("f_max_N")
    v_max_m_per_s: float = _muscle_field("v_max_m_per_s")
    stiffness_N_per_m: float = _muscle_field("stiffness_N_per_m")
    act_a_s: float = _muscle_field("act_a_s")
    act_b: float = _muscle_field("act_b")
    force_length: bool = _muscle_field("force_length")
    optimal_length_m: float = _muscle_field("optimal_length_m")
    fl_shape: float = _muscle_field("fl_shape")
    start_length_ratio: float = _muscle_field("start_length_ratio")
    shortening_deactivation: bool = _muscle_field("shortening_deactivation")
    deactivation_coefficient: float = _muscle_field("deactivation_coefficient")
    law: str = _muscle_field("law")
    optimal_fiber_length_m: float | None = _muscle_field("optimal_fiber_length_m")
    tendon_slack_length_m: float | None = _muscle_field("tendon_slack_length_m")
    mt_length_at_rest_m: float | None = _muscle_field("mt_length_at_rest_m")
    tendon_strain_at_f_max: float = _muscle_field("tendon_strain_at_f_max")
    passive_strain_at_f_max: float = _muscle_field("passive_strain_at_f_max")
    passive_curve: str = _muscle_field("passive_curve")
    passive_lmax: float = _muscle_field("passive_lmax")
    passive_fpmax: float = _muscle_field("passive_fpmax")
    pennation_at_optimal_rad: float = _muscle_field("pennation_at_optimal_rad")
    fiber_damping: float = _muscle_field("fiber_damping")
    min_activation: float = _muscle_field("min_activation")
    activation_dynamics: str = _muscle_field("activation_dynamics")
    activation_time_constant_s: float = _muscle_field("activation_time_constant_s")
    deactivation_time_constant_s: float = _muscle_field("deactivation_time_constant_s")
    activation_smoothing_width: float = _muscle_field("activation_smoothing_width")
    in_lever_m: float = entry(0.005, kind="load", unit="m", help="in-lever radius r (m)", numeric="in_lever")
    onset_s: float = entry(
        0.1, kind="excitation", unit="s", help="excitation onset (s)",
        flag="--onset", metavar="S", bound=">= 0", column=6,
    )
    duration_s: float = entry(
        0.1, kind="excitation", unit="s", help="excitation duration (s)",
        flag="--duration", metavar="S", column=7,
    )
    t_end_s: float = entry(
        0.6, kind="excitation", unit="s", help="simulated time (s)", flag="--t-end", metavar="S", column=8
    )
    dynamic_ema: bool = entry(
        False, kind="load_extension", unit="",
        help="the in-lever is a crank: the EMA varies with the pulley angle, starting at --ema",
        numeric="dynamic_ema", flag="--dynamic-ema", grid=True,
    )
    origin_distance_m: float = entry(
        0.015, kind="load_extension", unit="m", help="crank: MT origin's distance D from the axis (m)",
        numeric="origin_distance", flag="--origin-distance", metavar="M", grid=True,
        acts_with=("dynamic_ema",),
    )
    insertion_angle_rad: float = entry(
        2.45, kind="load_extension", unit="rad",
        help="crank: angle phi0 origin-axis-insertion at rest (rad)",
        numeric="insertion_angle", flag="--insertion-angle", metavar="RAD", grid=True,
        acts_with=("dynamic_ema",),
    )
    added_mass_coefficient: float = entry(
        1.0, kind="load_extension", unit="1", help="foot added mass coefficient C_a (1)",
        numeric="added_mass_coefficient", flag="--added-mass-coefficient", metavar="RATIO",
        bound=">= 0", grid=True, acts_with=("foot_volume_m3",),
    )
    fluid_density_kg_per_m3: float = entry(
        1000.0, kind="load_extension", unit="kg/m^3", help="fluid density rho (kg/m^3)",
        numeric="fluid_density", flag="--fluid-density", metavar="KG_PER_M3", grid=True,
        acts_with=("foot_volume_m3",),
    )
    foot_volume_m3: float = entry(
        0.0, kind="load_extension", unit="m^3", help="foot volume V_foot (m^3); 0: no added mass",
        numeric="foot_volume", flag="--foot-volume", metavar="M3", bound=">= 0", grid=True,
    )
    # How the metrics read the traces: no numeric, since the model never sees it.
    sample_interval_s: float = entry(
        0.0, kind="measurement", unit="s",
        help="read the metrics from the traces sampled every S seconds from t = 0 (s); 0: every step",
        flag="--sample-interval-s", metavar="S", bound=">= 0", grid=True,
    )

    def __post_init__(self):
        require_positive(self, ("mass_kg", "beta_kg_per_m"))
        _check_muscle(self)
        require_positive(self, ("in_lever_m", "duration_s", "t_end_s"))
        if not is_real(self.ema) or not 0.0 < self.ema <= 1.0:
            raise ValueError(f"ema must be in (0, 1], got {self.ema!r}")
        if not is_real(self.onset_s) or self.onset_s < 0.0:
            raise ValueError(f"onset_s must be a finite number >= 0, got {self.onset_s!r}")
        # A tolerance: 0.1 + 0.2 > 0.3 in floating point, yet the burst ends at t_end.
        if self.onset_s + self.duration_s > self.t_end_s * (1.0 + 1e-12):
            raise ValueError(
                f"the excitation (onset_s={self.onset_s!r} + duration_s={self.duration_s!r})"
                f" must end within t_end_s={self.t_end_s!r}"
            )
        self._check_load_extensions()
        for line in [x for x in implausible(self) if x not in _WARNED]:
            _WARNED.add(line)  # stacklevel: past __init__, to whoever made the condition
            warnings.warn(line, PlausibilityWarning, stacklevel=3)

    def _check_load_extensions(self) -> None:
        if not isinstance(self.dynamic_ema, bool):
            raise ValueError(f"dynamic_ema must be True or False, got {self.dynamic_ema!r}")
        require_positive(self, ("origin_distance_m", "fluid_density_kg_per_m3"))
        # Checked only when on: the insertion radius is in_lever_m, which hosts scale freely.
        if self.dynamic_ema and not self.origin_distance_m > self.in_lever_m:
            raise ValueError(
                f"origin_distance_m must exceed the insertion radius in_lever_m={self.in_lever_m!r} m,"
                f" got {self.origin_distance_m!r}"
            )
        phi0 = self.insertion_angle_rad
        if not is_real(phi0) or not 0.0 < phi0 < math.pi:
            raise ValueError(f"insertion_angle_rad must be in (0, pi) rad, got {phi0!r}")
        for name in ("added_mass_coefficient", "foot_volume_m3", "sample_interval_s"):
            value = getattr(self, name)
            if not is_real(value) or value < 0.0:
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


#: The registry: every Params field's entry, in Params' field order.
PARAMETERS: dict[str, Parameter] = {
    f.name: Parameter(name=f.name, default=f.default, **f.metadata["parameter"])
    for f in dataclasses.fields(Params)
}


def implausible(params: Params) -> tuple[str, ...]:
    """A line for each field of `params` outside its `Parameter.plausible`: what Params warns of."""
    out = []
    for p in _CHECKED:
        value, (low, high) = getattr(params, p.name), p.plausible
        if low <= value <= high:
            continue
        unit, hint = ("" if p.unit == "1" else " " + p.unit), ""
        if value > high:
            side = f"over {PLAUSIBLE_FACTOR:g}x the largest in the paper's grid ({max(p.paper):g}{unit})"
            hint = f"; values are in kg: {value:g} g is {value * 1e-3:g}" if p.unit == "kg" else ""
        else:
            side = f"under 1/{PLAUSIBLE_FACTOR:g} of the least in the paper's grid ({min(p.paper):g}{unit})"
        out.append(f"{p.name} = {value:g}{unit} ({p.flag}) is {side}{hint}; it runs as given")
    return tuple(out)


def idle(given, switched_on) -> tuple[Parameter, ...]:
    """The fields named in `given` whose `acts_with` fields are all off: none is in `switched_on`."""
    idle_ = (PARAMETERS[n] for n in given if PARAMETERS[n].acts_with)
    return tuple(p for p in idle_ if not set(switched_on).intersection(p.acts_with))


def parameters(*kinds: str) -> tuple[Parameter, ...]:
    """The registry's entries of these kinds (all with none), in Params' field order."""
    unknown = set(kinds) - set(KINDS)
    if unknown:
        raise ValueError(f"unknown parameter kinds {sorted(unknown)}; known: {', '.join(KINDS)}")
    return tuple(p for p in PARAMETERS.values() if not kinds or p.kind in kinds)


def fields(*kinds: str) -> tuple[str, ...]:
    """The Params fields of these kinds (all with none), in Params' field order."""
    return tuple(p.name for p in parameters(*kinds))


def paper_inputs() -> tuple[str, ...]:
    """The paper table's input columns, in their order: the fields with a `column`."""
    placed = sorted((p for p in PARAMETERS.values() if p.column is not None), key=lambda p: p.column)
    return tuple(p.name for p in placed)


#: The fields whose values are checked against the paper's grid (`implausible`).
_CHECKED = tuple(p for p in PARAMETERS.values() if p.paper)
#: The fields of Params that belong to the muscle-tendon unit, not its load.
MUSCLE_FIELDS = tuple(f.name for f in dataclasses.fields(Muscle))
#: The muscle's and the load's extensions beyond the paper (docs/model.md), off by default.
MUSCLE_EXTENSION_FIELDS = fields("muscle_extension")
LOAD_EXTENSION_FIELDS = fields("load_extension")
#: How the metrics read the traces (the sample interval), off by default.
MEASUREMENT_FIELDS = fields("measurement")
#: The muscle fields that switch an extension on (bools); the rest are numbers.
MUSCLE_SWITCHES = tuple(f for f in MUSCLE_FIELDS if PARAMETERS[f].switch)
#: The muscle's numbers that must be > 0 (a length not given, None, is checked only when given)
#: and those that must be >= 0 (the deactivation coefficient, pennation, damping, the floor).
_OPTIONAL_MUSCLE_FIELDS = tuple(f for f in MUSCLE_FIELDS if PARAMETERS[f].default is None)
_POSITIVE_MUSCLE_FIELDS = tuple(
    f for f in MUSCLE_FIELDS if PARAMETERS[f].bound == "> 0" and f not in _OPTIONAL_MUSCLE_FIELDS
)
_NON_NEGATIVE_MUSCLE_FIELDS = tuple(f for f in MUSCLE_FIELDS if PARAMETERS[f].bound == ">= 0")


def _check_muscle(obj) -> None:
    """The muscle fields' checks, shared by Muscle and Params."""
    for name in MUSCLE_SWITCHES:
        value = getattr(obj, name)
        if not isinstance(value, bool):
            raise ValueError(f"{name} must be true or false, got {value!r}")
    for name, allowed in CHOICES.items():
        if getattr(obj, name) not in allowed:
            names = ", ".join(map(repr, allowed))
            raise ValueError(f"{name} must be one of {names}, got {getattr(obj, name)!r}")
    given = tuple(f for f in _OPTIONAL_MUSCLE_FIELDS if getattr(obj, f) is not None)
    require_positive(obj, _POSITIVE_MUSCLE_FIELDS + given)
    for name in _NON_NEGATIVE_MUSCLE_FIELDS:
        value = getattr(obj, name)
        if not is_real(value) or value < 0.0:
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    if not obj.pennation_at_optimal_rad < math.pi / 2:
        angle = obj.pennation_at_optimal_rad
        raise ValueError(f"pennation_at_optimal_rad must be below pi/2 (90 deg), got {angle!r}")
    if obj.law == "degroote2016":
        _check_degroote(obj)


def _check_degroote(obj) -> None:
    """What the De Groote law needs: both lengths, no paper-law extension, a fibre at rest well posed."""
    missing = [f for f in ("optimal_fiber_length_m", "tendon_slack_length_m") if getattr(obj, f) is None]
    if missing:
        raise ValueError(f"law='degroote2016' needs {' and '.join(missing)} (m)")
    if obj.force_length or obj.shortening_deactivation:
        raise ValueError("force_length and shortening_deactivation are the paper law's extensions only")
    if not obj.min_activation < 1.0 or (obj.min_activation == 0.0 and obj.fiber_damping == 0.0):
        raise ValueError(
            f"min_activation must be in (0, 1), or 0 with fiber_damping > 0, got {obj.min_activation!r}:"
            " with neither, a fibre at activation 0 has no finite velocity"
        )
    if obj.passive_curve == "mujoco" and not obj.passive_lmax > 1.0:
        raise ValueError(f"passive_lmax must be > 1 (knee at (1 + lmax)/2), got {obj.passive_lmax!r}")


def paper_grid(**common) -> list[Params]:
    """The 45 conditions of the paper's factorial study, mass-major order."""
    return [
        Params(mass_kg=m, beta_kg_per_m=beta, ema=ema, **common)
        for m in PAPER_MASSES_KG
        for beta in PAPER_BETAS_KG_PER_M
        for ema in PAPER_EMAS
    ]
