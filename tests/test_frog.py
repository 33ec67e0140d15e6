"""The swimming frog: mjcf/frog.xml, its assembly from the unit, the kick, `hillmt swim`, pictures.

Physics is pinned independently of the engine-vs-reference agreement: the
foot's water-relative velocity against a hand formula, the kinetic energy
against MuJoCo's mass matrix, the energy budget closing, and the mirror
symmetry of the two legs.
"""

import json
import os
import pathlib
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pandas as pd
import pytest

from hillmt_mj.model import files, readback
from hillmt_mj.params import Params
from hillmt_mj.sim import metrics
from hillmt_mj.sim.runs import run
from hillmt_mj.studies.frog import frog, frog_study, render
from tests.helpers import HILLMT

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "frog"


@pytest.fixture(scope="module")
def fixed():
    return frog.simulate(frog.Frog(body="fixed"))


@pytest.fixture(scope="module")
def free():
    return frog.simulate(frog.Frog(body="free"))


# --- the model file ---------------------------------------------------------------------------


def test_the_frog_file_loads_in_plain_mujoco_and_holds_no_muscle():
    m = mujoco.MjModel.from_xml_path(str(frog.FROG_XML))
    assert (m.nu, m.na, m.ntendon) == (0, 0, 0)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.opt.timestep <= 2.5e-4
    assert not m.opt.gravity.any()
    assert m.body_subtreemass[m.body("frog_torso").id] == pytest.approx(0.030)  # the 30 g frog
    for side in frog.SIDES:
        limb = m.body(f"frog_{side}_limb").id
        assert m.body_mass[limb] == pytest.approx(3e-3)
        # The foot's drag site at R = 5 cm from the hip, and the mass there with it.
        hip = m.joint(f"frog_{side}_hip").id
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        foot = d.site_xpos[m.site(f"frog_{side}_foot").id]
        assert np.linalg.norm(foot - d.xanchor[hip]) == pytest.approx(0.05)
        assert np.linalg.norm(d.xipos[limb] - d.xanchor[hip]) == pytest.approx(0.05)
        # The fin's area: 5 cm^2 (its half-sizes 11.18 mm).
        half = m.geom_size[m.geom(f"frog_{side}_fin").id]
        assert 4 * half[1] * half[2] == pytest.approx(5e-4, rel=1e-3)
    scene = mujoco.MjModel.from_xml_path(str(frog.FROG_SCENE_XML))
    assert scene.nq == m.nq and scene.ncam == 1


def test_every_name_in_the_frog_file_is_prefixed():
    root = ET.parse(frog.FROG_XML).getroot()
    names = [el.get("name") for el in root.iter() if el.get("name")]
    classes = [el.get("class") for el in root.iter("default") if el.get("class")]
    assert names and all(n.startswith("frog_") for n in names + classes)
    for path in (frog.FROG_XML, frog.FROG_SCENE_XML):
        assert path.parent == files.MJCF_DIR  # package data


def test_assembly_puts_a_unit_on_each_hip_and_drag_on_feet_and_torso():
    m = frog.build(frog.Frog(params=Params(ema=0.05, in_lever_m=2.5e-3, beta_kg_per_m=0.1)))
    units = {u.prefix: u for u in readback.find_units(m)}
    assert set(units) == set(frog.UNIT_PREFIXES)
    for side, prefix in zip(frog.SIDES, frog.UNIT_PREFIXES, strict=True):
        tendon = units[prefix].tendon
        wrap = m.tendon_adr[tendon]
        assert m.wrap_objid[wrap] == m.joint(f"frog_{side}_hip").id
        assert m.wrap_prm[wrap] == pytest.approx(-2.5e-3)  # -r
        assert units[prefix].params is None  # the frog's own bodies are the load
    drags = {m.site(d.site).name: d.beta_kg_per_m for d in readback.find_drags(m)}
    assert drags == {
        "frog_left_foot": 0.1,
        "frog_right_foot": 0.1,
        "frog_torso_drag": pytest.approx(frog.TORSO_BETA_KG_PER_M),
    }
    assert frog.TORSO_BETA_KG_PER_M == pytest.approx(0.25 * 1000 * 4e-4 / 2)


