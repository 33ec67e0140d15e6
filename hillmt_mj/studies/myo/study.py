"""`hillmt myo`: the paper's question at the human ankle, run, tabled, drawn and reported.

Writes into the output folder: loads.csv (how the paper's loads were carried
over), runs.csv (one row per load and Achilles strain), traces.csv (the
triceps's summed powers and the ankle angle every 2 ms), check.csv (each
unit of one run per load against the reference on its recorded L_MT(t)),
the figures (analysis/myo.py, from those tables) and MYO.md (report.py).
"""

from __future__ import annotations

import pathlib

import numpy as np
import pandas as pd

from hillmt_mj.sim.metrics import AGREEMENT_RTOL, ATTENUATION_TOL_W
from hillmt_mj.studies.myo import ankle, runs

#: The Achilles tendon's strain at F_max swept (1): 2-10%, every triceps muscle alike.
STRAINS = (0.02, 0.04, 0.06, 0.08, 0.10)
#: The start poses (rad): the study's (runs.START_ANKLE_RAD) first, then nearer neutral, where the
#: passive force is lower but the fluid load's foot leaves the ankle's range.
STARTS = (runs.START_ANKLE_RAD, 0.1, 0.0)
#: The strain whose runs are checked against the reference (one per load).
CHECK_STRAIN = 0.06
REPORT = "MYO.md"
TABLES = ("loads.csv", "runs.csv", "traces.csv", "check.csv", "paper_central.csv")


def loads_table(a: ankle.Ankle) -> tuple[pd.DataFrame, dict]:
    """The carried-over loads, with every number they come from: (table, loads)."""
    groups = ankle.paper_central_groups()
    burst = runs.CLOCK.duration_s
    loads = ankle.human_loads(a, burst_s=burst, mu=groups["mu"], delta=groups["delta"])
    rows = [
        ("paper_mass_kg", groups["mass_kg"], "kg", "the paper's central mass"),
        ("paper_beta_kg_per_m", groups["beta_kg_per_m"], "kg/m", "the paper's central beta"),
        ("paper_ema", groups["ema"], "1", "the paper's central EMA"),
        ("mu", groups["mu"], "1", "m/EMA^2 V_max/(F_max T): inertial load"),
        ("delta", groups["delta"], "1", "beta/EMA^3 V_max^2/F_max: drag load"),
        ("burst_s", burst, "s", "T, the burst"),
        ("torque_max_N_m", a.torque_max_N_m, "N m", "sum F_max r at qpos0"),
        ("angular_v_max_rad_per_s", a.angular_v_max_rad_per_s, "rad/s", "sum F_max V_max / sum F_max r"),
        ("forefoot_radius_m", a.forefoot_radius_m, "m", "R, the MTP joint from the ankle's axis"),
        ("ankle_range_lower_rad", a.range_rad[0], "rad", "the ankle's range (plantarflexion negative)"),
        ("ankle_range_upper_rad", a.range_rad[1], "rad", "the ankle's range"),
        ("foot_inertia_kg_m2", a.foot_inertia_kg_m2, "kg m^2", "the foot's own, about the ankle"),
        ("load_inertia_kg_m2", loads["inertia_kg_m2"], "kg m^2", "mu tau_max T / omega_max"),
        ("forefoot_mass_kg", loads["mass_kg"], "kg", "(I - I_foot) / R^2"),
        ("forefoot_beta_kg_per_m", loads["beta_kg_per_m"], "kg/m", "delta tau_max / (R^3 omega_max^2)"),
    ]
    for name, f, v, r, s in zip(
        ankle.TRICEPS, a.f_max_N, a.v_max_m_per_s, a.moment_arm_m, a.tendon_slack_length_m, strict=True
    ):
        rows += [
            (f"{name}_f_max_N", f, "N", "make_compliant's mapping"),
            (f"{name}_v_max_m_per_s", v, "m/s", "make_compliant's mapping"),
            (f"{name}_moment_arm_m", r, "m", "dL/dq at qpos0"),
            (f"{name}_tendon_slack_length_m", s, "m", "make_compliant's mapping"),
        ]
    return pd.DataFrame(rows, columns=["quantity", "value", "unit", "what"]), loads


