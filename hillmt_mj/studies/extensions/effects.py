"""The extension study's report: each extension's effect on the paper grid, from the saved table."""

from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np
import pandas as pd

from hillmt_mj.params import Params
from hillmt_mj.physics import load
from hillmt_mj.sim.states import MIN_LENGTH_RATIO
from hillmt_mj.studies import generated
from hillmt_mj.studies.extensions.catalog import (
    EXTENSIONS,
    GALANTIS_WOLEDGE_AMPLIFICATION,
    INERTIAL_DYNAMIC_SET,
    INERTIAL_ONLY_BETA_KG_PER_M,
    INERTIAL_SET,
    PAPER_SET,
)
from hillmt_mj.sweeps import sweep
from hillmt_mj.sweeps.folder import SweepFolder


def read_table(folder: str | pathlib.Path) -> pd.DataFrame:
    """The study's saved table."""
    return SweepFolder(pathlib.Path(folder)).read_table("mujoco")


# ---------------------------------------------------------------------------------------------
# What the table says.


@dataclasses.dataclass(frozen=True, kw_only=True)
class Effect:
    """One extension's runs set against the paper grid's, condition by condition.

    Attributes:
        runs, failed: its runs, and those that failed (either it or its paper run).
        amplifying, paper_amplifying: amplifying runs among the pairs, with and without it.
        largest, paper_largest: the largest amplification, with and without it, and where.
        power_change_pct: per pair, 100 (P / P_paper - 1) of the peak MT power (%).
        force_change_pct: the same of the peak MT force (%).
        classes_kept: pairs whose classification is the paper run's.
        rank_correlation: Spearman's rank correlation of peak MT power over the pairs.
        xenopus_power_change_pct: the change at the Xenopus condition (3 g, 0.25 kg/m, EMA 0.1).
    """

    runs: int
    failed: int
    amplifying: int
    paper_amplifying: int
    largest: tuple[float, str]
    paper_largest: tuple[float, str]
    power_change_pct: np.ndarray
    force_change_pct: np.ndarray
    classes_kept: int
    rank_correlation: float
    xenopus_power_change_pct: float


def _where(row) -> str:
    return f"m = {row.mass_kg * 1e3:.4g} g, β = {row.beta_kg_per_m:.4g} kg/m, EMA = {row.ema:g}"


def pairs(table: pd.DataFrame, name: str) -> pd.DataFrame:
    """The set's successful runs joined to their paper runs (columns suffixed _paper)."""
    paper = sweep.ok_rows(table[table["set"] == PAPER_SET]).add_suffix("_paper")
    rows = sweep.ok_rows(table[table["set"] == name])
    return rows.merge(paper, left_on="base_run", right_on="run_paper", how="inner")


