"""A swim's recorded states replayed: each blade's force and each energy term at every sample.

`frog.simulate` calls `kinematics` on what it recorded; `outputs.budget` adds the terms up.
"""

from __future__ import annotations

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


def tendon_units(m: mujoco.MjModel) -> list:
    """The units that pull through a force actuator (a host's tendon: `hillmt_mj.attach(tendon=...)`).

    Raises:
        ValueError: one has the De Groote law, whose force needs its own solve (the frog has none).
    """
    from hillmt_mj.model import readback

    units = [u for u in readback.find_units(m) if u.force >= 0]
    for u in units:
        if u.muscle.law != "paper":
            raise ValueError(
                f"replay: unit {u.prefix!r} has the {u.muscle.law} law; only the paper's is replayed"
            )
    return units


def finish(m: mujoco.MjModel, d: mujoco.MjData, units=()) -> None:
    """The rest of mj_forward after the blades' forces are in: actuation, acceleration, constraints.

    `units` (`tendon_units`) get their force actuators' ctrl as the control
    callback writes it, minus the SEE force (N), from the recorded CE state:
    with no Controller installed nothing else sets it, and the unit would not pull.
    """
    from hillmt_mj.physics import muscle

    for u in units:
        stretch = d.actuator_length[u.ce] - u.mt_rest_length_m - d.act[u.ce_adr]
        d.ctrl[u.force] = -muscle.see_force(stretch, stiffness_N_per_m=u.muscle.stiffness_N_per_m)
    mujoco.mj_fwdActuation(m, d)
    mujoco.mj_fwdAcceleration(m, d)
    mujoco.mj_fwdConstraint(m, d)


def kinematics(m: mujoco.MjModel, qpos, qvel, act):
    """Per sample: every blade's velocity, normal and force, and the energy terms of `outputs.budget`.

    Recomputed from the recorded states in a scratch mjData with no control
    callback installed; the blades' forces are put in xfrc_applied by hand (the
    same law), and the units' SEEs pull through their bias callback (a unit is
    inert without it: `control.see`), so that the limits' constraint forces are
    the run's at each step's start.
    """
    from hillmt_mj.control import install
    from hillmt_mj.model import readback
    from hillmt_mj.physics import muscle

    d = mujoco.MjData(m)
    drags = readback.find_drags(m)
    n = len(qpos)
    names = [m.site(dr.site).name for dr in drags]
    force = {name: np.empty((n, 3)) for name in names}
    velocity = {name: np.empty((n, 3)) for name in names}
    normal = {name: np.empty((n, 3)) for name in names}  # world frame
    terms = {k: np.empty(n) for k in ("kinetic_J", "spring_J", "damping_W", "drag_W", "limit_W")}
    res = np.zeros(6)
    stiffness, damping = m.jnt_stiffness, m.dof_damping
    hinge = m.jnt_qposadr
    mv = np.empty(m.nv)
    units = tendon_units(m)
    with install.open_loop():  # the SEEs' force; no Controller: the blades' is set by hand
        for k in range(n):
            d.qpos[:], d.qvel[:], d.act[:] = qpos[k], qvel[k], act[k]
            d.xfrc_applied[:] = 0.0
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
            finish(m, d, units)
            mujoco.mj_mulM(m, d, mv, d.qvel)
            terms["kinetic_J"][k] = 0.5 * float(d.qvel @ mv)
            q = d.qpos[hinge] - m.qpos_spring[hinge]
            terms["spring_J"][k] = 0.5 * float(np.sum(stiffness * q * q)) + tissue_energy_J(m, d.ten_length)
            terms["damping_W"][k] = float(np.sum(damping * d.qvel * d.qvel))
            terms["drag_W"][k] = drag_power
            terms["limit_W"][k] = -float(d.qfrc_constraint @ d.qvel)
    return force, velocity, normal, terms
