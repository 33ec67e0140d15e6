"""The frog's gait measures (hillmt_mj/studies/frog/gait.py) against hand values, on real MuJoCo.

Synthetic traces (hand-made qpos, qvel, activations in a `frog.Swim` of
the real compiled frog) pin each definition to a number worked out by hand;
a one-stroke swim checks the measures on a real run: the thrust split adds
up to the recorded thrust, the mirror legs measure alike, the JSON carries it.
"""

import dataclasses
import json
import types
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.studies.frog import anatomy, frog, gait, outputs, replay, strokes

DT_S = 1e-3


@pytest.fixture(scope="module")
def swim():
    return frog.simulate(frog.Frog(strokes=1))


def _synthetic(
    qvel_by_dof=None,
    *,
    n=501,
    period_s=0.5,
    states=None,
    blade_force_N=None,
    body=None,
    condition=None,
    com=None,
):
    """A Swim of the real frog at its start pose, with hand-made velocities and forces, DT_S apart.

    com: the centre of mass's speed along x (m/s, shape (n,)); default the torso's.
    """
    condition = condition or frog.Frog(strokes=1, period_s=period_s)
    m = frog.build(condition)
    time_s = np.arange(n) * DT_S
    qpos = np.tile(m.qpos0, (n, 1))
    qvel = np.zeros((n, m.nv))
    for dof, v in (qvel_by_dof or {}).items():
        qvel[:, dof] = v
    act = np.zeros((n, m.na))
    if blade_force_N is None:
        replayed = replay.kinematics(m, qpos, qvel, act)
        blade_force_N, velocity = replayed.force, replayed.velocity
    else:
        velocity = {}
    torso = np.zeros((n, 2)) if body is None else np.gradient(body, time_s, axis=0)
    com_velocity = np.zeros((n, 3))
    com_velocity[:, 0] = torso[:, 0] if com is None else com
    return frog.Swim(
        frog=condition,
        model=m,
        time_s=time_s,
        qpos=qpos,
        qvel=qvel,
        act=act,
        states=states or {},
        body_position_m=np.zeros((n, 2)) if body is None else body,
        body_velocity_m_per_s=np.zeros((n, 2)) if body is None else np.gradient(body, time_s, axis=0),
        blade_force_N=blade_force_N,
        blade_velocity_m_per_s=velocity,
        kinetics={},
        com_velocity_m_per_s=com_velocity,
    )


def _dof(m, name):
    return int(m.joint(name).dofadr[0])


def test_time_and_excursion_beyond_a_limit_are_the_hand_made_ones():
    s = _synthetic(blade_force_N={})
    m = s.model
    knee, hip = m.joint("frog_left_knee"), m.joint("frog_right_hip")
    qpos = s.qpos.copy()
    # The left knee 0.1 rad past its upper limit for samples 100-299 (200 steps), the right hip
    # 0.03 rad under its lower one for samples 400-449 (50 steps), 0.01 for the first 25 of them.
    qpos[100:300, knee.qposadr[0]] = m.jnt_range[knee.id, 1] + 0.1
    qpos[400:450, hip.qposadr[0]] = m.jnt_range[hip.id, 0] - 0.03
    qpos[400:425, hip.qposadr[0]] = m.jnt_range[hip.id, 0] - 0.01
    s = dataclasses.replace(s, qpos=qpos)
    limits = gait.joint_limits(s)
    assert set(limits) == {frog.joint_name(side, j) for side in anatomy.SIDES for j in anatomy.JOINTS}
    assert limits["frog_left_knee"]["time_beyond_limit_s"] == pytest.approx(200 * DT_S, rel=1e-12)
    assert limits["frog_left_knee"]["max_beyond_limit_rad"] == pytest.approx(0.1, rel=1e-12)
    assert limits["frog_right_hip"]["time_beyond_limit_s"] == pytest.approx(50 * DT_S, rel=1e-12)
    assert limits["frog_right_hip"]["max_beyond_limit_rad"] == pytest.approx(0.03, rel=1e-12)
    others = [v for name, v in limits.items() if name not in ("frog_left_knee", "frog_right_hip")]
    assert all(v == {"time_beyond_limit_s": 0.0, "max_beyond_limit_rad": 0.0} for v in others)
    worst = gait.worst_limits(limits, s)
    assert worst["worst_time_beyond_limit_share"] == pytest.approx(200 * DT_S / 0.5, rel=1e-12)
    assert worst["worst_beyond_limit_rad"] == pytest.approx(0.1, rel=1e-12)


