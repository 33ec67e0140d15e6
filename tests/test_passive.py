"""A unit's passive fibre curve (physics/passive.py): MuJoCo's muscle's, or De Groote's.

MuJoCo's curve is checked three ways that do not go through its kernel: on
values worked by hand from `mju_muscleBias`'s formula (MuJoCo's
src/engine/engine_util_misc.c), against `mujoco.mju_muscleBias` itself, and
against a native muscle's passive actuator_force at several lengths, mapped
by `native_muscles`. Each check is shown to fail on a mutated curve. Then a
converted unit carries the native lmax and fpmax through the model's
numerics into the callback and the reference, and `make_compliant`'s choice
moves a unit's resting force as the curves say.
"""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

import hillmt_mj
import hillmt_mj.testing as hillmt_testing
from hillmt_mj import make_compliant
from hillmt_mj.model.native import native_muscles
from hillmt_mj.params import Muscle
from hillmt_mj.physics import degroote, passive
from hillmt_mj.sim import mjstep
from hillmt_mj.sim.unit_state import find_unit


def _mujoco(length_norm, lmax, fpmax):
    return np.array(
        [passive.force_kernel(x, passive.MUJOCO, 0.6, lmax, fpmax) for x in np.atleast_1d(length_norm)]
    )


#: A wrong MuJoCo curve each check must tell from the right one: the knee at lmax rather than at
#: (1 + lmax)/2; fpmax at lmax, as MuJoCo's documentation words it (the code gives 1.5 fpmax);
#: and De Groote's curve in its place.
MUTANTS = {
    "knee at lmax": lambda x, lmax, fpmax: _mujoco(x, 2 * lmax - 1, fpmax),
    "fpmax at lmax": lambda x, lmax, fpmax: _mujoco(x, lmax, fpmax / 1.5),
    "De Groote's": lambda x, lmax, fpmax: np.array(
        [passive.force_kernel(v, passive.DEGROOTE, 0.6, lmax, fpmax) for v in np.atleast_1d(x)]
    ),
}


# (lmax, fpmax, l / L_opt, f_PE) by hand: b = (1 + lmax)/2; 0 to 1; fpmax x^2 / 2 with x = (l - 1)/(b - 1)
# up to b; fpmax (1/2 + (l - b)/(b - 1)) beyond.
HAND = [
    (1.6, 1.3, 0.8, 0.0),
    (1.6, 1.3, 1.0, 0.0),
    (1.6, 1.3, 1.15, 1.3 * 0.5 * 0.25),  # x = 0.5
    (1.6, 1.3, 1.3, 1.3 * 0.5),  # the knee
    (1.6, 1.3, 1.45, 1.3 * 1.0),  # x = 0.5 past the knee
    (1.6, 1.3, 1.6, 1.3 * 1.5),  # lmax: 1.5 fpmax
    (1.4, 0.8, 1.05, 0.8 * 0.5 * 0.0625),  # b = 1.2, x = 0.25
    (1.4, 0.8, 1.7, 0.8 * (0.5 + 2.5)),  # x = 2.5 past the knee
]


@pytest.mark.parametrize(("lmax", "fpmax", "x", "hand"), HAND)
def test_mujocos_curve_is_the_hand_worked_formula(lmax, fpmax, x, hand):
    assert passive.force_kernel(x, passive.MUJOCO, 0.6, lmax, fpmax) == pytest.approx(hand, rel=1e-14, abs=0)
    assert passive.mujoco_force_kernel(x, lmax, fpmax) == pytest.approx(hand, rel=1e-14, abs=0)


def test_de_grootes_curve_is_the_kernel_it_was():
    x = np.linspace(0.2, 1.8, 17)
    ours = [passive.force_kernel(v, passive.DEGROOTE, 0.5, 1.6, 1.3) for v in x]
    assert ours == [degroote.passive_force_length_kernel(v, 0.5) for v in x]


def _bias_mismatch(curve) -> float:
    """The largest |curve - MuJoCo's passive force| (over F_max) over prm and lengths, via mju_muscleBias."""
    worst = 0.0
    rng = np.random.default_rng(4)
    for _ in range(20):
        lmax, fpmax = rng.uniform(1.05, 2.0), rng.uniform(0.1, 2.0)
        range0, range1 = rng.uniform(0.5, 0.9), rng.uniform(1.0, 1.2)
        lr = np.array([0.2, 0.2 + rng.uniform(0.02, 0.2)])
        force = rng.uniform(10.0, 5000.0)
        prm = np.array([range0, range1, force, 1.0, 0.5, lmax, 1.5, fpmax, 1.2])
        l_opt = (lr[1] - lr[0]) / (range1 - range0)
        norm = np.linspace(range0, 2.2, 61)
        lengths = lr[0] + (norm - range0) * l_opt
        native = np.array([-mujoco.mju_muscleBias(x, lr, 1.0, prm) / force for x in lengths])
        worst = max(worst, float(np.max(np.abs(curve(norm, lmax, fpmax) - native))))
    return worst


