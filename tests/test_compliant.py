"""Native MuJoCo muscles read as units (model/native.py), and made compliant (model/compliant.py).

The leg model is MyoSuite's myoLeg from the myo-sim package (the test extra):
it compiles in about 3.6 s, so it is compiled once per module. The mapping's
numbers are checked two ways that do not go through its code: by hand from
the spec's raw fields (the issue's checked numbers), and through MuJoCo's own
muscle curves (`mju_muscleGain`): at the mapped optimal length and slack
length the native muscle gives exactly its peak force, at the mapped lmin
none, and at the mapped V_max none.
"""

from __future__ import annotations

import pathlib
import re
import warnings

import mujoco
import numpy as np
import pandas as pd
import pytest

import hillmt_mj
import hillmt_mj.testing as hillmt_testing
from hillmt_mj import make_compliant
from hillmt_mj.model.compliant import DEFAULT_TENDON_STRAIN_AT_F_MAX
from hillmt_mj.model.files import ModelError
from hillmt_mj.model.native import mapping_table, native_muscles
from hillmt_mj.model.readback import find_units
from hillmt_mj.physics import degroote, passive
from hillmt_mj.sim import unit_state as unit_state_lib

myo_sim = pytest.importorskip("myo_sim")

TRICEPS = ("soleus_r", "gasmed_r", "gaslat_r")


def _quiet(call, *args, **kwargs):
    with warnings.catch_warnings():
        # myo_sim composes the legs with an empty attach prefix, and MuJoCo says so on each compile.
        warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")
        return call(*args, **kwargs)


@pytest.fixture(scope="module")
def leg():
    """myoLeg's spec and its compiled model, once per module (read-only: `spec.copy()` to change it)."""
    spec = _quiet(myo_sim.load_spec, "myolegs")
    return spec, _quiet(spec.compile)


def _by_hand(spec: mujoco.MjSpec, name: str) -> dict[str, float]:
    """The unit's parameters derived from the spec's raw fields (the file's numbers), as the issue did."""
    act = spec.actuator(name)
    range0, range1, force, _scale, _lmin, _lmax, vmax = (float(x) for x in act.gainprm[:7])
    lr0, lr1 = (float(x) for x in act.lengthrange)
    l_opt = (lr1 - lr0) / (range1 - range0)
    return {"f_max_N": force, "L_opt_m": l_opt, "slack_m": lr0 - range0 * l_opt, "v_max": vmax * l_opt}


def test_soleus_checked_numbers(leg):
    """The issue's checked numbers, from the file by hand and from the mapping."""
    spec, model = leg
    hand = _by_hand(spec, "soleus_r")
    assert hand["f_max_N"] == pytest.approx(5322.19, abs=0.005)
    assert hand["L_opt_m"] * 1e3 == pytest.approx(44.00, abs=0.005)
    assert hand["slack_m"] * 1e3 == pytest.approx(276.76, abs=0.005)
    assert hand["v_max"] == pytest.approx(0.440, abs=0.0005)
    (soleus,) = native_muscles(model, muscles="soleus_r")
    assert soleus.f_max_N == pytest.approx(5322.19, abs=0.005)
    assert soleus.optimal_fiber_length_m * 1e3 == pytest.approx(44.00, abs=0.005)
    assert soleus.tendon_slack_length_m * 1e3 == pytest.approx(276.76, abs=0.005)
    assert soleus.v_max_m_per_s == pytest.approx(0.440, abs=0.0005)
    assert soleus.tendon == "soleus_r_tendon"


@pytest.mark.parametrize("name", TRICEPS)
def test_triceps_equal_the_hand_derivation(leg, name):
    spec, model = leg
    hand = _by_hand(spec, name)
    (m,) = native_muscles(model, muscles=name)
    assert m.f_max_from == "force"
    assert m.f_max_N == pytest.approx(hand["f_max_N"], rel=1e-12)
    assert m.optimal_fiber_length_m == pytest.approx(hand["L_opt_m"], rel=1e-12)
    assert m.tendon_slack_length_m == pytest.approx(hand["slack_m"], rel=1e-12)
    assert m.v_max_m_per_s == pytest.approx(hand["v_max"], rel=1e-12)
    assert m.tendon == spec.actuator(name).target


def _native_gain(model, i, *, length_m, velocity_m_per_s=0.0):
    """MuJoCo's own active muscle force per unit activation (N, negative: tension)."""
    return mujoco.mju_muscleGain(
        length_m,
        velocity_m_per_s,
        model.actuator_lengthrange[i],
        model.actuator_acc0[i],
        model.actuator_gainprm[i, :9],
    )


def _assert_agrees_with_mujocos_curves(model, m):
    i = model.actuator(m.actuator).id
    l_opt, slack, f_max = m.optimal_fiber_length_m, m.tendon_slack_length_m, m.f_max_N
    # Rigid tendon at its slack length + the fibre at L_opt: the peak of MuJoCo's curve.
    assert _native_gain(model, i, length_m=slack + l_opt) == pytest.approx(-f_max, rel=1e-9)
    assert _native_gain(model, i, length_m=slack + 0.9 * l_opt) > -f_max
    # At the curve's lower end lmin, no active force; just above it, some.
    at_lmin = _native_gain(model, i, length_m=slack + m.lmin_1 * l_opt * (1 - 1e-9))
    assert at_lmin == pytest.approx(0, abs=1e-6)
    assert _native_gain(model, i, length_m=slack + (m.lmin_1 + 0.05) * l_opt) < 0
    # Shortening at V_max: no force; at half of it, a quarter (MuJoCo's (V+1)^2).
    assert _native_gain(model, i, length_m=slack + l_opt, velocity_m_per_s=-m.v_max_m_per_s) == 0
    half = _native_gain(model, i, length_m=slack + l_opt, velocity_m_per_s=-0.5 * m.v_max_m_per_s)
    assert half == pytest.approx(-0.25 * f_max, rel=1e-9)


def test_every_leg_muscle_maps_and_agrees_with_mujocos_curves(leg):
    spec, model = leg
    mapped = native_muscles(model, muscles="*")
    assert len(mapped) == model.nu == 80
    for m in mapped:
        _assert_agrees_with_mujocos_curves(model, m)
        assert m.tendon == spec.actuator(m.actuator).target
    table = mapping_table(mapped)
    assert list(table["actuator"]) == [model.actuator(i).name for i in range(model.nu)]
    for column in ("f_max_N", "optimal_fiber_length_m", "tendon_slack_length_m", "v_max_m_per_s"):
        assert np.isfinite(table[column]).all()


