"""VALIDATION.md, from `hillmt myo --validate`'s saved tables only (a test checks the committed copy)."""

from __future__ import annotations

import math
import pathlib

import mujoco
import pandas as pd

from hillmt_mj.studies.crosscheck import opensim_side
from hillmt_mj.studies.crosscheck.compare import FORCE_TOL_OF_PEAK
from hillmt_mj.studies.crosscheck.unit import SAMPLE_INTERVAL_S
from hillmt_mj.studies.generated import header
from hillmt_mj.studies.myo import gait, validate
from hillmt_mj.studies.myo.report import COMMITTED_DIR


def verdict(row) -> str:
    """A row's last column: within the target, or why not."""
    if not bool(row["converted"]):
        return f"not converted: {row['reason']}"
    if bool(row["within_tolerance"]):
        return f"within {100 * FORCE_TOL_OF_PEAK:g}%"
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


def _integrator(name: str) -> str:
    """MuJoCo's integrator by its docs' name: mjINT_EULER -> Euler, mjINT_RK4 -> RK4."""
    bare = name.removeprefix("mjINT_")
    return {"EULER": "Euler", "RK4": "RK4"}.get(bare, bare.lower())


def _steps(converted: pd.DataFrame, column: str) -> str:
    """How the Controller's "auto" stepped the units: "the implicit unit step" or a count of each."""
    counts = converted[column].value_counts()
    if len(counts) == 1:
        return f"the {counts.index[0]} unit step for every unit"
    return ", ".join(f"the {k} unit step for {v}" for k, v in counts.items())


def _one(converted: pd.DataFrame, column: str, fmt: str, scale: float = 1.0) -> str:
    """The converted muscles' one value of a column, or their range where they differ."""
    lo, hi = scale * converted[column].min(), scale * converted[column].max()
    return format(lo, fmt) if lo == hi else f"{format(lo, fmt)} to {format(hi, fmt)}"


