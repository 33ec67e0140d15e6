"""FROG.md's comparison with published frogs, and its stroke checks, from the saved tables only.

Each published number is set beside the model's under the same definition
(the stroke from its onset to the peak body speed, the extension from the
joints: Richards 2008, as `strokes.power_strokes` reads them) and for the same
gait: the synchronous kick, both legs together, which is what the model
swims. `frog_study.render` calls `comparison` and `checks`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hillmt_mj.studies.frog.gait import PUBLISHED_ANKLE_EMA

#: Issue 32's bounds on a stroke made by the muscles.
LIMIT_PAST_RAD, LIMIT_TIME_SHARE, OVERLAP_SHARE = 0.05, 0.05, 0.10

#: Each published number the frog is set beside: (what, published, source and species, the
#: source's definition, whether the model's matches, low, high, study.csv's column (a mean over
#: the strokes after the first), scale from it to the published unit, whether per foot or both
#: feet is in doubt, the column of its spread over those strokes or None).
PUBLISHED = (
    ("peak centre-of-mass speed (m/s)", "0.28–1.2", "Richards 2008, *X. laevis*",
     "a stroke runs from its onset to the peak COM velocity (Fig. 3 legend); the range across the"
     " strokes analysed", "yes: the COM's peak in each stroke", 0.28, 1.2,
     "com_peak_speed_m_per_s", 1.0, False, "com_peak_speed"),
    ("peak stroke velocity (BL/s)", "3.3–20.9", "Richards 2010, *X. laevis*",
     "peak stroke velocity among strokes; its BL not read", "partly: the COM's peak over the assumed"
     " 65 mm SVL", 3.3, 20.9, "com_peak_speed_body_lengths_per_s", 1.0, False, None),
    ("peak foot thrust (N)", "0.09–0.69", "Richards 2008, *X. laevis*",
     "blade-element thrust of the feet; per foot or both not stated in the abstract",
     "yes: blade element, the left foot's peak in each stroke", 0.09, 0.69,
     "peak_foot_thrust_N", 1.0, True, "peak_foot_thrust"),
    ("rotational thrust impulse a stroke (N·ms)", "6.1–29.3", "Richards 2008, *X. laevis*",
     "net thrust impulse from the foot's rotational velocity; the foot's angle is against the body's"
     " midline (dorsal view); the point it turns about not read",
     "partly: the foot's angle against the midline, turning about the TMT joint, over the stroke",
     6.1, 29.3, "rotational_thrust_impulse_N_s", 1e3, False, None),
    ("translational thrust impulse a stroke (N·ms)", "−7.0 to 4.1", "Richards 2008, *X. laevis*",
     "net thrust impulse from the foot's translational velocity", "partly: the TMT joint's velocity",
     -7.0, 4.1, "translational_thrust_impulse_N_s", 1e3, False, None),
    ("plantaris EMA over the extension (min)", "0.050–0.087", "Richards & Clemente 2013, *X. laevis*",
     "gear ratio 11.5–20 (EMA its inverse)", "yes (the start pose's EMA is set, `--ema`)", 0.050, 0.087,
     "plantaris_ankle_ema_min", 1.0, False, None),
    ("plantaris EMA over the extension (max)", "0.050–0.087", "Richards & Clemente 2013, *X. laevis*",
     "gear ratio 11.5–20 (EMA its inverse)", "yes", 0.050, 0.087, "plantaris_ankle_ema_max", 1.0, False,
     None),
    ("kick-averaged thrust per foot, synchronous kick (N)", "0.071 ± 0.013",
     "Johansson & Lauder 2004, *Rana pipiens*", "DPIV wake momentum over the kick, per foot",
     "partly: the drag's mean over the extension (no wake)", 0.0577, 0.0843,
     "kick_mean_foot_thrust_N", 1.0, False, None),
    ("largest kick-averaged thrust per foot (N)", "up to 0.264", "Johansson & Lauder 2004, *Rana pipiens*",
     "the largest kick-averaged thrust, as issue 41 reads it (not re-read here)",
     "partly: the drag's mean over the extension", 0.0, 0.264, "kick_mean_foot_thrust_N", 1.0, False,
     None),
    ("mean thrust over the leg's extension (N)", "0.10 ± 0.04",
     "Stamhuis & Nauwelaerts 2005, *Rana esculenta*",
     "DPIV over the leg's extension; per foot or per frog not stated", "partly: the drag's mean over the"
     " extension", 0.06, 0.14, "kick_mean_foot_thrust_N", 1.0, True, None),
    ("peak force's share of the extension", "about 0.2 (taken as 0.1–0.3)",
     "Nauwelaerts et al. 2005, *Rana esculenta*",
     "the total force (impulse-momentum from the wake), its peak's time into the extension phase",
     "partly: drag plus the acceleration reaction, to the hip's full extension", 0.1, 0.3,
     "peak_total_force_share_of_hip_extension", 1.0, False, None),
    ("centre of mass's largest rise in speed in the recovery (m/s)", "≤ 0 (it slows)",
     "Gal & Blake 1988, *Hymenochirus boettgeri*",
     "the body's speed from ciné films: it \"generally decelerated during hindlimb flexion\" (abstract)",
     "partly: the COM's largest rise from the stroke's peak to the cycle's end", -np.inf, 0.0,
     "recovery_speed_rise_m_per_s", 1.0, False, "recovery_speed_rise"),
    *(
        (f"{what} (ms)" if what == "extension duration" else what, "none found", "—",
         "— (SOURCES.md: searched, no number read)", "—", None, None, column, scale, False, None)
        for what, column, scale in (
            ("extension duration", "extension_duration_s", 1e3),
            *(
                (f"{joint}'s {label} ({unit})", f"{joint}_{field}", np.degrees(1.0))
                for joint in ("hip", "knee", "ankle")
                for label, field, unit in (
                    ("excursion over the extension", "excursion_rad", "°"),
                    ("fastest extension", "peak_speed_rad_per_s", "°/s"),
                )
            ),
        )
    ),
)  # fmt: skip


def _verdict(value: float, low: float, high: float) -> str:
    if value < low:
        return "**below**"
    if value > high:
        return "**above**"
    return "inside"


def _every(lo: float, hi: float, low: float, high: float) -> str:
    """Whether every stroke's value, lo to hi, is inside [low, high]; else which way some are out."""
    out = [v for v in (_verdict(lo, low, high), _verdict(hi, low, high)) if v != "inside"]
    return " and ".join(dict.fromkeys(out)) + " in some strokes" if out else "inside in every stroke"


