"""MYO.md, rendered from the study's saved tables only (so a test can check the committed copy)."""

from __future__ import annotations

import pathlib

import pandas as pd

from hillmt_mj.params import Params
from hillmt_mj.studies.generated import header
from hillmt_mj.studies.myo.runs import START_ANKLE_RAD

COMMITTED_DIR = "docs/myo"


def _value(loads: pd.DataFrame, name: str) -> float:
    return float(loads.set_index("quantity").loc[name, "value"])


def switch_strain(rows: pd.DataFrame):
    """Where amplification crosses 1 along the strain (linear between sweep points); None if it does not."""
    x, y = rows["tendon_strain_at_f_max"].to_numpy(), rows["amplification"].to_numpy() - 1.0
    for i in range(len(x) - 1):
        if y[i] == 0.0:
            return float(x[i])
        if y[i] * y[i + 1] < 0.0:
            return float(x[i] - y[i] * (x[i + 1] - x[i]) / (y[i + 1] - y[i]))
    return None


def _switch(load: str, rows: pd.DataFrame) -> str:
    best = rows.loc[rows["amplification"].idxmax()]
    top = (
        f" largest amplification {best['amplification']:.3f} at {100 * best['tendon_strain_at_f_max']:g}%"
        f" (stretch / V_max T {best['tendon_stretch_over_v_max_T']:.3f});"
        f" smallest {rows['amplification'].min():.3f}"
    )
    s = switch_strain(rows)
    lo, hi = (100 * rows["tendon_strain_at_f_max"].agg(["min", "max"])).tolist()
    if s is None:
        side = "at every strain" if (rows["amplification"] > 1).all() else "at no strain"
        return f"- {load}: no switch between {lo:g}% and {hi:g}%: the tendon amplifies {side};{top}."
    return f"- {load}: the tendon switches at a strain of {100 * s:.2f}% (linear between points);{top}."


def _answer(runs: pd.DataFrame) -> str:
    """The headline, in bold: per load, whether the tendon amplifies, over what range, and any switch."""
    parts = []
    for load, rows in runs.groupby("load", sort=False):
        amp = rows["amplification"]
        s = switch_strain(rows)
        if s is not None:
            verdict = f"switches from amplifying to not at {100 * s:.2f}% strain"
        elif (amp > 1).all():
            verdict = "amplifies at every strain"
        else:
            verdict = "amplifies at no strain"
        best = rows.loc[amp.idxmax(), "tendon_strain_at_f_max"]
        parts.append(
            f"{load.capitalize()} load: the tendon {verdict} (amplification {amp.min():.3f} to"
            f" {amp.max():.3f}, largest at {100 * best:g}%)"
        )
    return "**" + ". ".join(parts) + ".**"  # one sentence per load, in the table's order


def _other_switches(every: pd.DataFrame) -> list[str]:
    """A line on the headline's dependence on the start pose: the other starts' switches, if any."""
    found = []
    for (load, q0), rows in every.groupby(["load", "start_ankle_rad"], sort=False):
        s = switch_strain(rows.sort_values("tendon_strain_at_f_max"))
        if q0 != START_ANKLE_RAD and s is not None:
            found.append(f"from {q0:g} rad the {load} load's tendon switches at {100 * s:.2f}%")
    if not found:
        return ["The other start poses change no verdict (The start pose, below).", ""]
    return [f"The start pose matters: {'; '.join(found)} (The start pose, below).", ""]


def _starts(every: pd.DataFrame) -> list[str]:
    """The start pose's section: amplification per load, start and strain, with the range kept or not."""
    strains = sorted(every["tendon_strain_at_f_max"].unique())
    lines = [
        "## The start pose",
        "",
        f"The study starts dorsiflexed {START_ANKLE_RAD:g} rad so that the fluid load's foot stays inside the"
        " ankle's range; nearer neutral the passive force is lower. Amplification at each strain (an"
        " asterisk: the ankle left its range during the run; a dagger: during the burst):",
        "",
        "| load | start (rad) | " + " | ".join(f"{100 * x:g}%" for x in strains) + " | switch |",
        "|---|---|" + "---|" * len(strains) + "---|",
    ]
    for (load, q0), rows in every.groupby(["load", "start_ankle_rad"], sort=False):
        rows = rows.sort_values("tendon_strain_at_f_max")
        cells = []
        for r in rows.itertuples():
            mark = "" if r.inside_range_over_run else ("\\*" if r.inside_range_over_burst else "\\*†")
            cells.append(f"{r.amplification:.3f}{mark}")
        s = switch_strain(rows)
        switch = "none" if s is None else f"{100 * s:.2f}%"
        lines.append(f"| {load} | {q0:g} | " + " | ".join(cells) + f" | {switch} |")
    lines.append("")
    return lines


