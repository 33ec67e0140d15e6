"""Phase maps: amplification over log-mass x log-β at one EMA, from a `hillmt phasemap` table.

Panel A is the amplification (peak MT power over the CE power limit) with its
= 1 contour; panel B is the classification (amplifying, between,
attenuating). Both carry the inertial/drag = 1.5 contour of the paper's
claim (drawn on log10 of the ratio). Runs that failed are left blank.

`hillmt phasemap` (hillmt_mj.studies.phasemap) passes in its map's set and the
paper's threshold; the defaults here serve this module's own command line.
"""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from hillmt_mj.analysis import common
from hillmt_mj.analysis.plotting import STYLE
from hillmt_mj.sim.metrics import CLASSES
from hillmt_mj.sweeps import sweep

#: The map's `set` in a `hillmt phasemap` table and the paper's inertial/drag threshold, for
#: the command line; the study passes in its own (tests/test_phasemap.py checks they agree).
DEFAULT_MAP_SET = "grid"
DEFAULT_RATIO_THRESHOLD = 1.5

#: Class -> code in panel B's mesh, and its colour.
CLASS_CODES = {"attenuating": 0, "between": 1, "amplifying": 2}
CLASS_COLORS = {"attenuating": "#9e74c9", "between": "0.85", "amplifying": "#a6d96a"}
RATIO_STYLE = {"colors": "black", "linestyles": "--", "linewidths": 1.4}
UNITY_STYLE = {"colors": "white", "linestyles": "-", "linewidths": 1.2}


def map_rows(table: pd.DataFrame, ema: float, *, map_set: str = DEFAULT_MAP_SET) -> pd.DataFrame:
    """The map's successful rows at one EMA."""
    rows = sweep.ok_rows(table[table["set"] == map_set])
    return rows[common.matches(rows, {"ema": ema})]


def emas(table: pd.DataFrame, *, map_set: str = DEFAULT_MAP_SET) -> list[float]:
    """The map's EMAs, largest first."""
    return common.values(table[table["set"] == map_set], "ema")[::-1]


def grids(rows):
    """(masses kg, betas kg/m, {column: 2-D array [beta, mass]}) of one EMA's rows; NaN where missing."""
    masses, betas = common.values(rows, "mass_kg"), common.values(rows, "beta_kg_per_m")
    out = {}
    for column in ("amplification", "inertial_drag_ratio", "classification"):
        z = np.full((len(betas), len(masses)), np.nan)
        for _, r in rows.iterrows():
            i = _index(betas, r["beta_kg_per_m"])
            j = _index(masses, r["mass_kg"])
            z[i, j] = CLASS_CODES[r[column]] if column == "classification" else float(r[column])
        out[column] = z
    return np.asarray(masses), np.asarray(betas), out


def _index(values, value) -> int:
    return next(k for k, v in enumerate(values) if math.isclose(v, float(value), rel_tol=1e-9))


def log_edges(centers) -> np.ndarray:
    """Cell edges halfway between centers in log space (a single center gets a factor-1.5 cell)."""
    logs = np.log10(np.asarray(centers, dtype=float))
    if len(logs) == 1:
        half = math.log10(1.5)
        return 10.0 ** np.array([logs[0] - half, logs[0] + half])
    mids = (logs[1:] + logs[:-1]) / 2
    return 10.0 ** np.concatenate([[2 * logs[0] - mids[0]], mids, [2 * logs[-1] - mids[-1]]])


def draw(
    table: pd.DataFrame,
    *,
    ema: float,
    map_set: str = DEFAULT_MAP_SET,
    ratio_threshold: float = DEFAULT_RATIO_THRESHOLD,
    engine: str = common.DEFAULT_ENGINE,
) -> Figure:
    """One EMA's phase map; returns the matplotlib Figure.

    Args:
        table: the phase-map sweep table; only its successful rows of set `map_set` are drawn.
        ema: the EMA whose map is drawn.
        map_set: the `set` of the map's runs.
        ratio_threshold: the inertial/drag ratio whose contour is drawn dashed.
        engine: the integrator named in the title.
    """
    rows = map_rows(table, ema, map_set=map_set)
    with plt.rc_context({**STYLE, "axes.grid": False}):
        fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11.0, 4.6), sharey=True)
        if rows.empty:
            common.no_data(ax_a)
            common.no_data(ax_b)
            fig.suptitle(f"phase map, EMA = {ema:g} ({engine})")
            return fig
        masses, betas, z = grids(rows)
        x, y = log_edges(masses * 1e3), log_edges(betas)
        amp = np.ma.masked_invalid(z["amplification"])
        mesh = ax_a.pcolormesh(x, y, amp, cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ax_a, label="amplification (peak MT power / CE limit)")
        classes = np.ma.masked_invalid(z["classification"])
        cmap = ListedColormap([CLASS_COLORS[c] for c in sorted(CLASS_CODES, key=CLASS_CODES.get)])
        ax_b.pcolormesh(x, y, classes, cmap=cmap, norm=BoundaryNorm([-0.5, 0.5, 1.5, 2.5], 3), shading="flat")
        handles = [Patch(color=CLASS_COLORS[c], label=c) for c in CLASSES]
        if len(masses) >= 2 and len(betas) >= 2:
            grid_x, grid_y = np.meshgrid(masses * 1e3, betas)
            with np.errstate(divide="ignore", invalid="ignore"):
                log_ratio = np.ma.masked_invalid(np.log10(z["inertial_drag_ratio"]))
            for ax in (ax_a, ax_b):
                if log_ratio.min() < math.log10(ratio_threshold) < log_ratio.max():
                    ax.contour(grid_x, grid_y, log_ratio, levels=[math.log10(ratio_threshold)], **RATIO_STYLE)
            if amp.min() < 1.0 < amp.max():
                ax_a.contour(grid_x, grid_y, amp, levels=[1.0], **UNITY_STYLE)
        label = f"inertial/drag = {ratio_threshold:g}"
        handles.append(Line2D([], [], color="black", ls="--", lw=1.4, label=label))
        for ax, title in ((ax_a, "A  amplification (white: = 1)"), (ax_b, "B  classification")):
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("plate mass m (g)")
            ax.set_title(title, loc="left", fontweight="bold")
        ax_a.set_ylabel("drag multiplier β (kg/m)")
        ax_b.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0))
        fig.suptitle(f"phase map, EMA = {ema:g}: {len(masses)} masses x {len(betas)} β ({engine})")
        fig.tight_layout()
    return fig


def name(ema: float) -> str:
    """The figure's file stem: phase_ema0.1 and so on."""
    return f"phase_ema{ema:g}"


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw each EMA's map from the table in tables_dir and save it as PNG and PDF in out_dir.

    Returns:
        The paths written.
    """
    table = common.load_sweep(tables_dir, engine)
    paths = []
    for ema in emas(table):
        paths += common.save_figure(draw(table, ema=ema, engine=engine), out_dir, name(ema), engine)
    return paths


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