def comparison(r) -> list[str]:
    """The table of the model beside published frogs, for one study.csv row (body free)."""
    lines = [
        "| quantity | published | source, species | the source's definition | the model's matches"
        " | model (mean over the strokes after the first) | model vs range |",
        "|---|---|---|---|---|---|---|",
    ]
    for what, published, source, definition, match, low, high, column, scale, both, spread in PUBLISHED:
        value = getattr(r, column)
        if value is None or not np.isfinite(value):
            lines.append(f"| {what} | {published} | {source} | {definition} | {match} | none | — |")
            continue
        value = value * scale
        if low is None:
            lines.append(
                f"| {what} | {published} | {source} | {definition} | {match} | {value:.3g} | unjudged |"
            )
            continue
        text, verdict = f"{value:.3g}", _verdict(value, low, high)
        if spread is not None:
            unit = "m_per_s" if column.endswith("m_per_s") else "N"
            lo, hi = (getattr(r, f"{spread}_{k}_{unit}") * scale for k in ("min", "max"))
            text += f" ({lo:.3g}–{hi:.3g})"
            verdict = (
                _verdict(lo, low, high) if _verdict(lo, low, high) != "inside" else _verdict(hi, low, high)
            )
        if both:
            text = f"{text} a foot, {2 * value:.3g} both"
            verdict = f"{verdict} (a foot); {_verdict(2 * value, low, high)} (both)"
        lines.append(f"| {what} | {published} | {source} | {definition} | {match} | {text} | {verdict} |")
    return lines


