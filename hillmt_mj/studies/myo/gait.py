"""The validation's motion: a gait-like cycle of myoLeg's hips, knees and ankles, and each tendon's MT length.

Each leg's hip flexion, knee and ankle angles follow two harmonics of a
GAIT_PERIOD_S cycle (`JOINT_HARMONICS`, in the joints' own signs: hip and
knee flexion and ankle dorsiflexion positive), the left leg half a cycle
behind the right. The motion fades in over RAMP_S with the quintic smooth
step S, q(t) = q(0) + S(t / RAMP_S) (q_gait(t) - q(0)), so that it starts at
rest, where both sides of the validation start in equilibrium. Every other
joint stays at qpos0 but the knee's coupled joints (the patella and the
knee's translations and rotations), which follow the knee angle by their
joint equalities' polynomials, as MuJoCo's constraints would hold them.

`record` poses the leg at each time and reads every muscle's tendon: its
length (the MT length, m) and its lengthening speed (m/s), MuJoCo's own
(`mj_fwdPosition`, `mj_fwdVelocity`): no integration, so the recorded
trajectory is the path's exactly.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

#: The gait cycle (s) and the fade-in before it (s): the run is RAMP_S + GAIT_PERIOD_S long.
GAIT_PERIOD_S = 1.0
RAMP_S = 0.2
T_END_S = RAMP_S + GAIT_PERIOD_S
#: Each driven joint's angle (rad), mean + sum a_k cos(2 pi k t / T - phase_k): (mean, ((a_k, phase_k), ...)),
#: shaped after a walking cycle's hip (-10 to 30 degrees), knee (5 to 60) and ankle (-20 to 10 degrees).
JOINT_HARMONICS = {
    "hip_flexion": (math.radians(10.0), ((math.radians(20.0), 0.0), (math.radians(3.0), 0.5))),
    "knee_angle": (math.radians(32.0), ((math.radians(22.0), 2.4), (math.radians(7.0), 1.0))),
    "ankle_angle": (math.radians(-4.0), ((math.radians(11.0), 1.2), (math.radians(5.0), 2.8))),
}
#: Each leg's suffix and its phase lag (in cycles).
LEGS = (("_r", 0.0), ("_l", 0.5))


def _smoothstep(x):
    """S(x) = 10x^3 - 15x^4 + 6x^5 on [0, 1], its derivative: (S, S')."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x * x), 30.0 * x * x * (1.0 - x) ** 2


def _gait(name: str, lag: float, t_s):
    """q_gait(t) and q_gait'(t) (rad, rad/s) of one joint."""
    mean, harmonics = JOINT_HARMONICS[name]
    w = 2.0 * math.pi / GAIT_PERIOD_S
    q, dq = np.full_like(t_s, mean), np.zeros_like(t_s)
    for k, (a, phase) in enumerate(harmonics, start=1):
        arg = k * w * (t_s - lag * GAIT_PERIOD_S) - phase
        q = q + a * np.cos(arg)
        dq = dq - a * k * w * np.sin(arg)
    return q, dq


def joint_angles(t_s) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each driven joint's angle and speed (rad, rad/s) at times t_s (s): name -> (q, q')."""
    t_s = np.asarray(t_s, dtype=float)
    s, ds = _smoothstep(t_s / RAMP_S)
    out = {}
    for suffix, lag in LEGS:
        for name in JOINT_HARMONICS:
            q, dq = _gait(name, lag, t_s)
            q0 = _gait(name, lag, np.zeros(1))[0][0]
            out[name + suffix] = (q0 + s * (q - q0), ds / RAMP_S * (q - q0) + s * dq)
    return out


def _couplings(model: mujoco.MjModel):
    """The joint equalities q1 = q1_0 + poly(q2 - q2_0).

    Returns:
        A list of (qpos address 1, dof address 1, qpos address 2, dof address 2, polynomial coefficients).
    """
    rows = []
    for i in range(model.neq):
        if model.eq_type[i] != mujoco.mjtEq.mjEQ_JOINT or not model.eq_active0[i]:
            continue
        j1, j2 = int(model.eq_obj1id[i]), int(model.eq_obj2id[i])
        rows.append(
            (model.jnt_qposadr[j1], model.jnt_dofadr[j1], model.jnt_qposadr[j2], model.jnt_dofadr[j2])
            + (np.array(model.eq_data[i, :5]),)
        )
    return rows


def pose(model: mujoco.MjModel, angles: dict[str, tuple[float, float]]) -> tuple[np.ndarray, np.ndarray]:
    """qpos and qvel with the driven joints at their angles and the coupled joints on their equalities."""
    qpos, qvel = model.qpos0.copy(), np.zeros(model.nv)
    for name, (q, dq) in angles.items():
        joint = model.joint(name)
        lo, hi = model.jnt_range[joint.id]
        if model.jnt_limited[joint.id] and not lo <= q <= hi:
            raise ValueError(f"the gait puts {name} at {q:.4g} rad, outside its range [{lo:.4g}, {hi:.4g}]")
        qpos[joint.qposadr[0]], qvel[joint.dofadr[0]] = q, dq
    for q1, d1, q2, d2, c in _couplings(model):
        x = qpos[q2] - model.qpos0[q2]
        qpos[q1] = model.qpos0[q1] + c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * c[4])))
        qvel[d1] = (c[1] + x * (2.0 * c[2] + x * (3.0 * c[3] + x * 4.0 * c[4]))) * qvel[d2]
    return qpos, qvel


def record(model: mujoco.MjModel, actuators, t_s) -> tuple[np.ndarray, np.ndarray]:
    """Each actuator's tendon length (m) and lengthening speed (m/s) over the gait at times t_s (s).

    Returns:
        (lengths, speeds), each of shape (len(t_s), len(actuators)).
    """
    data = mujoco.MjData(model)
    tendons = [int(model.actuator_trnid[model.actuator(name).id, 0]) for name in actuators]
    angles = joint_angles(t_s)
    lengths, speeds = np.empty((len(t_s), len(tendons))), np.empty((len(t_s), len(tendons)))
    for k in range(len(t_s)):
        data.qpos[:], data.qvel[:] = pose(model, {n: (q[k], dq[k]) for n, (q, dq) in angles.items()})
        mujoco.mj_fwdPosition(model, data)
        mujoco.mj_fwdVelocity(model, data)
        lengths[k], speeds[k] = data.ten_length[tendons], data.ten_velocity[tendons]
    return lengths, speeds
