"""Fig. 5: traces of a power-transmitting run (A) and a power-attenuating run (B).

Rows: load force (total, inertial, drag); MT, CE and SEE velocity; MT, CE,
drag and SEE power. Conditions: `common.TRACE_CONDITIONS["fig5a"/"fig5b"]`.
"""

from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure

from hillmt_mj.analysis import common

KEYS = ("fig5a", "fig5b")


def draw(traces: dict[str, pd.DataFrame], *, engine: str = common.DEFAULT_ENGINE) -> Figure:
    """The figure; returns the matplotlib Figure.

    Args:
        traces: key -> trace table (`traces/{engine}_{key}.csv`), for each of KEYS.
        engine: the integrator named in the title.
    """
    return common.trace_figure(
        traces,
        name="fig5",
        keys=KEYS,
        captions=("power transmitting", "power attenuating"),
        engine=engine,
    )


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    traces = common.load_traces(tables_dir, KEYS, engine)
    return common.save_figure(draw(traces, engine=engine), out_dir, "fig5", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
