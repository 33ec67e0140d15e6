"""The frog study: does a moving body move the plantaris between attenuating and amplifying?

`hillmt swim-study --out DIR` runs it (`run`): the frog of `frog.Frog`, body
free and body fixed, at the plantaris' ankle EMA across its published range
(`EMAS`, Richards & Clemente 2013), three strokes each, and the period sweep
(`period_study`). It writes the tables (`study.csv`, `strokes.csv`,
`periods.csv`, and at `TRACE_EMA` `traces_{body}.csv` and `budget_free.csv`),
then draws the figures from those tables alone (`draw`, which never
simulates) and writes FROG.md from them (`report`).
Nothing is tuned: every coefficient is `anatomy`'s or mjcf/frog.xml's (docs/frog/SOURCES.md).
"""

from __future__ import annotations

import functools
import pathlib

import numpy as np
import pandas as pd

from hillmt_mj.analysis.plotting import COLORS, LIMIT_STYLE, STYLE, save
from hillmt_mj.studies import generated
from hillmt_mj.studies.frog import period_study, published, steps
from hillmt_mj.sweeps.folder import write_atomically

#: The plantaris' ankle EMA: Richards & Clemente (2013)'s 0.050-0.087 (gear ratio 20-11.5) and the default.
EMAS = (0.05, 0.07, 0.087)
#: The EMA of the trace and budget tables (the frog's default, `anatomy.PLANTARIS_ANKLE_EMA`).
TRACE_EMA = 0.07
BODY_NAMES = ("free", "fixed")
#: Strokes the frog with the plantaris on its joints swims (joints.csv, beside the default's
#: path): enough to tell a start's transient from the steady cycle.
JOINTS_STROKES = 10
#: The unit the study is about, and its mirror.
UNIT, MIRROR = "left/plantaris/", "right/plantaris/"
#: Every this many steps go into the trace and budget tables.
TABLE_EVERY = 10
#: The budget's parts (`outputs.Budget`) and their labels.
BUDGET_LABELS = {"see_energy_J": "SEE elastic energy", "kinetic_J": "kinetic (the frog's)",
                 "spring_J": "joints' springs and tissue", "damping_J": "joints' damping",
                 "drag_J": "drag (into the water)", "added_mass_J": "feet's added mass (into the water)",
                 "limit_J": "soft stops and contacts"}  # fmt: skip
BUDGET_PARTS = tuple(BUDGET_LABELS)
BUDGET_COLORS = (COLORS["see"], COLORS["inertial"], "#984ea3", "0.6", COLORS["drag"], "#80b1d3", "#1a9641")
BODY_STYLES = {"fixed": {"color": "0.45", "ls": "--"}, "free": {"color": "#1a9641", "ls": "-"}}


def simulate_row(
    ema: float,
    body: str,
    *,
    strokes: int = 3,
    plantaris_path: bool = True,
    acceleration_reaction: bool = False,
):
    """One condition: (its study.csv row, the Swim, its summary, its Budget)."""
    from hillmt_mj.studies.frog import frog, outputs

    swim = frog.simulate(
        frog.Frog(
            body=body,
            ankle_ema=ema,
            strokes=strokes,
            plantaris_path=plantaris_path,
            acceleration_reaction=acceleration_reaction,
        )
    )
    summary = outputs.summary(swim)
    budget = outputs.budget(swim)
    left, right = summary["units"][UNIT], summary["units"][MIRROR]
    row = {
        "ema": ema,
        "body": body,
        "strokes": strokes,
        "period_s": swim.frog.period_s,
        **left,
        "left_right_max_difference": max(abs(left[k] - right[k]) for k in left if isinstance(left[k], float)),
        "body_displacement_m": summary["body_displacement_m"],
        "body_peak_speed_m_per_s": summary["body_peak_speed_m_per_s"],
        "body_peak_speed_body_lengths_per_s": summary["body_peak_speed_body_lengths_per_s"],
        **summary["validation"],
        "worst_time_beyond_limit_share": summary["worst_time_beyond_limit_share"],
        "worst_beyond_limit_rad": summary["worst_beyond_limit_rad"],
        "worst_contact_to_thrust_ratio": summary["contacts"]["worst_contact_to_thrust_ratio"],
        "activation_overlap_share_of_cycle": summary["activation_overlap_share_of_cycle"],
        "plantaris_ankle_ema_min": summary["plantaris_ankle_ema"]["min"],
        "plantaris_ankle_ema_max": summary["plantaris_ankle_ema"]["max"],
        "body_mass_kg": summary["mass"]["body_mass_kg"],
        "feet_added_mass_kg": summary["mass"]["added_mass_kg"]["feet"],
        "stroke_thrust_impulse_min_N_s": min(s["thrust_impulse_N_s"] for s in summary["strokes"]),
        "stroke_thrust_impulse_max_N_s": max(s["thrust_impulse_N_s"] for s in summary["strokes"]),
        "budget_ce_work_J": float(budget.ce_work_J[-1]),
        **{f"budget_{part}": float(getattr(budget, part)[-1]) for part in BUDGET_PARTS},
        "budget_residual_J": float(budget.residual_J[-1]),
        "budget_closure": budget.closure,
        "timestep_s": swim.frog.timestep_s,
        "units": len(swim.states),
        "plantaris_path": plantaris_path,
        "acceleration_reaction": acceleration_reaction,
        "ankle_at_first_cycle_end_rad": float(
            swim.qpos[
                np.searchsorted(swim.time_s, swim.frog.period_s - 1e-9),
                swim.model.joint("frog_left_ankle").qposadr[0],
            ]
        ),
        **{f"stroke_{k + 1}_displacement_m": s["displacement_m"] for k, s in enumerate(summary["strokes"])},
        "power_stroke_end_s": swim.frog.flexor_onset_s,
    }
    return row, swim, summary, budget


