"""The feet's acceleration reaction (hillmt_mj/studies/frog/water.py), the centre of mass's speed,
the stroke's window and the frog's momentum.

Hand values on real MuJoCo: a plate of its own mass m0, its water's m_a applied
as -m_a (a . n) n (`water.ImplicitReaction`), accelerates at F / (m0 + m_a)
along its web's normal and at F / m0 across it (the reaction then exactly 0),
and with the wake rule at F / m0 along it too when F slows it; the reaction
solved in each evaluation is -m_a (a . n) for the acceleration MuJoCo then
computes, with and without a constraint answering; the explicit, lagged force
would be a feedback of gain past 1 at the frog's feet; the centre of mass's
velocity is a hand-computed one on a two-body model; Richards 2008's stroke
window on a synthetic trace; and the water's impulses are the frog's momentum.
"""

import dataclasses

import mujoco
import numpy as np
import pytest

from hillmt_mj.studies.frog import anatomy, frog, replay, strokes, water

M0_KG, MA_KG, F_N = 0.525e-3, 2.475e-3, 1e-3

PLATES = """<mujoco><compiler angle="radian"/>
<option timestep="1e-4" integrator="RK4" gravity="0 0 0"/><worldbody>
  <body name="left"><joint type="slide" axis="1 0 0"/><joint type="slide" axis="0 1 0" {limit}/>
    <inertial pos="0 0 0" mass="{m}" diaginertia="1e-9 1e-9 1e-9"/>
    <site name="frog_left_foot_drag" euler="0 0 {turn}"/></body>
  <body name="right" pos="0 0.1 0"><joint type="slide" axis="1 0 0"/>
    <joint type="slide" axis="0 1 0" {limit}/>
    <inertial pos="0 0 0" mass="{m}" diaginertia="1e-9 1e-9 1e-9"/>
    <site name="frog_right_foot_drag" euler="0 0 {turn}"/></body>
</worldbody></mujoco>"""


def _pushed(turn_rad: float, force, velocity=(0.0, 0.0), *, shed=True, limit=""):
    """Two plates of m0 under the reaction, moving at `velocity` (m/s) and pushed by `force` (N),
    after 50 RK4 steps: (the left's qacc, the reaction, the model, the data)."""
    m = mujoco.MjModel.from_xml_string(PLATES.format(m=M0_KG, turn=turn_rad, limit=limit))
    d = mujoco.MjData(m)
    d.qvel[:] = np.tile(velocity, 2)
    d.xfrc_applied[1:3, :3] = force
    reaction = water.ImplicitReaction(m, added_mass_kg=MA_KG, shed=shed)
    mujoco.set_mjcb_control(reaction)
    try:
        for _ in range(50):
            mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
    finally:
        mujoco.set_mjcb_control(None)
    return d.qacc[:2].copy(), reaction, m, d


def test_a_plate_carries_its_added_mass_along_its_normal_and_none_across_it():
    # The web's normal is the site's local y: here world y.
    along, reaction, _, _ = _pushed(0.0, [0.0, F_N, 0.0])
    assert along == pytest.approx([0.0, F_N / (M0_KG + MA_KG)], abs=1e-9)
    # The water's push: opposite the acceleration, along the normal, m_a of it.
    assert reaction.last[0] == pytest.approx([0.0, -MA_KG * F_N / (M0_KG + MA_KG), 0.0], abs=1e-15)
    across, reaction, _, _ = _pushed(0.0, [F_N, 0.0, 0.0])
    assert across == pytest.approx([F_N / M0_KG, 0.0], abs=1e-9)
    assert not reaction.last.any()  # accelerating along its plane: no water carried, exactly


def test_a_plate_slowing_along_its_normal_leaves_its_water_in_the_wake():
    # Moving along its normal at 0.1 m/s (still forward after the 5 ms): pushed on, it speeds up
    # its water too, F / (m0 + m_a); held back, the water goes on without it, F / m0.
    fast = F_N / (M0_KG + MA_KG)
    assert _pushed(0.0, [0.0, F_N, 0.0], (0.0, 0.1))[0] == pytest.approx([0.0, fast], abs=1e-9)
    slowed, reaction, _, _ = _pushed(0.0, [0.0, -F_N, 0.0], (0.0, 0.1))
    assert slowed == pytest.approx([0.0, -F_N / M0_KG], abs=1e-9)
    assert not reaction.last.any()
    assert _pushed(0.0, [0.0, F_N, 0.0], (0.0, -0.1))[0] == pytest.approx([0.0, F_N / M0_KG], abs=1e-9)
    # Without the wake rule the water is a potential flow's: it is carried either way.
    reversible = _pushed(0.0, [0.0, -F_N, 0.0], (0.0, 0.1), shed=False)[0]
    assert reversible == pytest.approx([0.0, -fast], abs=1e-9)


