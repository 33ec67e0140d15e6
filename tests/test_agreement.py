"""The MuJoCo engine against the scipy reference on all 45 paper conditions.

Errors are scaled by their tolerance, as in scipy's own solver tests: a
metric passes when |engine - reference| <= max(0.5% of |reference|, floor),
with floors of 0.1 mW for powers and 1 uJ for energies near zero.
"""

import numpy as np
import pytest

from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep, reference
from hillmt_mj.sim.metrics import AGREEMENT_FLOORS, scaled_error, summarize
from hillmt_mj.sim.traces import derive

pytestmark = pytest.mark.slow


def test_metrics_agree_on_all_45(paper_conditions, paper_engine, paper_reference):
    worst = {}
    for params, e, r in zip(paper_conditions, paper_engine, paper_reference, strict=True):
        for name, floor in AGREEMENT_FLOORS.items():
            err = scaled_error(getattr(e.metrics, name), getattr(r.metrics, name), floor)
            worst[name] = max(worst.get(name, 0.0), err)
            assert err <= 1.0, f"{name} at {params}: scaled error {err:.3f}"
    assert set(worst) == set(AGREEMENT_FLOORS)


def test_mt_power_traces_agree_on_all_45(paper_engine, paper_reference):
    for e, r in zip(paper_engine, paper_reference, strict=True):
        np.testing.assert_array_equal(e.trace.time_s, r.trace.time_s)
        diff = e.trace.mt_power_W - r.trace.mt_power_W
        rms = np.sqrt(np.mean(diff**2))
        assert rms <= 0.01 * np.max(r.trace.mt_power_W), e.trace.params


def test_classification_agrees_everywhere(paper_engine, paper_reference):
    engine_classes = [e.metrics.classification for e in paper_engine]
    assert engine_classes == [r.metrics.classification for r in paper_reference]
    assert set(engine_classes) == {"amplifying", "between", "attenuating"}


@pytest.mark.parametrize(
    "params",
    [
        Params(mass_kg=3e-3, beta_kg_per_m=2.5e-4, ema=0.025),  # amplifying
        Params(mass_kg=0.3e-3, beta_kg_per_m=2.5e-2, ema=0.1),  # the largest SEE error
        Params(mass_kg=30e-3, beta_kg_per_m=2.5, ema=0.025),  # attenuating
    ],
)
def test_halving_the_timestep_approaches_the_reference(params):
    sample_dt = 4e-4
    ref = summarize(derive(reference.simulate(params, sample_dt_s=sample_dt)))
    errors = []
    for dt in (4e-4, 2e-4, 1e-4):
        states = mjstep.simulate([params], timestep_s=dt, sample_every=round(sample_dt / dt))[0]
        m = summarize(derive(states))
        errors.append(
            max(abs(getattr(m, n) - getattr(ref, n)) / abs(getattr(ref, n)) for n in AGREEMENT_FLOORS)
        )
    assert errors[0] > errors[1] > errors[2], errors


def _so_far(power, t):
    """Cumulative trapezoidal integral of power over time, from 0 (J)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])


def test_energy_is_conserved(paper_engine):
    for result in paper_engine:
        tr = result.trace
        p = tr.params
        ce_work = _so_far(tr.ce_power_W, tr.time_s)
        stored = tr.elastic_energy_J + 0.5 * p.virtual_mass_kg * tr.load_velocity_m_per_s**2
        residual = ce_work - stored - _so_far(tr.drag_power_W, tr.time_s)
        assert np.max(np.abs(residual)) <= 0.01 * np.max(np.abs(ce_work)), p