def run(out, *, emas=EMAS, periods=period_study.PERIODS_S, progress=False, resume=False, warn=print):
    """Simulate the study, write its tables, then its figures and FROG.md from them.

    progress: a bar on stderr, a swim or a period at a time (seconds to a minute each), then the figures;
    resume: keep the steps a stopped run of this code finished (`steps.Steps`; warn says where not).
    """
    from hillmt_mj.studies.frog import outputs
    from hillmt_mj.sweeps import notice

    (out := pathlib.Path(out)).mkdir(parents=True, exist_ok=True)
    done = steps.Steps(out, resume=resume, warn=warn)
    rows, stroke_rows = [], []
    conditions = [(ema, body) for ema in emas for body in BODY_NAMES]
    total = len(conditions) + len(periods) + 3
    with notice.bar(total=total, desc="swim study", unit="step", progress=progress) as bar:
        for ema, body in conditions:
            bar.set_postfix_str(f"EMA {ema:g}, body {body}")
            kept = done.run(
                f"swim ema={ema!r} body={body}", functools.partial(_swim, out, ema, body, outputs)
            )
            rows.append(kept["row"])
            stroke_rows += kept["strokes"]
            bar.update(1)
        bar.set_postfix_str("the plantaris on its joints")
        done.run("joints", functools.partial(_joints, out))
        bar.update(1)
        bar.set_postfix_str("the feet's added mass along the normal alone")
        done.run("reaction", functools.partial(_reaction, out))
        bar.update(1)
        period_study.sweep(out, bar, periods=periods, done=done)
        bar.set_postfix_str("figures and FROG.md")
        _write_csv(out / "study.csv", pd.DataFrame(rows))
        _write_csv(out / "strokes.csv", pd.DataFrame(stroke_rows))
        draw(out)
        report(out)
        bar.update(1)
    done.finish(of=total - 1)


def _swim(out: pathlib.Path, ema: float, body: str, outputs) -> tuple[dict, tuple[str, ...]]:
    """A condition's swim: its study.csv and strokes.csv rows, and the tables it writes at TRACE_EMA.

    The trace table's columns: the body, feet, joints and left plantaris (not the other units').
    """
    row, swim, summary, budget = simulate_row(ema, body)
    strokes = [
        {"ema": ema, "body": body, "stroke": k + 1, **s, **_power(p), "forward": period_study.forward(s)}
        for k, (s, p) in enumerate(zip(summary["strokes"], summary["power_strokes"], strict=True))
    ]
    if not np.isclose(ema, TRACE_EMA):
        return {"row": row, "strokes": strokes}, ()
    trace = outputs.trace_frame(swim, every=TABLE_EVERY)
    tables = {f"traces_{body}.csv": trace[[c for c in trace.columns if "/" not in c or c.startswith(UNIT)]]}
    tables |= {"budget_free.csv": budget.to_frame().iloc[::TABLE_EVERY]} if body == "free" else {}
    return {"row": row, "strokes": strokes}, tuple(_write_csv(out / n, t) for n, t in tables.items())


