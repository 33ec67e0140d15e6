"""`hillmt extensions`: run the extension study's sweep, then write its figures and EXTENSIONS.md.
"""

from __future__ import annotations

import pathlib

from hillmt_mj.studies.extensions.catalog import (
    EXTENSIONS,
    INERTIAL_MASSES_KG,
    INERTIAL_ONLY_BETA_KG_PER_M,
    REPORT,
    jobs,
)
from hillmt_mj.studies.extensions.effects import read_table, report
from hillmt_mj.sweeps import execute, sweep
from hillmt_mj.sweeps.folder import SweepFolder


def run(
    out_dir: str | pathlib.Path,
    *,
    command: list[str] | None = None,
    n_jobs: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    batch_size: int | None = None,
    progress: bool = True,
) -> execute.Outcome:
    """Run the study's sweep into out_dir, then draw its figures and write EXTENSIONS.md from the table.

    Raises:
        execute.ResumeError: as `execute.run_sweep`; the command holds out_dir's lock.
    """
    todo = jobs()
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    grid = {
        **sweep.paper_grid_values(),
        "extensions": [e.set for e in EXTENSIONS],
        "inertial_masses_kg": list(INERTIAL_MASSES_KG),
        "inertial_only_beta_kg_per_m": INERTIAL_ONLY_BETA_KG_PER_M,
    }
    outcome = execute.run_sweep(
        todo,
        out,
        engine_name="mujoco",
        timestep_s="auto",
        grid=grid,
        command=command or ["hillmt", "extensions", "--out", str(out)],
        n_jobs=n_jobs,
        scheduler=scheduler,
        resume=resume,
        progress=progress,
        batch_size=batch_size,
    )
    write_report(out)
    return outcome


def write_report(out: pathlib.Path) -> str:
    """Draw the figures and write EXTENSIONS.md from the table in `out`; returns the report's text."""
    from hillmt_mj.analysis import extensions as figures

    drawn = figures.make(out, out)
    table = read_table(out)
    text = report(table, figures=[pathlib.Path(p).name for p in drawn])
    SweepFolder(out).write(REPORT, text)
    return text
