"""The plantaris on its spatial tendon (`hillmt_mj.studies.frog.path`, frog_{side}_plantaris_path).

Each joint's moment arm r = -dL/dq is swept by hand over the joint's whole
range, checked against a finite difference of MuJoCo's tendon length, and
read back over a real swim.
"""

import mujoco
import numpy as np
import pytest

from hillmt_mj.model import readback
from hillmt_mj.studies.frog import anatomy, frog, gait, path

#: The extended pose: every leg joint at its range's extended end (rad).
EXTENDED = "extended"


@pytest.fixture(scope="module")
def model():
    return frog.build(frog.Frog(plantaris_path=True))


@pytest.fixture(scope="module")
def swim():
    return frog.simulate(frog.Frog(strokes=1, plantaris_path=True))


def _arms(m, d, qpos, side):
    """Each leg joint's moment arm of the side's path (m) at qpos."""
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    mujoco.mj_tendon(m, d)
    r = path.moment_arms_m(m, d, m.tendon(path.tendon_name(side)).id)
    return {j: r[m.joint(frog.joint_name(side, j)).dofadr[0]] for j in anatomy.JOINTS}


def _base(m, pose):
    qpos = m.qpos0.copy()
    if pose == EXTENDED:
        for side in anatomy.SIDES:
            for j in anatomy.JOINTS:
                joint = m.joint(frog.joint_name(side, j))
                qpos[joint.qposadr[0]] = m.jnt_range[joint.id][1]
    return qpos


def _sweep(m, side, joint, pose, n=301):
    """The joint's arm over its whole range (m), the other joints held in `pose`; shape (n,)."""
    d = mujoco.MjData(m)
    j = m.joint(frog.joint_name(side, joint))
    qpos = _base(m, pose)
    out = []
    for q in np.linspace(*m.jnt_range[j.id], n):
        qpos[j.qposadr[0]] = q
        out.append(_arms(m, d, qpos, side)[joint])
    return np.array(out)


@pytest.mark.parametrize("side", anatomy.SIDES)
@pytest.mark.parametrize("pose", ["start", EXTENDED])
def test_each_joints_arm_keeps_its_sign_over_its_whole_range(model, side, pose):
    knee = _sweep(model, side, "knee", pose)
    ankle = _sweep(model, side, "ankle", pose)
    tmt = _sweep(model, side, "tmt", pose)
    hip = _sweep(model, side, "hip", pose)
    # Measured: knee -0.998 to -0.187 mm, ankle +0.85 to +4.76 mm, tmt +1.37 to +1.82 mm.
    assert knee.max() < 0.0 and knee.min() > -1.1e-3  # a small knee flexor, about 1 mm
    assert ankle.min() > 0.0 and tmt.min() > 0.0  # extensors
    np.testing.assert_allclose(hip, 0.0, rtol=0, atol=1e-15)  # the path starts below the hip
    # Each piece crosses one joint: a joint's arm does not depend on the other joints' pose.
    other = "start" if pose == EXTENDED else EXTENDED
    np.testing.assert_allclose(ankle, _sweep(model, side, "ankle", other), rtol=0, atol=1e-15)


@pytest.mark.parametrize("ema", [0.05, 0.07, 0.087])
def test_the_start_pose_ankle_arm_is_ankle_ema_times_the_out_lever(ema):
    m = frog.build(frog.Frog(ankle_ema=ema, plantaris_path=True))
    d = mujoco.MjData(m)
    for side in anatomy.SIDES:
        arms = _arms(m, d, m.qpos0, side)
        assert arms["ankle"] == pytest.approx(ema * anatomy.ANKLE_OUT_LEVER_M, rel=1e-12)
        # The knee and tmt arms stay the joint-attached plantaris' to 2%.
        assert arms["knee"] == pytest.approx(anatomy.PLANTARIS_KNEE_ARM_M, rel=0.02)
        assert arms["tmt"] == pytest.approx(anatomy.PLANTARIS_TMT_ARM_M, rel=0.02)
    heel = m.site_pos[m.site(path.HEEL.format(side="left")).id]
    assert heel[0] < 0.0 and heel[1] == heel[2] == 0.0  # behind the ankle, on the tarsus' line


def test_the_ankle_arm_changes_with_the_ankle_angle_as_a_heel_gives(model):
    ankle = _sweep(model, "left", "ankle", "start")
    start = 0.07 * anatomy.ANKLE_OUT_LEVER_M
    offset = -model.site_pos[model.site(path.HEEL.format(side="left")).id][0]
    # A heel e behind the axis: r near e sin(included angle), largest near a right angle,
    # measured 4.76 mm = e there (1 - 1e-4); smallest at the extended end, 0.85 mm.
    assert ankle.max() == pytest.approx(offset, rel=0.02)
    assert ankle[-1] < 0.5 * start < start < ankle.max()
    assert np.argmax(ankle) not in (0, len(ankle) - 1)