def effect(table: pd.DataFrame, name: str) -> Effect:
    """What the set `name` changes against the paper grid."""
    rows = table[table["set"] == name]
    both = pairs(table, name)
    power = both["peak_mt_power_W"].astype(float).to_numpy()
    power_paper = both["peak_mt_power_W_paper"].astype(float).to_numpy()
    force = both["peak_force_N"].astype(float).to_numpy()
    force_paper = both["peak_force_N_paper"].astype(float).to_numpy()

    def best(column):
        row = both.loc[both[column].astype(float).idxmax()]
        return float(row[column]), _where(row)

    xenopus = both[
        np.isclose(both["mass_kg"], 3e-3)
        & np.isclose(both["beta_kg_per_m_paper"], 0.25)
        & np.isclose(both["ema"], 0.1)
    ]
    return Effect(
        runs=len(rows),
        failed=len(rows) - len(both),
        amplifying=int((both["classification"] == "amplifying").sum()),
        paper_amplifying=int((both["classification_paper"] == "amplifying").sum()),
        largest=best("amplification"),
        paper_largest=(
            float(both["amplification_paper"].astype(float).max()),
            _where(both.loc[both["amplification_paper"].astype(float).idxmax()]),
        ),
        power_change_pct=100.0 * (power / power_paper - 1.0),
        force_change_pct=100.0 * (force / force_paper - 1.0),
        classes_kept=int((both["classification"] == both["classification_paper"]).sum()),
        rank_correlation=_spearman(power, power_paper),
        xenopus_power_change_pct=(
            float(
                100.0 * (xenopus["peak_mt_power_W"].iloc[0] / xenopus["peak_mt_power_W_paper"].iloc[0] - 1.0)
            )
            if len(xenopus)
            else math.nan
        ),
    )


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation (no ties expected in continuous powers)."""
    if len(x) < 2:
        return math.nan
    rx, ry = (np.argsort(np.argsort(v)).astype(float) for v in (x, y))
    return float(np.corrcoef(rx, ry)[0, 1])


def _pct(values: np.ndarray) -> str:
    if values.size == 0:
        return "no pairs"
    return f"{np.median(values):+.2f}% [{values.min():+.2f}%, {values.max():+.2f}%]"


def _count(mask) -> str:
    mask = np.asarray(mask, dtype=bool)
    return f"{int(mask.sum())} of {mask.size}"


def _findings(name: str, e: Effect, both: pd.DataFrame) -> list[str]:
    """What the model says about the paper's expectation for one set, in sentences."""
    power, force = e.power_change_pct, e.force_change_pct
    if name == "force_length":
        return [
            f"Peak MT power is lower in {_count(power < 0)} conditions and peak force in"
            f" {_count(force < 0)}. The trends: {e.classes_kept} of {len(power)} conditions keep their"
            f" classification, and peak MT power ranks the conditions with Spearman ρ ="
            f" {e.rank_correlation:.3f} against the paper grid's.",
            "",
            *_ends(both),
        ]
    if name == "dynamic_ema":
        attenuating = both["classification_paper"] == "attenuating"
        rescued = attenuating & (both["classification"] != "attenuating")
        return [
            f"{e.amplifying} conditions amplify against the paper grid's {e.paper_amplifying}; the largest"
            f" amplification is {e.largest[0]:.4f} ({e.largest[1]}) against {e.paper_largest[0]:.4f}."
            f" Peak MT power rises in {_count(power > 0)} conditions. Of the {int(attenuating.sum())}"
            f" conditions that attenuate with a static EMA, {int(rescued.sum())} no longer do. For"
            " 'no predicted limit', see the inertial-only section below.",
            "",
            *_dead_centre(),
        ]
    if name.startswith("shortening_deactivation"):
        return [f"Peak MT power rises in {_count(power > 0)} conditions and falls in {_count(power < 0)}."]
    if name == "added_mass":
        added = _column(both, "added_mass_coefficient") * _column(both, "fluid_density_kg_per_m3")
        added = added * _column(both, "foot_volume_m3")
        ratio = (added / both["mass_kg"].astype(float)).to_numpy()
        return [
            f"The plate's added mass ranges {added.min() * 1e3:.3g}-{added.max() * 1e3:.3g} g over the"
            f" grid's β, that is {ratio.min():.3g}-{ratio.max():.3g} times the plate's mass m."
            f" {e.classes_kept} of {len(power)} conditions keep their classification; peak MT power changes"
            f" by more than 1% in {_count(np.abs(power) > 1.0)}. Added mass enters as virtual mass, so each"
            " run is the paper model at mass m + C_a ρ V_foot: whether it 'only shifts the mass' by a"
            " negligible offset is whether these numbers are small.",
        ]
    if name.startswith("stiffness_"):
        return [
            f"Peak MT power falls in {_count(power < 0)} conditions; the median change is"
            f" {np.median(power):+.2f}% (the paper: a ∼1% decrease). {e.classes_kept} of {len(power)}"
            " conditions keep their classification.",
        ]
    return []


def _column(rows: pd.DataFrame, name: str) -> pd.Series:
    """A parameter's column; the default where the table leaves it out (a sweep writes only those it sets)."""
    if name in rows:
        return rows[name].astype(float)
    return pd.Series(float(getattr(Params(), name)), index=rows.index)


def _failures(table: pd.DataFrame, name: str) -> list[str]:
    """The set's failed runs: how many, why, and where; none when every run succeeded."""
    rows = table[(table["set"] == name) & (table["status"].astype(str) != "ok")]
    if rows.empty:
        return []
    reasons = sorted({str(e).split(" at t = ")[0] for e in rows["error"]})
    where = ", ".join(
        f"{r.mass_kg * 1e3:g} g / {r.beta_kg_per_m:g} kg/m / {r.ema:g}" for r in rows.itertuples()
    )
    return [
        "",
        f"{len(rows)} of {(table['set'] == name).sum()} runs failed and are left out of every number above"
        f" ({'; '.join(reasons)}). They are (mass / β / EMA): {where}.",
    ]


