"""The swimming Xenopus: mjcf/frog.xml, its assembly from the unit, whole strokes, `hillmt swim`.

Physics is pinned independently of the engine-vs-reference agreement: joint
ranges against the file's limits, gaps between segments from MuJoCo's geom
distance, mirror symmetry, the held body, and the plantaris held alone
against the scipy reference of the paper's model at its equivalent condition
(virtual mass I / R^2, blade drag beta cos^3 phi, EMA r / R).
"""

import json
import os
import subprocess

import mujoco
import numpy as np
import pandas as pd
import pytest

import hillmt_mj
from hillmt_mj.sim import metrics
from hillmt_mj.sim.metrics import summarize
from hillmt_mj.sim.runs import run
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.frog import anatomy, frog, outputs, paper_check, period_study, replay, strokes
from tests.helpers import HILLMT

#: Issue 32's bounds: no joint more than this far past a limit (rad), nor
#: beyond one for more than this share of the run (1).
LIMIT_PAST_RAD, LIMIT_TIME_SHARE = 0.05, 0.05


@pytest.fixture(scope="module")
def free():
    return frog.simulate(frog.Frog(body="free"))


@pytest.fixture(scope="module")
def fixed():
    return frog.simulate(frog.Frog(body="fixed", strokes=1))


def test_the_frog_file_loads_and_steps_in_plain_mujoco_and_holds_no_muscle():
    m = mujoco.MjModel.from_xml_path(str(frog.FROG_XML))
    assert m.nu == 0 and m.na == 0
    # Its only tendons: the plantaris' paths, which a unit goes on in frog.build_spec.
    assert [m.tendon(i).name for i in range(m.ntendon)] == [f"frog_{s}_plantaris_path" for s in anatomy.SIDES]
    assert m.njnt == len(frog.BODY_JOINTS) + 2 * len(anatomy.JOINTS)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, 100)
    assert np.isfinite(d.qpos).all()
    names = [m.body(i).name for i in range(1, m.nbody)] + [m.joint(i).name for i in range(m.njnt)]
    names += [m.geom(i).name for i in range(m.ngeom)] + [m.site(i).name for i in range(m.nsite)]
    assert all(n.startswith(frog.PREFIX) for n in names), [n for n in names if not n.startswith(frog.PREFIX)]


def test_the_right_leg_is_the_exact_mirror_image_of_the_left():
    m = mujoco.MjModel.from_xml_path(str(frog.FROG_XML))
    d = mujoco.MjData(m)
    mirror = np.diag([1.0, -1.0, 1.0])
    for k in range(3):  # the start pose, and two others moved the same way on both sides
        d.qpos[1:] = m.qpos0[1:] + 0.3 * k  # qpos[0]: the torso's slide
        mujoco.mj_kinematics(m, d)
        for kind, count, pos in (("body", m.nbody, d.xpos), ("site", m.nsite, d.site_xpos)):
            for i in range(count):
                name = getattr(m, kind)(i).name
                if "_left_" in name:
                    twin = getattr(m, kind)(name.replace("_left_", "_right_")).id
                    np.testing.assert_allclose(pos[twin], mirror @ pos[i], rtol=0, atol=1e-12, err_msg=name)
    for j in range(m.njnt):
        name = m.joint(j).name
        if "_left_" in name:
            twin = m.joint(name.replace("_left_", "_right_")).id
            assert (
                np.array_equal(m.jnt_range[j], m.jnt_range[twin])
                and m.qpos0[m.jnt_qposadr[j]] == m.qpos0[m.jnt_qposadr[twin]]
            )
            assert np.array_equal(m.jnt_axis[j], -m.jnt_axis[twin])  # mirrored: every hinge axis negated
    for b in range(m.nbody):
        name = m.body(b).name
        if "_left_" in name:
            twin = m.body(name.replace("_left_", "_right_")).id
            assert m.body_mass[b] == m.body_mass[twin] and np.array_equal(
                m.body_inertia[b], m.body_inertia[twin]
            )


