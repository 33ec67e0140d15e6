"""The feet's acceleration reaction (hillmt_mj/studies/frog/water.py) and the centre of mass's speed.

Hand values on real MuJoCo: a plate carrying m_a accelerates at F / (m0 + m_a)
along its web's normal and at F / m0 across it, and at F / m0 along it too
when F slows it (its water left in the wake); the lagged feedback's gain
is below 1 where it is applied and above 1 where the explicit force would
be; the frog's centre of mass moves at the torso's speed when nothing else
moves, and at the mass-weighted mean of its bodies' (the water left out)
when a leg does.
"""

import dataclasses

import mujoco
import numpy as np
import pytest

from hillmt_mj.studies.frog import anatomy, frog, replay, strokes, water

M0_KG, MA_KG, F_N = 0.525e-3, 2.475e-3, 1e-3

PLATES = """<mujoco><compiler angle="radian"/>
<option timestep="1e-4" integrator="RK4" gravity="0 0 0"/><worldbody>
  <body name="left"><joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>
    <inertial pos="0 0 0" mass="{m}" diaginertia="1e-9 1e-9 1e-9"/>
    <site name="frog_left_foot_drag" euler="0 0 {turn}"/></body>
  <body name="right" pos="0 0.1 0"><joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0"/>
    <inertial pos="0 0 0" mass="{m}" diaginertia="1e-9 1e-9 1e-9"/>
    <site name="frog_right_foot_drag" euler="0 0 {turn}"/></body>
</worldbody></mujoco>"""


def _pushed(turn_rad: float, force, velocity=(0.0, 0.0)) -> np.ndarray:
    """Two plates carrying m_a at their sites, moving at `velocity` (m/s) and pushed by `force` (N),
    after 50 RK4 steps: the left's qacc."""
    m = mujoco.MjModel.from_xml_string(PLATES.format(m=M0_KG + MA_KG, turn=turn_rad))
    d = mujoco.MjData(m)
    d.qvel[:] = np.tile(velocity, 2)
    d.xfrc_applied[1:3, :3] = force
    reaction = water.AccelerationReaction(m, added_mass_kg=MA_KG)
    mujoco.set_mjcb_control(reaction)
    try:
        for _ in range(50):
            mujoco.mj_step(m, d)
    finally:
        mujoco.set_mjcb_control(None)
    return d.qacc[:2].copy()


def test_a_plate_carries_its_added_mass_along_its_normal_and_none_across_it():
    # The web's normal is the site's local y: here world y.
    assert _pushed(0.0, [0.0, F_N, 0.0]) == pytest.approx([0.0, F_N / (M0_KG + MA_KG)], abs=1e-9)
    assert _pushed(0.0, [F_N, 0.0, 0.0]) == pytest.approx([F_N / M0_KG, 0.0], abs=1e-9)


def test_a_plate_slowing_along_its_normal_leaves_its_water_in_the_wake():
    # Moving along its normal at 0.1 m/s (still forward after the 5 ms): pushed on, it speeds up
    # its water too, F / (m0 + m_a); held back, the water goes on without it, F / m0.
    assert _pushed(0.0, [0.0, F_N, 0.0], (0.0, 0.1)) == pytest.approx([0.0, F_N / (M0_KG + MA_KG)], abs=1e-9)
    assert _pushed(0.0, [0.0, -F_N, 0.0], (0.0, 0.1)) == pytest.approx([0.0, -F_N / M0_KG], abs=1e-9)
    assert _pushed(0.0, [0.0, F_N, 0.0], (0.0, -0.1)) == pytest.approx([0.0, F_N / M0_KG], abs=1e-9)


def test_a_turned_plate_splits_a_push_into_its_normal_and_its_plane():
    turn = np.pi / 6
    n, t = np.array([-np.sin(turn), np.cos(turn)]), np.array([np.cos(turn), np.sin(turn)])
    expected = (F_N * n[0]) / (M0_KG + MA_KG) * n + (F_N * t[0]) / M0_KG * t
    assert _pushed(turn, [F_N, 0.0, 0.0]) == pytest.approx(expected, rel=1e-9)


def test_without_the_callback_the_plate_is_the_rigid_3_g_in_every_direction():
    m = mujoco.MjModel.from_xml_string(PLATES.format(m=M0_KG + MA_KG, turn=0.0))
    d = mujoco.MjData(m)
    d.xfrc_applied[1:3, :3] = [F_N, 0.0, 0.0]
    mujoco.mj_forward(m, d)
    assert d.qacc[0] == pytest.approx(F_N / (M0_KG + MA_KG), rel=1e-12)