def _ends(both: pd.DataFrame) -> list[str]:
    """How the set's runs ended (`states.within_run`): at t_end or at the CE's minimum length, and when."""
    if "end_reason" not in both:
        return []
    at_min = both[both["end_reason"].astype(str) == "min_length"]
    lines = [
        f"{_count(both['end_reason'].astype(str) == 'min_length')} runs end where the CE reaches its minimum"
        f" length, {MIN_LENGTH_RATIO:.3f} L_opt (the sarcomere's active force reaches zero at 1.27 µm against"
        " its 2.0-2.25 µm plateau, Gordon, Huxley & Julian 1966; docs/model.md), and the others at t_end."
        " The paper's massless CE, unloaded behind a coasting plate once the SEE goes slack, would shorten"
        " on at V_max whatever its activation; a muscle cannot, so its contraction ends there and the"
        " metrics are those of the run up to its end.",
    ]
    if len(at_min):
        ended = at_min["ended_at_s"].astype(float).to_numpy()
        peak = (at_min["recoil_onset_s"].astype(float) + at_min["onset_s"].astype(float)).to_numpy()
        lines[0] += (
            f" They end at t = {np.median(ended):.3g} s [{ended.min():.3g}, {ended.max():.3g}] s;"
            f" {_count(ended > peak)} after their peak MT force."
        )
    return lines


def _dead_centre() -> list[str]:
    """The crank's stroke to dead centre, in closed form, and what lies beyond it."""
    p = Params(dynamic_ema=True)
    stroke = load.mt_rest_length_m(p) - (p.origin_distance_m - p.in_lever_m)
    tangent = load.tangent_angle_rad(origin_distance_m=p.origin_distance_m, insertion_radius_m=p.in_lever_m)
    return [
        f"The crank (D = {p.origin_distance_m * 1e3:g} mm, r = {p.in_lever_m * 1e3:g} mm, φ0 ="
        f" {p.insertion_angle_rad:g} rad) has its largest moment arm, r, at φ = {tangent:.3f} rad and reaches"
        f" dead centre (φ = 0, EMA = 0) after {stroke * 1e3:.2f} mm of MT shortening. A run ends there"
        " (`states.within_run`, on both integrators): past dead centre the gearing reverses, which a"
        " joint's range excludes, and a coasting plate would turn the crank on and stretch the SEE again"
        " with its own kinetic energy. So the metrics above are those of the stroke, and a load the paper"
        " lets coast (little drag) ends its run early: the crank cannot follow it as the paper's wheel does.",
    ]


def report(table: pd.DataFrame, *, figures: list[str]) -> str:
    """EXTENSIONS.md's text, computed from the study's table alone."""
    steps = sorted(table["timestep_s"].astype(float).unique())
    paper = table[table["set"] == PAPER_SET]
    by_figure = {f.split(".")[0]: f for f in figures if f.endswith(".png")}
    lines = [
        generated.header("extensions", "docs/extensions"),
        "",
        "# Extensions: what the paper's discussion names, on its 45-condition grid",
        "",
        "Generated by `hillmt extensions` from the table beside it (`sweep_mujoco.csv`); every number"
        " below is computed from that table. Each extension is off by default and the paper grid runs"
        " beside it, so every change compares a condition with itself.",
        "",
        f"- Engine: mujoco; timestep {', '.join(f'{s:g}' for s in steps)} s (chosen automatically against"
        " the reference, over every set).",
        f"- Runs: {len(table)} ({int((table['status'].astype(str) != 'ok').sum())} failed):"
        f" the paper grid ({len(paper)}), each extension on it, and two inertial-only sets.",
        "- Peak MT power change: per condition, 100 (P / P_paper - 1); median [min, max] over the 45.",
        "",
        "| extension | amplifying runs (paper grid) | largest amplification (paper grid) |"
        " peak MT power change | at Xenopus (3 g, 0.25 kg/m, EMA 0.1) | figure |",
        "|---|---|---|---|---|---|",
    ]
    effects = {}
    for ext in EXTENSIONS:
        if not (table["set"] == ext.set).any():
            continue
        e = effects[ext.set] = effect(table, ext.set)
        fig = by_figure.get(f"ext_{ext.set}")
        lines.append(
            f"| {ext.title} | {e.amplifying} ({e.paper_amplifying}) | {e.largest[0]:.4f}"
            f" ({e.paper_largest[0]:.4f}) | {_pct(e.power_change_pct)} | {e.xenopus_power_change_pct:+.2f}% |"
            + (f" [{fig}]({fig}) |" if fig else " |")
        )
    for ext in EXTENSIONS:
        if ext.set not in effects:
            continue
        e = effects[ext.set]
        fig = by_figure.get(f"ext_{ext.set}")
        lines += [
            "",
            f"## {ext.title}",
            "",
            f"Setting: {ext.setting}.",
            "",
            "The paper expected:",
            "",
            f"> {ext.expectation}",
            "",
            "The model gives:",
            "",
            f"- amplifying runs: {e.amplifying} of {e.runs - e.failed} (paper grid: {e.paper_amplifying});"
            f" {e.failed} failed;",
            f"- largest amplification: {e.largest[0]:.4f}, at {e.largest[1]}"
            f" (paper grid: {e.paper_largest[0]:.4f}, at {e.paper_largest[1]});",
            f"- peak MT power change: {_pct(e.power_change_pct)}; at the Xenopus condition"
            f" {e.xenopus_power_change_pct:+.2f}%;",
            f"- peak force change: {_pct(e.force_change_pct)}.",
            "",
            *_findings(ext.set, e, pairs(table, ext.set)),
            *_failures(table, ext.set),
        ]
        if fig:
            lines += ["", f"![{ext.title}]({fig})"]
    lines += ["", *_inertial(table, by_figure.get("ext_inertial_only")), ""]
    return "\n".join(lines)


