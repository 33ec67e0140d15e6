"""The figure of `hillmt myo --validate`, from its saved tables only (validation.csv, validation_traces.csv).

myo_validation.png: left, each converted muscle's worst and RMS force error
against OpenSim over its peak force at the validated settings, sorted, and its worst at the
host's step (ticks), on a log axis with the target; right, the traced muscles' tendon
force on both sides over the gait (MuJoCo at both steps), with the bursts.
"""

from __future__ import annotations

import pathlib

import pandas as pd

from hillmt_mj.analysis.plotting import LIMIT_STYLE, STYLE, plt, save

FIGURES = ("myo_validation.png",)


def draw(table: pd.DataFrame, traces: pd.DataFrame, *, target_of_peak: float):
    """The errors per muscle (left), the target over the peak force (1), and the traced muscles' forces."""
    rows = table[table["converted"].astype(bool)].sort_values("force_error_max_of_peak")
    muscles = list(dict.fromkeys(traces["muscle"]))
    with plt.rc_context(STYLE):
        fig = plt.figure(figsize=(10.0, 0.13 * len(rows) + 1.5))
        grid = fig.add_gridspec(len(muscles), 2, width_ratios=(1.0, 1.3))
        ax = fig.add_subplot(grid[:, 0])
        y = range(len(rows))
        ax.barh(y, 100 * rows["force_error_max_of_peak"], color="#4575b4", label="worst")
        ax.barh(y, 100 * rows["force_error_rms_of_peak"], color="#fd8d3c", height=0.4, label="RMS")
        ax.plot(
            100 * rows["host_step_force_error_max_of_peak"],
            list(y),
            "k|",
            markersize=4,
            label="worst, at the host's step",
        )
        ax.axvline(100 * target_of_peak, **LIMIT_STYLE, label=f"{100 * target_of_peak:g}% target")
        ax.set_yticks(list(y), rows["muscle"], fontsize=5)
        ax.set_ylim(-0.7, len(rows) - 0.3)
        ax.set_xscale("log")  # the errors lie decades below the target
        ax.set_xlabel("|F_MuJoCo - F_OpenSim| / peak F (%)")
        ax.set_title("force error against OpenSim 4.6", loc="left")
        ax.legend(loc="lower right", fontsize=7)
        first = None
        for i, name in enumerate(muscles):
            axi = fig.add_subplot(grid[i, 1], sharex=first)
            first = first or axi
            r = traces[traces["muscle"] == name]
            axi.fill_between(
                r["time_s"], 0, r["excitation"] * r["opensim_force_N"].max(), color="0.92", step="post"
            )
            axi.plot(r["time_s"], r["opensim_force_N"], color="black", linewidth=2.0, label="OpenSim")
            axi.plot(r["time_s"], r["mujoco_force_N"], color="#d73027", linewidth=0.8, label="MuJoCo")
            host = r.dropna(subset=["mujoco_host_step_force_N"])
            axi.plot(
                host["time_s"],
                host["mujoco_host_step_force_N"],
                color="#4575b4",
                linewidth=0.8,
                linestyle="--",
                label="MuJoCo, host's step",
            )
            axi.set_ylabel(f"{name}\nF (N)", fontsize=7)
            if i < len(muscles) - 1:
                axi.tick_params(labelbottom=False)
        axi.set_xlabel("time (s)")
        fig.axes[1].legend(loc="upper left", fontsize=7)
        fig.tight_layout()
    return fig


def make(tables_dir, out_dir, *, target_of_peak: float) -> list[str]:
    """Draw the figure from validation.csv and validation_traces.csv in tables_dir into out_dir.

    Args:
        tables_dir, out_dir: folders.
        target_of_peak: the force error's target over the peak force (1), the study's.

    Returns:
        The paths written.
    """
    tables_dir, out_dir = pathlib.Path(tables_dir), pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = pd.read_csv(tables_dir / "validation.csv")
    traces = pd.read_csv(tables_dir / "validation_traces.csv")
    return save(draw(table, traces, target_of_peak=target_of_peak), out_dir / FIGURES[0])