def test_patterns_select_in_model_order(leg):
    _, model = leg
    assert [m.actuator for m in native_muscles(model, muscles="gas*_r")] == ["gaslat_r", "gasmed_r"]
    assert [m.actuator for m in native_muscles(model, muscles=["soleus_r", "gas*_r"])] == [
        "gaslat_r",
        "gasmed_r",
        "soleus_r",
    ]
    with pytest.raises(ModelError, match="no actuator 'soleus'; its muscles: addbrev_r, addlong_r"):
        native_muscles(model, muscles="soleus")
    with pytest.raises(ModelError, match="pattern 'quad\\*' matches no actuator"):
        native_muscles(model, muscles="quad*")


def test_a_spec_is_compiled_and_left_unchanged():
    """A spec in: compiled there (the spec itself unchanged), the same numbers as from its model."""
    spec = mujoco.MjSpec.from_string(_TOY)
    before = spec.to_xml()
    from_spec = native_muscles(spec, muscles="auto")
    assert spec.to_xml() == before
    assert from_spec == native_muscles(spec.compile(), muscles="auto")


# A pendulum on a spatial tendon; `auto` leaves force at -1 (scale/acc0) and its lengthrange to the compiler.
_TOY = """
<mujoco>
  <worldbody>
    <site name="origin"/>
    <body pos="0 0 -0.5">
      <joint name="hinge" type="hinge" axis="0 1 0" range="-1 1"/>
      <geom size="0.05" mass="1"/>
      <site name="insertion" pos="0.1 0 0"/>
    </body>
  </worldbody>
  <tendon><spatial name="path"><site site="origin"/><site site="insertion"/></spatial></tendon>
  <actuator>
    <muscle name="auto" tendon="path" scale="200"/>
    <muscle name="geared" tendon="path" gear="2" force="100"/>
    <muscle name="on_joint" joint="hinge" force="100"/>
    <motor name="motor" tendon="path"/>
  </actuator>
</mujoco>
"""


def test_force_minus_one_is_scale_over_acc0():
    model = mujoco.MjSpec.from_string(_TOY).compile()
    i = model.actuator("auto").id
    assert model.actuator_gainprm[i, 2] < 0
    (m,) = native_muscles(model, muscles="auto")
    assert m.f_max_from == "scale/acc0"
    assert m.f_max_N == pytest.approx(200 / model.actuator_acc0[i], rel=1e-12)
    _assert_agrees_with_mujocos_curves(model, m)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("geared", "muscle 'geared' has gear 2; only gear 1"),
        ("on_joint", "muscle 'on_joint' does not pull a tendon"),
        ("motor", "actuator 'motor' is not a MuJoCo muscle"),
    ],
)
def test_refusals_name_the_actuator(name, message):
    model = mujoco.MjSpec.from_string(_TOY).compile()
    with pytest.raises(ModelError, match=message):
        native_muscles(model, muscles=name)
    # A pattern that takes it in refuses too, rather than skip it silently.
    with pytest.raises(ModelError, match=message):
        native_muscles(model, muscles=["auto", name])


def test_a_missing_lengthrange_is_refused():
    spec = mujoco.MjSpec.from_string(_TOY)
    spec.compiler.LRopt.mode = mujoco.mjtLRMode.mjLRMODE_NONE
    with pytest.raises(ModelError, match="muscle 'auto' has no length range"):
        native_muscles(spec, muscles="auto")


# ---------------------------------------------------------------------------------------------------------
# make_compliant: units on the native muscles' tendons.

KNEE, ANKLE = "knee_angle_r", "ankle_angle_r"
#: The validated range of the unit (docs/model.md): RK4 at most this step (s).
RK4_STEP_S = 2.5e-4


def _converted(leg, muscles, **kwargs):
    """A copy of myoLeg's spec with `muscles` made compliant, its compiled model, and the mapping."""
    spec, native = leg
    spec = spec.copy()
    table = _quiet(make_compliant, spec, muscles=muscles, model=native, **kwargs)
    return spec, _quiet(spec.compile), table


@pytest.fixture(scope="module")
def triceps(leg):
    """myoLeg with its right triceps surae made compliant (read-only)."""
    return _converted(leg, list(TRICEPS))


def _held(model, *, timestep_s, integrator=mujoco.mjtIntegrator.mjINT_RK4):
    """The model with its bodies moved only by the test: no gravity, contact or equality, heavy dofs.

    Each step starts at the pose the test sets; the huge armature keeps the
    units' pull from moving the bodies within a step, so every RK4 stage
    sees the pose moving at the velocity set (the prescribed motion), and the
    units see exactly the MT length that motion gives.
    """
    model.opt.timestep = timestep_s
    model.opt.integrator = integrator
    model.opt.disableflags |= (
        mujoco.mjtDisableBit.mjDSBL_GRAVITY
        | mujoco.mjtDisableBit.mjDSBL_CONTACT
        | mujoco.mjtDisableBit.mjDSBL_EQUALITY
    )
    model.dof_armature[:] = 1e9
    return model


def _pose(model, t_s, *, motion: bool):
    """qpos, qvel at t: knee 0 -> 2 rad, ankle +-0.4 rad over 1 s (or qpos0 held), and its couplings."""
    qpos, qvel = model.qpos0.copy(), np.zeros(model.nv)
    if motion:
        s = np.pi * t_s
        targets = {
            KNEE: (1 - np.cos(s), np.pi * np.sin(s)),
            ANKLE: (0.4 * np.sin(2 * s), 0.8 * np.pi * np.cos(2 * s)),
        }
        for name, (q, dq) in targets.items():
            joint = model.joint(name)
            qpos[joint.qposadr[0]] += q
            qvel[joint.dofadr[0]] = dq
        knee = model.joint(KNEE)
        x, dx = qpos[knee.qposadr[0]] - model.qpos0[knee.qposadr[0]], qvel[knee.dofadr[0]]
        for i in range(model.neq):
            # A joint equality: y - y0 = sum_k c_k (x - x0)^k (MuJoCo's polycoef), x the knee.
            if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT and model.eq_obj2id[i] == knee.id:
                c = model.eq_data[i, :5]
                y = model.joint(int(model.eq_obj1id[i]))
                qpos[y.qposadr[0]] += sum(c[k] * x**k for k in range(5))
                qvel[y.dofadr[0]] = sum(k * c[k] * x ** (k - 1) for k in range(1, 5)) * dx
    return qpos, qvel


