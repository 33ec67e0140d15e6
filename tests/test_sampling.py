"""Metrics read from traces sampled every `sample_interval_s` (issue 24, part 1).

The sampled metrics are pinned on a hand-built trace whose peaks fall between
the samples, so that reading every step and reading the samples differ.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hillmt_mj.params import Params
from hillmt_mj.sim.metrics import summarize
from hillmt_mj.sim.traces import Trace, sampled
from hillmt_mj.sweeps import sweep

#: The hand-built run: samples every 5 ms from 0 to 40 ms; onset at 10 ms.
TIME_S = np.arange(9) * 0.005
#: The MT force and power peak at 15 ms, between the 10 ms samples.
FORCE_N = np.array([0.0, 0.0, 0.8, 1.0, 0.9, 0.5, 0.2, 0.1, 0.0])
POWER_W = np.array([0.0, 0.0, 0.02, 0.05, 0.03, 0.04, 0.01, 0.0, 0.0])
CE_POWER_W = np.array([0.0, 0.0, 0.01, 0.04, 0.02, -0.01, -0.02, 0.0, 0.0])


def _trace(params: Params) -> Trace:
    zeros = np.zeros_like(TIME_S)
    arrays = {f.name: zeros for f in dataclasses.fields(Trace) if f.type in ("np.ndarray", np.ndarray)}
    arrays |= {
        "time_s": TIME_S,
        "mt_force_N": FORCE_N,
        "mt_power_W": POWER_W,
        "ce_power_W": CE_POWER_W,
        "see_power_W": POWER_W - CE_POWER_W,
        "elastic_energy_J": FORCE_N**2 / (2.0 * params.stiffness_N_per_m),
        # The CE shortens at 0.1 m/s at 15 ms and 0.05 m/s at 20 ms.
        "ce_velocity_m_per_s": -np.array([0, 0, 0.02, 0.1, 0.05, 0, 0, 0, 0.0]),
        "drag_force_N": np.full_like(TIME_S, 0.01),
        "inertial_force_N": FORCE_N / 10.0,
    }
    return Trace(params=params, engine="reference", timestep_s=float("nan"), **arrays)


def _params(interval_s: float) -> Params:
    return Params(onset_s=0.01, duration_s=0.01, t_end_s=0.04, sample_interval_s=interval_s)


def test_sampled_keeps_the_run_s_own_values_at_the_samples():
    trace = _trace(_params(0.0))
    every = sampled(trace, 0.01)
    np.testing.assert_allclose(every.time_s, [0.0, 0.01, 0.02, 0.03, 0.04], atol=1e-15)
    np.testing.assert_array_equal(every.mt_force_N, FORCE_N[::2])
    np.testing.assert_array_equal(every.ce_velocity_m_per_s, trace.ce_velocity_m_per_s[::2])
    offset = sampled(trace, 0.01, offset_s=0.005)
    np.testing.assert_array_equal(offset.mt_force_N, FORCE_N[1::2])
    with pytest.raises(ValueError, match="not on this run's time base"):
        sampled(trace, 0.0075)


def test_the_metrics_of_a_sampled_trace_are_pinned():
    full = summarize(_trace(_params(0.0)))
    at = summarize(_trace(_params(0.01)))
    # Every step: the peaks at 15 ms.
    assert full.peak_force_N == 1.0 and full.peak_mt_power_W == 0.05
    assert full.recoil_onset_s == pytest.approx(0.005)
    # Every 10 ms: the samples at 0, 10, ..., 40 ms only.
    assert at.peak_force_N == 0.9
    assert at.peak_mt_power_W == 0.03  # the 40 mW at 25 ms falls between samples too
    assert at.peak_ce_power_W == 0.02
    assert at.min_ce_power_W == -0.02
    assert at.peak_elastic_energy_J == pytest.approx(0.9**2 / 2500.0)
    assert at.recoil_onset_s == pytest.approx(0.01)
    assert at.ce_shortening_at_peak_ce_power_per_v_max == pytest.approx(0.05 / 0.18)
    assert at.inertial_drag_ratio == pytest.approx(9.0)
    # Trapezoids over the samples of max(P_CE, 0) (0, 10, 20, 0, 0 mW).
    assert at.ce_work_J == pytest.approx(0.01 * 0.01 / 2 + 0.01 * 0.03 / 2 + 0.01 * 0.02 / 2)
    assert at.classification == "attenuating"


def test_a_negative_sample_interval_is_refused():
    with pytest.raises(ValueError, match="sample_interval_s"):
        Params(sample_interval_s=-0.01)


def test_a_table_records_the_sample_interval_only_where_a_sweep_sets_it(tmp_path):
    paper = sweep.grid_jobs(sweep.paper_grid_values())
    assert sweep.columns(paper) == sweep.COLUMNS
    grid = tmp_path / "g.toml"
    grid.write_text("[grid]\nmass_kg = [0.003]\nsample_interval_s = [0.01]\n")
    (job,) = sweep.grid_jobs(sweep.read_grid(grid))
    assert job.params.sample_interval_s == 0.01
    assert "sample_interval_s" in sweep.columns([job])


def test_a_real_run_s_sampled_metrics_are_its_samples_metrics():
    from hillmt_mj.sim.runs import run

    p = Params(mass_kg=3e-4, beta_kg_per_m=2.5e-4, ema=0.1)
    full = run(p, engine_name="reference", timestep_s=1e-3)
    at = run(p.replace(sample_interval_s=0.01), engine_name="reference", timestep_s=1e-3)
    every = summarize(sampled(full.trace, 0.01))
    assert at.metrics == every
    assert at.metrics.peak_mt_power_W < full.metrics.peak_mt_power_W
    assert at.metrics.recoil_onset_s * 100 == pytest.approx(round(at.metrics.recoil_onset_s * 100))
