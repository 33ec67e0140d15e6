"""The unit in a user's own model: every misuse loud, multi-joint tendons, state by name, schedules.

Each case goes through the public API (`hillmt_mj.*`) on hosts built here,
and is pinned by a hand value, an exact identity or the reference.
"""

from __future__ import annotations

import math
import threading

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.physics import muscle
from hillmt_mj.sim import mjstep
from hillmt_mj.sim.runs import run

R_M, BIG_R_M = 0.005, 0.05  # in-lever and rim radius (m): EMA 0.1
MASS_KG, BETA_KG_PER_M = 3e-3, 0.25
DT_S = 1e-4


def empty_host(*, degree: bool = False) -> mujoco.MjSpec:
    """A host with what the unit was validated for (RK4 at 1e-4 s), no gravity; angles in radians."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = degree
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = DT_S
    spec.option.gravity = [0.0, 0.0, 0.0]
    return spec


def crank(*, f_max_N: float = 10.0, ref_rad: float = 0.0, degree: bool = False) -> mujoco.MjSpec:
    """The paper's load as a crank: inertia m R^2 on a hinge, drag at R, a unit at moment arm r."""
    spec = empty_host(degree=degree)
    body = spec.worldbody.add_body(name="crank")
    body.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0], ref=ref_rad)
    body.mass, body.inertia = MASS_KG, [MASS_KG * BIG_R_M**2] * 3
    body.explicitinertial = True
    body.add_site(name="rim", pos=[0.0, -BIG_R_M, 0.0])
    hillmt_mj.attach(
        spec, prefix="leg/", params=hillmt_mj.Muscle(f_max_N=f_max_N), joint="hinge", moment_arm_m=R_M
    )
    hillmt_mj.add_drag(spec, site="rim", beta_kg_per_m=BETA_KG_PER_M)
    return spec


def steps(m, d, controller, n, *, u=None):
    """n steps under `controller`, the excitation held at u (None: as set); activations per step."""
    exc = m.actuator("leg/hillmt_mtu").id
    out = []
    with hillmt_mj.installed(controller, d):
        for _ in range(n):
            if u is not None:
                d.ctrl[exc] = u
            mujoco.mj_step(m, d)
            out.append(d.act.copy())
    return np.array(out)


@pytest.mark.parametrize("compiled", [False, True])
def test_no_rate_is_integrated_once_the_controller_is_gone(compiled):
    m = crank().compile()
    d = mujoco.MjData(m)
    steps(m, d, hillmt_mj.Controller(m, compiled=compiled), 2000, u=1.0)
    held = d.act.copy()
    assert held[m.actuator("leg/hillmt_mtu").actadr[0]] > 0.5
    d.ctrl[m.actuator("leg/hillmt_mtu").id] = 0.0
    mujoco.mj_step(m, d, 5000)  # a viewer-style loop, with no Controller installed
    np.testing.assert_array_equal(d.act, held)
    assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_act_dyn() is None
    assert mujoco.get_mjcb_act_bias() is None


def test_one_installation_at_a_time_from_any_thread():
    m = crank().compile()
    inside, release = threading.Event(), threading.Event()

    def hold():
        with hillmt_mj.installed(hillmt_mj.Controller(m)):
            inside.set()
            release.wait(30)

    thread = threading.Thread(target=hold)
    thread.start()
    assert inside.wait(30)
    try:
        with pytest.raises(hillmt_mj.InstallationError, match="another hillmt_mj Controller is installed"):
            with hillmt_mj.installed(hillmt_mj.Controller(m)):
                pass
    finally:
        release.set()
        thread.join()
    assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_act_dyn() is None
    assert mujoco.get_mjcb_act_bias() is None
    crank().compile()  # nothing left installed to break a compile
    # The same Controller again in its own thread (a block around record) is fine.
    controller = hillmt_mj.Controller(m)
    d = mujoco.MjData(m)
    with hillmt_mj.installed(controller, d):
        mjstep.record(m, d, controller, t_end_s=0.01)
    assert mujoco.get_mjcb_control() is None


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize(("outside", "inside"), [(2.0, 1.0), (-1.0, 0.0)])
def test_excitation_is_clamped_to_its_ctrlrange(compiled, outside, inside):
    m = crank().compile()
    runs = []
    for u in (outside, inside):
        d = mujoco.MjData(m)
        runs.append(steps(m, d, hillmt_mj.Controller(m, compiled=compiled), 1500, u=u))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert runs[0][:, m.actuator("leg/hillmt_mtu").actadr[0]].min() >= 0.0