def _native_names(units):
    """The native muscle's name of each unit (prefix "soleus_r/" -> "soleus_r")."""
    return [unit.prefix.removesuffix("/") for unit in units]


def _run(model, *, t_end_s, excitation, motion: bool, activation0=None, pose_delay_s=0.0, unit_step="auto"):
    """Step the held model along the pose under its Controller, each unit's ctrl set by name each step.

    `activation0`: every unit's starting activation (default: its rest, 0); `pose_delay_s`:
    the motion's first pose held that long (s) before it starts.

    Returns:
        The `mjstep.Recording` of the run (every step a sample).
    """
    from hillmt_mj.sim import mjstep

    controller = _quiet(hillmt_mj.Controller, model, unit_step=unit_step)
    units = controller.units
    d = mujoco.MjData(model)
    n = round(t_end_s / model.opt.timestep)
    qpos, qvel = np.empty((n + 1, model.nq)), np.empty((n + 1, model.nv))
    act, u = np.empty((n + 1, model.na)), np.empty((n + 1, len(units)))
    # Each unit's ctrl by the native muscle's name, as a controller of the native model wrote it.
    exc = [model.actuator(name).id for name in _native_names(units)]
    if activation0 is not None:
        for unit in units:
            hillmt_mj.set_unit_state(model, d, unit.prefix, activation=activation0)
    with hillmt_mj.installed(controller, d):
        for k in range(n + 1):
            t = k * model.opt.timestep
            d.qpos[:], d.qvel[:] = _pose(model, max(t - pose_delay_s, 0.0), motion=motion)
            if t < pose_delay_s:
                d.qvel[:] = 0.0
            d.ctrl[exc] = excitation(t)
            qpos[k], qvel[k], act[k], u[k] = d.qpos, d.qvel, d.act, d.ctrl[exc]
            if k < n:
                mujoco.mj_step(model, d)
    time_s = np.arange(n + 1) * model.opt.timestep
    return mjstep.Recording(qpos, qvel, act, model=model, units=units, time_s=time_s, excitation=u)


def test_triceps_become_units_on_their_own_tendons(leg, triceps):
    _, native = leg
    _, model, table = triceps
    assert list(table["actuator"]) == ["gaslat_r", "gasmed_r", "soleus_r"]  # the model's order
    units = {u.prefix: u for u in find_units(model)}
    assert sorted(units) == ["gaslat_r/", "gasmed_r/", "soleus_r/"]
    mapped = {m.actuator: m for m in native_muscles(native, muscles=list(TRICEPS))}
    for row in table.itertuples():
        unit, m = units[row.prefix], mapped[row.actuator]
        # The native actuator is now the unit's: its name, index and ctrlrange, ctrl the excitation.
        assert row.excitation_actuator == row.actuator
        actuator = model.actuator(row.actuator)
        assert actuator.id == unit.actuator == native.actuator(row.actuator).id
        assert model.actuator_gaintype[actuator.id] == mujoco.mjtGain.mjGAIN_FIXED
        assert model.actuator_gainprm[actuator.id, 0] == 0.0  # its force is the MT force, a user bias
        assert model.actuator_dyntype[actuator.id] == mujoco.mjtDyn.mjDYN_USER
        assert model.actuator_actnum[actuator.id] == 3
        assert model.tendon(int(unit.tendon)).name == m.tendon  # on the native muscle's own tendon
        assert unit.muscle.law == "degroote2016"
        assert unit.muscle.activation_dynamics == "mujoco"  # make_compliant's default
        assert unit.muscle.activation_smoothing_width == m.activation_smoothing_width == 0.0
        assert unit.muscle.f_max_N == pytest.approx(m.f_max_N, rel=1e-6)
        assert unit.muscle.v_max_m_per_s == pytest.approx(m.v_max_m_per_s, rel=1e-6)
        assert unit.muscle.optimal_fiber_length_m == pytest.approx(m.optimal_fiber_length_m, rel=1e-6)
        assert unit.muscle.tendon_slack_length_m == pytest.approx(m.tendon_slack_length_m, rel=1e-6)
        assert unit.muscle.tendon_strain_at_f_max == 0.049 == row.tendon_strain_at_f_max_1
        assert unit.muscle.activation_time_constant_s == m.activation_time_constant_s == 0.01
        assert unit.muscle.deactivation_time_constant_s == m.deactivation_time_constant_s == 0.04
    # Every other muscle stays native, untouched.
    kept = [native.actuator(i).name for i in range(native.nu) if native.actuator(i).name not in TRICEPS]
    assert len(kept) == 77
    for name in kept:
        i, j = native.actuator(name).id, model.actuator(name).id
        assert model.actuator_gaintype[j] == mujoco.mjtGain.mjGAIN_MUSCLE
        np.testing.assert_array_equal(model.actuator_gainprm[j], native.actuator_gainprm[i])
        assert model.actuator(name).trnid[0] == native.actuator(name).trnid[0]


def test_ctrl_by_the_native_name_drives_the_unit_and_survives_a_save(triceps):
    """A controller of the native model writes d.ctrl by the muscle's name; the unit follows, saved or not."""
    spec, model, _ = triceps
    saved = mujoco.MjModel.from_xml_string(_quiet(spec.to_xml))
    for m in (model, saved):
        held = _held(m, timestep_s=RK4_STEP_S)
        d = mujoco.MjData(held)
        with hillmt_mj.installed(_quiet(hillmt_mj.Controller, held), d):
            d.actuator("soleus_r").ctrl = 0.5  # the others stay at 0
            mujoco.mj_step(held, d, 200)
        state = {p: hillmt_mj.unit_state(held, d, p + "/") for p in TRICEPS}
        assert state["soleus_r"].excitation == 0.5 and state["soleus_r"].activation > 0.4
        assert state["gasmed_r"].activation == 0.0 and state["gaslat_r"].activation == 0.0


