"""`hillmt myo --validate`: every converted myoLeg muscle against OpenSim 4.6's DeGrooteFregly2016Muscle.

The muscles: myoLeg's (`ankle.leg_spec`), every one that `make_compliant`
converts (`muscles="*"`, `unconvertible="skip"`), each with the unit
`make_compliant` gives it, read back from the converted leg compiled
(`readback`), so that both sides run what a user of the leg runs. Every
`make_compliant` choice that OpenSim's muscle must share is named in
MAKE_COMPLIANT, and `refuse_unlike_opensim` refuses a unit with any field
that OpenSim's side would not carry (a new field of `Muscle` too). The
unconvertible ones get a row that says why, and no run.

The trajectory: the gait of `gait.py` (hips, knees and ankles, a 1 s cycle
after a 0.2 s fade-in), recorded as each muscle's tendon length and speed at
every TIMESTEP_S (`gait.record`). The excitation: two bursts of 1 over a
tone (`EXCITATION`), the same for every muscle; both sides start at the
tone's activation in force equilibrium at rest.

Our side: every unit on its own driven slider in one MuJoCo model (the
crosscheck's host, studies/crosscheck/ours.py: a heavy slider carrying a
spatial tendon's end, the unit on it by `attach(tendon=...)`), the slider
set to the recorded length and speed before every step, under the
Controller's default unit step ("auto"), twice: at the myo study's settings
(RK4 at `ankle.TIMESTEP_S`, where "auto" keeps De Groote's explicit rates),
and at the host's own step (myoLeg's integrator and timestep, Euler at 2 ms,
where "auto" takes the implicit unit step, docs/model.md). OpenSim's side:
validate_opensim.py, the coordinate a SimmSpline through the same recorded
lengths. OpenSim sampled every 1 ms, ours at every sample time it has
(every 1 ms at RK4, every 2 ms at the host's step); the force error per
muscle is the worst and the RMS |F_ours - F_OpenSim| over OpenSim's peak |F|
(over all its samples), over the window that OpenSim's run reached.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings

import mujoco
import numpy as np
import pandas as pd

from hillmt_mj.control import schedule as schedule_lib
from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.control.schedule import Bursts
from hillmt_mj.model.compliant import make_compliant
from hillmt_mj.model.components import attach
from hillmt_mj.model.notices import empty_prefix_quiet
from hillmt_mj.params import Muscle
from hillmt_mj.physics import unit_law
from hillmt_mj.sim import unit_state as unit_state_lib
from hillmt_mj.studies.crosscheck import ours as crosscheck_ours
from hillmt_mj.studies.crosscheck.compare import FORCE_TOL_OF_PEAK
from hillmt_mj.studies.crosscheck.unit import SAMPLE_INTERVAL_S, Unit
from hillmt_mj.studies.myo import ankle, gait, validate_opensim
from hillmt_mj.studies.myo.validate_opensim import Excitation

#: Our side's step: the myo study's (RK4 at 2.5e-4 s, the unit's validated range: docs/reuse.md).
TIMESTEP_S = ankle.TIMESTEP_S
#: make_compliant's choices that OpenSim's DeGrooteFregly2016Muscle must share, each named:
#: - unconvertible="skip": every muscle that can be converted (glmax3_r/_l cannot: their row says why);
#: - activation_dynamics="degroote2016": OpenSim's activation law (make_compliant's default, "mujoco",
#:   is MuJoCo's own, which OpenSim does not have);
#: - law: make_compliant's default, De Groote's, OpenSim's muscle;
#: - passive="degroote2016": OpenSim's passive fibre curve (make_compliant's default, "native", is
#:   MuJoCo's; `refuse_unlike_opensim` refuses a unit whose fields it does not know, so a new Muscle
#:   field cannot slip past);
#: - tendon strain at F_max, pennation (0), fibre damping (0), passive strain (0.6): make_compliant's
#:   defaults, carried over to OpenSim field by field (`opensim_unit`).
MAKE_COMPLIANT = {
    "unconvertible": "skip",
    "activation_dynamics": "degroote2016",
    "law": "degroote2016",
    "passive": "degroote2016",
}
#: The excitation: a tone of 0.05 (over OpenSim's floor, 0.01: crosscheck/unit.py) and two bursts of 1,
#: 150 ms each, in the cycle's first and second half.
EXCITATION = Excitation(tone=0.05, onset_s=0.35, duration_s=0.15, period_s=0.5, count=2)
TABLE = "validation.csv"
TRACES = "validation_traces.csv"
TIMING = "validation_timing.csv"
REPORT = "VALIDATION.md"
#: The muscles whose traces the figure draws (the report's worst is added).
TRACED = ("soleus_r", "vasmed_r", "recfem_r", "bflh_r")

#: Muscle fields OpenSim's muscle is given (`opensim_unit`), and those that must hold these values
#: for OpenSim's muscle to be the same one; the rest act only with the paper law, its extensions or
#: MuJoCo's activation or passive curve (none of which is on), or are checked where they act
#: (min_activation: the tone is above it, so the active force's floor never binds;
#: mt_length_at_rest_m: unused on a host's tendon).
_CARRIED = (
    "f_max_N",
    "v_max_m_per_s",
    "optimal_fiber_length_m",
    "tendon_slack_length_m",
    "tendon_strain_at_f_max",
    "passive_strain_at_f_max",
    "pennation_at_optimal_rad",
    "fiber_damping",
    "activation_time_constant_s",
    "deactivation_time_constant_s",
)
_REQUIRED = {
    "law": "degroote2016",
    "activation_dynamics": "degroote2016",
    "passive_curve": "degroote2016",
    "force_length": False,
    "shortening_deactivation": False,
}
_INERT = (
    "stiffness_N_per_m",
    "act_a_s",
    "act_b",
    "optimal_length_m",
    "fl_shape",
    "start_length_ratio",
    "deactivation_coefficient",
    "mt_length_at_rest_m",
    "min_activation",
    "activation_smoothing_width",
    "passive_lmax",
    "passive_fpmax",
)


def refuse_unlike_opensim(name: str, m: Muscle) -> None:
    """Refuse a unit that OpenSim's DeGrooteFregly2016Muscle, as validate_opensim builds it, is not.

    Raises:
        ValueError: a field must hold another value, the tone is not above the active force's floor,
            or `Muscle` has a field this module does not know how OpenSim takes.
    """
    unknown = sorted({f.name for f in dataclasses.fields(m)} - {*_CARRIED, *_REQUIRED, *_INERT})
    if unknown:
        raise ValueError(
            f"{name}: validate.py does not know how OpenSim's muscle takes the Muscle field(s) {unknown}:"
            " carry them over (validate_opensim.build) or name them as required or inert"
        )
    wrong = {k: getattr(m, k) for k, v in _REQUIRED.items() if getattr(m, k) != v}
    if wrong:
        raise ValueError(f"{name}: OpenSim's muscle needs {_REQUIRED}, the unit has {wrong}")
    if not EXCITATION.tone > m.min_activation:
        raise ValueError(
            f"{name}: the tone {EXCITATION.tone} is not above the unit's floor ({m.min_activation})"
        )


def units(muscles: str = "*") -> tuple[pd.DataFrame, dict[str, Muscle], mujoco.MjModel]:
    """make_compliant's mapping of myoLeg and each converted muscle's unit, as the converted leg holds it.

    Returns:
        (the mapping table, muscle name -> its unit's `Muscle` read back from the converted leg
        compiled, the native leg compiled).
    """
    spec = ankle.leg_spec()
    native = ankle._compile(spec)
    with empty_prefix_quiet(), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the skipped muscles' line: their rows say why
        mapping = make_compliant(spec, muscles=muscles, model=native, **MAKE_COMPLIANT)
    converted = ankle._compile(spec)
    muscles_ = {}
    for row in mapping[mapping["converted"]].itertuples():
        m = unit_state_lib.find_unit(converted, row.prefix).muscle
        refuse_unlike_opensim(row.actuator, m)
        muscles_[row.actuator] = m
    return mapping, muscles_, native


def opensim_unit(m: Muscle) -> Unit:
    """A unit's parameters under OpenSim's names (the activation constants: `validate_opensim.Case`)."""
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


@dataclasses.dataclass(frozen=True, kw_only=True)
class Host:
    """Our side's host options: its integrator (mjtIntegrator) and step (s)."""

    integrator: int
    timestep_s: float

    @property
    def sample_every(self) -> int:
        """Steps per sample: every SAMPLE_INTERVAL_S, or every step where the step is longer."""
        return max(1, round(SAMPLE_INTERVAL_S / self.timestep_s))


