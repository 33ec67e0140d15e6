"""The runs whose traces the figures draw, declared by the figures for the sweep to keep.

Kept apart from `common` (which starts matplotlib) so that `hillmt sweep`
can ask for them without importing any plotting: it passes `figure_runs(jobs)`
to `execute.run_sweep(keep_traces=...)`.
"""

from __future__ import annotations

from collections.abc import Iterable

from hillmt_mj.sweeps.sweep import Job

#: The runs whose traces the paper's Figs. 2, 5 and 6 show: (m kg, beta kg/m, EMA).
FIGURE_RUNS = {
    "fig2": (3e-3, 0.25, 0.1),
    "fig5a": (0.3e-3, 2.5e-4, 0.1),
    "fig5b": (30e-3, 2.5, 0.025),
    "fig6a": (3e-3, 2.5e-4, 0.05),
    "fig6b": (3e-3, 2.5e-4, 0.025),
}


def figure_runs(jobs: Iterable[Job]) -> dict[int, str]:
    """Run index -> figure key of the grid runs the figures trace: the `keep_traces` of their sweep.

    One pass, keeping no job (a grid made one job at a time, `sweep.GridJobs`).
    """
    found = {}
    for job in jobs:
        if job.set != "grid":
            continue
        p = job.params
        for key, figure in FIGURE_RUNS.items():
            if all(_close(a, b) for a, b in zip((p.mass_kg, p.beta_kg_per_m, p.ema), figure, strict=True)):
                found[job.run] = key
    return found


def _close(a: float, b: float) -> bool:
    """np.isclose(a, b, rtol=1e-9) (and its atol, 1e-8), without numpy's cost per call on a large grid."""
    return abs(a - b) <= 1e-8 + 1e-9 * abs(b)
