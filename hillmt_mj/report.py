"""The paper's quantitative claims, checked against the sweep tables.

Each claim computes its value from a sweep table, so the engine's and the
reference's values come from their own runs. The verdicts need no slack:

- a value the paper states ("about X", "~X" or plain X): the model's value is
  within 5% of X;
- a range or a bound ("3 to 5 mJ", "more than 20-fold"): every model value is
  inside it, bounds included, with no slack;
- a place or a name: equal.

A claim may carry `why`, which writes the evidence for a miss from the
engine's table; REPLICATION.md prints it for every claim not reproduced.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import pandas as pd

from hillmt_mj import muscle, sweep

REL_TOL = 0.05
G = 1e-3  # kg per gram


@dataclasses.dataclass(frozen=True)
class Claim:
    """One claim of the paper.

    Attributes:
        claim: what the paper says, in words.
        where: the paper's section.
        paper: the paper's value (float), its range (lo, hi), or its exact
            expectation (str).
        compute: table -> the model's value (float, (min, max) or str).
        unit: display unit; values are scaled by `scale` for display.
        scale: multiply SI values by this to display them.
        why: engine table -> markdown evidence of why the claim is missed;
            claims sharing one `why` share one explanation.
    """

    claim: str
    where: str
    paper: float | tuple[float, float] | str
    compute: Callable[[pd.DataFrame], float | tuple[float, float] | str]
    unit: str = ""
    scale: float = 1.0
    why: Callable[[pd.DataFrame], str] | None = None


def _grid(t: pd.DataFrame) -> pd.DataFrame:
    return t[(t["set"] == "grid") & (t["status"] == "ok")]


def _at(t, m_g, beta, ema) -> pd.Series:
    g = _grid(t)
    sel = g[np.isclose(g.mass_kg, m_g * G) & np.isclose(g.beta_kg_per_m, beta) & np.isclose(g.ema, ema)]
    return sel.iloc[0]


def _place(row) -> str:
    return f"{row.mass_kg / G:g} g, beta {row.beta_kg_per_m:g}, EMA {row.ema:g}"


def _limit(t) -> float:
    row = _grid(t).iloc[0]
    return muscle.ce_power_limit(f_max_N=row.f_max_N, v_max_m_per_s=row.v_max_m_per_s)[0]


def _best_beta(t, m_g, ema) -> float:
    g = _grid(t)
    g = g[np.isclose(g.mass_kg, m_g * G) & np.isclose(g.ema, ema)]
    return float(g.loc[g.peak_mt_power_W.idxmax(), "beta_kg_per_m"])


def _max_at(t, m_g, ema) -> float:
    g = _grid(t)
    return float(g[np.isclose(g.mass_kg, m_g * G) & np.isclose(g.ema, ema)].peak_mt_power_W.max())


def _span(values: pd.Series) -> tuple[float, float]:
    return float(values.min()), float(values.max())


def _amplifying(t) -> pd.DataFrame:
    g = _grid(t)
    return g[g.classification == "amplifying"]


def _stiffness_change(t, k) -> float:
    """Change of the grid's largest peak MT power when k is raised to `k` (%)."""
    grid_max = _grid(t).peak_mt_power_W.max()
    s = t[(t["set"] == "stiffness") & np.isclose(t.stiffness_N_per_m, k) & (t.status == "ok")]
    return 100.0 * (s.peak_mt_power_W.max() / grid_max - 1.0)


def _sensitivity(t) -> pd.DataFrame:
    s = t[t["set"].str.startswith("sensitivity_") & (t.status == "ok")]
    return s.pivot(index="base_run", columns="set", values="mt_power_change_pct")


def _most_influential(t) -> str:
    wins = _sensitivity(t).abs().idxmax(axis=1).value_counts()
    return wins.index[0].removeprefix("sensitivity_")


def largest_effect_pct(t) -> float:
    """The largest |change| of peak MT power over the 135 sensitivity runs (%)."""
    return float(_sensitivity(t).abs().max().max())


def _beta_effect_low_mass(t) -> float:
    """Change of peak MT power for +10% beta at 0.3 g, beta 2.5e-3, EMA 0.05 (%)."""
    base = _at(t, 0.3, 2.5e-3, 0.05)
    return float(_sensitivity(t).loc[base.run, sweep.SENSITIVITY_SETS["beta_kg_per_m"]])