def test_mujocos_curve_is_mju_muscle_bias_and_a_mutant_is_not():
    assert _bias_mismatch(_mujoco) <= 1e-12
    for name, mutant in MUTANTS.items():
        assert _bias_mismatch(mutant) > 0.05, name


#: One native muscle on a fixed tendon over a slide (tendon length = qpos): lengthrange 0.30-0.33 m,
#: MuJoCo's range (0.75, 1.05): L_opt 0.1 m, slack length 0.225 m; at qpos0 (ref) its fibre is 1.1 L_opt.
NATIVE = """
<mujoco>
  <option timestep="5e-5" integrator="RK4" gravity="0 0 0"/>
  <worldbody>
    <body>
      <joint name="slide" type="slide" axis="1 0 0" ref="0.335" armature="1e9"/>
      <geom size="0.02" mass="1"/>
    </body>
  </worldbody>
  <tendon><fixed name="path"><joint joint="slide" coef="1"/></fixed></tendon>
  <actuator>
    <muscle name="m" tendon="path" force="500" lengthrange="0.30 0.33" lmax="1.4" fpmax="0.8"/>
  </actuator>
</mujoco>
"""
LMAX, FPMAX = 1.4, 0.8


def _native_passive_mismatch(curve) -> float:
    """The largest |F_max curve(l) + actuator_force| over F_max of the native muscle at rest, l mapped."""
    model = mujoco.MjModel.from_xml_string(NATIVE)
    (m,) = native_muscles(model, muscles="m")
    data = mujoco.MjData(model)
    worst = 0.0
    for norm in (0.9, 1.0, 1.05, 1.15, 1.2, 1.3, 1.45, 1.7):
        data.qpos[0] = m.tendon_slack_length_m + norm * m.optimal_fiber_length_m
        mujoco.mj_forward(model, data)
        assert data.act[0] == 0.0
        ours = m.f_max_N * curve(norm, m.lmax_1, m.fpmax_1)[0]
        worst = max(worst, abs(ours + data.actuator_force[0]) / m.f_max_N)
    return worst


def test_a_native_muscles_passive_force_is_the_curve_at_its_mapped_length():
    model = mujoco.MjModel.from_xml_string(NATIVE)
    (m,) = native_muscles(model, muscles="m")
    assert (m.lmax_1, m.fpmax_1) == (LMAX, FPMAX)
    assert m.optimal_fiber_length_m == pytest.approx(0.1, rel=1e-12)
    assert m.tendon_slack_length_m == pytest.approx(0.225, rel=1e-12)
    assert _native_passive_mismatch(_mujoco) <= 1e-12
    for name, mutant in MUTANTS.items():
        assert _native_passive_mismatch(mutant) > 0.05, name


def _converted(**kwargs):
    spec = mujoco.MjSpec.from_string(NATIVE)
    table = make_compliant(spec, muscles="m", **kwargs)
    return spec.compile(), table


@pytest.mark.parametrize(("choice", "curve"), [("native", "mujoco"), ("degroote2016", "degroote2016")])
def test_the_choice_reaches_the_units_numerics(choice, curve):
    model, table = _converted(passive=choice)
    m = find_unit(model, "m/").muscle
    assert m.passive_curve == curve
    assert table["passive"][0] == choice
    if curve == "mujoco":
        assert (m.passive_lmax, m.passive_fpmax) == (LMAX, FPMAX)  # the native's, not Muscle's defaults


def test_native_is_make_compliants_default():
    model, _ = _converted()
    assert find_unit(model, "m/").muscle.passive_curve == "mujoco"


def _curve(m):
    """`force_kernel`'s curve arguments for a unit's `Muscle`: its curve, its strain, lmax, fpmax."""
    curve, lmax, fpmax = passive.curve_parameters(m)
    return int(curve), m.passive_strain_at_f_max, lmax, fpmax


def _resting_force_N(model) -> tuple[float, float]:
    """The unit's MT force at qpos0, at rest, through the callback (N), and its fibre's l / L_opt there."""
    unit = find_unit(model, "m/")
    data = mujoco.MjData(model)
    with hillmt_mj.installed(hillmt_mj.Controller(model), data):
        mujoco.mj_forward(model, data)
    return -float(data.actuator_force[0]), unit.fiber_length0_m / unit.muscle.optimal_fiber_length_m