def test_a_turned_plate_splits_a_push_into_its_normal_and_its_plane():
    turn = np.pi / 6
    n, t = np.array([-np.sin(turn), np.cos(turn)]), np.array([np.cos(turn), np.sin(turn)])
    expected = (F_N * n[0]) / (M0_KG + MA_KG) * n + (F_N * t[0]) / M0_KG * t
    qacc, reaction, _, _ = _pushed(turn, [F_N, 0.0, 0.0])
    assert qacc == pytest.approx(expected, rel=1e-9)
    assert reaction.last[0, :2] == pytest.approx(-MA_KG * (F_N * n[0]) / (M0_KG + MA_KG) * n, rel=1e-9)


def test_the_solved_reaction_is_minus_m_a_times_the_acceleration_it_gives_on_a_stop_too():
    # Pushed into the end of its slide, a soft stop answers the reaction's push as well: the
    # probes' response (the constraint solver's, to its tolerance) holds it.
    qacc, reaction, m, d = _pushed(0.0, [0.0, F_N, 0.0], limit='limited="true" range="-1 0"')
    assert reaction.constrained and d.nefc > 0
    assert abs(qacc[1]) < 0.5 * F_N / (M0_KG + MA_KG)  # the stop holds it back
    force = float(np.abs(reaction.last).max())
    assert force > 1e-2 * F_N  # not 0: the soft stop gives a little
    assert water.consistency(m, d, reaction.last, added_mass_kg=MA_KG) < 1e-6 * force


def test_in_the_frogs_kick_the_reaction_is_consistent_with_its_acceleration():
    import hillmt_mj

    condition = frog.Frog()
    m = frog.build(condition)
    d = mujoco.MjData(m)
    units = {u.prefix: u for u in hillmt_mj.Controller(m).units}
    reaction = water.ImplicitReaction(m, added_mass_kg=anatomy.FOOT_ADDED_MASS_KG, shed=True)
    controller = hillmt_mj.Controller(m, excitation=frog.schedules(condition, units), then=reaction)
    for prefix in units:
        activation = frog.resting_activation(condition, frog.spec_of(condition, prefix))
        hillmt_mj.set_unit_state(m, d, prefix, activation=activation)
    largest = 0.0
    with hillmt_mj.installed(controller, d):
        for k in range(1, 1601):  # the kick's first 40 ms
            mujoco.mj_step(m, d)
            if k % 200 == 0:
                mujoco.mj_forward(m, d)
                largest = max(largest, float(np.abs(reaction.last).max()))
                error = water.consistency(m, d, reaction.last, added_mass_kg=anatomy.FOOT_ADDED_MASS_KG)
                assert error < 1e-9 * largest, (k, error)
    assert largest > 1e-2  # tens of mN: the kick's reaction is no rounding


def test_the_explicit_lagged_reaction_would_not_be_stable_at_the_frogs_feet():
    m = frog.build(frog.Frog())
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert m.body_mass[m.body("frog_left_foot").id] == pytest.approx(M0_KG, rel=1e-12)
    gains = water.feedback_gains(m, d, added_mass_kg=anatomy.FOOT_ADDED_MASS_KG)
    assert gains["explicit"] > 1.0, gains


def test_the_rigid_frog_keeps_the_3_g_foot_and_the_others_its_own_inertia():
    rigid = frog.build(frog.Frog(added_mass="rigid"))
    shed = frog.build(frog.Frog())
    foot = rigid.body("frog_left_foot").id
    assert rigid.body_mass[foot] == pytest.approx(M0_KG + MA_KG, rel=1e-12)
    assert shed.body_mass[foot] == pytest.approx(M0_KG, rel=1e-12)
    # The plate's own inertia: a uniform 33 x 1.2 x 15 mm box about its centre, across its long axis.
    size = 2 * shed.geom_size[shed.geom("frog_left_web").id]
    assert shed.body_inertia[foot, 1] == pytest.approx(M0_KG * (size[0] ** 2 + size[2] ** 2) / 12, rel=1e-3)
    with pytest.raises(ValueError, match="added_mass"):
        frog.Frog(added_mass="lumped")


TWO_BODIES = """<mujoco><option gravity="0 0 0"/><worldbody>
  <body name="cart"><joint name="x" type="slide" axis="1 0 0"/>
    <inertial pos="0 0 0" mass="0.02" diaginertia="1e-6 1e-6 1e-6"/>
    <body name="arm"><joint name="turn" type="hinge" axis="0 0 1"/>
      <inertial pos="0.05 0 0" mass="0.01" diaginertia="1e-7 1e-7 1e-7"/></body></body>
</worldbody></mujoco>"""


