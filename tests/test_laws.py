"""The laws of `hillmt_mj/physics/muscle.py` against the paper's equations, written again here.

Every expected value is computed in this file from Richards & Sawicki (2012),
section 2.1, never from `hillmt_mj`: Eq. 2 (drag), Eq. 6 (CE force), Eq. 7
(activation), Eq. 8a/8b (force-velocity) and Eq. 10 (SEE). The parameters are
deliberately not the paper's defaults (F_max = 7 N, V_max = 0.3 m/s, ...), so a
swapped argument or a hard-wired constant shows.
"""

import math

import numpy as np
import pytest

from hillmt_mj.physics import muscle
from tests.paper_oracle import fv as paper_fv
from tests.paper_oracle import inverse_fv as _paper_inverse

# Tabulated points: speed ratio -> f by hand (Eq. 8a: (1 - x) / (1 + 4x);
# Eq. 8b: 1.8 - 0.8 (1 + x) / (1 - 30.24 x)).
HAND_FV = [
    (0.0, 1.0),
    (0.1, 0.9 / 1.4),
    (0.25, 0.75 / 2.0),
    (0.5, 0.5 / 3.0),
    (1.0, 0.0),
    (-0.1, 1.8 - 0.8 * 0.9 / 4.024),
    (-0.5, 1.8 - 0.8 * 0.5 / 16.12),
    (-1.0, 1.8),
    (-3.0, 1.8 + 1.6 / 91.72),
]


@pytest.mark.parametrize(("x", "f"), HAND_FV)
def test_force_velocity_hand_values(x, f):
    assert paper_fv(x) == pytest.approx(f, rel=1e-14)
    assert float(muscle.force_velocity(x)) == pytest.approx(f, rel=1e-12, abs=1e-15)


def test_force_velocity_on_a_dense_grid_both_branches():
    x = np.linspace(-12.0, 1.0, 2601)
    expected = np.array([paper_fv(v) for v in x])
    np.testing.assert_allclose(muscle.force_velocity(x), expected, rtol=1e-12, atol=1e-15)
    # Just either side of zero: the branch is chosen by the sign of x.
    for x0 in (1e-6, -1e-6):
        assert float(muscle.force_velocity(x0)) == pytest.approx(paper_fv(x0), rel=1e-12)


def test_lengthening_asymptote_is_the_limit_of_eq_8b():
    # x -> -inf in Eq. 8b: 1.8 - 0.8 (1 + x) / (1 - 30.24 x) -> 1.8 + 0.8 / 30.24.
    assert muscle.LENGTHENING_FORCE_ASYMPTOTE == pytest.approx(1.8 + 0.8 / 30.24, rel=1e-15)
    assert paper_fv(-1e12) == pytest.approx(muscle.LENGTHENING_FORCE_ASYMPTOTE, rel=1e-9)


