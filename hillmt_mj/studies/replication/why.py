"""The explanations under REPLICATION.md's claims, each computed from the tables."""

from __future__ import annotations

import numpy as np
import pandas as pd

from hillmt_mj.physics import muscle
from hillmt_mj.studies.replication.readings import (
    REL_TOL,
    G,
    _amplifying,
    _at,
    _beta_effect_low_mass,
    _grid,
    _pct,
    _place,
    _sensitivity,
    markdown,
)
from hillmt_mj.sweeps import sweep


def _why_best_beta(t) -> str:
    g = _grid(t)
    sel = g[np.isclose(g.mass_kg, 0.3 * G) & np.isclose(g.ema, 0.025)].sort_values("beta_kg_per_m")
    best = sel.loc[sel.peak_mt_power_W.idxmax()]
    paper = sel[np.isclose(sel.beta_kg_per_m, 2.5e-3)].iloc[0]
    listed = "; ".join(f"{r.beta_kg_per_m:g}: {1e3 * r.peak_mt_power_W:.1f}" for r in sel.itertuples())
    return (
        f"Peak MT power at 0.3 g, EMA 0.025, by beta (kg/m: mW): {listed}. The paper's optimum, beta"
        f" 2.5e-3 (its 10^-2), gives {1e3 * paper.peak_mt_power_W:.1f} mW here,"
        f" {100 * (1 - paper.peak_mt_power_W / best.peak_mt_power_W):.0f}% below the optimum at beta"
        f" {best.beta_kg_per_m:g}. The grid's beta values are a decade apart, so an optimum is a grid"
        " point; ours is one decade above the paper's."
    )


def _why_lowest(t) -> str:
    run = _at(t, 0.3, 2.5e-4, 0.1)
    g = _grid(t)
    rank = int((g.peak_mt_power_W < run.peak_mt_power_W).sum()) + 1
    low = g.loc[g.peak_mt_power_W.idxmin()]
    k = float(run.stiffness_N_per_m)
    force_paper = float(np.sqrt(2.0 * k * 0.16e-3))
    return (
        f"The paper's lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1; its Figs. 4 and 5A) gives"
        f" {1e3 * run.peak_mt_power_W:.1f} mW here, rank {rank} from the bottom of the 45; the lowest here"
        f" is {_place(low)} ({1e3 * low.peak_mt_power_W:.1f} mW), the run the paper calls the highest"
        f" loading and puts at 32 mW. At the paper's lowest run the CE work,"
        f" {1e3 * run.ce_work_J:.3f} mJ, is {_pct(run.ce_work_J, 1.06e-3)} from the paper's 1.06 mJ, but"
        f" the peak elastic energy F^2/2k is {1e3 * run.peak_elastic_energy_J:.3f} mJ against 0.16 mJ:"
        f" 0.16 mJ at k = {k:g} N/m needs a peak MT force of {force_paper:.2f} N, and this run's peak"
        f" force is {run.peak_force_N:.2f} N."
    )


def _why_highest_load(t) -> str:
    run = _at(t, 30, 2.5, 0.025)
    share = 100.0 * run.peak_elastic_energy_J / run.ce_work_J
    return (
        f"At the highest-load run (30 g, beta 2.5, EMA 0.025) the stored energy,"
        f" {1e3 * run.peak_elastic_energy_J:.2f} mJ ({_pct(run.peak_elastic_energy_J, 12e-3)} vs 12.0 mJ),"
        f" and its share of CE work, {share:.1f}% ({_pct(share, 86.0)} vs ~86%), match the paper; the"
        f" peak MT power, {1e3 * run.peak_mt_power_W:.2f} mW, is {_pct(run.peak_mt_power_W, 32e-3)} from"
        " the paper's 32 mW, just beyond 5%."
    )


def _why_beta_effect(t) -> str:
    g = _grid(t)
    sel = g[np.isclose(g.mass_kg, 0.3 * G) & np.isclose(g.ema, 0.05)].sort_values("beta_kg_per_m")
    effect = _sensitivity(t)[sweep.SENSITIVITY_SETS["beta_kg_per_m"]]
    listed = "; ".join(f"{r.beta_kg_per_m:g}: {effect[r.run]:+.2f}%" for r in sel.itertuples())
    value = _beta_effect_low_mass(t)
    return (
        f"+10% beta at 0.3 g, EMA 0.05 changes peak MT power by (beta kg/m: change) {listed}. The"
        f" paper's exception to the rule that more drag lowers power holds in sign; its size,"
        f" {value:+.2f}%, is {_pct(value, 5.0)} from the paper's ~5%, which the paper gives to one"
        " significant figure."
    )


