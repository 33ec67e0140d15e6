"""`hillmt extensions`: run the extension study's sweep, then write its figures and EXTENSIONS.md."""

from __future__ import annotations

import pathlib

from hillmt_mj.analysis import common
from hillmt_mj.analysis import extensions as figure
from hillmt_mj.analysis.plotting import save
from hillmt_mj.studies.extensions.catalog import (
    EXTENSIONS,
    GALANTIS_WOLEDGE_AMPLIFICATION,
    INERTIAL_DYNAMIC_SET,
    INERTIAL_MASSES_KG,
    INERTIAL_ONLY_BETA_KG_PER_M,
    INERTIAL_SET,
    REPORT,
    jobs,
)
from hillmt_mj.studies.extensions.effects import pairs, read_table, report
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
    workers: str = execute.DEFAULT_WORKERS,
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
        workers=workers,
        scheduler=scheduler,
        resume=resume,
        progress=progress,
        batch_size=batch_size,
    )
    write_report(out, progress=progress)
    return outcome


def write_report(out: pathlib.Path, *, progress: bool = False) -> str:
    """Draw the figures and write EXTENSIONS.md from the table in `out`; returns the report's text."""
    drawn = draw_figures(out, progress=progress)
    table = read_table(out)
    text = report(table, figures=[pathlib.Path(p).name for p in drawn])
    SweepFolder(out).write(REPORT, text)
    return text


def draw_figures(out: pathlib.Path, *, progress: bool = False) -> list[str]:
    """The study's figures, drawn from the table in `out` and saved there as PNGs.

    One per extension the table holds, in catalog order, then the inertial-only one when
    both inertial-only sets are there. progress: a bar on stderr, a figure at a time.

    Returns:
        The paths written.
    """
    from hillmt_mj.sweeps import notice

    table = read_table(out)
    sets = set(table["set"])
    paths = []
    drawn = [ext for ext in EXTENSIONS if ext.set in sets]
    inertial = {INERTIAL_SET, INERTIAL_DYNAMIC_SET} <= sets
    with notice.bar(total=len(drawn) + inertial, desc="figures", unit="figure", progress=progress) as bar:
        for ext in drawn:
            fig = figure.draw(pairs(table, ext.set), title=ext.title)
            paths += save(fig, common.figure_path(out, f"ext_{ext.set}"), formats=())
            bar.update(1)
        if inertial:
            paths += _draw_inertial(out, table)
            bar.update(1)
    return paths


def _draw_inertial(out: pathlib.Path, table) -> list[str]:
    """The inertial-only figure, from both inertial-only sets."""
    fig = figure.draw_inertial(
        sweep.ok_rows(table[table["set"] == INERTIAL_SET]),
        sweep.ok_rows(table[table["set"] == INERTIAL_DYNAMIC_SET]),
        cited_amplification=GALANTIS_WOLEDGE_AMPLIFICATION,
        beta_kg_per_m=INERTIAL_ONLY_BETA_KG_PER_M,
    )
    return save(fig, common.figure_path(out, "ext_inertial_only"), formats=())
