"""`hillmt crosscheck`: OpenSim 4.6 as the outside reference for the De Groote unit."""

from __future__ import annotations

import importlib.util

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import out_dir
from hillmt_mj.cli.options import UsageError, overwrite_option


def add_crosscheck_command(sub) -> None:
    """The `crosscheck` subcommand's options."""
    cc = sub.add_parser(
        "crosscheck",
        help="the De Groote unit against OpenSim 4.6's DeGrooteFregly2016Muscle: prescribed lengths and the"
        " paper's 45 loads; tables, figures, CROSSCHECK.md",
    )
    cc.add_argument("--out", required=True, metavar="DIR", help="output directory (e.g. docs/crosscheck)")
    cc.add_argument(
        "--no-timing", action="store_true", help="skip timing the 45 loads as whole processes on each side"
    )
    cc.add_argument("--no-progress", action="store_true", help="print no progress lines")
    overwrite_option(cc)


def cmd_crosscheck(args) -> int:
    # Found before any work: opensim is an extra, imported by the study only.
    if importlib.util.find_spec("opensim") is None:
        raise UsageError(
            "crosscheck needs OpenSim 4.6: pip install 'hillmt_mj[opensim]' (or -e '.[opensim]')"
        )
    from hillmt_mj.studies.crosscheck import report, study

    out = out_dir("--out", args.out)
    progress = (lambda line: None) if args.no_progress else print
    outcome = folders.in_folder(
        folders.claim(args, out, "crosscheck", grid=None),
        lambda: study.run(out, progress=progress, with_timing=not args.no_timing),
    )
    verdict = "every target met" if outcome.met else "a target missed"
    print(f"crosscheck: {verdict}: wrote {out / report.REPORT}")
    return 0 if outcome.met else 1