def markdown(frame: pd.DataFrame) -> str:
    """A data frame as a markdown table."""
    cols = list(frame.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(str(row[c]) for c in cols) + " |")
    return "\n".join(lines)


def _pct(value: float, paper: float) -> str:
    return f"{100 * (value / paper - 1):+.1f}%"


def _attenuation_pct(t) -> float:
    """1 - peak MT power / CE power limit at 0.3 g, beta 2.5, EMA 0.025 (%), as ~19% is amplification - 1."""
    return 100.0 * (1.0 - float(_at(t, 0.3, 2.5, 0.025).amplification))


def _ce_speed_amplifying(t) -> tuple[float, float]:
    return _span(_amplifying(t).ce_shortening_at_peak_ce_power_per_v_max)


def _ema_wins(t) -> float:
    """Grid points where +10% EMA moves peak MT power most of the three (of 45)."""
    wins = _sensitivity(t).abs().idxmax(axis=1)
    return float((wins == sweep.SENSITIVITY_SETS["ema"]).sum())


def _beta_lowers(t) -> float:
    """Grid points where +10% beta lowers peak MT power (of 45)."""
    return float((_sensitivity(t)[sweep.SENSITIVITY_SETS["beta_kg_per_m"]] < 0).sum())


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
        s = t[(t["set"] == "stiffness") & np.isclose(t.stiffness_N_per_m, k) & (t.status == "ok")]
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


