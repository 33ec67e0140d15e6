"""A unit on a host's own tendon (`attach(tendon=...)`), and the force actuator that carries its MT force.

MuJoCo computes a fixed or spatial tendon's length and moment arms (sites,
wrapping geoms, pulleys), so a unit on one needs no moment arm of its own:
its actuators act on the host's tendon, and actuator_length is that
tendon's length. `MjSpec.attach` drops a child's actuator whose tendon the
child lacks, and prefixes the names it keeps: so the unit goes in on a
placeholder tendon of the host under the prefixed name, its actuators are
then turned to the host's tendon, and the placeholder is deleted.
"""

from __future__ import annotations

import warnings

import mujoco

from hillmt_mj.model.files import FORCE_ACTUATOR, PREFIX, ModelError

#: The unit's actuators (after the prefix and PREFIX), all on its MT tendon.
UNIT_ACTUATORS = ("excitation", "activation", "ce", "ce_work")
#: The force actuator's lower force bound (N): never reached; finite because MuJoCo saves -inf as 0.
_FORCE_FLOOR_N = -1e10


def host_tendon(spec: mujoco.MjSpec, name) -> mujoco.MjsTendon:
    """The host's tendon `name`.

    Raises:
        ModelError: the host has no such tendon (the message names those it has).
    """
    if not isinstance(name, str):
        raise ValueError(f"tendon must be a tendon's name, got {name!r}")
    tendon = spec.tendon(name)
    if tendon is None:
        names = [t.name for t in spec.tendons]
        raise ModelError(
            f"the host has no tendon {name!r} for the unit to act on; its tendons: {names or 'none'}"
        )
    return tendon


def warn_if_driven(spec: mujoco.MjSpec, name: str) -> None:
    """Warn, in one line, where another actuator of the host already acts on tendon `name`."""
    others = [
        a.name or f"#{i}"
        for i, a in enumerate(spec.actuators)
        if a.trntype == mujoco.mjtTrn.mjTRN_TENDON and a.target == name and _applies_force(a)
    ]
    if others:
        warnings.warn(
            f"hillmt_mj: tendon {name!r} is driven already by actuator {others[0]!r}; the unit's force adds"
            " to it",
            stacklevel=4,
        )


def _applies_force(actuator: mujoco.MjsActuator) -> bool:
    """Whether an actuator can apply a force (a gain or a bias): a unit's state actuators do not."""
    return bool(actuator.gainprm[0] != 0.0 or actuator.biastype != mujoco.mjtBias.mjBIAS_NONE)


def length_at_rest(spec: mujoco.MjSpec, name: str) -> float:
    """The host tendon's length at the reference pose qpos0 (m), as MuJoCo computes it.

    Compiles the host as it stands (the unit adds no body, so its tendon's length is the same after).

    Raises:
        ModelError: the host does not compile.
    """
    try:
        model = spec.compile()
    except ValueError as err:
        raise ModelError(f"the host does not compile, so its tendon {name!r} has no length: {err}") from None
    return float(model.tendon_length0[model.tendon(name).id])


def add_force_actuator(child: mujoco.MjSpec) -> None:
    """Make a unit's spec carry its MT force on a force actuator, the CE actuator a state alone.

    The force actuator's bias is user-computed: the Controller's mjcb_act_bias
    returns its ctrl, which the control callback sets to minus the MT force at
    each stage (tension-only through forcerange). With no Controller installed
    MuJoCo's user bias is 0: the unit is inert.
    """
    ce = child.actuator(PREFIX + "ce")
    ce.gainprm[0] = 0.0
    ce.biastype = mujoco.mjtBias.mjBIAS_NONE
    ce.biasprm[:3] = [0.0, 0.0, 0.0]
    ce.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
    force = child.add_actuator(
        name=PREFIX + FORCE_ACTUATOR, target=ce.target, trntype=mujoco.mjtTrn.mjTRN_TENDON
    )
    force.dyntype = mujoco.mjtDyn.mjDYN_NONE
    force.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    force.gainprm[0] = 0.0
    force.biastype = mujoco.mjtBias.mjBIAS_USER
    force.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    force.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    force.forcerange = [_FORCE_FLOOR_N, 0.0]


def unit_actuators(child: mujoco.MjSpec) -> tuple[str, ...]:
    """The unit's actuators' names in its own spec (after PREFIX), its force actuator's if it has one."""
    names = UNIT_ACTUATORS
    if child.actuator(PREFIX + FORCE_ACTUATOR) is not None:
        names += (FORCE_ACTUATOR,)
    return names


def attach_on(spec: mujoco.MjSpec, child: mujoco.MjSpec, *, prefix: str, tendon: str, frame) -> None:
    """Attach `child` under `prefix` with its actuators on the host's `tendon`; check every one arrived.

    Raises:
        ModelError: an actuator of the unit did not survive the attach.
    """
    names = unit_actuators(child)
    placeholder = spec.add_tendon(name=prefix + PREFIX + "mt")
    try:
        spec.attach(child, prefix=prefix, frame=frame)
        for name in names:
            actuator = spec.actuator(prefix + PREFIX + name)
            if actuator is None:
                raise ModelError(f"attach dropped the unit's actuator {prefix + PREFIX + name!r}")
            actuator.target = tendon
    finally:
        spec.delete(placeholder)
    for name in names:
        actuator = spec.actuator(prefix + PREFIX + name)
        if actuator is None or actuator.target != tendon:
            raise ModelError(f"the unit's actuator {prefix + PREFIX + name!r} is not on tendon {tendon!r}")
