"""Where a run ends: t_end, the crank's dead centre, or the CE's minimum length (force-length on).

With force-length on, a contraction ends where the CE reaches MIN_LENGTH_RATIO L_opt, where the
sarcomere gives no active force (Gordon, Huxley & Julian 1966; docs/model.md, "the model's
edges"): the paper's massless CE, unloaded behind a coasting plate, would shorten on at V_max
whatever its activation. Here: both integrators end there, at the same sample, and agree; the
runs that ended at t_end before keep their peaks to 1e-12; force-length off changes nothing; a
sweep's table records each run's end where force-length is set, and only there.
"""

import dataclasses
import pathlib

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.params import Params, paper_grid
from hillmt_mj.sim import mjstep, reference, states
from hillmt_mj.sim.metrics import summarize, worst_scaled_error
from hillmt_mj.sim.runs import run_many
from hillmt_mj.sim.states import MIN_LENGTH_RATIO, length_ratio, within_run
from hillmt_mj.sim.traces import derive
from hillmt_mj.sweeps import sweep
from tests.helpers import ENERGY, cells_as_committed_before_energy, hillmt

DT_S = 1e-4
#: The paper's lightest load: it carries the CE past its minimum length at about 0.16 s.
LIGHT = Params(mass_kg=3e-4, beta_kg_per_m=2.5e-4, force_length=True)
#: The held-out kind of condition (0.8 g, EMA 0.035, L_opt 20 mm, gamma 0.45, lambda0 1.3): at
#: beta 1.1 kg/m its CE shortens by 5.4 mm and it runs to t_end; at 0.011 kg/m it ends at the minimum.
HELD_OUT = Params(
    mass_kg=8e-4,
    beta_kg_per_m=1.1,
    ema=0.035,
    optimal_length_m=0.02,
    fl_shape=0.45,
    start_length_ratio=1.3,
    force_length=True,
)


def test_the_minimum_length_is_gordons_zero_force_sarcomere_over_the_plateau_middle():
    assert MIN_LENGTH_RATIO == pytest.approx(1.27 / 2.125, rel=1e-15)
    assert 0.5 < MIN_LENGTH_RATIO < 0.64  # on the ascending limb, below the plateau's short end 2.0 um


def test_a_contraction_ends_at_the_ce_minimum_length_on_both_integrators():
    truth = reference.simulate(LIGHT, sample_dt_s=DT_S)
    (ours,) = mjstep.simulate([LIGHT], timestep_s=DT_S, warn_unvalidated=False)
    for s in (truth, ours):
        assert s.end_reason == "min_length"
        ratio = length_ratio(LIGHT, s.ce_length_m)
        assert np.all(ratio > MIN_LENGTH_RATIO)
        # The last sample lies within one step's shortening at V_max of the minimum.
        assert ratio[-1] - MIN_LENGTH_RATIO < LIGHT.v_max_m_per_s * DT_S / LIGHT.optimal_length_m
        assert 0.12 < s.ended_at_s < LIGHT.t_end_s
    assert abs(ours.ended_at_s - truth.ended_at_s) <= DT_S * 1.001
    assert worst_scaled_error(summarize(derive(ours)), summarize(derive(truth))) <= 1.0


@pytest.mark.parametrize("beta_kg_per_m", [1.1, 0.011])
def test_the_held_out_kind_of_condition_gives_a_result_on_both_integrators(beta_kg_per_m):
    p = HELD_OUT.replace(beta_kg_per_m=beta_kg_per_m)
    (ours,) = run_many([p], engine_name="mujoco", timestep_s=DT_S)
    (truth,) = run_many([p], engine_name="reference", timestep_s=DT_S)
    assert ours.trace.end_reason == truth.trace.end_reason
    assert ours.trace.end_reason == ("t_end" if beta_kg_per_m == 1.1 else "min_length")
    assert abs(ours.trace.ended_at_s - truth.trace.ended_at_s) <= DT_S * 1.001
    assert worst_scaled_error(ours.metrics, truth.metrics) <= 1.0
    assert ours.metrics.classification == truth.metrics.classification


def test_the_cut_keeps_the_samples_above_the_minimum_and_says_why():
    heavy = LIGHT.replace(t_end_s=0.2, mass_kg=0.03, beta_kg_per_m=2.5)  # runs to t_end
    (s,) = mjstep.simulate([heavy], timestep_s=DT_S, warn_unvalidated=False)
    assert s.end_reason == "t_end"
    # Shorten the CE by hand past the minimum at a known sample.
    dl = np.linspace(0.0, -0.6 * LIGHT.optimal_length_m, len(s.time_s))
    first = int(np.flatnonzero(1.0 + dl / LIGHT.optimal_length_m <= MIN_LENGTH_RATIO)[0])
    cut = within_run(dataclasses.replace(s, ce_length_m=dl, end_reason="t_end"))
    assert cut.end_reason == "min_length" and len(cut.time_s) == first
    assert all(len(getattr(cut, f)) == first for f in ("activation", "load_position_m", "ce_work_J"))
    assert cut.ended_at_s == s.time_s[first - 1]
    # Force-length off: the CE has no length to lose and the run is the paper's, uncut.
    off = dataclasses.replace(s, params=LIGHT.replace(force_length=False), ce_length_m=dl, end_reason="t_end")
    assert within_run(off) is off and off.end_reason == "t_end"


#: Each peak metric's trace, to find when the peak came.
PEAK_TRACES = {
    "peak_mt_power_W": "mt_power_W",
    "peak_ce_power_W": "ce_power_W",
    "peak_see_power_W": "see_power_W",
    "peak_force_N": "mt_force_N",
    "peak_elastic_energy_J": "elastic_energy_J",
    "amplification": "mt_power_W",
    "recoil_onset_s": "mt_force_N",
}


