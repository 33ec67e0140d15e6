"""Matplotlib figures shared by the CLI and the analysis scripts.

Every function draws from a trace table (`Trace.to_frame()` or its CSV), so
figures never need to re-simulate. Axes use mW, ms and mm for legibility.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

#: One style for every figure of the project.
STYLE = {
    "figure.dpi": 120,
    "savefig.dpi": 200,
    "font.size": 9,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.frameon": False,
}
COLORS = {"mt": "black", "ce": "#8c510a", "see": "#d73027", "drag": "#4575b4", "inertial": "#fd8d3c"}
LIMIT_STYLE = {"color": "0.5", "linestyle": "--", "linewidth": 1.0}


def trace_panels(frame: pd.DataFrame, *, title: str = "", power_limit_W: float | None = None):
    """The paper's Fig. 2/5/6 panels for one run, as a figure of four rows.

    Rows: excitation and activation, then the three rows of `draw_trace_rows`.

    Args:
        frame: a trace table with the columns of `hillmt_mj.traces.Trace`.
        title: figure title.
        power_limit_W: the CE power limit (W), drawn when given.

    Returns:
        The matplotlib Figure.
    """
    t_ms = frame["time_s"] * 1e3
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(4, 1, figsize=(6.0, 8.0), sharex=True)
        ax = axes[0]
        ax.plot(t_ms, frame["excitation"], color="0.6", label="excitation u")
        ax.plot(t_ms, frame["activation"], color="black", label="activation")
        ax.set_ylabel("(1)")
        draw_trace_rows(axes[1:], frame, power_limit_W=power_limit_W)
        for ax in axes:
            ax.legend(loc="upper right")
        if title:
            fig.suptitle(title)
        fig.tight_layout()
    return fig


def draw_trace_rows(
    axes, frame: pd.DataFrame, *, title: str = "", power_limit_W: float | None = None
) -> None:
    """The paper's Fig. 5/6 rows for one run, drawn into three given axes.

    Rows: the load force (EMA x MT force) with its inertial and drag parts;
    MT, CE and SEE velocity; MT, CE, drag and SEE power, with the CE power
    limit dashed when given (W).
    """
    t_ms = frame["time_s"] * 1e3
    ax = axes[0]
    ax.plot(t_ms, frame["load_force_N"], color=COLORS["mt"], ls="--", label="total = EMA × MT force")
    ax.plot(t_ms, frame["inertial_force_N"], color=COLORS["inertial"], label="inertial m a")
    ax.fill_between(t_ms, frame["drag_force_N"], color=COLORS["drag"], alpha=0.3, lw=0, label="drag β v²")
    ax.set_ylabel("load force (N)")
    if title:
        ax.set_title(title)

    ax = axes[1]
    ax.plot(t_ms, frame["mt_velocity_m_per_s"] * 1e3, color=COLORS["mt"], ls="--", label="MT")
    ax.plot(t_ms, frame["ce_velocity_m_per_s"] * 1e3, color=COLORS["ce"], label="CE")
    ax.fill_between(
        t_ms, frame["see_velocity_m_per_s"] * 1e3, color=COLORS["see"], alpha=0.3, lw=0, label="SEE"
    )
    ax.set_ylabel("velocity (mm/s)\nshortening < 0")

    ax = axes[2]
    ax.plot(t_ms, frame["mt_power_W"] * 1e3, color=COLORS["mt"], ls="--", label="MT")
    ax.plot(t_ms, frame["ce_power_W"] * 1e3, color=COLORS["ce"], label="CE")
    ax.fill_between(t_ms, frame["drag_power_W"] * 1e3, color=COLORS["drag"], alpha=0.3, lw=0, label="drag")
    ax.fill_between(t_ms, frame["see_power_W"] * 1e3, color=COLORS["see"], alpha=0.3, lw=0, label="SEE")
    if power_limit_W is not None:
        ax.axhline(power_limit_W * 1e3, label="CE power limit", **LIMIT_STYLE)
    ax.set_ylabel("power (mW)")
    ax.set_xlabel("time (ms)")


def save(fig, path, *, formats=None) -> list[str]:
    """Save a figure to `path` (PNG where it has no extension), and beside it in each extra format; close it.

    Returns:
        The paths written.
    """
    import pathlib

    path = pathlib.Path(path)
    paths = [path] + [path.with_suffix("." + f) for f in (formats or ())]
    for p in paths:
        # The format named, so that a path with no extension is written as PNG to that very name
        # (matplotlib would add ".png" to it).
        fig.savefig(p, bbox_inches="tight", **({} if p.suffix else {"format": "png"}))
    plt.close(fig)
    return [str(p) for p in paths]