def test_a_bad_condition_is_refused():
    with pytest.raises(ValueError, match="body"):
        frog.Frog(body="floating")
    with pytest.raises(ValueError, match="torso_beta"):
        frog.Frog(torso_beta_kg_per_m=-1.0)


# --- the kick ---------------------------------------------------------------------------------


def test_with_the_body_fixed_a_limb_is_the_paper_model(fixed):
    truth = run(Params(), engine_name="reference").metrics
    engine = run(Params(), engine_name="mujoco").metrics
    for prefix in frog.UNIT_PREFIXES:
        ours = fixed.metrics[prefix]
        assert metrics.worst_scaled_error(ours, truth) <= 1.0, (ours, truth)
        assert metrics.worst_scaled_error(ours, engine) <= 1.0, (ours, engine)
        assert ours.classification == truth.classification


@pytest.mark.slow
@pytest.mark.parametrize("ema", [0.05, 0.025])
def test_with_the_body_fixed_a_limb_is_the_paper_model_at_every_ema(ema):
    params = frog_study.condition(ema)
    truth = run(params, engine_name="reference").metrics
    ours = frog.simulate(frog.Frog(params=params, body="fixed")).metrics["left/"]
    assert metrics.worst_scaled_error(ours, truth) <= 1.0, (ours, truth)
    assert ours.classification == truth.classification


