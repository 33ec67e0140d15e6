"""Shared helpers of the figure scripts: table loading, condition styles, the CLI.

Every figure module has `draw(table(s), ...) -> Figure`, which draws from saved
tables passed in as DataFrames and never simulates nor imports a study (a study
passes in what it knows: its sets, its thresholds, its catalog), and
`make(tables_dir, out_dir)`, which reads the tables, draws and saves. Its
command line (`python -m hillmt_mj.analysis.fig2 --tables DIR [--out DIR]
[--engine reference]`) reads only saved tables in a tables directory:

- `sweep_{engine}.csv`: one row per run, with the run's parameters (`set`, `base_run`,
  `mass_kg`, `beta_kg_per_m`, `ema`, `f_max_N`, `v_max_m_per_s`, ...), its `status` and
  its metrics (`peak_mt_power_W`, ..., `mt_power_change_pct`). Only `status == "ok"` rows
  are used; grid figures use `set == "grid"`.
- `traces/{engine}_{key}.csv`: the traces of the runs in `TRACE_CONDITIONS`.

The plot style itself (`STYLE`, `COLORS`, `LIMIT_STYLE`, `trace_panels`, `save`) lives in
`hillmt_mj.plotting`; this module adds only what the paper's figures need on top of it.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from hillmt_mj.analysis.plotting import COLORS, LIMIT_STYLE, STYLE, draw_trace_rows, save  # noqa: E402
from hillmt_mj.analysis.traced import FIGURE_RUNS, figure_runs  # noqa: E402, F401 (the figures' traced runs)
from hillmt_mj.physics import muscle
from hillmt_mj.sweeps import folder, sweep  # noqa: E402

ENGINES = ("mujoco", "reference")
DEFAULT_ENGINE = "mujoco"

#: The trace runs the paper shows, key -> condition (SI), as the sweep names them.
TRACE_CONDITIONS = {
    key: {"mass_kg": m, "beta_kg_per_m": beta, "ema": ema} for key, (m, beta, ema) in FIGURE_RUNS.items()
}

#: The Xenopus laevis condition (Fig. 4's black box).
XENOPUS = TRACE_CONDITIONS["fig2"]

#: Per-EMA style of Figs. 3, 4 and 8 (paper: grey circles, green squares, blue diamonds).
EMA_STYLES = {
    0.1: {"color": "0.45", "marker": "o"},
    0.05: {"color": "#1a9641", "marker": "s"},
    0.025: {"color": "#2b83ba", "marker": "D"},
}
#: Per-EMA line style of Fig. 8 (paper: solid, dashed, thick).
EMA_LINES = {
    0.1: {"linestyle": "-", "linewidth": 1.0},
    0.05: {"linestyle": "--", "linewidth": 1.0},
    0.025: {"linestyle": "-", "linewidth": 2.6},
}
#: Per-mass colour of Fig. 8 (paper: 0.3 g blue, 3 g orange, 30 g brown).
MASS_COLORS = {0.3e-3: "#2c7bb6", 3e-3: "#fd8d3c", 30e-3: COLORS["ce"]}
#: Fig. 7's bar colours per perturbed parameter (paper: mass brown, beta blue, EMA green).
SENSITIVITY_SETS = {
    sweep.SENSITIVITY_SETS["mass_kg"]: ("mass", COLORS["ce"]),
    sweep.SENSITIVITY_SETS["beta_kg_per_m"]: ("β", "#2b83ba"),
    sweep.SENSITIVITY_SETS["ema"]: ("EMA", "#1a9641"),
}
#: Fig. 8's amplification region.
AMPLIFICATION_FILL = {"color": "#a6d96a", "alpha": 0.35, "linewidth": 0}
#: Fig. 4's highlights.
LOWEST_COLOR, HIGHEST_COLOR, XENOPUS_COLOR = "#2166ac", "#d7191c", "black"

_FALLBACK = ("#762a83", "#e08214", "#35978f", "#bf812d", "#de77ae")


def _lookup(table: dict, value: float):
    for key, style in table.items():
        if math.isclose(key, value, rel_tol=1e-6):
            return style
    return None


def ema_style(ema: float, index: int = 0) -> dict:
    """Marker and colour for an EMA value (a fallback colour for values off the paper grid)."""
    return dict(_lookup(EMA_STYLES, ema) or {"color": _FALLBACK[index % 5], "marker": "^"})


def ema_line(ema: float) -> dict:
    return dict(_lookup(EMA_LINES, ema) or {"linestyle": ":", "linewidth": 1.0})


def mass_color(mass_kg: float, index: int = 0) -> str:
    return _lookup(MASS_COLORS, mass_kg) or _FALLBACK[index % 5]


def mass_label(mass_kg: float) -> str:
    return f"mass = {mass_kg * 1e3:g} g"


def ema_label(ema: float) -> str:
    return f"EMA = {ema:g}"


def beta_label(beta: float) -> str:
    """β as the paper writes it: 2.5×10⁻⁴ ... 2.5."""
    mantissa, exponent = f"{beta:.1e}".split("e")
    exponent = int(exponent)
    if exponent == 0:
        return mantissa.rstrip("0").rstrip(".")
    return f"{mantissa.rstrip('0').rstrip('.')}e{exponent}"


def condition_title(cond: dict) -> str:
    return (
        f"mass = {cond['mass_kg'] * 1e3:g} g, β = {beta_label(cond['beta_kg_per_m'])} kg/m,"
        f" EMA = {cond['ema']:g}"
    )


# ---------------------------------------------------------------------------------------------
# Tables.


def sweep_path(tables_dir, engine: str = DEFAULT_ENGINE) -> pathlib.Path:
    return folder.SweepFolder(tables_dir).table(engine)


def trace_path(tables_dir, key: str, engine: str = DEFAULT_ENGINE) -> pathlib.Path:
    return folder.SweepFolder(tables_dir).trace(engine, key)


def load_sweep(tables_dir, engine: str = DEFAULT_ENGINE) -> pd.DataFrame:
    """The sweep table's successful rows (status == "ok")."""
    path = sweep_path(tables_dir, engine)
    if not path.is_file():
        raise FileNotFoundError(f"no sweep table {path}")
    table = folder.read_table(path)
    return sweep.ok_rows(table).reset_index(drop=True)