def test_a_strain_per_muscle(leg):
    _, model, table = _converted(leg, ["soleus_r", "gasmed_r"], tendon_strain_at_f_max={"soleus_r": 0.06})
    strains = dict(zip(table["actuator"], table["tendon_strain_at_f_max_1"], strict=True))
    assert strains == {"gasmed_r": 0.049, "soleus_r": 0.06}
    units = {u.prefix: u.muscle.tendon_strain_at_f_max for u in find_units(model)}
    assert units == {"gasmed_r/": 0.049, "soleus_r/": 0.06}
    with pytest.raises(ModelError, match="names muscles that are not converted: tibant_r"):
        make_compliant(
            leg[0].copy(), muscles="soleus_r", tendon_strain_at_f_max={"tibant_r": 0.05}, model=leg[1]
        )


def test_a_refused_muscle_changes_nothing(leg):
    native_spec, model = leg
    spec = native_spec.copy()
    before = [a.name for a in spec.actuators]
    # glmax3's range makes its rigid tendon negative: lengthrange0 - range0 L_opt < 0.
    with pytest.raises(ModelError, match=r"muscle 'glmax3_r' maps to a tendon slack length of -259.71 mm"):
        make_compliant(spec, muscles=["soleus_r", "glmax3_r"], model=model)
    with pytest.raises(ModelError, match="muscle 'glmax3_r'"):
        make_compliant(spec, muscles="*", model=model)
    assert [a.name for a in spec.actuators] == before
    assert spec.numeric("soleus_r/hillmt_f_max") is None
    toy = mujoco.MjSpec.from_string(_TOY).compile()
    with pytest.raises(ModelError, match="model= is not this spec compiled"):
        make_compliant(spec, muscles="soleus_r", model=toy)


def test_a_muscle_with_no_equilibrium_at_qpos0_is_refused_before_any_change(leg):
    native_spec, native = leg
    spec = native_spec.copy()
    # The soleus's fibre at qpos0 made 0.155 L_opt long, below De Groote's shortest, 0.2 L_opt.
    length0 = float(native.tendon_length0[native.tendon("soleus_r_tendon").id])
    soleus = spec.actuator("soleus_r")
    soleus.lengthrange = [length0 - 0.002, length0 + 0.05]
    soleus.gainprm[0] = 0.1
    model = _quiet(spec.compile)
    with pytest.raises(ModelError, match="muscle 'soleus_r': no equilibrium at qpos0"):
        make_compliant(spec, muscles=["gasmed_r", "soleus_r"], model=model)
    assert spec.actuator("gasmed_r") is not None and spec.numeric("gasmed_r/hillmt_f_max") is None


def test_the_paper_activation_warns_of_u_over_b(leg):
    spec, model = leg
    with pytest.warns(UserWarning, match=r"settles at u/b = 1.6 u, not at u") as caught:
        make_compliant(spec.copy(), muscles="soleus_r", activation_dynamics="paper", model=model)
    ours = [w for w in caught if "make_compliant" in str(w.message)]
    assert len(ours) == 1 and "\n" not in str(ours[0].message)


def test_skip_converts_what_it_can_and_names_the_rest():
    """unconvertible="skip" on the toy: "auto" converts; the geared, on_joint and motor stay, with why."""
    spec = mujoco.MjSpec.from_string(_TOY)
    with pytest.warns(UserWarning, match="make_compliant: 3 of 4 selected muscles") as caught:
        table = make_compliant(spec, muscles="*", unconvertible="skip")
    ours = [str(w.message) for w in caught if "make_compliant" in str(w.message)]
    assert len(ours) == 1 and "\n" not in ours[0]
    for name in ("geared", "on_joint", "motor"):
        assert f"{name}: " in ours[0]
    assert list(table["actuator"]) == ["auto", "geared", "on_joint", "motor"]  # the model's order
    assert list(table["converted"]) == [True, False, False, False]
    reasons = dict(zip(table["actuator"], table["reason"], strict=True))
    assert reasons["auto"] == ""
    assert reasons["geared"].startswith("muscle 'geared' has gear 2")
    assert reasons["on_joint"].startswith("muscle 'on_joint' does not pull a tendon")
    assert reasons["motor"].startswith("actuator 'motor' is not a MuJoCo muscle")
    assert table.loc[1:, "prefix"].isna().all() and table.loc[1:, "tendon_strain_at_f_max_1"].isna().all()
    assert table.loc[0, "prefix"] == "auto/" and table.loc[0, "tendon_strain_at_f_max_1"] == 0.049
    model = spec.compile()
    assert [u.prefix for u in find_units(model)] == ["auto/"]
    kept = {n: model.actuator(n).id for n in ("geared", "on_joint", "motor")}
    assert [model.actuator_gaintype[i] for i in kept.values()] == [
        mujoco.mjtGain.mjGAIN_MUSCLE, mujoco.mjtGain.mjGAIN_MUSCLE, mujoco.mjtGain.mjGAIN_FIXED,
    ]  # fmt: skip
    # "raise", the default, refuses at the first it cannot convert, and changes nothing.
    spec = mujoco.MjSpec.from_string(_TOY)
    with pytest.raises(ModelError, match="muscle 'geared' has gear 2"):
        make_compliant(spec, muscles="*")
    assert spec.numeric("auto/hillmt_f_max") is None
    with pytest.raises(ValueError, match="unconvertible must be one of raise, skip, got 'ignore'"):
        make_compliant(spec, muscles="*", unconvertible="ignore")
    # A parameter out of range is the call's own: refused under "skip" too.
    with pytest.raises(ValueError, match="tendon_strain_at_f_max must be a number > 0"):
        _quiet(make_compliant, spec, muscles="*", unconvertible="skip", tendon_strain_at_f_max=-1.0)


def test_raise_converts_every_row(triceps):
    _, _, table = triceps
    assert list(table["converted"]) == [True] * 3 and list(table["reason"]) == [""] * 3