def test_a_stroke_runs_from_the_kinematic_onset_to_the_peak_centre_of_mass_speed():
    t = np.arange(501) * DT_S
    # The left hip extends in a half sine from 0.1 to 0.2 s (peak 10 rad/s), the centre of mass's
    # speed peaks at 0.25 s, dips to 0.1 m/s at 0.35 s and rises to 0.3 m/s at 0.45 s; the
    # torso's peaks at 0.15 s (not the stroke's end); the left foot's thrust peaks at 0.13 s.
    w = np.where((t > 0.1) & (t < 0.2), 10.0 * np.sin(np.pi * (t - 0.1) / 0.1), 0.0)
    speed = np.interp(t, [0.0, 0.2, 0.25, 0.35, 0.45, 0.5], [0.0, 0.3, 0.5, 0.1, 0.3, 0.3])
    torso = 0.9 * np.exp(-(((t - 0.15) / 0.02) ** 2))
    thrust = 0.2 * np.exp(-(((t - 0.13) / 0.02) ** 2))
    body = np.stack([np.cumsum(speed) * DT_S, np.zeros_like(t)], axis=1)
    m = frog.build(frog.Frog(strokes=1))
    forces = {m.site(i).name: np.zeros((len(t), 3)) for i in range(m.nsite)}
    forces["frog_left_foot_drag"][:, 0] = thrust
    # In the rise the knee flexes at 3 rad/s for 20 ms, ending its fold 0.02 rad from its flexion
    # limit at 0.4 s, then rebounds at 2 rad/s for 10 ms.
    knee = m.joint("frog_left_knee")
    flexing = np.where((t >= 0.38 - 1e-12) & (t < 0.4 - 1e-12), -3.0, 0.0)
    flexing[(t >= 0.41 - 1e-12) & (t < 0.42 - 1e-12)] = 2.0
    s = _synthetic(
        {_dof(m, "frog_left_hip"): w, _dof(m, "frog_left_knee"): flexing},
        blade_force_N=forces,
        body=body,
        com=speed,
    )
    qpos = s.qpos.copy()
    qpos[:, m.joint("frog_left_hip").qposadr[0]] += frog.cumulative(w, t)
    qpos[400, knee.qposadr[0]] = m.jnt_range[knee.id, 0] + 0.02
    s = dataclasses.replace(s, qpos=qpos, body_velocity_m_per_s=np.stack([torso, np.zeros_like(t)], axis=1))
    (stroke,) = strokes.power_strokes(s)
    # Onset: w first exceeds 0.1 of its peak at 0.1 + asin(0.1) 0.1 / pi s, to the next sample.
    onset = np.ceil((0.1 + np.arcsin(0.1) * 0.1 / np.pi) / DT_S) * DT_S
    assert stroke["onset_s"] == pytest.approx(onset, abs=1e-12)
    assert stroke["extension_end_s"] == pytest.approx(0.2, abs=1e-12)
    assert stroke["hip_extension_end_s"] == pytest.approx(0.2, abs=1e-12)  # the hip alone extends
    assert stroke["extension_duration_s"] == pytest.approx(0.2 - onset, abs=1e-12)
    assert stroke["hip_peak_speed_rad_per_s"] == pytest.approx(10.0, rel=1e-9)
    assert stroke["knee_excursion_rad"] == 0.0 and stroke["knee_peak_speed_rad_per_s"] == 0.0
    # The extension: the half sine's integral from the onset, 10 (0.1 / pi) (1 + cos(pi (onset - 0.1) / 0.1)).
    angle = 10.0 * 0.1 / np.pi * (1.0 + np.cos(np.pi * (onset - 0.1) / 0.1))
    assert stroke["extension_angle_rad"] == pytest.approx(angle, rel=1e-4)
    # The hip's angle is w integrated by hand: its excursion over the extension is the same.
    assert stroke["hip_excursion_rad"] == pytest.approx(angle, rel=1e-4)
    assert stroke["peak_speed_s"] == pytest.approx(0.25, abs=1e-12)
    assert stroke["peak_speed_m_per_s"] == pytest.approx(0.5)
    assert stroke["peak_thrust_share_of_extension"] == pytest.approx((0.13 - onset) / (0.2 - onset))
    assert stroke["peak_thrust_N"] == pytest.approx(0.2)
    # After its peak the centre of mass slows to 0.1 m/s and speeds up again by 0.2 m/s.
    assert stroke["recovery_speed_rise_m_per_s"] == pytest.approx(0.2, rel=1e-9)
    assert stroke["recovery_speed_rise_start_s"] == pytest.approx(0.35, abs=1e-12)
    assert stroke["recovery_speed_rise_end_s"] == pytest.approx(0.45, abs=1e-12)
    assert stroke["recovery_rise_knee_from_flexion_limit_rad"] == pytest.approx(0.02, rel=1e-9)
    assert stroke["recovery_rise_knee_peak_flexion_speed_rad_per_s"] == 3.0
    assert stroke["recovery_rise_knee_peak_extension_speed_rad_per_s"] == 2.0
    k = (t >= onset - 1e-12) & (t <= 0.25 + 1e-12)
    impulse = np.trapezoid(thrust[k], t[k])
    assert stroke["thrust_impulse_N_s"] == pytest.approx(impulse, rel=1e-12)
    assert stroke["mean_thrust_N"] == pytest.approx(impulse / (0.25 - onset), rel=1e-12)
    kick = (t >= onset - 1e-12) & (t <= 0.2 + 1e-12)
    assert stroke["kick_mean_thrust_N"] == pytest.approx(np.trapezoid(thrust[kick], t[kick]) / (0.2 - onset))
    assert stroke["forward"] is True