@pytest.mark.parametrize("on_path", [True, False])
def test_the_frog_has_a_unit_per_muscle_and_leg_and_the_plantaris_spans_knee_ankle_and_tmt(on_path):
    m = frog.build(frog.Frog(plantaris_path=on_path))
    units = {u.prefix: u for u in hillmt_mj.Controller(m).units}
    assert set(units) == set(frog.UNIT_PREFIXES)
    tendon = units["left/plantaris/"].tendon
    start, n = m.tendon_adr[tendon], m.tendon_num[tendon]
    if on_path:  # its spatial tendon's sites: on the thigh, the shank, the tarsus and the foot
        assert m.tendon(tendon).name == "frog_left_plantaris_path"
        bodies = {m.body(m.site_bodyid[m.wrap_objid[w]]).name for w in range(start, start + n)}
        assert bodies == {f"frog_left_{b}" for b in ("thigh", "shank", "tarsus", "foot")}
    else:
        joints = {m.joint(m.wrap_objid[w]).name for w in range(start, start + n)}
        assert joints == {"frog_left_knee", "frog_left_ankle", "frog_left_tmt"}
    # Every leg joint has a muscle on each side: none is moved by the water and the stops alone.
    for joint in anatomy.JOINTS:
        arms = [
            a for s in anatomy.MUSCLES for j, a in zip(s.joints, s.moment_arms_m, strict=True) if j == joint
        ]
        assert min(arms) < 0.0 < max(arms), joint
    arm = 0.07 * anatomy.ANKLE_OUT_LEVER_M
    assert 0.05 <= arm / anatomy.ANKLE_OUT_LEVER_M <= 0.087  # Richards & Clemente 2013


def test_the_frog_file_saved_and_reloaded_runs_the_same_in_plain_mujoco():
    spec = mujoco.MjSpec.from_file(str(frog.FROG_XML))
    m = spec.compile()
    again = mujoco.MjModel.from_xml_string(spec.to_xml())
    ends = []
    for model in (m, again):
        d = mujoco.MjData(model)
        d.qvel[1:] = 5.0  # every leg joint moving (rad/s): the limits, springs and contacts all act
        mujoco.mj_step(model, d, 2000)
        ends.append(d.qpos.copy())
    # MuJoCo writes 6 significant digits (the bodies' quats): the saved frog is the same to that.
    np.testing.assert_allclose(ends[1], ends[0], rtol=1e-4, atol=1e-8)
    assert np.isfinite(ends[0]).all()


def test_the_built_frog_saved_and_reloaded_runs_the_same():
    # The units' rest lengths at the start pose are not whole in 6 digits, which is all
    # MuJoCo's to_xml writes: the reload is the same to that, not bit for bit.
    condition = frog.Frog(strokes=1)
    spec = frog.build_spec(condition)
    ends = []
    for model in (spec.compile(), mujoco.MjModel.from_xml_string(spec.to_xml())):
        d = mujoco.MjData(model)
        units = [u.prefix for u in hillmt_mj.Controller(model).units]
        with hillmt_mj.installed(hillmt_mj.Controller(model, excitation=frog.schedules(condition, units)), d):
            mujoco.mj_step(model, d, 800)
        ends.append(np.concatenate([d.qpos, d.act]))
    np.testing.assert_allclose(ends[1], ends[0], rtol=1e-4, atol=1e-8)
    assert np.ptp(ends[0]) > 0.1


@pytest.mark.parametrize("body", ["free", "fixed"])
def test_every_joint_turns_inside_its_range(request, body):
    # The muscles, their tone and the joints' passive tissue keep every joint in its range;
    # the soft limits beyond it are the bones' stops.
    swim = request.getfixturevalue(body)
    run_s = swim.time_s[-1] - swim.time_s[0]
    for name, joint in outputs.summary(swim)["joints"].items():
        (lo, hi), (low, high) = joint["range_rad"], joint["limit_rad"]
        past = max(low - lo, hi - high, 0.0)
        assert joint["max_beyond_limit_rad"] == pytest.approx(past, abs=1e-12), name
        assert past <= LIMIT_PAST_RAD and joint["time_beyond_limit_s"] <= LIMIT_TIME_SHARE * run_s, (
            name,
            joint,
        )


def test_no_segment_passes_through_the_torso_or_the_other_leg(free):
    gaps = outputs.clearances_m(free, every=20)
    assert len(gaps) == 2 * 3 + 16
    worst = min(gaps, key=gaps.get)
    # The legs keep clear of each other and of the torso (and, measured, of the mirror plane).
    assert gaps[worst] > 0.0, (worst, gaps[worst])


@pytest.mark.parametrize("body", ["free", "fixed"])
def test_no_ce_shortens_by_more_than_half_its_rest_length(request, body):
    summary = outputs.summary(request.getfixturevalue(body))
    strains = {prefix: unit["max_ce_strain"] for prefix, unit in summary["units"].items()}
    assert max(strains.values()) <= 0.5, strains
    assert min(strains.values()) >= 0.0