def grid(table: pd.DataFrame) -> pd.DataFrame:
    """The successful paper-grid rows of a sweep table."""
    return sweep.ok_rows(table[table["set"] == "grid"]).reset_index(drop=True)


def load_trace(tables_dir, key: str, engine: str = DEFAULT_ENGINE) -> pd.DataFrame:
    """One trace run's table (`traces/{engine}_{key}.csv`)."""
    path = trace_path(tables_dir, key, engine)
    if not path.is_file():
        raise FileNotFoundError(f"no trace table {path}")
    return pd.read_csv(path)


def load_traces(tables_dir, keys, engine: str = DEFAULT_ENGINE) -> dict[str, pd.DataFrame]:
    """Key -> trace table, for each of `keys`."""
    return {key: load_trace(tables_dir, key, engine) for key in keys}


def matches(table: pd.DataFrame, cond: dict) -> pd.Series:
    """Rows whose mass, beta and EMA equal `cond`'s (to a relative 1e-6)."""
    mask = pd.Series(True, index=table.index)
    for name, value in cond.items():
        mask &= np.isclose(table[name].to_numpy(dtype=float), value, rtol=1e-6, atol=0.0)
    return mask


def condition_row(table: pd.DataFrame, cond: dict) -> pd.Series:
    """The grid row of a condition; KeyError when the table lacks it."""
    rows = grid(table)
    rows = rows[matches(rows, cond)]
    if rows.empty:
        raise KeyError(f"the sweep table has no successful grid row for {condition_title(cond)}")
    return rows.iloc[0]


def power_limit_W(row) -> float:
    """The CE power limit (W) of one table row's F_max and V_max."""
    limit, _ = muscle.ce_power_limit(f_max_N=float(row["f_max_N"]), v_max_m_per_s=float(row["v_max_m_per_s"]))
    return limit


def power_limits_W(rows: pd.DataFrame) -> list[float]:
    """The distinct CE power limits (W) of some rows (one, for the paper's grid)."""
    pairs = rows[["f_max_N", "v_max_m_per_s"]].drop_duplicates()
    return sorted({round(power_limit_W(r), 12) for _, r in pairs.iterrows()})


