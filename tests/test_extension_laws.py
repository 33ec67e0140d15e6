"""The muscle extensions' laws, pinned by hand: Thelen's force-length law and shortening deactivation.

Hand values of the laws, and the quasi-static (held-plate) force each law
implies in closed form, solved by the scipy reference. The integrators, the
numerics and the console script: tests/test_muscle_extensions.py.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from hillmt_mj.params import Muscle, Params
from hillmt_mj.physics import muscle
from hillmt_mj.sim import reference
from hillmt_mj.sim.traces import derive
from tests.helpers import BOTH

# --- the laws by hand -------------------------------------------------------


def test_force_length_hand_values():
    gamma = 0.45
    assert muscle.force_length(1.0, shape=gamma) == 1.0
    for side in (-1.0, 1.0):
        assert muscle.force_length(1.0 + side * math.sqrt(gamma), shape=gamma) == pytest.approx(
            math.exp(-1.0)
        )
        assert muscle.force_length(1.0 + side * 2 * math.sqrt(gamma), shape=gamma) == pytest.approx(
            math.exp(-4)
        )
    ratios = np.linspace(0.3, 1.7, 29)
    np.testing.assert_allclose(
        muscle.force_length(ratios, shape=0.3), muscle.force_length(2.0 - ratios, shape=0.3)
    )
    assert np.all(np.diff(muscle.force_length(ratios[ratios <= 1.0], shape=0.3)) > 0.0)


def test_deactivation_hand_values():
    f_max, l_opt = 10.0, 0.02  # F_max L_opt = 0.2 J
    assert muscle.deactivation_factor(0.0, coefficient=1.0, f_max_N=f_max, optimal_length_m=l_opt) == 1.0
    # D = c W / (F_max L_opt) = 0.5 * 0.04 / 0.2 = 0.1
    got = muscle.deactivation_factor(0.04, coefficient=0.5, f_max_N=f_max, optimal_length_m=l_opt)
    assert got == pytest.approx(0.9, rel=1e-15)
    # Floored at zero: no push however much work.
    assert muscle.deactivation_factor(1.0, coefficient=1.0, f_max_N=f_max, optimal_length_m=l_opt) == 0.0
    assert muscle.deactivation_factor(5.0, coefficient=0.0, f_max_N=f_max, optimal_length_m=l_opt) == 1.0


def test_shortening_work_rate_counts_shortening_only():
    np.testing.assert_array_equal(
        muscle.shortening_work_rate([2.0, 2.0, 3.0], [0.5, -0.5, 0.0]), [1.0, 0.0, 0.0]
    )


def test_capacity_scale_is_exactly_one_off_and_the_product_on():
    rng = np.random.default_rng(1)
    dl, w = rng.uniform(-0.01, 0.01, 50), rng.uniform(0.0, 0.05, 50)
    off = Muscle(optimal_length_m=0.05, fl_shape=0.2, start_length_ratio=1.3, deactivation_coefficient=3.0)
    np.testing.assert_array_equal(muscle.capacity_scale(dl, w, **muscle.extension_arguments(off)), 1.0)
    on = Muscle(**BOTH)
    want = muscle.force_length((1.1 * 0.02 + dl) / 0.02, shape=0.45) * muscle.deactivation_factor(
        w, coefficient=2.0, f_max_N=10.0, optimal_length_m=0.02
    )
    np.testing.assert_array_equal(muscle.capacity_scale(dl, w, **muscle.extension_arguments(on)), want)


def test_the_inverse_law_runs_on_the_scaled_capacity():
    # The CE gives F_max act s f(v): at force F_max act s f(v) the speed is v.
    for x in (0.0, 0.2, 0.7, -0.5):
        force = 10.0 * 0.8 * 0.6 * float(muscle.force_velocity(x))
        v = muscle.ce_shortening_velocity(force, 0.8, f_max_N=10.0, v_max_m_per_s=0.18, capacity_scale=0.6)
        assert v == pytest.approx(0.18 * x, abs=1e-15)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("force_length", 1, "force_length must be true or false"),
        ("shortening_deactivation", "yes", "shortening_deactivation must be true or false"),
        ("optimal_length_m", 0.0, "optimal_length_m must be a finite number > 0"),
        ("fl_shape", -1.0, "fl_shape must be a finite number > 0"),
        ("start_length_ratio", math.nan, "start_length_ratio must be a finite number > 0"),
        ("deactivation_coefficient", -0.1, "deactivation_coefficient must be a finite number >= 0"),
        ("f_max_N", True, "f_max_N must be a finite number > 0"),
    ],
)
def test_bad_extension_parameters_are_one_line_errors(field, value, message):
    for cls in (Muscle, Params):
        with pytest.raises(ValueError, match=message) as err:
            cls(**{field: value})
        assert "\n" not in str(err.value)


# --- closed forms: the plate held ----------------------------------------------

#: The plate held (a 10^6 t load: it moves ~1e-9 m) and the excitation on for 5 s. The CE
#: settles on a time scale C / (k V_max / 5) (0.36 s for the paper unit, less
#: with either extension), and activation reaches u / b (1 - e^-50).
HELD = Params(mass_kg=1e9, beta_kg_per_m=2.5e-4, ema=0.1, onset_s=0.1, duration_s=5.0, t_end_s=5.1)
HELD_ACT = (1.0 / 0.625) * -math.expm1(-50.0)


def _end_force(params):
    states = reference.simulate(params, sample_dt_s=1e-3)
    return derive(states), states


def test_held_force_with_force_length_solves_the_quasi_static_balance():
    # With the CE at rest, F = F_max act f_L(lambda0 - F / (k L_opt)): the SEE
    # stretch F / k is CE shortening.
    p = HELD.replace(force_length=True, start_length_ratio=1.2)
    trace, _ = _end_force(p)

    def balance(force):
        return force - 10.0 * HELD_ACT * float(muscle.force_length(1.2 - force / (1250.0 * 0.02), shape=0.45))

    expected = brentq(balance, 0.0, 20.0, xtol=1e-14)
    assert trace.mt_force_N[-1] == pytest.approx(expected, rel=1e-5)


def test_start_length_lowers_the_stiff_isometric_force_by_exactly_f_L():
    # A near-rigid SEE keeps the CE at lambda0: the force ratio is f_L(lambda0).
    stiff = HELD.replace(stiffness_N_per_m=1e6, force_length=True)
    at_optimum, _ = _end_force(stiff)
    longer, _ = _end_force(stiff.replace(start_length_ratio=1.3))
    f_opt, f_long = at_optimum.mt_force_N[-1], longer.mt_force_N[-1]
    # Exactly f_L at the lengths the CE holds (shortened by F / k from lambda0) ...
    held = muscle.force_length(np.array([1.3 - f_long / 2e4, 1.0 - f_opt / 2e4]), shape=0.45)
    assert f_long / f_opt == pytest.approx(held[0] / held[1], rel=1e-6)
    # ... which tends to f_L(lambda0) as k grows: F / (k L_opt) = 6.5e-4 here.
    assert f_long / f_opt == pytest.approx(float(muscle.force_length(1.3, shape=0.45)), rel=1.5e-3)
    assert f_opt == pytest.approx(10.0 * HELD_ACT * held[1], rel=1e-6)


def test_held_force_with_deactivation_solves_its_quadratic():
    # Quasi-static loading: the CE shortens by dF / k, so W = F^2 / 2k, and
    # F = A (1 - c F^2 / (2 k F_max L_opt)) with A = F_max act: a quadratic.
    c, k = 2.0, 1250.0
    trace, states = _end_force(HELD.replace(shortening_deactivation=True, deactivation_coefficient=c))
    a = 10.0 * HELD_ACT
    beta = c / (2.0 * k * 10.0 * 0.02)
    expected = (-1.0 + math.sqrt(1.0 + 4.0 * a * a * beta)) / (2.0 * a * beta)
    assert trace.mt_force_N[-1] == pytest.approx(expected, rel=1e-5)
    assert states.ce_work_J[-1] == pytest.approx(expected**2 / (2.0 * k), rel=1e-5)
    assert expected < 0.8 * a  # a real depression, not round-off
