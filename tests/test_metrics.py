"""Every metric of `metrics.py` on hand-built traces whose answers are known.

The traces are piecewise linear on the sample grid (triangle pulses), so the
trapezoidal CE work is exact, and every peak sits on a sample. The CE power
limit is written again here: F_max V_max x (1 - x) / (1 + 4x) at
x = (sqrt 5 - 1) / 4, Eq. 8a's maximum.
"""

import dataclasses
import math

import numpy as np
import pytest

from hillmt_mj.params import Params
from hillmt_mj.sim import metrics
from hillmt_mj.sim.traces import Trace

P = Params(f_max_N=7.0, v_max_m_per_s=0.3, onset_s=0.05, duration_s=0.1, t_end_s=0.4)
X_STAR = (math.sqrt(5.0) - 1.0) / 4.0
LIMIT_W = 7.0 * 0.3 * X_STAR * (1.0 - X_STAR) / (1.0 + 4.0 * X_STAR)  # 0.2005 W

T = np.linspace(0.0, 0.4, 401)  # 1 ms samples


def triangle(peak, t_start, t_peak, t_end):
    """0 outside [t_start, t_end], linear up to `peak` at t_peak and back down."""
    return np.interp(T, [t_start, t_peak, t_end], [0.0, peak, 0.0], left=0.0, right=0.0)


def make_trace(**traces):
    """A Trace of P with every array zero except those given."""
    fields = {f.name: np.zeros_like(T) for f in dataclasses.fields(Trace)}
    fields.update(params=P, engine="test", timestep_s=1e-3, time_s=T)
    fields.update(traces)
    return Trace(**fields)


def test_power_limit_constant():
    assert LIMIT_W == pytest.approx(0.171_9 * 7.0 * 0.3 / (10.0 * 0.18), abs=5e-5)


@pytest.mark.parametrize("peak_W", [0.8 * LIMIT_W, 1.25 * LIMIT_W])
def test_peaks_work_and_amplification_of_triangle_pulses(peak_W):
    force = triangle(6.0, 0.05, 0.17, 0.35)
    ce_power = triangle(0.15, 0.06, 0.12, 0.20) - triangle(0.02, 0.22, 0.25, 0.30)
    m = metrics.summarize(
        make_trace(
            mt_power_W=triangle(peak_W, 0.08, 0.15, 0.22) - triangle(0.01, 0.3, 0.32, 0.34),
            ce_power_W=ce_power,
            see_power_W=triangle(0.07, 0.17, 0.19, 0.25) - triangle(0.03, 0.05, 0.1, 0.17),
            mt_force_N=force,
            elastic_energy_J=force**2 / (2 * 1250.0),
            inertial_force_N=triangle(0.4, 0.05, 0.1, 0.2) - triangle(0.9, 0.2, 0.25, 0.3),
            drag_force_N=triangle(0.3, 0.1, 0.2, 0.3),
        )
    )
    assert m.peak_mt_power_W == pytest.approx(peak_W, rel=1e-12)
    assert m.amplification == pytest.approx(peak_W / LIMIT_W, rel=1e-12)
    assert m.peak_ce_power_W == pytest.approx(0.15, rel=1e-12)
    assert m.min_ce_power_W == pytest.approx(-0.02, rel=1e-12)
    assert m.peak_see_power_W == pytest.approx(0.07, rel=1e-12)
    assert m.peak_force_N == pytest.approx(6.0, rel=1e-12)
    assert m.peak_elastic_energy_J == pytest.approx(36.0 / 2500.0, rel=1e-12)
    # Only the positive part of CE power counts: the first triangle, 0.15 W x 0.14 s / 2.
    assert m.ce_work_J == pytest.approx(0.5 * 0.15 * 0.14, rel=1e-12)
    assert m.recoil_onset_s == pytest.approx(0.17 - 0.05, abs=1e-12)
    assert m.inertial_drag_ratio == pytest.approx(0.9 / 0.3, rel=1e-12)
    # Negative CE power during recoil (after 0.17 s): attenuating, unless amplifying.
    assert m.classification == ("amplifying" if peak_W > LIMIT_W else "attenuating")


@pytest.mark.parametrize(
    ("ratio", "expected"), [(1.0 - 1e-9, "between"), (1.0, "between"), (1.0 + 1e-9, "amplifying")]
)
def test_amplifying_means_above_the_limit(ratio, expected):
    tr = make_trace(
        mt_power_W=triangle(ratio * LIMIT_W, 0.1, 0.15, 0.2), mt_force_N=triangle(5.0, 0.1, 0.2, 0.3)
    )
    assert metrics.summarize(tr).classification == expected