#: The myo study's settings (RK4 at 0.25 ms).
STUDY_HOST = Host(integrator=int(mujoco.mjtIntegrator.mjINT_RK4), timestep_s=TIMESTEP_S)


def leg_host(native: mujoco.MjModel) -> Host:
    """myoLeg's own integrator and step (Euler at 2 ms), which a converted leg runs at."""
    return Host(integrator=int(native.opt.integrator), timestep_s=float(native.opt.timestep))


def _host(muscles: dict[str, Muscle], start_m: np.ndarray, host: Host) -> mujoco.MjModel:
    """Every unit on its own driven slider (`crosscheck_ours.add_driven_slider`), all in one model."""
    spec = crosscheck_ours.driven_spec(timestep_s=host.timestep_s, integrator=host.integrator)
    for i, (name, muscle) in enumerate(muscles.items()):
        tendon = crosscheck_ours.add_driven_slider(
            spec, name=f"{name}_", start_m=float(start_m[i]), y_m=0.05 * i
        )
        attach(spec, prefix=f"{name}/", tendon=tendon, params=muscle)
    with empty_prefix_quiet():
        return spec.compile()


def run_ours(
    muscles: dict[str, Muscle], lengths_m: np.ndarray, speeds_m_per_s: np.ndarray, host: Host = STUDY_HOST
) -> dict[str, dict]:
    """Every unit on its recorded MT length (a column per muscle, a row per host step): name -> samples."""
    names = list(muscles)
    model = _host(muscles, lengths_m[0], host)
    data = mujoco.MjData(model)
    schedule = Bursts(
        EXCITATION.onset_s,
        EXCITATION.duration_s,
        period_s=EXCITATION.period_s,
        count=EXCITATION.count,
        baseline=EXCITATION.tone,
    )
    # The Controller's default unit step ("auto"): explicit rates under RK4, implicit under Euler.
    controller = Controller(model, excitation={f"{n}/": schedule for n in names}, warn_unvalidated=False)
    plan = controller.plan(model)
    # What "auto" chose for each unit: the report says it, not assumes it.
    steps = {
        u.prefix: ("implicit" if i else "explicit")
        for u, i in zip(plan.units, plan.implicit_units, strict=True)
    }
    for i, name in enumerate(names):
        fiber = unit_law.rest_fiber_length(muscles[name], float(lengths_m[0, i]), activation=EXCITATION.tone)
        unit_state_lib.set_unit_state(model, data, f"{name}/", activation=EXCITATION.tone, ce_length_m=fiber)
    every = host.sample_every
    with installed(controller, data):
        qpos, qvel, act = crosscheck_ours.drive(
            model,
            data,
            sliders=[f"{n}_slide" for n in names],
            starts_m=lengths_m[0],
            lengths_m=lengths_m,
            speeds_m_per_s=speeds_m_per_s,
            sample_every=every,
        )
    times = np.arange(len(qpos)) * every * host.timestep_s
    excitation = schedule_lib.values(schedule, times, timestep_s=host.timestep_s)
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
            "unit_step": steps[f"{name}/"],
        }
    return out