def against(free, strokes: pd.DataFrame, reaction, *, ema: float) -> list[str]:
    """FROG.md's section against published frogs: the table, its notes, the strokes, the reaction's run.

    Args:
        free: study.csv's row of the default frog, body free; strokes: its strokes.csv rows;
        reaction: reaction.csv's row, the same frog with `Frog(acceleration_reaction=True)`.
    """
    return [
        "## Against published frogs",
        "",
        f"Body free, plantaris EMA {ema:g} (the frog's default); the model's foot numbers are the left",
        "foot's (the right is its mirror). Thrust is the water's drag on the foot web along the torso's",
        "heading. Every stroke number is under Richards (2008)'s definition, as `strokes.power_strokes`",
        "reads it: a stroke runs from its onset, read from the joints, to the peak centre-of-mass speed",
        "(MuJoCo's subtree velocity of the torso, the feet's added mass left out), its extension from",
        "that onset until the legs stop extending; each model value is the mean over every stroke",
        "after the first (which starts from rest), with its least and largest over them where issue 41",
        "asks for every stroke. The *Rana* rows compare across species; the Johansson & Lauder rows are",
        "their synchronous kick, the model's gait.",
        "",
        *comparison(free),
        "",
        "Notes on the comparison:",
        "",
        *_recovery_note(free, strokes, reaction),
        *_kick_note(free),
        "- The rotational thrust impulse turns with the foot's angle against the body's midline (the",
        "  torso does not turn, so the foot's angle in the world), about the TMT joint; the translational",
        "  part is the TMT joint's own velocity. The point Richards' foot turns about was not read.",
        f"- The peak thrust's share of the extension is {free.peak_thrust_share_of_extension:.2f} to the",
        f"  summed extension's end and {free.peak_thrust_share_of_hip_extension:.2f} to the hip's full"
        " extension; the",
        "  row above adds the acceleration reaction to the drag, as a wake-derived force holds both.",
        "- Whether Stamhuis & Nauwelaerts' 0.10 N is per foot or per frog is not stated in the abstract",
        "  read, nor whether Richards 2008's peak is per foot; both readings are given.",
        "- Where the model is outside a range, nothing was tuned to bring it in (SOURCES.md lists the",
        "  assumptions: the muscles other than the plantaris, the excitation timing, the activation).",
        "",
        f"Per stroke, body free, EMA {ema:g}:",
        "",
        *power_stroke_rows(strokes),
        "",
        *reaction_paragraph(free, reaction),
        "",
    ]


def _recovery_note(free, strokes: pd.DataFrame, reaction) -> list[str]:
    """Whether the centre of mass speeds up in the recovery, when, and which forces do it.

    free: study.csv's row (the means over the strokes after the first); strokes: its strokes.csv rows;
    reaction: reaction.csv's row (the feet's acceleration reaction).
    """
    later = strokes[strokes.stroke > 1] if len(strokes) > 1 else strokes
    ends = (later.recovery_speed_rise_end_s - later.start_s) * 1e3
    starts = (later.recovery_speed_rise_start_s - later.start_s) * 1e3
    rise = free.recovery_speed_rise_max_m_per_s
    head = (
        f"- **The centre of mass speeds up in the recovery**: by up to {rise:.3f} m/s after the stroke's peak"
        if rise > 0.0
        else "- The centre of mass does not speed up in the recovery"
    )
    return [
        head,
        f"  (`recovery_speed_rise_m_per_s`, {free.recovery_speed_rise_min_m_per_s:.3f}–{rise:.3f} m/s"
        " over the strokes after the first),",
        "  where a frog's body slows (Gal & Blake 1988's *Hymenochirus*, SOURCES.md). Over",
        "  that rise, from its lowest speed to its highest, the water pushes the frog forward with",
        f"  {free.recovery_feet_added_mass_impulse_N_s * 1e3:.2f} mN·s through the feet's added mass (both"
        " feet: −m_a a, the",
        "  feet slowing along the heading and their added mass handing its momentum to the body),"
        f" {free.recovery_feet_drag_impulse_N_s * 1e3:.2f} mN·s through the feet's drag",
        f"  and {free.recovery_other_drag_impulse_N_s * 1e3:.2f} mN·s through the legs' and torso's (means"
        " over the strokes after",
        "  the first).",
        f"  The rise runs from {_span_ms(starts)} to {_span_ms(ends)} ms"
        " into the cycle: from the extension's end to",
        "  the knee's rebound off the end of its fold: it folds at up to"
        f" {np.degrees(free.recovery_rise_knee_peak_flexion_speed_rad_per_s):.0f} °/s,",
        f"  ends the fold {free.recovery_rise_knee_from_flexion_limit_rad:.3f} rad from its flexion limit"
        " (negative: past it) and re-extends at up to",
        f"  {np.degrees(free.recovery_rise_knee_peak_extension_speed_rad_per_s):.0f} °/s (means over the"
        " strokes after the first; the joints' tissue, which",
        "  resists folding past the start pose, is an undamped spring: SOURCES.md). Each halt stops",
        "  the feet, and their added mass, moving",
        "  with them as real mass in MuJoCo, hands its momentum to the body, where the water a real",
        "  foot has set moving goes on into the wake.",
        "  With the feet's acceleration reaction, whose water never comes back (the table below), the",
        f"  rise stays ({reaction.recovery_speed_rise_min_m_per_s:.3f}–"
        f"{reaction.recovery_speed_rise_max_m_per_s:.3f} m/s), the reaction pushing the frog forward with",
        f"  {reaction.recovery_feet_added_mass_impulse_N_s * 1e3:.2f} mN·s and the feet's drag with"
        f" {reaction.recovery_feet_drag_impulse_N_s * 1e3:.2f} mN·s over it: a forward reaction",
        "  is a web speeding its water up backwards, so the webs, thrown about, still push water back",
        "  there. The rebound is the cause measured here, not removed.",
        f"  The torso's own peak over the run is {free.body_peak_speed_m_per_s:.3f} m/s.",
    ]


