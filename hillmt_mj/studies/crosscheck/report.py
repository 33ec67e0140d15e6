"""CROSSCHECK.md, rendered from the crosscheck's tables alone (`render`), and the verdicts on them."""

from __future__ import annotations

import math

import pandas as pd

from hillmt_mj.studies import generated
from hillmt_mj.studies.crosscheck import compare, opensim_side, ours
from hillmt_mj.studies.crosscheck.unit import ACTIVATION_FLOOR, SAMPLE_INTERVAL_S, Unit

REPORT = "CROSSCHECK.md"
COMMITTED_DIR = "docs/crosscheck"


def targets_met(prescribed: pd.DataFrame, loads: pd.DataFrame) -> bool:
    """The issue's targets on the tables: forces, peak MT power, amplification, classes."""
    return (
        bool((prescribed["force_error_of_peak"] <= compare.FORCE_TOL_OF_PEAK).all())
        and bool((loads["peak_mt_power_error"].abs() <= compare.METRIC_RTOL).all())
        and bool((loads["amplification_error"].abs() <= compare.METRIC_RTOL).all())
        and int((loads["class_ours"] == loads["class_opensim"]).sum()) == len(loads)
    )


def figured_loads(loads: pd.DataFrame) -> dict[str, int]:
    """The loads the figures show, by name: the worst peak-MT-power agreement, and the first of each class."""
    picks = {"load_worst": int(loads["peak_mt_power_error"].abs().idxmax())}
    for cls in ("amplifying", "between", "attenuating"):
        rows = loads.index[loads["class_opensim"] == cls]
        if len(rows):
            picks[f"load_{cls}"] = int(rows[0])
    return picks


def load_title(row) -> str:
    return (
        f"paper load: m = {row['mass_kg'] * 1e3:g} g, β = {row['beta_kg_per_m']:g} kg/m, EMA = {row['ema']:g}"
    )


def _pct(x: float) -> str:
    """A small signed relative difference as a percentage, in two significant digits."""
    return f"{100.0 * x:+.1e}%"


def _unit_table(unit: Unit) -> list[str]:
    return [
        "| parameter | value | from |",
        "|---|---|---|",
        f"| F_max | {unit.f_max_N:g} N | the paper's |",
        f"| L_opt | {unit.optimal_fiber_length_m * 1e3:g} mm | the project's default L_opt |",
        f"| v_max | {unit.max_contraction_velocity_L_opt_per_s:g} L_opt/s | the paper's V_max = 0.18 m/s |",
        f"| tendon slack length | {unit.tendon_slack_length_m * 1e3:.4g} mm | F_max / k = 8 mm at 4.9%"
        " strain |",
        f"| tendon strain at F_max | {unit.tendon_strain_at_f_max:g} | OpenSim's default |",
        f"| passive fibre strain at F_max | {unit.passive_strain_at_f_max:g} | OpenSim's default |",
        f"| pennation at L_opt, fibre damping | {unit.pennation_at_optimal_rad:g}, {unit.fiber_damping:g} |"
        " OpenSim's defaults |",
        "| activation dynamics | De Groote 2016, 15 ms / 60 ms, smoothing 0.1 | OpenSim's defaults |",
        f"| activation floor | {ACTIVATION_FLOOR:g} | the excitation outside the bursts, and the start |",
    ]


def _prescribed_section(prescribed: pd.DataFrame) -> list[str]:
    lines = [
        "| trajectory | samples | peak force, OpenSim (N) | max abs(ΔF) / peak"
        f" (OpenSim at {opensim_side.ACCURACY:g}) | at {opensim_side.TIGHT_ACCURACY:g} |"
        " OpenSim's own change | within 0.5% |",
        "|---|---|---|---|---|---|---|",
    ]
    for _, r in prescribed.iterrows():
        ok = "yes" if r["force_error_of_peak"] <= compare.FORCE_TOL_OF_PEAK else "**no**"
        lines.append(
            f"| {r['trajectory']} | {int(r['samples'])} | {r['peak_force_N_opensim']:.5g} |"
            f" {100 * r['force_error_of_peak']:.4f}% | {100 * r['force_error_of_peak_tight']:.4f}% |"
            f" {100 * r['opensim_accuracy_effect_of_peak']:.4f}% | {ok} |"
        )
    return lines


