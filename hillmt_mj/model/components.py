"""`attach` and `add_drag`: the one way to put a muscle-tendon unit or drag into a spec.

mjcf/hillmt_muscle.xml is the unit alone (one actuator on a fixed tendon
``hillmt_mt``: excitation in, MT force out, activation, CE length and CE work
as its three states); `attach` copies it, or the paper's pulley-and-plate unit
of mjcf/hillmt.xml, into any host spec under a prefix, and gives it its own
words of mjData.userdata (`files.STORE_WORDS`).
"""

from __future__ import annotations

import math
import numbers
import pathlib

import mujoco

from hillmt_mj.model import tendons
from hillmt_mj.model.files import (
    ACTUATOR_ALIAS,
    DRAG_MARK,
    MODEL_XML,
    MT_REST_LENGTH,
    MUSCLE_XML,
    PREFIX,
    UNIT_ACTUATOR,
    ModelError,
    load_spec,
)
from hillmt_mj.model.numerics import apply_muscle, apply_params, params_from_spec, set_numeric
from hillmt_mj.params import Muscle, Params, is_real
from hillmt_mj.physics import unit_law


def attach(
    spec: mujoco.MjSpec,
    *,
    prefix: str,
    params: Params | Muscle | None = None,
    joint: str | tuple[str, ...] | None = None,
    moment_arm_m: float | tuple[float, ...] | None = None,
    tendon: str | None = None,
    frame: mujoco.MjsFrame | mujoco.MjsBody | None = None,
    path: str | pathlib.Path | None = None,
) -> None:
    """Attach a muscle-tendon unit to a host spec, every name under `prefix`.

    The unit keeps its file's names after the prefix. It is one actuator,
    ``prefix + "hillmt_mtu"``, as a MuJoCo muscle is: drive it through its
    ctrl (the excitation, 0 to 1), and read the MT force (N, negative:
    tension) from its actuator_force (inside a Controller's block: outside one
    the unit is inert). Its three states sit in act from its actuator_actadr
    on: activation (1), CE length change (m), CE work (J).
    The host keeps its own options (timestep, integrator); `Controller`
    warns where they lie outside what the unit was validated for.

    Args:
        spec: the host, changed in place.
        prefix: the name prefix of the unit's elements, e.g. "left/".
        params: with joint=None, the paper condition (`Params`); with a
            joint, the muscle's parameters (`Muscle`, or a `Params` whose
            muscle fields are used). Default: the file's numerics.
        joint: None attaches the paper unit: pulley pair, plate and its drag.
            A hinge or slide joint of the host, or a tuple of them (a
            muscle that crosses several joints, e.g. ("knee", "ankle")),
            attaches the muscle alone, its MT tendon spanning those joints:
            the host's bodies are the load.
        moment_arm_m: with a joint, the tendon's moment arm r (m for a hinge;
            1 for a slide), or one per joint: MT length change = -sum r_i
            (q_i - q0_i), and the torque on joint i is F r_i. Positive:
            shortening turns the joint in its positive sense. The SEE is at
            rest (unstretched, not slack) at the host's reference pose
            qpos0, the joints' ``ref``.
        tendon: a fixed or spatial tendon of the host (sites, wrapping geoms)
            to put the muscle alone on, instead of joints: MuJoCo supplies its
            length (the MT length) and its moment arms. Not with joint= or
            moment_arm_m=. A tendon that another actuator drives already gets
            a warning.
        frame: the host frame or body the paper unit is placed at; default:
            the world. Not with a joint: the muscle has no body to place.
        path: the unit's model file; default: mjcf/hillmt.xml, or with a
            joint the muscle-only mjcf/hillmt_muscle.xml.

    Raises:
        ModelError: the prefix is taken, the joint or tendon is not the host's,
            or no fibre length is in equilibrium at qpos0.
        ValueError: a parameter is out of range, frame is given with joint or
            tendon, or tendon with joint or moment_arm_m.
    """
    if not isinstance(spec, mujoco.MjSpec):
        raise ValueError(f"spec must be a mujoco.MjSpec (the host before it is compiled), got {_kind(spec)}")
    if not isinstance(prefix, str):
        raise ValueError(f"prefix must be a string, got {prefix!r}")
    if params is not None and not isinstance(params, (Params, Muscle)):
        raise ValueError(
            f"params must be a hillmt_mj.Params or a hillmt_mj.Muscle, got {_kind(params)}"
            + (f": Params(**{params!r}) or Muscle(**{params!r})" if isinstance(params, dict) else "")
        )
    if spec.numeric(prefix + PREFIX + "f_max") is not None:
        raise ModelError(f"the prefix {prefix!r} is already taken by a muscle-tendon unit of this spec")
    if tendon is not None:
        if joint is not None or moment_arm_m is not None:
            raise ValueError(
                "tendon= goes alone: MuJoCo gives a tendon's length and moment arms, so neither joint= nor"
                " moment_arm_m= goes with it"
            )
        _attach_on_tendon(spec, prefix=prefix, params=params, tendon=tendon, frame=frame, path=path)
        return
    if joint is None:
        if moment_arm_m is not None:
            raise ValueError("moment_arm_m goes with joint=: the paper unit's lever arms come from params")
        if isinstance(params, Muscle):
            raise ValueError("the paper unit needs Params (its load's mass, beta and EMA), not Muscle")
        child = load_spec(path)
        if child.body(PREFIX + "plate") is None or child.numeric(PREFIX + "mass") is None:
            raise ModelError(
                f"model file {str(path or MODEL_XML)!r} holds no paper load (pulley and plate);"
                " a muscle-only file goes with joint="
            )
        params = params if params is not None else params_from_spec(child)
        _check_rest(params.muscle, 0.0, own=True)  # the pulley's tendon: a length change, 0 at rest
        _prepare(child, params.muscle if params.law != "paper" else None)
        apply_params(child, params)
    else:
        muscle = params.muscle if isinstance(params, Params) else params
        child = load_spec(path if path is not None else MUSCLE_XML)
        if child.worldbody.first_body() is not None:
            raise ModelError("with joint=, the unit's model file must hold the muscle alone (no bodies)")
        if frame is not None:
            raise ValueError(
                "frame= goes with the paper unit (joint=None); a unit on joints has no body to place"
            )
        _prepare(child, muscle)
        span, rest = _joint_span(spec, joint=joint, moment_arm_m=moment_arm_m)
        _check_rest(muscle, rest, own=True)
        _span_joints(spec, name=prefix + PREFIX + "mt", span=span)
        # The SEE's rest at the host's reference pose: stretch = L - rest - l_ce.
        set_numeric(child, PREFIX + MT_REST_LENGTH, rest)
    if isinstance(frame, mujoco.MjsBody):
        frame = frame.add_frame()
    make_room(spec, child)
    spec.attach(child, prefix=prefix, frame=frame if frame is not None else spec.worldbody.add_frame())


