"""The frog study: free body against fixed body, at the paper's three EMAs, and the kick's energy budget.

`hillmt swim-study --out DIR` runs it (`run`): it writes the tables
(`study.csv`, and per body at the Xenopus condition `traces_{body}.csv` and
`budget_{body}.csv`), then draws the figures from those tables alone
(`draw`, which never simulates) and writes FROG.md from them (`report`).

EMA is varied through the in-lever r (5, 2.5, 1.25 mm) with the out-lever
held at the foot's R = 5 cm, so that the frog's body and the hip's inertia
m R^2 stay the same; with the body fixed only the ratio r/R matters, as in
the paper.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pandas as pd

from hillmt_mj.analysis.plotting import COLORS, LIMIT_STYLE, STYLE, save
from hillmt_mj.params import PAPER_EMAS, Params
from hillmt_mj.physics import muscle
from hillmt_mj.studies import generated
from hillmt_mj.sweeps.folder import write_atomically

#: The frog's out-lever, hip to foot fin centre (m): mjcf/frog.xml.
OUT_LEVER_M = 0.05
#: Every this many steps go into the trace and budget tables.
TABLE_EVERY = 10
BUDGET_PARTS = ("see_energy_J", "limb_kinetic_J", "body_kinetic_J", "foot_drag_J", "body_drag_J")
BUDGET_LABELS = {
    "see_energy_J": "SEE elastic energy",
    "limb_kinetic_J": "limb kinetic energy",
    "body_kinetic_J": "body kinetic energy",
    "foot_drag_J": "foot drag (into the water)",
    "body_drag_J": "body drag (into the water)",
}
BODY_STYLES = {"fixed": {"color": "0.45", "ls": "--"}, "free": {"color": "#1a9641", "ls": "-"}}


def condition(ema: float) -> Params:
    """The Xenopus limb at an EMA, varied through the in-lever (R = 5 cm)."""
    return Params(ema=ema, in_lever_m=ema * OUT_LEVER_M)


def run(out: pathlib.Path, *, emas=PAPER_EMAS) -> None:
    """Simulate the study, write its tables, then its figures and FROG.md from them."""
    from hillmt_mj.sim.metrics import worst_scaled_error
    from hillmt_mj.sim.runs import run as run_one
    from hillmt_mj.studies.frog import frog

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for ema in emas:
        params = condition(ema)
        reference = run_one(params, engine_name="reference").metrics
        for body in frog.BODIES:
            swim = frog.simulate(frog.Frog(params=params, body=body))
            summary = frog.summary(swim)
            budget = frog.budget(swim)
            left, right = summary["units"]["left/"], summary["units"]["right/"]
            asym = max(abs(left[k] - right[k]) for k in left if isinstance(left[k], float))
            row = {
                "body": body,
                "ema": ema,
                "in_lever_m": params.in_lever_m,
                "out_lever_m": params.out_lever_m,
                **left,
                "left_right_max_difference": asym,
                "body_displacement_m": summary["body_displacement_m"],
                "body_max_displacement_m": float(np.max(swim.body_position_m)),
                "body_peak_speed_m_per_s": summary["body_peak_speed_m_per_s"],
                "hip_turn_at_end_rad": float(swim.states["left/"].load_position_m[-1] / params.out_lever_m),
                "reference_peak_mt_power_W": reference.peak_mt_power_W,
                "reference_classification": reference.classification,
                "worst_scaled_error_vs_reference": worst_scaled_error(swim.metrics["left/"], reference),
                "budget_ce_work_J": float(budget.ce_work_J[-1]),
                **{f"budget_{part}": float(getattr(budget, part)[-1]) for part in BUDGET_PARTS},
                "budget_residual_J": float(budget.residual_J[-1]),
                "budget_closure": budget.closure,
                "timestep_s": swim.frog.timestep_s,
            }
            rows.append(row)
            if np.isclose(ema, 0.1):
                frog.trace_frame(swim).iloc[::TABLE_EVERY].to_csv(
                    out / f"traces_{body}.csv", index=False, float_format="%.10g"
                )
                budget.to_frame().iloc[::TABLE_EVERY].to_csv(
                    out / f"budget_{body}.csv", index=False, float_format="%.10g"
                )
    pd.DataFrame(rows).to_csv(out / "study.csv", index=False, float_format="%.10g")
    draw(out)
    report(out)


def swim_figure(frame: pd.DataFrame, *, title: str = ""):
    """One kick, from `frog.trace_frame`'s table: the left unit's powers, and the body and foot speeds."""
    import matplotlib.pyplot as plt

    t_ms = frame["time_s"] * 1e3
    limit_W, _ = muscle.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(2, 1, figsize=(6.0, 5.0), sharex=True)
        ax = axes[0]
        ax.plot(t_ms, frame["left/mt_power_W"] * 1e3, color=COLORS["mt"], ls="--", label="MT")
        ax.plot(t_ms, frame["left/ce_power_W"] * 1e3, color=COLORS["ce"], label="CE")
        ax.fill_between(
            t_ms, frame["left/see_power_W"] * 1e3, color=COLORS["see"], alpha=0.3, lw=0, label="SEE"
        )
        ax.axhline(limit_W * 1e3, label="CE power limit", **LIMIT_STYLE)
        ax.set_ylabel("left unit power (mW)")
        ax.legend(loc="upper right")
        ax = axes[1]
        ax.plot(t_ms, frame["body_velocity_m_per_s"], color="#1a9641", label="body (swimming direction)")
        ax.plot(
            t_ms, frame["left/load_velocity_m_per_s"], color=COLORS["drag"], label="left foot, water-relative"
        )
        ax.set_ylabel("velocity (m/s)")
        ax.set_xlabel("time (ms)")
        ax.legend(loc="upper right")
        if title:
            fig.suptitle(title)
        fig.tight_layout()
    return fig


def draw(out: pathlib.Path) -> list[str]:
    """The study's figures, from its saved tables only."""
    import matplotlib.pyplot as plt

    out = pathlib.Path(out)
    study = pd.read_csv(out / "study.csv")
    traces = {body: pd.read_csv(out / f"traces_{body}.csv") for body in BODY_STYLES}
    budgets = {body: pd.read_csv(out / f"budget_{body}.csv") for body in BODY_STYLES}
    limit_W, _ = muscle.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)
    written = []
    with plt.rc_context(STYLE):
        # 1. The Xenopus kick, body fixed and free.
        fig, axes = plt.subplots(3, 1, figsize=(6.0, 7.0), sharex=True)
        for body, frame in traces.items():
            t_ms = frame["time_s"] * 1e3
            style = BODY_STYLES[body]
            axes[0].plot(t_ms, frame["left/mt_power_W"] * 1e3, label=f"MT, body {body}", **style)
            axes[0].plot(
                t_ms,
                frame["left/ce_power_W"] * 1e3,
                color=COLORS["ce"],
                ls=style["ls"],
                lw=0.8,
                label=f"CE, body {body}",
            )
            axes[1].plot(t_ms, frame["left/load_velocity_m_per_s"], label=f"body {body}", **style)
            axes[2].plot(t_ms, frame["body_position_m"] * 1e3, label=f"body {body}", **style)
        axes[0].axhline(limit_W * 1e3, label="CE power limit", **LIMIT_STYLE)
        axes[0].set_ylabel("left unit power (mW)")
        axes[1].set_ylabel("foot velocity\nrelative to water (m/s)")
        axes[2].set_ylabel("body displacement (mm)")
        axes[2].set_xlabel("time (ms)")
        for ax in axes:
            ax.legend(loc="upper right", fontsize=7)
        fig.suptitle("Xenopus condition (m = 3 g, β = 0.25 kg/m, EMA = 0.1): body fixed vs free")
        fig.tight_layout()
        written += save(fig, out / "kick.png")

        # 2. Across EMA: peak MT power and amplification, free vs fixed.
        fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.2))
        width = 0.38
        emas = sorted(study["ema"].unique(), reverse=True)
        x = np.arange(len(emas))
        for i, body in enumerate(BODY_STYLES):
            rows = study[study["body"] == body].set_index("ema").loc[emas]
            color = BODY_STYLES[body]["color"]
            axes[0].bar(x + (i - 0.5) * width, rows["peak_mt_power_W"] * 1e3, width, color=color, label=body)
            bars = axes[1].bar(x + (i - 0.5) * width, rows["amplification"], width, color=color, label=body)
            for bar, cls in zip(bars, rows["classification"], strict=True):
                axes[1].annotate(
                    cls,
                    (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                    ha="center",
                    va="bottom",
                    fontsize=6,
                )
        axes[0].axhline(limit_W * 1e3, **LIMIT_STYLE)
        axes[1].axhline(1.0, **LIMIT_STYLE)
        for ax in axes:
            ax.set_xticks(x, [f"{e:g}" for e in emas])
            ax.set_xlabel("EMA (in-lever varied, R = 5 cm)")
            ax.legend(title="body", loc="lower left", fontsize=7)
        axes[0].set_ylabel("peak MT power (mW)")
        axes[1].set_ylabel("amplification (peak MT / CE limit)")
        fig.tight_layout()
        written += save(fig, out / "ema.png")

        # 3. The energy budget of the kick.
        fig, axes = plt.subplots(1, 2, figsize=(8.0, 3.4), sharey=True)
        for ax, (body, frame) in zip(axes, budgets.items(), strict=True):
            t_ms = frame["time_s"] * 1e3
            ax.stackplot(
                t_ms,
                *(frame[p] * 1e3 for p in BUDGET_PARTS),
                labels=[BUDGET_LABELS[p] for p in BUDGET_PARTS],
                colors=[COLORS["see"], COLORS["inertial"], "#1a9641", COLORS["drag"], "#91bfdb"],
            )
            ax.plot(t_ms, frame["ce_work_J"] * 1e3, color="black", ls="--", label="CE work")
            ax.set_title(f"body {body}")
            ax.set_xlabel("time (ms)")
        axes[0].set_ylabel("energy, running total (mJ)")
        axes[1].legend(loc="upper left", fontsize=7)
        fig.tight_layout()
        written += save(fig, out / "budget.png")
    return written


def _mw(value_W: float) -> str:
    return f"{value_W * 1e3:.1f}"


def report(out: pathlib.Path) -> pathlib.Path:
    """FROG.md, from the saved tables only."""
    out = pathlib.Path(out)
    study = pd.read_csv(out / "study.csv")
    by = {(r.body, r.ema): r for r in study.itertuples()}
    fixed, free = by[("fixed", 0.1)], by[("free", 0.1)]
    lines = [
        generated.header("swim-study", "docs/frog"),
        "",
        "# A swimming frog built from the unit",
        "",
        "Made by `hillmt swim-study --out docs/frog` (tables, figures and this page; the figures",
        "and this page are drawn from the tables alone). The frog is `mjcf/frog.xml`, assembled",
        "by `hillmt_mj/frog.py` with `hillmt_mj.attach` (one unit per hip) and `hillmt_mj.add_drag`",
        "(both feet and the torso); each limb is the paper's Xenopus limb: virtual mass 3 g at the",
        "foot, foot drag β = 0.25 kg/m, out-lever R = 5 cm. Both units get the paper's excitation,",
        "100 ms from 0.1 s, and the run lasts the paper's 0.6 s (RK4, 1e-4 s). The torso (24 g, the",
        "frog 30 g in all) slides along the swimming direction, or is held still (body fixed: the",
        "paper's condition). Torso drag is an assumption: frontal area 4 cm², C_d = 0.25,",
        "β = 0.05 kg/m. Gravity is off: the frog is taken as neutrally buoyant. EMA is varied through",
        "the in-lever r (5, 2.5 and 1.25 mm) with the foot held at R = 5 cm, so that the frog and",
        "its hips' inertia m R² stay the same; with the body fixed only r/R matters, as in the paper.",
        "",
        "![the frog mid-kick](frog.png)",
        "",
        "## Body fixed: the paper's model",
        "",
        "With the torso held still, each limb is the paper's pulley and plate, and its metrics agree",
        "with the scipy reference of the standalone model (worst scaled error, ≤ 1 agrees to 0.5%):",
        "",
        "| EMA | in-lever r (mm) | peak MT power (mW) | reference (mW) | worst scaled error | class"
        " | reference class |",
        "|---|---|---|---|---|---|---|",
    ]
    for ema in sorted(study["ema"].unique(), reverse=True):
        r = by[("fixed", ema)]
        lines.append(
            f"| {ema:g} | {r.in_lever_m * 1e3:g} | {_mw(r.peak_mt_power_W)}"
            f" | {_mw(r.reference_peak_mt_power_W)} | {r.worst_scaled_error_vs_reference:.2g}"
            f" | {r.classification} | {r.reference_classification} |"
        )
    lines += [
        "",
        "## Body free against body fixed",
        "",
        "| EMA | body | peak MT power (mW) | peak CE power (mW) | peak SEE power (mW) | amplification"
        " | class | peak force (N) | body displacement at 0.6 s (mm) | max displacement (mm)"
        " | peak body speed (m/s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for ema in sorted(study["ema"].unique(), reverse=True):
        for body in ("fixed", "free"):
            r = by[(body, ema)]
            lines.append(
                f"| {ema:g} | {body} | {_mw(r.peak_mt_power_W)} | {_mw(r.peak_ce_power_W)}"
                f" | {_mw(r.peak_see_power_W)} | {r.amplification:.3f} | {r.classification}"
                f" | {r.peak_force_N:.3f} | {r.body_displacement_m * 1e3:.1f}"
                f" | {r.body_max_displacement_m * 1e3:.1f} | {r.body_peak_speed_m_per_s:.3f} |"
            )
    change = {
        ema: by[("free", ema)].peak_mt_power_W / by[("fixed", ema)].peak_mt_power_W - 1.0
        for ema in study["ema"].unique()
    }
    force = {
        ema: by[("free", ema)].peak_force_N / by[("fixed", ema)].peak_force_N - 1.0
        for ema in study["ema"].unique()
    }
    changed = [
        f"EMA {e:g} ({by[('fixed', e)].classification} → {by[('free', e)].classification})"
        for e in sorted(study["ema"].unique(), reverse=True)
        if by[("free", e)].classification != by[("fixed", e)].classification
    ]
    asym = study["left_right_max_difference"].max()
    lines += [
        "",
        "Letting the body move changes the peak MT power by "
        + ", ".join(f"{change[e] * 100:+.1f}% at EMA {e:g}" for e in sorted(change, reverse=True))
        + ", and the peak MT force by "
        + ", ".join(f"{force[e] * 100:+.1f}%" for e in sorted(force, reverse=True))
        + ". The classification "
        + (f"changes at {', '.join(changed)}." if changed else "is the same as with the body fixed.")
        + " The load is lighter: with the body free, the body carries the foot forwards while the",
        "hip sweeps it backwards, so the foot meets the water more slowly for the same hip speed",
        "(the middle panel below) and the drag β v² it pulls against is smaller, much as a smaller β",
        "would be. In the paper a lighter drag load raises the MT power most at the low EMAs",
        "(Fig. 4B at 3 g), and that is where the free body gains most here. Left and right agree"
        + (" exactly in every metric." if asym == 0 else f" to {asym:.1g} in every metric."),
        "",
        "The body does not keep what it gained. The paper's CE has no force-length limit, so the hip",
        f"keeps turning after the excitation ends: {free.hip_turn_at_end_rad:.2f} rad by 0.6 s at the"
        f" Xenopus condition (body fixed: {fixed.hip_turn_at_end_rad:.2f} rad). The limbs start folded",
        "forwards, so for the first half-turn each foot moves backwards through the water and pushes",
        "the body on; past it the feet swing forwards again and pull it back. The body's furthest",
        f"point is {free.body_max_displacement_m * 1e3:.1f} mm, its displacement at 0.6 s"
        f" {free.body_displacement_m * 1e3:.1f} mm. A frog's joints stop this;",
        "the model has no joint limit, to stay the paper's model.",
        "",
        "![kick](kick.png)",
        "",
        "![EMA](ema.png)",
        "",
        "## The energy budget of the kick",
        "",
        "Running totals over the kick, both limbs together: the CE's net work (the integral of CE",
        "power) goes into SEE elastic energy, the kinetic energy of the limbs and of the torso",
        "(world frame, from MuJoCo's body velocities), and the water (the integral of β |v|³ at",
        "each foot and at the torso). At 0.6 s (mJ):",
        "",
        "| EMA | body | CE work | SEE | limbs' kinetic | body kinetic | foot drag | body drag | residual"
        " | closure (max residual / max CE work) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for ema in sorted(study["ema"].unique(), reverse=True):
        for body in ("fixed", "free"):
            r = by[(body, ema)]
            parts = [
                r.budget_ce_work_J,
                r.budget_see_energy_J,
                r.budget_limb_kinetic_J,
                r.budget_body_kinetic_J,
                r.budget_foot_drag_J,
                r.budget_body_drag_J,
                r.budget_residual_J,
            ]
            lines.append(
                f"| {ema:g} | {body} | "
                + " | ".join(f"{p * 1e3:.4f}" for p in parts)
                + f" | {r.budget_closure:.1e} |"
            )
    lines += [
        "",
        f"The budget closes to {study['budget_closure'].max():.1e} of the CE's work in every run (the test",
        "asks for 1%). With the body free, the water takes "
        f"{free.budget_body_drag_J / free.budget_ce_work_J * 100:.1f}% of the CE's work through the torso's"
        f" drag and the torso ends with {free.budget_body_kinetic_J / free.budget_ce_work_J * 100:.2f}% as"
        " kinetic energy; nearly all the rest went into the water at the feet.",
        "",
        "![budget](budget.png)",
        "",
        "## Tables",
        "",
        "- `study.csv`: one row per EMA and body: the left unit's metrics (the names of `hillmt simulate`),",
        "  the body's motion, the reference's values for the standalone model and the budget at 0.6 s.",
        "- `traces_{fixed,free}.csv`: the Xenopus kick, every 10th step (`hillmt swim --trace`'s columns).",
        "- `budget_{fixed,free}.csv`: the budget's running totals, every 10th step.",
        "",
    ]
    path = out / "FROG.md"
    write_atomically(path, "\n".join(lines))
    return path
