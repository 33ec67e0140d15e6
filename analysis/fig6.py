"""Fig. 6: traces of a power-enhancing run (A) and a power-amplifying run (B).

Rows as Fig. 5, with the CE power limit (from the run's F_max and V_max in the
sweep table) dashed on the power panels. Conditions: `common.TRACE_CONDITIONS["fig6a"/"fig6b"]`.
"""

from __future__ import annotations

from hillmt_mj.analysis import common


def draw(tables_dir, *, engine: str = common.DEFAULT_ENGINE):
    """The figure, drawn from the tables in tables_dir; returns the matplotlib Figure."""
    return common.trace_figure(
        tables_dir,
        name="fig6",
        keys=("fig6a", "fig6b"),
        captions=("power enhancing", "power amplifying"),
        engine=engine,
        with_limit=True,
    )


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    return common.save_figure(draw(tables_dir, engine=engine), out_dir, "fig6", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