def _kind(value) -> str:
    """A wrong argument's type, for an error: its class's name (None for None)."""
    return "None" if value is None else type(value).__name__


def attach_in_place(spec: mujoco.MjSpec, *, prefix: str, params: Muscle, actuator: str) -> None:
    """A unit in a host actuator's place (`make_compliant`): its name, index, ctrlrange and tendon kept.

    The unit is attached on the actuator's tendon under `prefix`, and the
    host's actuator then takes the unit actuator's settings (user dynamics
    with three states, no gain, the MT force as its user bias), so that the
    host's layout (nu, names, order) stays; the numeric ``prefix +
    hillmt_actuator_is:`` + its name (`readback.ACTUATOR_ALIAS`) tells
    `readback.find_units` which actuator is the unit's.
    """
    host = spec.actuator(actuator)
    _attach_on_tendon(
        spec, prefix=prefix, params=params, tendon=host.target, frame=None, path=None, besides=actuator
    )
    unit = spec.actuator(prefix + PREFIX + UNIT_ACTUATOR)
    for field in _UNIT_ACTUATOR_FIELDS:
        setattr(host, field, getattr(unit, field))
    # Its ctrlrange, within the [0, 1] a MuJoCo muscle clamps its ctrl to whatever its range.
    limited = host.ctrllimited != mujoco.mjtLimited.mjLIMITED_FALSE and host.ctrlrange[0] < host.ctrlrange[1]
    low, high = (max(host.ctrlrange[0], 0.0), min(host.ctrlrange[1], 1.0)) if limited else (0.0, 1.0)
    host.ctrllimited, host.ctrlrange = mujoco.mjtLimited.mjLIMITED_TRUE, [low, high]
    spec.delete(unit)
    spec.add_numeric(name=prefix + PREFIX + ACTUATOR_ALIAS + actuator, data=[0.0])