def render(tables_dir) -> str:
    """The report's Markdown from validation.csv and validation_timing.csv in tables_dir."""
    d = pathlib.Path(tables_dir)
    table = pd.read_csv(d / validate.TABLE, keep_default_na=False, na_values=[""])
    timing = pd.read_csv(d / validate.TIMING).iloc[0]
    converted = table[table["converted"].astype(bool)]
    within = int(converted["within_tolerance"].astype(bool).sum())
    host_within = int(converted["host_step_within_tolerance"].astype(bool).sum())
    worst = converted.loc[converted["force_error_max_of_peak"].idxmax()]
    worst_rms = converted.loc[converted["force_error_rms_of_peak"].idxmax()]
    host_worst = converted.loc[converted["host_step_force_error_max_of_peak"].idxmax()]
    host_worst_rms = converted.loc[converted["host_step_force_error_rms_of_peak"].idxmax()]
    host_ms = 1e3 * timing["host_step_s"]
    study = validate.STUDY_HOST
    options = ", ".join(f'{k}="{v}"' for k, v in validate.MAKE_COMPLIANT.items())
    accuracy = f"{opensim_side.ACCURACY:.1e}".replace(".0e", "e").replace("e-0", "e-")
    study_name = (
        f"{_integrator(mujoco.mjtIntegrator(study.integrator).name)} at {1e3 * study.timestep_s:g} ms"
    )
    host_name = f"{_integrator(timing['host_integrator'])} at {host_ms:g} ms"
    tol = f"{100 * FORCE_TOL_OF_PEAK:g}%"
    e = validate.EXCITATION
    bursts = ", ".join(f"{a:g}-{a + b:g} s" for a, b in e.bursts)
    lines = [
        header("myo --validate", COMMITTED_DIR),
        "",
        "# Every converted myoLeg muscle against OpenSim 4.6",
        "",
        f"**{within} of {len(converted)} converted muscles are within {tol} of OpenSim"
        f" 4.6's DeGrooteFregly2016Muscle at every sample, at the validated settings** ({study_name};"
        " the error: the tendon force's worst |F_MuJoCo - F_OpenSim|"
        f" over OpenSim's peak |F|). The worst is {worst['muscle']} at"
        f" {_pct(worst['force_error_max_of_peak'])}%"
        f" of its peak; the largest RMS error is {worst_rms['muscle']}'s,"
        f" {_pct(worst_rms['force_error_rms_of_peak'])}%. {len(table) - len(converted)} of myoLeg's"
        f' {len(table)} muscles are not converted (`make_compliant(..., unconvertible="skip")`): their rows'
        " say why.",
        "",
        f"**At myoLeg's own step** ({host_name}, where a converted leg runs; the Controller's default,"
        f' "auto", took {_steps(converted, "host_step_unit_step")}), {host_within} of {len(converted)}'
        f" are within {tol}: the worst is {host_worst['muscle']} at"
        f" {_pct(host_worst['host_step_force_error_max_of_peak'])}%,"
        f" the largest RMS {host_worst_rms['muscle']}'s,"
        f" {_pct(host_worst_rms['host_step_force_error_rms_of_peak'])}%. This is the same unit on the same"
        " lengths: the difference to the validated settings is the unit's own step at the host's. The lengths"
        " are prescribed here; a leg whose joints that integrator steps adds the skeleton's own"
        " error, which this does not measure.",
        "",
        "## What runs",
        "",
        '- **The muscles**: myoLeg (`myo_sim.load_spec("myolegs")`), every muscle `make_compliant(spec,'
        f' muscles="*", {options})` converts,'
        " each with the unit the converted leg holds (read back from it compiled): De Groote's law and"
        " passive curve, F_max, L_opt, tendon slack length and V_max from the native muscle"
        f" (docs/reuse.md), tendon strain at F_max {_one(converted, 'tendon_strain_at_f_max', '.3g')},"
        f" pennation {_one(converted, 'pennation_at_optimal_rad', 'g')} rad, fibre damping"
        f" {_one(converted, 'fiber_damping', 'g')}, De Groote's activation with the native dynprm's time"
        f" constants ({_one(converted, 'activation_time_constant_s', 'g', 1e3)} and"
        f" {_one(converted, 'deactivation_time_constant_s', 'g', 1e3)} ms). OpenSim's muscle has the same"
        " numbers under its names.",
        "- **The motion**: a gait-like cycle of both hips (flexion), knees and ankles"
        f" ({gait.GAIT_PERIOD_S:g} s,"
        " two harmonics per joint, the left leg half a cycle behind), faded in from rest over"
        f" {gait.RAMP_S:g} s (hillmt_mj/studies/myo/gait.py); the knee's coupled joints follow their"
        " equalities. Each muscle's MT length is its tendon's length in the native leg, recorded with its"
        f" speed every {1e3 * validate.TIMESTEP_S:g} ms, {gait.T_END_S:g} s in all.",
        f"- **The excitation**: a tone of {e.tone:g} with bursts of 1 at {bursts}, the same for every"
        f" muscle; both sides start at activation {e.tone:g}, the fibre in force equilibrium at rest.",
        "- **MuJoCo's side**: every unit on its own driven slider in one model (the crosscheck's host: the"
        " slider set to the recorded length and speed before every step), under the Controller's default"
        f' unit step ("auto"), twice: {study_name} (the myo study\'s settings,'
        f" the unit's validated range; {_steps(converted, 'unit_step')}), and myoLeg's own {host_name}"
        f" ({_steps(converted, 'host_step_unit_step')}), on the recorded lengths at its steps.",
        "- **OpenSim's side**: the crosscheck's model (docs/crosscheck), the slider's coordinate prescribed"
        " by a SimmSpline through the recorded lengths at every millisecond, explicit tendon compliance,"
        f" Runge-Kutta-Merson at accuracy {accuracy}, all muscles in one fresh process"
        " (OpenSim 4.6 keeps the first muscle's activation constants in function-local statics, so the"
        " muscles of one run must share them).",
        "- **The error**: at every sample both sides have (every"
        f" {1e3 * SAMPLE_INTERVAL_S:g} ms under {study_name}, every"
        f" {max(host_ms, 1e3 * SAMPLE_INTERVAL_S):g} ms under {host_name}), the worst"
        " and the RMS |F_MuJoCo - F_OpenSim| over OpenSim's peak |F|, up to where OpenSim's run ended"
        " (t_end, or where its tendon went slack).",
        "",
        f"Cost: recording the gait {timing['record']:.3g} s (the leg's compile included), MuJoCo's side"
        f" {timing['mujoco']:.3g} s for all muscles together ({timing['mujoco_host_step']:.3g} s at the"
        f" host's step), OpenSim's {timing['opensim']:.3g} s"
        f" ({timing['opensim'] / max(len(converted), 1):.2g} s per muscle).",
        "",
        "![force error per muscle and some muscles' forces](myo_validation.png)",
        "",
        "## Per muscle",
        "",
        "Errors in % of OpenSim's peak force; fibre lengths over L_opt and speeds over V_max as OpenSim's"
        " run had them; validation.csv holds every column. The verdict is the validated settings'.",
        "",
        "| muscle | F_max (N) | peak F / F_max | worst (%) | RMS (%) | fibre length / L_opt"
        f" | peak fibre speed / V_max | worst at {host_name} (%) | within {tol}? |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---|",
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
            f" | {_num(row['fiber_speed_max_over_v_max'], '.3f')}"
            f" | {_pct(row['host_step_force_error_max_of_peak'])} | {verdict(row)} |"
        )
    lines.append("")
    return "\n".join(lines)
