"""`equilibrate`: every unit's fibre (CE) put in force balance at the data's pose and activation.

OpenSim's `equilibrateMuscles` for MuJoCo. A unit is attached in balance at
qpos0 with no activation; a host that resets to a keyframe or a random pose,
or whose `mj_resetData` zeroes `act`, starts its units out of balance, and
their tendons ring or go slack in the first steps. `equilibrate` sets each
unit's fibre state so that its law's rate is zero at the data's MT length and
activation: the static balance, the fibre not moving.

Why the static balance (zero fibre velocity): it is the one state in which the
tendon is held, its length and force constant, while the MT length is held
(qvel = 0, a pose held still, a keyframe, `mj_resetData`): any other fibre
velocity would stretch or slacken the tendon at once. With the joints moving
(qvel != 0) it is still the static balance at the pose, not one whose fibre
takes the MT's velocity: the fibre follows the motion from the next step on.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np

from hillmt_mj.model import readback
from hillmt_mj.physics import degroote, unit_law, unit_step

#: Bisection steps of the paper law's balance (its bracket halves to rounding well before this).
_BISECTIONS = 200


def equilibrate(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Set every unit's fibre (CE) state in force balance at data's qpos and activation, in data.act.

    Call it after `mj_resetData`, `mj_resetDataKeyframe`, or setting a pose
    and each unit's activation (`set_unit_state`). The MT length is MuJoCo's
    at data.qpos (`mj_fwdPosition` is run here); the activation is each
    unit's own state in data.act (held at 0 it is the De Groote law's floor,
    `Muscle.min_activation`). The fibre is set where the law's rate is zero:
    the De Groote law's tendon force equals the fibre's isometric force,
    a f_L + f_PE (along the pennation), at its length; the paper law's SEE
    force equals the CE's isometric a F_max (its capacity scale included).
    Only the fibre states are written: qpos, qvel and the activations stay.

    A unit whose MT is too short for any balance (its tendon slack even with
    the shortest fibre) gets the shortest fibre, and one warning line names
    those units.

    Args:
        model: the compiled model with its units.
        data: its data, changed in place (data.act's fibre states).
    """
    mujoco.mj_fwdPosition(model, data)
    slack = []
    for unit in readback.find_units(model):
        activation = float(data.act[unit.activation_adr])
        length = float(data.actuator_length[unit.actuator])
        if unit.muscle.law == "degroote2016":
            state, balanced = _degroote_state(unit, activation, length + unit.mt_offset_m)
        else:
            state, balanced = _paper_state(unit, activation, length, float(data.act[unit.work_adr]))
        data.act[unit.ce_adr] = state
        if not balanced:
            slack.append(unit.prefix)
    if slack:
        warnings.warn(
            f"hillmt_mj: equilibrate: no force balance for {len(slack)} unit(s), their tendon slack even with"
            f" the shortest fibre at this pose; set to it: {', '.join(slack)}",
            stacklevel=2,
        )


def _degroote_state(unit: readback.Unit, activation: float, mt_length_m: float) -> tuple[float, bool]:
    """The De Groote unit's fibre change at its balance (m), and whether it has one."""
    m = unit.muscle
    try:
        fiber = unit_law.rest_fiber_length(m, mt_length_m, activation=activation)
        return fiber - unit.fiber_length0_m, True
    except unit_law.NoEquilibriumError:
        l_opt, alpha = m.optimal_fiber_length_m, m.pennation_at_optimal_rad
        shortest = max(degroote.MIN_FIBER_LENGTH_NORM * l_opt, l_opt * np.sin(alpha) * (1.0 + 1e-9))
        return shortest - unit.fiber_length0_m, False


def _paper_state(
    unit: readback.Unit, activation: float, length_m: float, work_J: float
) -> tuple[float, bool]:
    """The paper unit's CE length change at its balance (m): SEE force = the CE's isometric force."""
    m = unit.muscle
    at_slack = length_m - unit.mt_rest_length_m  # the state that leaves the SEE at its slack length
    if not activation > 0.0:
        return at_slack, True  # no active force, no passive: the SEE slack, as at the unit's rest
    p = np.array(
        unit_step.block(
            m,
            mt_rest_length_m=unit.mt_rest_length_m,
            u_lo=-np.inf,
            u_hi=np.inf,
            fiber_length0_m=unit.fiber_length0_m,
            mt_offset_m=unit.mt_offset_m,
        ),  # fmt: skip
        dtype=float,
    )

    def rate(state):
        return unit_step.fiber_velocity_kernel(0, p, state, activation, length_m, work_J)[0]

    # Past the CE's largest isometric force the SEE lengthens it; at slack the CE shortens.
    hi = at_slack
    lo = at_slack - 2.0 * max(activation, 1.0) * m.f_max_N / m.stiffness_N_per_m
    if not (rate(lo) > 0.0 > rate(hi)):
        return at_slack, True
    return unit_law.bisect_falling(rate, lo, hi, iterations=_BISECTIONS), True