def summarize(load: str, strain: float, run: runs.Run, a: ankle.Ankle, *, start_ankle_rad: float) -> dict:
    """One run's row: the paper's metrics on the triceps's summed traces (SI units)."""
    t = run.traces
    peak = int(np.argmax(t["force_N"]))
    peak_mt, peak_ce = float(np.max(t["mt_power_W"])), float(np.max(t["ce_power_W"]))
    ratio = peak_mt / peak_ce
    min_ce_recoil = float(np.min(t["ce_power_W"][peak:]))
    if ratio > 1.0:
        classification = "amplifying"
    elif min_ce_recoil < -ATTENUATION_TOL_W:
        classification = "attenuating"
    else:
        classification = "between"
    stretch = strain * np.asarray(a.tendon_slack_length_m)
    burst_end = runs.CLOCK.onset_s + runs.CLOCK.duration_s
    in_burst = t["time_s"] <= burst_end + 1e-12
    return {
        "load": load,
        "start_ankle_rad": start_ankle_rad,
        "tendon_strain_at_f_max": strain,
        # The paper's tendon group: the stretch at F_max over V_max T, F-weighted over the triceps.
        "tendon_stretch_over_v_max_T": float(
            np.dot(a.f_max_N, stretch / (np.asarray(a.v_max_m_per_s) * runs.CLOCK.duration_s))
            / np.sum(a.f_max_N)
        ),
        "peak_mt_power_W": peak_mt,
        "peak_ce_power_W": peak_ce,
        "amplification": ratio,
        "classification": classification,
        "min_ce_power_recoil_W": min_ce_recoil,
        "peak_force_N": float(t["force_N"][peak]),
        "peak_force_over_f_max": float(t["force_N"][peak]) / float(np.sum(a.f_max_N)),
        "start_force_N": float(t["force_N"][0]),
        "recoil_onset_s": float(t["time_s"][peak] - runs.CLOCK.onset_s),
        "ankle_angle_at_onset_rad": float(np.interp(runs.CLOCK.onset_s, t["time_s"], t["ankle_angle_rad"])),
        "ankle_angle_at_burst_end_rad": float(np.interp(burst_end, t["time_s"], t["ankle_angle_rad"])),
        "min_ankle_angle_rad": float(np.min(t["ankle_angle_rad"])),
        "inside_range_over_burst": bool(np.min(t["ankle_angle_rad"][in_burst]) > a.range_rad[0]),
        "inside_range_over_run": bool(np.min(t["ankle_angle_rad"]) > a.range_rad[0]),
    }


def check(run: runs.Run, load: str, strain: float) -> list[dict]:
    """Each unit of a run against the reference driven by its recorded L_MT(t)."""
    from hillmt_mj.studies.check import prescribed

    rows = []
    for name in ankle.TRICEPS:
        result = prescribed.check_unit(run.model, run.recording, name + "/", tolerance=AGREEMENT_RTOL)
        rows.append(
            {
                "load": load,
                "tendon_strain_at_f_max": strain,
                "unit": name,
                **{f"{k}_error": v for k, v in result.errors.items()},
                "tolerance": result.tolerance,
                "passed": result.passed,
            }
        )
    return rows


def simulate(*, strains=STRAINS, starts=STARTS, check_strain=CHECK_STRAIN, progress: bool = False):
    """Run the sweep: (loads table, runs table, traces table, check table)."""
    a = ankle.measure()
    loads_frame, loads = loads_table(a)
    cases = [(q0, load, s) for q0 in starts for load in ankle.LOADS for s in strains]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), desc="hillmt myo", unit="run")
    rows, traces, checks = [], [], []
    for q0, load, strain in cases:
        r = runs.run(
            start_ankle_rad=q0,
            load=load,
            strain=strain,
            mass_kg=loads["mass_kg"] if load == "inertial" else 0.0,
            beta_kg_per_m=loads["beta_kg_per_m"] if load == "fluid" else 0.0,
        )
        rows.append(summarize(load, strain, r, a, start_ankle_rad=q0))
        frame = pd.DataFrame(
            {
                k: r.traces[k]
                for k in ("time_s", "ankle_angle_rad", "force_N", "mt_power_W", "ce_power_W", "see_power_W")
            }
        )
        frame.insert(0, "tendon_strain_at_f_max", strain)
        frame.insert(0, "load", load)
        if q0 == starts[0]:  # the figures draw the study's start pose's traces only
            traces.append(frame)
        if np.isclose(strain, check_strain) and q0 == starts[0]:
            checks += check(r, load, strain)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return (
        loads_frame,
        pd.DataFrame(rows),
        pd.concat(traces, ignore_index=True),
        pd.DataFrame(checks),
        paper_central(),
    )


def paper_central() -> pd.DataFrame:
    """The paper's own model at its central condition (the loads' source), on the engine: one row."""
    from hillmt_mj.params import Params
    from hillmt_mj.sim import runs as sim_runs

    g = ankle.paper_central_groups()
    p = Params(mass_kg=g["mass_kg"], beta_kg_per_m=g["beta_kg_per_m"], ema=g["ema"])
    m = sim_runs.run(p).metrics
    return pd.DataFrame(
        [
            {
                "mass_kg": p.mass_kg,
                "beta_kg_per_m": p.beta_kg_per_m,
                "ema": p.ema,
                "peak_force_over_f_max": m.peak_force_N / p.f_max_N,
                "amplification": m.amplification,
                "classification": m.classification,
                "inertial_drag_ratio": m.inertial_drag_ratio,
                "recoil_onset_s": m.recoil_onset_s,
            }
        ]
    )


def run(out, *, command: list[str], progress: bool = True) -> pathlib.Path:
    """Run the study and write its tables, figures and report into `out`; returns the report's path."""
    from hillmt_mj.analysis import myo as figures
    from hillmt_mj.studies.myo import report

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name, frame in zip(TABLES, simulate(progress=progress), strict=True):
        frame.to_csv(out / name, index=False, float_format="%.6g")
    figures.make(out, out)
    path = out / REPORT
    path.write_text(report.render(out))
    return path