def _stiffness_effects(t: pd.DataFrame) -> pd.DataFrame:
    """Change of peak MT power with k over the grid: of its largest value, and per point."""
    grid = _grid(t).set_index("run").peak_mt_power_W
    rows = []
    for k in sweep.OTHER_STIFFNESSES_N_PER_M:
        s = sweep.ok_rows(t[(t["set"] == "stiffness") & np.isclose(t.stiffness_N_per_m, k)])
        per_point = 100.0 * (s.peak_mt_power_W.to_numpy() / grid.reindex(s.base_run).to_numpy() - 1.0)
        rows.append(
            {
                "k (N/m)": f"{k:g}",
                "largest peak MT power (%)": f"{100.0 * (s.peak_mt_power_W.max() / grid.max() - 1.0):+.2f}",
                "median over the 45 points (%)": f"{np.median(per_point):+.2f}",
                "range over the 45 points (%)": f"{per_point.min():+.1f} to {per_point.max():+.1f}",
            }
        )
    return pd.DataFrame(rows)


def _why_stiffness(t) -> str:
    return "\n".join(
        [
            "Section 4.4 says the other stiffnesses 'only caused small (~1%) decreases in peak power",
            "values observed over the parameter space'. Neither reading holds: the grid's largest power",
            "falls by more than 1%, and over the grid's points the change spreads both ways:",
            "",
            markdown(_stiffness_effects(t)),
        ]
    )


def _onset_list(rows: pd.DataFrame) -> str:
    return "; ".join(f"{_place(r)}: {1e3 * r.recoil_onset_s:.1f} ms" for _, r in rows.iterrows())


def _why_onset_amplifying(t) -> str:
    a = _amplifying(t).sort_values("recoil_onset_s")
    late = a[a.recoil_onset_s > 0.100]
    return (
        "Recoil onset is the time of peak MT force after excitation onset: the SEE's length is F/k, so it"
        f" starts to shorten exactly then. Amplifying runs: {_onset_list(a)}. {len(a) - len(late)} of"
        f" {len(a)} recoil inside 80-100 ms; {_onset_list(late)} recoil up to"
        f" {1e3 * (late.recoil_onset_s.max() - 0.100):.1f} ms after the window, which the paper reads off"
        " its Fig. 8C ('between 0.18 and 0.2 s')."
    )


def _why_onset_attenuating(t) -> str:
    g = _grid(t)
    a = g[g.classification == "attenuating"].sort_values("recoil_onset_s")
    early = a[a.recoil_onset_s < 0.140]
    return (
        f"{len(early)} of {len(a)} attenuating runs recoil before 140 ms: {_onset_list(early)}. The paper"
        " writes the bound as '> ~140 ms'; the rule for a bound allows no slack."
    )


def _why_ce_speed(t) -> str:
    a = _amplifying(t).sort_values("ce_shortening_at_peak_ce_power_per_v_max")
    limit_W, x = muscle.ce_power_limit(f_max_N=a.f_max_N.iloc[0], v_max_m_per_s=a.v_max_m_per_s.iloc[0])
    listed = "; ".join(
        f"{_place(r)}: {r.ce_shortening_at_peak_ce_power_per_v_max:.3f} V_max,"
        f" {100 * r.peak_ce_power_W / limit_W:.1f}% of the limit"
        for _, r in a.iterrows()
    )
    off = a[(a.ce_shortening_at_peak_ce_power_per_v_max - 1 / 3).abs() > REL_TOL / 3]
    far = off.ce_shortening_at_peak_ce_power_per_v_max
    return (
        f"The force-velocity law (Eq. 7) puts the CE power limit at (sqrt(5) - 1)/4 = {x:.3f} V_max,"
        f" which the paper rounds to ~1/3. At peak CE power the amplifying runs shorten at: {listed}."
        f" The power-velocity curve is flat near its top: the runs at {far.min():.3f}-{far.max():.3f}"
        " V_max reach as much CE power as those near 1/3 V_max."
    )
