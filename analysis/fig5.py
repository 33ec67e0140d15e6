"""Fig. 5: traces of a power-transmitting run (A) and a power-attenuating run (B).

Rows: load force (total, inertial, drag); MT, CE and SEE velocity; MT, CE,
drag and SEE power. Conditions: `common.TRACE_CONDITIONS["fig5a"/"fig5b"]`.
"""

from __future__ import annotations

from hillmt_mj.analysis import common


def make(tables_dir, out_dir, *, engine: str = common.DEFAULT_ENGINE) -> list[str]:
    return common.trace_figure(
        tables_dir,
        out_dir,
        name="fig5",
        keys=("fig5a", "fig5b"),
        captions=("power transmitting", "power attenuating"),
        engine=engine,
        with_limit=False,
    )


def main(argv=None) -> list[str]:
    return common.main_for(make, __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    main()
