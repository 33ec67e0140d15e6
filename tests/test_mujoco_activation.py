"""MuJoCo's own muscle activation for a unit (`activation_dynamics="mujoco"`, physics/mujoco_activation.py).

The law is MuJoCo's `mju_muscleDynamics` (src/engine/engine_util_misc.c):
checked by hand at points on each branch, and against MuJoCo's own function.
A unit converted by `make_compliant` (its default activation law) on a small
host then activates as the native muscle it replaces, driven by the same
ctrl step 0 -> 1 -> 0 beside it: under the explicit rates and Euler, to
rounding at the host's own step; under the implicit unit step, the
activation is the law's exact solution (the scipy reference's), and the
native muscle's Euler steps converge onto it, its 90% rise and fall times
within 2% at 0.1 ms (the issue's done-when).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj import make_compliant
from hillmt_mj.model.readback import find_units
from hillmt_mj.physics import mujoco_activation, unit_law, unit_step
from hillmt_mj.sim import reference
from hillmt_mj.sim.unit_state import find_unit

#: myoLeg's dynprm (tau_act, tau_deact (s); every muscle of it has tausmooth 0).
TAU_ACT_S, TAU_DEACT_S = 0.01, 0.04
#: How long each half of the ctrl step holds (s): 1 for the first, 0 for the second.
HOLD_S = 0.3
#: The issue's done-when: the 90% rise and fall times within 2% of the native muscle's.
TIME_RTOL = 0.02
#: The implicit step's activation error at 2 ms (`unit_step`: 6 RK4 steps a host step): 1.2e-6
#: measured from rest, where MuJoCo's law at myoLeg's dynprm is fastest (tau_act 5 ms).
MAP_ATOL = 2e-6


def _by_hand(u, a, tau_act, tau_deact, width):
    """mju_muscleDynamics written out again, from the C source, for the hand checks."""
    ctrl, act = min(max(u, 0.0), 1.0), min(max(a, 0.0), 1.0)
    t_act, t_deact = tau_act * (0.5 + 1.5 * act), tau_deact / (0.5 + 1.5 * act)
    dctrl = ctrl - a
    if width < 1e-15:
        tau = t_act if dctrl > 0 else t_deact
    else:
        x = min(max(dctrl / width + 0.5, 0.0), 1.0)
        tau = t_deact + (t_act - t_deact) * (6 * x**5 - 15 * x**4 + 10 * x**3)
    return dctrl / max(1e-15, tau)


@pytest.mark.parametrize(
    ("u", "a", "width", "hand"),
    [
        # Rising, the step branch: tau_act = 0.01 (0.5 + 1.5 x 0.3) = 0.0095 s.
        (1.0, 0.3, 0.0, 0.7 / 0.0095),
        # Falling, the step branch: tau_deact = 0.04 / (0.5 + 1.5 x 0.6) = 0.04 / 1.4 s.
        (0.2, 0.6, 0.0, -0.4 * 1.4 / 0.04),
        # Smoothed, dctrl 0.05 of a width 0.2: sigmoid(0.75) = 0.896484375 between
        # tau_deact 0.032 s and tau_act 0.0125 s (act 0.5).
        (0.55, 0.5, 0.2, 0.05 / (0.032 + (0.0125 - 0.032) * 0.896484375)),
        # The smoothing saturates beyond half a width: tau_act alone (act 0.1: 0.0065 s).
        (0.5, 0.1, 0.2, 0.4 / 0.0065),
        # ctrl clamped to 1; act below 0 clamped to 0 in the time constant, not in dctrl.
        (1.5, -0.05, 0.0, 1.05 / 0.005),
        # ctrl below 0 clamped to 0: tau_deact at act 0.2 = 0.04 / 0.8 s.
        (-0.3, 0.2, 0.0, -0.2 * 0.8 / 0.04),
        # No excess excitation, no rate (the step branch takes tau_deact there).
        (0.4, 0.4, 0.0, 0.0),
    ],
)
def test_the_law_at_hand_values(u, a, width, hand):
    got = mujoco_activation.activation_rate_kernel(u, a, TAU_ACT_S, TAU_DEACT_S, width)
    assert got == pytest.approx(hand, rel=1e-13, abs=1e-13)
    assert got == pytest.approx(_by_hand(u, a, TAU_ACT_S, TAU_DEACT_S, width), rel=1e-13, abs=1e-13)
    # The unit's dispatch reaches it, the width in Eq. 7's a's slot (`unit_law.parameters`).
    routed = unit_law.activation_rate_kernel(
        u, a, unit_law.ACTIVATION_MUJOCO, width, 0.625, TAU_ACT_S, TAU_DEACT_S
    )
    assert routed == got


def test_the_law_is_mujocos_own_function_to_the_bit():
    """Against MuJoCo's mju_muscleDynamics over controls, activations and dynprm, both branches."""
    rng = np.random.default_rng(39)
    for _ in range(2000):
        u, a = rng.uniform(-0.3, 1.3), rng.uniform(-0.1, 1.1)
        dynprm = np.array(
            [rng.uniform(0.005, 0.05), rng.uniform(0.01, 0.1), rng.choice([0.0, 0.05, 0.3, 1.0])]
        )
        ours = mujoco_activation.activation_rate_kernel(u, a, *dynprm)
        assert ours == mujoco.mju_muscleDynamics(u, a, dynprm), (u, a, dynprm)
    assert mujoco_activation.sigmoid_kernel(0.5) == mujoco.mju_sigmoid(0.5) == 0.5


