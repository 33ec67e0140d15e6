"""`hillmt extensions`: the study's jobs, its comparison by hand, the committed report."""

import math
import pathlib

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.analysis import extensions as figure
from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep
from hillmt_mj.sim.metrics import summarize
from hillmt_mj.sim.states import domain_error
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.extensions import catalog, effects, study
from hillmt_mj.sweeps import timestep

COMMITTED = pathlib.Path(__file__).resolve().parents[1] / "docs" / "extensions"


def _row(run, set_, base_run, mass, beta, ema, power, force, amp, cls, *, status="ok", error=""):
    return {
        "run": run,
        "set": set_,
        "base_run": base_run,
        "mass_kg": mass,
        "beta_kg_per_m": beta,
        "ema": ema,
        "timestep_s": 2.5e-4,
        "status": status,
        "error": error,
        "peak_mt_power_W": power,
        "peak_force_N": force,
        "amplification": amp,
        "classification": cls,
    }


GONE = "force-length: the CE's length reached zero (L_CE / L_opt = 0) at t = 0.2 s, where it ends"


def _synthetic():
    """Two paper conditions (one Xenopus), the force-length set on them, and one failed run."""
    return pd.DataFrame(
        [
            _row(0, "paper", 0, 3e-3, 0.25, 0.1, 0.10, 5.0, 0.80, "between"),
            _row(1, "paper", 1, 30e-3, 2.5e-4, 0.1, 0.20, 8.0, 1.20, "amplifying"),
            _row(2, "paper", 2, 0.3e-3, 2.5, 0.025, 0.05, 2.0, 0.30, "attenuating"),
            _row(3, "force_length", 0, 3e-3, 0.25, 0.1, 0.08, 4.0, 0.64, "between"),
            _row(4, "force_length", 1, 30e-3, 2.5e-4, 0.1, 0.15, 6.0, 0.90, "between"),
            _row(
                5,
                "force_length",
                2,
                0.3e-3,
                2.5,
                0.025,
                math.nan,
                math.nan,
                math.nan,
                "",
                status="failed",
                error=GONE,
            ),
        ]
    )


def test_effect_compares_each_condition_with_its_paper_run_by_hand():
    e = effects.effect(_synthetic(), "force_length")
    assert (e.runs, e.failed) == (3, 1)
    assert (e.amplifying, e.paper_amplifying) == (0, 1)
    assert e.largest[0] == 0.90 and "30 g" in e.largest[1]
    assert e.paper_largest[0] == 1.20
    np.testing.assert_allclose(e.power_change_pct, [-20.0, -25.0])
    np.testing.assert_allclose(e.force_change_pct, [-20.0, -25.0])
    assert e.classes_kept == 1
    assert e.xenopus_power_change_pct == pytest.approx(-20.0)
    assert e.rank_correlation == pytest.approx(1.0)  # the order of the two powers is kept


def test_report_counts_what_the_table_says():
    text = effects.report(_synthetic(), figures=["ext_force_length.png"])
    assert (
        "| Force-length (Thelen 2003) | 0 (1) | 0.9000 (1.2000) | -22.50% [-25.00%, -20.00%] | -20.00% |"
        in text
    )
    assert "Peak MT power is lower in 2 of 2 conditions" in text
    assert "![Force-length (Thelen 2003)](ext_force_length.png)" in text
    assert "Dynamic" not in text  # sets the table lacks are left out, not made up
    assert (
        "1 of 3 runs failed" in text
        and "(force-length: the CE's length reached zero (L_CE / L_opt = 0))" in text
    )
    assert "0.3 g / 2.5 kg/m / 0.025" in text


def test_report_says_how_the_force_length_runs_ended():
    table = _synthetic()
    table["onset_s"] = 0.1
    table["recoil_onset_s"] = 0.1
    table["end_reason"] = ["t_end", "t_end", "t_end", "min_length", "t_end", ""]
    table["ended_at_s"] = [0.6, 0.6, 0.6, 0.25, 0.6, math.nan]
    text = effects.report(table, figures=[])
    assert "1 of 2 runs end where the CE reaches its minimum length, 0.598 L_opt" in text
    assert "They end at t = 0.25 s [0.25, 0.25] s; 1 of 1 after their peak MT force." in text
    table.loc[3, "ended_at_s"] = 0.15  # before its peak force at 0.2 s
    assert "0 of 1 after their peak MT force" in effects.report(table, figures=[])
    # A table without the end columns (force-length not set) says nothing of them.
    assert "minimum length" not in effects.report(_synthetic(), figures=[])


def test_figure_draws_the_pairs_the_study_passes_in():
    table = _synthetic()
    fig = figure.draw(effects.pairs(table, "force_length"), title="Force-length (Thelen 2003)")
    assert fig.get_suptitle().startswith("Force-length (Thelen 2003): ")
    ax_a, ax_b = fig.axes[:2]
    drawn = sorted(tuple(line.get_xydata()[0]) for line in ax_a.get_lines() if line.get_marker() != "None")
    assert drawn == [(0.80, 0.64), (1.20, 0.90)]  # the failed run is not drawn
    changes = sorted(line.get_xydata()[0][1] for line in ax_b.get_lines() if line.get_marker() != "None")
    assert changes == pytest.approx([-25.0, -20.0])


