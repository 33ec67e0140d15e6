"""The unit as a MuJoCo component: `attach` to any joint, `add_drag` on any site.

The host here is the test's own, built with MjSpec: a crank of inertia m R^2
on a hinge, a drag site at radius R, and a unit spanning the hinge at moment
arm r. That is the paper's pulley-and-plate at EMA = r/R with no coupling
constraint, so the reference's ODE must describe it.
"""

import copy
import pathlib
import pickle
import re
import warnings

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.params import Muscle
from hillmt_mj.sim import reference
from hillmt_mj.sim.metrics import summarize, worst_scaled_error
from hillmt_mj.sim.states import States, excitation
from hillmt_mj.sim.traces import derive
from tests.helpers import CONDITIONS, DT_S, crank_host, run_host

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _quat(axis, angle_rad):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return [np.cos(angle_rad / 2), *(np.sin(angle_rad / 2) * axis)]


def crank_states(m, i, p, qpos, qvel, act) -> States:
    """Crank i's run as the paper's states: the rim is the plate, x = R theta."""
    unit = next(u for u in hillmt_mj.Controller(m).units if u.prefix == f"u{i}/")
    joint = m.joint(f"hinge{i}")
    theta, omega = qpos[:, joint.qposadr[0]], qvel[:, joint.dofadr[0]]
    t = np.arange(len(theta)) * m.opt.timestep
    return States(
        params=p,
        time_s=t,
        excitation=excitation(p, t),
        activation=act[:, unit.activation_adr],
        ce_length_m=act[:, unit.ce_adr],
        mt_length_m=-p.in_lever_m * theta,
        mt_velocity_m_per_s=-p.in_lever_m * omega,
        load_position_m=p.out_lever_m * theta,
        load_velocity_m_per_s=p.out_lever_m * omega,
        engine="mujoco",
        timestep_s=m.opt.timestep,
    )


@pytest.fixture(scope="module")
def cranks():
    m = crank_host(CONDITIONS).compile()
    return m, run_host(m, CONDITIONS[0])


def test_a_unit_on_a_hinge_is_the_paper_model(cranks):
    m, (_, qpos, qvel, act) = cranks
    for i, p in enumerate(CONDITIONS):
        ours = summarize(derive(crank_states(m, i, p, qpos, qvel, act)))
        truth = summarize(derive(reference.simulate(p, sample_dt_s=DT_S)))
        assert worst_scaled_error(ours, truth) <= 1.0, (p, ours, truth)
        assert ours.classification == truth.classification


