"""The constitutive laws: force-velocity, its inverse, activation, power limit."""

import numpy as np
import pytest

from hillmt_mj.params import Params
from hillmt_mj.physics import muscle
from hillmt_mj.sim.runs import run


def test_force_velocity_is_one_at_rest_and_continuous():
    assert muscle.force_velocity(0.0) == 1.0
    eps = 1e-9
    assert muscle.force_velocity(eps) == pytest.approx(1.0, abs=1e-7)
    assert muscle.force_velocity(-eps) == pytest.approx(1.0, abs=1e-7)
    assert muscle.force_velocity(1.0) == pytest.approx(0.0, abs=1e-15)


def test_force_velocity_tends_to_lengthening_asymptote():
    f = muscle.force_velocity(-1e9)
    assert f == pytest.approx(muscle.LENGTHENING_FORCE_ASYMPTOTE, rel=1e-8)
    assert muscle.LENGTHENING_FORCE_ASYMPTOTE == pytest.approx(1.826, abs=5e-4)


def test_force_velocity_is_monotone_decreasing():
    x = np.linspace(-muscle.MAX_LENGTHENING_SPEED, 1.0, 20001)
    assert np.all(np.diff(muscle.force_velocity(x)) < 0.0)


def test_inverse_inverts_within_the_cap():
    x = np.concatenate([np.linspace(-muscle.MAX_LENGTHENING_SPEED, 0.0, 5001), np.linspace(0.0, 1.0, 5001)])
    back = muscle.inverse_force_velocity(muscle.force_velocity(x))
    np.testing.assert_allclose(back, x, rtol=0, atol=1e-9)


def test_inverse_caps_lengthening_at_and_past_the_asymptote():
    f = np.array([muscle.LENGTHENING_FORCE_ASYMPTOTE, 2.0, 100.0])
    np.testing.assert_array_equal(muscle.inverse_force_velocity(f), -muscle.MAX_LENGTHENING_SPEED)


def test_ce_velocity_singular_points():
    v = muscle.ce_shortening_velocity([0.0, 1.0, 0.0], [0.0, 0.0, 0.5], f_max_N=10.0, v_max_m_per_s=0.18)
    # At rest (0/0): no motion. Force without activation: yields. No force: V_max.
    np.testing.assert_allclose(v, [0.0, -0.18 * muscle.MAX_LENGTHENING_SPEED, 0.18])
    assert np.all(np.isfinite(v))


def test_power_limit_is_171_9_mW_at_0_309_vmax():
    power, x = muscle.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)
    grid = np.linspace(0.0, 1.0, 1_000_001)
    brute = np.max(10.0 * 0.18 * grid * muscle.force_velocity(grid))
    assert power == pytest.approx(brute, rel=1e-9)
    assert power * 1e3 == pytest.approx(171.9, abs=0.05)
    assert x == pytest.approx(0.309, abs=5e-4)


def test_activation_rate_settles_at_u_over_b():
    assert muscle.activation_rate(1.0, 1.6, a=0.0625, b=0.625) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("engine_name", ["mujoco", "reference"])
def test_activation_reaches_one_at_100_ms(engine_name):
    params = Params(mass_kg=3e-3, beta_kg_per_m=0.25, ema=0.1, t_end_s=0.3)
    trace = run(params, engine_name=engine_name).trace
    i = int(np.argmin(np.abs(trace.time_s - (params.onset_s + 0.1))))
    assert trace.activation[i] == pytest.approx(1.0, rel=0.02)
    # The paper's Eq. 7 without rescaling: 1.6 (1 - e^-1) = 1.0114.
    assert trace.activation[i] == pytest.approx(1.6 * (1.0 - np.exp(-1.0)), rel=1e-6)