def _reaction(out: pathlib.Path) -> tuple[dict, tuple[str, ...]]:
    """The feet's added mass as an acceleration reaction (`water.py`): reaction.csv's row, written."""
    reaction = simulate_row(TRACE_EMA, "free", acceleration_reaction=True)[0]
    return reaction, (_write_csv(out / "reaction.csv", pd.DataFrame([reaction])),)


def _joints(out: pathlib.Path) -> tuple[dict, tuple[str, ...]]:
    """The plantaris on its joints: joints.csv's row, written."""
    joints = simulate_row(TRACE_EMA, "free", strokes=JOINTS_STROKES, plantaris_path=False)[0]
    return joints, (_write_csv(out / "joints.csv", pd.DataFrame([joints])),)


def _power(stroke: dict) -> dict:
    """A power stroke's fields for strokes.csv (`strokes.power_strokes`; NaN where there is no extension)."""
    return {k: (np.nan if v is None else v) for k, v in stroke.items() if k != "forward"}


def _write_csv(path: pathlib.Path, frame: pd.DataFrame) -> str:
    write_atomically(path, frame.to_csv(index=False, float_format="%.10g", lineterminator="\n"))
    return path.name


def draw(out: pathlib.Path) -> list[str]:
    """The study's figures, from its saved tables only."""
    import matplotlib.pyplot as plt

    out = pathlib.Path(out)
    study = pd.read_csv(out / "study.csv")
    traces = {body: pd.read_csv(out / f"traces_{body}.csv") for body in BODY_STYLES}
    budget = pd.read_csv(out / "budget_free.csv")
    written = []
    with plt.rc_context(STYLE):
        # 1. Across EMA: the plantaris' peak MT power and amplification, free vs fixed.
        fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.2))
        for body, style in BODY_STYLES.items():
            rows = study[study["body"] == body].sort_values("ema")
            axes[0].plot(
                rows["ema"], rows["peak_mt_power_W"] * 1e3, marker="o", label=f"body {body}", **style
            )
            axes[1].plot(rows["ema"], rows["amplification"], marker="o", label=f"body {body}", **style)
            for ema, amp, cls in zip(rows["ema"], rows["amplification"], rows["classification"], strict=True):
                axes[1].annotate(
                    cls, (ema, amp), textcoords="offset points", xytext=(0, 5), ha="center", fontsize=6
                )
        axes[1].axhline(1.0, **LIMIT_STYLE)
        for ax in axes:
            ax.set_xlabel("plantaris ankle EMA")
            ax.legend(loc="best", fontsize=7)
        axes[0].set_ylabel("peak MT power, 1st power stroke (mW)")
        axes[1].set_ylabel("amplification (peak MT / CE power limit)")
        fig.tight_layout()
        written += save(fig, out / "ema.png")

        # 2. The plantaris' work loop at TRACE_EMA.
        fig, ax = plt.subplots(figsize=(5.0, 4.0))
        for body, frame in traces.items():
            length = frame[UNIT + "mt_length_m"]
            ax.plot(
                (length - length.iloc[0]) * 1e3,
                frame[UNIT + "mt_force_N"],
                label=f"body {body}",
                **BODY_STYLES[body],
            )
        ax.set_xlabel("plantaris MT length change (mm)")
        ax.set_ylabel("plantaris MT force (N)")
        ax.set_title(f"work loop, EMA {TRACE_EMA:g}, 3 strokes", fontsize=9)
        ax.legend(loc="best", fontsize=7)
        fig.tight_layout()
        written += save(fig, out / "workloop.png")

        # 3. Body speed and foot thrust over time.
        fig, axes = plt.subplots(2, 1, figsize=(6.5, 5.0), sharex=True)
        for body, frame in traces.items():
            t_ms = frame["time_s"] * 1e3
            axes[0].plot(t_ms, frame["body_speed_m_per_s"], label=f"body {body}", **BODY_STYLES[body])
            axes[1].plot(t_ms, frame["left_foot_thrust_N"] * 1e3, label=f"body {body}", **BODY_STYLES[body])
        axes[0].set_ylabel("body speed (m/s)")
        axes[1].set_ylabel("left foot thrust (mN)")
        axes[1].axhline(0.0, **LIMIT_STYLE)
        axes[1].set_xlabel("time (ms)")
        for ax in axes:
            ax.legend(loc="upper right", fontsize=7)
        fig.suptitle(f"plantaris EMA {TRACE_EMA:g}", fontsize=9)
        fig.tight_layout()
        written += save(fig, out / "swim.png")

        # 4. The energy budget, body free.
        fig, ax = plt.subplots(figsize=(6.5, 3.8))
        t_ms = budget["time_s"] * 1e3
        positive = {p: budget[p].clip(lower=0.0) * 1e3 for p in BUDGET_PARTS}
        negative = {p: budget[p].clip(upper=0.0) * 1e3 for p in BUDGET_PARTS}
        ax.stackplot(
            t_ms, *positive.values(), labels=[BUDGET_LABELS[p] for p in BUDGET_PARTS], colors=BUDGET_COLORS
        )
        ax.stackplot(t_ms, *negative.values(), colors=BUDGET_COLORS)
        ax.plot(t_ms, budget["ce_work_J"] * 1e3, color="black", ls="--", label="CE work")
        ax.plot(t_ms, budget["residual_J"] * 1e3, color="black", lw=0.8, label="residual")
        ax.set_xlabel("time (ms)")
        ax.set_ylabel("energy, running total (mJ)")
        ax.set_title(f"energy budget, body free, EMA {TRACE_EMA:g}, every unit", fontsize=9)
        ax.legend(loc="upper left", fontsize=6)
        fig.tight_layout()
        written += save(fig, out / "budget.png")
    return written + period_study.draw(out)