def _host(timestep_s: float, tausmooth: float) -> mujoco.MjSpec:
    """A pendulum pulled by two like muscles on two like tendons: "native" stays, "unit" converts."""
    muscle = f'force="50" timeconst="{TAU_ACT_S} {TAU_DEACT_S}" tausmooth="{tausmooth}"'
    return mujoco.MjSpec.from_string(f"""
<mujoco>
  <option timestep="{timestep_s}" integrator="Euler"/>
  <worldbody>
    <site name="origin"/>
    <body pos="0 0 -0.5">
      <joint name="hinge" type="hinge" axis="0 1 0" range="-1 1" damping="5"/>
      <geom size="0.05" mass="1"/>
      <site name="insertion" pos="0.1 0 0"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="path_native"><site site="origin"/><site site="insertion"/></spatial>
    <spatial name="path_unit"><site site="origin"/><site site="insertion"/></spatial>
  </tendon>
  <actuator>
    <muscle name="native" tendon="path_native" {muscle}/>
    <muscle name="unit" tendon="path_unit" {muscle}/>
  </actuator>
</mujoco>""")


def _step_run(timestep_s: float, tausmooth: float = 0.0, **controller):
    """Both muscles driven by ctrl 1 for HOLD_S, then 0 for HOLD_S.

    Returns:
        The model, the native's and the unit's activation traces, and the unit's tendon length (m).
    """
    spec = _host(timestep_s, tausmooth)
    table = make_compliant(spec, muscles="unit")
    assert list(table["activation_dynamics"]) == ["mujoco"]  # make_compliant's default
    model = spec.compile()
    data = mujoco.MjData(model)
    native, unit = model.actuator("native"), model.actuator("unit")
    n = round(HOLD_S / timestep_s)
    acts = np.zeros((2 * n + 1, 2))
    length = np.zeros(2 * n + 1)
    mujoco.mj_forward(model, data)
    length[0] = data.actuator_length[unit.id]
    with hillmt_mj.installed(hillmt_mj.Controller(model, **controller), data):
        for k in range(2 * n):
            data.ctrl[[native.id, unit.id]] = 1.0 if k < n else 0.0
            mujoco.mj_step(model, data)
            acts[k + 1] = data.act[native.actadr[0]], data.act[unit.actadr[0]]
            length[k + 1] = data.actuator_length[unit.id]
    return model, acts[:, 0], acts[:, 1], length


def _ninety_percent_times_s(activation: np.ndarray, timestep_s: float) -> tuple[float, float]:
    """When the trace first reaches 0.9 rising, and 90% of the way down after the step to 0 (s).

    Each interpolated linearly between the two samples around it.
    """
    n = (activation.size - 1) // 2
    rise, fall = activation[: n + 1], activation[n:]

    def crossing(trace, level, up):
        k = int(np.argmax(trace >= level if up else trace <= level))
        assert k > 0, "the level is never reached"
        return (k - 1 + (level - trace[k - 1]) / (trace[k] - trace[k - 1])) * timestep_s

    return crossing(rise, 0.9, True), crossing(fall, 0.1 * fall[0], False)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