def render(tables_dir) -> str:
    """The report's Markdown from loads.csv, runs.csv and check.csv in tables_dir."""
    d = pathlib.Path(tables_dir)
    loads = pd.read_csv(d / "loads.csv")
    every = pd.read_csv(d / "runs.csv")
    runs = every[every["start_ankle_rad"] == START_ANKLE_RAD]
    checks = pd.read_csv(d / "check.csv")
    paper = pd.read_csv(d / "paper_central.csv").iloc[0]
    v = lambda name: _value(loads, name)  # noqa: E731
    pm = Params()  # the paper's muscle
    stretch = pm.f_max_N / pm.stiffness_N_per_m
    lines = [
        header("myo", COMMITTED_DIR),
        "",
        "# The paper's question at the human ankle: does the Achilles tendon amplify ankle power?",
        "",
        "MyoSuite's myoLeg (myo-sim's `myolegs`) cut to one degree of freedom, the right ankle: every other"
        " joint deleted (its body welded to its parent, the pelvis to the world) with the knee's 14 joint"
        " equalities, the knee held at qpos0 (extended), the MTP joint welded; every actuator but the triceps"
        " surae deleted. soleus_r, gasmed_r and gaslat_r made compliant (`make_compliant`, De Groote 2016)"
        " at one Achilles strain at F_max for all three. No gravity, no contact (the paper's load has"
        " neither). RK4 at 2.5e-4 s (the unit's validated range), sampled every 2 ms. The paper's burst:"
        " full excitation for 100 ms from 10 ms; the run ends at 150 ms. The ankle starts at rest dorsiflexed"
        f" {START_ANKLE_RAD:g} rad (its range: {v('ankle_range_lower_rad'):.3f} to"
        f" {v('ankle_range_upper_rad'):.3f} rad, plantarflexion negative), each fibre in force equilibrium"
        " there (passive force included).",
        "",
        f"Generated by `hillmt myo`; every number below is computed from the tables beside this file"
        f" ({len(every)} runs: {every['load'].nunique()} loads x {every['tendon_strain_at_f_max'].nunique()}"
        f" Achilles strains at F_max, the same strain for the three tendons, x"
        f" {every['start_ankle_rad'].nunique()} start poses; the study's is {START_ANKLE_RAD:g} rad).",
        "",
        _answer(runs),
        "",
        *_other_switches(every),
        "## The loads, carried over from the paper",
        "",
        f"The paper's central condition ({1e3 * v('paper_mass_kg'):g} g, beta {v('paper_beta_kg_per_m'):g}"
        f" kg/m, EMA {v('paper_ema'):g}; F_max {pm.f_max_N:g} N, V_max {pm.v_max_m_per_s:g} m/s,"
        f" T = {1e3 * v('burst_s'):g} ms) split into its two loads, each as a dimensionless group of the"
        " muscle's F_max and V_max:",
        "",
        f"- inertial: mu = (m/EMA^2) V_max / (F_max T) = {v('mu'):.4g}, the time the mass the muscle sees"
        " takes to reach V_max under F_max, over the burst;",
        f"- fluid: delta = (beta/EMA^3) V_max^2 / F_max = {v('delta'):.4g}, the drag at V_max over F_max.",
        "",
        "At the ankle the muscle's F_max and V_max become the triceps's torque tau_max = sum F_max r ="
        f" {v('torque_max_N_m'):.1f} N m and speed omega_max = sum F_max V_max / tau_max ="
        f" {v('angular_v_max_rad_per_s'):.2f} rad/s (moment arms dL/dq at qpos0). The load inertia"
        f" I = mu tau_max T / omega_max = {v('load_inertia_kg_m2'):.4g} kg m^2 is the foot's own"
        f" ({v('foot_inertia_kg_m2'):.4g} kg m^2) plus a point mass of"
        f" **{v('forefoot_mass_kg'):.2f} kg** at the forefoot (the MTP joint,"
        f" R = {1e3 * v('forefoot_radius_m'):.1f} mm from the ankle's axis); the fluid load is drag"
        " beta |v| v at the same point (`add_drag`), beta R^3 omega_max^2 = delta tau_max:"
        f" **beta = {v('forefoot_beta_kg_per_m'):.1f} kg/m**, on the foot's own inertia alone. No"
        " coefficient was chosen for its result. The tendon's own group, its stretch at F_max over"
        f" V_max T (the paper's {1e3 * stretch:.3g} mm / {1e3 * pm.v_max_m_per_s * v('burst_s'):.3g} mm"
        f" = {stretch / (pm.v_max_m_per_s * v('burst_s')):.2f}), is the sweep's variable: its"
        " F_max-weighted value is in the table.",
        "",
        "The paper's own model at that central condition (paper_central.csv, this repository's engine):"
        f" peak force {paper['peak_force_over_f_max']:.3f} F_max, amplification {paper['amplification']:.3f}"
        f" ({paper['classification']}), inertial/drag force ratio {paper['inertial_drag_ratio']:.3g}, recoil"
        f" {1e3 * paper['recoil_onset_s']:.0f} ms after onset. Its amplification is over the CE power limit"
        " (Eq. 7's); here, with the De Groote curves, it is over the run's own peak CE power.",
        "",
        f"## Results (start {START_ANKLE_RAD:g} rad)",
        "",
        "Amplification is the triceps's peak MT power (summed over the three units: the ankle's power) over"
        " its peak CE power. Classified as the paper does (hillmt_mj/sim/metrics.py): amplifying above 1,"
        " attenuating when the CE absorbs power during recoil (after peak force), between otherwise.",
        "",
        "| load | strain at F_max | stretch / V_max T | peak MT power (W) | peak CE power (W) | amplification"
        " | class | peak force / F_max | recoil onset (ms) | ankle at burst end (rad) | lowest ankle (rad)"
        " | in range: burst | in range: run |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in runs.itertuples():
        lines.append(
            f"| {r.load} | {100 * r.tendon_strain_at_f_max:g}% | {r.tendon_stretch_over_v_max_T:.3f}"
            f" | {r.peak_mt_power_W:.1f} | {r.peak_ce_power_W:.1f} | {r.amplification:.3f} |"
            f" {r.classification}"
            f" | {r.peak_force_over_f_max:.3f} | {1e3 * r.recoil_onset_s:.0f}"
            f" | {r.ankle_angle_at_burst_end_rad:.3f} | {r.min_ankle_angle_rad:.3f}"
            f" | {'yes' if r.inside_range_over_burst else 'no'} |"
            f" {'yes' if r.inside_range_over_run else 'no'} |"
        )
    lines += ["", "**Where it switches.**", ""]
    for load, rows in runs.groupby("load", sort=False):
        lines.append(_switch(load, rows))
    start = runs["start_force_N"]
    fluid = runs[runs["load"] == "fluid"]
    moved = START_ANKLE_RAD - fluid["ankle_angle_at_onset_rad"]
    lines += [
        "",
        f"**Passive force at the start.** The triceps start with {start.min():.0f}-{start.max():.0f} N"
        f" (the De Groote passive fibre force at {START_ANKLE_RAD:g} rad of dorsiflexion with the knee"
        " extended, held by the"
        " tendon in equilibrium): the paper's model starts with none. Nothing holds the foot against it, so"
        " it plantarflexes the foot before the burst's onset, most where the foot's inertia alone resists"
        f" (the fluid load: {moved.min():.3f} to {moved.max():.3f} rad of plantarflexion by the onset,"
        " against"
        f" {START_ANKLE_RAD - runs[runs['load'] == 'inertial']['ankle_angle_at_onset_rad'].min():.4f} rad"
        " at most with the forefoot mass); at 2% strain this passive release is the CE's large negative"
        " power before"
        " onset in the power figure. The peaks of the table come after onset.",
        "",
        "![amplification against strain](myo_amplification.png)",
        "",
        "![triceps power over time](myo_power.png)",
        "",
        *_starts(every),
        "## Assumptions",
        "",
        "- One degree of freedom: every joint but the right ankle deleted (welded), the knee extended at"
        " qpos0, the pelvis fixed; the gastrocnemii's knee moment does nothing.",
        "- Only the triceps surae act: the other muscles, ankle dorsiflexors included, are deleted, so no"
        " antagonist's passive force resists the foot.",
        "- No gravity and no contact, as the paper's load; the ankle's joint limit is MuJoCo's (soft).",
        "- One strain for the three tendons (the Achilles's), the De Groote law's other curves as"
        " make_compliant maps them; the De Groote activation with myoLeg's time constants (dynprm).",
        "- Amplification is over the run's own peak CE power: the paper's Eq. 7 CE power limit does not"
        " apply to the De Groote force-velocity curve.",
        "- The fluid load is drag alone on the foot's own inertia (no added mass); the inertial load is a"
        " point mass with no drag.",
        "",
        "## Reference check",
        "",
        "Each unit of one run per load against the reference ODE driven by its recorded L_MT(t)"
        " (`hillmt_mj.studies.check.prescribed.check_unit`, which `assert_unit_matches_reference` wraps):"
        " the largest difference over each trace's peak (force, CE power) or range (CE length).",
        "",
        "| load | strain | unit | force | CE length | CE power | tolerance | passed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in checks.itertuples():
        lines.append(
            f"| {r.load} | {100 * r.tendon_strain_at_f_max:g}% | {r.unit} | {r.force_N_error:.2g}"
            f" | {r.ce_length_m_error:.2g} | {r.ce_power_W_error:.2g} | {r.tolerance:g}"
            f" | {'yes' if r.passed else 'no'} |"
        )
    lines += [
        "",
        "Tables beside this file: loads.csv (every number of the carry-over), runs.csv, traces.csv (every"
        " 2 ms), check.csv.",
        "",
    ]
    return "\n".join(lines)