@dataclasses.dataclass(frozen=True)
class Result:
    """The validation's tables and its cost.

    Attributes:
        table: a row per myoLeg muscle; traces: the traced muscles' forces on both sides.
        seconds: each part's seconds, and the host's step (host_step_s) and integrator (host_integrator).
    """

    table: pd.DataFrame
    traces: pd.DataFrame
    seconds: dict


def on_common_samples(name: str, ours: dict, theirs: dict) -> tuple[np.ndarray, np.ndarray]:
    """(our force, OpenSim's) at the sample times both have, up to OpenSim's last (N, N)."""
    end = theirs["time_s"][-1]
    keep = ours["time_s"] <= end + 1e-9
    stride = round((ours["time_s"][1] - ours["time_s"][0]) / SAMPLE_INTERVAL_S)
    f_ours, f_theirs = ours["tendon_force_N"][keep], theirs["tendon_force_N"][::stride]
    t_theirs = theirs["time_s"][::stride]
    if f_ours.shape != f_theirs.shape or not np.allclose(ours["time_s"][keep], t_theirs, rtol=0, atol=1e-9):
        raise ValueError(f"{name}: the two sides' samples are not on one time base")
    return f_ours, f_theirs


def force_errors(f_ours: np.ndarray, f_theirs: np.ndarray, peak_N: float) -> tuple[float, float]:
    """(worst, RMS) |F_ours - F_OpenSim| over OpenSim's peak (1, 1)."""
    diff = f_ours - f_theirs
    return float(np.max(np.abs(diff)) / peak_N), float(math.sqrt(np.mean(diff * diff)) / peak_N)


