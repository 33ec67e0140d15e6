"""The frog's period sweep: does it swim, steadily, at every period of Richards & Biewener (2007)?

`frog_study.run` calls `sweep`: the frog of `frog.Frog`, body free, the
plantaris at its default ankle EMA, `STROKES` strokes at each of `PERIODS_S`
(0.23-0.76 s, the published swimming cycles), a row each in `periods.csv`
(`row`). `draw` makes `periods.png` from that table alone and `section` is
FROG.md's part on it. `SERVED_PERIODS_S` is the range of periods `hillmt
swim` accepts: the periods the committed table shows the frog swims at.

Definitions (each row):
    - A stroke moves the body forward (`forward`) when both its body
      displacement and its thrust impulse (both feet) are > 0
      (`outputs.strokes`): a body that only coasts on the last stroke's
      momentum still moves forward against a drag of beta v^2, which never
      stops it, so the displacement alone would call a frog whose legs no
      longer push a swimmer.
    - `every_stroke_forward`: every stroke does; `first_backward_stroke`: the
      first that does not (1-based; empty if none); `swims`: every stroke
      after the first does.
    - The steady strokes are the last `STEADY_STROKES`; the stroke is
      `steady` when the last one's displacement differs from the one before
      by at most `STEADY_TOLERANCE` of it (`stroke_length_change`).
    - `steady_stroke_length_m`: the steady strokes' mean displacement;
      `mean_speed_m_per_s`: their displacement over their duration;
      `peak_speed_m_per_s`: the body's peak speed along its heading in them.
    - `cost_of_transport_J_per_kg_m`: every CE's positive work (the time
      integral of its CE power where positive, summed over every unit)
      over the steady strokes, over `FROG_MASS_KG` times their displacement;
      empty where that displacement is not > 0.
"""

from __future__ import annotations

import functools
import pathlib

import numpy as np
import pandas as pd

from hillmt_mj.analysis.plotting import LIMIT_STYLE, STYLE, save
from hillmt_mj.sweeps.folder import write_atomically

#: The periods swept (s): Richards & Biewener (2007)'s swimming cycles, 0.23-0.76 s, and between
#: them; each a whole number of the frog's 1e-4 s steps.
PERIODS_S = (0.23, 0.3, 0.4, 0.5, 0.6, 0.7, 0.76)
#: Strokes a period runs: where the frog swims, the last two are alike by then (`steady`; at 0.4 s
#: the stroke still shortens 5.5% from the 5th to the 6th, measured, 0.5% from the 9th to the 10th).
STROKES = 10
STEADY_STROKES = 2
#: The largest change of the last stroke's length from the one before (1) that is still steady.
STEADY_TOLERANCE = 0.05
#: The frog's real mass (kg): mjcf/frog.xml's 30 g body. The model's bodies weigh 34.95 g because
#: each foot carries 2.475 g of the water's added mass, which a cost of transport leaves out.
FROG_MASS_KG = 0.030
#: The periods `hillmt swim --period` accepts (s), (lo, hi): those the committed periods.csv shows
#: the frog swims at (`served`); update it from that table when the model changes.
SERVED_PERIODS_S = (0.3, 0.76)
TABLE = "periods.csv"
SWIM_COLOR, NO_SWIM_COLOR = "#1a9641", "#d7191c"
FIGURE = "periods.png"


def forward(stroke: dict) -> bool:
    """Whether a stroke of `outputs.strokes` moves the body forward: displacement and thrust impulse > 0."""
    return stroke["displacement_m"] > 0.0 and stroke["thrust_impulse_N_s"] > 0.0


def positive_ce_work_J(swim, start_s: float, end_s: float) -> float:
    """Every CE's positive work over [start_s, end_s] (J): its CE power where > 0, integrated, summed."""
    from hillmt_mj.sim.traces import derive
    from hillmt_mj.studies.frog.frog import cumulative

    t = swim.time_s
    first, last = np.searchsorted(t, [start_s - 1e-9, end_s + 1e-9])
    total = 0.0
    for states in swim.states.values():
        work = cumulative(np.clip(derive(states).ce_power_W, 0.0, None), t)
        total += float(work[last - 1] - work[first])
    return total


