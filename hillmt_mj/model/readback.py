"""Finding the units and drag sites a compiled model holds, for the control callback."""

from __future__ import annotations

import dataclasses
import math

import mujoco

from hillmt_mj.model import names
from hillmt_mj.model.files import (
    ACTUATOR_ALIAS,
    DRAG_MARK,
    MT_REST_LENGTH,
    OLD_LAYOUT_ACTUATORS,
    PREFIX,
    STORE_WORDS,
    UNIT_ACTUATOR,
    ModelError,
)
from hillmt_mj.model.numerics import SAVED_RTOL, numeric_or, read_muscle, read_params
from hillmt_mj.params import Muscle, Params
from hillmt_mj.physics import unit_law

#: A unit's states, in its actuator's act from actuator_actadr on.
STATES = ("activation", "ce_change_m", "ce_work_J")


@dataclasses.dataclass(frozen=True)
class Unit:
    """Where one muscle-tendon unit lives inside a compiled model.

    Attributes:
        prefix: the unit's attach prefix ("" for the plain model file).
        actuator: the unit's one actuator (mjcf/hillmt_muscle.xml, or a
            host's muscle in its place, `make_compliant`): its ctrl is the
            excitation, its actuator_length the MT tendon's length, its
            actuator_force the MT force.
        store_adr: the unit's first word in mjData.userdata (its actuator's
            dynprm[0]): the rates of its three states, then its MT force (N,
            negative: tension), `files.STORE_WORDS` words.
        activation_adr, ce_adr, work_adr: its states' addresses in mjData.act
            (STATES: activation, CE length change, CE work of shortening
            deactivation), its actuator_actadr and the next two.
        tendon: id of the MT tendon its actuator acts on (its own fixed
            tendon, or a host's tendon, `attach(tendon=...)`).
        muscle: the unit's parameters, read from its numerics; for the paper
            law with a slack length given, with L_opt the optimal fibre
            length (if given) and lambda0 the rest fibre length over it.
        params: the paper load's condition, for a unit that drives the
            paper's pulley and plate; None for a unit on a host's own joint.
        mt_rest_length_m: the MT tendon's length at rest (m), which the SEE
            stretch is measured from: 0 for a fixed tendon. For a unit on a
            host's tendon or joints, MuJoCo's own tendon length at qpos0
            (tendon_length0, which its numeric matches to rounding): so the
            stretch there is exactly 0, whatever the numeric's rounding.
        fiber_length0_m: the fibre's (CE's) length at rest (m): lambda0 L_opt,
            or with a slack length given, the force equilibrium's at qpos0.
        mt_offset_m: the MT length less the tendon's length (m): 0 on a host's
            tendon; on the unit's own tendon, its MT length at rest less the
            tendon's (`unit_law.at_rest`).
        plate_body, plate_dof, plate_qpos: the plate's body id and its slide
            joint's dof and qpos addresses; None without the paper load.
        clock_adr: the address in mjData.sensordata of the unit's clock
            sensor (the step's start time, which excitation schedules read);
            -1 for a model saved before units had one.
    """

    prefix: str
    actuator: int
    store_adr: int
    activation_adr: int
    ce_adr: int
    work_adr: int
    tendon: int
    muscle: Muscle
    params: Params | None = None
    plate_body: int | None = None
    plate_dof: int | None = None
    plate_qpos: int | None = None
    mt_rest_length_m: float = 0.0
    clock_adr: int = -1
    fiber_length0_m: float = 0.0
    mt_offset_m: float = 0.0


@dataclasses.dataclass(frozen=True)
class Drag:
    """One drag element of a compiled model at a site: F = -beta |v| v, or a blade along a normal.

    Attributes:
        site: site id; v is its velocity in the world frame.
        body: the site's body, whose xfrc_applied row carries the force.
        beta_kg_per_m: the drag multiplier (kg/m).
        normal: a blade element's unit normal in the site's frame,
            F = -beta |v.n| (v.n) n; None: the same drag in every direction.
    """

    site: int
    body: int
    beta_kg_per_m: float
    normal: tuple[float, float, float] | None = None


def require_model(model) -> None:
    """Refuse what is not a compiled model (None, an MjSpec) in one line, before any attribute of it is read.

    Raises:
        ValueError: model is not a mujoco.MjModel.
    """
    if not isinstance(model, mujoco.MjModel):
        compile_it = ": compile it first (spec.compile())" if isinstance(model, mujoco.MjSpec) else ""
        got = "None" if model is None else type(model).__name__
        raise ValueError(f"expected a compiled mujoco.MjModel, got {got}{compile_it}")


