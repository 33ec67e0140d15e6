"""The De Groote (2016) law of `hillmt_mj/physics/degroote.py`, by hand and against OpenSim 4.6 itself.

The hand values are the published formulas (De Groote et al. 2016's supplement,
with the constants OpenSim's DeGrooteFregly2016Muscle.h uses) written again
here, never from `hillmt_mj`. The OpenSim values come from the installed
`opensim` 4.6 (the `test` extra): its muscle's own curve methods, and a model's
reported fibre length, pennation, fibre force and activation derivative.
"""

import importlib
import math

import numpy as np
import pytest

from hillmt_mj.physics import degroote

# The header's constants, typed again (DeGrooteFregly2016Muscle.h, tag 4.6).
B = [
    (0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
    (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
    (0.1, 1.0, 0.5 * math.sqrt(0.5), 0.0),
]
D1, D2, D3, D4 = -0.3211346127989808, -8.149, -0.374, 0.8825327733249912


def hand_fl(x):
    return sum(b1 * math.exp(-0.5 * (x - b2) ** 2 / (b3 + b4 * x) ** 2) for b1, b2, b3, b4 in B)


def hand_fpe(x, e0):
    offset = math.exp(4.0 * (0.2 - 1.0) / e0)
    return (math.exp(4.0 * (x - 1.0) / e0) - offset) / (math.exp(4.0) - offset)


def hand_fv(v):
    return D1 * math.asinh(D2 * v + D3) + D4  # log(t + sqrt(t^2 + 1)) is asinh(t)


def hand_kt(strain):
    return math.log(1.2 / 0.2) / strain


def hand_ft(x, kt):
    return max(0.2 * math.exp(kt * (x - 1.0)) - 0.2, 0.0)


def hand_activation_rate(e, a, tau_a, tau_d, b):
    f = 0.5 * math.tanh(b * (e - a))
    z = 0.5 + 1.5 * a
    return ((f + 0.5) / (tau_a * z) + (0.5 - f) * z / tau_d) * (e - a)


FIBER_LENGTHS = np.linspace(0.25, 1.8, 63)
VELOCITIES = np.linspace(-1.0, 1.0, 41)
TENDON_LENGTHS = np.linspace(1.0, 1.07, 36)


def test_constants_are_opensims_defaults():
    assert degroote.DEFAULT_TENDON_STRAIN_AT_F_MAX == 0.049
    assert degroote.DEFAULT_PASSIVE_STRAIN_AT_F_MAX == 0.6
    assert (degroote.MIN_FIBER_LENGTH_NORM, degroote.MAX_FIBER_LENGTH_NORM) == (0.2, 1.8)
    assert degroote.DEFAULT_ACTIVATION_TIME_CONSTANT_S == 0.015
    assert degroote.DEFAULT_DEACTIVATION_TIME_CONSTANT_S == 0.060
    assert degroote.DEFAULT_ACTIVATION_SMOOTHING == 0.1


@pytest.mark.parametrize("x", [0.3, 0.5, 0.8, 1.0, 1.2, 1.5, 1.8])
def test_active_force_length_by_hand(x):
    assert degroote.active_force_length_kernel(x) == pytest.approx(hand_fl(x), rel=1e-14)


def test_active_force_length_peaks_at_one_at_optimal_length():
    assert degroote.active_force_length_kernel(1.0) == pytest.approx(1.0, abs=1e-4)
    x = np.linspace(0.9, 1.1, 2001)
    assert abs(x[np.argmax(degroote.active_force_length(x, optimal_fiber_length_m=1.0))] - 1.0) < 0.03


@pytest.mark.parametrize("e0", [0.6, 0.45, 0.8])
@pytest.mark.parametrize("x", [0.2, 0.6, 1.0, 1.3, 1.45, 1.6, 1.8])
def test_passive_force_length_by_hand(x, e0):
    assert degroote.passive_force_length_kernel(x, e0) == pytest.approx(hand_fpe(x, e0), rel=1e-13, abs=1e-16)


def test_passive_force_is_zero_at_the_shortest_fibre_and_one_at_the_given_strain():
    for e0 in (0.45, 0.6, 0.8):
        assert degroote.passive_force_length_kernel(0.2, e0) == 0.0
        assert degroote.passive_force_length_kernel(1.0 + e0, e0) == pytest.approx(1.0, rel=1e-14)
    # At optimal length it is small and positive (OpenSim's offset), not the supplement's 0.
    assert 0.0 < degroote.passive_force_length_kernel(1.0, 0.6) < 0.02


@pytest.mark.parametrize("v", [-1.0, -0.5, -0.1, 0.0, 0.1, 0.5, 1.0])
def test_force_velocity_by_hand(v):
    assert degroote.force_velocity_kernel(v) == pytest.approx(hand_fv(v), rel=1e-13, abs=1e-14)


def test_force_velocity_key_points_and_sign():
    assert degroote.force_velocity_kernel(0.0) == pytest.approx(1.0, abs=1e-14)
    assert degroote.force_velocity_kernel(-1.0) == pytest.approx(0.0, abs=1e-14)
    assert degroote.force_velocity_kernel(1.0) == pytest.approx(1.794, abs=1e-3)
    # Lengthening (v > 0) gives more force than isometric: OpenSim's sign.
    assert degroote.force_velocity_kernel(0.2) > 1.0 > degroote.force_velocity_kernel(-0.2)


def test_inverse_force_velocity_round_trips():
    v = np.linspace(-1.2, 1.2, 241)
    back = np.array([degroote.inverse_force_velocity_kernel(degroote.force_velocity_kernel(x)) for x in v])
    np.testing.assert_allclose(back, v, rtol=0, atol=1e-12)


def test_tendon_stiffness_by_hand():
    assert degroote.tendon_stiffness_kernel(0.049) == pytest.approx(math.log(6.0) / 0.049, rel=1e-15)
    assert degroote.tendon_stiffness_kernel(0.049) == pytest.approx(36.566, abs=1e-3)
    assert degroote.tendon_stiffness_kernel(0.1) == pytest.approx(hand_kt(0.1), rel=1e-15)


@pytest.mark.parametrize("strain", [0.02, 0.049, 0.1])
def test_tendon_force_by_hand_and_limits(strain):
    kt = degroote.tendon_stiffness_kernel(strain)
    for x in (1.0, 1.0 + strain / 3, 1.0 + strain, 1.0 + 1.5 * strain):
        assert degroote.tendon_force_length_kernel(x, kt) == pytest.approx(
            hand_ft(x, kt), rel=1e-13, abs=1e-16
        )
    assert degroote.tendon_force_length_kernel(1.0, kt) == 0.0
    assert degroote.tendon_force_length_kernel(1.0 + strain, kt) == pytest.approx(1.0, rel=1e-13)
    # Slack: exactly 0, where OpenSim's curve would go negative.
    assert degroote.tendon_force_length_kernel(0.97, kt) == 0.0
    assert degroote.tendon_force_length_slope_kernel(0.97, kt) == 0.0


def test_inverse_tendon_force_round_trips():
    kt = degroote.tendon_stiffness_kernel(0.049)
    for f in np.linspace(0.0, 3.0, 61):
        x = degroote.inverse_tendon_force_length_kernel(f, kt)
        assert degroote.tendon_force_length_kernel(x, kt) == pytest.approx(f, rel=1e-12, abs=1e-14)
    assert degroote.inverse_tendon_force_length_kernel(0.0, kt) == 1.0


def test_tendon_slope_is_the_derivative():
    kt = degroote.tendon_stiffness_kernel(0.049)
    for x in (1.001, 1.02, 1.05):
        h = 1e-7
        numeric = (
            degroote.tendon_force_length_kernel(x + h, kt) - degroote.tendon_force_length_kernel(x - h, kt)
        ) / (2 * h)
        assert degroote.tendon_force_length_slope_kernel(x, kt) == pytest.approx(numeric, rel=1e-6)


def test_cos_pennation_at_constant_thickness():
    assert degroote.cos_pennation_kernel(0.07, 0.1, 0.0) == 1.0
    alpha = math.radians(20.0)
    assert degroote.cos_pennation_kernel(0.1, 0.1, alpha) == pytest.approx(math.cos(alpha), rel=1e-15)
    h = 0.1 * math.sin(alpha)
    for length in (0.05, 0.08, 0.13):
        assert degroote.cos_pennation_kernel(length, 0.1, alpha) == pytest.approx(
            math.sqrt(1 - (h / length) ** 2), rel=1e-14
        )
        along = length * degroote.cos_pennation_kernel(length, 0.1, alpha)
        assert degroote.fiber_length_from_along_tendon_kernel(along, 0.1, alpha) == pytest.approx(
            length, rel=1e-14
        )
    assert degroote.cos_pennation_kernel(0.5 * h, 0.1, alpha) == 0.0


@pytest.mark.parametrize(
    ("e", "a"), [(1.0, 0.01), (1.0, 0.5), (0.0, 0.9), (0.0, 0.05), (0.3, 0.3), (0.7, 0.2)]
)
def test_activation_rate_by_hand(e, a):
    for tau_a, tau_d, b in ((0.015, 0.060, 0.1), (0.01, 0.04, 10.0)):
        assert degroote.activation_rate_kernel(e, a, tau_a, tau_d, b) == pytest.approx(
            hand_activation_rate(e, a, tau_a, tau_d, b), rel=1e-14, abs=1e-14
        )
    assert degroote.activation_rate_kernel(0.4, 0.4, 0.015, 0.06, 0.1) == 0.0


def test_fiber_force_by_hand_and_its_public_form():
    a, x, v, e0, damping = 0.7, 1.1, -0.3, 0.6, 0.05
    expected = 250.0 * (a * hand_fl(x) * hand_fv(v) + hand_fpe(x, e0) + damping * v)
    assert degroote.fiber_force_kernel(a, x, v, 250.0, e0, damping) == pytest.approx(expected, rel=1e-13)
    # SI: L_opt = 0.05 m, v_max = 8 L_opt/s, so v = -0.3 is -0.12 m/s.
    si = degroote.fiber_force(
        a,
        x * 0.05,
        -0.3 * 8 * 0.05,
        f_max_N=250.0,
        optimal_fiber_length_m=0.05,
        max_contraction_velocity_L_opt_per_s=8.0,
        passive_strain_at_f_max=e0,
        fiber_damping=damping,
    )
    assert float(si) == pytest.approx(expected, rel=1e-13)


def test_explicit_velocity_inverts_the_undamped_fiber_force():
    for a, x, v in ((0.8, 1.0, -0.4), (0.3, 0.8, 0.2), (1.0, 1.3, -0.05)):
        force = degroote.fiber_force_kernel(a, x, v, 1.0, 0.6, 0.0)
        assert degroote.explicit_velocity_norm_kernel(force, a, x, 0.6) == pytest.approx(v, abs=1e-12)


def test_public_functions_broadcast_in_si():
    lengths = np.array([[0.04], [0.05], [0.06]])
    fl = degroote.active_force_length(lengths, optimal_fiber_length_m=0.05)
    assert fl.shape == (3, 1)
    np.testing.assert_allclose(fl[:, 0], [hand_fl(0.8), hand_fl(1.0), hand_fl(1.2)], rtol=1e-14)
    force = degroote.tendon_force(np.array([0.2, 0.2098]), tendon_slack_length_m=0.2, f_max_N=100.0)
    np.testing.assert_allclose(force, [0.0, 100.0], rtol=1e-12, atol=1e-12)
    back = degroote.tendon_length(force, tendon_slack_length_m=0.2, f_max_N=100.0)
    np.testing.assert_allclose(back, [0.2, 0.2098], rtol=1e-13)
    v = degroote.inverse_force_velocity(0.5, optimal_fiber_length_m=0.05)
    assert float(degroote.force_velocity(v, optimal_fiber_length_m=0.05)) == pytest.approx(0.5, rel=1e-13)
    rate = degroote.activation_rate(np.array([1.0, 0.0]), 0.5)
    np.testing.assert_allclose(
        rate,
        [hand_activation_rate(1.0, 0.5, 0.015, 0.06, 0.1), hand_activation_rate(0.0, 0.5, 0.015, 0.06, 0.1)],
    )


# --- Against OpenSim 4.6 itself ---------------------------------------------------------------
# OpenSim 4.6 reads the activation time constants and smoothing into function-local statics on
# the first evaluation of any DeGrooteFregly2016Muscle's derivatives in the process
# (DeGrooteFregly2016Muscle.cpp, computeStateVariableDerivatives): only its defaults are used here.


@pytest.fixture(scope="module")
def osim():
    module = importlib.import_module("opensim")  # the test extra's opensim==4.6
    assert module.__version__ == "4.6"
    module.Logger.setLevelString("Warn")  # its per-sample "exceeding maximum contraction velocity" lines
    return module


def _osim_muscle(osim, *, passive_strain=0.6, tendon_strain=0.049):
    muscle = osim.DeGrooteFregly2016Muscle()
    muscle.set_passive_fiber_strain_at_one_norm_force(passive_strain)
    muscle.set_tendon_strain_at_one_norm_force(tendon_strain)
    return muscle


@pytest.mark.parametrize("passive_strain", [0.6, 0.45])
def test_fibre_curves_match_opensims(osim, passive_strain):
    muscle = _osim_muscle(osim, passive_strain=passive_strain)
    for x in FIBER_LENGTHS:
        assert degroote.active_force_length_kernel(x) == pytest.approx(
            muscle.calcActiveForceLengthMultiplier(x), rel=1e-14, abs=1e-300
        )
        assert degroote.passive_force_length_kernel(x, passive_strain) == pytest.approx(
            muscle.calcPassiveForceMultiplier(x), rel=1e-13, abs=1e-16
        )


def test_force_velocity_and_its_inverse_match_opensims(osim):
    curve = osim.DeGrooteFregly2016Muscle
    for v in np.linspace(-1.1, 1.1, 89):
        assert degroote.force_velocity_kernel(v) == pytest.approx(
            curve.calcForceVelocityMultiplier(v), rel=1e-14
        )
    for f in np.linspace(0.0, 1.79, 80):
        assert degroote.inverse_force_velocity_kernel(f) == pytest.approx(
            curve.calcForceVelocityInverseCurve(f), rel=1e-13, abs=1e-15
        )


@pytest.mark.parametrize("tendon_strain", [0.049, 0.033, 0.1])
def test_tendon_curve_matches_opensims_above_slack_and_is_zero_below(osim, tendon_strain):
    muscle = _osim_muscle(osim, tendon_strain=tendon_strain)
    kt = degroote.tendon_stiffness_kernel(tendon_strain)
    for x in np.linspace(1.0, 1.0 + 1.5 * tendon_strain, 37):
        assert degroote.tendon_force_length_kernel(x, kt) == pytest.approx(
            muscle.calcTendonForceMultiplier(x), rel=1e-13, abs=1e-15
        )
        assert degroote.tendon_force_length_slope_kernel(x, kt) == pytest.approx(
            muscle.calcTendonForceMultiplierDerivative(x), rel=1e-13
        )
    for f in np.linspace(0.0, 2.0, 41):
        assert degroote.inverse_tendon_force_length_kernel(f, kt) == pytest.approx(
            muscle.calcTendonForceLengthInverseCurve(f), rel=1e-15
        )
    # Below slack OpenSim's tendon pushes (down to -0.2 F_max); this law's is slack.
    assert muscle.calcTendonForceMultiplier(0.99) < 0.0
    assert degroote.tendon_force_length_kernel(0.99, kt) == 0.0


F_MAX_N, L_OPT_M, SLACK_M, V_MAX = 200.0, 0.05, 0.2, 8.0


def _slider_model(osim, *, pennation_rad, damping):
    """A muscle from a ground point to a body on a slider: its MT length is the body's position."""
    model = osim.Model()
    model.setGravity(osim.Vec3(0))
    body = osim.Body("load", 1.0, osim.Vec3(0), osim.Inertia(1))
    model.addBody(body)
    zero = osim.Vec3(0)
    joint = osim.SliderJoint("slider", model.getGround(), zero, zero, body, zero, zero)
    model.addJoint(joint)
    muscle = osim.DeGrooteFregly2016Muscle()
    muscle.setName("unit")
    muscle.set_max_isometric_force(F_MAX_N)
    muscle.set_optimal_fiber_length(L_OPT_M)
    muscle.set_tendon_slack_length(SLACK_M)
    muscle.set_max_contraction_velocity(V_MAX)
    muscle.set_pennation_angle_at_optimal(pennation_rad)
    muscle.set_fiber_damping(damping)
    muscle.addNewPathPoint("origin", model.getGround(), osim.Vec3(0))
    muscle.addNewPathPoint("insertion", body, zero)
    model.addForce(muscle)
    state = model.initSystem()
    unit = osim.DeGrooteFregly2016Muscle.safeDownCast(model.getMuscles().get("unit"))
    return model, state, joint.getCoordinate(), unit


@pytest.mark.parametrize(("pennation_deg", "damping"), [(0.0, 0.0), (20.0, 0.0), (12.0, 0.05)])
def test_a_muscles_state_matches_opensims_evaluation(osim, pennation_deg, damping):
    """Fibre length, pennation, velocity, fibre force and both state derivatives, from OpenSim's state."""
    alpha = math.radians(pennation_deg)
    model, state, coordinate, unit = _slider_model(osim, pennation_rad=alpha, damping=damping)
    kt = degroote.tendon_stiffness_kernel(0.049)
    cases = [(0.6, 0.9, 0.4, 0.255, 0.1), (0.05, 0.0, 0.02, 0.245, -0.2), (1.0, 1.0, 1.1, 0.262, 0.0)]
    for activation, excitation, tendon_force_norm, mt_length_m, mt_speed in cases:
        coordinate.setValue(state, mt_length_m)
        coordinate.setSpeedValue(state, mt_speed)
        unit.setActivation(state, activation)
        unit.setNormalizedTendonForce(state, tendon_force_norm)
        controls = model.updControls(state)
        controls.set(0, excitation)
        model.setControls(state, controls)
        model.realizeAcceleration(state)
        assert unit.getLength(state) == pytest.approx(mt_length_m, rel=1e-15)

        tendon_length_m = SLACK_M * degroote.inverse_tendon_force_length_kernel(tendon_force_norm, kt)
        fiber_m = degroote.fiber_length_from_along_tendon_kernel(
            mt_length_m - tendon_length_m, L_OPT_M, alpha
        )
        cos_alpha = degroote.cos_pennation_kernel(fiber_m, L_OPT_M, alpha)
        velocity_norm = degroote.explicit_velocity_norm_kernel(
            tendon_force_norm / cos_alpha, activation, fiber_m / L_OPT_M, 0.6
        )
        force_N = degroote.fiber_force_kernel(
            activation, fiber_m / L_OPT_M, velocity_norm, F_MAX_N, 0.6, damping
        )
        tendon_speed = mt_speed - velocity_norm * V_MAX * L_OPT_M / cos_alpha
        tendon_rate = (
            degroote.tendon_force_length_slope_kernel(tendon_length_m / SLACK_M, kt) * tendon_speed / SLACK_M
        )
        activation_rate = degroote.activation_rate_kernel(excitation, activation, 0.015, 0.060, 0.1)

        assert unit.getTendonLength(state) == pytest.approx(tendon_length_m, rel=1e-14)
        assert unit.getFiberLength(state) == pytest.approx(fiber_m, rel=1e-13)
        assert unit.getCosPennationAngle(state) == pytest.approx(cos_alpha, rel=1e-14)
        assert unit.getNormalizedFiberVelocity(state) == pytest.approx(velocity_norm, rel=1e-12)
        assert unit.getFiberForce(state) == pytest.approx(force_N, rel=1e-12)
        assert unit.getTendonForce(state) == pytest.approx(F_MAX_N * tendon_force_norm, rel=1e-15)
        assert unit.getStateVariableDerivativeValue(state, "normalized_tendon_force") == pytest.approx(
            tendon_rate, rel=1e-11, abs=1e-12
        )
        assert unit.getStateVariableDerivativeValue(state, "activation") == pytest.approx(
            activation_rate, rel=1e-13, abs=1e-14
        )