@pytest.mark.parametrize(
    "quat",
    [_quat([0, 0, 1], np.pi / 2), _quat([0, 0, 1], np.pi), _quat([1, 0, 0], np.pi), _quat([1, 1, 0], 0.7)],
    ids=["turned-90", "turned-180", "mirrored", "tilted"],
)
def test_results_do_not_depend_on_the_hosts_orientation(cranks, quat):
    m, (_, qpos, _, act) = cranks
    turned = crank_host(CONDITIONS, quat=quat).compile()
    _, qpos2, _, act2 = run_host(turned, CONDITIONS[0])
    np.testing.assert_allclose(qpos2, qpos, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(act2, act, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("angle_rad", [np.pi / 2, np.pi])
def test_a_turned_paper_unit_keeps_its_drag(angle_rad):
    """The paper unit (joint=None) placed at a turned frame: the same run, to 1e-9."""
    p = CONDITIONS[0]
    runs = []
    for quat in ([1.0, 0.0, 0.0, 0.0], _quat([0, 0, 1], angle_rad)):
        spec = crank_host([])
        hillmt_mj.attach(spec, prefix="paper/", params=p, frame=spec.worldbody.add_frame(quat=quat))
        _, qpos, _, act = run_host(spec.compile(), p)
        runs.append((qpos, act))
    np.testing.assert_allclose(runs[1][0], runs[0][0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(runs[1][1], runs[0][1], rtol=1e-9, atol=1e-12)
    plate_m = runs[0][0][-1, 1]  # qpos: pulley angle (rad), plate position (m)
    assert 0.01 < plate_m < 1.0  # it moved forward, and did not run away


def test_drag_acts_in_the_world_frame_on_a_moving_body():
    """A site carried by a body that slides through still fluid feels -beta |v| v, world frame."""
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    cart = spec.worldbody.add_body(name="cart")
    cart.add_joint(name="cart_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
    cart.add_geom(size=[0.01, 0, 0], mass=0.1)
    arm = cart.add_body(name="arm")
    arm.add_joint(name="arm_hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    arm.add_geom(size=[0.01, 0, 0], mass=0.01, pos=[0.05, 0.0, 0.0])
    arm.add_site(name="tip", pos=[0.1, 0.0, 0.0])
    hillmt_mj.add_drag(spec, site="tip", beta_kg_per_m=0.5)
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qpos[1] = 0.4  # rad
    d.qvel[:] = [0.3, 2.0]  # m/s, rad/s
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        mujoco.mj_forward(m, d)
        xfrc = d.xfrc_applied.copy()
    # By hand: the tip's world velocity is the cart's plus omega x (tip - hinge).
    tip = d.site_xpos[m.site("tip").id]
    hinge = d.xanchor[m.joint("arm_hinge").id]
    v = np.array([0.3, 0.0, 0.0]) + np.cross([0.0, 0.0, 2.0], tip - hinge)
    force = -0.5 * np.linalg.norm(v) * v
    body = m.body("arm").id
    np.testing.assert_allclose(xfrc[body, :3], force, rtol=1e-12)
    np.testing.assert_allclose(xfrc[body, 3:], np.cross(tip - d.xipos[body], force), rtol=1e-12, atol=1e-15)
    assert not xfrc[m.body("cart").id].any()
    # Once uninstalled, no force is left behind.
    assert not d.xfrc_applied.any()


def test_drag_sites_on_one_body_add_up():
    """Two sites on one spinning body: its xfrc_applied row is the sum of both, by hand."""
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    wheel = spec.worldbody.add_body(name="wheel", pos=[0.1, 0.2, 0.0])
    wheel.add_joint(name="spin", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
    wheel.add_geom(size=[0.01, 0, 0], mass=0.01, pos=[0.01, 0.0, 0.0])
    for name, pos, beta in (("a", [0.05, 0.0, 0.0], 0.5), ("b", [0.0, -0.03, 0.01], 2.0)):
        wheel.add_site(name=name, pos=pos)
        hillmt_mj.add_drag(spec, site=name, beta_kg_per_m=beta)
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qvel[0] = 3.0  # rad/s
    body = m.body("wheel").id
    d.xfrc_applied[body] = 9.0  # whatever was there before is replaced, not added to
    controller = hillmt_mj.Controller(m)
    mujoco.mj_forward(m, d)
    with hillmt_mj.installed(controller, d):
        controller(m, d)
        anchor = d.xanchor[m.joint("spin").id]
        total = np.zeros(6)
        for name, beta in (("a", 0.5), ("b", 2.0)):
            p = d.site_xpos[m.site(name).id]
            v = np.cross([0.0, 0.0, 3.0], p - anchor)
            f = -beta * np.linalg.norm(v) * v
            total += np.concatenate([f, np.cross(p - d.xipos[body], f)])
        np.testing.assert_allclose(d.xfrc_applied[body], total, rtol=1e-12, atol=1e-15)
    assert not d.xfrc_applied.any()  # the block takes its drag back out


def test_host_actuators_and_callback_are_left_alone_and_chained():
    spec = crank_host(CONDITIONS[:1])
    spec.add_actuator(name="host_motor", target="hinge0", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    m = spec.compile()
    d = mujoco.MjData(m)
    calls = []

    def users(m_, d_):
        calls.append(d_.ctrl[m_.actuator("host_motor").id])

    controller = hillmt_mj.Controller(m, then=users)
    d.ctrl[m.actuator("host_motor").id] = 0.25
    d.xfrc_applied[m.body("world").id] = 0.0
    with hillmt_mj.installed(controller):
        mujoco.mj_step(m, d, 10)
    assert len(calls) == 40  # RK4: four callback calls per step, both callbacks each time
    assert set(calls) == {0.25}
    assert d.ctrl[m.actuator("host_motor").id] == 0.25


def test_two_different_units_in_one_host_run_as_each_alone():
    strong = CONDITIONS[1].replace(f_max_N=15.0, stiffness_N_per_m=2500.0)
    pair = crank_host([CONDITIONS[1], strong]).compile()
    _, qpos, _, act = run_host(pair, CONDITIONS[1])
    units = hillmt_mj.Controller(pair).units
    assert [u.muscle.f_max_N for u in units] == [10.0, 15.0]
    for i, p in enumerate([CONDITIONS[1], strong]):
        alone = crank_host([p]).compile()
        _, qpos1, _, act1 = run_host(alone, p)
        np.testing.assert_allclose(qpos[:, i], qpos1[:, 0], rtol=1e-12, atol=1e-15)
    assert not np.allclose(qpos[:, 0], qpos[:, 1])


def test_a_model_without_units_is_left_alone():
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><joint name='j'/><geom size='0.1'/></body></worldbody>"
        "<actuator><motor joint='j' name='motor'/></actuator></mujoco>"
    )
    d = mujoco.MjData(m)
    d.ctrl[:] = 0.7
    controller = hillmt_mj.Controller(m)
    assert controller.units == []
    with hillmt_mj.installed(controller):
        mujoco.mj_step(m, d, 5)
    np.testing.assert_array_equal(d.ctrl, [0.7])
    assert not d.xfrc_applied.any()


@pytest.mark.parametrize(
    "duplicate",
    [copy.copy, copy.deepcopy, lambda m: pickle.loads(pickle.dumps(m))],
    ids=["copy", "deepcopy", "pickle"],
)
def test_copies_of_a_model_are_driven_like_it(cranks, duplicate):
    m, (_, qpos, _, _) = cranks
    twin = duplicate(m)
    assert twin is not m
    _, qpos2, _, _ = run_host(twin, CONDITIONS[0], controller=hillmt_mj.Controller(m))
    np.testing.assert_array_equal(qpos2, qpos)


def test_rollout_over_a_model_and_its_copy():
    rollout = pytest.importorskip("mujoco.rollout")
    m = crank_host(CONDITIONS[:1]).compile()
    twin = copy.copy(m)
    n = 2000  # 0.2 s: the excitation is on from 0.1 s
    ctrl = np.zeros((2, n, m.nu))
    ctrl[:, 1000:, m.actuator("u0/hillmt_mtu").id] = 1.0
    d = mujoco.MjData(m)
    state0 = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(m, d, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    data = [mujoco.MjData(m), mujoco.MjData(m)]
    with hillmt_mj.installed(hillmt_mj.Controller(m), *data):
        states, _ = rollout.rollout([m, twin], data, np.tile(state0, (2, 1)), ctrl)
    assert np.abs(states[0, -1]).max() > 0.0
    np.testing.assert_array_equal(states[0], states[1])


def test_unvalidated_host_options_warn_once():
    spec = mujoco.MjSpec()  # MuJoCo's defaults: Euler at 2 ms
    body = spec.worldbody.add_body(name="b")
    body.add_joint(name="j", type=mujoco.mjtJoint.mjJNT_HINGE)
    body.add_geom(size=[0.01, 0, 0], mass=0.01)
    hillmt_mj.attach(spec, prefix="m/", joint="j", moment_arm_m=0.005)
    m = spec.compile()
    # The implicit unit step ("auto" on Euler) is validated at the host's 2 ms; the explicit rates are not.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hillmt_mj.Controller(m)
    with pytest.warns(UserWarning, match=r"integrator mjINT_EULER, timestep 0.002 s.*validated"):
        hillmt_mj.Controller(m, unit_step="explicit")
    m.opt.timestep = 0.005
    with pytest.warns(UserWarning, match=r"at timestep 0.005 s; they were validated.*<= 0.002 s under every"):
        hillmt_mj.Controller(m)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"joint": "nope", "moment_arm_m": 0.005}, hillmt_mj.ModelError, "no joint 'nope'"),
        ({"joint": "hinge0", "moment_arm_m": 0.0}, ValueError, "moment_arm_m"),
        ({"joint": "hinge0", "moment_arm_m": float("nan")}, ValueError, "moment_arm_m"),
        ({"prefix": "u0/", "joint": "hinge0", "moment_arm_m": 0.005}, hillmt_mj.ModelError, "already taken"),
        ({"moment_arm_m": 0.005}, ValueError, "goes with joint="),
        ({"params": Muscle()}, ValueError, "needs Params"),
    ],
)
def test_attach_refuses_bad_input_in_one_line(kwargs, error, message):
    spec = crank_host(CONDITIONS[:1])
    with pytest.raises(error, match=message) as info:
        hillmt_mj.attach(spec, **{"prefix": "new/", **kwargs})
    assert "\n" not in str(info.value)


def test_add_drag_refuses_bad_input():
    spec = crank_host(CONDITIONS[:1])
    with pytest.raises(hillmt_mj.ModelError, match="no site 'nope'"):
        hillmt_mj.add_drag(spec, site="nope", beta_kg_per_m=0.25)
    with pytest.raises(hillmt_mj.ModelError, match="has drag already"):
        hillmt_mj.add_drag(spec, site="rim0", beta_kg_per_m=0.25)
    with pytest.raises(ValueError, match="beta_kg_per_m"):
        hillmt_mj.add_drag(spec, site="rim0", beta_kg_per_m=-1.0)


def test_the_batch_and_the_standalone_model_are_built_by_attach():
    from hillmt_mj.model import pulley

    single = pulley.build_model(CONDITIONS[1])
    batch = pulley.build_batch(CONDITIONS[:2])
    spec = mujoco.MjSpec()
    spec.option.integrator, spec.option.timestep = mujoco.mjtIntegrator.mjINT_RK4, 1e-4
    spec.option.gravity = [0.0, 0.0, 0.0]
    for i, p in enumerate(CONDITIONS[:2]):
        hillmt_mj.attach(spec, prefix=f"c{i}/", params=p)
    by_hand = spec.compile()
    assert batch.nbody == by_hand.nbody and batch.nu == by_hand.nu
    for name in ("body_mass", "body_inertia", "actuator_gainprm", "eq_data", "wrap_prm", "numeric_data"):
        np.testing.assert_array_equal(getattr(batch, name), getattr(by_hand, name))
    assert [u.prefix for u in hillmt_mj.Controller(single).units] == [""]


def test_the_docs_example_runs():
    text = (ROOT / "docs" / "reuse.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks
    namespace: dict = {}
    exec(compile("\n".join(blocks), "docs/reuse.md", "exec"), namespace)  # noqa: S102