def _span_ms(values: pd.Series) -> str:
    """The least to the largest of values (ms), or the one value where they round alike."""
    low, high = f"{values.min():.0f}", f"{values.max():.0f}"
    return low if low == high else f"{low}–{high}"


def _kick_note(free) -> list[str]:
    """How fast the kick is, beside what the extensors' CEs allow (the study's means)."""
    from hillmt_mj.studies.frog import anatomy

    spec = {s.name: s for s in anatomy.MUSCLES}
    knee = spec["knee_extensor"]
    knee_limit = knee.muscle.v_max_m_per_s / knee.moment_arms_m[0]
    return [
        f"- The extension lasts {free.extension_duration_s * 1e3:.1f} ms; the knee's fastest extension is"
        f" {np.degrees(free.knee_peak_speed_rad_per_s):.0f} °/s,",
        f"  the ankle's {np.degrees(free.ankle_peak_speed_rad_per_s):.0f} °/s, the hip's"
        f" {np.degrees(free.hip_peak_speed_rad_per_s):.0f} °/s. No published *Xenopus* extension duration",
        "  or joint angular speed could be read here (SOURCES.md), so these stand unjudged. The knee",
        f"  turns {free.knee_peak_speed_rad_per_s / knee_limit:.1f} times faster than its extensor's V_max"
        f" over its arm allows ({np.degrees(knee_limit):.0f} °/s),",
        "  and the extensors' MTs shorten at up to"
        f" {free.plantaris_peak_mt_shortening_over_v_max:.1f} (plantaris),"
        f" {free.knee_extensor_peak_mt_shortening_over_v_max:.1f} (knee) and"
        f" {free.hip_extensor_peak_mt_shortening_over_v_max:.1f} (hip)",
        "  times their CEs' V_max: past 1 the leg is flung open by its SEEs' recoil and its own",
        "  momentum faster than any CE shortens, so the kick's speed is not set by the V_max of the",
        "  fibre lengths alone.",
    ]


