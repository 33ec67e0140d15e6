"""Fig. 4: peak MT, CE and SEE power vs β; rows are masses, columns are components.

The CE power limit is dashed on every panel. The lowest and highest peak MT
power of the whole grid are circled (blue, red) in the MT column; the Xenopus
condition (3 g, β = 0.25 kg/m, EMA = 0.1) is boxed black.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure

from hillmt_mj.analysis import common
from hillmt_mj.analysis.plotting import STYLE

COLUMNS = (("peak_mt_power_W", "MT"), ("peak_ce_power_W", "CE"), ("peak_see_power_W", "SEE"))


def draw(table: pd.DataFrame, *, engine: str = common.DEFAULT_ENGINE) -> Figure:
    """The figure; returns the matplotlib Figure.

    Args:
        table: the sweep table (`sweep_{engine}.csv`); only its successful grid rows are drawn.
        engine: the integrator named in the title.
    """
    rows = common.grid(table)
    masses, emas = common.values(rows, "mass_kg"), common.values(rows, "ema")[::-1]
    lowest = rows.loc[rows["peak_mt_power_W"].idxmin()] if len(rows) else None
    highest = rows.loc[rows["peak_mt_power_W"].idxmax()] if len(rows) else None
    xenopus = rows[common.matches(rows, common.XENOPUS)]
    with plt.rc_context(STYLE):
        n = max(len(masses), 1)
        fig, axes = plt.subplots(n, 3, figsize=(10.0, 2.9 * n), sharex=True, squeeze=False)
        for i, mass in enumerate(masses):
            at_mass = rows[common.matches(rows, {"mass_kg": mass})]
            for k, (column, name) in enumerate(COLUMNS):
                ax = axes[i, k]
                for j, ema in enumerate(emas):
                    series = at_mass[common.matches(at_mass, {"ema": ema})].sort_values("beta_kg_per_m")
                    ax.plot(
                        series["beta_kg_per_m"],
                        series[column] * 1e3,
                        ms=5,
                        lw=0.8,
                        label=common.ema_label(ema),
                        **common.ema_style(ema, j),
                    )
                common.draw_power_limits(ax, at_mass)
                for _, row in xenopus[common.matches(xenopus, {"mass_kg": mass})].iterrows():
                    ax.plot(
                        row["beta_kg_per_m"],
                        row[column] * 1e3,
                        marker="s",
                        ms=13,
                        mfc="none",
                        mec=common.XENOPUS_COLOR,
                        mew=1.2,
                        ls="none",
                        label="Xenopus condition",
                    )
                if k == 0:
                    for row, color, label in (
                        (lowest, common.LOWEST_COLOR, "lowest MT power"),
                        (highest, common.HIGHEST_COLOR, "highest MT power"),
                    ):
                        if row is not None and math.isclose(row["mass_kg"], mass, rel_tol=1e-6):
                            ax.plot(
                                row["beta_kg_per_m"],
                                row[column] * 1e3,
                                marker="o",
                                ms=14,
                                mfc="none",
                                mec=color,
                                mew=1.6,
                                ls="none",
                                label=label,
                            )
                    ax.set_ylabel(f"{common.mass_label(mass)}\npeak power (mW)")
                ax.set_xscale("log")
                ax.set_ylim(bottom=0.0)
                if i == 0:
                    ax.set_title(f"peak {name} power")
                ax.set_title(f"{'ABCDEFG'[i]}{k + 1}", loc="left", fontweight="bold")
        if not masses:
            common.no_data(axes[0, 0])
        handles, labels = {}, []
        for ax in axes.flat:
            for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
                handles.setdefault(lab, h)
        labels = list(handles)
        fig.legend(
            [handles[lab] for lab in labels],
            labels,
            loc="lower center",
            ncol=len(labels),
            bbox_to_anchor=(0.5, 0.0),
        )
        for ax in axes[-1]:
            ax.set_xlabel("drag multiplier β (kg/m)")
        fig.suptitle(f"Fig. 4: components of peak MT power ({engine})")
        fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    table = common.load_sweep(tables_dir, engine)
    return common.save_figure(draw(table, engine=engine), out_dir, "fig4", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
