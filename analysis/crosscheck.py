"""The crosscheck's figures, from its saved trace tables: OpenSim 4.6 beside this project.

`draw(frame, title=...)` draws one run: three rows (tendon force, fibre length,
MT power), each with OpenSim's trace and ours, and the difference on a twin
axis. `draw_loads(table)` draws the 45 paper loads' peak MT power, ours against
OpenSim's, and the relative difference. Both draw saved tables only: the
`hillmt crosscheck` study (hillmt_mj.studies.crosscheck) writes them and
passes them in; nothing here simulates.

A trace table has `time_s` and, for each side in SIDES, the columns
`<side>_tendon_force_N`, `<side>_fiber_length_m` and `<side>_mt_power_W`.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from hillmt_mj.analysis.plotting import STYLE

#: The two sides, as the tables name them, with their labels and line styles.
SIDES = {
    "opensim": {
        "label": "OpenSim 4.6 DeGrooteFregly2016Muscle",
        "color": "#4575b4",
        "ls": "-",
        "lw": 2.4,
        "alpha": 0.6,
    },
    "ours": {"label": "hillmt_mj (MuJoCo)", "color": "black", "ls": "--", "lw": 1.0, "alpha": 1.0},
}
#: The rows: the column's stem, its axis label and its scale to the plotted unit.
ROWS = (
    ("tendon_force_N", "tendon force (N)", 1.0),
    ("fiber_length_m", "fibre length (mm)", 1e3),
    ("mt_power_W", "MT power (mW)", 1e3),
)


def draw(frame: pd.DataFrame, *, title: str = "") -> Figure:
    """One run's traces, OpenSim's and ours side by side, with their difference.

    Args:
        frame: a trace table (columns in this module's docstring).
        title: the figure's title.

    Returns:
        The matplotlib Figure.
    """
    t_ms = frame["time_s"].to_numpy() * 1e3
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(len(ROWS), 1, figsize=(6.4, 7.2), sharex=True)
        for ax, (stem, label, scale) in zip(axes, ROWS, strict=True):
            for side, style in SIDES.items():
                ax.plot(
                    t_ms,
                    frame[f"{side}_{stem}"] * scale,
                    color=style["color"],
                    ls=style["ls"],
                    lw=style["lw"],
                    alpha=style["alpha"],
                    label=style["label"],
                )
            ax.set_ylabel(label)
            twin = ax.twinx()
            difference = (frame[f"ours_{stem}"] - frame[f"opensim_{stem}"]) * scale
            twin.plot(t_ms, difference, color="#d73027", lw=0.7, label="ours − OpenSim")
            twin.set_ylabel("ours − OpenSim", color="#d73027")
            twin.tick_params(axis="y", colors="#d73027")
            twin.grid(False)
        axes[-1].set_xlabel("time (ms)")
        handles = [line for line in axes[0].get_lines()]
        handles += axes[0].figure.axes[len(ROWS)].get_lines()  # the first twin's difference
        fig.legend(handles=handles, loc="upper center", ncol=3, bbox_to_anchor=(0.5, 0.955), fontsize=8)
        if title:
            fig.suptitle(title)
        fig.tight_layout(rect=(0, 0, 1, 0.93))
    return fig


def draw_loads(table: pd.DataFrame) -> Figure:
    """The paper loads' peak MT power: ours against OpenSim's, and the size of the difference.

    Args:
        table: the crosscheck table's load rows, with `peak_mt_power_W_opensim`,
            `peak_mt_power_W_ours`, `peak_mt_power_error` (signed, 1) and, where
            present, `peak_mt_power_error_explicit` (ours on the explicit rates).

    Returns:
        The matplotlib Figure.
    """
    with plt.rc_context(STYLE):
        fig, (left, right) = plt.subplots(1, 2, figsize=(8.4, 3.6))
        theirs = table["peak_mt_power_W_opensim"].to_numpy() * 1e3
        ours = table["peak_mt_power_W_ours"].to_numpy() * 1e3
        left.scatter(theirs, ours, s=14, color="black")
        span = np.array([0.0, max(theirs.max(), ours.max()) * 1.05])
        left.plot(span, span, color="0.6", lw=0.8)
        left.set_xlabel("OpenSim peak MT power (mW)")
        left.set_ylabel("hillmt_mj peak MT power (mW)")
        index = np.arange(len(table))
        floor = 1e-9  # a difference of exactly 0 on a log axis
        right.scatter(
            index,
            np.maximum(table["peak_mt_power_error"].abs() * 100.0, floor),
            s=14,
            color="black",
            label="ours",
        )
        if "peak_mt_power_error_explicit" in table:
            right.scatter(
                index,
                np.maximum(table["peak_mt_power_error_explicit"].abs() * 100.0, floor),
                s=14,
                facecolors="none",
                edgecolors="0.5",
                label="ours, the explicit rates",
            )
        right.axhline(0.5, color="#d73027", ls="--", lw=0.8, label="target 0.5%")
        right.set_yscale("log")
        right.set_xlabel("paper load (grid order)")
        right.set_ylabel("abs(peak MT power, ours − OpenSim) (%)")
        right.legend(loc="upper right", bbox_to_anchor=(1.0, 0.93), fontsize=8)
        fig.tight_layout()
    return fig