def row(swim) -> dict:
    """A swim's row of periods.csv (module docstring)."""
    from hillmt_mj.studies.frog import outputs

    strokes = outputs.strokes(swim)
    steady = strokes[-STEADY_STROKES:]
    distance = sum(s["displacement_m"] for s in steady)
    duration = steady[-1]["end_s"] - steady[0]["start_s"]
    work = positive_ce_work_J(swim, steady[0]["start_s"], steady[-1]["end_s"])
    moved = [forward(s) for s in strokes]
    last = strokes[-1]["displacement_m"]
    before = strokes[-2]["displacement_m"] if len(strokes) > 1 else np.nan
    change = (last - before) / abs(before) if before != 0.0 else np.inf
    return {
        "period_s": swim.frog.period_s,
        "strokes": len(strokes),
        "ankle_ema": swim.frog.ankle_ema,
        "steady_strokes": len(steady),
        "steady_stroke_length_m": distance / len(steady),
        "stroke_length_change": change,
        "steady": bool(abs(change) <= STEADY_TOLERANCE),
        "mean_speed_m_per_s": distance / duration,
        "peak_speed_m_per_s": max(s["peak_speed_m_per_s"] for s in steady),
        "positive_ce_work_J": work,
        "cost_of_transport_J_per_kg_m": work / (FROG_MASS_KG * distance) if distance > 0.0 else np.nan,
        "min_thrust_impulse_after_first_N_s": min(
            (s["thrust_impulse_N_s"] for s in strokes[1:]), default=np.nan
        ),
        "every_stroke_forward": all(moved),
        "first_backward_stroke": next((k + 1 for k, ok in enumerate(moved) if not ok), None),
        "swims": all(moved[1:]),
        "timestep_s": swim.frog.timestep_s,
    }


def simulate_row(period_s: float, *, strokes: int = STROKES) -> dict:
    """One period's row: the frog, body free, default EMA, `strokes` strokes of period_s (s)."""
    from hillmt_mj.studies.frog import frog

    return row(frog.simulate(frog.Frog(body="free", period_s=period_s, strokes=strokes)))


def _step(period_s: float) -> tuple[dict, tuple[str, ...]]:
    """A period's step of the study (`steps.Steps.run`): its row, and no table of its own."""
    return simulate_row(period_s), ()


def sweep(out: pathlib.Path, bar, *, periods=PERIODS_S, done=None) -> pd.DataFrame:
    """Every period's row, one at a time on `bar` (a `notice.bar`), into out/periods.csv.

    done: the study's finished steps (`steps.Steps`): a period's row is taken from there where
    it is kept, and recorded there as it finishes.
    """
    rows = []
    for period_s in periods:
        bar.set_postfix_str(f"period {period_s:g} s")
        if done is None:
            rows.append(simulate_row(period_s))
        else:
            rows.append(done.run(f"period {period_s!r}", functools.partial(_step, period_s)))
        bar.update(1)
    frame = pd.DataFrame(rows)
    # A whole-number column, empty where no stroke went backwards.
    frame["first_backward_stroke"] = frame["first_backward_stroke"].astype("Int64")
    write_atomically(
        pathlib.Path(out) / TABLE, frame.to_csv(index=False, float_format="%.10g", lineterminator="\n")
    )
    return frame


def read(out: pathlib.Path) -> pd.DataFrame:
    """out/periods.csv, its rows by period."""
    table = pd.read_csv(pathlib.Path(out) / TABLE)
    table["first_backward_stroke"] = table["first_backward_stroke"].astype("Int64")
    return table.sort_values("period_s", ignore_index=True)


def served(table: pd.DataFrame, *, default_s: float) -> tuple[float, float] | None:
    """The run of swept periods around default_s at which the frog swims, (lo, hi) (s); None if not there."""
    periods, swims = table["period_s"].to_numpy(), table["swims"].to_numpy(bool)
    at = np.flatnonzero(np.isclose(periods, default_s))
    if len(at) == 0 or not swims[at[0]]:
        return None
    lo = hi = at[0]
    while lo > 0 and swims[lo - 1]:
        lo -= 1
    while hi < len(periods) - 1 and swims[hi + 1]:
        hi += 1
    return float(periods[lo]), float(periods[hi])