@pytest.mark.parametrize("compiled", [False, True])
def test_an_edit_after_the_controller_is_built_is_seen(compiled):
    m = crank().compile()
    controller = hillmt_mj.Controller(m, compiled=compiled)
    m.numeric("leg/hillmt_f_max").data[0] = 20.0  # N, after the Controller read 10
    edited = steps(m, mujoco.MjData(m), controller, 1500, u=1.0)
    fresh = crank(f_max_N=20.0).compile()
    built = steps(fresh, mujoco.MjData(fresh), hillmt_mj.Controller(fresh, compiled=compiled), 1500, u=1.0)
    np.testing.assert_array_equal(edited, built)
    unedited = crank().compile()
    ten = steps(
        unedited, mujoco.MjData(unedited), hillmt_mj.Controller(unedited, compiled=compiled), 1500, u=1.0
    )
    assert not np.array_equal(ten, built)  # the edit mattered


def test_an_edit_of_another_model_it_drives_is_seen():
    # The plain path reads any model on first sight and remembers it; an edit of that model is seen too.
    m, other = crank().compile(), crank().compile()
    controller = hillmt_mj.Controller(m, compiled=False)
    controller.plan(other)
    other.numeric("leg/hillmt_f_max").data[0] = 20.0  # N
    edited = steps(other, mujoco.MjData(other), controller, 1500, u=1.0)
    fresh = crank(f_max_N=20.0).compile()
    built = steps(fresh, mujoco.MjData(fresh), hillmt_mj.Controller(fresh, compiled=False), 1500, u=1.0)
    np.testing.assert_array_equal(edited, built)


def crank_of_geoms() -> mujoco.MjSpec:
    """A crank with its inertia from a geom (MuJoCo 4.0.1's and 4.2.0's to_xml drop an API body's own)."""
    spec = empty_host(degree=True)
    body = spec.worldbody.add_body(name="crank")
    body.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    # A radius that the saved file writes in full, so that the reloaded inertia is the same double.
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.08, 0, 0], mass=MASS_KG)
    body.add_site(name="rim", pos=[0.0, -BIG_R_M, 0.0])
    hillmt_mj.attach(spec, prefix="leg/", joint="hinge", moment_arm_m=R_M)
    hillmt_mj.add_drag(spec, site="rim", beta_kg_per_m=BETA_KG_PER_M)
    return spec


def _same_runs(m, reloaded):
    a = steps(m, mujoco.MjData(m), hillmt_mj.Controller(m), 2000, u=1.0)
    b = steps(reloaded, mujoco.MjData(reloaded), hillmt_mj.Controller(reloaded), 2000, u=1.0)
    np.testing.assert_array_equal(a, b)


def test_a_model_saved_with_to_xml_reloads_and_runs_bit_identically():
    spec = crank_of_geoms()
    m = spec.compile()
    xml = spec.to_xml()
    assert 'forcerange="0 0"' not in xml
    reloaded = mujoco.MjModel.from_xml_string(xml)
    _same_runs(m, reloaded)
    # Plain MuJoCo steps it too; with no Controller the unit is inert.
    d = mujoco.MjData(reloaded)
    mujoco.mj_step(reloaded, d, 100)
    assert not d.act.any()


def test_a_model_saved_with_mj_savelastxml_reloads_and_runs_bit_identically(tmp_path):
    # mj_saveLastXML saves the model last loaded from XML: the package's paper unit file, say.
    m = mujoco.MjModel.from_xml_path(str(hillmt_mj.model.files.MODEL_XML))
    path = tmp_path / "saved.xml"
    mujoco.mj_saveLastXML(str(path), m)
    reloaded = mujoco.MjModel.from_xml_path(str(path))
    a = mjstep.record(m, mujoco.MjData(m), hillmt_mj.Controller(m), clock=hillmt_mj.Params(t_end_s=0.3))
    b = mjstep.record(
        reloaded, mujoco.MjData(reloaded), hillmt_mj.Controller(reloaded), clock=hillmt_mj.Params(t_end_s=0.3)
    )
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert np.ptp(a[0]) > 0.0


