"""Fig. 6: traces of a power-enhancing run (A) and a power-amplifying run (B).

Rows as Fig. 5, with the CE power limit (from the run's F_max and V_max in the
sweep table) dashed on the power panels. Conditions: `common.TRACE_CONDITIONS["fig6a"/"fig6b"]`.
"""

from __future__ import annotations

from hillmt_mj.analysis import common


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    return common.trace_figure(
        tables_dir,
        out_dir,
        name="fig6",
        keys=("fig6a", "fig6b"),
        captions=("power enhancing", "power amplifying"),
        engine=engine,
        with_limit=True,
    )


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
