"""Fig. 7: sensitivity of peak MT power to a +10% change of mass, β or EMA.

One panel per mass. Along x, the grid points are grouped by β (labelled below
the axis) and, within a β group, by EMA (labelled under each cluster); each
cluster has three bars: the percent change of peak MT power for +10% mass
(brown), +10% β (blue) and +10% EMA (green), from `mt_power_change_pct`.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from hillmt_mj.analysis import common
from hillmt_mj.analysis.plotting import STYLE
from hillmt_mj.sweeps import sweep

BAR_W = 0.26
GROUP_GAP = 1.0


def _layout(betas, emas):
    """x of each (beta, ema) cluster centre; β groups separated by a gap."""
    positions, x = {}, 0.0
    for beta in betas:
        for ema in emas:
            positions[(beta, ema)] = x
            x += 1.0
        x += GROUP_GAP
    return positions


def draw(table: pd.DataFrame, *, engine: str = common.DEFAULT_ENGINE) -> Figure:
    """The figure; returns the matplotlib Figure.

    Args:
        table: the sweep table (`sweep_{engine}.csv`); only its successful rows are drawn.
        engine: the integrator named in the title.
    """
    table = sweep.ok_rows(table)
    rows = common.grid(table)
    base = rows.set_index("run")
    masses, betas = common.values(rows, "mass_kg"), common.values(rows, "beta_kg_per_m")
    emas = common.values(rows, "ema")[::-1]
    positions = _layout(betas, emas)
    sens = table[table["set"].isin(list(common.SENSITIVITY_SETS))]
    sens = sens[sens["base_run"].isin(base.index)]
    # Each sensitivity row sits at its base grid point, not at its own perturbed values.
    keys = base.loc[sens["base_run"], ["mass_kg", "beta_kg_per_m", "ema"]].to_numpy()
    extent = np.nanmax(np.abs(sens["mt_power_change_pct"])) if len(sens) else 1.0
    with plt.rc_context(STYLE):
        n = max(len(masses), 1)
        fig, axes = plt.subplots(n, 1, figsize=(11.0, 2.8 * n + 0.6), sharex=True, sharey=True, squeeze=False)
        axes = axes[:, 0]
        for i, mass in enumerate(masses):
            ax = axes[i]
            for s, (set_name, (_, color)) in enumerate(common.SENSITIVITY_SETS.items()):
                pick = (sens["set"] == set_name).to_numpy() & np.isclose(keys[:, 0].astype(float), mass)
                xs, heights = [], []
                for (_, beta, ema), change in zip(keys[pick], sens["mt_power_change_pct"][pick], strict=True):
                    x = _position(positions, float(beta), float(ema))
                    if x is not None:
                        xs.append(x + (s - 1) * BAR_W)
                        heights.append(change)
                ax.bar(xs, heights, width=BAR_W, color=color, edgecolor="none")
            ax.axhline(0.0, color="black", lw=0.6)
            ax.set_ylabel("Δ peak MT power (%)")
            ax.set_title(f"({'ABCDEFG'[i]}) {common.mass_label(mass)}", loc="left")
            ax.grid(axis="x", visible=False)
            for beta in betas[1:]:
                ax.axvline(positions[(beta, emas[0])] - 0.5 - GROUP_GAP / 2, color="0.7", lw=0.6)
        if not masses:
            common.no_data(axes[0])
        axes[0].set_ylim(-1.1 * extent, 1.1 * extent)
        ax = axes[-1]
        ax.set_xticks(list(positions.values()))
        ax.set_xticklabels([f"{ema:g}" for (_, ema) in positions], fontsize=7)
        ax.tick_params(axis="x", length=0)
        ax.set_xlabel("EMA (upper row) grouped by drag multiplier β (lower row, kg/m)", labelpad=30)
        for beta in betas:
            centre = np.mean([positions[(beta, ema)] for ema in emas])
            ax.annotate(
                f"β = {common.beta_label(beta)}",
                (centre, 0),
                xycoords=("data", "axes fraction"),
                xytext=(0, -20),
                textcoords="offset points",
                ha="center",
                va="top",
            )
        legend = [Patch(color=c, label=f"+10% {name}") for name, c in common.SENSITIVITY_SETS.values()]
        axes[0].legend(handles=legend, loc="upper right", ncol=3)
        fig.suptitle(f"Fig. 7: sensitivity of peak MT power ({engine})")
        fig.tight_layout()
    return fig


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    table = common.load_sweep(tables_dir, engine)
    return common.save_figure(draw(table, engine=engine), out_dir, "fig7", engine)


def _position(positions, beta, ema):
    for (b, e), x in positions.items():
        if np.isclose(b, beta) and np.isclose(e, ema):
            return x
    return None


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