@pytest.mark.parametrize(
    ("dip_W", "t_dip_s", "expected"),
    [
        (1.01e-6, 0.25, "attenuating"),  # just past the 1 uW tolerance, after peak force
        (0.99e-6, 0.25, "between"),  # within it
        (1e-6, 0.25, "between"),  # exactly at it: absorption must exceed the tolerance
        (1e-3, 0.15, "between"),  # absorption before the peak force is not recoil
        (1e-3, 0.2, "attenuating"),  # at the peak force sample: the window starts there
        (1e-3, 0.399, "attenuating"),  # ... and runs to the end
    ],
)
def test_attenuation_needs_ce_absorption_in_the_recoil_window(dip_W, t_dip_s, expected):
    ce = triangle(0.1, 0.05, 0.1, 0.14)
    ce[int(round(t_dip_s * 1000))] = -dip_W
    tr = make_trace(
        mt_power_W=triangle(0.5 * LIMIT_W, 0.1, 0.15, 0.2),
        ce_power_W=ce,
        mt_force_N=triangle(5.0, 0.1, 0.2, 0.3),
    )
    m = metrics.summarize(tr)
    assert m.classification == expected
    assert m.recoil_onset_s == pytest.approx(0.2 - 0.05, abs=1e-12)
    assert metrics.ATTENUATION_TOL_W == 1e-6


def test_peak_force_is_the_first_maximum_and_onset_is_relative():
    force = triangle(5.0, 0.1, 0.2, 0.3)
    force[250] = 5.0  # a later equal peak: argmax keeps the first
    m = metrics.summarize(make_trace(mt_force_N=force, drag_force_N=triangle(1.0, 0.1, 0.2, 0.3)))
    assert m.recoil_onset_s == pytest.approx(0.15, abs=1e-12)


def test_inertial_drag_ratio_uses_magnitudes_and_is_inf_without_drag():
    inertial = triangle(0.2, 0.05, 0.1, 0.15) - triangle(0.5, 0.15, 0.2, 0.25)
    m = metrics.summarize(make_trace(inertial_force_N=inertial, drag_force_N=triangle(0.25, 0.1, 0.2, 0.3)))
    assert m.inertial_drag_ratio == pytest.approx(2.0, rel=1e-12)
    m = metrics.summarize(make_trace(inertial_force_N=inertial))
    assert m.inertial_drag_ratio == math.inf


def test_names_and_as_dict():
    m = metrics.summarize(make_trace(mt_force_N=triangle(5.0, 0.1, 0.2, 0.3)))
    d = m.as_dict()
    assert tuple(d) == metrics.NAMES
    assert metrics.NAMES[0] == "peak_mt_power_W" and len(metrics.NAMES) == 12
    assert d["classification"] == "between" and metrics.CLASSES == ("amplifying", "between", "attenuating")


def test_ce_shortening_at_peak_ce_power_is_read_at_the_power_peak():
    # CE power peaks at 0.2 s; the CE shortens at 0.09 m/s there (velocity -0.09),
    # faster elsewhere: 0.09 / V_max = 0.3 of V_max.
    velocity = -triangle(0.2, 0.1, 0.25, 0.35)
    velocity[200] = -0.09
    m = metrics.summarize(make_trace(ce_power_W=triangle(0.15, 0.1, 0.2, 0.3), ce_velocity_m_per_s=velocity))
    assert m.ce_shortening_at_peak_ce_power_per_v_max == pytest.approx(0.09 / 0.3, rel=1e-12)


def test_scaled_error_is_over_half_a_percent_or_the_floor():
    # docs/model.md: 0.5% relative, floors 0.1 mW for powers and 1 uJ for energies.
    assert metrics.AGREEMENT_RTOL == 5e-3
    assert metrics.scaled_error(1.01, 1.0, 1e-4) == pytest.approx(0.01 / 0.005, rel=1e-12)
    assert metrics.scaled_error(0.99, 1.0, 1e-4) == pytest.approx(2.0, rel=1e-12)
    assert metrics.scaled_error(-1.01, -1.0, 1e-4) == pytest.approx(2.0, rel=1e-12)
    assert metrics.scaled_error(3e-3, 1e-3, 1e-4) == pytest.approx(2e-3 / 1e-4, rel=1e-12)
    assert metrics.AGREEMENT_FLOORS == {
        "peak_mt_power_W": 1e-4,
        "peak_ce_power_W": 1e-4,
        "peak_see_power_W": 1e-4,
        "peak_force_N": 0.0,
        "peak_elastic_energy_J": 1e-6,
    }


def test_worst_scaled_error_is_the_largest_over_the_peaks():
    truth = metrics.summarize(
        make_trace(
            mt_power_W=triangle(0.1, 0.1, 0.15, 0.2),
            ce_power_W=triangle(0.1, 0.1, 0.15, 0.2),
            see_power_W=triangle(0.05, 0.1, 0.15, 0.2),
            mt_force_N=triangle(5.0, 0.1, 0.2, 0.3),
            elastic_energy_J=triangle(0.01, 0.1, 0.2, 0.3),
        )
    )
    near = dataclasses.replace(truth, peak_see_power_W=0.05 * 1.002, peak_force_N=5.0 * 0.997)
    assert metrics.worst_scaled_error(near, truth) == pytest.approx(0.6, rel=1e-9)
    # Fields outside AGREEMENT_FLOORS do not count.
    other = dataclasses.replace(truth, ce_work_J=1.0, min_ce_power_W=-1.0)
    assert metrics.worst_scaled_error(other, truth) == 0.0