@pytest.mark.parametrize("choice", ["native", "degroote2016"])
def test_a_unit_at_rest_holds_its_curves_force(choice):
    """At qpos0 and rest: F_max (a_min f_L + f_PE) of its own curve; with a stiff tendon, the native f_PE."""
    model, _ = _converted(passive=choice, tendon_strain_at_f_max=1e-5)
    force, norm = _resting_force_N(model)
    m = find_unit(model, "m/").muscle
    assert norm == pytest.approx(1.1, abs=1e-4)  # the rigid muscle's fibre, the tendon barely stretched
    floor = m.f_max_N * m.min_activation * degroote.active_force_length_kernel(norm)
    pe = passive.force_kernel(norm, *_curve(m))
    assert force == pytest.approx(floor + m.f_max_N * pe, rel=1e-9)
    native = mujoco.MjModel.from_xml_string(NATIVE)
    d = mujoco.MjData(native)
    mujoco.mj_forward(native, d)
    native_N = -float(d.actuator_force[0])  # 500 x 0.8 x 0.5 x 0.5^2 = 50 N
    assert native_N == pytest.approx(50.0, rel=1e-12)
    if choice == "native":
        assert force - floor == pytest.approx(native_N, rel=2e-3)
    else:  # De Groote's: 0.036 F_max at 1.1 L_opt (strain 0.6), far from MuJoCo's 0.1 there
        assert abs(force - floor - native_N) > 0.5 * native_N


def test_de_grootes_strain_is_refused_beside_the_native_curve():
    with pytest.raises(ValueError, match="passive_strain_at_f_max is De Groote's"):
        _converted(passive_strain_at_f_max=0.5)
    with pytest.raises(ValueError, match="passive must be one of native, degroote2016"):
        _converted(passive="opensim")
    with pytest.raises(ValueError, match="passive_lmax: set by passive="):
        _converted(passive_lmax=1.5)


def test_muscle_refuses_a_knee_below_the_optimal_length():
    lengths = {"law": "degroote2016", "optimal_fiber_length_m": 0.02, "tendon_slack_length_m": 0.2}
    with pytest.raises(ValueError, match="passive_lmax must be > 1"):
        Muscle(passive_curve="mujoco", passive_lmax=1.0, **lengths)
    Muscle(passive_curve="degroote2016", passive_lmax=1.0, **lengths)  # unused by De Groote's curve


def _stretched_run(model):
    """Stretch and release the held muscle (l / L_opt 1.1 -> 1.45 -> 1.1 over 0.2 s) under a weak burst."""
    controller = hillmt_mj.Controller(model)
    data = mujoco.MjData(model)
    dt = model.opt.timestep
    n = round(0.2 / dt)
    q0 = model.qpos0[0]
    qpos, qvel, u = np.empty((n + 1, 1)), np.empty((n + 1, 1)), np.empty((n + 1, 1))
    act = np.empty((n + 1, model.na))
    with hillmt_mj.installed(controller, data):
        for k in range(n + 1):
            s = np.pi * k * dt / 0.2
            data.qpos[0] = q0 + 0.0175 * (1 - np.cos(2 * s))
            data.qvel[0] = 0.0175 * 2 * np.pi / 0.2 * np.sin(2 * s)
            data.ctrl[0] = 0.1 if 0.05 <= k * dt < 0.15 else 0.0
            qpos[k], qvel[k], act[k], u[k] = data.qpos, data.qvel, data.act, data.ctrl[0]
            if k < n:
                mujoco.mj_step(model, data)
    return mjstep.Recording(
        qpos, qvel, act, model=model, units=controller.units, time_s=np.arange(n + 1) * dt, excitation=u
    )


def test_the_callback_and_the_reference_run_the_native_curve():
    """The compiled callback's run matches the scipy reference; scored with De Groote's curve, it does not.

    RK4 at 5e-5 s (explicit rates): at 2e-4 s this stretched fibre is past explicit RK4's stability
    under MuJoCo's curve (CE power 52% off; 0.3% under De Groote's, whose slope there is lower).
    Measured at 5e-5 s, within the project's tolerance (0.5%): force 8e-6, CE length 3e-6 and CE power
    2.2e-3 of scale (the burst's edges fall within a step); against De Groote's curve, force 1.83.
    """
    model, _ = _converted()
    recording = _stretched_run(model)
    states = recording.unit_states()["m/"]
    norm = states["ce_length_m"] / 0.1
    assert norm.max() > 1.3  # well past the knee (1.2): both branches of the curve act
    hillmt_testing.assert_unit_matches_reference(model, recording, "m/")
    # The same run against a reference whose unit has De Groote's curve (its numeric changed).
    wrong = copy.copy(model)
    wrong.numeric("m/hillmt_passive_curve").data[0] = float(passive.DEGROOTE)
    with pytest.raises(AssertionError, match="does not match the reference"):
        hillmt_testing.assert_unit_matches_reference(wrong, recording, "m/")


def test_a_compiled_and_a_numpy_callback_agree_bit_for_bit():
    model, _ = _converted()
    runs = []
    for compiled in (True, False):
        controller = hillmt_mj.Controller(model, compiled=compiled)
        data = mujoco.MjData(model)
        with hillmt_mj.installed(controller, data):
            for k in range(300):
                data.qpos[0] = model.qpos0[0] + 0.03 * np.sin(k * 0.02)
                data.ctrl[0] = 0.2 if k > 100 else 0.0
                mujoco.mj_step(model, data)
        runs.append(data.act.copy())
    np.testing.assert_array_equal(runs[0], runs[1])