@pytest.mark.slow
def test_skip_converts_78_of_the_leg_s_80(leg):
    """muscles="*", unconvertible="skip": every leg muscle but glmax3_r and glmax3_l, each named with why."""
    spec, native = leg
    spec = spec.copy()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        table = make_compliant(spec, muscles="*", unconvertible="skip", model=native)
    ours = [str(w.message) for w in caught if "make_compliant" in str(w.message)]
    assert len(ours) == 1 and "\n" not in ours[0], ours
    assert ours[0].startswith("make_compliant: 2 of 80 selected muscles cannot be converted and stay native:")
    assert len(table) == 80 and int(table["converted"].sum()) == 78
    skipped = table[~table["converted"]]
    assert list(skipped["actuator"]) == ["glmax3_r", "glmax3_l"]
    for row in skipped.itertuples():
        # Its XML lengthrange's range0 x L_opt exceeds lengthrange0: no tendon is left.
        assert row.reason.startswith(f"muscle {row.actuator!r} maps to a tendon slack length of -")
        assert f"{row.actuator}: {row.reason}" in ours[0]
        assert row.tendon_slack_length_m < 0 and pd.isna(row.prefix)
    model = _quiet(spec.compile)
    units = find_units(model)
    assert len(units) == 78
    native_left = [model.actuator(i).name for i in range(model.nu) if model.actuator_gaintype[i] == 2]
    assert native_left == ["glmax3_r", "glmax3_l"]
    # The native layout kept: nu, the names and their order, each unit in its muscle's place.
    assert model.nu == native.nu == 80
    assert [model.actuator(i).name for i in range(80)] == [native.actuator(i).name for i in range(80)]
    np.testing.assert_array_equal(model.actuator_ctrlrange, native.actuator_ctrlrange)
    np.testing.assert_array_equal(model.actuator_trnid, native.actuator_trnid)
    assert sorted(u.actuator for u in units) == [i for i in range(80) if model.actuator_gaintype[i] != 2]
    assert model.na == 78 * 3 + 2 and model.nuserdata == 78 * 4  # three states a unit, two native


def test_a_policy_s_ctrl_lands_on_the_same_muscles_and_force_reads_as_a_native_muscle_s(leg):
    """soleus_r keeps its index: ctrl written there drives it alone; its actuator_force is its pull (< 0)."""
    spec, native = leg
    spec = spec.copy()
    make_compliant(spec, muscles=list(TRICEPS), model=native)
    model = _held(_quiet(spec.compile), timestep_s=RK4_STEP_S)
    soleus = native.actuator("soleus_r").id
    assert model.actuator("soleus_r").id == soleus
    d = mujoco.MjData(model)
    with hillmt_mj.installed(_quiet(hillmt_mj.Controller, model), d):
        d.ctrl[soleus] = 1.0  # by index, as a policy for the native model writes it
        mujoco.mj_step(model, d, 200)
        mujoco.mj_forward(model, d)
        state = {p: hillmt_mj.unit_state(model, d, p + "/") for p in TRICEPS}
    assert state["soleus_r"].activation > 0.5 and state["gasmed_r"].activation == 0.0
    assert d.actuator_force[soleus] == pytest.approx(-state["soleus_r"].force_N, rel=1e-12)
    assert d.actuator_force[soleus] < -10.0  # N: it pulls
    assert d.actuator_force[model.actuator("gasmed_r").id] == pytest.approx(
        -state["gasmed_r"].force_N, rel=1e-12
    )


@pytest.mark.slow
def test_every_leg_muscle_converts(leg):
    """All 78 leg muscles whose mapping has a tendon (glmax3_l and _r have none) become units that step."""
    _, native = leg
    names = [native.actuator(i).name for i in range(native.nu)]
    spec, model, table = _converted(leg, [n for n in names if not n.startswith("glmax3")])
    assert len(table) == 78
    native_left = [model.actuator(i).name for i in range(model.nu) if model.actuator_gaintype[i] == 2]
    assert native_left == ["glmax3_r", "glmax3_l"]
    assert len(find_units(model)) == 78
    held = _held(model, timestep_s=RK4_STEP_S)
    recording = _run(held, t_end_s=0.01, excitation=lambda t: 0.2, motion=False)
    assert np.isfinite(recording[2]).all()


#: The resting tone (1), above the De Groote law's activation floor (Muscle.min_activation, 0.01).
TONE = 0.05


def _whole_leg(leg, **kwargs):
    """myoLeg with every convertible muscle (78: all but glmax3_r, glmax3_l) made compliant."""
    _, native = leg
    names = [native.actuator(i).name for i in range(native.nu)]
    return _converted(leg, [n for n in names if not n.startswith("glmax3")], **kwargs)[1]


def _free_run(model, *, t_end_s, unit_step="auto", seed=0):
    """Step the leg at its own options under random excitations (new every 50 ms); its MjData."""
    controller = _quiet(hillmt_mj.Controller, model, unit_step=unit_step)
    exc = [model.actuator(name).id for name in _native_names(controller.units)]
    rng = np.random.default_rng(seed)
    d = mujoco.MjData(model)
    every = round(0.05 / model.opt.timestep)
    with hillmt_mj.installed(controller, d):
        for k in range(round(t_end_s / model.opt.timestep)):
            if k % every == 0:
                d.ctrl[exc] = rng.uniform(0.0, 1.0, len(exc))
            mujoco.mj_step(model, d)
            if any(w.number for w in d.warning):
                break
    return d


@pytest.mark.slow
def test_the_whole_leg_runs_10_s_at_its_own_step(leg):
    """78 units at myoLeg's own options (Euler, 2 ms; gravity, contact, equalities): finite, no warning.

    The explicit unit step diverges there (MuJoCo warns and resets the data): measured, at 0.90 s under
    the native passive curve (the default), at 0.010 s under De Groote's.
    """
    model = _whole_leg(leg)
    _, native = leg
    assert (model.opt.timestep, model.opt.integrator, model.opt.disableflags) == (
        native.opt.timestep, native.opt.integrator, native.opt.disableflags,
    ) == (0.002, mujoco.mjtIntegrator.mjINT_EULER, 0)  # fmt: skip
    d = _free_run(model, t_end_s=10.0)
    assert [w.number for w in d.warning] == [0] * len(d.warning)
    assert d.time == pytest.approx(10.0, abs=1e-9)
    assert np.isfinite(d.act).all() and np.isfinite(d.qpos).all()
    assert np.ptp(d.act) > 0.0
    explicit = _free_run(model, t_end_s=1.0, unit_step="explicit")
    assert any(w.number for w in explicit.warning) or not np.isfinite(explicit.act).all()