#: What makes an actuator a unit's (mjcf/hillmt_muscle.xml), besides its name, ctrlrange and tendon.
_UNIT_ACTUATOR_FIELDS = (
    "dyntype",
    "actdim",
    "dynprm",
    "gaintype",
    "gainprm",
    "biastype",
    "biasprm",
    "actlimited",
    "actearly",
    "forcelimited",
    "forcerange",
    "gear",
)


def _attach_on_tendon(spec, *, prefix: str, params, tendon: str, frame, path, besides=None) -> None:
    """`attach(tendon=...)`: the muscle alone on a host's tendon, every check before any change.

    `besides`: a host actuator on that tendon not to warn about (the one `attach_in_place` replaces).
    """
    if frame is not None:
        raise ValueError(
            "frame= goes with the paper unit (joint=None); a unit on a tendon has no body to place"
        )
    if isinstance(params, Params):
        params = params.muscle
    tendons.host_tendon(spec, tendon)
    child = load_spec(path if path is not None else MUSCLE_XML)
    if child.worldbody.first_body() is not None:
        raise ModelError("with tendon=, the unit's model file must hold the muscle alone (no bodies)")
    _prepare(child, params)
    if params is not None and params.mt_length_at_rest_m is not None:
        raise ValueError(
            "mt_length_at_rest_m goes with joint= or the paper's load: a host's tendon has its own length"
        )
    rest = tendons.length_at_rest(spec, tendon)
    _check_rest(params, rest, own=False)
    set_numeric(child, PREFIX + MT_REST_LENGTH, rest)
    tendons.warn_if_driven(spec, tendon, besides=besides)
    make_room(spec, child)
    tendons.attach_on(spec, child, prefix=prefix, tendon=tendon, frame=spec.worldbody.add_frame())


def _prepare(child: mujoco.MjSpec, muscle: Muscle | None) -> None:
    """Write a muscle into the unit's spec."""
    if muscle is not None:
        apply_muscle(child, muscle)


def make_room(spec: mujoco.MjSpec, child: mujoco.MjSpec) -> None:
    """Move the words of userdata of `child`'s units, about to be attached to `spec`, past the host's.

    Each unit actuator's dynprm[0] (where its `files.STORE_WORDS` words start)
    grows by the host's nuserdata, and the host's grows by the child's. The
    child's is set to the same, since `MjSpec.attach` keeps the host's and
    warns about a child's that differs.
    """
    first = int(spec.nuserdata)
    for actuator in child.actuators:
        if _is_unit_actuator(actuator):
            actuator.dynprm[0] += first
    spec.nuserdata = child.nuserdata = first + int(child.nuserdata)


def _is_unit_actuator(actuator: mujoco.MjsActuator) -> bool:
    """Whether a spec's actuator is a unit's: user dynamics with three states and a user bias."""
    return (
        actuator.dyntype == mujoco.mjtDyn.mjDYN_USER
        and actuator.actdim == 3
        and actuator.biastype == mujoco.mjtBias.mjBIAS_USER
    )


def _check_rest(muscle: Muscle | None, tendon_length_m: float, *, own: bool) -> None:
    """Refuse a unit with a slack length that has no force equilibrium at qpos0 (`unit_law.at_rest`)."""
    if muscle is not None and muscle.lengths_given:
        unit_law.at_rest(muscle, tendon_length_m, own_tendon=own)  # raises NoEquilibriumError, a ValueError


def _span_joints(spec: mujoco.MjSpec, *, name: str, span) -> None:
    """Add the fixed MT tendon over host joints (`_joint_span`), before the unit that uses it.

    It goes in first, in the host, because `MjSpec.attach` drops actuators
    whose tendon the attached spec itself lacks.
    """
    tendon = spec.add_tendon(name=name)
    for j, r in span:
        tendon.wrap_joint(j, -float(r))