@pytest.mark.parametrize("tausmooth", [0.0, 0.3])
def test_explicit_rates_under_euler_are_the_native_muscle_s_activation(tausmooth, compiled):
    """At myoLeg's 2 ms, explicit rates: the host's Euler steps the unit's activation as the native's."""
    model, native, unit, _ = _step_run(
        2e-3, tausmooth, unit_step="explicit", compiled=compiled, warn_unvalidated=False
    )
    (read,) = find_units(model)
    assert read.muscle.activation_dynamics == "mujoco"
    assert read.muscle.activation_smoothing_width == tausmooth  # the native dynprm[2], saved and read back
    assert native[-1] < 0.01 < 0.99 < native[round(HOLD_S / 2e-3)]  # both steps ran their course
    np.testing.assert_allclose(unit, native, rtol=0, atol=4 * np.finfo(float).eps)


def test_the_implicit_step_rises_and_falls_as_the_native_muscle_within_2_percent():
    """The default (implicit) unit step: exact activation; native Euler converges onto it, first order.

    At 0.1 ms the 90% rise and fall times agree within 2% (measured: 0.56% and
    0.18%; at myoLeg's 2 ms the native's own Euler steps are 14% and 3.7% early,
    docs/reuse.md); halving the step halves the gap, as Euler's error does.
    """
    gaps = {}
    for timestep_s in (2e-4, 1e-4):  # the times are checked at the last, 0.1 ms
        _, native, unit, _ = _step_run(timestep_s)
        ours, theirs = _ninety_percent_times_s(unit, timestep_s), _ninety_percent_times_s(native, timestep_s)
        gaps[timestep_s] = np.max(np.abs(unit - native))
    for got, want in zip(ours, theirs, strict=True):
        assert got == pytest.approx(want, rel=TIME_RTOL), (ours, theirs)
    # Euler's global error is first order in the step: the gap halves with it.
    assert gaps[2e-4] / gaps[1e-4] == pytest.approx(2.0, rel=0.05), gaps


def test_the_reference_gives_the_same_activation_at_the_host_s_step():
    """The scipy reference (`reference.simulate_unit`) on the run's own MT length: the same activation.

    At 2 ms the implicit step's RK4 activation is within MAP_ATOL of the exact
    law; the native muscle's Euler is not (0.15 off).
    """
    timestep_s = 2e-3
    model, native, unit, length = _step_run(timestep_s)
    n = round(HOLD_S / timestep_s)
    time_s = np.arange(2 * n + 1) * timestep_s
    excitation = np.where(np.arange(2 * n + 1) < n, 1.0, 0.0)
    states = reference.simulate_unit(
        find_unit(model, "unit/"), time_s=time_s, mt_length_m=length, excitation=excitation
    )
    assert np.max(np.abs(unit - states[0])) <= MAP_ATOL
    assert np.max(np.abs(native - states[0])) > 0.1  # the native's own Euler error at 2 ms


def test_the_step_map_integrates_the_law_exactly():
    """`unit_step.activation_at_kernel` under the MuJoCo code against a fine RK4 of the kernel itself."""
    spec = _host(2e-3, 0.3)
    make_compliant(spec, muscles="unit")
    (read,) = find_units(spec.compile())
    p = np.array(
        unit_step.block(
            read.muscle, mt_rest_length_m=0.0, u_lo=0.0, u_hi=1.0, fiber_length0_m=0.05, mt_offset_m=0.0
        )
    )
    assert p[unit_step.LAW + 9] == unit_law.ACTIVATION_MUJOCO and p[unit_step.LAW + 10] == 0.3
    for u, a0 in ((1.0, 0.0), (0.0, 1.0), (0.6, 0.5), (0.45, 0.5)):
        a, steps = a0, 400  # fine RK4 of the kernel: ~1e-13 of the activation
        dt = 2e-3 / steps
        for _ in range(steps):
            k1 = _rate(u, a)
            k2 = _rate(u, a + 0.5 * dt * k1)
            k3 = _rate(u, a + 0.5 * dt * k2)
            k4 = _rate(u, a + dt * k3)
            a += dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        end = unit_step.activation_at_kernel(unit_law.LAW_DEGROOTE, p, u, a0, 2e-3)[1]
        # Measured: 1.2e-6 from rest (tau_act 5 ms there, faster than De Groote's 7.5 ms).
        assert end == pytest.approx(a, abs=MAP_ATOL), (u, a0)


def _rate(u, a):
    return mujoco_activation.activation_rate_kernel(u, a, TAU_ACT_S, TAU_DEACT_S, 0.3)