CLAIMS = (
    Claim("CE power limit, max of F_max v f(v)", "2.1", 0.1719, _limit, "mW", 1e3),
    Claim("Runs that amplify power (of 45)", "3.4", 6.0, lambda t: float(len(_amplifying(t)))),
    Claim(
        "Largest amplification",
        "4.1",
        1.19,
        lambda t: float(_grid(t).amplification.max()),
    ),
    Claim(
        "Where the largest amplification occurs",
        "4.1",
        "30 g, beta 0.00025, EMA 0.1",
        lambda t: _place(_grid(t).loc[_grid(t).amplification.idxmax()]),
    ),
    Claim("Largest MT power at 3 g, EMA 0.025", "3.2", 0.199, lambda t: _max_at(t, 3, 0.025), "mW", 1e3),
    Claim("Largest MT power at 3 g, EMA 0.05", "3.2", 0.167, lambda t: _max_at(t, 3, 0.05), "mW", 1e3),
    Claim("Largest MT power at 3 g, EMA 0.1", "3.2", 0.148, lambda t: _max_at(t, 3, 0.1), "mW", 1e3),
    Claim(
        "Largest MT power at 0.3 g, any EMA (~150 mW)",
        "3.2",
        0.150,
        lambda t: float(_grid(t)[np.isclose(_grid(t).mass_kg, 0.3 * G)].peak_mt_power_W.max()),
        "mW",
        1e3,
    ),
    Claim(
        "Best beta at 0.3 g, EMA 0.025 (paper: 10^-2)",
        "3.2",
        2.5e-3,
        lambda t: _best_beta(t, 0.3, 0.025),
        "kg/m",
        why=_why_best_beta,
    ),
    Claim(
        "Best beta at 0.3 g, EMA 0.05 (paper: 10^-1)",
        "3.2",
        2.5e-2,
        lambda t: _best_beta(t, 0.3, 0.05),
        "kg/m",
    ),
    Claim("Best beta at 0.3 g, EMA 0.1 (paper: 1)", "3.2", 0.25, lambda t: _best_beta(t, 0.3, 0.1), "kg/m"),
    Claim(
        "Rise of MT power from beta 2.5e-3 to 2.5e-2 at 0.3 g, EMA 0.05",
        "3.5",
        120.0,
        lambda t: (
            100.0
            * (_at(t, 0.3, 2.5e-2, 0.05).peak_mt_power_W / _at(t, 0.3, 2.5e-3, 0.05).peak_mt_power_W - 1.0)
        ),
        "%",
    ),
    Claim(
        "Lowest MT power",
        "3.3",
        0.025,
        lambda t: float(_grid(t).peak_mt_power_W.min()),
        "mW",
        1e3,
        why=_why_lowest,
    ),
    Claim(
        "MT power of the paper's lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1)",
        "3.3",
        0.025,
        lambda t: float(_at(t, 0.3, 2.5e-4, 0.1).peak_mt_power_W),
        "mW",
        1e3,
        why=_why_lowest,
    ),
    Claim(
        "Where the lowest MT power occurs",
        "3.3",
        "0.3 g, beta 0.00025, EMA 0.1",
        lambda t: _place(_grid(t).loc[_grid(t).peak_mt_power_W.idxmin()]),
        why=_why_lowest,
    ),
    Claim(
        "Highest-load run (30 g, beta 2.5, EMA 0.025): MT power",
        "3.3",
        0.032,
        lambda t: float(_at(t, 30, 2.5, 0.025).peak_mt_power_W),
        "mW",
        1e3,
        why=_why_highest_load,
    ),
    Claim(
        "Highest-load run: peak elastic energy",
        "3.3",
        0.0120,
        lambda t: float(_at(t, 30, 2.5, 0.025).peak_elastic_energy_J),
        "mJ",
        1e3,
    ),
    Claim(
        "Highest-load run: share of CE work stored",
        "3.3",
        86.0,
        lambda t: (
            100.0 * float(_at(t, 30, 2.5, 0.025).peak_elastic_energy_J / _at(t, 30, 2.5, 0.025).ce_work_J)
        ),
        "%",
    ),
    Claim(
        "0.3 g, EMA 0.1, beta 2.5e-4: CE work",
        "3.3",
        1.06e-3,
        lambda t: float(_at(t, 0.3, 2.5e-4, 0.1).ce_work_J),
        "mJ",
        1e3,
    ),
    Claim(
        "0.3 g, EMA 0.1, beta 2.5e-4: peak elastic energy",
        "3.3",
        0.16e-3,
        lambda t: float(_at(t, 0.3, 2.5e-4, 0.1).peak_elastic_energy_J),
        "mJ",
        1e3,
        why=_why_lowest,
    ),
    Claim(
        "Drop of MT power at 30 g from beta 0.25 to 2.5, smallest over EMA (~30%)",
        "3.2",
        30.0,
        lambda t: min(
            100.0 * (1 - _at(t, 30, 2.5, e).peak_mt_power_W / _at(t, 30, 0.25, e).peak_mt_power_W)
            for e in (0.1, 0.05, 0.025)
        ),
        "%",
    ),
    Claim(
        "Drop of MT power at 30 g from beta 0.25 to 2.5, largest over EMA (~50%)",
        "3.2",
        50.0,
        lambda t: max(
            100.0 * (1 - _at(t, 30, 2.5, e).peak_mt_power_W / _at(t, 30, 0.25, e).peak_mt_power_W)
            for e in (0.1, 0.05, 0.025)
        ),
        "%",
    ),
    Claim(
        "Inertial/drag force ratio, Fig. 6A run (more than 20-fold)",
        "3.4",
        (20.0, np.inf),
        lambda t: float(_at(t, 3, 2.5e-4, 0.05).inertial_drag_ratio),
    ),
    Claim(
        "Inertial/drag force ratio, Fig. 6B run (~23)",
        "3.4",
        23.0,
        lambda t: float(_at(t, 3, 2.5e-4, 0.025).inertial_drag_ratio),
    ),
    Claim(
        "Inertial/drag ratio of every amplifying run (at least ~1.5)",
        "4.3",
        (1.5, np.inf),
        lambda t: _span(_amplifying(t).inertial_drag_ratio),
    ),
    Claim(
        "Elastic energy of amplifying runs (3 to 5 mJ)",
        "4.2",
        (3e-3, 5e-3),
        lambda t: _span(_amplifying(t).peak_elastic_energy_J),
        "mJ",
        1e3,
    ),
    Claim(
        "Recoil onset of amplifying runs (80 to 100 ms)",
        "4.3",
        (0.080, 0.100),
        lambda t: _span(_amplifying(t).recoil_onset_s),
        "ms",
        1e3,
        why=_why_onset_amplifying,
    ),
    Claim(
        "Recoil onset of attenuating runs (later than ~140 ms)",
        "4.3",
        (0.140, np.inf),
        lambda t: _span(_grid(t)[_grid(t).classification == "attenuating"].recoil_onset_s),
        "ms",
        1e3,
        why=_why_onset_attenuating,
    ),
    Claim(
        "Attenuation at the lowest mass and EMA, highest beta (0.3 g, beta 2.5, EMA 0.025):"
        " 1 - peak MT power / CE power limit (~80%)",
        "abstract, 4.1",
        80.0,
        _attenuation_pct,
        "%",
    ),
    Claim(
        "CE shortening velocity at peak CE power, every amplifying run (~1/3 V_max)",
        "abstract, 4.3",
        1.0 / 3.0,
        _ce_speed_amplifying,
        "V_max",
        why=_why_ce_speed,
    ),
    Claim("Most influential parameter in the sensitivity analysis", "3.5", "ema", _most_influential),
    Claim(
        "Grid points where +10% EMA moves peak MT power most (Fig. 7: 'for most of the parameter space')",
        "3.5",
        (23.0, 45.0),
        _ema_wins,
    ),
    Claim(
        "Grid points where +10% beta lowers peak MT power ('for most points')",
        "3.5",
        (23.0, 45.0),
        _beta_lowers,
    ),
    Claim(
        "+10% beta at 0.3 g, beta 2.5e-3, EMA 0.05 (~+5%)",
        "3.5",
        5.0,
        _beta_effect_low_mass,
        "%",
        why=_why_beta_effect,
    ),
    Claim(
        "k = 1667 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 1667.0),
        "%",
        why=_why_stiffness,
    ),
    Claim(
        "k = 2500 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 2500.0),
        "%",
        why=_why_stiffness,
    ),
    Claim(
        "k = 5000 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 5000.0),
        "%",
        why=_why_stiffness,
    ),
)