def find_units(
    model: mujoco.MjModel, *, template: Params | None = None, prefix: str | None = None
) -> list[Unit]:
    """Every muscle-tendon unit in a compiled model, in id order; with `prefix`, only the one under it.

    A unit is found by its ``*hillmt_f_max`` numeric; a model with none (any
    other MuJoCo model) gives an empty list. A unit with a body
    ``PREFIX hillmt_plate`` drives the paper load. Reading a unit costs
    about 1 ms (its rest fibre's equilibrium among it): `prefix` reads one
    (`unit_state`, `set_unit_state`), not all 78 of a converted leg.

    Raises:
        ModelError: a unit lacks an element, or its native values contradict
            its numerics.
        ValueError: model is not a compiled mujoco.MjModel (`require_model`).
    """
    require_model(model)
    units = []
    marker = PREFIX + "f_max"
    # The host actuators units took over (`make_compliant`): unit name -> actuator name.
    aliases = {}
    for numeric in names.table(model, mujoco.mjtObj.mjOBJ_NUMERIC):
        head, mark, tail = numeric.partition(PREFIX + ACTUATOR_ALIAS)
        if mark:
            aliases[head + PREFIX] = tail
    wanted = prefix
    for full in names.table(model, mujoco.mjtObj.mjOBJ_NUMERIC):  # in id order
        if not full.endswith(marker):
            continue
        prefix = full[: -len(marker)]
        if wanted is not None and prefix != wanted:
            continue
        name = prefix + PREFIX
        actuator = _unit_actuator(model, prefix, aliases.get(name))
        paper_load = {}
        plate = names.find(model, mujoco.mjtObj.mjOBJ_BODY, name + "plate")
        if plate >= 0:
            slide = names.find(model, mujoco.mjtObj.mjOBJ_JOINT, name + "plate_slide")
            if slide < 0:
                missing = name + "plate_slide"
                raise ModelError(f"muscle-tendon unit {prefix!r} lacks an element: joint {missing!r}")
            paper_load = {
                "params": read_params(model, prefix=prefix, template=template),
                "plate_body": plate,
                "plate_dof": int(model.jnt_dofadr[slide]),
                "plate_qpos": int(model.jnt_qposadr[slide]),
            }
        clock = names.find(model, mujoco.mjtObj.mjOBJ_SENSOR, name + "clock")
        clock = -1 if clock < 0 else int(model.sensor_adr[clock])
        muscle = read_muscle(model, prefix=prefix)
        rest = numeric_or(model, name + MT_REST_LENGTH, 0.0)
        tendon = int(model.actuator_trnid[actuator, 0])
        length0 = float(model.tendon_length0[tendon])
        fiber0, offset = muscle.start_length_ratio * muscle.optimal_length_m, 0.0
        own = model.tendon(tendon).name == name + "mt"
        if paper_load:
            muscle, fiber0, offset = _at_rest(prefix, muscle, length0, fiber0, own=own)
        else:
            # A saved model holds 6 digits of each (numerics.SAVED_RTOL); a changed ref is far more.
            if abs(rest - length0) > 1e-12 + SAVED_RTOL * abs(length0):
                raise ModelError(
                    f"unit {prefix!r}: its SEE rest length {rest:.9g} m is not its MT tendon's length at"
                    f" the model's reference pose, {length0:.9g} m: a joint's ref changed after attach (or"
                    " the host's tendon did); attach again"
                )
            # MuJoCo's own bits: the stretch at qpos0 is then exactly 0, however the numeric was
            # rounded (a 1e-17 m stretch at activation 0 would send the CE off at its cap).
            rest = length0
            muscle, fiber0, offset = _at_rest(prefix, muscle, length0, fiber0, own=own)
        act = int(model.actuator_actadr[actuator])
        units.append(
            Unit(
                prefix=prefix,
                actuator=actuator,
                store_adr=int(model.actuator_dynprm[actuator, 0]),
                activation_adr=act,
                ce_adr=act + 1,
                work_adr=act + 2,
                tendon=tendon,
                muscle=muscle,
                mt_rest_length_m=rest,
                clock_adr=clock,
                fiber_length0_m=fiber0,
                mt_offset_m=offset,
                **paper_load,
            )
        )
    return units


def _at_rest(prefix: str, muscle: Muscle, length0: float, fiber0: float, *, own: bool):
    """The unit's muscle as the Controller runs it, its fibre's rest length (m) and MT offset (m).

    With a slack length given, the fibre starts in force equilibrium at qpos0
    (`unit_law.at_rest`; `own`: the unit's tendon is its own, a length change);
    the paper law's L_opt is then the optimal fibre length where one is given,
    and lambda0 that rest length over it.
    """
    if not muscle.lengths_given:
        return muscle, fiber0, 0.0
    try:
        fiber0, offset = unit_law.at_rest(muscle, length0, own_tendon=own)
    except unit_law.NoEquilibriumError as err:
        raise ModelError(f"unit {prefix!r}: {err}") from None
    if muscle.law == "paper":
        optimal = muscle.optimal_fiber_length_m or muscle.optimal_length_m
        muscle = dataclasses.replace(muscle, optimal_length_m=optimal, start_length_ratio=fiber0 / optimal)
    return muscle, fiber0, offset