def reaction_paragraph(free, reaction) -> list[str]:
    """The default frog beside the same frog with its feet's added mass as an acceleration reaction."""
    rows = [
        ("peak centre-of-mass speed a stroke (m/s)", "com_peak_speed_min_m_per_s",
         "com_peak_speed_max_m_per_s"),
        ("peak foot thrust a stroke (N)", "peak_foot_thrust_min_N", "peak_foot_thrust_max_N"),
        ("COM speed's rise in the recovery (m/s)", "recovery_speed_rise_min_m_per_s",
         "recovery_speed_rise_max_m_per_s"),
    ]  # fmt: skip
    lines = [
        "**The feet's added mass as an acceleration reaction** (`Frog(acceleration_reaction=True)`,",
        "`hillmt_mj/studies/frog/water.py`): −C_a ρ V (a·n) n along the web's normal alone, the same",
        "2.475 g a foot, and only while the web speeds its water up; while it slows, the water goes on",
        "into the wake and the reaction is 0, so the water never hands momentum back. Beside the",
        "default's rigid mass in every direction, over the strokes after the first:",
        "",
        "| quantity | rigid (the default) | the acceleration reaction |",
        "|---|---|---|",
    ]
    for what, low, high in rows:
        lines.append(
            f"| {what} | {getattr(free, low):.3f}–{getattr(free, high):.3f}"
            f" | {getattr(reaction, low):.3f}–{getattr(reaction, high):.3f} |"
        )
    lines += [
        f"| extension (ms) | {free.extension_duration_s * 1e3:.1f}"
        f" | {reaction.extension_duration_s * 1e3:.1f} |",
        f"| peak contact force / peak foot thrust | {free.worst_contact_to_thrust_ratio:.2f}"
        f" | {_mark(reaction.worst_contact_to_thrust_ratio, 1.0, '.2f')} |",
        f"| worst joint: time past a limit (share of the run) | {free.worst_time_beyond_limit_share:.3f}"
        f" | {_mark(reaction.worst_time_beyond_limit_share, LIMIT_TIME_SHARE, '.3f')} |",
        f"| budget closure | {free.budget_closure:.1e} | {reaction.budget_closure:.1e} |",
        f"| feet's added mass: energy into the water at the end (mJ) | {free.budget_added_mass_J * 1e3:.3f}"
        f" | {reaction.budget_added_mass_J * 1e3:.3f} |",
        "| stroke displacements (mm) | "
        + _mm([getattr(free, f"stroke_{k}_displacement_m") * 1e3 for k in range(1, free.strokes + 1)])
        + " | "
        + _mm([getattr(reaction, f"stroke_{k}_displacement_m") * 1e3 for k in range(1, reaction.strokes + 1)])
        + " |",
        "",
        "It is not the default: its peaks are lower still, its centre of mass still speeds up in the",
        "recovery (so the rise does not need the added mass to hand momentum back), and the period sweep",
        "below is the rigid mass's. Issue 32's definition of swimming counts the feet's drag impulse,",
        "not the reaction's, which with the reaction is part of the thrust (`frog.Frog`'s docstring",
        "gives a period where that decides it).",
    ]
    return lines