def _row(name: str, m: Muscle, ours: dict, at_host: dict, theirs: dict, reason: str) -> dict:
    peak = float(np.max(np.abs(theirs["tendon_force_N"])))
    worst, rms = force_errors(*on_common_samples(name, ours, theirs), peak)
    host_worst, host_rms = force_errors(*on_common_samples(name, at_host, theirs), peak)
    keep = ours["time_s"] <= theirs["time_s"][-1] + 1e-9
    l_norm = theirs["fiber_length_m"] / m.optimal_fiber_length_m
    v_norm = theirs["fiber_velocity_m_per_s"] / m.v_max_m_per_s
    return {
        "muscle": name,
        "converted": True,
        "f_max_N": m.f_max_N,
        "optimal_fiber_length_m": m.optimal_fiber_length_m,
        "tendon_slack_length_m": m.tendon_slack_length_m,
        "tendon_strain_at_f_max": m.tendon_strain_at_f_max,
        "pennation_at_optimal_rad": m.pennation_at_optimal_rad,
        "fiber_damping": m.fiber_damping,
        "activation_time_constant_s": m.activation_time_constant_s,
        "deactivation_time_constant_s": m.deactivation_time_constant_s,
        "mt_length_min_m": float(np.min(theirs["mt_length_m"])),
        "mt_length_max_m": float(np.max(theirs["mt_length_m"])),
        "peak_force_N": peak,
        "peak_force_over_f_max": peak / m.f_max_N,
        "force_error_max_of_peak": worst,
        "force_error_rms_of_peak": rms,
        "host_step_force_error_max_of_peak": host_worst,
        "host_step_force_error_rms_of_peak": host_rms,
        "unit_step": ours["unit_step"],
        "host_step_unit_step": at_host["unit_step"],
        "activation_error_max": float(np.max(np.abs(ours["activation"][keep] - theirs["activation"]))),
        "fiber_length_min_over_l_opt": float(np.min(l_norm)),
        "fiber_length_max_over_l_opt": float(np.max(l_norm)),
        "fiber_speed_max_over_v_max": float(np.max(np.abs(v_norm))),
        "opensim_end": reason,
        "opensim_end_s": float(theirs["time_s"][-1]),
        "within_tolerance": bool(worst <= FORCE_TOL_OF_PEAK),
        "host_step_within_tolerance": bool(host_worst <= FORCE_TOL_OF_PEAK),
        "reason": "",
    }