def _fmt(value, claim: Claim) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, tuple):
        lo, hi = (_fmt(v, claim) if np.isfinite(v) else "" for v in value)
        return f"{lo} to {hi}" if hi else f">= {lo}"
    return f"{value * claim.scale:.4g}"


def _verdict(paper, value) -> tuple[bool, str]:
    if isinstance(paper, str):
        return value == paper, "same" if value == paper else "differs"
    if isinstance(paper, tuple):
        lo, hi = paper
        value = value if isinstance(value, tuple) else (value, value)
        inside = lo <= value[0] and value[1] <= hi
        return inside, "inside the paper's range" if inside else "outside the paper's range"
    if isinstance(value, tuple):  # every value of a set of runs must be about the paper's
        lo, hi = (100 * (v / paper - 1) for v in value)
        ok = max(abs(v - paper) for v in value) / abs(paper) <= REL_TOL
        return ok, f"{lo:+.1f}% to {hi:+.1f}% vs paper ({'within' if ok else 'beyond'} 5%)"
    rel = abs(value - paper) / abs(paper)
    ok = rel <= REL_TOL
    return ok, f"{100 * (value / paper - 1):+.1f}% vs paper ({'within' if ok else 'beyond'} 5%)"


def evaluate(engine_table: pd.DataFrame, reference_table: pd.DataFrame) -> pd.DataFrame:
    """One row per claim: paper, engine, reference, their difference, verdict."""
    rows = []
    for c in CLAIMS:
        e, r = c.compute(engine_table), c.compute(reference_table)
        ok, how = _verdict(c.paper, e)
        if isinstance(e, str):
            diff = "same" if e == r else "differs"
        elif isinstance(e, tuple):
            diff = ", ".join(f"{(a - b) * c.scale:.2g}" for a, b in zip(e, r, strict=True))
        else:
            diff = f"{(e - r) * c.scale:.2g}" + (f" ({100 * (e / r - 1):+.3f}%)" if r else "")
        rows.append(
            {
                "claim": c.claim,
                "section": c.where,
                "unit": c.unit,
                "paper": _fmt(c.paper, c),
                "engine": _fmt(e, c),
                "reference": _fmt(r, c),
                "engine - reference": diff,
                "reproduced": ok,
                "how": how,
                "engine_value": e,
                "reference_value": r,
            }
        )
    return pd.DataFrame(rows)


def explanations(engine_table: pd.DataFrame, claims: pd.DataFrame) -> list[str]:
    """Markdown for each claim not reproduced: its evidence, one paragraph per shared `why`.

    Args:
        engine_table: the engine's sweep table, from which the evidence is computed.
        claims: `evaluate`'s frame, in CLAIMS order.
    """
    groups: dict = {}
    for claim, ok in zip(CLAIMS, claims["reproduced"], strict=True):
        if not ok:
            groups.setdefault(claim.why, []).append(claim.claim)
    parts = []
    for why, names in groups.items():
        parts += ["### " + "; ".join(names), ""]
        parts += [why(engine_table) if why else "No explanation found.", ""]
    return parts