def test_the_fixed_body_does_not_move_and_its_feet_are_the_plate(fixed):
    assert frog.summary(fixed)["body_displacement_m"] == 0.0
    assert not fixed.body_velocity_m_per_s.any()
    s = fixed.states["left/"]
    hip = fixed.model.joint("frog_left_hip")
    omega = fixed.qvel[:, hip.dofadr[0]]
    np.testing.assert_allclose(s.load_velocity_m_per_s, 0.05 * omega, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("body", ["fixed", "free"])
def test_left_and_right_are_mirror_images(request, body):
    swim = request.getfixturevalue(body)
    left, right = swim.states["left/"], swim.states["right/"]
    for field in (
        "activation",
        "ce_length_m",
        "mt_length_m",
        "mt_velocity_m_per_s",
        "load_position_m",
        "load_velocity_m_per_s",
    ):
        np.testing.assert_allclose(getattr(right, field), getattr(left, field), rtol=1e-9, atol=1e-12)
    lm, rm = swim.metrics["left/"].as_dict(), swim.metrics["right/"].as_dict()
    for name in metrics.NAMES:
        if isinstance(lm[name], float):
            assert rm[name] == pytest.approx(lm[name], rel=1e-9, abs=1e-15), name
        else:
            assert rm[name] == lm[name]
    # The feet's world velocities mirror in y: the net sideways force is zero.
    vl, vr = swim.foot_velocity_m_per_s["left/"], swim.foot_velocity_m_per_s["right/"]
    np.testing.assert_allclose(vr * [1, -1, 1], vl, rtol=1e-9, atol=1e-12)


def test_the_free_foot_meets_the_water_at_body_plus_sweep_velocity(free):
    """By hand: the left foot starts ahead of the hip (+x) and turns about +z by the hip angle."""
    hip = free.model.joint("frog_left_hip")
    theta, omega = free.qpos[:, hip.qposadr[0]], free.qvel[:, hip.dofadr[0]]
    v_body = free.body_velocity_m_per_s
    r_m = 0.05
    vx = v_body - r_m * omega * np.sin(theta)
    vy = r_m * omega * np.cos(theta)
    speed = np.hypot(vx, vy)
    np.testing.assert_allclose(
        np.abs(free.states["left/"].load_velocity_m_per_s), speed, rtol=1e-9, atol=1e-12
    )
    # The body moves forwards during the power stroke, and does move the foot's water speed.
    assert free.body_position_m.max() > 0.01
    kick = slice(1500, 2500)  # 0.15 to 0.25 s
    assert (v_body[kick] > 0).all()
    assert np.abs(speed[kick] - np.abs(r_m * omega[kick])).max() > 0.05


def test_kinetic_energy_is_the_mass_matrix_quadratic_form(free):
    m = free.model
    d = mujoco.MjData(m)
    torso_kg = m.body_mass[m.body("frog_torso").id]
    for k in (1500, 2200, 4000):
        d.qpos[:], d.qvel[:] = free.qpos[k], free.qvel[k]
        mujoco.mj_forward(m, d)
        mv = np.zeros(m.nv)
        mujoco.mj_mulM(m, d, mv, d.qvel)
        total = sum(e[k] for e in free.kinetic_energy_J.values())
        assert total == pytest.approx(0.5 * d.qvel @ mv, rel=1e-9)
        torso = free.kinetic_energy_J["frog_torso"][k]
        assert torso == pytest.approx(0.5 * torso_kg * free.body_velocity_m_per_s[k] ** 2, rel=1e-9)


@pytest.mark.parametrize("body", ["fixed", "free"])
def test_the_energy_budget_closes(request, body):
    swim = request.getfixturevalue(body)
    budget = frog.budget(swim)
    assert budget.closure < 0.01
    work = budget.ce_work_J.max()
    assert work > 0.02  # J: the kick did work (two CEs of ~25 mJ each)
    assert budget.see_energy_J.max() > 0.01 * work  # each term is big enough for the test to see it
    assert budget.limb_kinetic_J.max() > 0.01 * work
    assert budget.foot_drag_J[-1] > 0.5 * work
    if body == "free":
        assert budget.body_kinetic_J.max() > 0.01 * work
        assert budget.body_drag_J[-1] > 0.01 * work
    else:
        assert not budget.body_kinetic_J.any() and not budget.body_drag_J.any()


# --- the console script -----------------------------------------------------------------------


def _hillmt(*args, env=None):
    return subprocess.run([HILLMT, *args], capture_output=True, text=True, env=env, timeout=600)


def test_swim_json_trace_and_plot(tmp_path):
    trace, plot = tmp_path / "kick.csv", tmp_path / "kick.png"
    done = _hillmt("swim", "--json", "--trace", str(trace), "--plot", str(plot))
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert set(out) >= {"units", "body_displacement_m", "body_peak_speed_m_per_s", "timestep_s"}
    assert set(out["units"]) == {"left/", "right/"}
    for unit in out["units"].values():
        assert tuple(unit) == metrics.NAMES
    assert out["body_displacement_m"] != 0.0 and out["body_peak_speed_m_per_s"] > 0.0
    assert out["timestep_s"] == 1e-4
    frame = pd.read_csv(trace)
    assert {"time_s", "body_position_m", "left/mt_power_W", "right/ce_power_W"} <= set(frame.columns)
    assert frame["body_position_m"].iloc[-1] == pytest.approx(out["body_displacement_m"], rel=1e-8)
    assert plot.stat().st_size > 0


def test_swim_with_the_body_fixed_moves_it_not_at_all():
    done = _hillmt("swim", "--body", "fixed", "--json")
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["body_displacement_m"] == 0.0 and out["body_peak_speed_m_per_s"] == 0.0


@pytest.mark.parametrize(
    "args, message",
    [
        (["--body", "floating"], "--body must be one of free, fixed"),
        (["--trace", "/no/such/dir/t.csv"], "--trace: directory"),
        (["--video", "/no/such/dir/k.mp4"], "--video: directory"),
        (["--speed", "3"], "unrecognized arguments"),
    ],
)
def test_swim_bad_input_is_one_line_and_exit_2(args, message):
    done = _hillmt("swim", *args)
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and message in done.stderr
    assert "Traceback" not in done.stderr


def _gl_problem() -> str | None:
    """Why offscreen rendering cannot work here, or None where it can."""
    probe = "import mujoco; mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 16, 16)"
    env = {**os.environ, "MUJOCO_GL": render.gl_backend()}
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, timeout=120)
    if done.returncode == 0:
        return None
    lines = done.stderr.strip().splitlines() or ["no output"]
    return f"no offscreen OpenGL (MUJOCO_GL={env['MUJOCO_GL']}): {lines[-1]}"


@pytest.mark.slow
def test_swim_video_is_a_non_empty_mp4_and_rendering_does_not_change_the_run(tmp_path):
    problem = _gl_problem()
    if problem:
        pytest.skip(problem)
    pytest.importorskip("imageio_ffmpeg", reason="the [video] extra is not installed")
    video = tmp_path / "kick.mp4"
    done = _hillmt("swim", "--body", "fixed", "--json", "--video", str(video))
    assert done.returncode == 0, done.stderr
    assert video.stat().st_size > 10_000
    assert video.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    plain = _hillmt("swim", "--body", "fixed", "--json")
    assert json.loads(done.stdout) == json.loads(plain.stdout)


