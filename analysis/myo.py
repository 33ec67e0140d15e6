"""Figures of `hillmt myo` (the paper's question at the human ankle), from its saved tables only.

myo_amplification.png: peak MT power over peak CE power of the triceps
against the Achilles strain at F_max, per load. myo_power.png: the
triceps's summed MT and CE power over time, per load and strain.
"""

from __future__ import annotations

import pathlib

import pandas as pd

from hillmt_mj.analysis.plotting import LIMIT_STYLE, STYLE, plt, save

FIGURES = ("myo_amplification.png", "myo_power.png")
LOAD_COLORS = {"inertial": "#fd8d3c", "fluid": "#4575b4"}


def draw_amplification(runs: pd.DataFrame):
    """Amplification against strain, one line per load and start pose (the first start's solid)."""
    starts = list(dict.fromkeys(runs["start_ankle_rad"]))
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(5.0, 3.4))
        for (load, q0), rows in runs.groupby(["load", "start_ankle_rad"], sort=False):
            main = q0 == starts[0]
            ax.plot(
                100 * rows["tendon_strain_at_f_max"],
                rows["amplification"],
                "o-" if main else ".:",
                color=LOAD_COLORS.get(load),
                alpha=1.0 if main else 0.3 + 0.4 * (starts.index(q0) % 2),
                label=f"{load}, start {q0:g} rad",
            )
        ax.axhline(1.0, **LIMIT_STYLE)
        ax.set_xlabel("Achilles strain at F_max (%)")
        ax.set_ylabel("peak MT power / peak CE power")
        ax.set_title("triceps surae at the ankle", loc="left")
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7)
        fig.tight_layout()
    return fig


def draw_power(traces: pd.DataFrame):
    """MT (solid) and CE (dashed) power of the triceps over time: a panel per load, a shade per strain."""
    loads = list(dict.fromkeys(traces["load"]))
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(loads), figsize=(4.0 * len(loads), 3.2), sharey=True, squeeze=False)
        for ax, load in zip(axes[0], loads, strict=True):
            rows = traces[traces["load"] == load]
            strains = sorted(rows["tendon_strain_at_f_max"].unique())
            cmap = plt.get_cmap("viridis")
            for i, s in enumerate(strains):
                r = rows[rows["tendon_strain_at_f_max"] == s]
                c = cmap(i / max(len(strains) - 1, 1))
                ax.plot(1e3 * r["time_s"], r["mt_power_W"], color=c, label=f"{100 * s:g}%")
                ax.plot(1e3 * r["time_s"], r["ce_power_W"], color=c, linestyle="--", linewidth=0.8)
            ax.set_title(f"{load} load (solid MT, dashed CE)", loc="left")
            ax.set_xlabel("time (ms)")
        axes[0][0].set_ylabel("triceps power (W)")
        axes[0][-1].legend(title="strain", fontsize=7)
        fig.tight_layout()
    return fig


def make(tables_dir, out_dir) -> list[str]:
    """Draw both figures from runs.csv and traces.csv in tables_dir into out_dir; returns the paths."""
    tables_dir, out_dir = pathlib.Path(tables_dir), pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs = pd.read_csv(tables_dir / "runs.csv")
    traces = pd.read_csv(tables_dir / "traces.csv")
    paths = save(draw_amplification(runs), out_dir / FIGURES[0])
    paths += save(draw_power(traces), out_dir / FIGURES[1])
    return paths