def _inertial(table: pd.DataFrame, figure: str | None) -> list[str]:
    static = sweep.ok_rows(table[table["set"] == INERTIAL_SET])
    dynamic = sweep.ok_rows(table[table["set"] == INERTIAL_DYNAMIC_SET])
    lines = [
        "## Inertial-only loads: static and time-varying EMA against Galantis & Woledge (2003)",
        "",
        "The paper says:",
        "",
        "> we found only a modest maximum power amplification of 1.19 compared to a higher value of ∼1.4"
        " for comparable limbs against purely inertial loads (Galantis and Woledge, 2003). (section 4.1)",
        "",
    ]
    if static.empty or dynamic.empty:
        return lines + ["The inertial-only runs are missing or failed."]
    masses = np.sort(static["mass_kg"].astype(float).unique())
    lines += [
        f"β = {INERTIAL_ONLY_BETA_KG_PER_M:g} kg/m (a vanishing drag; Params needs β > 0), {len(masses)}"
        f" masses log-spaced over {masses.min() * 1e3:g}-{masses.max() * 1e3:g} g, at each of the paper's"
        " EMAs (for the time-varying EMA: its EMA at rest).",
        "",
        "| EMA | largest amplification, static EMA | at mass (g) | time-varying EMA | at mass (g) |",
        "|---|---|---|---|---|",
    ]
    best = {}
    for ema in sorted(static["ema"].astype(float).unique(), reverse=True):
        cells = []
        for name, rows in (("static", static), ("dynamic", dynamic)):
            at = rows[np.isclose(rows["ema"].astype(float), ema, rtol=1e-9)]
            row = at.loc[at["amplification"].astype(float).idxmax()]
            cells.append(f"{row.amplification:.4f} | {row.mass_kg * 1e3:.4g}")
            if name not in best or row.amplification > best[name].amplification:
                best[name] = row
        lines.append(f"| {ema:g} | {' | '.join(cells)} |")
    s, d = best["static"], best["dynamic"]
    edge = {
        name: math.isclose(row.mass_kg, masses.min()) or math.isclose(row.mass_kg, masses.max())
        for name, row in best.items()
    }
    lines += [
        "",
        f"With a static EMA the largest amplification of a purely inertial load is **{s.amplification:.4f}**"
        f" ({_where(s)}); with the time-varying EMA it is **{d.amplification:.4f}** ({_where(d)}):"
        f" {d.amplification - s.amplification:+.4f}, against the ~{GALANTIS_WOLEDGE_AMPLIFICATION:g}"
        f" the paper cites ({_against(d.amplification)} with the time-varying EMA,"
        f" {_against(s.amplification)} without).",
        "",
        "Where a maximum sits at the smallest or largest mass searched, the model's maximum may lie beyond"
        " the span: "
        + (
            ", ".join(f"{name} EMA at the edge" for name, at in edge.items() if at)
            if any(edge.values())
            else "neither does."
        ),
        "",
        "With the time-varying EMA a run ends at the crank's dead centre (see its section above), which a"
        " load without drag reaches unless it is too heavy to travel the stroke within the run: its"
        " amplification is that of the stroke."
        " This is one crank geometry (the default), not a search over geometries, so it bounds nothing:"
        " 'no predicted limit' (section 4.4) is not tested beyond it.",
    ]
    if figure:
        lines += ["", f"![inertial-only]({figure})"]
    return lines


def _against(value: float) -> str:
    cited = GALANTIS_WOLEDGE_AMPLIFICATION
    if value < cited:
        return f"{(1 - value / cited) * 100:.1f}% below it"
    return f"{(value / cited - 1) * 100:.1f}% above it"