def test_a_foot_that_only_translates_has_no_rotational_thrust_and_one_that_only_turns_no_translational():
    m = frog.build(frog.Frog(strokes=1))
    # The body sliding backwards, legs still: the foot translates with it.
    sliding = _synthetic({_dof(m, "frog_x"): -0.2}, n=21)
    split = strokes.thrust_split(sliding)
    assert np.abs(split["thrust_N"]).min() > 1e-4  # the web meets the water at an angle
    assert not split["rotational_N"].any()
    np.testing.assert_allclose(split["translational_N"], split["thrust_N"], rtol=1e-12, atol=0)
    # The foot turning about its tarsometatarsal joint alone: its proximal joint stays put.
    turning = _synthetic({_dof(m, "frog_left_tmt"): 5.0}, n=21)
    split = strokes.thrust_split(turning)
    assert np.abs(split["thrust_N"]).min() > 1e-4
    np.testing.assert_allclose(split["rotational_N"], split["thrust_N"], rtol=1e-9, atol=0)
    assert np.abs(split["translational_N"]).max() <= 1e-9 * np.abs(split["thrust_N"]).max()


def test_the_thrust_split_adds_up_to_the_recorded_thrust_in_a_swim(swim):
    split = strokes.thrust_split(swim)
    whole = split["thrust_N"]
    np.testing.assert_allclose(
        split["translational_N"] + split["rotational_N"], whole, rtol=0, atol=1e-9 * np.abs(whole).max()
    )
    assert np.abs(split["rotational_N"]).max() > 0.1 * np.abs(whole).max()  # both parts are at work
    assert np.abs(split["translational_N"]).max() > 0.1 * np.abs(whole).max()
    (stroke,) = strokes.power_strokes(swim)
    assert stroke["translational_thrust_impulse_N_s"] + stroke[
        "rotational_thrust_impulse_N_s"
    ] == pytest.approx(stroke["thrust_impulse_N_s"], rel=1e-9)
    assert 0.0 <= stroke["onset_s"] < stroke["extension_end_s"] <= swim.frog.period_s
    assert stroke["onset_s"] < stroke["peak_speed_s"]
    assert stroke["forward"] is True and stroke["thrust_impulse_N_s"] > 0.0