def test_the_reaction_is_stable_as_applied_and_the_explicit_force_would_not_be():
    m = frog.build(frog.Frog())
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    gains = water.feedback_gains(m, d, added_mass_kg=anatomy.FOOT_ADDED_MASS_KG)
    assert gains["rigid_minus_tangential"] < 1.0 < gains["explicit"], gains
    assert gains["rigid_minus_all"] < 1.0, gains


def _held_frog(qvel_by_joint: dict):
    """The free frog in its start pose with hand-made joint velocities: (model, qpos, qvel), one sample."""
    m = frog.build(frog.Frog())
    qvel = np.zeros((1, m.nv))
    for name, v in qvel_by_joint.items():
        qvel[0, m.joint(name).dofadr[0]] = v
    return m, m.qpos0[None, :].copy(), qvel


def test_the_centre_of_mass_moves_with_the_torso_when_nothing_else_moves():
    m, qpos, qvel = _held_frog({"frog_x": 0.3})
    out = replay.kinematics(m, qpos, qvel, np.zeros((1, m.na)))
    assert out.com_velocity_m_per_s[0] == pytest.approx([0.3, 0.0, 0.0], abs=1e-12)


def _frog_com(m, qpos) -> np.ndarray:
    """The frog's centre of mass (m): every body's mass at its centre, the feet's added mass out."""
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    moment = (m.body_mass[:, None] * d.xipos).sum(axis=0)
    for site in water.foot_sites(m):
        moment -= anatomy.FOOT_ADDED_MASS_KG * d.site_xpos[site]
    return moment / (m.body_mass.sum() - 2 * anatomy.FOOT_ADDED_MASS_KG)


def test_the_centre_of_mass_velocity_is_the_rate_of_the_frogs_own_centre_of_mass():
    joints = ("frog_left_hip", "frog_right_hip", "frog_left_knee", "frog_right_knee")
    m, qpos, qvel = _held_frog({**dict.fromkeys(joints, 10.0), "frog_x": 0.1})
    out = replay.kinematics(m, qpos, qvel, np.zeros((1, m.na)))
    h = 1e-7
    forward = np.array(qpos[0])
    mujoco.mj_integratePos(m, forward, qvel[0], h)
    backward = np.array(qpos[0])
    mujoco.mj_integratePos(m, backward, qvel[0], -h)
    rate = (_frog_com(m, forward) - _frog_com(m, backward)) / (2 * h)
    assert out.com_velocity_m_per_s[0] == pytest.approx(rate, rel=1e-6, abs=1e-9)
    assert abs(rate[0] - 0.1) > 1e-2  # the legs move it: not the torso's speed


def test_the_swims_trace_and_strokes_carry_the_centre_of_mass_speed():
    swim = frog.simulate(frog.Frog(strokes=1, period_s=0.3))
    com = strokes.com_speed_m_per_s(swim)
    assert com.shape == swim.time_s.shape and np.isfinite(com).all()
    (stroke,) = strokes.power_strokes(swim)
    k = np.searchsorted(swim.time_s, stroke["peak_speed_s"])
    assert stroke["peak_speed_m_per_s"] == com[k]
    with pytest.raises(ValueError, match="centre-of-mass"):
        strokes.com_speed_m_per_s(dataclasses.replace(swim, com_velocity_m_per_s=None))


def test_the_recovery_impulses_are_the_frogs_momentum_change_over_the_rise():
    # Along the heading only the water pushes the frog (the mirror plane is frictionless, its
    # normal across): the impulses over the rise are the frog's momentum change, its own 30 g at
    # the centre of mass's speed and the torso's added mass (its slide's armature) at the torso's.
    swim = frog.simulate(frog.Frog(strokes=2, period_s=0.3))
    stroke = strokes.power_strokes(swim)[1]
    t, com, torso = swim.time_s, strokes.com_speed_m_per_s(swim), strokes.body_speed_m_per_s(swim)
    first, last = np.searchsorted(t, [stroke["peak_speed_s"] - 1e-9, 0.6 - 1e-9])
    rise = com[first : last + 1] - np.minimum.accumulate(com[first : last + 1])
    j = first + int(np.argmax(rise))
    i = first + int(np.argmin(com[first : j + 1]))
    assert com[j] - com[i] == pytest.approx(stroke["recovery_speed_rise_m_per_s"], rel=1e-12)
    armature = float(swim.model.dof_armature[swim.model.joint("frog_x").dofadr[0]])
    momentum = 0.030 * (com[j] - com[i]) + armature * (torso[j] - torso[i])
    impulses = sum(
        stroke[f"recovery_{part}_impulse_N_s"] for part in ("feet_drag", "feet_added_mass", "other_drag")
    )
    assert impulses == pytest.approx(momentum, rel=0.02)
