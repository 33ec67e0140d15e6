"""The unit without a Controller: inert, and said so; a compiled Controller called directly; its callbacks.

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
            d.ctrl[m.actuator("u/hillmt_mtu").id] = 1.0
            mujoco.mj_forward(m, d)
        # Called directly (a Controller runs only inside its block), the first Controllers of the process.
        pairs = ((hillmt_mj.Controller(m), ours), (hillmt_mj.Controller(m, compiled=False), plain))
        for controller, d in pairs:
            with hillmt_mj.installed(controller, d):
                controller(m, d)
        assert np.array_equal(ours.userdata, plain.userdata), (ours.userdata, plain.userdata)
        print("rates", *ours.userdata)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300, cwd=REPO
    )
    assert out.returncode == 0, out.stderr[-2000:]
    rates = [float(x) for x in out.stdout.split()[1:]]
    # Activation rate (u - b act) / a at act = 0, u = 1: 1 / 0.0625 s = 16 /s; the CE lengthens (> 0).
    assert rates[0] == pytest.approx(16.0, rel=1e-12) and rates[1] > 0.0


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
    d.ctrl[m.actuator("u/hillmt_mtu").id] = 1.0  # at rest the massless CE would follow the arm
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        held = _swing(m, d, round(0.2 / DT_S))
        mujoco.mj_forward(m, d)  # actuator_force at the integrated state, not an RK4 stage's
        state = hillmt_mj.unit_state(m, d, "u/")
        force = -d.actuator_force[m.actuator("u/hillmt_mtu").id]
    assert state.driven and state.force_N == pytest.approx(force, rel=1e-12) and force > 0.0
    assert state.force_N == pytest.approx(1250.0 * state.see_stretch_m, rel=1e-12)
    plain = arm(unit=False).compile()
    assert np.max(held) < np.max(_swing(plain, mujoco.MjData(plain), round(0.2 / DT_S)))


@pytest.mark.parametrize("compiled", [True, False])
def test_the_unit_s_force_is_the_hand_see_and_its_rates_reach_act_dot(compiled):
    # The unit actuator's force under a Controller is Eq. 10 by hand, -k max(L - l_CE0 - l_ce, 0),
    # at the integrated state; its act_dot is its three words of userdata (control/see.py).
    m = arm(unit=True).compile()
    d = mujoco.MjData(m)
    unit = m.actuator("u/hillmt_mtu")
    adr, store = unit.actadr[0], int(unit.dynprm[0])
    d.ctrl[unit.id] = 1.0
    d.qpos[0] = 0.3  # rad: the MT stretched by 6 mm
    pulled = []
    with hillmt_mj.installed(hillmt_mj.Controller(m, compiled=compiled), d):
        for _ in range(300):
            mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)  # the force at the integrated state, not at an RK4 stage's
            stretch = d.actuator_length[unit.id] - d.act[adr + 1]  # the fixed tendon's change, less l_ce
            # Eq. 10 to rounding: the bias is k l_ce + (k rest - k L), MuJoCo's affine arithmetic.
            assert d.actuator_force[unit.id] == pytest.approx(
                -1250.0 * max(stretch, 0.0), rel=1e-12, abs=1e-12
            )
            assert d.userdata[store + 3] == d.actuator_force[unit.id]
            np.testing.assert_array_equal(d.act_dot[adr : adr + 3], d.userdata[store : store + 3])
            pulled.append(-d.actuator_force[unit.id])
    assert max(pulled) > 1.0  # N: the SEE pulled
    # Slack (the MT 6 mm short of the CE): no push, the force is 0, not k times the shortfall.
    d.qpos[0], d.qvel[0], d.act[adr + 1] = -0.3, 0.0, 0.0
    with hillmt_mj.installed(hillmt_mj.Controller(m, compiled=compiled), d):
        mujoco.mj_forward(m, d)
    assert d.actuator_force[unit.id] == 0.0 and d.userdata[store + 3] == 0.0


def test_a_model_in_the_layout_of_four_actuators_a_unit_is_refused_in_one_line():
    spec = arm(unit=True)
    spec.actuator("u/hillmt_mtu").name = "u/hillmt_ce"  # the old CE actuator's name
    with pytest.raises(hillmt_mj.ModelError) as err:
        hillmt_mj.Controller(spec.compile())
    message = str(err.value)
    assert "layout of four actuators a unit" in message
    assert "rebuild the model with hillmt_mj.attach" in message
    assert "\n" not in message


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("biastype", mujoco.mjtBias.mjBIAS_NONE),
        ("gaintype", mujoco.mjtGain.mjGAIN_AFFINE),
        ("actdim", 1),
    ],
)
def test_a_unit_actuator_that_is_not_a_unit_s_is_refused(field, value):
    spec = arm(unit=True)
    setattr(spec.actuator("u/hillmt_mtu"), field, value)
    with pytest.raises(hillmt_mj.ModelError, match="actuator 'u/hillmt_mtu' is not a unit's"):
        hillmt_mj.Controller(spec.compile())


def test_a_unit_actuator_with_a_gain_besides_its_bias_is_refused():
    spec = arm(unit=True)
    spec.actuator("u/hillmt_mtu").gainprm[0] = 1250.0  # the SEE counted twice
    with pytest.raises(hillmt_mj.ModelError, match="is not a unit's"):
        hillmt_mj.Controller(spec.compile())


def test_a_unit_whose_words_lie_outside_userdata_is_refused():
    spec = arm(unit=True)
    spec.actuator("u/hillmt_mtu").dynprm[0] = 4.0  # the arm has 4 words: 4 to 7 lie outside
    with pytest.raises(hillmt_mj.ModelError, match=r"userdata\[4\], outside the model's 4"):
        hillmt_mj.Controller(spec.compile())


def test_the_see_callback_is_installed_with_the_controller_only():
    m = arm(unit=True).compile()
    d = mujoco.MjData(m)
    assert not see.installed() and mujoco.get_mjcb_act_bias() is None
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        assert see.installed()
    assert not see.installed() and mujoco.get_mjcb_act_bias() is None


def test_any_user_actuator_reads_its_words_and_one_outside_userdata_none():
    # Under a Controller every dyntype="user" (biastype="user") actuator is taken for a unit's
    # (control/see.py): its act_dot and bias are its words of userdata; words outside it give 0.
    spec = arm(unit=False)
    spec.nuserdata = 4
    for name, first in (("inside", 0.0), ("outside", 6.0)):  # 6 to 9: past the 8 words after attach
        a = spec.add_actuator(name=name, target="hinge", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.dyntype, a.actdim, a.dynprm[0] = mujoco.mjtDyn.mjDYN_USER, 3, first
        a.gaintype, a.biastype = mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_USER
        a.gainprm[0] = 0.0
    hillmt_mj.attach(spec, prefix="u/", joint="hinge", moment_arm_m=-0.02)  # after: the host's words first
    m = spec.compile()
    assert m.nuserdata == 8 and m.actuator("u/hillmt_mtu").dynprm[0] == 4.0
    d = mujoco.MjData(m)
    inside, outside = m.actuator("inside"), m.actuator("outside")
    with hillmt_mj.installed(hillmt_mj.Controller(m), d):
        d.userdata[:4] = [0.5, -2.0, 0.25, -3.25]
        mujoco.mj_fwdActuation(m, d)  # the Controller's mjcb_control is not called: the words stay
    np.testing.assert_array_equal(d.act_dot[inside.actadr[0] : inside.actadr[0] + 3], [0.5, -2.0, 0.25])
    assert d.actuator_force[inside.id] == -3.25
    np.testing.assert_array_equal(d.act_dot[outside.actadr[0] : outside.actadr[0] + 3], [0.0, 0.0, 0.0])
    assert d.actuator_force[outside.id] == 0.0
    mujoco.mj_fwdActuation(m, d)  # no Controller: MuJoCo's user dynamics and bias are 0
    assert d.actuator_force[inside.id] == 0.0 and not d.act_dot.any()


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