def draw_power_limits(ax, rows: pd.DataFrame, *, scale: float = 1e3, label: bool = True) -> None:
    """The CE power limit(s) of `rows` as dashed horizontals, in W x `scale`."""
    for i, limit in enumerate(power_limits_W(rows)):
        ax.axhline(limit * scale, label="CE power limit" if (label and i == 0) else None, **LIMIT_STYLE)


def values(table: pd.DataFrame, column: str) -> list[float]:
    """The sorted distinct values of a parameter column."""
    return sorted(float(v) for v in table[column].dropna().unique())


def no_data(ax, text: str = "no successful runs") -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.5")


# ---------------------------------------------------------------------------------------------
# Output and CLI.


def figure_path(out_dir, name: str, engine: str = DEFAULT_ENGINE) -> pathlib.Path:
    """`out_dir/name.png`, with the engine in the name when it is not the default."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = name if engine == DEFAULT_ENGINE else f"{name}_{engine}"
    return out_dir / f"{stem}.png"


def save_figure(fig, out_dir, name: str, engine: str = DEFAULT_ENGINE) -> list[str]:
    """Save `fig` as PNG and PDF; returns the paths written."""
    return save(fig, figure_path(out_dir, name, engine), formats=("pdf",))


def default_out_dir(tables_dir) -> pathlib.Path:
    return pathlib.Path(tables_dir) / "figures"


class _Parser(argparse.ArgumentParser):
    """Bad input is one line on stderr and exit status 2, as `hillmt`'s (docs/reliability.md)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def main_for(make, description: str, argv=None) -> list[str]:
    """The command line every figure script shares: --tables, --out, --engine.

    A tables directory that is missing, or lacks a table or a trace the figure
    draws, is one line on stderr and exit status 2, never a traceback.
    """
    prog = pathlib.Path(sys.argv[0]).stem if argv is None else None
    parser = _Parser(prog=f"python -m hillmt_mj.analysis.{prog}" if prog else None, description=description)
    parser.add_argument("--tables", required=True, type=pathlib.Path, help="directory holding the tables")
    parser.add_argument(
        "--out", type=pathlib.Path, default=None, help="where figures go (default: TABLES/figures)"
    )
    parser.add_argument(
        "--engine", choices=ENGINES, default=DEFAULT_ENGINE, help="which sweep/trace tables to plot"
    )
    args = parser.parse_args(argv)
    if not args.tables.is_dir():
        parser.error(f"--tables: {str(args.tables)!r} is not a directory (a sweep's --out, say)")
    out = args.out if args.out is not None else default_out_dir(args.tables)
    try:
        paths = make(args.tables, out, engine=args.engine)
    except (OSError, KeyError, ValueError) as err:  # a table or trace missing or unreadable
        parser.error(f"--tables {str(args.tables)!r}: {err.args[0] if isinstance(err, KeyError) else err}")
    for p in paths:
        print(p)
    return paths


# ---------------------------------------------------------------------------------------------
# Figs. 5 and 6.


def trace_figure(traces: dict, *, name: str, keys, captions, engine: str, table: pd.DataFrame | None = None):
    """Figs. 5/6: two trace runs side by side, three rows each; returns the Figure.

    Args:
        traces: key -> that run's trace table, for each of `keys`.
        name: the figure's name ("fig5"), for its title.
        keys, captions: the runs, in column order, and their captions.
        engine: the integrator named in the title.
        table: the sweep table; when given, each run's CE power limit (from its grid row's
            F_max and V_max) is dashed on its power row.
    """
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(3, len(keys), figsize=(5.0 * len(keys), 8.0), sharex="col", squeeze=False)
        for c, (key, caption) in enumerate(zip(keys, captions, strict=True)):
            cond = TRACE_CONDITIONS[key]
            frame = traces[key]
            limit = power_limit_W(condition_row(table, cond)) if table is not None else None
            title = f"({'ABCDEFG'[c]}) {caption}\n{condition_title(cond)}"
            draw_trace_rows(axes[:, c], frame, title=title, power_limit_W=limit)
        for ax in axes[:, -1]:
            ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
        fig.suptitle(f"{name.replace('fig', 'Fig. ')}: traces ({engine})")
        fig.tight_layout()
    return fig