def power_stroke_rows(strokes: pd.DataFrame) -> list[str]:
    """Per stroke of one run (strokes.csv's rows): Richards 2008's stroke and the cycle's motion."""
    lines = [
        "| stroke | onset (ms into the cycle) | extension (ms) | peak COM speed (m/s, ms after onset)"
        " | peak thrust (mN) | peak thrust's share of the extension | thrust over the extension, mean (mN)"
        " | thrust impulse: rotational, translational (N·ms) | COM speed's rise in the recovery (m/s)"
        " | cycle displacement (mm) | moves forward |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in strokes.itertuples():
        if not np.isfinite(s.onset_s):
            lines.append(f"| {s.stroke} | no extension | | | | | | | | {s.displacement_m * 1e3:.1f} | |")
            continue
        lines.append(
            f"| {s.stroke} | {(s.onset_s - s.start_s) * 1e3:.1f}"
            f" | {(s.extension_end_s - s.onset_s) * 1e3:.1f}"
            f" | {s.peak_speed_m_per_s:.3f}, {(s.peak_speed_s - s.onset_s) * 1e3:.1f}"
            f" | {s.peak_thrust_N * 1e3:.1f} | {s.peak_thrust_share_of_extension:.2f}"
            f" | {s.kick_mean_thrust_N * 1e3:.1f}"
            f" | {s.rotational_thrust_impulse_N_s * 1e3:.2f}, {s.translational_thrust_impulse_N_s * 1e3:.2f}"
            f" | {s.recovery_speed_rise_m_per_s:.3f} | {s.displacement_m * 1e3:.1f}"
            f" | {'yes' if s.forward else '**no**'} |"
        )
    return lines


def checks(study: pd.DataFrame) -> list[str]:
    """Whether the muscles make the strokes, per run: limits, contacts, overlap, symmetry (issue 32)."""
    lines = [
        "| EMA | body | worst joint: time past a limit (share of the run) | furthest past a limit (rad)"
        " | peak contact force / peak foot thrust | extensor–flexor activation overlap (share of a cycle)"
        " | left − right, largest metric difference |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in study.sort_values(["ema", "body"]).itertuples():
        lines.append(
            f"| {r.ema:g} | {r.body} | {_mark(r.worst_time_beyond_limit_share, LIMIT_TIME_SHARE, '.3f')}"
            f" | {_mark(r.worst_beyond_limit_rad, LIMIT_PAST_RAD, '.3f')}"
            f" | {_mark(r.worst_contact_to_thrust_ratio, 1.0, '.2f')}"
            f" | {_mark(r.activation_overlap_share_of_cycle, OVERLAP_SHARE, '.3f')}"
            f" | {r.left_right_max_difference:.1g} |"
        )
    return lines


def _mark(value: float, bound: float, fmt: str) -> str:
    """The value, in bold with its bound where it passes it."""
    text = format(value, fmt)
    return text if value <= bound else f"**{text} (> {bound:g})**"


def path_paragraph(free, joints) -> list[str]:
    """The plantaris on its tendon path (the default: study.csv's free row) beside it on its joints."""

    def displacements(row):
        count = sum(1 for c in row._fields if c.startswith("stroke_") and c.endswith("_displacement_m"))
        return [getattr(row, f"stroke_{k}_displacement_m") * 1e3 for k in range(1, count + 1)]

    on_path, on_joints = displacements(free), displacements(joints)
    high = free.plantaris_ankle_ema_max
    lines = [
        "**The plantaris along its tendon path**, the default (the path and its measured moment arms:",
        "`hillmt_mj/studies/frog/path.py`). Its ankle EMA runs"
        f" {free.plantaris_ankle_ema_min:.3f}–{high:.3f}",
        f"over the extensions (gear ratio {1 / high:.1f}–{1 / free.plantaris_ankle_ema_min:.1f}), against"
        " Richards & Clemente's 0.050–0.087",
        "(11.5–20): the heel's geometry, not tuned"
        + (
            f"; its top is {high / PUBLISHED_ANKLE_EMA[1]:.1f} times theirs, near a right angle, where a"
            " heel on the tarsus' line gives its largest arm."
            if high > PUBLISHED_ANKLE_EMA[1]
            else "."
        ),
        "On its joints (`Frog(plantaris_path=False)`: constant arms, the paper's pulley; `joints.csv`,"
        f" {len(on_joints)} strokes) its EMA",
        f"runs {joints.plantaris_ankle_ema_min:.3f}–{joints.plantaris_ankle_ema_max:.3f}, only the"
        " out-lever changing with the foot's pose. The stroke displacements (mm) are",
        f"{_mm(on_path)} on the path and {_mm(on_joints)} on the joints.",
    ]
    backwards = [k + 1 for k, d in enumerate(on_joints) if d <= 0.0]
    if backwards:
        lines.append(f"On the joints stroke {', '.join(map(str, backwards))} goes backwards.")
    return lines


def _mm(values: list[float]) -> str:
    return ", ".join(f"{v:.1f}" for v in values)


def assumptions(free) -> list[str]:
    """FROG.md's section on the assumptions that matter most, for the default frog's study.csv row."""
    return [
        "## Assumptions",
        "",
        "Every number of `mjcf/frog.xml` and `anatomy.py`, with its status (VERIFIED, DERIVED or",
        "ASSUMPTION) and source, is in [SOURCES.md](SOURCES.md). The ones that matter most here:",
        "",
        "- The segment lengths, masses and joint ranges are assumed: no *Xenopus* values could be read.",
        "- Only the plantaris is the paper's muscle; the hip and knee extensors and the flexors are",
        "  assumed in force, length and moment arm, and the plantaris' knee and tarsometatarsal arms",
        "  are assumed. Every muscle has the frog's assumed 20 ms activation, not the paper's, and a",
        "  resting tone, 0.1 N in the extensors (SOURCES.md says why: without it the almost inactive",
        "  muscles' stiff modes rang) and twice that in the flexors, which hold the legs folded in the",
        "  glide (with equal tones the glide's pose drifted: anatomy.FLEXOR_TONE_RATIO).",
        "- The joints' passive tissue (a spring over the last 0.25 rad of each range, and against",
        "  folding past the start pose) is assumed in form and size (SOURCES.md).",
        "- The kick is symmetric: the torso slides forward only, and each leg meets the other on the",
        "  mirror plane.",
        "- The ankle's out-lever (32.8 mm) is derived from the assumed tarsus and foot.",
        "- The torso's and legs' drag coefficients and the torso's added mass are textbook assumptions;",
        "  the foot's C_d 1 on 5 cm² is the paper's.",
        f"- The stroke period ({free.period_s:g} s) is inside Richards & Biewener's 0.23–0.76 s; the",
        f"  bursts (the extensors' from 0 s, the flexors' from {free.power_stroke_end_s:g} s) are",
        "  assumptions.",
        "- Gravity is off (neutral buoyancy) and the frog swims in a plane.",
        "",
    ]
