"""The paper's quantitative claims, checked against the sweep tables.

Each claim computes its value from a sweep table, so the engine's and the
reference's values come from their own runs. The verdicts need no slack:

- a value the paper states ("about X", "~X" or plain X): the model's value is
  within 5% of X, or, for "~X", within half a unit of the last digit the
  paper gives, whichever is wider ("~5%": 4.5 to 5.5; `Claim.digit`);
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

from hillmt_mj.studies.replication.readings import (
    REL_TOL,
    G,
    _amplifying,
    _at,
    _attenuation_pct,
    _best_beta,
    _beta_effect_low_mass,
    _beta_lowers,
    _ce_speed_amplifying,
    _ema_wins,
    _grid,
    _limit,
    _max_at,
    _most_influential,
    _place,
    _span,
    _stiffness_change,
)
from hillmt_mj.studies.replication.why import (
    _why_best_beta,
    _why_beta_effect,
    _why_ce_speed,
    _why_highest_load,
    _why_lowest,
    _why_onset_amplifying,
    _why_onset_attenuating,
    _why_stiffness,
)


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
        digit: for a value the paper gives as "~X", the unit of the last
            digit it gives, in display units ("~5%": 1); half of it widens
            the 5% tolerance where that is wider. None: 5% alone.
    """

    claim: str
    where: str
    paper: float | tuple[float, float] | str
    compute: Callable[[pd.DataFrame], float | tuple[float, float] | str]
    unit: str = ""
    scale: float = 1.0
    why: Callable[[pd.DataFrame], str] | None = None
    digit: float | None = None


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
        digit=1.0,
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
        digit=1.0,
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
        digit=1.0,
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
        digit=1.0,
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
        digit=1.0,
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
        digit=1.0,
    ),
    Claim(
        "k = 1667 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 1667.0),
        "%",
        why=_why_stiffness,
        digit=1.0,
    ),
    Claim(
        "k = 2500 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 2500.0),
        "%",
        why=_why_stiffness,
        digit=1.0,
    ),
    Claim(
        "k = 5000 N/m: change of the largest peak MT power (~-1%)",
        "4.4",
        -1.0,
        lambda t: _stiffness_change(t, 5000.0),
        "%",
        why=_why_stiffness,
        digit=1.0,
    ),
)


def _fmt(value, claim: Claim) -> str:
    if isinstance(value, str):
        return value
    if isinstance(value, tuple):
        lo, hi = (_fmt(v, claim) if np.isfinite(v) else "" for v in value)
        return f"{lo} to {hi}" if hi else f">= {lo}"
    return f"{value * claim.scale:.4g}"


def _within(value: float, paper: float, half_digit: float, scale: float) -> tuple[bool, str]:
    """Whether value is about paper (5%, or half_digit where wider), and the rule's words."""
    if half_digit > REL_TOL * abs(paper):
        return abs(value - paper) <= half_digit, f"half the paper's last digit, +-{half_digit * scale:g}"
    return abs(value - paper) <= REL_TOL * abs(paper), "5%"


def _verdict(paper, value, *, half_digit: float = 0.0, scale: float = 1.0) -> tuple[bool, str]:
    """Whether a model value reproduces the paper's, and how it compares.

    Args:
        paper, value: as `Claim.paper` and what its `compute` gives (SI).
        half_digit: half a unit of the paper's last digit for a "~X" (SI);
            0: the 5% rule alone.
        scale: SI to display units, for the words.
    """
    if isinstance(paper, str):
        return value == paper, "same" if value == paper else "differs"
    if isinstance(paper, tuple):
        lo, hi = paper
        value = value if isinstance(value, tuple) else (value, value)
        inside = lo <= value[0] and value[1] <= hi
        return inside, "inside the paper's range" if inside else "outside the paper's range"
    if isinstance(value, tuple):  # every value of a set of runs must be about the paper's
        lo, hi = (100 * (v / paper - 1) for v in value)
        far = max(value, key=lambda v: abs(v - paper))
        ok, rule = _within(far, paper, half_digit, scale)
        return ok, f"{lo:+.1f}% to {hi:+.1f}% vs paper ({'within' if ok else 'beyond'} {rule})"
    ok, rule = _within(value, paper, half_digit, scale)
    return ok, f"{100 * (value / paper - 1):+.1f}% vs paper ({'within' if ok else 'beyond'} {rule})"


def _half_digit(claim: Claim) -> float:
    """Half a unit of the last digit of the paper's "~X" (SI); 0 where the claim has none."""
    return 0.0 if claim.digit is None else claim.digit / (2.0 * claim.scale)


def evaluate(engine_table: pd.DataFrame, reference_table: pd.DataFrame) -> pd.DataFrame:
    """One row per claim: paper, engine, reference, their difference, verdict."""
    rows = []
    for c in CLAIMS:
        e, r = c.compute(engine_table), c.compute(reference_table)
        ok, how = _verdict(c.paper, e, half_digit=_half_digit(c), scale=c.scale)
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
