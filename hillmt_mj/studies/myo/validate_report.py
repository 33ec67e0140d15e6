"""VALIDATION.md, from `hillmt myo --validate`'s saved tables only (a test checks the committed copy)."""

from __future__ import annotations

import math
import pathlib

import pandas as pd

from hillmt_mj.studies.crosscheck.compare import FORCE_TOL_OF_PEAK
from hillmt_mj.studies.generated import header
from hillmt_mj.studies.myo import gait, validate
from hillmt_mj.studies.myo.report import COMMITTED_DIR


def verdict(row) -> str:
    """A row's last column: within the target, or why not."""
    if not bool(row["converted"]):
        return f"not converted: {row['reason']}"
    if bool(row["within_tolerance"]):
        return "within 0.5%"
    if row["opensim_end"] != "t_end":
        return (
            f"missed: OpenSim's run ended at {row['opensim_end_s']:.3f} s ({row['opensim_end']}: its explicit"
            " mode's tendon went slack or its integrator stalled); compared up to there"
        )
    reason = row["reason"] if isinstance(row["reason"], str) and row["reason"] else "cause not found"
    return f"missed: {reason}"


def _pct(x: float) -> str:
    return "" if isinstance(x, float) and math.isnan(x) else f"{100 * x:.4f}"


def _num(x: float, fmt: str) -> str:
    return "" if isinstance(x, float) and math.isnan(x) else format(x, fmt)


def render(tables_dir) -> str:
    """The report's Markdown from validation.csv and validation_timing.csv in tables_dir."""
    d = pathlib.Path(tables_dir)
    table = pd.read_csv(d / validate.TABLE, keep_default_na=False, na_values=[""])
    timing = pd.read_csv(d / "validation_timing.csv").iloc[0]
    converted = table[table["converted"].astype(bool)]
    within = int(converted["within_tolerance"].astype(bool).sum())
    worst = converted.loc[converted["force_error_max_of_peak"].idxmax()]
    worst_rms = converted.loc[converted["force_error_rms_of_peak"].idxmax()]
    e = validate.EXCITATION
    bursts = ", ".join(f"{a:g}-{a + b:g} s" for a, b in e.bursts)
    lines = [
        header("myo --validate", COMMITTED_DIR),
        "",
        "# Every converted myoLeg muscle against OpenSim 4.6",
        "",
        f"**{within} of {len(converted)} converted muscles are within {100 * FORCE_TOL_OF_PEAK:g}% of OpenSim"
        f" 4.6's DeGrooteFregly2016Muscle at every sample** (the tendon force's worst |F_MuJoCo - F_OpenSim|"
        f" over OpenSim's peak |F|). The worst is {worst['muscle']} at"
        f" {_pct(worst['force_error_max_of_peak'])}%"
        f" of its peak; the largest RMS error is {worst_rms['muscle']}'s,"
        f" {_pct(worst_rms['force_error_rms_of_peak'])}%. {len(table) - len(converted)} of myoLeg's"
        f' {len(table)} muscles are not converted (`make_compliant(..., unconvertible="skip")`): their rows'
        " say why.",
        "",
        "## What runs",
        "",
        '- **The muscles**: myoLeg (`myo_sim.load_spec("myolegs")`), every muscle `make_compliant(spec,'
        ' muscles="*", unconvertible="skip", activation_dynamics="degroote2016")` converts, each with'
        " the unit it gets there: De Groote's law and passive curve, F_max, L_opt, tendon slack length and"
        " V_max from the native muscle (docs/reuse.md), tendon strain at F_max 0.049, no pennation, no"
        " fibre damping, De Groote's activation with the native dynprm's time constants. OpenSim's muscle"
        " has the same numbers under its names.",
        "- **The motion**: a gait-like cycle of both hips (flexion), knees and ankles"
        f" ({gait.GAIT_PERIOD_S:g} s,"
        " two harmonics per joint, the left leg half a cycle behind), faded in from rest over"
        f" {gait.RAMP_S:g} s (hillmt_mj/studies/myo/gait.py); the knee's coupled joints follow their"
        " equalities. Each muscle's MT length is its tendon's length in the native leg, recorded with its"
        f" speed at every step ({1e3 * validate.TIMESTEP_S:g} ms), {gait.T_END_S:g} s in all.",
        f"- **The excitation**: a tone of {e.tone:g} with bursts of 1 at {bursts}, the same for every"
        f" muscle; both sides start at activation {e.tone:g}, the fibre in force equilibrium at rest.",
        "- **MuJoCo's side**: every unit on its own driven slider in one model (the crosscheck's host: the"
        " slider set to the recorded length and speed before every step), under the Controller, RK4 at"
        f" {1e3 * validate.TIMESTEP_S:g} ms (the myo study's settings, the unit's validated range).",
        "- **OpenSim's side**: the crosscheck's model (docs/crosscheck), the slider's coordinate prescribed"
        " by a SimmSpline through the recorded lengths at every millisecond, explicit tendon compliance,"
        " Runge-Kutta-Merson at accuracy 1e-8, all muscles in one fresh process (OpenSim 4.6 keeps the"
        " first muscle's activation constants in function-local statics; myoLeg's are all 10 and 40 ms).",
        "- **The error**: every 1 ms sample, the worst and the RMS |F_MuJoCo - F_OpenSim| over OpenSim's"
        " peak |F|, up to where OpenSim's run ended (t_end, or where its tendon went slack).",
        "",
        f"Cost: recording the gait {timing['record']:.3g} s (the leg's compile included), MuJoCo's side"
        f" {timing['mujoco']:.3g} s for all muscles together, OpenSim's {timing['opensim']:.3g} s"
        f" ({timing['opensim'] / max(len(converted), 1):.2g} s per muscle).",
        "",
        "![force error per muscle and four muscles' forces](myo_validation.png)",
        "",
        "## Per muscle",
        "",
        "Errors in % of OpenSim's peak force; fibre lengths over L_opt and speeds over V_max as OpenSim's"
        " run had them; validation.csv holds every column.",
        "",
        "| muscle | F_max (N) | peak F / F_max | worst (%) | RMS (%) | fibre length / L_opt"
        " | peak fibre speed / V_max | within 0.5%? |",
        "|---|---:|---:|---:|---:|---:|---:|---|",
    ]
    for _, row in table.iterrows():
        conv = bool(row["converted"])
        fibre = (
            f"{row['fiber_length_min_over_l_opt']:.3f}-{row['fiber_length_max_over_l_opt']:.3f}"
            if conv
            else ""
        )
        lines.append(
            f"| {row['muscle']} | {_num(row['f_max_N'], '.1f')} | {_num(row['peak_force_over_f_max'], '.3f')}"
            f" | {_pct(row['force_error_max_of_peak'])} | {_pct(row['force_error_rms_of_peak'])} | {fibre}"
            f" | {_num(row['fiber_speed_max_over_v_max'], '.3f')} | {verdict(row)} |"
        )
    lines.append("")
    return "\n".join(lines)
