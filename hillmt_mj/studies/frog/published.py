"""FROG.md's comparison with published frogs, and its stroke checks, from the saved tables only.

Each published number is set beside the model's under the same definition
(the stroke from its onset to the peak body speed, the extension from the
joints: Richards 2008, as `gait.power_strokes` reads them) and for the same
gait: the synchronous kick, both legs together, which is what the model
swims. `frog_study.render` calls `comparison` and `checks`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from hillmt_mj.studies.frog.gait import PUBLISHED_ANKLE_EMA

#: Issue 32's bounds on a stroke made by the muscles.
LIMIT_PAST_RAD, LIMIT_TIME_SHARE, OVERLAP_SHARE = 0.05, 0.05, 0.10

#: Each published number the frog is set beside: (what, published, source and species, low, high,
#: study.csv's column, scale from the column to the published unit, whether per foot or both feet
#: is in doubt, caveat).
PUBLISHED = (
    ("swimming speed (m/s)", "0.28–1.2", "Richards 2008, *X. laevis*", 0.28, 1.2,
     "body_peak_speed_m_per_s", 1.0, False, "the strokes' speeds against the model's peak"),
    ("peak stroke velocity (BL/s)", "3.3–20.9", "Richards 2010, *X. laevis*", 3.3, 20.9,
     "body_peak_speed_body_lengths_per_s", 1.0, False,
     "does not discriminate: the model's speed is inside for any SVL from {svl_low_mm:.0f} to"
     " {svl_high_mm:.0f} mm"),
    ("peak foot thrust (N)", "0.09–0.69", "Richards 2008, *X. laevis*", 0.09, 0.69,
     "peak_foot_thrust_N", 1.0, True, "blade-element estimate; per foot or both unclear"),
    ("rotational thrust impulse a stroke (N·ms)", "6.1–29.3", "Richards 2008, *X. laevis*", 6.1, 29.3,
     "rotational_thrust_impulse_N_s", 1e3, False,
     "Richards' rotation is the foot's about its long axis; the model's, in the plane about the TMT"),
    ("translational thrust impulse a stroke (N·ms)", "−7.0 to 4.1", "Richards 2008, *X. laevis*", -7.0, 4.1,
     "translational_thrust_impulse_N_s", 1e3, False, "the TMT joint's own motion"),
    ("plantaris EMA over the extension (min)", "0.050–0.087", "Richards & Clemente 2013, *X. laevis*",
     0.050, 0.087, "plantaris_ankle_ema_min", 1.0, False, "the start pose's EMA is set (`--ema`)"),
    ("plantaris EMA over the extension (max)", "0.050–0.087", "Richards & Clemente 2013, *X. laevis*",
     0.050, 0.087, "plantaris_ankle_ema_max", 1.0, False, "gear ratio 11.5–20"),
    ("mean thrust per foot, synchronous kick (N)", "0.071 ± 0.013", "Johansson & Lauder 2004, *Rana pipiens*",
     0.0577, 0.0843, "mean_foot_thrust_over_stroke_N", 1.0, False,
     "across species; the synchronous kick's, the model's gait"),
    ("maximum thrust per foot (N)", "up to 0.264", "Johansson & Lauder 2004, *Rana pipiens*", 0.0, 0.264,
     "peak_foot_thrust_N", 1.0, False, "across species"),
    ("mean thrust (N)", "0.10 ± 0.04", "Stamhuis & Nauwelaerts 2005, *Rana esculenta*", 0.06, 0.14,
     "mean_foot_thrust_over_stroke_N", 1.0, True, "across species; per foot or per frog unclear"),
    ("peak thrust's share of the extension", "about 0.2 (taken as 0.1–0.3)",
     "Nauwelaerts et al. 2005, *Rana esculenta*", 0.1, 0.3,
     "peak_thrust_share_of_extension", 1.0, False, "across species"),
)  # fmt: skip


def _verdict(value: float, low: float, high: float) -> str:
    if value < low:
        return "**below**"
    if value > high:
        return "**above**"
    return "inside"


def comparison(r) -> list[str]:
    """The table of the model beside published frogs, for one study.csv row (body free)."""
    lines = [
        "| quantity | published | source, species | model | model vs range | caveat |",
        "|---|---|---|---|---|---|",
    ]
    for what, published, source, low, high, column, scale, both, caveat in PUBLISHED:
        value = getattr(r, column)
        if value is None or not np.isfinite(value):
            lines.append(f"| {what} | {published} | {source} | none | — | {caveat} |")
            continue
        value = value * scale
        speed = r.body_peak_speed_m_per_s
        caveat = caveat.format(svl_low_mm=speed / high * 1e3, svl_high_mm=speed / low * 1e3 if low else 0.0)
        text, verdict = f"{value:.3g}", _verdict(value, low, high)
        if both:
            text = f"{value:.3g} a foot, {2 * value:.3g} both"
            verdict = f"{verdict} (a foot); {_verdict(2 * value, low, high)} (both)"
        lines.append(f"| {what} | {published} | {source} | {text} | {verdict} | {caveat} |")
    return lines


def power_stroke_rows(strokes: pd.DataFrame) -> list[str]:
    """Per stroke of one run (strokes.csv's rows): Richards 2008's stroke and the cycle's motion."""
    lines = [
        "| stroke | onset (ms into the cycle) | extension (ms) | peak speed (m/s, ms after onset)"
        " | peak thrust's share of the extension | mean thrust (mN) | thrust impulse: rotational,"
        " translational (N·ms) | cycle displacement (mm) | moves forward |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for s in strokes.itertuples():
        if not np.isfinite(s.onset_s):
            lines.append(f"| {s.stroke} | no extension | | | | | | {s.displacement_m * 1e3:.1f} | |")
            continue
        lines.append(
            f"| {s.stroke} | {(s.onset_s - s.start_s) * 1e3:.1f}"
            f" | {(s.extension_end_s - s.onset_s) * 1e3:.1f}"
            f" | {s.peak_speed_m_per_s:.3f}, {(s.peak_speed_s - s.onset_s) * 1e3:.1f}"
            f" | {s.peak_thrust_share_of_extension:.2f} | {s.mean_thrust_N * 1e3:.1f}"
            f" | {s.rotational_thrust_impulse_N_s * 1e3:.2f}, {s.translational_thrust_impulse_N_s * 1e3:.2f}"
            f" | {s.displacement_m * 1e3:.1f} | {'yes' if s.forward else '**no**'} |"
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
