"""A run checks itself: its energy balance (`hillmt_mj.sim.energy`), CE work = dKE + dE_SEE + drag + passive.

First on a hand-made trace whose every term has a closed form; then that
dropping or spoiling any one term reads far beyond the tolerance (the check
can fail); then on real runs of both laws and both engines, and a run that
fails it: the De Groote unit on the paper's lightest, least loaded condition
chatters at its speed cap at the default step, so its sweep row is failed and
`hillmt simulate` exits 1.
"""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.params import Params
from hillmt_mj.physics import laws
from hillmt_mj.sim import energy, integrate
from hillmt_mj.sim.traces import Trace, derive
from tests.helpers import hillmt

TOL = energy.ENERGY_RESIDUAL_TOL
# The hand-made run: the plate at v = A t, the SEE force F = C t, drag beta v^2 (SI units).
M_KG, K_N_PER_M, BETA, A, C = 1e-2, 1250.0, 0.02, 0.8, 3.0  # each term a third of the work or so
T = np.linspace(0.0, 1.0, 4001)
#: The crosscheck's De Groote unit (docs/crosscheck): the paper's F_max, V_max and SEE stretch at F_max.
DEGROOTE = {"law": "degroote2016", "optimal_fiber_length_m": 0.02, "tendon_slack_length_m": 0.1633}
#: The paper's lightest, least loaded condition, where that unit chatters at the default step.
CHATTERS = ["--mass", "0.0003", "--beta", "0.00025", "--ema", "0.1"]


def _hand_trace() -> Trace:
    """KE = M A^2 t^2 / 2, E_SEE = C^2 t^2 / 2k, drag work = beta A^3 t^4 / 4; CE power: their sum's rate.

    The CE carries F = C t, so its velocity is -(M A^2 + C^2 / k + beta A^3 t^2) / C (m/s, shortening).
    """
    p = Params(mass_kg=M_KG, stiffness_N_per_m=K_N_PER_M, beta_kg_per_m=BETA)
    fields = {f.name: np.zeros_like(T) for f in dataclasses.fields(Trace)}
    force, v = C * T, A * T
    fields.update(
        params=p,
        engine="test",
        timestep_s=T[1],
        time_s=T,
        end_reason="t_end",
        mt_force_N=force,
        load_velocity_m_per_s=v,
        drag_power_W=BETA * np.abs(v) ** 3,
        elastic_energy_J=force**2 / (2.0 * K_N_PER_M),
        ce_velocity_m_per_s=-(M_KG * A**2 + C**2 / K_N_PER_M + BETA * A**3 * T**2) / C,
    )
    return Trace(**fields)


def test_each_term_is_its_closed_form_and_the_books_close():
    b = energy.balance(_hand_trace())
    kinetic, elastic, drag = 0.5 * M_KG * A**2 * T**2, C**2 * T**2 / (2 * K_N_PER_M), BETA * A**3 * T**4 / 4
    assert b.kinetic_energy_change_J == pytest.approx(kinetic, rel=1e-12, abs=1e-18)
    assert b.elastic_energy_change_J == pytest.approx(elastic, rel=1e-12, abs=1e-18)
    # The trapezoid rule on beta A^3 t^3: an error of beta A^3 h^2 t^2 / 4 at most.
    assert b.drag_work_J == pytest.approx(drag, abs=BETA * A**3 * T[1] ** 2)
    assert b.ce_work_J == pytest.approx(kinetic + elastic + drag, rel=1e-6, abs=1e-12)
    assert np.array_equal(b.passive_work_J, np.zeros_like(T))
    assert abs(b.residual_1) < 1e-7
    assert energy.problem(b.residual_1) is None


