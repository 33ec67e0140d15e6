"""`hillmt extensions`: the extension study."""

from __future__ import annotations

import sys

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import check_scheduler, out_dir


def cmd_extensions(args) -> int:
    from hillmt_mj.studies.extensions import catalog, study

    check_scheduler(args.scheduler)
    out = out_dir("--out", args.out)
    claim = folders.claim(args, out, "extensions", grid=None)  # the catalog's grid, fixed
    outcome = folders.in_folder(
        claim,
        lambda: study.run(
            out,
            command=["hillmt", *sys.argv[1:]],
            n_jobs=args.jobs,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            batch_size=args.batch_size,
            progress=not args.no_progress,
        ),
    )
    print(f"{outcome.runs} runs, {outcome.failed} failed: wrote {out / catalog.REPORT}")
    return 1 if outcome.failed else 0
