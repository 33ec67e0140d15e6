"""Fig. 5: traces of a power-transmitting run (A) and a power-attenuating run (B).

Rows: load force (total, inertial, drag); MT, CE and SEE velocity; MT, CE,
drag and SEE power. Conditions: `common.TRACE_CONDITIONS["fig5a"/"fig5b"]`.
"""

from __future__ import annotations

from hillmt_mj.analysis import common


def draw(tables_dir, *, engine: str = common.DEFAULT_ENGINE):
    """The figure, drawn from the tables in tables_dir; returns the matplotlib Figure."""
    return common.trace_figure(
        tables_dir,
        name="fig5",
        keys=("fig5a", "fig5b"),
        captions=("power transmitting", "power attenuating"),
        engine=engine,
        with_limit=False,
    )


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    """Draw the figure and save it as PNG and PDF in out_dir; returns the paths."""
    return common.save_figure(draw(tables_dir, engine=engine), out_dir, "fig5", engine)


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
