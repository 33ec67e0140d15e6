"""The `hillmt` console script.

Bad input gets one line on stderr naming the parameter, the value and what is
allowed, and exit status 2; never a traceback.
"""

from __future__ import annotations

import sys

from hillmt_mj.cli.bench import cmd_bench
from hillmt_mj.cli.check import cmd_check
from hillmt_mj.cli.extensions import cmd_extensions
from hillmt_mj.cli.myo import cmd_myo
from hillmt_mj.cli.options import EXIT_USAGE, UsageError
from hillmt_mj.cli.parser import build_parser
from hillmt_mj.cli.phasemap import cmd_phasemap
from hillmt_mj.cli.replicate import cmd_replicate
from hillmt_mj.cli.simulate import cmd_simulate
from hillmt_mj.cli.sweep import cmd_sweep
from hillmt_mj.cli.swim import cmd_swim, cmd_swim_study


def _is_model_error(err: BaseException) -> bool:
    # hillmt_mj.model.files is imported lazily (it pulls in MuJoCo); no
    # ModelError can have been raised before it was.
    files = sys.modules.get("hillmt_mj.model.files")
    return files is not None and isinstance(err, files.ModelError)


COMMANDS = {
    "simulate": cmd_simulate,
    "sweep": cmd_sweep,
    "replicate": cmd_replicate,
    "bench": cmd_bench,
    "swim": cmd_swim,
    "swim-study": cmd_swim_study,
    "phasemap": cmd_phasemap,
    "extensions": cmd_extensions,
    "check": cmd_check,
    "myo": cmd_myo,
}


def main(argv=None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except UsageError as err:
        print(f"hillmt: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except ValueError as err:
        if not _is_model_error(err):
            raise
        # The package's own model file (or a --model) missing or unreadable,
        # found wherever the model is first loaded.
        print(f"hillmt: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except RuntimeError as err:  # SimulationError, ReferenceError
        print(f"hillmt: run failed: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(
            "hillmt: interrupted; a sweep keeps every batch it finished:"
            " rerun the same command with --resume",
            file=sys.stderr,
        )
        return 130
