"""`hillmt myo`: the paper's question at the human ankle (myoLeg's triceps surae made compliant)."""

from __future__ import annotations

import sys

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import out_dir
from hillmt_mj.cli.options import UsageError


def cmd_myo(args) -> int:
    try:
        import myo_sim  # noqa: F401
    except ImportError:
        raise UsageError("hillmt myo needs the myo-sim package: pip install 'hillmt_mj[test]'") from None
    from hillmt_mj.studies.myo import study

    out = out_dir("--out", args.out)
    path = folders.in_folder(
        folders.claim(args, out, "myo", grid=None),
        lambda: study.run(out, command=["hillmt", *sys.argv[1:]], progress=not args.no_progress),
    )
    print(f"wrote {path}")
    return 0
