"""Reading the paper's quantities off a sweep table: grid lookups and the helpers the claims use."""

from __future__ import annotations

import numpy as np
import pandas as pd

from hillmt_mj.physics import muscle
from hillmt_mj.sweeps import sweep

REL_TOL = 0.05
G = 1e-3  # kg per gram


def _grid(t: pd.DataFrame) -> pd.DataFrame:
    return sweep.ok_rows(t[t["set"] == "grid"])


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
    s = sweep.ok_rows(t[(t["set"] == "stiffness") & np.isclose(t.stiffness_N_per_m, k)])
    return 100.0 * (s.peak_mt_power_W.max() / grid_max - 1.0)


def _sensitivity(t) -> pd.DataFrame:
    s = sweep.ok_rows(t[t["set"].str.startswith("sensitivity_")])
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