def test_figure_defaults_are_the_catalogs():
    # The figure imports no study; its command line's defaults must be the catalog's.
    assert figure.DEFAULT_PAPER_SET == catalog.PAPER_SET
    assert figure.DEFAULT_INERTIAL_SETS == (catalog.INERTIAL_SET, catalog.INERTIAL_DYNAMIC_SET)
    assert figure.DEFAULT_CITED_AMPLIFICATION == catalog.GALANTIS_WOLEDGE_AMPLIFICATION


def test_the_study_writes_the_committed_figures_and_report_from_the_committed_table(tmp_path):
    (tmp_path / "sweep_mujoco.csv").write_bytes((COMMITTED / "sweep_mujoco.csv").read_bytes())
    assert study.write_report(tmp_path) == (COMMITTED / catalog.REPORT).read_text()
    assert (tmp_path / catalog.REPORT).read_text() == (COMMITTED / catalog.REPORT).read_text()
    drawn = sorted(p.name for p in tmp_path.glob("ext_*.png"))
    assert drawn == sorted(p.name for p in COMMITTED.glob("ext_*.png"))


def test_spearman_by_hand():
    assert effects._spearman(np.array([1.0, 2.0, 3.0]), np.array([3.0, 2.0, 1.0])) == pytest.approx(-1.0)
    assert effects._spearman(np.array([1.0, 3.0, 2.0]), np.array([10.0, 30.0, 20.0])) == pytest.approx(1.0)


def test_jobs_pair_every_extension_with_the_paper_grid():
    todo = catalog.jobs()
    assert [j.run for j in todo] == list(range(len(todo)))
    paper = {j.run: j.params for j in todo if j.set == catalog.PAPER_SET}
    assert len(paper) == 45 and all(p == Params().replace(**_load(p)) for p in paper.values())
    for ext in catalog.EXTENSIONS:
        runs = [j for j in todo if j.set == ext.set]
        assert len(runs) == 45
        for j in runs:
            base = paper[j.base_run]
            assert _load(j.params) == _load(base) or ext.set == "added_mass"  # the same condition...
            assert j.params != base  # ...with the extension on
    static = {j.run: j for j in todo if j.set == catalog.INERTIAL_SET}
    dynamic = [j for j in todo if j.set == catalog.INERTIAL_DYNAMIC_SET]
    assert len(static) == len(dynamic) == len(catalog.INERTIAL_MASSES_KG) * 3
    for j in dynamic:
        twin = static[j.base_run].params
        assert (twin.mass_kg, twin.ema, twin.dynamic_ema, j.params.dynamic_ema) == (
            j.params.mass_kg,
            j.params.ema,
            False,
            True,
        )


def _load(p: Params) -> dict:
    return {"mass_kg": p.mass_kg, "beta_kg_per_m": p.beta_kg_per_m, "ema": p.ema}


def test_timestep_corners_are_taken_per_model():
    paper = [Params(mass_kg=m, ema=e) for m in (1e-3, 1e-2) for e in (0.1, 0.05)]
    assert len(timestep.corners(paper)) == 4  # one box: mass x EMA
    stiff = [p.replace(t_end_s=0.5) for p in paper[:2]]  # another model: its own box
    both = timestep.corners(paper + stiff)
    assert both[:4] == timestep.corners(paper)
    assert both[4:] == timestep.corners(stiff) and len(both) == 6


def test_committed_report_is_what_the_code_writes_from_the_committed_table():
    table = effects.read_table(COMMITTED)
    figures = sorted(p.name for p in COMMITTED.glob("ext_*.png"))
    assert effects.report(table, figures=figures) == (COMMITTED / catalog.REPORT).read_text()
    assert len(table) == len(catalog.jobs())
    # No run fails: with force-length on a contraction ends at the CE's minimum length instead.
    assert (table["status"] == "ok").all()
    ends = table.groupby("set")["end_reason"].agg(set)
    assert ends["force_length"] == {"t_end", "min_length"} and ends["paper"] == {"t_end"}
    assert ends["dynamic_ema"] == {"t_end", "dead_centre"}
    at_min = table[table["end_reason"] == "min_length"]
    assert set(at_min["set"]) == {"force_length"} and (at_min["ended_at_s"] < at_min["t_end_s"]).all()


def test_committed_rows_are_what_the_engine_gives_now():
    """Re-run, at the table's step, the Xenopus condition of every set and each set's best run."""
    table = effects.read_table(COMMITTED)
    todo = {j.run: j for j in catalog.jobs()}
    picks = []
    for _, rows in table.groupby("set", sort=False):
        picks.append(int(rows["amplification"].astype(float).idxmax()))
        at = np.isclose(rows["mass_kg"], 3e-3, rtol=1e-9, atol=0) & np.isclose(
            rows["ema"], 0.1, rtol=1e-9, atol=0
        )
        xenopus = rows[at]
        picks.append(int(xenopus.index[0]))
    rows = table.loc[sorted(set(picks))]
    conditions = [todo[int(r.run)].params for r in rows.itertuples()]
    states = mjstep.simulate(conditions, timestep_s=float(rows["timestep_s"].iloc[0]), warn_unvalidated=False)
    for (_, r), s in zip(rows.iterrows(), states, strict=True):
        if r["status"] != "ok":
            assert domain_error(s) is not None, r["set"]  # fails again, for the same reason
            continue
        m = summarize(derive(s))
        assert m.amplification == pytest.approx(float(r["amplification"]), rel=1e-9), r["set"]
        assert m.peak_mt_power_W == pytest.approx(float(r["peak_mt_power_W"]), rel=1e-9), r["set"]
        assert m.classification == r["classification"]
