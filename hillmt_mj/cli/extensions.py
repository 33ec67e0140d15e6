"""`hillmt extensions`: the extension study.
"""

from __future__ import annotations

import sys

from hillmt_mj.cli.checks import _check_scheduler, _in_folder, _out_dir


def cmd_extensions(args) -> int:
    from hillmt_mj.studies.extensions import catalog, study

    _check_scheduler(args.scheduler)
    out = _out_dir("--out", args.out)
    outcome = _in_folder(
        out,
        lambda: study.run(
            out,
            command=["hillmt", *sys.argv[1:]],
            n_jobs=args.jobs,
            scheduler=args.scheduler,
            resume=args.resume,
            batch_size=args.batch_size,
            progress=not args.no_progress,
        ),
    )
    print(f"{outcome.runs} runs, {outcome.failed} failed: wrote {out / catalog.REPORT}")
    return 1 if outcome.failed else 0