@pytest.mark.parametrize(
    "term", ["kinetic_energy_change_J", "elastic_energy_change_J", "drag_work_J", "ce_work_J"]
)
def test_dropping_a_term_reads_far_beyond_the_tolerance(term):
    b = energy.balance(_hand_trace())
    dropped = dataclasses.replace(b, **{term: np.zeros_like(T)})
    share = np.max(np.abs(getattr(b, term))) / np.max(np.abs(b.ce_work_J))
    assert share > 0.1  # each term is a tenth or more of the CE's work here
    residual = dropped.residual_1
    assert abs(residual) == pytest.approx(share if term != "ce_work_J" else math.inf, rel=1e-3)
    assert energy.problem(residual) is not None and "energy balance off" in energy.problem(residual)


@pytest.mark.parametrize(
    ("field", "factor"),
    [
        ("drag_power_W", 0.5),
        ("elastic_energy_J", 1.1),
        ("ce_velocity_m_per_s", 0.9),
        ("load_velocity_m_per_s", 1.1),
    ],
)
def test_a_spoilt_trace_reads_beyond_the_tolerance(field, factor):
    tr = _hand_trace()
    spoilt = dataclasses.replace(tr, **{field: getattr(tr, field) * factor})
    assert abs(energy.residual_1(spoilt)) > 5 * TOL  # a tenth off a term of a third or more


def test_a_run_at_rest_reads_zero_and_a_lopsided_one_inf():
    rest = energy.Balance(**{f.name: np.zeros(3) for f in dataclasses.fields(energy.Balance)})
    assert rest.residual_1 == 0.0
    lopsided = dataclasses.replace(rest, drag_work_J=np.array([0.0, 1e-9, 2e-9]))
    assert lopsided.residual_1 == -math.inf and energy.problem(lopsided.residual_1)
    assert energy.problem(float("nan")) is not None  # never a silent NaN


@pytest.mark.parametrize("law", ["paper", "degroote2016"])
def test_real_runs_close_their_books_and_a_dropped_term_does_not(law):
    # The paper's Xenopus condition and a heavy, draggy one, on the reference (the truth).
    extra = DEGROOTE if law == "degroote2016" else {}
    conditions = [Params(**extra), Params(mass_kg=0.03, beta_kg_per_m=2.5, ema=0.025, **extra)]
    for s in integrate.simulate(conditions, integrator="reference"):
        b = energy.balance(derive(s))
        assert abs(b.residual_1) < 1e-5, (s.params, b.residual_1)  # measured: <= 5e-6 on the 45
        terms = ["kinetic_energy_change_J", "elastic_energy_change_J", "drag_work_J"]
        terms += ["passive_work_J"] if law == "degroote2016" else []
        for term in terms:
            dropped = dataclasses.replace(b, **{term: np.zeros_like(b.time_s)})
            assert abs(dropped.residual_1) > 2 * TOL, (s.params, term, dropped.residual_1)


def test_the_engine_s_books_close_on_the_paper_grid_corners():
    corners = [
        Params(mass_kg=m, beta_kg_per_m=b, ema=e) for m, b, e in [(3e-4, 2.5e-4, 0.1), (0.03, 2.5, 0.025)]
    ]
    for s in integrate.simulate(corners, integrator="mujoco", timestep_s=1e-4):
        # Measured: 4.6e-5 at the light corner (the worst of the 45), 1e-5 times less at the heavy one.
        assert abs(energy.residual_1(derive(s))) < 1e-4


def test_a_chattering_run_fails_its_sweep_row_with_the_reason(tmp_path):
    grid = tmp_path / "g.toml"
    grid.write_text(
        "[grid]\nmass_kg = [0.0003, 0.003]\nbeta_kg_per_m = [0.00025]\nema = [0.1]\n"
        'law = "degroote2016"\noptimal_fiber_length_m = [0.02]\ntendon_slack_length_m = [0.1633]\n'
    )
    out = hillmt("sweep", "--grid", str(grid), "--dt", "1e-4", "--out", str(tmp_path / "o"), "--no-progress")
    assert out.returncode == 1, out.stderr
    assert "2 runs, 1 failed" in out.stdout
    table = pd.read_csv(tmp_path / "o" / "sweep_mujoco.csv", keep_default_na=False, na_values=[""])
    assert list(table["status"]) == ["failed", "ok"]
    assert table["error"][0].startswith("energy balance off by ") and np.isnan(table["energy_residual_1"][0])
    assert np.isnan(table["peak_mt_power_W"][0])  # a failed run's numbers are not written
    assert abs(table["energy_residual_1"][1]) < 1e-4 and table["law"][1] == "degroote2016"


