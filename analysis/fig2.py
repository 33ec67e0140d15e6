"""Fig. 2: raw output of the Xenopus run (3 g, β = 0.25 kg/m, EMA = 0.1).

(A) activation; (B) CE force and SEE displacement; (C) CE, MT and load
displacement; (D) CE, MT and SEE velocity. Shortening is negative.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd
from matplotlib.figure import Figure

from hillmt_mj.analysis import common
from hillmt_mj.analysis.plotting import COLORS, STYLE

KEY = "fig2"


def draw(frame: pd.DataFrame, *, engine: str = common.DEFAULT_ENGINE) -> Figure:
    """The figure; returns the matplotlib Figure.

    Args:
        frame: the Xenopus run's trace table (`traces/{engine}_fig2.csv`).
        engine: the integrator named in the title.
    """
    cond = common.TRACE_CONDITIONS[KEY]
    t_ms = frame["time_s"] * 1e3
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(4, 1, figsize=(6.0, 8.5), sharex=True)

        ax = axes[0]
        ax.plot(t_ms, frame["excitation"], color="0.6", lw=1.0, label="excitation")
        ax.plot(t_ms, frame["activation"], color="black", label="activation")
        ax.set_ylabel("activation (1)")
        ax.legend(loc="upper right")

        ax = axes[1]
        ax.plot(t_ms, frame["mt_force_N"], color=COLORS["ce"], label="CE force (= MT force)")
        ax.set_ylabel("CE force (N)", color=COLORS["ce"])
        twin = ax.twinx()
        twin.plot(t_ms, frame["see_length_m"] * 1e3, color=COLORS["see"], ls="--", label="SEE displacement")
        twin.set_ylabel("SEE displacement (mm)", color=COLORS["see"])
        twin.grid(False)
        twin.spines["right"].set_visible(True)
        handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        ax.legend(handles=handles, loc="upper left")

        ax = axes[2]
        ax.plot(t_ms, frame["ce_length_m"] * 1e3, color=COLORS["ce"], label="CE")
        ax.plot(t_ms, frame["mt_length_m"] * 1e3, color=COLORS["mt"], ls="--", label="MT")
        ax.set_ylabel("CE, MT displacement (mm)")
        twin = ax.twinx()
        twin.plot(t_ms, frame["load_position_m"] * 1e3, color="0.45", ls="-.", label="load (right axis)")
        twin.set_ylabel("load displacement (mm)", color="0.45")
        twin.grid(False)
        twin.spines["right"].set_visible(True)
        handles = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        ax.legend(handles=handles, loc="lower left")

        ax = axes[3]
        ax.plot(t_ms, frame["ce_velocity_m_per_s"] * 1e3, color=COLORS["ce"], label="CE")
        ax.plot(t_ms, frame["mt_velocity_m_per_s"] * 1e3, color=COLORS["mt"], ls="--", label="MT")
        ax.fill_between(
            t_ms, frame["see_velocity_m_per_s"] * 1e3, color=COLORS["see"], alpha=0.3, lw=0, label="SEE"
        )
        ax.axhline(0.0, color="0.3", lw=0.5)
        ax.set_ylabel("velocity (mm/s)\nshortening < 0")
        ax.set_xlabel("time (ms)")
        ax.legend(loc="upper right")

        for letter, ax in zip("ABCD", axes, strict=True):
            ax.set_title(letter, loc="left", fontweight="bold")
        fig.suptitle(f"Fig. 2: raw output ({common.condition_title(cond)}; {engine})")
        fig.tight_layout()
    return fig


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    frame = common.load_trace(tables_dir, KEY, engine)
    return common.save_figure(draw(frame, engine=engine), out_dir, "fig2", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
