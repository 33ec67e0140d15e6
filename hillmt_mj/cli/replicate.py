"""`hillmt replicate`: the paper's results section."""

from __future__ import annotations

import sys

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import check_scheduler, out_dir


def cmd_replicate(args) -> int:
    from hillmt_mj.studies.replication import replicate

    check_scheduler(args.scheduler)
    out = out_dir("--out", args.out)
    claim = folders.claim(args, out, "replicate", grid=None)  # the paper's grid, fixed
    failed = folders.in_folder(
        claim,
        lambda: replicate.replicate(
            out,
            progress=not args.no_progress,
            command=["hillmt", *sys.argv[1:]],
            n_jobs=args.jobs,
            workers=args.workers,
            scheduler=args.scheduler,
            resume=args.resume,
            batch_size=args.batch_size,
        ),
    )
    print(f"wrote {out / 'REPLICATION.md'}" + (f"; {failed} runs failed" if failed else ""))
    return 1 if failed else 0
