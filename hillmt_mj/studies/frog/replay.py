"""A swim's recorded states replayed: each blade's force and each energy term at every sample.

`frog.simulate` calls `kinematics` on what it recorded; `outputs.budget` adds the terms up.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np


def tissue_energy_J(m: mujoco.MjModel, ten_length) -> float:
    """Elastic energy held in every tendon spring with a dead band (J): 0.5 k (distance outside it)^2."""
    low, high = m.tendon_lengthspring[:, 0], m.tendon_lengthspring[:, 1]
    k = m.tendon_stiffness if m.tendon_stiffness.ndim == 1 else m.tendon_stiffness[:, 0]
    outside = np.maximum(low - ten_length, 0.0) + np.maximum(ten_length - high, 0.0)
    return float(np.sum(0.5 * k * outside * outside))


def push(d: mujoco.MjData, drag, force) -> None:
    """Add a blade's force (N, world frame) at its site to its body's xfrc_applied, as the callback does."""
    d.xfrc_applied[drag.body, :3] += force
    d.xfrc_applied[drag.body, 3:] += np.cross(d.site_xpos[drag.site] - d.xipos[drag.body], force)


def apply_feet(m: mujoco.MjModel, d: mujoco.MjData, forces) -> None:
    """Add each foot's force (N, world, shape (2, 3), left then right) at its web site to qfrc_applied."""
    from hillmt_mj.studies.frog import water

    for site, f in zip(water.foot_sites(m), forces, strict=True):
        mujoco.mj_applyFT(m, d, f, np.zeros(3), d.site_xpos[site], m.site_bodyid[site], d.qfrc_applied)


def tendon_units(m: mujoco.MjModel) -> list:
    """The model's units, whose MT force a replay writes by hand (`finish`).

    Raises:
        ValueError: one has the De Groote law, whose force needs its own solve (the frog has none).
    """
    from hillmt_mj.model import readback

    units = readback.find_units(m)
    for u in units:
        if u.muscle.law != "paper":
            raise ValueError(
                f"replay: unit {u.prefix!r} has the {u.muscle.law} law; only the paper's is replayed"
            )
    return units


def finish(m: mujoco.MjModel, d: mujoco.MjData, units=()) -> None:
    """The rest of mj_forward after the blades' forces are in: actuation, acceleration, constraints.

    `units` (`tendon_units`) get their actuators' bias word in userdata as the
    control callback writes it (`muscle.see_bias_kernel`, minus the SEE force, N),
    from the recorded CE state: with no Controller installed nothing else
    sets it, and the unit would not pull.
    """
    from hillmt_mj.model.files import BIAS_WORD
    from hillmt_mj.physics import muscle

    for u in units:
        d.userdata[u.store_adr + BIAS_WORD] = muscle.see_bias_kernel(
            d.act[u.ce_adr], d.actuator_length[u.actuator], u.mt_rest_length_m, u.muscle.stiffness_N_per_m
        )
    mujoco.mj_fwdActuation(m, d)
    mujoco.mj_fwdAcceleration(m, d)
    mujoco.mj_fwdConstraint(m, d)


@dataclasses.dataclass(frozen=True)
class Replay:
    """What `kinematics` gives per sample (n samples).

    Attributes:
        force: per blade site name, the water's drag on it (N, world frame), shape (n, 3).
        velocity: per blade site, its velocity through the water (m/s), shape (n, 3).
        normal: per blade site, its normal (world frame), shape (n, 3).
        terms: the energy terms of `outputs.budget` (J or W), each shape (n,).
        com_velocity_m_per_s: the frog's centre of mass's velocity (m/s, world), shape (n, 3):
            MuJoCo's subtree velocity of the root body (mj_subtreeVel), the feet's added
            mass taken out (it is water, not frog).
        reaction_force_N: per foot web site, the water's acceleration reaction on it (N,
            world): the applied force less m_a times the site's acceleration (`water`).
    """

    force: dict
    velocity: dict
    normal: dict
    terms: dict
    com_velocity_m_per_s: np.ndarray
    reaction_force_N: dict


