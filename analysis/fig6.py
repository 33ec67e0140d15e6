"""Fig. 6: traces of a power-enhancing run (A) and a power-amplifying run (B).

Rows as Fig. 5, with the CE power limit (from the run's F_max and V_max in the
sweep table) dashed on the power panels. Conditions: `common.TRACE_CONDITIONS["fig6a"/"fig6b"]`.
"""

from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure

from hillmt_mj.analysis import common

KEYS = ("fig6a", "fig6b")


def draw(
    traces: dict[str, pd.DataFrame], table: pd.DataFrame, *, engine: str = common.DEFAULT_ENGINE
) -> Figure:
    """The figure; returns the matplotlib Figure.

    Args:
        traces: key -> trace table (`traces/{engine}_{key}.csv`), for each of KEYS.
        table: the sweep table (`sweep_{engine}.csv`), for each run's CE power limit.
        engine: the integrator named in the title.
    """
    return common.trace_figure(
        traces,
        name="fig6",
        keys=KEYS,
        captions=("power enhancing", "power amplifying"),
        engine=engine,
        table=table,
    )


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    traces, table = common.load_traces(tables_dir, KEYS, engine), common.load_sweep(tables_dir, engine)
    return common.save_figure(draw(traces, table, engine=engine), out_dir, "fig6", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