@pytest.mark.parametrize("f", [0.0, 0.05, 0.3, 0.64, 0.999, 1.0, 1.001, 1.2, 1.6, 1.8, 1.82, 1.8236])
def test_inverse_force_velocity_is_the_root_of_eq_8(f):
    assert float(muscle.inverse_force_velocity(f)) == pytest.approx(_paper_inverse(f), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("f", [1.8238, muscle.LENGTHENING_FORCE_ASYMPTOTE, 1.9, 2.0, 50.0])
def test_inverse_is_capped_at_ten_vmax_lengthening(f):
    # docs/model.md: the cap is 10 V_max, reached by Eq. 8b at f = 1.8237.
    assert paper_fv(-10.0) == pytest.approx(1.8237, abs=5e-5)
    assert float(muscle.inverse_force_velocity(f)) == -10.0
    assert muscle.MAX_LENGTHENING_SPEED == 10.0


def test_inverse_on_arrays_mixes_branches():
    f = np.array([0.2, 1.5, 0.9, 1.7, 3.0])
    expected = [_paper_inverse(v) for v in f]
    np.testing.assert_allclose(muscle.inverse_force_velocity(f), expected, rtol=1e-9)


F_MAX_N = 7.0
V_MAX_M_PER_S = 0.3


@pytest.mark.parametrize(
    ("force_N", "act"),
    [(0.0, 0.4), (1.4, 0.4), (2.8, 0.5), (3.5, 0.5), (6.0, 0.5), (7.0, 1.0), (10.0, 0.8), (13.0, 0.8)],
)
def test_ce_velocity_solves_eq_6(force_N, act):
    """Eq. 6: F = F_max act f(v), so v = V_max f^-1(F / (F_max act))."""
    v = float(muscle.ce_shortening_velocity(force_N, act, f_max_N=F_MAX_N, v_max_m_per_s=V_MAX_M_PER_S))
    assert v == pytest.approx(V_MAX_M_PER_S * _paper_inverse(force_N / (F_MAX_N * act)), rel=1e-9, abs=1e-13)
    if abs(v) < 10.0 * V_MAX_M_PER_S:  # off the cap, Eq. 6 holds with the returned v
        assert F_MAX_N * act * paper_fv(v / V_MAX_M_PER_S) == pytest.approx(force_N, rel=1e-9, abs=1e-12)


def test_ce_velocity_hand_value():
    # F / (F_max act) = 2.8 / 3.5 = 0.8: v = 0.3 (1 - 0.8) / (1 + 3.2) = 0.3 * 0.2 / 4.2 m/s.
    v = muscle.ce_shortening_velocity(2.8, 0.5, f_max_N=7.0, v_max_m_per_s=0.3)
    assert float(v) == pytest.approx(0.3 * 0.2 / 4.2, rel=1e-12)


def test_ce_velocity_without_activation():
    v = muscle.ce_shortening_velocity(
        np.array([0.0, 1e-9, 2.0]), np.array([0.0, 0.0, 0.0]), f_max_N=7.0, v_max_m_per_s=0.3
    )
    # No force, no activation: rest. Any force, no activation: yields at the cap.
    np.testing.assert_array_equal(v, [0.0, -3.0, -3.0])


@pytest.mark.parametrize(
    ("u", "act", "a", "b"), [(1.0, 0.0, 0.05, 0.5), (1.0, 0.7, 0.08, 0.4), (0.0, 0.9, 0.1, 2.0)]
)
def test_activation_rate_is_eq_7(u, act, a, b):
    # Eq. 7: a act' + b act = u.
    rate = float(muscle.activation_rate(u, act, a=a, b=b))
    assert a * rate + b * act == pytest.approx(u, abs=1e-14)
    assert rate == pytest.approx((u - b * act) / a, rel=1e-14)


def test_activation_follows_the_closed_form():
    """Eq. 7 under a step: act(t) = (u/b)(1 - e^(-b t/a)); after it: act decays as e^(-b t/a).

    Integrated here with RK4 on `activation_rate` and compared with the closed form.
    """
    a, b, dt = 0.0625, 0.625, 1e-4
    act, t = 0.0, 0.0
    on = []
    for _ in range(1000):  # 0.1 s of u = 1
        k1 = muscle.activation_rate(1.0, act, a=a, b=b)
        k2 = muscle.activation_rate(1.0, act + 0.5 * dt * k1, a=a, b=b)
        k3 = muscle.activation_rate(1.0, act + 0.5 * dt * k2, a=a, b=b)
        k4 = muscle.activation_rate(1.0, act + dt * k3, a=a, b=b)
        act += dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        t += dt
        on.append((t, act))
    for t_i, act_i in on[::100]:
        assert act_i == pytest.approx((1.0 / b) * (1.0 - math.exp(-b * t_i / a)), rel=1e-9)
    # The paper's point: full activation (1.6 (1 - 1/e) = 1.011) after 100 ms.
    assert act == pytest.approx(1.6 * (1.0 - math.exp(-1.0)), rel=1e-9)
    act0 = act
    for _ in range(500):
        k1 = muscle.activation_rate(0.0, act, a=a, b=b)
        k2 = muscle.activation_rate(0.0, act + 0.5 * dt * k1, a=a, b=b)
        k3 = muscle.activation_rate(0.0, act + 0.5 * dt * k2, a=a, b=b)
        k4 = muscle.activation_rate(0.0, act + dt * k3, a=a, b=b)
        act += dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    assert act == pytest.approx(act0 * math.exp(-b * 0.05 / a), rel=1e-9)


def test_see_force_is_eq_10_tension_only():
    stretch = np.array([-0.01, -1e-12, 0.0, 1e-6, 0.004, 0.02])
    expected = [0.0, 0.0, 0.0, 2e-3, 8.0, 40.0]  # k = 2000 N/m, F = k * stretch when taut
    np.testing.assert_allclose(muscle.see_force(stretch, stiffness_N_per_m=2000.0), expected, rtol=1e-14)
    assert float(muscle.see_force(0.003, stiffness_N_per_m=1250.0)) == pytest.approx(3.75, rel=1e-14)


def test_drag_is_eq_2_and_opposes_motion():
    v = np.array([-2.0, -0.5, 0.0, 0.3, 3.0])
    # Eq. 2: |F| = beta v^2; the force on the plate points against v.
    expected = np.array([0.4 * 4.0, 0.4 * 0.25, 0.0, -0.4 * 0.09, -0.4 * 9.0])
    np.testing.assert_allclose(muscle.drag_force(v, beta_kg_per_m=0.4), expected, rtol=1e-14)
    assert float(muscle.drag_force(2.0, beta_kg_per_m=0.25)) == pytest.approx(-1.0, rel=1e-14)


@pytest.mark.parametrize(("f_max_N", "v_max_m_per_s"), [(10.0, 0.18), (7.0, 0.3), (25.0, 0.05)])
def test_power_limit_closed_form(f_max_N, v_max_m_per_s):
    """max_x F_max V_max x (1 - x)/(1 + 4x): 4x^2 + 2x - 1 = 0, x = (sqrt 5 - 1)/4 = 0.309."""
    x = (math.sqrt(5.0) - 1.0) / 4.0
    assert 4 * x * x + 2 * x - 1 == pytest.approx(0.0, abs=1e-15)
    limit = f_max_N * v_max_m_per_s * x * (1.0 - x) / (1.0 + 4.0 * x)
    power, speed = muscle.ce_power_limit(f_max_N=f_max_N, v_max_m_per_s=v_max_m_per_s)
    assert speed == pytest.approx(x, rel=1e-14)
    assert speed == pytest.approx(0.309, abs=2e-4)
    assert power == pytest.approx(limit, rel=1e-13)
    # It is the maximum of the power-velocity curve, found here by brute force.
    grid = np.linspace(0.0, 1.0, 200_001)
    brute = np.max(f_max_N * v_max_m_per_s * grid * (1.0 - grid) / (1.0 + 4.0 * grid))
    assert power == pytest.approx(brute, rel=1e-9)


def test_power_limit_is_the_papers_171_9_mW():
    power, _ = muscle.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)
    assert power * 1e3 == pytest.approx(171.9, abs=0.05)
