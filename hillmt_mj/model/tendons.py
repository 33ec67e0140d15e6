"""A unit on a host's own tendon (`attach(tendon=...)`).

MuJoCo computes a fixed or spatial tendon's length and moment arms (sites,
wrapping geoms, pulleys), so a unit on one needs no moment arm of its own:
its actuator acts on the host's tendon, and actuator_length is that
tendon's length. `MjSpec.attach` drops a child's actuator whose tendon the
child lacks, and prefixes the names it keeps: so the unit goes in on a
placeholder tendon of the host under the prefixed name, its actuator is
then turned to the host's tendon, and the placeholder is deleted.
"""

from __future__ import annotations

import warnings

import mujoco

from hillmt_mj.model.files import PREFIX, UNIT_ACTUATOR, ModelError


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


def warn_if_driven(spec: mujoco.MjSpec, name: str, *, besides: str | None = None) -> None:
    """Warn, in one line, where another actuator of the host (not `besides`) already acts on tendon `name`."""
    others = [
        a.name or f"#{i}"
        for i, a in enumerate(spec.actuators)
        if a.trntype == mujoco.mjtTrn.mjTRN_TENDON
        and a.target == name
        and _applies_force(a)
        and (besides is None or a.name != besides)
    ]
    if others:
        warnings.warn(
            f"hillmt_mj: tendon {name!r} is driven already by actuator {others[0]!r}; the unit's force adds"
            " to it",
            stacklevel=4,
        )


def _applies_force(actuator: mujoco.MjsActuator) -> bool:
    """Whether an actuator can apply a force: a gain or a bias."""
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


def attach_on(spec: mujoco.MjSpec, child: mujoco.MjSpec, *, prefix: str, tendon: str, frame) -> None:
    """Attach `child` under `prefix` with its actuator on the host's `tendon`; check it arrived.

    Raises:
        ModelError: the unit's actuator did not survive the attach.
    """
    name = prefix + PREFIX + UNIT_ACTUATOR
    placeholder = spec.add_tendon(name=prefix + PREFIX + "mt")
    try:
        spec.attach(child, prefix=prefix, frame=frame)
        actuator = spec.actuator(name)
        if actuator is None:
            raise ModelError(f"attach dropped the unit's actuator {name!r}")
        actuator.target = tendon
    finally:
        spec.delete(placeholder)
    actuator = spec.actuator(name)
    if actuator is None or actuator.target != tendon:
        raise ModelError(f"the unit's actuator {name!r} is not on tendon {tendon!r}")