def test_simulate_prints_the_residual_and_fails_a_run_beyond_it():
    lengths = ["--law", "degroote2016", "--optimal-fiber-length", "0.02", "--tendon-slack-length", "0.1633"]
    out = hillmt("simulate", *CHATTERS, *lengths)
    assert out.returncode == 1 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "hillmt: run failed: energy balance off by" in out.stderr
    ok = hillmt("simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--engine", "reference")
    assert ok.returncode == 0, ok.stderr
    (line,) = [x for x in ok.stdout.splitlines() if x.startswith("energy_residual_1 ")]
    assert abs(float(line.split()[1])) < 1e-5


def test_the_fibre_s_damping_is_on_the_books():
    # With damping 0.1 (OpenSim's default is 0) the fluid of the fibre takes a tenth or more of the work.
    conditions = [Params(fiber_damping=0.1, **DEGROOTE), Params(mass_kg=0.03, beta_kg_per_m=2.5, ema=0.025,
                                                                 fiber_damping=0.1, **DEGROOTE)]  # fmt: skip
    law = laws.BY_NAME["degroote2016"]
    for s in integrate.simulate(conditions, integrator="reference"):
        trace = derive(s)
        b = energy.balance(trace)
        assert abs(b.residual_1) < 1e-5, (s.params, b.residual_1)  # measured: 1.6e-7 and 3.0e-7
        # The same trace with the damping left out of the passive work (its stored energy only).
        stored = law.passive_work_J(
            dataclasses.replace(s.params, fiber_damping=0.0),
            time_s=trace.time_s,
            ce_length_m=trace.ce_length_m,
            ce_velocity_m_per_s=trace.ce_velocity_m_per_s,
        )
        undamped = dataclasses.replace(b, passive_work_J=stored)
        assert undamped.residual_1 > 10 * TOL, (s.params, undamped.residual_1)  # measured: 0.33 and 0.13


def test_mujocos_passive_curve_is_on_the_books_and_de_grootes_in_its_place_is_not():
    # The crosscheck unit with MuJoCo's muscle's passive curve (lmax 1.6, fpmax 1.3: MuJoCo's defaults),
    # its MT at rest long enough that the fibre starts on the curve (1.2 L_opt with a rigid tendon).
    stretched = dict(DEGROOTE, passive_curve="mujoco", mt_length_at_rest_m=0.1633 + 1.2 * 0.02)
    conditions = [Params(**stretched), Params(mass_kg=0.03, beta_kg_per_m=2.5, ema=0.025, **stretched)]
    law = laws.BY_NAME["degroote2016"]
    for s in integrate.simulate(conditions, integrator="reference"):
        trace = derive(s)
        b = energy.balance(trace)
        assert abs(b.residual_1) < 1e-5, (s.params, b.residual_1)  # measured: 5.3e-7 and 4.9e-7
        # Measured: dropped, -0.061 and -0.043; booked on De Groote's curve, 0.071 and 0.033.
        for spoilt in (np.zeros_like(b.time_s), _passive_work(law, s, trace, passive_curve="degroote2016")):
            wrong = dataclasses.replace(b, passive_work_J=spoilt)
            assert abs(wrong.residual_1) > 2 * TOL, (s.params, wrong.residual_1)


def _passive_work(law, s, trace, **changes):
    """The run's passive work (J) as `law` books it for its Params with `changes`."""
    return law.passive_work_J(
        dataclasses.replace(s.params, **changes),
        time_s=trace.time_s,
        ce_length_m=trace.ce_length_m,
        ce_velocity_m_per_s=trace.ce_velocity_m_per_s,
    )