def _loads_summary(loads: pd.DataFrame) -> list[str]:
    n = len(loads)
    same = int((loads["class_ours"] == loads["class_opensim"]).sum())
    same_tight = int((loads["class_ours"] == loads["class_opensim_tight"]).sum())
    same_explicit = int((loads["class_ours_explicit"] == loads["class_opensim_tight"]).sum())
    counts = loads["class_opensim"].value_counts()
    slack = loads[loads["opensim_end"] != "t_end"]
    whole = int((loads["ours_whole_run_class"] == loads["class_ours"]).sum())
    step = ours.TIMESTEP_S
    flipped = loads[loads["class_ours_explicit"] != loads["class_opensim_tight"]]
    flipped_text = "; ".join(
        f"m = {r['mass_kg'] * 1e3:g} g, β = {r['beta_kg_per_m']:g} kg/m, EMA = {r['ema']:g}"
        f" ({r['class_ours_explicit']} against {r['class_opensim_tight']})"
        for _, r in flipped.iterrows()
    )
    lines = [
        f"| measure | ours at {step * 1e6:g} µs against OpenSim at {opensim_side.ACCURACY:g} |"
        f" at {opensim_side.TIGHT_ACCURACY:g} | the explicit rates at {step * 1e6:g} µs, against OpenSim at"
        f" {opensim_side.TIGHT_ACCURACY:g} | target |",
        "|---|---|---|---|---|",
        f"| same class | {same} of {n} | {same_tight} of {n} | {same_explicit} of {n} | {n} of {n} |",
    ]
    for name, label in (("peak_mt_power_error", "peak MT power"), ("amplification_error", "amplification")):
        worst = [100 * loads[f"{name}{suffix}"].abs().max() for suffix in ("", "_tight", "_explicit")]
        lines.append(f"| worst abs(Δ {label}) | {worst[0]:.4f}% | {worst[1]:.4f}% | {worst[2]:.4f}% | 0.5% |")
    lines += [
        "",
        "OpenSim's classes: "
        + ", ".join(f"{int(counts.get(c, 0))} {c}" for c in ("amplifying", "between", "attenuating"))
        + f". {len(slack)} of the {n} OpenSim runs end before t_end, where its tendon goes slack"
        " (see below); both sides are read up to OpenSim's last sample. Read over its whole run instead,"
        f" our class is the same in {whole} of {n}.",
        *(
            [
                "",
                "No run amplifies with this unit (its largest amplification is"
                f" {loads['amplification_opensim'].max():.3f}): the classes compared are between and"
                " attenuating.",
            ]
            if not counts.get("amplifying", 0)
            else []
        ),
        "",
        f"Our side runs the 45 loads in one model at the project's default step ({step * 1e6:g} µs), its"
        f' units under the {ours.LOAD_UNIT_STEP} unit step (`Controller(unit_step="{ours.LOAD_UNIT_STEP}")`,'
        " docs/model.md). The unit is stiffest where its fibre is short and its activation at the floor (the"
        " fibre's velocity follows the inverse force-velocity curve of F / (a f_L), so its stiffness grows"
        " as 1 / (a f_L)). There RK4 on the explicit rates (the column before the target, which"
        ' `unit_step="auto"` keeps for a De Groote unit under RK4) can chatter, its fibre velocity jumping'
        " between the ±10 V_max caps, and the spurious negative fibre power turns a class to attenuating"
        + (f": {flipped_text}." if len(flipped) else "; here none does."),
    ]
    return lines