def _joint_span(spec: mujoco.MjSpec, *, joint, moment_arm_m) -> tuple[list, float]:
    """The (joint, moment arm) pairs a unit spans, checked, and its rest length (m); the spec unchanged.

    The rest length is the tendon's length at the reference pose, sum -r_i
    ref_i (ref in radians for a hinge, as MuJoCo converts it).
    """
    joints = (joint,) if isinstance(joint, str) else tuple(joint)
    # One number for one joint, NaN and infinity included: they are refused below as not finite.
    one = isinstance(moment_arm_m, numbers.Real) and not isinstance(moment_arm_m, bool)
    arms = (moment_arm_m,) if one else moment_arm_m
    if not joints or not all(isinstance(j, str) for j in joints):
        raise ValueError(f"joint must be a joint's name or a tuple of names, got {joint!r}")
    if not isinstance(arms, (tuple, list)) or len(arms) != len(joints):
        raise ValueError(
            f"moment_arm_m must give one moment arm (m) per joint of {joints!r}, got {moment_arm_m!r}"
        )
    if len(set(joints)) != len(joints):
        raise ValueError(f"joint names a joint twice: {joints!r}")
    span = []
    rest = 0.0
    for j, r in zip(joints, arms, strict=True):
        host_joint = spec.joint(j)
        if host_joint is None:
            raise ModelError(f"the host has no joint {j!r} for the unit to span")
        if host_joint.type not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            raise ModelError(
                f"joint {j!r} is not a hinge or a slide; a unit spans degrees of freedom of those"
            )
        if not is_real(r) or r == 0:
            raise ValueError(f"moment_arm_m must be finite, nonzero numbers (m), got {moment_arm_m!r}")
        ref = float(host_joint.ref)
        if host_joint.type == mujoco.mjtJoint.mjJNT_HINGE and spec.compiler.degree:
            ref = math.radians(ref)
        span.append((j, r))
        rest += -float(r) * ref
    return span, rest


def add_drag(
    spec: mujoco.MjSpec,
    *,
    site: str,
    beta_kg_per_m: float,
    normal: tuple[float, float, float] | None = None,
) -> None:
    """Put quadratic drag on a site of a spec: F = -beta |v| v, or a blade element along a normal.

    v is the site's velocity in the world frame: the fluid is still, and the
    drag is right under any rotation, mirroring or motion of the bodies
    above it. With `normal`, the element is a flat blade (a foot's web, a
    fin): only the velocity along its normal n (a direction in the site's
    frame, turned with it) meets resistance, F = -beta |v.n| (v.n) n; edge-on
    it feels none. `engine.Controller` applies it through xfrc_applied: the force
    at the site, i.e. that force and its moment about the body's centre of
    mass. The element is stored as a numeric, so it survives `attach`.

    Args:
        spec: the model, changed in place.
        site: the site's name.
        beta_kg_per_m: beta = Cd rho A / 2 (kg/m), > 0.
        normal: the blade's normal in the site's frame (any length > 0);
            default None: the same drag in every direction.

    Raises:
        ModelError: no such site, or it has drag already.
        ValueError: beta is not a finite number > 0, or the normal is not a
            finite nonzero 3-vector.
    """
    if spec.site(site) is None:
        raise ModelError(f"the spec has no site {site!r} to put drag on")
    if not is_real(beta_kg_per_m) or beta_kg_per_m <= 0:
        raise ValueError(f"beta_kg_per_m must be a finite number > 0, got {beta_kg_per_m!r}")
    if spec.numeric(DRAG_MARK + site) is not None:
        raise ModelError(f"site {site!r} has drag already")
    data = [float(beta_kg_per_m)]
    if normal is not None:
        n = [float(c) for c in normal] if len(normal) == 3 and all(is_real(c) for c in normal) else None
        norm = math.sqrt(sum(c * c for c in n)) if n else 0.0
        if not norm > 0.0:
            raise ValueError(f"normal must be a finite nonzero 3-vector, got {normal!r}")
        data += [c / norm for c in n]
    spec.add_numeric(name=DRAG_MARK + site, data=data)
