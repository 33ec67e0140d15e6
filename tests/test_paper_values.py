"""Paper values the model reproduces within 1%, recomputed here on both integrators.

Each number is the paper's (Richards & Sawicki 2012, sections 2.1 and 3.2-3.3),
the claims that docs/replication/REPLICATION.md marks reproduced within 1%.
They are recomputed from fresh runs, never read from the committed tables: a
changed law, transmission or metric moves them. The engine runs at 2.5e-4 s,
the step `--dt auto` picks for the paper grid (docs/model.md, "Timestep").
"""

import pytest

from hillmt_mj.params import PAPER_BETAS_KG_PER_M, Params
from hillmt_mj.physics import muscle
from hillmt_mj.sim.runs import run_many

HIGHEST_LOAD = Params(mass_kg=30e-3, beta_kg_per_m=2.5, ema=0.025)
RISE = [Params(mass_kg=0.3e-3, beta_kg_per_m=beta, ema=0.05) for beta in (2.5e-3, 2.5e-2)]
AT_3G = {
    ema: [Params(mass_kg=3e-3, beta_kg_per_m=b, ema=ema) for b in PAPER_BETAS_KG_PER_M]
    for ema in (0.025, 0.05, 0.1)
}
CONDITIONS = [HIGHEST_LOAD, *RISE, *(p for ps in AT_3G.values() for p in ps)]


@pytest.fixture(scope="module", params=["mujoco", "reference"])
def results(request):
    out = run_many(CONDITIONS, engine_name=request.param, timestep_s=2.5e-4)
    return dict(zip(CONDITIONS, (r.metrics for r in out), strict=True))


def within_1pct(value, paper):
    return value == pytest.approx(paper, rel=0.01)


def test_ce_power_limit_171_9_mW():
    """Section 2.1: the maximum CE power predicted by the force-velocity curve is 171.9 mW."""
    power_W, _ = muscle.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)
    assert within_1pct(power_W * 1e3, 171.9)


@pytest.mark.parametrize(("ema", "paper_mW"), [(0.025, 199.0), (0.05, 167.0), (0.1, 148.0)])
def test_largest_mt_power_at_3_g(results, ema, paper_mW):
    """Section 3.2: at 3 g, maximum MT power decreased from 199 to 167 to 148 mW as EMA increased."""
    best = max(results[p].peak_mt_power_W for p in AT_3G[ema])
    assert within_1pct(best * 1e3, paper_mW)


def test_rise_of_mt_power_with_beta_at_0_3_g(results):
    """Section 3.5: at 0.3 g, EMA 0.05, MT power rises 120% from beta 2.5e-3 to 2.5e-2."""
    low, high = (results[p].peak_mt_power_W for p in RISE)
    assert within_1pct(100.0 * (high / low - 1.0), 120.0)


def test_highest_load_run_stores_12_mJ_86_pct_of_ce_work(results):
    """Section 3.3: the highest-load run stored 12.0 mJ in the SEE, ~86% of CE work input."""
    m = results[HIGHEST_LOAD]
    assert within_1pct(m.peak_elastic_energy_J * 1e3, 12.0)
    assert within_1pct(100.0 * m.peak_elastic_energy_J / m.ce_work_J, 86.0)
    # The same run attenuates (the paper's elastic "backfire").
    assert m.classification == "attenuating"