def _unchanged_where_it_ran_before(monkeypatch, engine_name):
    """The 45 force-length runs now against the old edge (zero length): the 23 that ran keep their peaks.

    Where a run that ran to t_end before now ends at the minimum length, each peak that came before
    the end is unchanged to 1e-12, and one that came after it is no longer reached.
    """
    conditions = [p.replace(force_length=True) for p in paper_grid()]
    now = run_many(conditions, engine_name=engine_name, timestep_s=DT_S)
    with monkeypatch.context() as m:
        # The old edge: a run whose CE reached zero failed; one that did not ran to t_end, uncut.
        m.setattr(states, "MIN_LENGTH_RATIO", 0.0)
        m.setattr(reference, "MIN_LENGTH_RATIO", 0.0)
        before = run_many(conditions, engine_name=engine_name, timestep_s=DT_S)
    ran = [b for b in before if b.trace.end_reason == "t_end"]
    assert len(ran) == 23  # the conditions that ran before
    assert all(r.trace.end_reason in ("t_end", "min_length") for r in now)
    kept = late = 0
    for r, b in zip(now, before, strict=True):
        if b.trace.end_reason != "t_end":
            continue
        for name, trace in PEAK_TRACES.items():
            peak_at_s = b.trace.time_s[int(np.argmax(getattr(b.trace, trace)))]
            ours, old = getattr(r.metrics, name), getattr(b.metrics, name)
            if peak_at_s <= r.trace.ended_at_s:
                assert ours == pytest.approx(old, rel=1e-12, abs=1e-15), (name, r.trace.params)
                kept += r.trace.end_reason == "min_length"
            else:
                assert r.trace.end_reason == "min_length" and ours < old, (name, r.trace.params)
                late += 1
    assert kept >= 1  # runs that now end at the minimum, after these peaks
    return late


def test_the_runs_that_ran_before_keep_their_peaks_on_the_engine(monkeypatch):
    # Two (0.3 and 3 g, 0.25 kg/m, EMA 0.1) end at the minimum at 0.21 s, before their SEE recoil's peak.
    assert _unchanged_where_it_ran_before(monkeypatch, "mujoco") == 2


@pytest.mark.slow
def test_the_runs_that_ran_before_keep_their_peaks_on_the_reference(monkeypatch):
    _unchanged_where_it_ran_before(monkeypatch, "reference")


def test_a_sweep_table_records_each_run_end_where_force_length_is_set(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text(
        "[grid]\nmass_kg = [0.0003, 0.03]\nbeta_kg_per_m = [2.5e-4, 2.5]\nema = [0.025]\n"
        "force_length = true\n"
    )
    out = hillmt(
        "sweep", "--grid", str(path), "--out", str(tmp_path / "out"), "--dt", "1e-4", "--no-progress"
    )
    assert out.returncode == 0, out.stderr  # no failed run
    table = pd.read_csv(tmp_path / "out" / "sweep_mujoco.csv", keep_default_na=False)
    cols = list(table.columns)
    assert cols[cols.index("error") + 1 : cols.index("error") + 3] == ["end_reason", "ended_at_s"]
    assert (table["status"] == "ok").all()
    light = table[(table["mass_kg"] == 0.0003) & (table["beta_kg_per_m"] == 2.5e-4)].iloc[0]
    (s,) = mjstep.simulate([LIGHT.replace(ema=0.025)], timestep_s=DT_S, warn_unvalidated=False)
    assert light["end_reason"] == "min_length" and light["ended_at_s"] == pytest.approx(s.ended_at_s)
    assert light["peak_mt_power_W"] == pytest.approx(summarize(derive(s)).peak_mt_power_W, rel=1e-9)
    heavy = table[(table["mass_kg"] == 0.03) & (table["beta_kg_per_m"] == 2.5)].iloc[0]
    assert heavy["end_reason"] == "t_end" and heavy["ended_at_s"] == pytest.approx(0.6)


def test_the_end_columns_appear_only_where_force_length_is_set():
    paper = sweep.grid_jobs(sweep.paper_grid_values())
    assert sweep.end_columns(paper) == () and sweep.columns(paper) == sweep.COLUMNS
    crank = sweep.grid_jobs({"dynamic_ema": [True]})
    assert "end_reason" not in sweep.columns(crank)
    on = sweep.grid_jobs({"force_length": [False, True]})
    assert sweep.end_columns(on) == sweep.END_COLUMNS


def test_the_paper_grid_with_force_length_off_is_byte_identical_to_the_committed_table(tmp_path):
    committed = pathlib.Path(__file__).resolve().parents[1] / "docs" / "replication" / "sweep_mujoco.csv"
    step = pd.read_csv(committed)["timestep_s"].iloc[0]
    out = hillmt("sweep", "--out", str(tmp_path / "out"), "--dt", repr(float(step)), "--no-progress")
    assert out.returncode == 0, out.stderr
    made, text = (tmp_path / "out" / "sweep_mujoco.csv").read_text(), committed.read_text()
    if ENERGY in text.partition("\n")[0].split(","):
        ours, rows = made.splitlines(keepends=True), text.splitlines(keepends=True)  # byte for byte
    else:  # committed before energy_residual_1: compared without it, cell for cell as written
        ours, rows = cells_as_committed_before_energy(made, text)
    assert "end_reason" not in ours[0]
    assert ours == rows[: len(ours)] and len(ours) == 46  # the header and the 45 grid rows