def _random_pose(model, rng):
    """A random pose: every independent limited hinge uniform over the middle 80% of its range.

    The free root stays at qpos0; a joint an equality couples to another (the knee's patella and
    tibia coordinates) follows its polynomial (MuJoCo's polycoef), as `_pose` sets it.
    """
    qpos = model.qpos0.copy()
    coupled = {
        int(model.eq_obj1id[i]): i for i in range(model.neq) if model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT
    }
    for j in range(model.njnt):
        if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE or not model.jnt_limited[j] or j in coupled:
            continue
        lo, hi = model.jnt_range[j]
        qpos[model.jnt_qposadr[j]] = rng.uniform(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo))
    for y, i in coupled.items():
        x = int(model.eq_obj2id[i])
        dx = qpos[model.jnt_qposadr[x]] - model.qpos0[model.jnt_qposadr[x]]
        c = model.eq_data[i, :5]
        qpos[model.jnt_qposadr[y]] = model.qpos0[model.jnt_qposadr[y]] + sum(c[k] * dx**k for k in range(5))
    return qpos


def _tension_drift(model, qpos, *, balanced_at: float, steps: int):
    """Each unit's largest tension change over `steps` steps at the held pose and tone, over F_max.

    The fibres are equilibrated at the activation `balanced_at`, then the activation set to the tone.
    """
    controller = _quiet(hillmt_mj.Controller, model)
    units = controller.units
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    for activation in (balanced_at, TONE):
        for unit in units:
            hillmt_mj.set_unit_state(model, d, unit.prefix, activation=activation)
        if activation == balanced_at:
            hillmt_mj.equilibrate(model, d)
    exc = [model.actuator(name).id for name in _native_names(units)]
    acts = []
    with hillmt_mj.installed(controller, d):
        for k in range(steps + 1):
            d.qpos[:], d.qvel[:] = qpos, 0.0
            d.ctrl[exc] = TONE
            acts.append(d.act.copy())
            if k < steps:
                mujoco.mj_step(model, d)
    # `unit_state(..., driven=True).force_N` at every step, read for all the steps at once.
    samples = np.array(acts)
    held_q, held_v = np.tile(qpos, (len(samples), 1)), np.zeros((len(samples), model.nv))
    forces = np.column_stack(
        [
            unit_state_lib.state_fields(model, u, qpos=held_q, qvel=held_v, act=samples, excitation=TONE)[
                "force_N"
            ]
            for u in units
        ]
    )
    f_max = np.array([u.muscle.f_max_N for u in units])
    return dict(zip(_native_names(units), np.max(np.abs(forces - forces[0]), axis=0) / f_max, strict=True))


@pytest.mark.slow
def test_equilibrate_at_random_poses_holds_every_unit_s_tension(leg):
    """At 3 random poses held still, activation at the tone (0.05), Euler 2 ms with the implicit step:
    after `equilibrate` every unit's tension moves by less than 1% of its F_max over 20 ms.

    Equilibrated at rest instead (activation 0) and then set to the tone, some unit's does not: the
    balance is the activation's. (From the qpos0 rest fibre, not equilibrated at all, some tendons
    at these poses are strained so far that their force is 1e9 F_max and more: MuJoCo flags it.)
    """
    held = _held(_whole_leg(leg), timestep_s=2e-3, integrator=mujoco.mjtIntegrator.mjINT_EULER)
    rng = np.random.default_rng(39)
    worst, unbalanced = [], []
    for _ in range(3):
        qpos = _random_pose(held, rng)
        drift = _tension_drift(held, qpos, balanced_at=TONE, steps=10)
        assert len(drift) == 78
        name = max(drift, key=drift.get)
        worst.append((name, drift[name]))
        at_rest = _tension_drift(held, qpos, balanced_at=0.0, steps=10)
        name = max(at_rest, key=at_rest.get)
        unbalanced.append((name, at_rest[name]))
    print("equilibrated, worst per pose:", worst, "equilibrated at rest:", unbalanced)
    assert all(w < 0.01 for _, w in worst), worst
    assert max(w for _, w in unbalanced) > 0.01, unbalanced


def _burst_from_tone(t_s):
    """A tone until 0.2 s, a burst of 0.6 to 0.5 s, then 0 (the excitation falls to rest)."""
    return TONE if t_s < 0.2 else 0.6 if t_s < 0.5 else 0.0


@pytest.mark.slow
@pytest.mark.parametrize(
    ("activation_dynamics", "ce_power_bound"),
    # CE power's worst, measured: 4.1% under MuJoCo's activation (make_compliant's default; glmin1_l,
    # the step after the burst's end, from which it falls slower than De Groote's), 1.4% under De Groote's.
    [("mujoco", 0.05), ("degroote2016", 0.02)],
)
def test_every_leg_unit_matches_the_reference_at_the_leg_s_own_step(leg, activation_dynamics, ce_power_bound):
    """Knee 0 -> 2 rad, ankle +-0.4 rad over 1 s, Euler at 2 ms: force within 1% of peak, median <= 0.2%.

    The units first settle for 0.1 s at the tone, at the motion's first pose held (qpos0 with
    the knee's couplings): they are attached in equilibrium at qpos0 with no activation
    (settled so, not by `hillmt_mj.equilibrate`, as its numbers were measured). At raw qpos0,
    which breaks the patella's couplings, the vasti's tendons are slack and go taut in the
    motion's first steps: the step where one does is off by up to 4.9% of peak force
    (vaslat_r; docs/model.md).
    """
    settle_s, dt = 0.1, 2e-3
    held = _held(
        _whole_leg(leg, activation_dynamics=activation_dynamics),
        timestep_s=dt,
        integrator=mujoco.mjtIntegrator.mjINT_EULER,
    )
    recording = _run(
        held, t_end_s=1.0 + settle_s, excitation=_burst_from_tone, motion=True, activation0=TONE,
        pose_delay_s=settle_s,
    )  # fmt: skip
    k0 = round(settle_s / dt)
    qpos, qvel, act = recording
    from hillmt_mj.sim import mjstep

    settled = mjstep.Recording(
        qpos[k0:], qvel[k0:], act[k0:], model=held, units=recording.units,
        time_s=recording.time_s[k0:] - recording.time_s[k0], excitation=recording.excitation[k0:],
    )  # fmt: skip
    from hillmt_mj.studies.check import prescribed

    errors = {u.prefix: prescribed.check_unit(held, settled, u.prefix).errors for u in settled.units}
    worst = {name: max(errors, key=lambda p: errors[p][name]) for name in prescribed.TRACES}
    report = {name: (p, errors[p][name]) for name, p in worst.items()}
    force = np.array([e["force_N"] for e in errors.values()])
    assert len(force) == 78
    # Measured, De Groote's activation: force median 0.038%, max 0.064%; CE length max 0.094%.
    # MuJoCo's: force median 0.036%, max 0.21% (glmin1_r); CE length max 0.12%.
    assert force.max() <= 0.01 and np.median(force) <= 0.002, report
    assert max(e["ce_length_m"] for e in errors.values()) <= 0.01, report
    # CE power, force x the fibre's velocity over a step, is not asked for: at most `ce_power_bound`
    # (median 0.3%), where a burst's onset or end falls within a step (docs/model.md).
    assert max(e["ce_power_W"] for e in errors.values()) <= ce_power_bound, report


