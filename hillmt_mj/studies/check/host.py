"""A unit on a user's own single hinge, checked against the reference at the equivalent paper condition.

A hinge of inertia I (about its axis, armature included) carrying one unit at
moment arm r and one drag site of β at radius R from the axis is the paper's
pulley and plate: θ'' I = r F - β R³ θ'|θ'|, which is the paper's
m x'' = (r/R) F - β x'|x'| with x = R θ, m = I / R² and EMA = r / R. So the
unit's run can be scored against the scipy reference of that condition.

What cannot be checked: a model with more than one degree of freedom (a
free-floating frog, a two-joint limb: the load is then not one inertia and
one drag), gravity, joint springs, damping or other forces on the hinge, or
more than one unit or drag site. `equivalent` refuses those.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hillmt_mj.control.callback import Controller
from hillmt_mj.model.readback import find_drags, find_units
from hillmt_mj.params import Params
from hillmt_mj.sim import integrate, mjstep
from hillmt_mj.sim.metrics import AGREEMENT_RTOL
from hillmt_mj.sim.states import States, domain_error, excitation
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.check.compare import SCORED, Comparison, describe, score_pair, worst_of


@dataclasses.dataclass(frozen=True)
class Hinge:
    """What `equivalent` reads from a host: the paper condition and how the hinge maps onto it.

    Attributes:
        params: the equivalent paper condition.
        qpos_adr, dof_adr: the hinge's qpos and dof addresses.
        moment_arm_m: signed dL_MT/dθ (m); negative when the unit shortens as θ grows.
        radius_m: the drag site's distance from the axis, R (m).
    """

    params: Params
    qpos_adr: int
    dof_adr: int
    moment_arm_m: float
    radius_m: float


def equivalent(model: mujoco.MjModel, clock: Params | None = None) -> Hinge:
    """The paper condition a single-hinge host is, with clock's excitation timing.

    Raises:
        ValueError: the host is not one hinge with one unit and one drag site
            and nothing else acting on it (the module's docstring).
    """
    clock = clock or Params()
    units, drags = find_units(model), find_drags(model)
    if model.nv != 1 or model.njnt != 1 or model.jnt_type[0] != mujoco.mjtJoint.mjJNT_HINGE:
        raise ValueError(
            f"only a model of one hinge can be checked against the paper's ODE; this one has {model.nv}"
            " degrees of freedom (a free or multi-joint body is not one inertia and one drag): check its"
            " unit on its recorded MT length, assert_unit_matches_reference(model, data_or_recording, prefix)"
        )
    if len(units) != 1 or len(drags) != 1:
        raise ValueError(f"need one unit and one drag site on the hinge, found {len(units)} and {len(drags)}")
    start, n = model.tendon_adr[units[0].tendon], model.tendon_num[units[0].tendon]
    if n != 1 or model.wrap_type[start] != mujoco.mjtWrap.mjWRAP_JOINT:
        raise ValueError(
            "the unit's tendon is not a constant moment arm on the hinge (a spatial tendon's changes with the"
            " pose): check it on its recorded MT length, assert_unit_matches_reference(model, data, prefix)"
        )
    if np.any(model.opt.gravity != 0.0) or model.jnt_stiffness[0] != 0.0 or model.dof_damping[0] != 0.0:
        raise ValueError("the paper's load has no gravity, joint spring or damping: set them to zero")
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    full = np.zeros((1, 1))
    mujoco.mj_fullM(model, d, full)
    unit = units[0]
    arm_m = float(np.asarray(d.ten_J).reshape(model.ntendon, model.nv)[unit.tendon, 0])
    axis = d.xaxis[0] / np.linalg.norm(d.xaxis[0])
    offset = d.site_xpos[drags[0].site] - d.xanchor[0]
    radius_m = float(np.linalg.norm(offset - np.dot(offset, axis) * axis))
    if arm_m == 0.0 or radius_m == 0.0:
        raise ValueError("the unit's moment arm and the drag site's radius must both be nonzero")
    muscle = dataclasses.asdict(unit.muscle)
    timing = {k: getattr(clock, k) for k in ("onset_s", "duration_s", "t_end_s")}
    params = Params(
        **muscle,
        **timing,
        mass_kg=float(full[0, 0]) / radius_m**2,
        beta_kg_per_m=drags[0].beta_kg_per_m,
        in_lever_m=abs(arm_m),
        ema=abs(arm_m) / radius_m,
    )
    return Hinge(params, int(model.jnt_qposadr[0]), int(model.jnt_dofadr[0]), arm_m, radius_m)


def check_hinge(
    model: mujoco.MjModel, *, clock: Params | None = None, tolerance: float = AGREEMENT_RTOL
) -> Comparison:
    """Run the host under the paper's burst and score it against the reference at its equivalent condition."""
    hinge = equivalent(model, clock)
    p = hinge.params
    d = mujoco.MjData(model)
    qpos, qvel, act = mjstep.record(model, d, Controller(model), clock=p)
    (unit,) = find_units(model)
    theta = qpos[:, hinge.qpos_adr] - model.qpos0[hinge.qpos_adr]
    omega = qvel[:, hinge.dof_adr]
    toward = -np.sign(hinge.moment_arm_m)  # the plate's x grows as the MT shortens
    t = np.arange(len(theta)) * model.opt.timestep
    mine = States(
        params=p,
        time_s=t,
        excitation=excitation(p, t),
        activation=act[:, unit.activation_adr],
        ce_length_m=act[:, unit.ce_adr],
        mt_length_m=hinge.moment_arm_m * theta,
        mt_velocity_m_per_s=hinge.moment_arm_m * omega,
        load_position_m=toward * hinge.radius_m * theta,
        load_velocity_m_per_s=toward * hinge.radius_m * omega,
        engine="mujoco",
        timestep_s=model.opt.timestep,
        ce_work_J=act[:, unit.work_adr] if unit.work_adr >= 0 else None,
    )
    (truth,) = integrate.simulate([p], integrator="reference", timestep_s=model.opt.timestep)
    row = {"run": 0, "condition": describe(p), "params": p}
    problem = domain_error(mine) or domain_error(truth)
    if problem:
        raise ValueError(f"the run left the model's domain: {problem}")
    score_pair(row, derive(mine), derive(truth), tolerance)
    return Comparison(
        rows=[row],
        worst=worst_of([row], SCORED),
        tolerance=tolerance,
        timestep_s=model.opt.timestep,
        timestep_choice="the host's",
    )
