"""The paper's quantitative claims, checked against the sweep tables.

Each claim computes its value from a sweep table, so the engine's and the
reference's values come from their own runs. A claim is reproduced when the
model's value is within 5% of the paper's (for a count or a place: equal).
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
    """

    claim: str
    where: str
    paper: float | tuple[float, float] | str
    compute: Callable[[pd.DataFrame], float | tuple[float, float] | str]
    unit: str = ""
    scale: float = 1.0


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


def _largest_effect(t) -> tuple[float, float]:
    return 0.0, float(_sensitivity(t).abs().max().max())


def _beta_effect_low_mass(t) -> float:
    """Change of peak MT power for +10% beta at 0.3 g, beta 2.5e-3, EMA 0.05 (%)."""
    base = _at(t, 0.3, 2.5e-3, 0.05)
    return float(_sensitivity(t).loc[base.run, sweep.SENSITIVITY_SETS["beta_kg_per_m"]])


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
    ),
    Claim(
        "MT power of the paper's lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1)",
        "3.3",
        0.025,
        lambda t: float(_at(t, 0.3, 2.5e-4, 0.1).peak_mt_power_W),
        "mW",
        1e3,
    ),
    Claim(
        "Where the lowest MT power occurs",
        "3.3",
        "0.3 g, beta 0.00025, EMA 0.1",
        lambda t: _place(_grid(t).loc[_grid(t).peak_mt_power_W.idxmin()]),
    ),
    Claim(
        "Highest-load run (30 g, beta 2.5, EMA 0.025): MT power",
        "3.3",
        0.032,
        lambda t: float(_at(t, 30, 2.5, 0.025).peak_mt_power_W),
        "mW",
        1e3,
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
    ),
    Claim(
        "Recoil onset of attenuating runs (later than ~140 ms)",
        "4.3",
        (0.140, np.inf),
        lambda t: _span(_grid(t)[_grid(t).classification == "attenuating"].recoil_onset_s),
        "ms",
        1e3,
    ),
    Claim("Most influential parameter in the sensitivity analysis", "3.5", "ema", _most_influential),
    Claim(
        "Largest absolute effect of a +10% change on peak MT power (within Fig. 7's 14.2% cells)",
        "3.5",
        (0.0, 14.2),
        _largest_effect,
        "%",
    ),
    Claim("+10% beta at 0.3 g, beta 2.5e-3, EMA 0.05 (~+5%)", "3.5", 5.0, _beta_effect_low_mass, "%"),
    Claim(
        "k = 1667 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 1667.0),
        "%",
    ),
    Claim(
        "k = 2500 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 2500.0),
        "%",
    ),
    Claim(
        "k = 5000 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 5000.0),
        "%",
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
        lo, hi = paper[0] * (1 - REL_TOL), paper[1] * (1 + REL_TOL)
        value = value if isinstance(value, tuple) else (value, value)
        inside = lo <= value[0] and value[1] <= hi
        return inside, "inside the paper's range (5% slack)" if inside else "outside the paper's range"
    rel = abs(value - paper) / abs(paper)
    return rel <= REL_TOL, f"{100 * (value / paper - 1):+.1f}% vs paper"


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
