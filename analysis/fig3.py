"""Fig. 3: peak MT force vs the drag multiplier β, one panel per mass, one series per EMA."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure

from hillmt_mj.analysis import common
from hillmt_mj.analysis.plotting import STYLE


def draw(table: pd.DataFrame, *, engine: str = common.DEFAULT_ENGINE) -> Figure:
    """The figure; returns the matplotlib Figure.

    Args:
        table: the sweep table (`sweep_{engine}.csv`); only its successful grid rows are drawn.
        engine: the integrator named in the title.
    """
    rows = common.grid(table)
    masses, emas = common.values(rows, "mass_kg"), common.values(rows, "ema")[::-1]
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(max(len(masses), 1), 1, figsize=(4.5, 8.0), sharex=True, squeeze=False)
        axes = axes[:, 0]
        for letter, ax, mass in zip("ABCDEFG", axes, masses, strict=False):
            at_mass = rows[common.matches(rows, {"mass_kg": mass})]
            for j, ema in enumerate(emas):
                series = at_mass[common.matches(at_mass, {"ema": ema})].sort_values("beta_kg_per_m")
                ax.plot(
                    series["beta_kg_per_m"],
                    series["peak_force_N"],
                    ms=5,
                    lw=0.8,
                    label=common.ema_label(ema),
                    **common.ema_style(ema, j),
                )
            ax.set_xscale("log")
            ax.set_ylabel("peak MT force (N)")
            ax.set_title(f"({letter}) {common.mass_label(mass)}", loc="left")
        if not masses:
            common.no_data(axes[0])
        axes[0].legend(loc="upper left")
        axes[-1].set_xlabel("drag multiplier β (kg/m)")
        fig.suptitle(f"Fig. 3: peak MT force ({engine})")
        fig.tight_layout()
    return fig


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    table = common.load_sweep(tables_dir, engine)
    return common.save_figure(draw(table, engine=engine), out_dir, "fig3", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