def test_activation_overlap_is_the_hand_made_time_both_groups_are_active():
    t = np.arange(501) * DT_S
    # Every extensor at 0.2 to 0.2 s, then decaying with a 0.05 s time constant: active while 5% of
    # its rise above its resting tone's activation r, a > r + 0.05 (0.2 - r): the last to stop are the
    # 10 N extensors (r = 0.1 N / 10 N = 0.01; the paper's plantaris, b = 0.625, settles there too),
    # at 0.2 + 0.05 ln(0.2 / (0.01 + 0.05 x 0.19)) s. Every flexor on from 0.15 s to 0.45 s.
    extensor = np.where(t <= 0.2, 0.2, 0.2 * np.exp(-(t - 0.2) / 0.05))
    flexor = np.where((t >= 0.15 - 1e-12) & (t <= 0.45 + 1e-12), 0.8, 0.0)
    groups = {spec.name: spec.group for spec in anatomy.MUSCLES}
    states = {
        f"{side}/{name}/": types.SimpleNamespace(activation=extensor if group == "extensor" else flexor)
        for side in anatomy.SIDES
        for name, group in groups.items()
    }
    condition = frog.Frog(strokes=1, period_s=0.5, paper_plantaris=True)
    s = _synthetic(blade_force_N={}, states=states, condition=condition)
    (share,) = gait.activation_overlap(s)
    rest = 0.01
    both = (0.2 + 0.05 * np.log(0.2 / (rest + 0.05 * (0.2 - rest)))) - 0.15
    assert share == pytest.approx(both / 0.5, abs=DT_S / 0.5)  # to one sample
    # No flexor ever active: no overlap.
    quiet = {
        p: (v if groups[p.split("/")[1]] == "extensor" else types.SimpleNamespace(activation=0 * t))
        for p, v in states.items()
    }
    assert gait.activation_overlap(dataclasses.replace(s, states=quiet)) == [0.0]


def test_the_joint_attached_plantaris_has_its_constant_arm_over_the_law_of_cosines_lever():
    swim = frog.simulate(frog.Frog(strokes=1, plantaris_path=False))
    m = swim.model
    tendon = m.tendon("left/plantaris/hillmt_mt").id
    on_joints = m.wrap_type[m.tendon_adr[tendon]] == mujoco.mjtWrap.mjWRAP_JOINT
    assert on_joints, "this test is of a plantaris on joints (a fixed tendon)"
    run = gait.ankle_ema_over_run(swim)
    arm = swim.frog.ankle_ema * anatomy.ANKLE_OUT_LEVER_M  # 0.07 x 32.8 mm
    np.testing.assert_allclose(run["moment_arm_m"], arm, rtol=1e-12)
    # Ankle to the web's centre of pressure: the 13 mm tarsus and the site 19.8 mm along the
    # foot, which turns q_tmt from the tarsus' line (mjcf/frog.xml).
    q = swim.qpos[:, m.joint("frog_left_tmt").qposadr[0]]
    lever = np.sqrt(0.013**2 + 0.0198**2 + 2 * 0.013 * 0.0198 * np.cos(q))
    np.testing.assert_allclose(run["out_lever_m"], lever, rtol=1e-9)
    np.testing.assert_allclose(run["ema"], arm / lever, rtol=1e-9)
    np.testing.assert_allclose(run["gear_ratio"] * run["ema"], 1.0, rtol=1e-12)
    # In the start pose, the foot turned 30 deg from the tarsus: 0.07 x 32.8 mm / 31.73 mm.
    assert run["ema"][0] == pytest.approx(0.07 * 0.0328 / 0.031730, rel=1e-4)
    stroke_list = strokes.power_strokes(swim)
    summary = gait.plantaris_ankle_ema(swim, stroke_list)
    t = swim.time_s
    inside = (t >= stroke_list[0]["onset_s"] - 1e-12) & (t <= stroke_list[0]["extension_end_s"] + 1e-12)
    assert summary["min"] == pytest.approx(np.min(arm / lever[inside]), rel=1e-9)
    assert summary["max"] == pytest.approx(np.max(arm / lever[inside]), rel=1e-9)
    assert summary["min"] < summary["max"]  # the foot turns at the tarsometatarsal joint
    assert summary["gear_ratio"] == pytest.approx([1 / summary["max"], 1 / summary["min"]])
    assert summary["published"] == [0.05, 0.087] and summary["published_gear_ratio"] == [11.5, 20.0]


