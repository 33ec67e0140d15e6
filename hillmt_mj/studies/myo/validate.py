"""`hillmt myo --validate`: every converted myoLeg muscle against OpenSim 4.6's DeGrooteFregly2016Muscle.

The muscles: myoLeg's (`ankle.leg_spec`), every one that `make_compliant`
converts (`muscles="*"`, `unconvertible="skip"`), each with the unit
`make_compliant` gives it (De Groote's law, passive curve and activation,
`activation_dynamics="degroote2016"`, which OpenSim has; the native dynprm's
time constants; tendon strain at F_max 0.049). The unconvertible ones get a
row that says why, and no run.

The trajectory: the gait of `gait.py` (hips, knees and ankles, a 1 s cycle
after a 0.2 s fade-in), recorded as each muscle's tendon length and speed at
every MuJoCo step (`gait.record`). The excitation: two bursts of 1 over a
tone (`EXCITATION`), the same for every muscle; both sides start at the
tone's activation in force equilibrium at rest.

Our side: every unit on its own driven slider in one MuJoCo model (the
crosscheck's host, studies/crosscheck/ours.py: a heavy slider carrying a
spatial tendon's end, the unit on it by `attach(tendon=...)`), the slider
set to the recorded length and speed before every step, under the
Controller, at the myo study's settings (RK4 at `ankle.TIMESTEP_S`). OpenSim's
side: validate_opensim.py, the coordinate a SimmSpline through the same
recorded lengths. Both sampled every 1 ms; the force error per muscle is the
worst and the RMS |F_ours - F_OpenSim| over OpenSim's peak |F|, over the
window that OpenSim's run reached.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import time
import warnings

import mujoco
import numpy as np
import pandas as pd

from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.control.schedule import Bursts
from hillmt_mj.model.compliant import make_compliant
from hillmt_mj.model.components import attach
from hillmt_mj.model.notices import empty_prefix_quiet
from hillmt_mj.params import Muscle
from hillmt_mj.physics import unit_law
from hillmt_mj.sim import unit_state as unit_state_lib
from hillmt_mj.studies.crosscheck.compare import FORCE_TOL_OF_PEAK
from hillmt_mj.studies.crosscheck.unit import SAMPLE_INTERVAL_S, Unit
from hillmt_mj.studies.myo import ankle, gait, validate_opensim
from hillmt_mj.studies.myo.validate_opensim import Excitation

#: Our side's step: the myo study's (RK4 at 2.5e-4 s, the unit's validated range: docs/reuse.md).
TIMESTEP_S = ankle.TIMESTEP_S
SAMPLE_EVERY = round(SAMPLE_INTERVAL_S / TIMESTEP_S)
#: The excitation: a tone of 0.05 (over OpenSim's floor, 0.01: crosscheck/unit.py) and two bursts of 1,
#: 150 ms each, in the cycle's first and second half.
EXCITATION = Excitation(tone=0.05, onset_s=0.35, duration_s=0.15, period_s=0.5, count=2)
TABLE = "validation.csv"
TRACES = "validation_traces.csv"
REPORT = "VALIDATION.md"
#: The muscles whose traces the figure draws (the report's worst is added).
TRACED = ("soleus_r", "vasmed_r", "recfem_r", "bflh_r")
_DRIVEN_MASS_KG = 1e6


def units(muscles: str = "*") -> tuple[pd.DataFrame, dict[str, Muscle], mujoco.MjModel]:
    """make_compliant's mapping of myoLeg and each converted muscle's unit.

    Returns:
        (the mapping table, muscle name -> its unit's `Muscle`, the native leg compiled).
    """
    spec = ankle.leg_spec()
    native = ankle._compile(spec)
    with empty_prefix_quiet(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the skipped muscles' line: their rows say why
        mapping = make_compliant(
            spec, muscles=muscles, unconvertible="skip", activation_dynamics="degroote2016", model=native
        )
    muscles_ = {}
    for row in mapping[mapping["converted"]].itertuples():
        muscles_[row.actuator] = Muscle(
            law=row.law,
            f_max_N=row.f_max_N,
            v_max_m_per_s=row.v_max_m_per_s,
            optimal_fiber_length_m=row.optimal_fiber_length_m,
            tendon_slack_length_m=row.tendon_slack_length_m,
            tendon_strain_at_f_max=row.tendon_strain_at_f_max_1,
            activation_dynamics=row.activation_dynamics,
            activation_time_constant_s=row.activation_time_constant_s,
            deactivation_time_constant_s=row.deactivation_time_constant_s,
            activation_smoothing_width=row.activation_smoothing_width_1,
            stiffness_N_per_m=row.f_max_N / (row.tendon_strain_at_f_max_1 * row.tendon_slack_length_m),
        )
    return mapping, muscles_, native


def opensim_unit(m: Muscle) -> Unit:
    """A unit's parameters under OpenSim's names."""
    return Unit(
        f_max_N=m.f_max_N,
        optimal_fiber_length_m=m.optimal_fiber_length_m,
        max_contraction_velocity_L_opt_per_s=m.v_max_m_per_s / m.optimal_fiber_length_m,
        tendon_slack_length_m=m.tendon_slack_length_m,
        tendon_strain_at_f_max=m.tendon_strain_at_f_max,
        passive_strain_at_f_max=m.passive_strain_at_f_max,
        pennation_at_optimal_rad=m.pennation_at_optimal_rad,
        fiber_damping=m.fiber_damping,
    )


def _host(muscles: dict[str, Muscle], start_m: np.ndarray) -> mujoco.MjModel:
    """Every unit on its own heavy slider, its tendon from a site at the origin to the slider's site."""
    spec = mujoco.MjSpec()
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = [0.0, 0.0, 0.0]
    for i, (name, muscle) in enumerate(muscles.items()):
        y = 0.05 * i
        spec.worldbody.add_site(name=f"{name}_origin", pos=[0.0, y, 0.0])
        body = spec.worldbody.add_body(name=f"{name}_slider", pos=[float(start_m[i]), y, 0.0])
        body.add_joint(name=f"{name}_slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[0.005, 0, 0],
            mass=_DRIVEN_MASS_KG,
            contype=0,
            conaffinity=0,
        )
        body.add_site(name=f"{name}_insertion")
        tendon = spec.add_tendon(name=f"{name}_mt")
        tendon.wrap_site(f"{name}_origin")
        tendon.wrap_site(f"{name}_insertion")
        attach(spec, prefix=f"{name}/", tendon=f"{name}_mt", params=muscle)
    with empty_prefix_quiet():
        return spec.compile()


def run_ours(
    muscles: dict[str, Muscle], lengths_m: np.ndarray, speeds_m_per_s: np.ndarray
) -> dict[str, dict]:
    """Every unit on its recorded MT length (one column per muscle, one row per step): name -> samples."""
    names = list(muscles)
    model = _host(muscles, lengths_m[0])
    data = mujoco.MjData(model)
    schedule = Bursts(
        EXCITATION.onset_s,
        EXCITATION.duration_s,
        period_s=EXCITATION.period_s,
        count=EXCITATION.count,
        baseline=EXCITATION.tone,
    )
    controller = Controller(model, excitation={f"{n}/": schedule for n in names})
    for i, name in enumerate(names):
        fiber = unit_law.rest_fiber_length(muscles[name], float(lengths_m[0, i]), activation=EXCITATION.tone)
        unit_state_lib.set_unit_state(model, data, f"{name}/", activation=EXCITATION.tone, ce_length_m=fiber)
    qadr = np.array([model.joint(f"{n}_slide").qposadr[0] for n in names])
    dadr = np.array([model.joint(f"{n}_slide").dofadr[0] for n in names])
    n_steps = len(lengths_m) - 1
    times = np.arange(0, n_steps + 1, SAMPLE_EVERY) * TIMESTEP_S
    qpos, qvel, act = (np.empty((len(times), n)) for n in (model.nq, model.nv, model.na))
    with installed(controller, data):
        for k in range(n_steps + 1):
            data.qpos[qadr] = lengths_m[k] - lengths_m[0]
            data.qvel[dadr] = speeds_m_per_s[k]
            if k % SAMPLE_EVERY == 0:
                i = k // SAMPLE_EVERY
                qpos[i], qvel[i], act[i] = data.qpos, data.qvel, data.act
            if k < n_steps:
                mujoco.mj_step(model, data)
    from hillmt_mj.control import schedule as schedule_lib

    excitation = schedule_lib.values(schedule, times, timestep_s=TIMESTEP_S)
    out = {}
    for name in names:
        unit = unit_state_lib.find_unit(model, f"{name}/")
        fields = unit_state_lib.state_fields(
            model, unit, qpos=qpos, qvel=qvel, act=act, excitation=excitation
        )
        out[name] = {
            "time_s": times,
            "activation": np.asarray(fields["activation"]),
            "mt_length_m": np.asarray(fields["mt_length_m"]),
            "tendon_force_N": np.asarray(fields["force_N"]),
            "fiber_length_m": np.asarray(fields["ce_length_m"]),
            "fiber_velocity_m_per_s": np.asarray(fields["ce_velocity_m_per_s"]),
        }
    return out


@dataclasses.dataclass(frozen=True)
class Result:
    """The validation's tables and its cost (the per-muscle table, the traced muscles' traces, seconds)."""

    table: pd.DataFrame
    traces: pd.DataFrame
    seconds: dict


def _row(name: str, m: Muscle, ours: dict, theirs: dict, reason: str) -> dict:
    end = theirs["time_s"][-1]
    keep = ours["time_s"] <= end + 1e-9
    f_ours, f_theirs = ours["tendon_force_N"][keep], theirs["tendon_force_N"]
    if f_ours.shape != f_theirs.shape:
        raise ValueError(f"{name}: the two sides' samples are not on one time base")
    peak = float(np.max(np.abs(f_theirs)))
    diff = f_ours - f_theirs
    l_norm = theirs["fiber_length_m"] / m.optimal_fiber_length_m
    v_norm = theirs["fiber_velocity_m_per_s"] / m.v_max_m_per_s
    return {
        "muscle": name,
        "converted": True,
        "f_max_N": m.f_max_N,
        "optimal_fiber_length_m": m.optimal_fiber_length_m,
        "tendon_slack_length_m": m.tendon_slack_length_m,
        "mt_length_min_m": float(np.min(theirs["mt_length_m"])),
        "mt_length_max_m": float(np.max(theirs["mt_length_m"])),
        "peak_force_N": peak,
        "peak_force_over_f_max": peak / m.f_max_N,
        "force_error_max_of_peak": float(np.max(np.abs(diff)) / peak),
        "force_error_rms_of_peak": float(math.sqrt(np.mean(diff * diff)) / peak),
        "activation_error_max": float(np.max(np.abs(ours["activation"][keep] - theirs["activation"]))),
        "fiber_length_min_over_l_opt": float(np.min(l_norm)),
        "fiber_length_max_over_l_opt": float(np.max(l_norm)),
        "fiber_speed_max_over_v_max": float(np.max(np.abs(v_norm))),
        "opensim_end": reason,
        "opensim_end_s": float(end),
        "within_tolerance": bool(np.max(np.abs(diff)) / peak <= FORCE_TOL_OF_PEAK),
        "reason": "",
    }


def simulate(muscles: str = "*", *, traced=TRACED, progress=print) -> Result:
    """Run the validation: record the gait, run every converted muscle on both sides, and table the errors."""
    clock = time.perf_counter()
    mapping, converted, native = units(muscles)
    n_steps = round(gait.T_END_S / TIMESTEP_S)
    step_times = np.arange(n_steps + 1) * TIMESTEP_S
    names = list(converted)
    lengths, speeds = gait.record(native, names, step_times)
    seconds = {"record": time.perf_counter() - clock}
    progress(f"myo --validate: {len(names)} muscles, gait recorded in {seconds['record']:.1f} s")

    clock = time.perf_counter()
    ours = run_ours(converted, lengths, speeds)
    seconds["mujoco"] = time.perf_counter() - clock
    progress(f"myo --validate: our side in {seconds['mujoco']:.1f} s")

    clock = time.perf_counter()
    sample = slice(None, None, SAMPLE_EVERY)
    cases = [
        validate_opensim.Case(
            name=n,
            unit=opensim_unit(m),
            activation_time_constant_s=m.activation_time_constant_s,
            deactivation_time_constant_s=m.deactivation_time_constant_s,
            time_s=step_times[sample],
            mt_length_m=lengths[sample, i],
        )
        for i, (n, m) in enumerate(converted.items())
    ]
    theirs = validate_opensim.run_all(cases, EXCITATION, t_end_s=gait.T_END_S)
    seconds["opensim"] = time.perf_counter() - clock
    progress(f"myo --validate: OpenSim's side in {seconds['opensim']:.1f} s")

    rows, traces = [], []
    for row in mapping.itertuples():
        name = row.actuator
        if name not in converted:
            rows.append({"muscle": name, "converted": False, "within_tolerance": False, "reason": row.reason})
            continue
        samples, end = theirs[names.index(name)]
        rows.append(_row(name, converted[name], ours[name], samples, end))
    table = pd.DataFrame(rows)
    worst = table.loc[table["force_error_max_of_peak"].idxmax(), "muscle"]
    for name in dict.fromkeys((*[t for t in traced if t in converted], worst)):
        samples, _ = theirs[names.index(name)]
        n = len(samples["time_s"])
        traces.append(
            pd.DataFrame(
                {
                    "muscle": name,
                    "time_s": samples["time_s"],
                    "mt_length_m": samples["mt_length_m"],
                    "excitation": samples["excitation"],
                    "opensim_force_N": samples["tendon_force_N"],
                    "mujoco_force_N": ours[name]["tendon_force_N"][:n],
                }
            )
        )
    return Result(table=table, traces=pd.concat(traces, ignore_index=True), seconds=seconds)


def run(out, *, muscles: str = "*", progress=print) -> pathlib.Path:
    """Run the validation and write its tables, figure and report into `out`; returns the report's path."""
    from hillmt_mj.analysis import myo_validation as figure
    from hillmt_mj.studies.myo import validate_report

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = simulate(muscles, progress=progress)
    result.table.to_csv(out / TABLE, index=False, float_format="%.6g")
    result.traces.to_csv(out / TRACES, index=False, float_format="%.6g")
    pd.DataFrame([result.seconds]).to_csv(out / "validation_timing.csv", index=False, float_format="%.3g")
    figure.make(out, out)
    path = out / REPORT
    path.write_text(validate_report.render(out))
    return path