def test_every_stroke_moves_the_body_forward(free):
    strokes = outputs.strokes(free)
    assert len(strokes) == anatomy.STROKES
    assert all(s["displacement_m"] > 0.0 and s["thrust_impulse_N_s"] > 0.0 for s in strokes), strokes
    assert [s["start_s"] for s in strokes] == [0.0, 0.5, 1.0]


def test_left_and_right_are_identical(free):
    # The torso slides along x alone, the mirror is two exact half-planes and the CG solver
    # treats both legs alike: the two legs' arithmetic is the same, bit for bit.
    for prefix in free.states:
        if not prefix.startswith("left/"):
            continue
        left, right = derive(free.states[prefix]), derive(free.states["right/" + prefix[5:]])
        for name in ("mt_force_N", "ce_length_m", "mt_length_m", "activation", "load_velocity_m_per_s"):
            a, b = getattr(left, name), getattr(right, name)
            np.testing.assert_array_equal(a, b, err_msg=prefix + name)
    thrust = outputs.foot_thrust_N(free)
    np.testing.assert_array_equal(thrust["left"], thrust["right"])
    m = free.model
    for joint in anatomy.JOINTS:
        left, right = (
            free.qpos[:, m.joint(frog.joint_name(side, joint)).qposadr[0]] for side in anatomy.SIDES
        )
        np.testing.assert_array_equal(left, right, err_msg=joint)


def test_the_held_body_does_not_move(fixed):
    m = fixed.model
    assert m.nq == 2 * len(anatomy.JOINTS)  # no body joint: the torso is welded to the world
    d = mujoco.MjData(m)
    torso = m.body("frog_torso").id
    for k in (0, len(fixed.time_s) // 2, len(fixed.time_s) - 1):
        d.qpos[:] = fixed.qpos[k]
        mujoco.mj_kinematics(m, d)
        assert not d.xpos[torso].any()
    summary = outputs.summary(fixed)
    assert summary["body_displacement_m"] == 0.0 and summary["body_peak_speed_m_per_s"] == 0.0


@pytest.mark.parametrize("ema", [0.07, pytest.param(0.05, marks=pytest.mark.slow)])
def test_the_held_plantaris_reproduces_the_reference_within_half_a_percent(ema):
    swim = frog.simulate(frog.Frog(**frog.PAPER_CHECK, ankle_ema=ema))
    p = paper_check.paper_equivalent(swim)
    assert p.ema == pytest.approx(ema, rel=0.05)  # R is the ankle to the web's centre of pressure
    truth = run(p, engine_name="reference")
    # The reference ends where the free ankle lets the CE reach its length floor.
    ours = summarize(derive(outputs._within(swim.states["left/plantaris/"], 0.0, truth.trace.ended_at_s)))
    assert metrics.worst_scaled_error(ours, truth.metrics) <= 1.0, (ours, truth.metrics)
    assert ours.classification == truth.metrics.classification
    assert ours.ce_work_J == pytest.approx(truth.metrics.ce_work_J, rel=5e-3)


def test_a_blade_element_pushes_along_its_normal_only(free):
    for name, force in free.blade_force_N.items():
        v = free.blade_velocity_m_per_s[name]
        power = np.einsum("ij,ij->i", force, v)
        assert (power <= 1e-15).all(), name  # drag only ever takes energy
    foot = free.blade_force_N["frog_left_foot_drag"]
    assert np.abs(foot[:, 2]).max() == 0.0  # the web's normal stays in the swimming plane


@pytest.mark.slow
def test_the_energy_budget_closes_as_the_step_shrinks():
    closures = [
        outputs.budget(frog.simulate(frog.Frog(strokes=1, timestep_s=dt))).closure for dt in (2.5e-5, 1.25e-5)
    ]
    # The knee's soft limit and the CE's force kink: first order in dt.
    assert closures[0] < 0.04 and closures[1] < 0.6 * closures[0], closures


def test_swim_json_trace_and_plot(tmp_path):
    trace, plot = tmp_path / "swim.csv", tmp_path / "swim.png"
    period = period_study.SERVED_PERIODS_S[0]  # the shortest the model serves
    options = ("--strokes", "2", "--period", f"{period:g}", "--trace", str(trace), "--plot", str(plot))
    done = _hillmt("swim", "--json", *options)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert set(out) >= {
        "units",
        "joints",
        "strokes",
        "body_length_m",
        "body_displacement_m",
        "body_peak_speed_m_per_s",
        "body_peak_speed_body_lengths_per_s",
        "worst_time_beyond_limit_share",
        "worst_beyond_limit_rad",
        "power_strokes",
        "contacts",
        "activation_overlap_share_of_cycle",
        "plantaris_ankle_ema",
        "mass",
        "stiff_modes",
    }
    assert [s["forward"] for s in out["power_strokes"]] == [s["displacement_m"] > 0 for s in out["strokes"]]
    # Every power stroke's figures, and their means over the strokes after the first (issue 41).
    assert all(set(s) == {*strokes.STROKE_FIELDS, "forward"} for s in out["power_strokes"])
    later = out["power_strokes"][1]
    assert out["validation"]["extension_duration_s"] == pytest.approx(
        later["extension_duration_s"], rel=1e-12
    )
    assert out["validation"]["com_peak_speed_m_per_s"] == pytest.approx(
        later["peak_speed_m_per_s"], rel=1e-12
    )
    assert set(out["validation"]) >= set(outputs.PER_STROKE)
    assert set(out["units"]) == set(frog.UNIT_PREFIXES)
    for unit in out["units"].values():
        assert tuple(unit) == (*metrics.NAMES, "max_ce_strain")
    assert set(out["joints"]) == {frog.joint_name(s, j) for s in anatomy.SIDES for j in anatomy.JOINTS}
    for joint in out["joints"].values():
        assert set(joint) == {"range_rad", "limit_rad", "time_beyond_limit_s", "max_beyond_limit_rad"}
    assert [s["start_s"] for s in out["strokes"]] == [0.0, period]
    assert set(out["strokes"][0]) == {
        "start_s",
        "end_s",
        "displacement_m",
        "peak_speed_m_per_s",
        "thrust_impulse_N_s",
    }
    speed = out["body_peak_speed_m_per_s"]
    assert out["body_peak_speed_body_lengths_per_s"] == pytest.approx(speed / out["body_length_m"])
    frame = pd.read_csv(trace)
    assert frame["body_x_m"].iloc[-1] == pytest.approx(out["body_displacement_m"], rel=1e-8)
    assert plot.stat().st_size > 0


@pytest.mark.parametrize(
    "args, message",
    [
        (["--body", "floating"], "--body must be one of free, fixed"),
        (["--period", "0.9"], "--period must be within 0.23-0.76 s"),
        (["--strokes", "0"], "--strokes"),
        (["--trace", "/no/such/dir/t.csv"], "--trace: directory"),
        (["--speed", "3"], "unrecognized arguments"),
    ],
)
def test_swim_bad_input_is_one_line_and_exit_2(args, message):
    done = _hillmt("swim", *args)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and message in done.stderr, done.stderr
    assert "Traceback" not in done.stderr


def _hillmt(*args, env=None):
    return subprocess.run([HILLMT, *args], capture_output=True, text=True, env=env or os.environ, timeout=600)


def _gl_problem() -> str | None:
    """Why offscreen rendering cannot work here, or None where it can."""
    import sys

    from hillmt_mj.studies.frog import render

    probe = "import mujoco; mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 16, 16)"
    env = {**os.environ, "MUJOCO_GL": render.gl_backend()}
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=120)
    if done.returncode == 0:
        return None
    lines = done.stderr.strip().splitlines() or ["no output"]
    return f"no offscreen OpenGL (MUJOCO_GL={env['MUJOCO_GL']}): {lines[-1]}"