def _unit_actuator(model: mujoco.MjModel, prefix: str, alias: str | None) -> int:
    """The id of unit `prefix`'s actuator, checked to be a unit's: ``prefix + hillmt_mtu``, or the
    host's actuator `alias` that its ACTUATOR_ALIAS numeric names (`make_compliant`).

    Raises:
        ModelError: the unit has no actuator, one saved in the layout before one actuator a
            unit, or one that is not a unit's (user dynamics with three states, no gain, a user
            bias, its words of userdata in the model).
    """
    name = prefix + PREFIX
    old = [a for a in OLD_LAYOUT_ACTUATORS if names.find(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name + a) >= 0]
    if old:
        raise ModelError(
            f"unit {prefix!r} is in the layout of four actuators a unit ({name + old[0]!r}), which this"
            " hillmt_mj no longer reads: rebuild the model with hillmt_mj.attach (or make_compliant)"
        )
    found = names.find(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name + UNIT_ACTUATOR)
    if found < 0:
        mark = name + ACTUATOR_ALIAS
        alias = next((n for n in names.table(model, mujoco.mjtObj.mjOBJ_NUMERIC) if n.startswith(mark)), None)
        found = -1 if alias is None else names.find(model, mujoco.mjtObj.mjOBJ_ACTUATOR, alias[len(mark) :])
        if found < 0:
            what = f"actuator {name + UNIT_ACTUATOR!r}" + (
                "" if alias is None else f" (nor {alias[len(mark) :]!r})"
            )
            raise ModelError(f"muscle-tendon unit {prefix!r} lacks an element: {what}")
    label = model.actuator(found).name
    store = float(model.actuator_dynprm[found, 0])
    if (
        model.actuator_dyntype[found] != mujoco.mjtDyn.mjDYN_USER
        or model.actuator_actnum[found] != len(STATES)
        or model.actuator_gaintype[found] != mujoco.mjtGain.mjGAIN_FIXED
        or model.actuator_gainprm[found, 0] != 0.0
        or model.actuator_biastype[found] != mujoco.mjtBias.mjBIAS_USER
    ):
        raise ModelError(
            f"unit {prefix!r}'s actuator {label!r} is not a unit's (user dynamics with three states, no"
            " gain, a user bias): build it through hillmt_mj.attach"
        )
    if model.actuator_trntype[found] != mujoco.mjtTrn.mjTRN_TENDON:
        raise ModelError(f"unit {prefix!r}'s actuator {label!r} acts on no tendon")
    if not (store == int(store) and 0 <= store <= model.nuserdata - STORE_WORDS):
        raise ModelError(
            f"unit {prefix!r}'s actuator {label!r} keeps its words at userdata[{store:g}], outside the"
            f" model's {model.nuserdata}: build it through hillmt_mj.attach"
        )
    return found


def find_drags(model: mujoco.MjModel) -> list[Drag]:
    """Every drag element (`add_drag`) in a compiled model, in numeric order.

    Raises:
        ModelError: a drag element names a site the model lacks, or its beta
            is not a finite number > 0.
    """
    drags = []
    for i in range(model.nnumeric):
        numeric = model.numeric(i)
        head, mark, tail = numeric.name.partition(DRAG_MARK)
        if not mark:
            continue
        site_name = head + tail
        try:
            site = model.site(site_name).id
        except KeyError:
            raise ModelError(f"drag element {numeric.name!r} names no site of the model") from None
        beta = float(numeric.data[0])
        if not math.isfinite(beta) or beta <= 0.0:
            raise ModelError(f"drag element {numeric.name!r} has beta {beta!r}; it must be > 0 (kg/m)")
        normal = None
        if numeric.data.size == 4:
            normal = tuple(float(c) for c in numeric.data[1:])
            if not all(math.isfinite(c) for c in normal) or abs(math.hypot(*normal) - 1.0) > 1e-9:
                raise ModelError(
                    f"drag element {numeric.name!r} has normal {normal!r}; it must be a unit vector"
                )
        elif numeric.data.size != 1:
            raise ModelError(
                f"drag element {numeric.name!r} holds {numeric.data.size} numbers; 1 or 4 expected"
            )
        drags.append(
            Drag(site=int(site), body=int(model.site_bodyid[site]), beta_kg_per_m=beta, normal=normal)
        )
    return drags