def _loads_table(loads: pd.DataFrame) -> list[str]:
    lines = [
        "| m (g) | β (kg/m) | EMA | OpenSim ends | peak MT power, OpenSim (mW) | ours (mW) | Δ |"
        " amplification, OpenSim | ours | Δ | class, OpenSim | ours |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in loads.iterrows():
        end = (
            "t_end"
            if r["opensim_end"] == "t_end"
            else f"{r['opensim_end']} at {r['window_end_s'] * 1e3:.0f} ms"
        )
        lines.append(
            f"| {r['mass_kg'] * 1e3:g} | {r['beta_kg_per_m']:g} | {r['ema']:g} | {end} |"
            f" {r['peak_mt_power_W_opensim'] * 1e3:.4f} | {r['peak_mt_power_W_ours'] * 1e3:.4f} |"
            f" {_pct(r['peak_mt_power_error'])} | {r['amplification_opensim']:.4f} |"
            f" {r['amplification_ours']:.4f} |"
            f" {_pct(r['amplification_error'])} | {r['class_opensim']} | {r['class_ours']} |"
        )
    return lines


def _timing_section(timing: pd.DataFrame | None) -> list[str]:
    if timing is None:
        return ["Not measured in this folder (`hillmt crosscheck --no-timing`)."]
    lines = [
        "| side | whole process, 45 loads (s) | per load (s) | worst peak MT power against OpenSim's process"
        " | command |",
        "|---|---|---|---|---|",
    ]
    for _, r in timing.iterrows():
        per_load = f"{r['wall_s'] / r['runs']:.3g}" if r["runs"] else "—"
        error = "—" if pd.isna(r["worst_peak_mt_power_error"]) else _pct(r["worst_peak_mt_power_error"])
        lines.append(f"| {r['side']} | {r['wall_s']:.3g} | {per_load} | {error} | `{r['command']}` |")
    by_side = dict(zip(timing["side"], timing["wall_s"], strict=True))
    ratios = [
        f"{by_side['opensim'] / by_side[side]:.3g}× {label}"
        for side, label in (("hillmt_mj", "hillmt_mj's in one thread"), ("hillmt_mj_2_threads", "in two"))
        if "opensim" in by_side and by_side.get(side, 0) > 0
    ]
    if ratios:
        lines += ["", f"OpenSim's whole process over {', and '.join(ratios)} (OpenSim's runs one thread)."]
    return lines


def render(prescribed: pd.DataFrame, loads: pd.DataFrame, timing: pd.DataFrame | None, *, figures) -> str:
    """CROSSCHECK.md's text from the tables (and the names of the figures beside it)."""
    if any(math.isnan(x) for x in loads["peak_mt_power_error"]):
        raise ValueError("a load has no peak MT power error: a side did not run")
    unit = Unit()
    met = targets_met(prescribed, loads)
    lines = [
        generated.header("crosscheck", COMMITTED_DIR),
        "",
        "# OpenSim 4.6 as the outside reference",
        "",
        "The same De Groote (2016) unit on both sides: OpenSim 4.6's `DeGrooteFregly2016Muscle` (explicit"
        ' tendon dynamics, Runge-Kutta-Merson) and this project\'s `Muscle(law="degroote2016")` stepped by'
        " MuJoCo under the Controller. Both sides are sampled every"
        f" {SAMPLE_INTERVAL_S * 1e3:g} ms; OpenSim's Manager stops at every sample.",
        "",
        f"**Verdict: {'every target met' if met else 'a target missed (below)'}** (issue 30: the tendon force"
        " within 0.5% of its peak at every sample of each prescribed trajectory; on the 45 paper loads, peak"
        " MT power and amplification within 0.5% and the same class in 45 of 45).",
        "",
        "## The unit",
        "",
        *_unit_table(unit),
        "",
        "OpenSim's explicit DeGroote mode and its `equilibrateMuscles` fail at activation 0 (the fibre"
        " velocity"
        " is the inverse force-velocity curve of F / (a f_L)), so both sides hold the excitation at"
        f" {ACTIVATION_FLOOR:g}"
        " outside the bursts and start at that activation, in force equilibrium. The muscle's `min_control`,"
        " 0.01 by default, is set to 0, so that OpenSim's clamp is not what holds the floor. OpenSim 4.6"
        " reads"
        " the activation time constants into function-local statics on the first evaluation in a process"
        " (DeGrooteFregly2016Muscle.cpp, computeStateVariableDerivatives): the unit keeps its defaults.",
        "",
        "## A prescribed MT length",
        "",
        "A slider whose coordinate is prescribed: an isometric twitch (a 20 ms burst), a lengthening ramp of"
        " 20% L_opt over 100 ms (OpenSim's StepFunction, a quintic smooth step) under a tetanus, and a 2 Hz"
        " sinusoid of 20% L_opt peak to peak, lengthening from rest, under three 100 ms bursts.",
        "",
        *_prescribed_section(prescribed),
        "",
        "## The paper's 45 loads",
        "",
        "Each load of the paper's 3 × 5 × 3 grid (m, β, EMA) behind its pulley, on our side the project's own"
        " pulley model. On OpenSim's side the plate is mapped onto the muscle line: the plate moves x = y"
        " / EMA"
        " for an MT shortening y, so Eq. 1 with Eq. 4 (F EMA − β x'² = m x'') becomes F = (m / EMA²) y'' +"
        " (β / EMA³) y'²: a slider of mass m / EMA² with drag (β / EMA³) y' |y'| (kinetic energy and drag"
        " power"
        " agree: m x'² / 2 = (m / EMA²) y'² / 2, β |x'|³ = (β / EMA³) |y'|³). A 100 ms burst from t = 0"
        " (not the"
        " paper's 0.1 s: the floor's force would pull a light load before it), 0.5 s in all. Amplification is"
        " peak MT power over this law's CE power limit, F_max V_max max_x x f_V(−x)"
        f" = {compare.power_limit_W(unit) * 1e3:.4f} mW at x = {compare.power_limit(unit)[1]:.4f}; the"
        " classes are the paper's (section 2.2), CE power read as the fibre's.",
        "",
        *_loads_summary(loads),
        "",
        *_loads_table(loads),
        "",
        "## Where the two differ by construction",
        "",
        "- **A slack tendon.** OpenSim's tendon curve goes on below the slack length, negative, to −0.2"
        " F_max:"
        " its explicit mode carries a compressive tendon, and the fibre then shortens far past V_max"
        " (the inverse force-velocity curve is a sinh). This project's tendon is tension-only. Each"
        " OpenSim run"
        " therefore ends at its first sample with a negative tendon force (`slack`), or where its integrator"
        " stalls there (`stalled`); every measure is read up to that sample on both sides.",
        "- **OpenSim's tolerance.** Each comparison is made against OpenSim at two accuracies: where the"
        " difference moves between them, it is OpenSim's integration error.",
        "",
        "## Speed",
        "",
        *_timing_section(timing),
        "",
        "Each whole process: Python's start, the imports, the models built, the 45 runs and a table of"
        " their peaks written. OpenSim integrates adaptively (Runge-Kutta-Merson at"
        f" {opensim_side.ACCURACY:g}),"
        f" stopped at each 1 ms sample; ours takes {round(0.5 / ours.TIMESTEP_S):,} fixed RK4 steps of"
        f" {ours.TIMESTEP_S * 1e6:g} µs, the 45 loads in one model (above)."
        " Timed on a shared machine (2 cores among several users): noisy, for the order of magnitude.",
        "",
        "## Figures",
        "",
        "Each figure draws OpenSim's traces (at the tighter accuracy) and ours, with their difference.",
        "",
        *[f"![{name}]({name})" for name in figures],
        "",
    ]
    return "\n".join(lines)