def served_text(span: tuple[float, float] = SERVED_PERIODS_S) -> str:
    """A served range in words: "0.5 s" or "0.4-0.6 s"."""
    lo, hi = span
    return f"{lo:g} s" if lo == hi else f"{lo:g}-{hi:g} s"


def _bands(ax, periods: np.ndarray, swims: np.ndarray):
    """Shade each run of non-swimming periods, out half-way to its neighbours: the first band (or None)."""
    edges = np.concatenate([[periods[0] - 0.02], (periods[1:] + periods[:-1]) / 2, [periods[-1] + 0.02]])
    first, k = None, 0
    while k < len(periods):
        if swims[k]:
            k += 1
            continue
        end = k
        while end + 1 < len(periods) and not swims[end + 1]:
            end += 1
        band = ax.axvspan(edges[k], edges[end + 1], color=NO_SWIM_COLOR, alpha=0.12, lw=0)
        first = first or band
        k = end + 1
    return first


def draw(out: pathlib.Path) -> list[str]:
    """periods.png, from out/periods.csv only: stroke length, speeds and cost of transport against period.

    Periods where the frog swims are filled green markers; where it does not,
    hollow red ones on a shaded band, labelled "does not swim".
    """
    import matplotlib.pyplot as plt

    table = read(out)
    periods = table["period_s"].to_numpy()
    swims = table["swims"].to_numpy(bool)
    panels = (
        ("steady stroke length (mm)", {"": (table["steady_stroke_length_m"] * 1e3, "o")}),
        (
            "body speed (m/s)",
            {"peak": (table["peak_speed_m_per_s"], "^"), "mean": (table["mean_speed_m_per_s"], "o")},
        ),
        ("cost of transport (J/(kg m))", {"": (table["cost_of_transport_J_per_kg_m"], "s")}),
    )
    legend = {}
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(9.5, 3.2), sharex=True)
        for ax, (ylabel, series) in zip(axes, panels, strict=True):
            band = _bands(ax, periods, swims)
            for name, (values, marker) in series.items():
                values = values.to_numpy(float)
                ax.plot(periods, values, color="0.4", lw=0.8)
                swum = ax.plot(periods[swims], values[swims], ls="none", marker=marker, color=SWIM_COLOR)[0]
                hollow = ax.plot(
                    periods[~swims], values[~swims], ls="none", marker=marker, mfc="none", mec=NO_SWIM_COLOR
                )[0]
                legend.setdefault("swims", swum)
                if band is not None:
                    legend.setdefault("does not swim", (band, hollow))
                if name:
                    ax.annotate(name, (periods[-1], values[-1]), xytext=(4, 0), textcoords="offset points",
                                va="center", fontsize=7)  # fmt: skip
            if ylabel.startswith("steady"):
                ax.axhline(0.0, **LIMIT_STYLE)
            ax.set_xlabel("stroke period (s)")
            ax.set_ylabel(ylabel)
            ax.set_xlim(periods[0] - 0.04, periods[-1] + 0.08)
        fig.suptitle(
            f"body free, {int(table['strokes'].iloc[0])} strokes a period; the last"
            f" {int(table['steady_strokes'].iloc[0])} are the steady strokes",
            fontsize=9,
        )
        # One legend for the three panels, below them, out of the data's way.
        fig.legend(list(legend.values()), list(legend), loc="lower center", ncol=2, fontsize=7, frameon=False)
        fig.tight_layout(rect=(0.0, 0.08, 1.0, 1.0))
        return save(fig, pathlib.Path(out) / FIGURE)


def _yes(value: bool, no: str = "no") -> str:
    return "yes" if value else no


def _cell(value, fmt: str) -> str:
    return "—" if pd.isna(value) else format(value, fmt)


