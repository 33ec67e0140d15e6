"""`hillmt phasemap`: amplification over a dense grid."""

from __future__ import annotations

import sys

from hillmt_mj.cli import folders, plausible
from hillmt_mj.cli.checks import (
    check_engine,
    check_model,
    check_scheduler,
    check_steps,
    out_dir,
)
from hillmt_mj.cli.options import UsageError


def cmd_phasemap(args) -> int:
    from hillmt_mj.studies import phasemap

    check_engine(args.engine)
    if len(set(args.ema)) != len(args.ema):
        raise UsageError(f"--ema must not repeat a value, got {' '.join(f'{e:g}' for e in args.ema)}")
    if args.dt != "auto":
        check_steps(phasemap.jobs(phasemap.grid_values(resolution=2, emas=args.ema))[0].params, args.dt)
        plausible.warn_step(args.dt, args.engine)
    model_path = check_model(args.model)
    check_scheduler(args.scheduler)
    out = out_dir("--out", args.out)
    grid = {"grid": phasemap.sweep_grid(resolution=args.resolution, emas=args.ema)}
    outcome = folders.in_folder(
        folders.claim(args, out, "phasemap", grid=grid),
        lambda: phasemap.run(
            out,
            resolution=args.resolution,
            emas=args.ema,
            engine_name=args.engine,
            timestep_s=args.dt,
            command=["hillmt", *sys.argv[1:]],
            n_jobs=args.jobs,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            batch_size=args.batch_size,
            progress=not args.no_progress,
            model_path=model_path,
        ),
    )
    print(f"{outcome.runs} runs, {outcome.failed} failed: wrote {out / phasemap.REPORT}")
    return 1 if outcome.failed else 0