def test_laws_take_any_array_like_and_give_numpy_scalars_for_scalars():
    # A list is array-like, as numpy takes it: drag -beta |v| v elementwise (N).
    np.testing.assert_array_equal(muscle.drag_force([1.0, -2.0], beta_kg_per_m=0.5), [-0.5, 2.0])
    # 0-d input gives a numpy float64, as numpy's own ufuncs do, not a 0-d array.
    out = muscle.force_velocity(np.asarray(0.5))
    assert type(out) is np.float64 and out == (1.0 - 0.5) / (1.0 + 4.0 * 0.5)


def test_vector_drag_is_minus_beta_speed_times_velocity():
    # |(3, 4, 0)| = 5 m/s; beta 2 kg/m: F = -2 * 5 * (3, 4, 0) = (-30, -40, 0) N.
    v = np.array([[3.0, 4.0, 0.0], [0.0, 0.0, -1.0]])
    f = muscle.drag_force(v, beta_kg_per_m=np.array([2.0, 0.5]), axis=-1)
    np.testing.assert_array_equal(f, [[-30.0, -40.0, 0.0], [0.0, 0.0, 0.5]])


def test_inverse_force_velocity_slope_on_hand_values_and_the_laws_own_difference():
    # Shortening: -(1 + 4) / (1 + 4 f)^2; lengthening (Eq. 8b): -0.8 (1 + c) / (0.8 + c (1.8 - f))^2.
    c = 7.56 / 0.25
    # At the isometric kink, f = 1, the steeper shortening side (-0.2, not -0.04): a monitor errs stiff.
    f = np.array([0.0, 0.5, 1.0, 1.2, 1.8])
    hand = [-5.0, -5.0 / 9.0, -0.2, -0.8 * (1 + c) / (0.8 + c * 0.6) ** 2, -0.8 * (1 + c) / 0.64]
    np.testing.assert_allclose(muscle.inverse_force_velocity_slope(f), hand, rtol=1e-12)
    assert muscle.inverse_force_velocity_slope(1.8) == pytest.approx(-39.05, rel=1e-12)
    assert muscle.INVERSE_SLOPE_AT_ZERO_FORCE == -5.0 == muscle.inverse_force_velocity_slope(0.0)
    # Past the cap the speed is held: no slope.
    assert muscle.inverse_force_velocity_slope(muscle.LENGTHENING_FORCE_ASYMPTOTE) == 0.0
    h = 1e-7
    inside = np.array([0.2, 0.9, 1.1, 1.5, 1.8, 1.82])
    difference = (muscle.inverse_force_velocity(inside + h) - muscle.inverse_force_velocity(inside - h)) / (
        2 * h
    )
    np.testing.assert_allclose(muscle.inverse_force_velocity_slope(inside), difference, rtol=1e-5)


def test_ce_relaxation_rate_is_k_vmax_slope_over_capacity():
    # The paper's unit (k 1250 N/m, V_max 0.18 m/s, F_max 10 N) at 1% activation, lengthening at V_max
    # (f = 1.8: 0.18 N): 1250 x 0.18 x 39.05 / 0.1 N = 87862.5 1/s.
    rate = muscle.ce_relaxation_rate_per_s(
        0.18, 0.01, f_max_N=10.0, v_max_m_per_s=0.18, stiffness_N_per_m=1250.0
    )
    assert rate == pytest.approx(1250.0 * 0.18 * 39.05 / 0.1, rel=1e-9)
    # Half the capacity (f_L = 0.5 at twice the force ratio's force) ...
    halved = muscle.ce_relaxation_rate_per_s(
        0.09, 0.01, f_max_N=10.0, v_max_m_per_s=0.18, stiffness_N_per_m=1250.0, capacity_scale=0.5
    )
    assert halved == pytest.approx(2.0 * rate, rel=1e-9)
    # No capacity: the speed does not follow the force (at rest or at the cap).
    assert (
        muscle.ce_relaxation_rate_per_s(0.5, 0.0, f_max_N=10.0, v_max_m_per_s=0.18, stiffness_N_per_m=1250.0)
        == 0.0
    )
