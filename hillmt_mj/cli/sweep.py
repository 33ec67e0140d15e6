"""`hillmt sweep`: a grid of conditions into a sweep folder."""

from __future__ import annotations

import sys

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import (
    check_engine,
    check_model,
    check_scheduler,
    grid_jobs,
    out_dir,
)


def cmd_sweep(args) -> int:
    from hillmt_mj.analysis import traced
    from hillmt_mj.sweeps import execute

    check_engine(args.engine)
    values, jobs = grid_jobs(args)
    model_path = check_model(args.model)
    check_scheduler(args.scheduler)
    out = out_dir("--out", args.out)
    claim = folders.claim(args, out, "sweep", grid={"grid": values, "sensitivity": args.sensitivity})
    outcome = folders.in_folder(
        claim,
        lambda: execute.run_sweep(
            jobs,
            out,
            engine_name=args.engine,
            timestep_s=args.dt,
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
        ),
    )
    resumed = f", {outcome.skipped} kept from before" if outcome.skipped else ""
    print(f"{outcome.runs} runs, {outcome.failed} failed{resumed}: {outcome.table_path}")
    return 1 if outcome.failed else 0