def section(out: pathlib.Path, *, default_s: float) -> list[str]:
    """FROG.md's section on the sweep, from out/periods.csv only."""
    table = read(out)
    span = served(table, default_s=default_s)
    first = table.iloc[0]
    lines = [
        "## Steady swimming across the published periods",
        "",
        f"Body free, plantaris EMA {first.ankle_ema:g}, {int(first.strokes)} strokes at each period of"
        " Richards & Biewener (2007)'s swimming cycles"
        f" ({table.period_s.min():g}–{table.period_s.max():g} s),",
        "the muscles timed for that period by `frog.Frog`. The definitions (`period_study`):",
        "",
        "- A stroke *moves the body forward* when both its body displacement and its thrust impulse",
        "  (both feet) are positive: a body that only coasts on an earlier stroke moves forward too, since",
        "  a drag of βv² never stops it.",
        "- The frog *swims* at a period when every stroke after the first moves it forward.",
        f"- The steady strokes are the last {int(first.steady_strokes)}: the steady stroke length is their"
        " mean displacement, the",
        "  mean speed their displacement over their duration, the peak speed the body's fastest in them.",
        f"  The stroke is *steady* when the last stroke's length is within {STEADY_TOLERANCE:.0%} of the one"
        " before.",
        "- Cost of transport: every CE's positive work over the steady strokes, over the frog's real mass",
        f"  ({FROG_MASS_KG * 1e3:g} g, the feet's added mass left out) times their displacement; none where"
        " that is not",
        "  positive.",
        "",
        "| period (s) | swims | every stroke forward | first stroke not forward | steady stroke length (mm)"
        " | last stroke's change | steady | mean speed (m/s) | peak speed (m/s)"
        " | least thrust impulse after the first (N·ms) | cost of transport (J/(kg m)) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table.itertuples():
        lines.append(
            f"| {r.period_s:g} | {_yes(r.swims, '**no**')} | {_yes(r.every_stroke_forward)}"
            f" | {_cell(r.first_backward_stroke, 'd')} | {r.steady_stroke_length_m * 1e3:.1f}"
            f" | {r.stroke_length_change:+.2%} | {_yes(r.steady)} | {r.mean_speed_m_per_s:.3f}"
            f" | {r.peak_speed_m_per_s:.3f} | {r.min_thrust_impulse_after_first_N_s * 1e3:.2f}"
            f" | {_cell(r.cost_of_transport_J_per_kg_m, '.2f')} |"
        )
    swimming = [f"{p:g}" for p, ok in zip(table.period_s, table.swims, strict=True) if ok]
    failing = [f"{p:g}" for p, ok in zip(table.period_s, table.swims, strict=True) if not ok]
    unsteady = [f"{r.period_s:g}" for r in table.itertuples() if r.swims and not r.steady]
    verdict = (
        f"The frog swims at {_listed(swimming)} s"
        + (f" and not at {_listed(failing)} s." if failing else ".")
        if swimming
        else "The frog swims at none of the swept periods."
    )
    pushed_back = [r for r in table.itertuples() if not r.swims and r.min_thrust_impulse_after_first_N_s < 0]
    if pushed_back:
        cases = "; ".join(
            f"at {r.period_s:g} s stroke {r.first_backward_stroke},"
            f" {r.min_thrust_impulse_after_first_N_s * 1e3:.2f} N·ms"
            for r in pushed_back
        )
        verdict += (
            " Where it does not, the first stroke that does not move it forward, and the feet's least net"
            f" thrust impulse over a later stroke: {cases} (negative: over that stroke the water's net push"
            " on the feet is backwards)."
        )
    late = [f"{r.period_s:g}" for r in table.itertuples() if r.swims and not r.every_stroke_forward]
    if late:
        verdict += f" At {_listed(late)} s the first stroke does not move it forward; every later one does."
    if unsteady:
        verdict += f" Its stroke is not steady after {int(first.strokes)} strokes at {_listed(unsteady)} s."
    lines += [
        "",
        "![stroke length, speeds and cost of transport against period](periods.png)",
        "",
        verdict,
        "`hillmt swim --period` refuses a period outside the run of swept periods around the default",
        f"{default_s:g} s at which this table shows the frog swims: "
        + (f"{served_text(span)}." if span else "none, the default included.")
        + " It keeps that range as `period_study.SERVED_PERIODS_S`, which a test holds to this table.",
        "A period between two swept ones at which the frog swims is taken to be served too: it was not run.",
        f"The table is `{TABLE}`, a row per period; the figure is drawn from it alone.",
    ]
    return lines


def _listed(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]