def test_a_plantaris_on_a_spatial_tendon_has_the_moment_arm_of_its_path():
    spec = frog.build_spec(frog.Frog(strokes=1, muscles=("hip_extensor",)))
    path = spec.add_tendon(name="left_plantaris_path")
    path.wrap_site("frog_left_plantaris_origin")
    path.wrap_site("frog_left_plantaris_insertion")
    hillmt_mj.attach(spec, prefix="left/plantaris/", params=anatomy.PLANTARIS, tendon="left_plantaris_path")
    m = spec.compile()
    d = mujoco.MjData(m)
    ankle = m.joint("frog_left_ankle")
    q0 = m.qpos0[ankle.qposadr[0]]
    angles = np.linspace(q0 - 0.5, q0 + 0.5, 11)
    qpos = np.tile(m.qpos0, (len(angles), 1))
    qpos[:, ankle.qposadr[0]] = angles
    s = types.SimpleNamespace(model=m, qpos=qpos, time_s=np.arange(len(angles)) * DT_S)
    run = gait.ankle_ema_over_run(s)

    def length(q):  # the straight path between its two sites, by hand
        d.qpos[:] = m.qpos0
        d.qpos[ankle.qposadr[0]] = q
        mujoco.mj_kinematics(m, d)
        a, b = (d.site_xpos[m.site(f"frog_left_plantaris_{end}").id] for end in ("origin", "insertion"))
        return np.linalg.norm(b - a)

    h = 1e-6
    arm = np.array([abs(length(q + h) - length(q - h)) / (2 * h) for q in angles])
    np.testing.assert_allclose(run["moment_arm_m"], arm, rtol=1e-6)
    assert np.ptp(run["moment_arm_m"]) > 0.05 * arm.mean()  # it changes with the pose


def test_the_masses_sum_as_in_the_xml_and_the_real_frog_is_30_g(swim):
    root = ET.parse(frog.FROG_XML).getroot()
    in_file = sum(float(e.get("mass")) for e in root.iter("inertial"))
    armature = {e.get("name"): float(e.get("armature")) for e in root.iter("joint") if e.get("armature")}
    mass = gait.masses(swim)
    assert mass["model_mass_kg"] == pytest.approx(in_file, rel=1e-12)
    assert mass["added_mass_kg"] == {
        "feet": pytest.approx(2 * 2.475e-3, rel=1e-12),
        "torso_x": armature["frog_x"],
    }
    assert mass["body_mass_kg"] == pytest.approx(0.030, rel=1e-12)
    assert mass["model_mass_kg"] - mass["added_mass_kg"]["feet"] == pytest.approx(
        mass["body_mass_kg"], rel=1e-12
    )


def test_contacts_are_mirror_symmetric_and_none_without_contacts(swim):
    peaks = gait.contact_forces(swim)
    assert set(peaks) == set(anatomy.SIDES) and all(set(p) == set(gait.PARTNERS) for p in peaks.values())
    for partner in gait.PARTNERS:
        assert peaks["left"][partner] == pytest.approx(peaks["right"][partner], rel=1e-5, abs=1e-12)
        assert peaks["left"][partner] >= 0.0
    assert len(gait.mirror_geoms(swim.model)) == 2
    contacts = gait.contacts_summary(swim)
    worst = max(p["peak_contact_force_N"] for p in contacts["pairs"].values())
    assert contacts["peak_foot_thrust_N"] == pytest.approx(
        np.max(outputs.foot_thrust_N(swim)["left"]), rel=1e-5
    )
    assert contacts["worst_contact_to_thrust_ratio"] == pytest.approx(worst / contacts["peak_foot_thrust_N"])
    free = frog.simulate(frog.Frog(strokes=1, period_s=0.3, limits=False))
    assert all(v == 0.0 for p in gait.contact_forces(free).values() for v in p.values())


