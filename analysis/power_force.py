"""The paper's lowest-power run against the equations: peak MT power vs peak MT force.

Grey: the 45 grid runs read at every step (circles) and from 10 ms samples
(crosses). Coloured: the lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1) over
activation time constants (colour) and load masses, at every step. The band
between the two lines is the least and greatest power over force of those
runs at every step; the star is the paper's point, 25 mW at the 0.63 N that
its 0.16 mJ needs, outside it.
"""

from __future__ import annotations

import math
import pathlib

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from hillmt_mj.analysis import common
from hillmt_mj.analysis.plotting import STYLE

#: The tables it draws, beside the sweep table: the engine read from 10 ms samples, and the runs.
SAMPLED_ENGINE = "mujoco_10ms"
RUNS_CSV = "power_force.csv"
EVERY_STEP = "every step"
#: The paper's lowest-power run: 25 mW, and 0.16 mJ at k = 1250 N/m.
PAPER_POWER_W = 0.025
PAPER_ENERGY_J = 0.16e-3
STIFFNESS_N_PER_M = 1250.0


def draw(
    table: pd.DataFrame,
    sampled: pd.DataFrame,
    runs: pd.DataFrame,
    *,
    paper_power_W: float = PAPER_POWER_W,
    paper_force_N: float = math.sqrt(2.0 * STIFFNESS_N_PER_M * PAPER_ENERGY_J),
) -> Figure:
    """The figure.

    Args:
        table, sampled: the engine's sweep table at every step and from 10 ms samples.
        runs: one row per run and reading (`reading`, `activation_time_constant_s`,
            `mass_kg`, `peak_force_N`, `peak_mt_power_W`).
        paper_power_W, paper_force_N: the paper's point.
    """
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(6.4, 4.8))
        for t, marker, name in ((table, "o", "grid, every step"), (sampled, "x", "grid, 10 ms samples")):
            g = common.grid(t)
            ax.scatter(g.peak_force_N, 1e3 * g.peak_mt_power_W, marker=marker, s=14, color="0.6", label=name)
        own = runs[runs.reading == EVERY_STEP]
        taus = sorted(own.activation_time_constant_s.unique())
        colors = plt.cm.viridis(np.linspace(0.0, 0.9, len(taus)))
        for tau, color in zip(taus, colors, strict=True):
            r = own[np.isclose(own.activation_time_constant_s, tau)].sort_values("mass_kg")
            ax.plot(
                r.peak_force_N,
                1e3 * r.peak_mt_power_W,
                "o-",
                color=color,
                ms=4,
                label=f"a/b = {1e3 * tau:g} ms",
            )
        ratio = own.peak_mt_power_W / own.peak_force_N
        force = np.geomspace(0.1, 2.0, 50)  # the lowest-power run's range of forces
        lo, hi = float(ratio.min()), float(ratio.max())
        ax.fill_between(force, 1e3 * lo * force, 1e3 * hi * force, color="tab:green", alpha=0.12)
        ax.plot(force, 1e3 * lo * force, color="tab:green", lw=0.8, label=f"{lo:.3f} to {hi:.3f} m/s")
        ax.plot(force, 1e3 * hi * force, color="tab:green", lw=0.8)
        ax.plot(
            paper_force_N, 1e3 * paper_power_W, "*", color="tab:red", ms=14, label="paper: 25 mW, 0.16 mJ"
        )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("peak MT force (N)")
        ax.set_ylabel("peak MT power (mW)")
        ax.set_title("Peak MT power vs peak MT force: the paper's lowest-power run")
        ax.legend(fontsize=7, loc="upper left")
        fig.tight_layout()
    return fig


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure from the tables in tables_dir; save it as PNG and PDF in out_dir."""
    tables_dir = pathlib.Path(tables_dir)
    table = common.load_sweep(tables_dir, engine)
    sampled = common.load_sweep(tables_dir, SAMPLED_ENGINE)
    runs = pd.read_csv(tables_dir / RUNS_CSV)
    return common.save_figure(draw(table, sampled, runs), out_dir, "power_force", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
