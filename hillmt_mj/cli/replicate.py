"""`hillmt replicate`: the paper's results section.
"""

from __future__ import annotations

import sys

from hillmt_mj.cli.checks import _check_scheduler, _in_folder, _out_dir


def cmd_replicate(args) -> int:
    from hillmt_mj.studies.replication import replicate

    _check_scheduler(args.scheduler)
    out = _out_dir("--out", args.out)
    failed = _in_folder(
        out,
        lambda: replicate.replicate(
            out,
            progress=not args.no_progress,
            command=["hillmt", *sys.argv[1:]],
            n_jobs=args.jobs,
            scheduler=args.scheduler,
            resume=args.resume,
            batch_size=args.batch_size,
        ),
    )
    print(f"wrote {out / 'REPLICATION.md'}" + (f"; {failed} runs failed" if failed else ""))
    return 1 if failed else 0