@pytest.mark.slow
def test_swim_video_is_written_and_rendering_does_not_change_the_run(tmp_path):
    problem = _gl_problem()
    if problem:
        pytest.skip(problem)
    pytest.importorskip("imageio_ffmpeg", reason="the [video] extra is not installed")
    video = tmp_path / "swim.mp4"
    period = f"{period_study.SERVED_PERIODS_S[0]:g}"  # short, and served
    done = _hillmt("swim", "--strokes", "2", "--period", period, "--json", "--video", str(video))
    assert done.returncode == 0, done.stderr
    assert video.stat().st_size > 10_000
    assert video.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    plain = _hillmt("swim", "--strokes", "2", "--period", period, "--json")
    assert json.loads(done.stdout) == json.loads(plain.stdout)


@pytest.mark.slow
def test_swim_video_without_gl_is_one_line_and_exit_2(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"  # needs a display, which this environment no longer has
    trace = tmp_path / "t.csv"
    done = _hillmt(
        "swim", "--strokes", "1", "--video", str(tmp_path / "k.mp4"), "--trace", str(trace), env=env
    )
    if done.returncode == 0:
        pytest.skip("GLFW found a display here: no way to take GL away")
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "no offscreen OpenGL" in done.stderr
    assert not trace.exists()  # refused before the swim, whose trace is written first


def test_the_drawn_unit_of_the_pulley_scene_changes_no_physics():
    from hillmt_mj.model import files

    plain = mujoco.MjModel.from_xml_path(str(files.MODEL_XML))
    scene = mujoco.MjModel.from_xml_path(str(files.SCENE_XML))
    for name in ("hillmt_scene_ce", "hillmt_scene_tendon"):
        g = scene.geom(name)
        assert g.bodyid[0] == 0 and g.contype[0] == 0 and g.conaffinity[0] == 0  # static world, no contact
    runs = []
    for m in (plain, scene):
        d = mujoco.MjData(m)
        with hillmt_mj.installed(hillmt_mj.Controller(m), d):
            d.ctrl[m.actuator("hillmt_mtu").id] = 1.0
            mujoco.mj_step(m, d, 2000)
        runs.append((d.qpos.copy(), d.act.copy()))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


def test_the_frog_scene_is_the_frog_file_plus_scenery():
    plain = frog.build(frog.Frog(strokes=1))
    scene = frog.build(frog.Frog(strokes=1), path=frog.FROG_SCENE_XML)
    assert (plain.nq, plain.nv, plain.nu, plain.na, plain.nbody) == (
        scene.nq,
        scene.nv,
        scene.nu,
        scene.na,
        scene.nbody,
    )
    assert np.array_equal(plain.body_mass, scene.body_mass) and np.array_equal(plain.qpos0, scene.qpos0)


@pytest.mark.slow
def test_the_stills_are_rendered_by_the_code(tmp_path):
    import sys

    problem = _gl_problem()
    if problem:
        pytest.skip(problem)
    done = subprocess.run(
        [sys.executable, "-m", "hillmt_mj.studies.frog.render", "stills", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    import matplotlib.image

    for path in (tmp_path / "frog" / "frog.png", tmp_path / "pulley.png"):
        image = matplotlib.image.imread(path)
        assert image.shape[:2] == (720, 960) and image[..., :3].std() > 0.05  # not a blank frame
    for path in (tmp_path / "frog" / "frog.png", tmp_path / "pulley.png"):
        # Every still draws its active CEs red.
        pixels = matplotlib.image.imread(path)[..., :3]
        red = (pixels[..., 0] > 0.6) & (pixels[..., 1] < 0.3) & (pixels[..., 2] < 0.3)
        assert red.sum() > 200, path


def test_the_joints_passive_tissue_is_a_dead_band_spring_of_the_strongest_muscles_moment():
    m = frog.build(frog.Frog(strokes=1))
    k = anatomy.tissue_stiffness_N_m_per_rad()
    # The hip extensor's 10 N on its 3 mm arm, held at the limit by the last 0.25 rad.
    assert k == pytest.approx(10.0 * 0.003 / 0.25, rel=1e-12)
    d = mujoco.MjData(m)
    for side in anatomy.SIDES:
        for name in anatomy.JOINTS:
            joint = m.joint(frog.joint_name(side, name))
            tendon = m.tendon(frog.tissue_name(side, name))
            low, high = m.jnt_range[joint.id]
            np.testing.assert_allclose(
                m.tendon_lengthspring[tendon.id], [m.qpos0[joint.qposadr[0]], high - 0.25]
            )
            for q, past in (
                (high - 0.25 + 0.1, 0.1),
                (high - 0.3, 0.0),
                (m.qpos0[joint.qposadr[0]] - 0.05, -0.05),
            ):
                d.qpos[:] = m.qpos0
                d.qpos[joint.qposadr[0]] = q
                d.qvel[:] = 0.0
                mujoco.mj_forward(m, d)
                spring = m.jnt_stiffness[joint.id] * (q - m.qpos_spring[joint.qposadr[0]])
                passive = d.qfrc_passive[joint.dofadr[0]] + spring  # the joint's own weak spring apart
                assert passive == pytest.approx(-k * past, abs=1e-12), (side, name, q)
                assert replay.tissue_energy_J(m, d.ten_length) == pytest.approx(0.5 * k * past**2, abs=1e-15)


def test_the_flexors_start_at_their_tone_and_keep_it_exactly_until_their_burst(fixed):
    # Twice the extensors' tone (anatomy.FLEXOR_TONE_RATIO), activation F_tone / F_max.
    before = fixed.time_s < fixed.frog.flexor_onset_s
    for prefix, states in fixed.states.items():
        spec = next(s for s in anatomy.MUSCLES if s.name == prefix.split("/")[1])
        if spec.group == "flexor":
            np.testing.assert_array_equal(
                states.activation[before], 2.0 * anatomy.RESTING_FORCE_N / spec.muscle.f_max_N
            )