@pytest.mark.slow
def test_swim_video_without_gl_is_one_line_and_exit_2(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "glfw"  # needs a display, which this environment no longer has
    done = _hillmt("swim", "--video", str(tmp_path / "k.mp4"), env=env)
    if done.returncode == 0:
        pytest.skip("GLFW found a display here: no way to take GL away")
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "no offscreen OpenGL" in done.stderr
    assert not (tmp_path / "k.mp4").exists() or (tmp_path / "k.mp4").stat().st_size == 0


# --- pictures and the study -------------------------------------------------------------------


def test_the_drawn_unit_of_the_pulley_scene_changes_no_physics():
    plain = mujoco.MjModel.from_xml_path(str(files.MODEL_XML))
    scene = mujoco.MjModel.from_xml_path(str(files.SCENE_XML))
    for name in ("hillmt_scene_ce", "hillmt_scene_tendon"):
        g = scene.geom(name)
        assert g.bodyid[0] == 0 and g.contype[0] == 0 and g.conaffinity[0] == 0  # static world, no contact
    runs = []
    for m in (plain, scene):
        d = mujoco.MjData(m)
        with frog.hillmt_mj.installed(frog.hillmt_mj.Controller(m), d):
            d.ctrl[m.actuator("hillmt_excitation").id] = 1.0
            mujoco.mj_step(m, d, 2000)
        runs.append((d.qpos.copy(), d.act.copy()))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


@pytest.mark.slow
def test_the_stills_are_rendered_by_the_code(tmp_path):
    problem = _gl_problem()
    if problem:
        pytest.skip(problem)
    done = subprocess.run(
        [sys.executable, "-m", "hillmt_mj.render", "stills", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    import matplotlib.image

    for path in (tmp_path / "frog" / "frog.png", tmp_path / "pulley.png"):
        image = matplotlib.image.imread(path)
        assert image.shape[:2] == (720, 960) and image[..., :3].std() > 0.05  # not a blank frame
    # The CE is drawn red in the pulley still.
    pulley = matplotlib.image.imread(tmp_path / "pulley.png")[..., :3]
    red = (pulley[..., 0] > 0.6) & (pulley[..., 1] < 0.3) & (pulley[..., 2] < 0.3)
    assert red.sum() > 500


def test_the_committed_study_page_is_what_its_tables_give(tmp_path):
    for name in ("study.csv", "traces_fixed.csv", "traces_free.csv", "budget_fixed.csv", "budget_free.csv"):
        shutil.copy(DOCS / name, tmp_path / name)
    frog_study.report(tmp_path)
    assert (tmp_path / "FROG.md").read_text() == (DOCS / "FROG.md").read_text()
    frog_study.draw(tmp_path)
    for name in ("kick.png", "ema.png", "budget.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_the_committed_study_closes_its_budget_and_matches_the_reference():
    study = pd.read_csv(DOCS / "study.csv")
    assert len(study) == 6 and set(study["body"]) == {"free", "fixed"}
    assert (study["budget_closure"] < 0.01).all()
    fixed_rows = study[study["body"] == "fixed"]
    assert (fixed_rows["worst_scaled_error_vs_reference"] <= 1.0).all()
    assert (fixed_rows["classification"] == fixed_rows["reference_classification"]).all()
    assert (fixed_rows["body_displacement_m"] == 0.0).all()


@pytest.mark.slow
def test_the_study_reproduces_its_committed_tables(tmp_path):
    done = _hillmt("swim-study", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    ours, committed = pd.read_csv(tmp_path / "study.csv"), pd.read_csv(DOCS / "study.csv")
    assert list(ours.columns) == list(committed.columns)
    for column in ours.columns:
        if not pd.api.types.is_numeric_dtype(ours[column]):
            assert (ours[column] == committed[column]).all(), column
        else:
            np.testing.assert_allclose(ours[column], committed[column], rtol=1e-6, atol=1e-12, err_msg=column)
