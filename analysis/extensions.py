"""The extensions study's figures, from a `hillmt extensions` table.

One figure per extension (`ext_<set>.png`): panel A sets each condition's
amplification with the extension against the paper grid's (the diagonal: no
change; the lines at 1: amplification), panel B the change of peak MT power
against β. `ext_inertial_only.png` draws the inertial-only runs'
amplification against the mass the muscle sees, m/EMA², with a static and a
time-varying EMA, beside Galantis & Woledge's ~1.4.

`hillmt extensions` (hillmt_mj.studies.extensions) passes in what its catalog
knows: each extension's title and the runs paired with their paper runs, the
inertial-only rows, the drag they ran at and the amplification the paper cites.
This module's own command line draws from the table alone, titling each
extension by its set.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from hillmt_mj.analysis import common
from hillmt_mj.analysis.plotting import LIMIT_STYLE, STYLE, save

#: For the command line: the `set` of the paper grid and of the static and time-varying
#: inertial-only runs in a `hillmt extensions` table, and the ~1.4 the paper cites from
#: Galantis & Woledge (2003); the study passes in its own (tests/test_extensions.py checks
#: they agree).
DEFAULT_PAPER_SET = "paper"
DEFAULT_INERTIAL_SETS = ("inertial_only", "inertial_only_dynamic_ema")
DEFAULT_CITED_AMPLIFICATION = 1.4

#: Marker fill per mass of the paper grid: hollow, half, full as the mass grows.
MASS_FILLS = {0.3e-3: "none", 3e-3: "left", 30e-3: "full"}


def _marker(row) -> dict:
    style = common.ema_style(float(row["ema"]))
    fill = next((f for m, f in MASS_FILLS.items() if np.isclose(m, float(row["mass_kg"]))), "full")
    face = "none" if fill == "none" else style["color"]
    return {
        "color": style["color"],
        "marker": style["marker"],
        "fillstyle": "full" if fill == "none" else fill,
        "markerfacecolor": face,
        "markersize": 6,
        "linestyle": "none",
    }


def _legend(emas) -> list:
    handles = [
        Line2D([], [], **{**_marker({"ema": e, "mass_kg": 30e-3}), "label": common.ema_label(e)})
        for e in emas
    ]
    handles += [
        Line2D(
            [],
            [],
            **{**_marker({"ema": emas[0], "mass_kg": m}), "color": "0.3", "label": common.mass_label(m)},
        )
        for m in MASS_FILLS
    ]
    return handles


def draw(both: pd.DataFrame, *, title: str) -> Figure:
    """One extension's figure; returns the matplotlib Figure.

    Args:
        both: the extension's successful runs, each joined to its successful paper run (the
            paper run's columns suffixed `_paper`).
        title: the extension's name, for the figure's title.
    """
    with plt.rc_context(STYLE):
        fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(11.0, 4.6))
        if both.empty:
            common.no_data(ax_a)
            common.no_data(ax_b)
        for _, row in both.iterrows():
            ax_a.plot(row["amplification_paper"], row["amplification"], **_marker(row))
            change = 100.0 * (row["peak_mt_power_W"] / row["peak_mt_power_W_paper"] - 1.0)
            ax_b.plot(row["beta_kg_per_m_paper"], change, **_marker(row))
        if not both.empty:
            values = np.concatenate([both["amplification"], both["amplification_paper"]]).astype(float)
            span = [values.min() * 0.95, values.max() * 1.05]
            ax_a.plot(span, span, color="0.6", lw=1.0, zorder=0)
            ax_a.axhline(1.0, **LIMIT_STYLE)
            ax_a.axvline(1.0, **LIMIT_STYLE)
        ax_a.set_xlabel("amplification, paper model")
        ax_a.set_ylabel("amplification, with the extension")
        ax_a.set_title("A  amplification per condition (dashed: = 1)", loc="left", fontweight="bold")
        ax_b.axhline(0.0, color="0.6", lw=1.0, zorder=0)
        ax_b.set_xscale("log")
        ax_b.set_xlabel("drag multiplier β (kg/m)")
        ax_b.set_ylabel("peak MT power change (%)")
        ax_b.set_title("B  peak MT power against the paper model", loc="left", fontweight="bold")
        emas = sorted({float(e) for e in both["ema"]}, reverse=True) if not both.empty else []
        if emas:
            ax_b.legend(handles=_legend(emas), loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
        fig.suptitle(f"{title}: the paper's 45 conditions (mujoco)")
        fig.tight_layout()
    return fig


def draw_inertial(
    static: pd.DataFrame, dynamic: pd.DataFrame, *, cited_amplification: float, beta_kg_per_m: float
) -> Figure:
    """The inertial-only runs, static against time-varying EMA; returns the matplotlib Figure.

    Args:
        static, dynamic: the successful inertial-only runs with a static and a time-varying EMA.
        cited_amplification: the amplification the paper cites for purely inertial loads.
        beta_kg_per_m: the vanishing drag multiplier the runs used (kg/m), for the title.
    """
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(figsize=(7.5, 4.6))
        for rows, dashes, label in ((static, "--", "static EMA"), (dynamic, "-", "time-varying EMA")):
            for ema in sorted({float(e) for e in rows["ema"]}, reverse=True):
                at = rows[np.isclose(rows["ema"].astype(float), ema)].sort_values("mass_kg")
                seen = at["mass_kg"].astype(float) / ema**2
                style = common.ema_style(ema)
                ax.plot(
                    seen,
                    at["amplification"],
                    linestyle=dashes,
                    marker=style["marker"],
                    color=style["color"],
                    markersize=4,
                    label=f"{label}, EMA = {ema:g} at rest",
                )
        ax.axhline(
            cited_amplification, color="black", lw=1.0, ls=":", label=f"~{cited_amplification:g} (G&W 2003)"
        )
        ax.axhline(1.0, **LIMIT_STYLE)
        ax.set_xscale("log")
        ax.set_xlabel("mass the muscle sees, m / EMA² (kg)")
        ax.set_ylabel("amplification (peak MT power / CE limit)")
        ax.set_title(f"inertial-only loads (β = {beta_kg_per_m:g} kg/m)", loc="left")
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
        fig.tight_layout()
    return fig


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw each extension's figure and the inertial-only one from the table in tables_dir.

    Every set but the paper grid and the inertial-only ones is taken for an extension and
    titled by its name. The figures are saved as PNGs in out_dir.

    Returns:
        The paths written.
    """
    if engine != common.DEFAULT_ENGINE:
        raise ValueError("the extensions study runs on the mujoco engine only")
    table = common.load_sweep(tables_dir)
    by_set = {name: rows for name, rows in table.groupby("set", sort=True)}
    paper = by_set.get(DEFAULT_PAPER_SET, table.iloc[:0]).add_suffix("_paper")
    paths = []
    for name, rows in by_set.items():
        if name == DEFAULT_PAPER_SET or name in DEFAULT_INERTIAL_SETS:
            continue
        both = rows.merge(paper, left_on="base_run", right_on="run_paper", how="inner")
        paths += save(draw(both, title=name), common.figure_path(out_dir, f"ext_{name}"), formats=())
    if all(name in by_set for name in DEFAULT_INERTIAL_SETS):
        static, dynamic = (by_set[name] for name in DEFAULT_INERTIAL_SETS)
        fig = draw_inertial(
            static,
            dynamic,
            cited_amplification=DEFAULT_CITED_AMPLIFICATION,
            beta_kg_per_m=float(static["beta_kg_per_m"].iloc[0]),
        )
        paths += save(fig, common.figure_path(out_dir, "ext_inertial_only"), formats=())
    return paths


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