def _excitation(t_s):
    """A tone, a burst of 0.6 from 0.1 s to 0.5 s, then a tone of 0.2."""
    return TONE if t_s < 0.1 else 0.6 if t_s < 0.5 else 0.2


@pytest.mark.slow
def test_triceps_match_the_reference_under_prescribed_knee_and_ankle_motion(leg):
    """Knee 0 -> 2 rad, ankle +-0.4 rad over 1 s, RK4 at 2.5e-4 s: each unit within 0.5% of its reference.

    The units start at the tone's activation: from rest (activation 0) the
    burst's onset crosses the law's activation floor, a kink in the rates
    (max(a, 0.01)), and the first step after it puts the CE power 1.1% off
    for the gastrocnemii at 2.5e-4 s (0.3% at 1.25e-4 s; the force 0.01%):
    docs/reuse.md states it.
    """
    _, model, _ = _converted(leg, list(TRICEPS))
    held = _held(model, timestep_s=RK4_STEP_S)
    recording = _run(held, t_end_s=1.0, excitation=_excitation, motion=True, activation0=TONE)
    lengths = {p: s["mt_length_m"] for p, s in recording.unit_states().items()}
    # The motion stretches each path by centimetres (the gastrocnemii over the knee too).
    assert all(np.ptp(v) > 0.01 for v in lengths.values()), {p: np.ptp(v) for p, v in lengths.items()}
    for name in TRICEPS:
        result = hillmt_testing.assert_unit_matches_reference(held, recording, name + "/", tolerance=0.005)
        print(result.line(), result.errors)


#: The isometric check's activation (1), and the stiff tendon's strain at F_max (1).
ISOMETRIC_ACTIVATION = 0.2
STIFF_STRAIN = 1e-4
DEFAULT_STRAIN = DEFAULT_TENDON_STRAIN_AT_F_MAX


def _native_force_N(model, name, activation):
    """The native muscle's isometric tension at qpos0 (N): MuJoCo's a FL + FP, times F_max."""
    i = model.actuator(name).id
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    length = d.actuator_length[i]
    gain = mujoco.mju_muscleGain(
        length, 0.0, model.actuator_lengthrange[i], model.actuator_acc0[i], model.actuator_gainprm[i, :9]
    )
    bias = mujoco.mju_muscleBias(
        length, model.actuator_lengthrange[i], model.actuator_acc0[i], model.actuator_biasprm[i, :9]
    )
    return -(activation * gain + bias)


def _unit_curves_force_N(m, activation, fiber_length_m):
    """A converted unit's isometric fibre force (N) at a fibre length, no pennation: F_max (a f_L + f_PE).

    De Groote's active curve, the native muscle's passive one (`make_compliant`'s default, passive="native").
    """
    x = fiber_length_m / m.optimal_fiber_length_m
    active = activation * degroote.active_force_length_kernel(x)
    return m.f_max_N * (active + passive.mujoco_force_kernel(x, m.lmax_1, m.fpmax_1))


def test_isometric_force_at_qpos0_with_a_stiff_tendon(leg, record_property):
    """Each triceps unit's steady force at qpos0 against the native muscle's, at the same activation.

    Within 3% where the two laws' curves agree that well at the muscle's
    length; where they do not, the unit is held to its curves (0.5%: De
    Groote's active curves, the native passive one, `make_compliant`'s
    default) and the curves' difference is stated: the conversion is exact,
    the laws differ.
    """
    _, native = leg
    _, model, table = _converted(leg, list(TRICEPS), tendon_strain_at_f_max=STIFF_STRAIN)
    # The stiff tendon makes the fibre fast (its rate ~6e4 / s at activation 0.2, 20x that near the
    # activation floor): start at the activation, and step inside RK4's stability (2e-5 s is not).
    held = _held(model, timestep_s=1e-5)
    recording = _run(
        held,
        t_end_s=0.01,
        excitation=lambda t: ISOMETRIC_ACTIVATION,
        motion=False,
        activation0=ISOMETRIC_ACTIVATION,
    )
    states = recording.unit_states()
    mapped = {m.actuator: m for m in native_muscles(native, muscles=list(TRICEPS))}
    lines = []
    for name in TRICEPS:
        s, m = states[name + "/"], mapped[name]
        a, force = float(s["activation"][-1]), float(s["force_N"][-1])
        assert a == pytest.approx(ISOMETRIC_ACTIVATION, rel=1e-6)
        assert abs(s["force_N"][-1] - s["force_N"][-200]) <= 1e-4 * force  # steady
        fiber = float(s["ce_length_m"][-1])
        # The tendon at 1e-4 strain: the fibre is the rigid muscle's, MT length minus slack length.
        assert fiber == pytest.approx(
            m.mt_length_qpos0_m - m.tendon_slack_length_m, abs=2 * STIFF_STRAIN * 0.5
        )
        native_N = _native_force_N(native, name, a)
        curve_N = _unit_curves_force_N(m, a, m.mt_length_qpos0_m - m.tendon_slack_length_m)
        curves = curve_N / native_N - 1
        unit = force / native_N - 1
        line = (
            f"{name}: l/L_opt {m.fiber_length_qpos0_norm:.4f}, unit {force:.1f} N, native {native_N:.1f} N"
            f" ({100 * unit:+.2f}%), unit's curves {curve_N:.1f} N (curves differ {100 * curves:+.2f}%)"
        )
        lines.append(line)
        record_property(name, line)
        assert force == pytest.approx(_unit_curves_force_N(m, a, fiber), rel=5e-3), line
        if abs(curves) <= 0.03:
            assert abs(unit) <= 0.03, line
        else:
            assert abs(unit - curves) <= 0.005, line
    print("\n".join(lines))