def _span(study: pd.DataFrame, body: str) -> str:
    closure = study.loc[study["body"] == body, "budget_closure"] * 100
    return f"{closure.min():.1f}–{closure.max():.1f}%"


def _direction(changes: list[float]) -> str:
    if all(c < 0 for c in changes):
        return "At every EMA the moving body moves the plantaris towards attenuation."
    if all(c > 0 for c in changes):
        return "At every EMA the moving body moves the plantaris further into amplification."
    return "Which way the moving body moves the plantaris depends on the EMA."


def _share(r, part: str) -> str:
    return f"{getattr(r, f'budget_{part}_J') / r.budget_ce_work_J * 100:.0f}%"


def _row(by, body: str, ema: float):
    return by[(body, round(float(ema), 6))]


def _question(study: pd.DataFrame, by) -> list[str]:
    """The question's table and answer."""
    emas = sorted(study["ema"].unique())
    lines = [
        "| ankle EMA | body | peak MT power (mW) | peak CE power (mW) | peak SEE power (mW)"
        " | amplification (peak MT / CE limit) | class | peak MT force (N) | max CE strain"
        " | body displacement (mm) | peak speed (m/s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for ema in emas:
        for body in ("fixed", "free"):
            r = _row(by, body, ema)
            lines.append(
                f"| {ema:g} | {body} | {_mw(r.peak_mt_power_W)} | {_mw(r.peak_ce_power_W)}"
                f" | {_mw(r.peak_see_power_W)} | {r.amplification:.3f} | {r.classification}"
                f" | {r.peak_force_N:.3f} | {r.max_ce_strain:.3f} | {r.body_displacement_m * 1e3:.1f}"
                f" | {r.body_peak_speed_m_per_s:.3f} |"
            )
    pairs = {e: (_row(by, "fixed", e), _row(by, "free", e)) for e in emas}
    changed = [
        f"EMA {e:g} ({fx.classification} → {fr.classification})"
        for e, (fx, fr) in pairs.items()
        if fx.classification != fr.classification
    ]
    asym = study["left_right_max_difference"].max()
    answer = (
        f"Yes: freeing the body changes the class at {', '.join(changed)}."
        if changed
        else "No: at every EMA of the published range the plantaris has the same class with the body"
        " free as with it fixed."
    )
    return lines + [
        "",
        f"**Answer.** {answer} Freeing the body changes its peak MT power by "
        + ", ".join(
            f"{(fr.peak_mt_power_W / fx.peak_mt_power_W - 1) * 100:+.1f}% at EMA {e:g}"
            for e, (fx, fr) in pairs.items()
        )
        + ", its amplification by "
        + ", ".join(f"{fr.amplification - fx.amplification:+.3f}" for fx, fr in pairs.values())
        + " and its peak SEE power by "
        + ", ".join(
            f"{(fr.peak_see_power_W / fx.peak_see_power_W - 1) * 100:+.1f}%" for fx, fr in pairs.values()
        )
        + ", while its peak CE power changes by only "
        + ", ".join(
            f"{(fr.peak_ce_power_W / fx.peak_ce_power_W - 1) * 100:+.1f}%" for fx, fr in pairs.values()
        )
        + f". {_direction([fr.amplification - fx.amplification for fx, fr in pairs.values()])}"
        f" The amplification runs {study['amplification'].min():.3f}–{study['amplification'].max():.3f}"
        " over the six runs (1 is the line between attenuating and amplifying). Left and right agree"
        + (" exactly." if asym == 0 else f" to {asym:.1g} in every metric."),
        "",
        "Amplification is the paper's: peak MT power over the CE's power limit (171.9 mW for the",
        "plantaris). The other eleven units share the leg's load, so the plantaris' load is its",
        "foot's motion through the water and all else the leg does; a moving body changes that",
        "motion (the foot's speed through the water is the leg's less the body's).",
    ]


def _mw(value_W: float) -> str:
    return f"{value_W * 1e3:.1f}"


def render(out: pathlib.Path) -> str:
    """FROG.md's text, from the saved tables only."""
    out = pathlib.Path(out)
    study = pd.read_csv(out / "study.csv")
    strokes = pd.read_csv(out / "strokes.csv")
    by = {(r.body, round(r.ema, 6)): r for r in study.itertuples()}
    emas = sorted(study["ema"].unique())
    free, fixed = by[("free", TRACE_EMA)], by[("fixed", TRACE_EMA)]
    lines = [
        generated.header("swim-study", "docs/frog"),
        "",
        "# The plantaris in a swimming frog: body free against body fixed",
        "",
        "This page is generated by `hillmt swim-study --out docs/frog` from the tables beside it",
        "(the figures too are drawn from the tables alone); do not edit it by hand.",
        "",
        "The frog is `mjcf/frog.xml` (a 30 g *Xenopus laevis*: a torso that slides forward, each leg",
        "hip, knee, ankle and tarsometatarsal hinges with passive tissue near the ends of their ranges",
        f"and soft stops beyond) with {free.units} Hill units (`hillmt_mj/studies/frog/anatomy.py`): per",
        "leg the plantaris longus (the paper's unit and parameters with the frog's activation, across",
        "knee, ankle and tarsometatarsal joint), hip and knee extensors, and four flexors for the",
        "recovery; blade-element drag on the feet, thighs, shanks and torso. The kick is symmetric, both",
        "legs together, and each leg meets the other on the mirror plane between them. Each run is"
        f" {free.strokes} strokes of",
        f"{free.period_s:g} s (RK4, dt {free.timestep_s:g} s). Body *fixed* holds the torso still; body",
        "*free* lets it swim. The plantaris' metrics are the paper's, taken within its first power",
        f"stroke (0 to {free.power_stroke_end_s:g} s, until the flexors fire); `max_ce_strain` is over the",
        "whole run. Every number and its status is in [SOURCES.md](SOURCES.md).",
        "",
        "## The stroke, made by the muscles",
        "",
        "Every joint has a muscle on each side of it; the extensors fire for the power stroke, the",
        "flexors as soon as the extensors are off, and the passive tissue near the ends of each range",
        "(SOURCES.md) takes what the leg's momentum leaves. Per run, the bounds of issue 32 (a joint",
        f"past a limit for at most {published.LIMIT_TIME_SHARE:g} of the run and by at most"
        f" {published.LIMIT_PAST_RAD:g} rad; no contact",
        "force above the peak foot thrust; extensors and flexors active together for less than"
        f" {published.OVERLAP_SHARE:g} of a",
        "cycle, a unit counted active while it is 5% of its burst above its resting tone); a value",
        "past its bound is in bold:",
        "",
        *published.checks(study),
        "",
        *published.path_paragraph(free, next(pd.read_csv(out / "joints.csv").itertuples())),
        "",
        f"The frog's own mass is {free.body_mass_kg * 1e3:.2f} g; the feet carry"
        f" {free.feet_added_mass_kg * 1e3:.2f} g of added mass more (the",
        "paper's 3 g virtual foot), by default real mass in every direction (their acceleration",
        "reaction, along the web's normal only and only while the web speeds its water up, is measured",
        "below, not the default), and the torso's added mass is its slide's armature (SOURCES.md).",
        "",
        "## The question: does a moving body move the plantaris between attenuating and amplifying?",
        "",
    ]
    lines += _question(study, by)
    lines += [
        "",
        "![peak MT power and amplification across EMA](ema.png)",
        "",
        f"At EMA {TRACE_EMA:g}, the plantaris' work loop over the 3 strokes (MT force against MT length",
        "change from the start pose; shortening is negative):",
        "",
        "![work loop](workloop.png)",
        "",
        "![body speed and foot thrust](swim.png)",
        "",
        *published.against(
            free,
            strokes[(strokes["body"] == "free") & np.isclose(strokes["ema"], TRACE_EMA)],
            next(pd.read_csv(out / "reaction.csv").itertuples()),
            ema=TRACE_EMA,
        ),
    ]
    lines += ["", *period_study.section(out, default_s=free.period_s)]
    lines += [
        "",
        "## The energy budget",
        "",
        f"Running totals over the run, all {free.units} units and both legs: the CEs' net work goes into SEE",
        "elastic energy, the frog's kinetic energy (the torso's added mass in), the joints' springs and",
        "passive tissue, their damping, the water (every blade element's drag, and the feet's added",
        "mass: the work of their acceleration reaction, negative while the water gives it back) and the",
        "soft stops and contacts; the residual is what they",
        "leave unexplained. At the end of the run (mJ):",
        "",
        "| EMA | body | CE work | SEE | kinetic | springs | damping | drag | feet's added mass | limits"
        " | residual | closure (max residual / max CE work) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for ema in emas:
        for body in ("fixed", "free"):
            r = by[(body, round(ema, 6))]
            parts = [
                r.budget_ce_work_J,
                *(getattr(r, f"budget_{p}") for p in BUDGET_PARTS),
                r.budget_residual_J,
            ]
            lines.append(
                f"| {ema:g} | {body} | "
                + " | ".join(f"{p * 1e3:.3f}" for p in parts)
                + f" | {r.budget_closure:.1e} |"
            )
    lines += [
        "",
        f"The budget closes to {_span(study, 'free')} of the CEs' work with the body free and to",
        f"{_span(study, 'fixed')} with it fixed (max |residual| over max CE work), not to the 1e-6 of",
        f"the paper's plate model. The residual is integration error at dt {free.timestep_s:g} s: RK4",
        "steps across the knee's soft stop and across the kinks in the CE's force law and the",
        "tissue's dead band (tests/test_frog.py checks that a smaller step shrinks it). By the end",
        f"the water has taken {_share(free, 'drag')} of the CEs' work with the body free"
        f" ({_share(fixed, 'drag')} fixed) and the soft stops",
        f"and contacts {_share(free, 'limit')} ({_share(fixed, 'limit')} fixed).",
        "",
        "![energy budget](budget.png)",
        "",
        *published.assumptions(free),
        "## Tables",
        "",
        "- `study.csv`: one row per EMA and body: the left plantaris' metrics (first power stroke) and",
        "  max CE strain, the body's motion, the validation numbers and the energy budget at the end.",
        "- `strokes.csv`: per run and stroke cycle, the body displacement, peak speed and thrust",
        "  impulse, and the power stroke under Richards 2008's definitions (`strokes.power_strokes`).",
        f"- `traces_{{free,fixed}}.csv`: at EMA {TRACE_EMA:g}, every {TABLE_EVERY}th sample of",
        "  `outputs.trace_frame`: the body, the feet's thrust, the joints and the left plantaris",
        "  (the other units' columns are left out, to keep the tables small).",
        f"- `budget_free.csv`: the budget's running totals, every {TABLE_EVERY}th sample, body free,",
        f"  EMA {TRACE_EMA:g}.",
        "- `joints.csv`: study.csv's columns for the plantaris on its joints (constant arms), body free,",
        f"  EMA {TRACE_EMA:g}, {JOINTS_STROKES} strokes.",
        "",
    ]
    return "\n".join(lines)


def report(out: pathlib.Path) -> pathlib.Path:
    """FROG.md, from the saved tables only."""
    path = pathlib.Path(out) / "FROG.md"
    write_atomically(path, render(out))
    return path