def test_the_summary_carries_the_gait_and_is_strict_json(swim):
    summary = outputs.summary(swim)
    for joint in summary["joints"].values():
        assert set(joint) == {"range_rad", "limit_rad", "time_beyond_limit_s", "max_beyond_limit_rad"}
    assert set(summary) >= {
        "worst_time_beyond_limit_share",
        "worst_beyond_limit_rad",
        "power_strokes",
        "contacts",
        "activation_overlap_share_of_cycle",
        "plantaris_ankle_ema",
        "mass",
        "stiff_modes",
    }
    assert len(summary["power_strokes"]) == swim.frog.strokes
    assert 0.0 <= summary["activation_overlap_share_of_cycle"] <= 1.0
    json.dumps(summary, allow_nan=False)
    held = frog.simulate(frog.Frog(**frog.PAPER_CHECK))
    summary = outputs.summary(held)
    assert summary["mass"]["added_mass_kg"]["torso_x"] is None
    assert set(summary["joints"]) == {"frog_left_ankle", "frog_right_ankle"}
    json.dumps(summary, allow_nan=False)


def test_the_stiff_modes_are_k_vmax_slope_dt_over_capacity_at_each_sample(swim):
    # Eq. 8b by hand at the worst unit's worst sample: rate x dt = k V_max |g'(f)| dt / C.
    from hillmt_mj.physics import muscle as law
    from hillmt_mj.sim.traces import derive

    modes = outputs.stiff_modes(swim)
    assert modes["rk4_limit"] == anatomy.RK4_REAL_LIMIT
    assert set(modes["units"]) == set(swim.states)
    worst = modes["worst_unit"]
    assert modes["worst_rate_times_step"] == max(u["max_rate_times_step"] for u in modes["units"].values())
    states = swim.states[worst]
    m = states.params
    k = int(np.flatnonzero(states.time_s == modes["units"][worst]["at_s"])[0])
    lam = (m.optimal_length_m + states.ce_length_m[k] + 0.0) / m.optimal_length_m  # start ratio 1
    capacity = m.f_max_N * states.activation[k] * np.exp(-((lam - 1.0) ** 2) / m.fl_shape)
    f = derive(states).mt_force_N[k] / capacity
    c = 7.56 / 0.25
    slope = 5.0 / (1 + 4 * f) ** 2 if f <= 1.0 else 0.8 * (1 + c) / (0.8 + c * (1.8 - f)) ** 2
    hand = m.stiffness_N_per_m * m.v_max_m_per_s * slope * swim.frog.timestep_s / capacity
    assert m.start_length_ratio == 1.0 and not m.shortening_deactivation
    assert law.inverse_force_velocity(f) > -law.MAX_LENGTHENING_SPEED  # below the cap
    assert modes["units"][worst]["max_rate_times_step"] == pytest.approx(hand, rel=1e-9)
    # And it is the largest over the run's samples (the same hand formula at every sample).
    lam = (m.optimal_length_m + states.ce_length_m) / m.optimal_length_m
    capacity = m.f_max_N * states.activation * np.exp(-((lam - 1.0) ** 2) / m.fl_shape)
    f = derive(states).mt_force_N / capacity
    lengthening = 0.8 * (1 + c) / (0.8 + c * (1.8 - f)) ** 2
    slope = np.where(f <= 1.0, 5.0 / (1 + 4 * f) ** 2, lengthening)
    slope = np.where(law.inverse_force_velocity(f) <= -law.MAX_LENGTHENING_SPEED, 0.0, slope)
    every = m.stiffness_N_per_m * m.v_max_m_per_s * slope * swim.frog.timestep_s / capacity
    assert modes["units"][worst]["max_rate_times_step"] == pytest.approx(float(np.max(every)), rel=1e-9)
    for unit in modes["units"].values():
        assert 0.0 <= unit["share_of_samples_past_rk4_limit"] <= 1.0