def kinematics(m: mujoco.MjModel, qpos, qvel, act, *, applied=None, added_mass_kg: float | None = None):
    """Per sample: every blade's velocity, normal and force, the energy terms of `outputs.budget`.

    Recomputed from the recorded states in a scratch mjData with no control
    callback installed; the blades' forces are put in xfrc_applied by hand (the
    same law), and the units' SEEs pull through their bias callback (a unit is
    inert without it: `control.see`), so that the limits' constraint forces are
    the run's at each step's start.

    Args:
        applied: each foot's force at each sample that `water.AccelerationReaction`
            applied (N, world, shape (n, 2, 3)); None: none (the rigid added mass).
        added_mass_kg: m_a, each foot's added mass in its inertial at the web site
            (default `anatomy.FOOT_ADDED_MASS_KG`): its kinetic energy goes to the
            water's term, not the frog's.

    Returns:
        A `Replay`.
    """
    from hillmt_mj.control import install
    from hillmt_mj.model import readback
    from hillmt_mj.physics import muscle
    from hillmt_mj.studies.frog import anatomy, water

    added = anatomy.FOOT_ADDED_MASS_KG if added_mass_kg is None else added_mass_kg
    d = mujoco.MjData(m)
    drags = readback.find_drags(m)
    n = len(qpos)
    names = [m.site(dr.site).name for dr in drags]
    force = {name: np.empty((n, 3)) for name in names}
    velocity = {name: np.empty((n, 3)) for name in names}
    normal = {name: np.empty((n, 3)) for name in names}  # world frame
    keys = ("kinetic_J", "spring_J", "damping_W", "drag_W", "limit_W", "added_mass_W")
    terms = {k: np.empty(n) for k in keys}
    feet = water.foot_sites(m)
    reaction = {m.site(s).name: np.empty((n, 3)) for s in feet}
    com = np.empty((n, 3))
    root = m.body("frog_torso").id
    res = np.zeros(6)
    stiffness, damping = m.jnt_stiffness, m.dof_damping
    hinge = m.jnt_qposadr
    mv = np.empty(m.nv)
    units = tendon_units(m)
    zero = np.zeros(3)
    with install.open_loop():  # the SEEs' force; no Controller: the blades' is set by hand
        for k in range(n):
            d.qpos[:], d.qvel[:], d.act[:] = qpos[k], qvel[k], act[k]
            d.xfrc_applied[:] = 0.0
            d.qfrc_applied[:] = 0.0
            mujoco.mj_fwdPosition(m, d)
            mujoco.mj_fwdVelocity(m, d)
            drag_power = 0.0
            for dr, name in zip(drags, names, strict=True):
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, dr.site, res, 0)
                v = res[3:].copy()
                n_w = d.site_xmat[dr.site].reshape(3, 3) @ np.asarray(dr.normal)
                along = float(v @ n_w)
                f = float(muscle.drag_force(along, beta_kg_per_m=dr.beta_kg_per_m)) * n_w
                force[name][k], velocity[name][k], normal[name][k] = f, v, n_w
                drag_power -= float(f @ v)
                push(d, dr, f)
            if applied is not None:
                apply_feet(m, d, applied[k])
            finish(m, d, units)
            mujoco.mj_mulM(m, d, mv, d.qvel)
            kinetic = 0.5 * float(d.qvel @ mv)
            water_power = 0.0
            feet_momentum = np.zeros(3)
            for i, site in enumerate(feet):
                name = m.site(site).name
                v = velocity[name][k]
                given = applied[k, i] if applied is not None else zero
                reaction[name][k] = given - added * water.site_acceleration(m, d, site, d.qacc)
                water_power -= float(reaction[name][k] @ v)
                kinetic -= 0.5 * added * float(v @ v)
                feet_momentum += added * v
            mujoco.mj_subtreeVel(m, d)
            mass = float(m.body_subtreemass[root])
            com[k] = (mass * d.subtree_linvel[root] - feet_momentum) / (mass - added * len(feet))
            terms["kinetic_J"][k] = kinetic
            q = d.qpos[hinge] - m.qpos_spring[hinge]
            terms["spring_J"][k] = 0.5 * float(np.sum(stiffness * q * q)) + tissue_energy_J(m, d.ten_length)
            terms["damping_W"][k] = float(np.sum(damping * d.qvel * d.qvel))
            terms["drag_W"][k] = drag_power
            terms["limit_W"][k] = -float(d.qfrc_constraint @ d.qvel)
            terms["added_mass_W"][k] = water_power
    return Replay(force, velocity, normal, terms, com, reaction)