def test_the_arms_are_the_finite_difference_of_the_path_length(model):
    d = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    h = 1e-6  # rad: rounding in L (~1e-17 m) over 2h stays under 1e-10 m
    for _ in range(5):
        qpos = model.qpos0.copy()
        for side in anatomy.SIDES:
            for j in anatomy.JOINTS:
                joint = model.joint(frog.joint_name(side, j))
                qpos[joint.qposadr[0]] = rng.uniform(*model.jnt_range[joint.id])
        for side in anatomy.SIDES:
            tendon = model.tendon(path.tendon_name(side)).id
            arms = _arms(model, d, qpos, side)
            for j in anatomy.JOINTS:
                adr = model.joint(frog.joint_name(side, j)).qposadr[0]
                lengths = []
                for step in (h, -h):
                    d.qpos[:] = qpos
                    d.qpos[adr] += step
                    mujoco.mj_kinematics(model, d)
                    mujoco.mj_tendon(model, d)
                    lengths.append(d.ten_length[tendon])
                fd = -(lengths[0] - lengths[1]) / (2 * h)
                assert fd == pytest.approx(arms[j], rel=1e-6, abs=1e-10), (side, j)


def test_the_unit_is_on_the_path_and_at_rest_in_the_start_pose(model):
    units = {u.prefix: u for u in readback.find_units(model)}
    for side in anatomy.SIDES:
        unit = units[f"{side}/plantaris/"]
        tendon = model.tendon(path.tendon_name(side)).id
        assert unit.tendon == tendon
        assert unit.mt_rest_length_m == pytest.approx(model.tendon_length0[tendon], rel=1e-12)
    held = frog.build(frog.Frog(**frog.PAPER_CHECK))
    assert all("plantaris_path" not in held.tendon(i).name for i in range(held.ntendon))
    assert held.tendon("left/plantaris/hillmt_mt").id >= 0  # the paper's pulley: on the joints


def test_left_and_right_paths_are_the_same_length_over_a_swim(swim):
    m, d = swim.model, mujoco.MjData(swim.model)
    tendons = [m.tendon(path.tendon_name(side)).id for side in anatomy.SIDES]
    for qpos in swim.qpos[::50]:
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_tendon(m, d)
        assert d.ten_length[tendons[0]] == d.ten_length[tendons[1]]


def test_the_ankle_ema_over_a_swim_is_the_paths(swim):
    run = gait.ankle_ema_over_run(swim)
    m, d = swim.model, mujoco.MjData(swim.model)
    every = slice(None, None, 97)
    by_hand = np.array([_arms(m, d, q, "left")["ankle"] for q in swim.qpos[every]])
    np.testing.assert_allclose(run["moment_arm_m"][every], by_hand, rtol=1e-12)
    assert run["moment_arm_m"][0] == pytest.approx(swim.frog.ankle_ema * anatomy.ANKLE_OUT_LEVER_M, rel=1e-12)
    # The ankle turns through the stroke, and its arm with it.
    assert np.ptp(run["moment_arm_m"]) > 0.25 * run["moment_arm_m"][0]


def test_the_right_path_is_the_left_mirrored(model):
    d = mujoco.MjData(model)
    mirror = np.diag([1.0, -1.0, 1.0])
    rng = np.random.default_rng(5)
    for _ in range(3):  # poses moved the same way on both sides
        for j in anatomy.JOINTS:
            q = rng.uniform(*model.jnt_range[model.joint(frog.joint_name("left", j)).id])
            for side in anatomy.SIDES:
                d.qpos[model.joint(frog.joint_name(side, j)).qposadr[0]] = q
        mujoco.mj_kinematics(model, d)
        for site in path.SITES:
            left, right = (d.site_xpos[model.site(site.format(side=s)).id] for s in anatomy.SIDES)
            np.testing.assert_allclose(right, mirror @ left, rtol=0, atol=1e-15, err_msg=site)


def test_the_replay_pulls_the_path_plantaris_as_the_controller_does(swim):
    # The budget's and the contacts' replay run with no Controller; a unit on a tendon pulls
    # through its force actuator's ctrl, which only the control callback writes. The replay
    # writes it from the recorded CE state: the actuators' generalized forces are the run's.
    import hillmt_mj
    from hillmt_mj.control import install
    from hillmt_mj.studies.frog import replay

    m = swim.model
    states = swim.states["left/plantaris/"]
    k = int(np.argmax(states.mt_length_m - states.ce_length_m))  # the SEE at its most stretched
    live, replayed = mujoco.MjData(m), mujoco.MjData(m)
    for d in (live, replayed):
        d.qpos[:], d.qvel[:], d.act[:] = swim.qpos[k], swim.qvel[k], swim.act[k]
    units = [u.prefix for u in hillmt_mj.Controller(m).units]
    with hillmt_mj.installed(hillmt_mj.Controller(m, excitation=frog.schedules(swim.frog, units)), live):
        mujoco.mj_forward(m, live)
    with install.open_loop():
        mujoco.mj_fwdPosition(m, replayed)
        mujoco.mj_fwdVelocity(m, replayed)
        replay.finish(m, replayed, replay.tendon_units(m))
    ankle = m.joint(frog.joint_name("left", "ankle")).dofadr[0]
    pulling = [u for u in replay.tendon_units(m) if u.prefix == "left/plantaris/"][0]
    assert -replayed.actuator_force[pulling.actuator] > 1.0  # N: the plantaris pulls hard here
    np.testing.assert_allclose(replayed.qfrc_actuator, live.qfrc_actuator, rtol=1e-12, atol=1e-15)
    assert replayed.qfrc_actuator[ankle] != 0.0
    replay.finish(m, replayed)  # without the units: the plantaris is slack, its pull missing
    assert abs(replayed.qfrc_actuator[ankle] - live.qfrc_actuator[ankle]) > 1e-4  # N m