#: At qpos0 and rest, myoLeg's 78 convertible muscles: (passive, tendon strain at F_max) -> the units' total
#: tension (N), its activation floor's share (a_min F_max f_L, N) and the right ankle's actuator torque (N m),
#: measured. The native muscles, the same 78: 1107.0 N, -7.53 N m (all 80: 1131.4 N).
RESTING = {
    ("native", DEFAULT_STRAIN): (1708.5, 811.0, -8.91),
    ("degroote2016", DEFAULT_STRAIN): (2815.7, 815.0, -21.29),
    ("native", STIFF_STRAIN): (1912.6, 806.1, -10.20),
}
NATIVE_RESTING = (1107.0, -7.53)


@pytest.mark.parametrize(("choice", "strain"), list(RESTING))
def test_the_leg_s_resting_tension_and_ankle_torque_by_passive_curve(leg, choice, strain, record_property):
    """Each unit at rest at qpos0 holds F_max (a_min f_L + f_PE) of its own passive curve, by the callback.

    The units' tension beyond the activation floor is the passive fibres': under the native curve it is
    the native muscles' own where the tendon is stiff (strain 1e-4), and less with the default Achilles-like
    strain (the tendon takes up some of the stretch); under De Groote's it is nearly twice theirs.
    """
    _, native = leg
    with warnings.catch_warnings():
        warnings.filterwarnings(
            "ignore", message="make_compliant: 2 of 80 selected muscles cannot be converted"
        )
        _, model, table = _converted(
            leg, "*", unconvertible="skip", passive=choice, tendon_strain_at_f_max=strain
        )
    data = mujoco.MjData(model)
    with hillmt_mj.installed(hillmt_mj.Controller(model), data):
        mujoco.mj_forward(model, data)
    units = find_units(model)
    assert len(units) == 78 and list(table.loc[table["converted"], "passive"].unique()) == [choice]
    names = _native_names(units)
    tension = -data.actuator_force[[model.actuator(n).id for n in names]]
    floor = np.empty(len(units))
    for k, unit in enumerate(units):
        m = unit.muscle
        x = unit.fiber_length0_m / m.optimal_fiber_length_m
        floor[k] = m.f_max_N * m.min_activation * degroote.active_force_length_kernel(x)
        curve, lmax, fpmax = passive.curve_parameters(m)
        f_pe = passive.force_kernel(x, int(curve), m.passive_strain_at_f_max, lmax, fpmax)
        assert tension[k] == pytest.approx(floor[k] + m.f_max_N * f_pe, rel=1e-9), unit.prefix
    d = mujoco.MjData(native)
    mujoco.mj_forward(native, d)
    native_N = float(-d.actuator_force[[native.actuator(n).id for n in names]].sum())
    ankle = float(data.qfrc_actuator[model.joint(ANKLE).dofadr[0]])
    native_ankle = float(d.qfrc_actuator[native.joint(ANKLE).dofadr[0]])
    line = (
        f"passive={choice}, strain {strain:g}: tension {tension.sum():.1f} N (floor {floor.sum():.1f} N,"
        f" passive {tension.sum() - floor.sum():.1f} N), ankle {ankle:.2f} N m;"
        f" native {native_N:.1f} N, {native_ankle:.2f} N m"
    )
    record_property("resting", line)
    print(line)
    assert (native_N, native_ankle) == pytest.approx(NATIVE_RESTING, abs=0.05)
    assert (tension.sum(), floor.sum(), ankle) == pytest.approx(RESTING[choice, strain], abs=0.05), line
    if choice == "native" and strain == STIFF_STRAIN:
        assert tension.sum() - floor.sum() == pytest.approx(native_N, rel=2e-3), line


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:hillmt_mj. this model runs its muscle-tendon units at")
def test_euler_at_2_ms_is_in_range_with_the_implicit_step_and_out_of_it_without(leg):
    """myoLeg's own options (Euler, 2 ms) on the prescribed run: the triceps within 0.5% (docs/model.md).

    The explicit rates there were the measured gap (docs/reuse.md): force 1.9-3.2% off, CE power 16-46%.
    """
    from hillmt_mj.studies.check import prescribed

    _, model, _ = _converted(leg, list(TRICEPS))
    held = _held(model, timestep_s=2e-3, integrator=mujoco.mjtIntegrator.mjINT_EULER)
    errors = {}
    for step in ("implicit", "explicit"):
        recording = _run(
            held, t_end_s=1.0, excitation=_excitation, motion=True, activation0=TONE, unit_step=step
        )
        errors[step] = {n: prescribed.check_unit(held, recording, n + "/").errors for n in TRICEPS}
    print(errors)
    assert all(e["force_N"] <= 0.005 and e["ce_length_m"] <= 0.005 for e in errors["implicit"].values())
    assert all(0.005 < e["force_N"] < 0.05 for e in errors["explicit"].values()), errors
    assert all(e["ce_power_W"] > 0.05 for e in errors["explicit"].values()), errors


@pytest.mark.slow
def test_bench_times_the_myoleg():
    from hillmt_mj.studies.bench.myoleg import myoleg_cost

    result = _quiet(myoleg_cost, steps=20, repeats=1)
    assert (
        result["units_all"] == 78 and result["integrator"] == "mjINT_EULER" and result["timestep_s"] == 0.002
    )
    for key in ("native", "triceps", "all"):
        assert result[f"{key}_us_per_step"] > 0.0  # and each ran: d.time reached, no warning (NotRunError)
    assert result["all_over_native"] == pytest.approx(
        result["all_us_per_step"] / result["native_us_per_step"]
    )


@pytest.mark.slow
def test_the_docs_example_runs():
    """docs/reuse.md's "Compliant tendons" example: its ```py blocks (test_reuse runs the ```python ones)."""
    text = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "reuse.md").read_text()
    section = text[text.index("## Compliant tendons for a MuJoCo musculoskeletal model") :]
    end = section.find("\n## ", 3)
    section = section if end < 0 else section[:end]
    blocks = re.findall(r"```py\n(.*?)```", section, flags=re.S)
    assert blocks
    exec(compile("\n".join(blocks), "docs/reuse.md", "exec"), {"__name__": "docs_reuse_compliant"})  # noqa: S102
