"""The unit without a Controller: inert, and said so; a compiled Controller called directly; the SEE's bias.

Issue 29: a compiled `Controller(m)(m, d)` called before any `installed`
block crashed the process (the compiled table held no byte offsets yet), and
without a Controller the SEE still pulled at k on its frozen CE (57.7 N on a
0.5 kg arm) while `unit_state` reported the CE moving.
"""

from __future__ import annotations

import pathlib
import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.control import see
from tests.helpers import hanging_arm

DT_S = 1e-4
REPO = pathlib.Path(__file__).resolve().parent.parent


def arm(*, unit: bool) -> mujoco.MjSpec:
    return hanging_arm(unit=unit, timestep_s=DT_S)


def _swing(m, d, n):
    out = np.empty(n)
    for k in range(n):
        mujoco.mj_step(m, d)
        out[k] = d.qpos[0]
    return out


def test_a_compiled_controller_called_directly_first_thing_in_a_process_works():
    # In a subprocess: a segfault there is a failed test here, not a dead pytest.
    script = textwrap.dedent(
        """
        import mujoco, numpy as np, hillmt_mj
        from tests.helpers import hanging_arm
        m = hanging_arm(unit=True, timestep_s=1e-4).compile()
        ours, plain = mujoco.MjData(m), mujoco.MjData(m)
        for d in (ours, plain):
            d.qpos[0] = 0.3  # rad: the MT stretched by 6 mm, so the rates are not zero
            d.ctrl[m.actuator("u/hillmt_excitation").id] = 1.0
            mujoco.mj_forward(m, d)
        # Called directly (a Controller runs only inside its block), the first Controllers of the process.
        pairs = ((hillmt_mj.Controller(m), ours), (hillmt_mj.Controller(m, compiled=False), plain))
        for controller, d in pairs:
            with hillmt_mj.installed(controller, d):
                controller(m, d)
        assert np.array_equal(ours.ctrl, plain.ctrl), (ours.ctrl, plain.ctrl)
        print("rates", *ours.ctrl)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300, cwd=REPO
    )
    assert out.returncode == 0, out.stderr[-2000:]
    rates = [float(x) for x in out.stdout.split()[1:]]
    # Activation rate (u - b act) / a at act = 0, u = 1: 1 / 0.0625 s = 16 /s; the CE lengthens (> 0).
    assert rates[1] == pytest.approx(16.0, rel=1e-12) and rates[2] > 0.0


def test_without_a_controller_the_unit_is_inert_and_the_arm_swings_as_if_it_had_none():
    n = round(1.0 / DT_S)
    plain = arm(unit=False).compile()
    free = _swing(plain, mujoco.MjData(plain), n)
    m = arm(unit=True).compile()
    d = mujoco.MjData(m)
    held = _swing(m, d, n)
    # The unit adds exactly nothing: zero force on a tendon of zero passive stiffness, so every
    # qpos is the plain model's to the bit (a SEE pulling at k on the frozen CE swung it to 1.5 rad).
    np.testing.assert_array_equal(held, free)
    assert np.max(free) == pytest.approx(np.pi, abs=1e-3)  # a frictionless pendulum from horizontal
    assert not d.actuator_force.any() and not d.act.any()
    state = hillmt_mj.unit_state(m, d, "u/")
    # Inert, at hand values: the CE frozen at its rest lambda0 L_opt = 0.02 m, the MT stretched by
    # r q = 0.02 q, the SEE pulling nothing whatever its stretch.
    q, w = d.qpos[0], d.qvel[0]
    assert not state.driven
    assert state.ce_length_m == 0.02 and state.ce_length_change_m == 0.0 and state.ce_velocity_m_per_s == 0.0
    assert state.mt_length_change_m == 0.02 * q and state.mt_length_m == 0.02 + 0.02 * q
    assert state.mt_velocity_m_per_s == 0.02 * w and state.see_stretch_m == 0.02 * q
    assert state.force_N == 0.0 and state.mt_power_W == 0.0 and state.ce_power_W == 0.0


def test_under_a_controller_the_same_arm_is_held_by_its_unit():
    # The other side of the test above: with the Controller the SEE pulls, and unit_state says so.
    m = arm(unit=True).compile()
    d = mujoco.MjData(m)
    d.ctrl[m.actuator("u/hillmt_excitation").id] = 1.0  # at rest the massless CE would follow the arm
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        held = _swing(m, d, round(0.2 / DT_S))
        mujoco.mj_forward(m, d)  # actuator_force at the integrated state, not an RK4 stage's
        state = hillmt_mj.unit_state(m, d, "u/")
        force = -d.actuator_force[m.actuator("u/hillmt_ce").id]
    assert state.driven and state.force_N == pytest.approx(force, rel=1e-12) and force > 0.0
    assert state.force_N == pytest.approx(1250.0 * state.see_stretch_m, rel=1e-12)
    plain = arm(unit=False).compile()
    assert np.max(held) < np.max(_swing(plain, mujoco.MjData(plain), round(0.2 / DT_S)))


def _legacy(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """The unit as it was before it was inert: the SEE's k in a fixed gain, an affine bias."""
    ce = spec.actuator("u/hillmt_ce")
    k = ce.biasprm[3]
    ce.gaintype, ce.biastype = mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_AFFINE
    ce.gainprm[0], ce.biasprm[3] = k, 0.0
    return spec


@pytest.mark.parametrize("compiled", [True, False])
def test_the_see_bias_is_the_affine_force_to_the_bit(compiled):
    # Under a Controller the user bias gives MuJoCo's own fixed gain times act plus affine bias,
    # operation for operation: every force and state the same bits (the paper's tables stay as they were).
    runs = []
    for spec in (arm(unit=True), _legacy(arm(unit=True))):
        m = spec.compile()
        d = mujoco.MjData(m)
        d.ctrl[m.actuator("u/hillmt_excitation").id] = 1.0
        forces = []
        with hillmt_mj.installed(hillmt_mj.Controller(m, compiled=compiled), d):
            for _ in range(3000):
                mujoco.mj_step(m, d)
                forces.append(d.actuator_force.copy())
        runs.append((np.array(forces), d.qpos.copy(), d.act.copy()))
    (f_new, q_new, a_new), (f_old, q_old, a_old) = runs
    assert np.max(-f_new) > 1.0  # N: the SEE pulled
    np.testing.assert_array_equal(f_new, f_old)
    np.testing.assert_array_equal(q_new, q_old)
    np.testing.assert_array_equal(a_new, a_old)


def test_a_model_saved_before_the_unit_was_inert_still_runs_and_still_pulls_without_a_controller():
    m = _legacy(arm(unit=True)).compile()
    assert [u.prefix for u in hillmt_mj.Controller(m).units] == ["u/"]  # its numerics check out
    d = mujoco.MjData(m)
    d.qpos[0] = 0.3  # rad
    mujoco.mj_forward(m, d)
    state = hillmt_mj.unit_state(m, d, "u/")
    # Its SEE is MuJoCo's own affine force: it pulls at k on the frozen CE, as it always did.
    assert -d.actuator_force[m.actuator("u/hillmt_ce").id] == pytest.approx(1250.0 * 0.02 * 0.3, rel=1e-12)
    assert state.force_N == pytest.approx(1250.0 * 0.02 * 0.3, rel=1e-12) and state.ce_velocity_m_per_s == 0.0


def test_a_ce_actuator_with_a_gain_besides_its_bias_is_refused():
    spec = arm(unit=True)
    spec.actuator("u/hillmt_ce").gainprm[0] = 1250.0  # the SEE counted twice
    with pytest.raises(hillmt_mj.ModelError, match="CE actuator's gain"):
        hillmt_mj.Controller(spec.compile())


@pytest.mark.parametrize(
    ("field", "value"),
    [("biastype", mujoco.mjtBias.mjBIAS_NONE), ("gaintype", mujoco.mjtGain.mjGAIN_AFFINE)],
)
def test_a_ce_actuator_that_is_not_the_see_is_refused(field, value):
    spec = arm(unit=True)
    setattr(spec.actuator("u/hillmt_ce"), field, value)
    with pytest.raises(hillmt_mj.ModelError, match="the CE actuator u/hillmt_ce is not the SEE"):
        hillmt_mj.Controller(spec.compile())


def test_the_see_callback_is_installed_with_the_controller_only():
    m = arm(unit=True).compile()
    d = mujoco.MjData(m)
    assert not see.installed() and mujoco.get_mjcb_act_bias() is None
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        assert see.installed()
    assert not see.installed() and mujoco.get_mjcb_act_bias() is None


def test_the_see_bias_of_any_user_bias_actuator_is_its_hand_formula():
    # Under a Controller every biastype="user" actuator is taken for a unit's CE (control/see.py):
    # bias = prm[3] act + (prm[0] + prm[1] L + prm[2] V); without a state it is a unit's force
    # actuator (model/tendons.py), whose bias is its ctrl, the force the Controller wrote.
    spec = arm(unit=False)
    for name, dyntype in (
        ("stateful", mujoco.mjtDyn.mjDYN_INTEGRATOR),
        ("stateless", mujoco.mjtDyn.mjDYN_NONE),
    ):
        a = spec.add_actuator(name=name, target="hinge", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.dyntype, a.gaintype, a.biastype = dyntype, mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_USER
        a.gainprm[0] = 0.0
        a.biasprm[:4] = [0.5, -2.0, 0.3, 4.0]
    hillmt_mj.attach(spec, prefix="u/", joint="hinge", moment_arm_m=-0.02)  # after: the host's state first
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qpos[0], d.qvel[0] = 0.2, -1.5  # rad, rad/s
    stateful, stateless = m.actuator("stateful").id, m.actuator("stateless").id
    assert m.actuator_actadr[stateful] == 0 and m.actuator_actadr[stateless] == -1
    d.act[0] = 0.7
    d.ctrl[stateless] = -3.25  # N
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        mujoco.mj_forward(m, d)
    length, velocity = d.actuator_length, d.actuator_velocity
    assert length[stateful] == 0.2 and velocity[stateful] == -1.5
    assert d.actuator_force[stateful] == 4.0 * 0.7 + (0.5 + -2.0 * 0.2 + 0.3 * -1.5)
    assert d.actuator_force[stateless] == -3.25
    mujoco.mj_forward(m, d)  # no Controller: MuJoCo's user bias is 0
    assert d.actuator_force[stateful] == 0.0 and d.actuator_force[stateless] == 0.0


def test_installed_refuses_while_something_else_holds_mjcb_act_bias():
    m = arm(unit=True).compile()
    mujoco.set_mjcb_act_bias(see.native_see_bias())  # someone else's, as far as installed can tell
    try:
        with pytest.raises(hillmt_mj.InstallationError, match="mjcb_act_bias is installed by something else"):
            with hillmt_mj.installed(hillmt_mj.Controller(m)):
                pass
    finally:
        mujoco.set_mjcb_act_bias(None)
    assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_act_dyn() is None
