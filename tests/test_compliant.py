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

import warnings

import mujoco
import numpy as np
import pytest

from hillmt_mj.model.files import ModelError
from hillmt_mj.model.native import mapping_table, native_muscles

myo_sim = pytest.importorskip("myo_sim")

TRICEPS = ("soleus_r", "gasmed_r", "gaslat_r")


def _quiet(call, *args):
    with warnings.catch_warnings():
        # myo_sim composes the legs with an empty attach prefix, and MuJoCo says so on each compile.
        warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")
        return call(*args)


def _leg_spec() -> mujoco.MjSpec:
    return _quiet(myo_sim.load_spec, "myolegs")


@pytest.fixture(scope="module")
def leg():
    """myoLeg's spec and its compiled model, once per module (read-only: copy before changing)."""
    spec = _leg_spec()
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