def _timed(seconds: dict, key: str, progress, what: str, work):
    clock = time.perf_counter()
    out = work()
    seconds[key] = time.perf_counter() - clock
    progress(f"myo --validate: {what} in {seconds[key]:.1f} s")
    return out


def simulate(muscles: str = "*", *, traced=TRACED, progress=print) -> Result:
    """Run the validation: record the gait, run every converted muscle on both sides, and table the errors."""
    seconds: dict[str, float] = {}
    n_steps = round(gait.T_END_S / TIMESTEP_S)
    step_times = np.arange(n_steps + 1) * TIMESTEP_S

    def record():
        mapping, converted, native = units(muscles)
        return mapping, converted, native, gait.record(native, list(converted), step_times)

    mapping, converted, native, (lengths, speeds) = _timed(
        seconds, "record", progress, "the leg converted and the gait recorded", record
    )
    names = list(converted)
    progress(f"myo --validate: {len(names)} muscles")
    ours = _timed(seconds, "mujoco", progress, "our side (RK4)", lambda: run_ours(converted, lengths, speeds))
    host = leg_host(native)
    ratio = host.timestep_s / TIMESTEP_S
    if abs(ratio - round(ratio)) > 1e-9:
        raise ValueError(f"myoLeg's step {host.timestep_s} s is not a whole number of {TIMESTEP_S} s steps")
    every = slice(None, None, round(ratio))
    at_host = _timed(
        seconds,
        "mujoco_host_step",
        progress,
        "our side (the host's step)",
        lambda: run_ours(converted, lengths[every], speeds[every], host),
    )

    sample = slice(None, None, STUDY_HOST.sample_every)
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
    theirs = _timed(
        seconds,
        "opensim",
        progress,
        "OpenSim's side",
        lambda: validate_opensim.run_all(cases, EXCITATION, t_end_s=gait.T_END_S),
    )

    rows, traces = [], []
    for row in mapping.itertuples():
        name = row.actuator
        if name not in converted:
            rows.append(
                {
                    "muscle": name,
                    "converted": False,
                    "within_tolerance": False,
                    "host_step_within_tolerance": False,
                    "reason": row.reason,
                }
            )
            continue
        samples, end = theirs[names.index(name)]
        rows.append(_row(name, converted[name], ours[name], at_host[name], samples, end))
    table = pd.DataFrame(rows)
    worst = table.loc[table["force_error_max_of_peak"].idxmax(), "muscle"]
    for name in dict.fromkeys((*[t for t in traced if t in converted], worst)):
        samples, _ = theirs[names.index(name)]
        n = len(samples["time_s"])
        # The host's step samples every other millisecond: NaN between.
        host_force = np.full(n, np.nan)
        stride = round(at_host[name]["time_s"][1] / SAMPLE_INTERVAL_S)
        host_force[::stride] = at_host[name]["tendon_force_N"][: len(host_force[::stride])]
        traces.append(
            pd.DataFrame(
                {
                    "muscle": name,
                    "time_s": samples["time_s"],
                    "mt_length_m": samples["mt_length_m"],
                    "excitation": samples["excitation"],
                    "opensim_force_N": samples["tendon_force_N"],
                    "mujoco_force_N": ours[name]["tendon_force_N"][:n],
                    "mujoco_host_step_force_N": host_force,
                }
            )
        )
    seconds["host_step_s"] = host.timestep_s
    seconds["host_integrator"] = mujoco.mjtIntegrator(host.integrator).name
    return Result(table=table, traces=pd.concat(traces, ignore_index=True), seconds=seconds)