def test_the_paper_model_file_saved_reloads():
    m = hillmt_mj.sim.mjstep.pulley.build_model()
    path_xml = mujoco.MjSpec.from_file(str(hillmt_mj.model.files.MODEL_XML)).to_xml()
    assert "-inf" not in path_xml and 'forcerange="0 0"' not in path_xml
    mujoco.MjModel.from_xml_string(path_xml)
    assert m.actuator_forcerange[m.actuator("hillmt_mtu").id][0] < -1e9


def two_joint_limb(*, r_knee_m: float, r_ankle_m: float, knee_inertia_kg_m2: float) -> mujoco.MjSpec:
    """A thigh on a knee, a foot on an ankle; one unit spans both, drag at the foot's rim."""
    spec = empty_host()
    shank = spec.worldbody.add_body(name="shank")
    shank.add_joint(name="knee", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    shank.mass, shank.inertia = 1.0, [knee_inertia_kg_m2] * 3
    shank.explicitinertial = True
    foot = shank.add_body(name="foot")
    foot.add_joint(name="ankle", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    foot.mass, foot.inertia = MASS_KG, [MASS_KG * BIG_R_M**2] * 3
    foot.explicitinertial = True
    foot.add_site(name="rim", pos=[0.0, -BIG_R_M, 0.0])
    hillmt_mj.attach(spec, prefix="pl/", joint=("knee", "ankle"), moment_arm_m=(r_knee_m, r_ankle_m))
    hillmt_mj.add_drag(spec, site="rim", beta_kg_per_m=BETA_KG_PER_M)
    return spec


def test_a_two_joint_unit_puts_force_times_each_moment_arm_on_each_joint():
    m = two_joint_limb(r_knee_m=0.003, r_ankle_m=R_M, knee_inertia_kg_m2=1e-4).compile()
    d = mujoco.MjData(m)
    d.qpos[:] = [-0.2, -0.3]  # rad: both joints turned against the muscle, so the SEE is stretched
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        mujoco.mj_forward(m, d)
        state = hillmt_mj.unit_state(m, d, "pl/")
    tension_N = -d.actuator_force[m.actuator("pl/hillmt_mtu").id]
    # The MT length change is -sum r_i q_i; the SEE pulls k times it.
    assert state.mt_length_change_m == -(0.003 * -0.2 + R_M * -0.3)
    assert tension_N == pytest.approx(1250.0 * state.mt_length_change_m, rel=1e-12)
    assert state.force_N == tension_N
    knee, ankle = m.joint("knee").dofadr[0], m.joint("ankle").dofadr[0]
    assert d.qfrc_actuator[knee] == 0.003 * tension_N
    assert d.qfrc_actuator[ankle] == R_M * tension_N


def test_a_two_joint_unit_with_its_knee_held_is_the_paper_model_at_the_ankle():
    m = two_joint_limb(r_knee_m=0.003, r_ankle_m=R_M, knee_inertia_kg_m2=1e6).compile()
    d = mujoco.MjData(m)
    controller = hillmt_mj.Controller(m, excitation={"pl/": hillmt_mj.Bursts(0.1, 0.1)})
    recording = mjstep.record(m, d, controller, t_end_s=0.6)
    states = recording.unit_states()["pl/"]
    truth = run(
        hillmt_mj.Params(mass_kg=MASS_KG, beta_kg_per_m=BETA_KG_PER_M, ema=R_M / BIG_R_M),
        engine_name="reference",
    ).trace
    assert np.max(states["force_N"]) == pytest.approx(np.max(truth.mt_force_N), rel=5e-3)
    assert np.max(states["mt_power_W"]) == pytest.approx(np.max(truth.mt_power_W), rel=5e-3)
    assert np.max(states["ce_power_W"]) == pytest.approx(np.max(truth.ce_power_W), rel=5e-3)
    assert abs(recording[0][-1, m.joint("knee").qposadr[0]]) < 1e-6  # rad: the knee held


def test_the_see_is_at_rest_at_the_hosts_reference_pose():
    for degree, ref in ((False, 0.4), (True, math.degrees(0.4))):
        m = crank(ref_rad=ref, degree=degree).compile()
        d = mujoco.MjData(m)
        assert d.qpos[0] == pytest.approx(0.4, rel=1e-12)
        state = hillmt_mj.unit_state(m, d, "leg/")
        assert state.see_stretch_m == pytest.approx(0.0, abs=1e-15) and state.force_N == 0.0
        steps(m, d, hillmt_mj.Controller(m), 1000, u=0.0)
        assert d.qpos[0] == pytest.approx(0.4, abs=1e-12)  # no pull: the limb stays at its rest pose
    m = crank(ref_rad=0.4).compile()
    m.qpos0[0] = 0.1  # the reference pose moved under the unit
    m.tendon_length0[m.tendon("leg/hillmt_mt").id] = -R_M * 0.1
    with pytest.raises(hillmt_mj.ModelError, match="reference pose"):
        hillmt_mj.Controller(m)


def test_unit_state_is_the_raw_arrays_through_the_laws():
    m = crank().compile()
    d = mujoco.MjData(m)
    controller = hillmt_mj.Controller(m)
    steps(m, d, controller, 1500, u=1.0)
    with hillmt_mj.installed(controller, d):
        s = hillmt_mj.unit_state(m, d, "leg/")  # driven: inside the block
    assert s == hillmt_mj.unit_state(m, d, "leg/", driven=True)  # the same, read after the block
    act = d.act[m.actuator("leg/hillmt_mtu").actadr[0]]
    l_ce = d.act[m.actuator("leg/hillmt_mtu").actadr[0] + 1]
    q, w = d.qpos[0], d.qvel[0]
    stretch = -R_M * q - l_ce
    force = 1250.0 * stretch if stretch > 0 else 0.0
    assert s.driven and s.activation == act and s.excitation == 1.0
    # Lengths absolute, their changes from rest besides: lambda0 L_opt = 0.02 m is the rest of both.
    assert s.ce_length_m == 0.02 + l_ce and s.ce_length_change_m == l_ce
    assert s.mt_length_change_m == -R_M * q and s.mt_length_m == 0.02 + -R_M * q
    assert s.see_stretch_m == stretch and s.mt_velocity_m_per_s == -R_M * w
    assert s.force_N == pytest.approx(force, rel=1e-15)
    v = muscle.ce_shortening_velocity(force, act, f_max_N=10.0, v_max_m_per_s=0.18, capacity_scale=1.0)
    assert l_ce < 0.0 and v > 0.0  # shortening: the velocity is negative, as in the traces
    assert s.ce_velocity_m_per_s == -v
    assert s.mt_power_W == pytest.approx(force * R_M * w, rel=1e-12)
    assert s.ce_power_W == pytest.approx(force * v, rel=1e-12)
    assert s.see_power_W == pytest.approx(s.mt_power_W - s.ce_power_W, rel=1e-12)
    # Outside the block the unit is inert: the same lengths, its CE frozen, its SEE pulling nothing.
    inert = hillmt_mj.unit_state(m, d, "leg/")
    assert inert == hillmt_mj.unit_state(m, d, "leg/", driven=False) and not inert.driven
    assert (inert.ce_length_m, inert.mt_length_m, inert.see_stretch_m) == (
        s.ce_length_m,
        s.mt_length_m,
        s.see_stretch_m,
    )
    assert inert.mt_velocity_m_per_s == -R_M * w and inert.activation == act
    assert inert.ce_velocity_m_per_s == 0.0 and inert.force_N == 0.0
    assert inert.mt_power_W == inert.ce_power_W == inert.see_power_W == 0.0
    with pytest.raises(hillmt_mj.ModelError, match="no muscle-tendon unit 'arm/'"):
        hillmt_mj.unit_state(m, d, "arm/")


def test_unit_state_of_a_paper_unit_with_a_slack_tendon_measures_the_whole_mt():
    """On its own tendon the MT is the CE at rest (lambda0 L_opt) plus the slack length, plus the change."""
    spec = empty_host()
    body = spec.worldbody.add_body(name="crank")
    body.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    body.mass, body.inertia, body.explicitinertial = MASS_KG, [MASS_KG * BIG_R_M**2] * 3, True
    params = hillmt_mj.Muscle(optimal_fiber_length_m=0.025, tendon_slack_length_m=0.03)
    hillmt_mj.attach(spec, prefix="leg/", params=params, joint="hinge", moment_arm_m=R_M)
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    rest = hillmt_mj.unit_state(m, d, "leg/")
    assert rest.ce_length_m == pytest.approx(0.025, rel=1e-15) and rest.see_stretch_m == 0.0
    assert rest.mt_length_m == pytest.approx(0.025 + 0.03, rel=1e-15) and rest.mt_length_change_m == 0.0
    d.qpos[0] = 0.1
    mujoco.mj_forward(m, d)
    moved = hillmt_mj.unit_state(m, d, "leg/")
    assert moved.mt_length_change_m == pytest.approx(-R_M * 0.1, rel=1e-12)
    assert moved.mt_length_m == pytest.approx(0.055 - R_M * 0.1, rel=1e-12)


def test_unit_state_of_the_trace_is_the_traces_convention():
    """A unit on the paper's crank, recorded: its state arrays are the reference's traces, signs and all."""
    m = crank().compile()
    d = mujoco.MjData(m)
    controller = hillmt_mj.Controller(m, excitation={"leg/": hillmt_mj.Bursts(0.1, 0.1)})
    states = mjstep.record(m, d, controller, t_end_s=0.3).unit_states()["leg/"]
    truth = run(hillmt_mj.Params(t_end_s=0.3), engine_name="reference").trace
    rest = 0.02  # lambda0 L_opt (m)
    for field, trace in (
        ("ce_length_change_m", "ce_length_m"),
        ("ce_velocity_m_per_s", "ce_velocity_m_per_s"),
        ("mt_length_change_m", "mt_length_m"),
        ("mt_velocity_m_per_s", "mt_velocity_m_per_s"),
    ):
        ours, theirs = states[field], getattr(truth, trace)
        assert np.min(ours) == pytest.approx(np.min(theirs), rel=5e-3), field  # most negative: shortening
        assert np.min(theirs) < 0.0
    np.testing.assert_array_equal(states["ce_length_m"], rest + states["ce_length_change_m"])
    np.testing.assert_array_equal(states["mt_length_m"], rest + states["mt_length_change_m"])


def test_record_returns_every_units_state_as_arrays_and_a_frame():
    m = crank().compile()
    d = mujoco.MjData(m)
    controller = hillmt_mj.Controller(m, excitation={"leg/": hillmt_mj.Bursts(0.01, 0.01)})
    recording = mjstep.record(m, d, controller, t_end_s=0.03)
    qpos, qvel, act = recording
    states = recording.unit_states()["leg/"]
    final = hillmt_mj.unit_state(m, d, "leg/", driven=True)  # as the Controller stepped it
    for field in ("activation", "ce_length_m", "force_N", "mt_length_m", "mt_power_W"):
        assert states[field][-1] == getattr(final, field), field
    on = (recording.time_s >= 0.01 - DT_S / 2) & (recording.time_s < 0.02 - DT_S / 2)
    np.testing.assert_array_equal(states["excitation"], on.astype(float))
    frame = recording.frame()
    assert frame.shape == (len(qpos), 13)  # UnitState's fields less `driven`
    np.testing.assert_array_equal(frame[("leg/", "force_N")].to_numpy(), states["force_N"])


def _hand_run(m, u_of_step, n):
    d = mujoco.MjData(m)
    exc = m.actuator("leg/hillmt_mtu").id
    out = []
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        for k in range(n):
            d.ctrl[exc] = u_of_step(k)
            mujoco.mj_step(m, d)
            out.append(np.concatenate([d.qpos, d.act]))
    return np.array(out)


def _scheduled_run(m, schedule, n, *, compiled):
    d = mujoco.MjData(m)
    out = []
    with hillmt_mj.installed(hillmt_mj.Controller(m, excitation={"leg/": schedule}, compiled=compiled), d):
        for _ in range(n):
            mujoco.mj_step(m, d)  # no ctrl set by hand: the Controller runs the schedule
            out.append(np.concatenate([d.qpos, d.act]))
    return np.array(out)


@pytest.mark.parametrize("compiled", [False, True])
def test_bursts_match_ctrl_set_by_hand(compiled):
    m = crank().compile()
    n = 4000
    bursts = hillmt_mj.Bursts(0.05, 0.02, period_s=0.1, count=3, level=0.8)
    # By hand: 0.8 on steps [500 + 1000 j, 700 + 1000 j) for j < 3.
    by_hand = _hand_run(m, lambda k: 0.8 if k >= 500 and (k - 500) % 1000 < 200 and k < 3500 else 0.0, n)
    np.testing.assert_array_equal(_scheduled_run(m, bursts, n, compiled=compiled), by_hand)


@pytest.mark.parametrize("compiled", [False, True])
def test_breakpoints_match_ctrl_set_by_hand(compiled):
    m = crank().compile()
    points = [(0.02, 0.0), (0.05, 1.0), (0.1, 0.2)]
    schedule = hillmt_mj.Breakpoints(points)

    def by_hand(k):
        t = k * DT_S
        if t <= 0.02:
            return 0.0
        if t >= 0.1:
            return 0.2
        (t0, u0), (t1, u1) = (points[0], points[1]) if t < 0.05 else (points[1], points[2])
        return u0 + (u1 - u0) * (t - t0) / (t1 - t0)

    scheduled = _scheduled_run(m, schedule, 1500, compiled=compiled)
    hand = _hand_run(m, by_hand, 1500)
    # Accumulated time and k dt differ in the last bits, so the ramp agrees to rounding;
    # the held values and every burst edge agree exactly (above).
    np.testing.assert_allclose(scheduled, hand, rtol=1e-9, atol=1e-12)


def test_a_schedule_is_refused_for_a_unit_the_model_lacks():
    m = crank().compile()
    with pytest.raises(ValueError, match="names no unit"):
        hillmt_mj.Controller(m, excitation={"arm/": hillmt_mj.Bursts(0.1, 0.1)})
    with pytest.raises(ValueError, match="period_s"):
        hillmt_mj.Bursts(0.1, 0.1, count=3)
    with pytest.raises(ValueError, match="level"):
        hillmt_mj.Bursts(0.1, 0.1, level=2.0)


def test_sustained_excitation_warns_once_that_activation_passed_1_05():
    m = crank().compile()
    d = mujoco.MjData(m)
    controller = hillmt_mj.Controller(m)
    with pytest.warns(UserWarning, match="settles at u/b = 1.6") as caught:
        steps(m, d, controller, 10000, u=1.0)
        steps(m, d, controller, 100, u=1.0)
    assert sum("u/b" in str(w.message) for w in caught) == 1
    activation = d.act[m.actuator("leg/hillmt_mtu").actadr[0]]
    assert activation == pytest.approx(1.0 / 0.625, rel=1e-3)  # u/b after 1 s, 10 time constants


def test_a_saturating_activation_settles_at_one():
    # The documented way: a = 0.1 s, b = 1 keeps the paper's time constant a/b and settles at u.
    spec = crank()
    spec.numeric("leg/hillmt_act_a").data = [0.1]
    spec.numeric("leg/hillmt_act_b").data = [1.0]
    m = spec.compile()
    d = mujoco.MjData(m)
    steps(m, d, hillmt_mj.Controller(m), 10000, u=1.0)
    assert d.act[m.actuator("leg/hillmt_mtu").actadr[0]] == pytest.approx(1.0, rel=1e-4)


def test_the_small_ones():
    f = np.float32(10.0)
    assert hillmt_mj.Muscle(f_max_N=f).f_max_N == 10.0
    hillmt_mj.Params(onset_s=0.1, duration_s=0.2, t_end_s=0.3)  # 0.1 + 0.2 > 0.3 in floating point
    spec = crank()
    spec.worldbody.add_body(name="other").add_joint(name="q2", type=mujoco.mjtJoint.mjJNT_HINGE)
    hillmt_mj.attach(spec, prefix="np/", joint="q2", moment_arm_m=np.float64(0.004))
    for joint, arms in (((), ()), (("q2", 5), (0.004, 0.004))):
        with pytest.raises(ValueError, match="joint must be a joint's name or a tuple of names"):
            hillmt_mj.attach(spec, prefix="bad/", joint=joint, moment_arm_m=arms)
    with pytest.raises(ValueError, match="one moment arm"):
        hillmt_mj.attach(spec, prefix="bad/", joint=("q2", "hinge"), moment_arm_m=0.004)
    with pytest.raises(ValueError, match="frame= goes with the paper unit"):
        hillmt_mj.attach(spec, prefix="x/", joint="q2", moment_arm_m=0.004, frame=spec.worldbody)
    m = crank().compile()
    with pytest.raises(ValueError, match="needs the model's hillmt_mj.Controller"):
        mjstep.record(m, mujoco.MjData(m), None, t_end_s=0.01)


def test_other_models_named_through_their_data_are_driven_from_the_first_step():
    # mujoco.rollout over two different models: naming their mjData reads both before any step.
    rollout = pytest.importorskip("mujoco.rollout")
    ten, twenty = crank().compile(), crank(f_max_N=20.0).compile()
    exc = ten.actuator("leg/hillmt_mtu").id
    n = 1500
    ctrl = np.zeros((2, n, ten.nu))
    ctrl[:, :, exc] = 1.0
    state0 = np.zeros(mujoco.mj_stateSize(ten, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(ten, mujoco.MjData(ten), state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    data = [mujoco.MjData(ten), mujoco.MjData(twenty)]
    with hillmt_mj.installed(hillmt_mj.Controller(ten), *data):
        states, _ = rollout.rollout([ten, twenty], data, np.tile(state0, (2, 1)), ctrl)
    for i, m in enumerate((ten, twenty)):
        alone = steps(m, mujoco.MjData(m), hillmt_mj.Controller(m), n, u=1.0)
        np.testing.assert_array_equal(states[i, -1, 1 + m.nq + m.nv : 1 + m.nq + m.nv + m.na], alone[-1])
    assert not np.array_equal(states[0, -1], states[1, -1])


def test_simulate_refuses_a_burst_that_is_not_a_whole_number_of_steps():
    # 0.1 s is not a whole number of 3e-4 s steps: the burst's edge would fall between steps.
    with pytest.raises(ValueError, match="onset_s=0.1 s is not a whole number"):
        mjstep.simulate([hillmt_mj.Params(t_end_s=0.3)], timestep_s=3e-4)


def test_schedule_values_by_hand():
    # The kernel on hand values, edges included (what the runs above cannot reach: the ends
    # of a ramp that the ctrlrange would clamp, a periodic burst that happens once).
    from hillmt_mj.control import schedule

    def u(s, t_s):
        return schedule.value(s, t_s, timestep_s=1e-4)

    once = hillmt_mj.Bursts(0.1, 0.05, period_s=0.2, count=1, level=0.7)
    times_s = (0.0999, 0.1, 0.1499, 0.15, 0.3)
    assert [u(once, t) for t in times_s] == [0.0, 0.7, 0.7, 0.0, 0.0]
    forever = hillmt_mj.Bursts(0.0, 0.01, period_s=0.1, count=None)
    assert (u(forever, 5.0), u(forever, 5.0099), u(forever, 5.05)) == (1.0, 1.0, 0.0)
    ramp = hillmt_mj.Breakpoints([(0.1, 0.3), (0.2, 0.5), (0.3, 0.1), (0.4, 0.9)])
    assert (u(ramp, 0.0), u(ramp, 0.1), u(ramp, 0.2), u(ramp, 0.4), u(ramp, 1.0)) == (0.3, 0.3, 0.5, 0.9, 0.9)
    assert u(ramp, 0.15) == pytest.approx(0.4, rel=1e-12)
    assert u(ramp, 0.25) == pytest.approx(0.3, rel=1e-12)
    assert u(ramp, 0.35) == pytest.approx(0.5, rel=1e-12)


def test_a_joint_ref_changed_after_attach_is_refused_but_saved_rounding_is_not():
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    body = spec.worldbody.add_body(name="shank")
    body.add_joint(name="knee", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0], ref=0.4123457)
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01, 0, 0], mass=1e-3)
    hillmt_mj.attach(spec, prefix="leg/", joint="knee", moment_arm_m=0.0023)
    # Saved, the rest length and the ref are each rounded to 6 digits: still the same unit.
    saved = mujoco.MjModel.from_xml_string(spec.to_xml())
    assert [u.prefix for u in hillmt_mj.Controller(saved).units] == ["leg/"]
    spec.joint("knee").ref = 0.5  # rad: the unit's rest length no longer fits
    with pytest.raises(hillmt_mj.ModelError, match="a joint's ref changed after attach"):
        hillmt_mj.Controller(spec.compile())
