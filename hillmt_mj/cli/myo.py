"""`hillmt myo`: the paper's question at the human ankle (myoLeg's triceps surae made compliant).

With ``--validate``: every converted myoLeg muscle against OpenSim 4.6 instead (studies/myo/validate.py).
"""

from __future__ import annotations

import importlib.util
import sys

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import out_dir
from hillmt_mj.cli.options import UsageError


def cmd_myo(args) -> int:
    try:
        import myo_sim  # noqa: F401
    except ImportError:
        raise UsageError("hillmt myo needs the myo-sim package: pip install 'hillmt_mj[test]'") from None
    out = out_dir("--out", args.out)
    if args.validate:
        return _validate(args, out)
    from hillmt_mj.studies.myo import study

    path = folders.in_folder(
        folders.claim(args, out, "myo", grid=None),
        lambda: study.run(out, command=["hillmt", *sys.argv[1:]], progress=not args.no_progress),
    )
    print(f"wrote {path}")
    return 0


def _validate(args, out) -> int:
    # Found before any work: opensim is an extra, imported by OpenSim's side only.
    if importlib.util.find_spec("opensim") is None:
        raise UsageError("hillmt myo --validate needs OpenSim 4.6: pip install 'hillmt_mj[test]'")
    from hillmt_mj.studies.myo import validate_study

    progress = (lambda line: None) if args.no_progress else print
    path = folders.in_folder(
        folders.claim(args, out, "myo", grid=None), lambda: validate_study.run(out, progress=progress)
    )
    print(f"wrote {path}")
    return 0
