"""`hillmt sweep`: a grid of conditions into a sweep folder."""

from __future__ import annotations

import sys

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import (
    check_engine,
    check_model,
    check_out_dir,
    check_scheduler,
    chosen_step,
    grid_jobs,
    out_dir,
)


def cmd_sweep(args) -> int:
    from hillmt_mj.sweeps import pool

    check_engine(args.engine)
    model_path = check_model(args.model)
    values, jobs = grid_jobs(args, model_path=model_path)
    check_scheduler(args.scheduler)
    check_out_dir("--out", args.out)
    # One pool for the timestep choice's reference solves and the sweep, started once.
    with pool.shared(args.jobs if args.scheduler is None else 1) as executor:
        step = chosen_step(args, jobs, model_path=model_path, executor=executor)
        out = out_dir("--out", args.out)
        claim = folders.claim(args, out, "sweep", grid={"grid": values, "sensitivity": args.sensitivity})
        outcome = folders.in_folder(claim, lambda: _run(args, jobs, out, values, step, model_path, executor))
    resumed = f", {outcome.skipped} kept from before" if outcome.skipped else ""
    print(f"{outcome.runs} runs, {outcome.failed} failed{resumed}: {outcome.table_path}")
    return 1 if outcome.failed else 0


def _run(args, jobs, out, values, step, model_path, executor):
    from hillmt_mj.analysis import traced
    from hillmt_mj.sweeps import execute

    return execute.run_sweep(
        jobs,
        out,
        engine_name=args.engine,
        timestep_s=step,
        grid=values,
        command=["hillmt", *sys.argv[1:]],
        n_jobs=args.jobs,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=not args.no_progress,
        model_path=model_path,
        batch_size=args.batch_size,
        workers=args.workers,
        keep_traces=traced.figure_runs(jobs),  # what the figure scripts draw from this folder
        executor=executor,
    )
