"""Each law behind one interface (`hillmt_mj.physics.laws`): its CE power limit, what metrics divide by.

Both limits are computed again here, independently of the package: Eq. 8a's
x (1 - x) / (1 + 4x) and De Groote's f_V (the published asinh form, with
OpenSim's constants typed again) each sampled densely over 0 <= x <= 1.
"""

import dataclasses
import math

import numpy as np
import pytest

from hillmt_mj.params import LAWS, Params
from hillmt_mj.physics import laws, passive
from hillmt_mj.sim import metrics
from hillmt_mj.sim.traces import Trace

D1, D2, D3, D4 = -0.3211346127989808, -8.149, -0.374, 0.8825327733249912
X = np.linspace(0.0, 1.0, 1_000_001)
PAPER_SHAPE = X * (1.0 - X) / (1.0 + 4.0 * X)
DEGROOTE_SHAPE = X * (D1 * np.arcsinh(D2 * -X + D3) + D4)  # x f_V(-x): shortening at x v_max
DEGROOTE = Params(law="degroote2016", optimal_fiber_length_m=0.02, tendon_slack_length_m=0.1633)


def test_every_law_name_has_one_law():
    assert tuple(laws.BY_NAME) == LAWS
    assert laws.law_of(Params()).name == "paper"
    assert laws.law_of(DEGROOTE).name == "degroote2016"
    assert laws.law_of(DEGROOTE.muscle) is laws.law_of(DEGROOTE)


def test_the_paper_law_s_limit_is_171_9_mW_by_dense_sampling():
    power, x = laws.BY_NAME["paper"].ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)
    assert power == pytest.approx(10.0 * 0.18 * PAPER_SHAPE.max(), rel=1e-10)
    assert x == pytest.approx(X[np.argmax(PAPER_SHAPE)], abs=2e-6)
    assert power == pytest.approx(0.1719, abs=5e-5)  # the paper's 171.9 mW (section 2.1)


def test_the_degroote_law_s_limit_is_224_6_mW_by_dense_sampling():
    power, x = laws.BY_NAME["degroote2016"].ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)
    assert power == pytest.approx(10.0 * 0.18 * DEGROOTE_SHAPE.max(), rel=1e-10)
    assert x == pytest.approx(X[np.argmax(DEGROOTE_SHAPE)], abs=2e-6)
    assert power == pytest.approx(0.2246, abs=5e-5) and x == pytest.approx(0.3639, abs=1e-4)
    # It scales as F_max v_max, as the paper's does.
    assert laws.BY_NAME["degroote2016"].ce_power_limit(f_max_N=5.0, v_max_m_per_s=0.36)[0] == pytest.approx(
        power, rel=1e-12
    )


def test_metrics_divide_by_the_run_s_own_law_s_limit():
    assert metrics.ce_power_limit_W(Params()) == pytest.approx(10.0 * 0.18 * PAPER_SHAPE.max(), rel=1e-10)
    assert metrics.ce_power_limit_W(DEGROOTE) == pytest.approx(10.0 * 0.18 * DEGROOTE_SHAPE.max(), rel=1e-10)


def _trace(params, peak_mt_power_W):
    """A trace whose MT power is a triangle up to peak_mt_power_W at 0.15 s; no CE absorption."""
    t = np.linspace(0.0, 0.6, 601)
    fields = {f.name: np.zeros_like(t) for f in dataclasses.fields(Trace)}
    fields.update(params=params, engine="test", timestep_s=1e-3, time_s=t)
    fields["mt_power_W"] = np.interp(t, [0.1, 0.15, 0.2], [0.0, peak_mt_power_W, 0.0], left=0.0, right=0.0)
    fields["mt_force_N"] = np.interp(t, [0.1, 0.2, 0.3], [0.0, 2.0, 0.0], left=0.0, right=0.0)
    return Trace(**fields)


@pytest.mark.parametrize("peak_mW", [190.0, 200.0, 220.0])
def test_a_degroote_run_between_the_two_limits_is_not_amplifying(peak_mW):
    # Above the paper's 171.9 mW, below De Groote's 224.6 mW: amplifying only over the wrong limit.
    peak = peak_mW * 1e-3
    de_groote = metrics.summarize(_trace(DEGROOTE, peak))
    assert de_groote.amplification == pytest.approx(peak / (1.8 * DEGROOTE_SHAPE.max()), rel=1e-9)
    assert de_groote.classification == "between"
    paper = metrics.summarize(_trace(Params(), peak))
    assert paper.amplification == pytest.approx(peak / (1.8 * PAPER_SHAPE.max()), rel=1e-9)
    assert paper.classification == "amplifying"


def test_the_degroote_passive_energy_is_the_integral_of_its_force():
    # dE_PE/dl = F_max f_PE(l / L_opt), the published curve typed again; 0 at 0.2 L_opt.
    e0, l_opt = DEGROOTE.passive_strain_at_f_max, DEGROOTE.optimal_fiber_length_m
    offset = math.exp(4.0 * (0.2 - 1.0) / e0)
    lengths = np.linspace(0.5, 1.6, 12) * l_opt
    h = 1e-7
    slope = (passive.energy_J(DEGROOTE, lengths + h) - passive.energy_J(DEGROOTE, lengths - h)) / (2 * h)
    hand = 10.0 * (np.exp(4.0 * (lengths / l_opt - 1.0) / e0) - offset) / (math.exp(4.0) - offset)
    assert slope == pytest.approx(hand, rel=1e-6)
    assert passive.energy_J(DEGROOTE, 0.2 * l_opt) == pytest.approx(0.0, abs=1e-15)


def test_the_paper_law_has_no_passive_work():
    t = np.linspace(0.0, 1.0, 11)
    work = laws.BY_NAME["paper"].passive_work_J(
        Params(), time_s=t, ce_length_m=-0.01 * t, ce_velocity_m_per_s=-0.01 + 0 * t
    )
    assert np.array_equal(work, np.zeros_like(t))


def test_cumulative_is_the_trapezoid_rule():
    t = np.array([0.0, 0.5, 1.5, 2.0])
    assert laws.cumulative(2.0 * t, t) == pytest.approx(t**2, abs=1e-15)  # exact for a line
