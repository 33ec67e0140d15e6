"""Fig. 8: peak SEE power (A), peak MT power (B) and recoil onset (C) vs peak elastic energy.

Colour is mass (0.3 g blue, 3 g orange, 30 g brown), line style is EMA (0.1
solid, 0.05 dashed, 0.025 thick); each series joins its points in order of
increasing β, with arrows. In (B) the CE power limit is dashed and the
amplification region above it shaded green; in (A-C) amplifying runs
(classification == "amplifying") are ringed green. Recoil onset is the time of
peak MT force after excitation onset.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from hillmt_mj.analysis import common
from hillmt_mj.analysis.plotting import STYLE

PANELS = (
    ("peak_see_power_W", 1e3, "peak SEE power (mW)"),
    ("peak_mt_power_W", 1e3, "peak MT power (mW)"),
    ("recoil_onset_s", 1e3, "recoil onset after excitation onset (ms)"),
)


def _series(ax, series, column, scale, color, line):
    x = series["peak_elastic_energy_J"].to_numpy() * 1e3
    y = series[column].to_numpy() * scale
    ax.plot(x, y, color=color, marker="o", ms=3.5, **line)
    for k in range(len(x) - 1):
        if math.isclose(x[k], x[k + 1]) and math.isclose(y[k], y[k + 1]):
            continue
        ax.annotate(
            "",
            xy=((x[k] + x[k + 1]) / 2, (y[k] + y[k + 1]) / 2),
            xytext=(x[k], y[k]),
            arrowprops={"arrowstyle": "-|>", "color": color, "lw": 0, "mutation_scale": 12},
        )


def draw(table: pd.DataFrame, *, engine: str = common.DEFAULT_ENGINE) -> Figure:
    """The figure; returns the matplotlib Figure.

    Args:
        table: the sweep table (`sweep_{engine}.csv`); only its successful grid rows are drawn.
        engine: the integrator named in the title.
    """
    rows = common.grid(table)
    masses, emas = common.values(rows, "mass_kg"), common.values(rows, "ema")[::-1]
    amplifying = rows[rows["classification"] == "amplifying"]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(14.0, 4.6))
        for letter, ax, (column, scale, ylabel) in zip("ABC", axes, PANELS, strict=True):
            for i, mass in enumerate(masses):
                for ema in emas:
                    series = rows[common.matches(rows, {"mass_kg": mass, "ema": ema})]
                    series = series.sort_values("beta_kg_per_m")
                    _series(ax, series, column, scale, common.mass_color(mass, i), common.ema_line(ema))
            ax.plot(
                amplifying["peak_elastic_energy_J"] * 1e3,
                amplifying[column] * scale,
                ls="none",
                marker="o",
                ms=9,
                mfc="none",
                mec="#1a9641",
                mew=1.3,
            )
            ax.set_xlabel("peak elastic energy (mJ)")
            ax.set_ylabel(ylabel)
            ax.set_title(f"({letter})", loc="left", fontweight="bold")
            if rows.empty:
                common.no_data(ax)
        ax = axes[1]
        common.draw_power_limits(ax, rows)
        ax.set_ylim(bottom=0.0)
        top = max([ax.get_ylim()[1]] + [1.05e3 * w for w in common.power_limits_W(rows)])
        for limit in common.power_limits_W(rows)[:1]:
            ax.axhspan(
                limit * 1e3, top, label="amplification (> CE power limit)", **common.AMPLIFICATION_FILL
            )
        ax.set_ylim(0.0, top)
        for a in axes:
            a.set_xlim(left=0.0)

        handles = [Line2D([], [], color=common.mass_color(m, i), lw=2) for i, m in enumerate(masses)]
        labels = [common.mass_label(m) for m in masses]
        handles += [Line2D([], [], color="0.3", **common.ema_line(e)) for e in emas]
        labels += [common.ema_label(e) for e in emas]
        handles += [Line2D([], [], ls="none", marker="o", ms=9, mfc="none", mec="#1a9641")]
        labels += ["amplifying run"]
        handles += ax.get_legend_handles_labels()[0]
        labels += ax.get_legend_handles_labels()[1]
        handles += [Line2D([], [], color="0.3", marker=r"$\rightarrow$", ls="none", ms=10)]
        labels += ["increasing β"]
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), bbox_to_anchor=(0.5, 0.0))
        fig.suptitle(f"Fig. 8: power and recoil timing vs stored elastic energy ({engine})")
        fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    table = common.load_sweep(tables_dir, engine)
    return common.save_figure(draw(table, engine=engine), out_dir, "fig8", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