def test_the_centre_of_mass_velocity_on_a_two_body_model_by_hand():
    m = mujoco.MjModel.from_xml_string(TWO_BODIES)
    d = mujoco.MjData(m)
    d.qvel[:] = [0.3, 2.0]  # the cart at 0.3 m/s, the arm turning at 2 rad/s, along x at rest
    mujoco.mj_forward(m, d)
    # The arm's centre: 0.3 x + 2 z x 0.05 x = (0.3, 0.1); mass-weighted with the cart's (0.3, 0).
    hand = np.array([(0.02 * 0.3 + 0.01 * 0.3) / 0.03, 0.01 * 0.1 / 0.03, 0.0])
    cart = m.body("cart").id
    assert replay.com_velocity_m_per_s(m, d, cart) == pytest.approx(hand, abs=1e-12)
    # Take the arm's mass out as if it were lumped water: the cart's own speed is left.
    less = replay.com_velocity_m_per_s(m, d, cart, less_kg=0.01, less_momentum=0.01 * np.array([0.3, 0.1, 0]))
    assert less == pytest.approx([0.3, 0.0, 0.0], abs=1e-12)


def test_the_stroke_runs_from_its_onset_to_the_peak_speed_before_the_recovery():
    i = np.arange(1000)
    # The leg extends from sample 100, fastest at 200 (100 rad/s), stops at 300, folds from 300.
    w = np.where(i <= 200, i - 100.0, 300.0 - i)
    w[i < 100] = 0.0
    w[i > 500] = 0.0
    speed = np.interp(i, [0, 250, 500, 700, 999], [0.0, 0.3, 0.1, 0.5, 0.2])  # a faster glide later
    onset, end, recovery, fastest = strokes.stroke_window(w, speed, 0, 999)
    threshold = strokes.ONSET_SHARE * 100.0
    assert onset == 100 + int(threshold) + 1  # the first sample past 10% of the peak
    assert end == 300  # the summed extension velocity back to 0
    assert recovery == 300 + int(threshold) + 1  # folding faster than 10% of the peak
    assert fastest == 250  # the stroke's own peak, not the recovery's faster 0.5 m/s at 700
    assert strokes.stroke_window(-np.abs(w), speed, 0, 999) is None  # never extends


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
    """The frog's centre of mass (m): every body's mass at its centre (the feet carry no water)."""
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    return (m.body_mass[:, None] * d.xipos).sum(axis=0) / m.body_mass.sum()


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


@pytest.fixture(scope="module")
def two_strokes():
    return frog.simulate(frog.Frog(strokes=2, period_s=0.3))


def test_the_swims_trace_and_strokes_carry_the_centre_of_mass_speed(two_strokes):
    swim = two_strokes
    com = strokes.com_speed_m_per_s(swim)
    assert com.shape == swim.time_s.shape and np.isfinite(com).all()
    stroke = strokes.power_strokes(swim)[1]
    k = np.searchsorted(swim.time_s, stroke["peak_speed_s"])
    assert stroke["peak_speed_m_per_s"] == com[k]
    with pytest.raises(ValueError, match="centre-of-mass"):
        strokes.com_speed_m_per_s(dataclasses.replace(swim, com_velocity_m_per_s=None))


def test_the_recovery_impulses_are_the_frogs_momentum_change_over_the_rise(two_strokes):
    # Along the heading only the water pushes the frog (the mirror plane is frictionless, its
    # normal across): the impulses over the rise are the frog's momentum change, its own 30 g at
    # the centre of mass's speed and the torso's added mass (its slide's armature) at the torso's.
    swim = two_strokes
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


def test_the_waters_impulse_over_the_run_is_the_frogs_momentum(two_strokes):
    # Drag on every blade and the feet's reaction are all that push the frog along its heading:
    # their running impulse is its momentum's change at every sample, and the drag alone is not.
    from hillmt_mj.studies.frog import gait

    swim = two_strokes
    t, forward = swim.time_s, strokes.heading(swim)
    armature = float(swim.model.dof_armature[swim.model.joint("frog_x").dofadr[0]])
    mass = gait.masses(swim)["body_mass_kg"]
    momentum = mass * strokes.com_speed_m_per_s(swim) + armature * strokes.body_speed_m_per_s(swim)
    change = momentum - momentum[0]
    drag = sum(np.einsum("ij,ij->i", f, forward) for f in swim.blade_force_N.values())
    reaction = sum(strokes.foot_reaction_N(swim).values())
    scale = float(np.max(np.abs(change)))
    assert np.max(np.abs(frog.cumulative(drag + reaction, t) - change)) < 0.02 * scale
    assert np.max(np.abs(frog.cumulative(drag, t) - change)) > 0.1 * scale
    # The feet's reaction is what the solved force was: the applied one, the feet carrying no water.
    for i, side in enumerate(anatomy.SIDES):
        applied = np.einsum("ij,ij->i", swim.applied_N[:, i], forward)
        assert strokes.foot_reaction_N(swim)[side] == pytest.approx(applied, abs=1e-15)
