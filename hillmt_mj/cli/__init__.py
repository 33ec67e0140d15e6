"""The `hillmt` console script.

Bad input gets one line on stderr naming the parameter, the value and what is
allowed, and exit status 2; never a traceback. A warning is one line too,
``hillmt: warning: ...``, once each. A reader that closes the pipe early
(``hillmt swim | head -3``) ends the command quietly.
"""

from __future__ import annotations

import os
import signal
import sys
import warnings

from hillmt_mj.cli import interrupt
from hillmt_mj.cli.bench import cmd_bench
from hillmt_mj.cli.check import cmd_check
from hillmt_mj.cli.crosscheck import cmd_crosscheck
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
    "crosscheck": cmd_crosscheck,
    "myo": cmd_myo,
}


def main(argv=None) -> int:
    """The `hillmt` console script: the command's exit status."""
    shown: set[str] = set()

    def one_line(message, category, filename, lineno, file=None, line=None):
        text = str(message).strip().splitlines()[0] if str(message).strip() else category.__name__
        text = text.removeprefix("hillmt_mj: ")
        if text not in shown:
            shown.add(text)
            print(f"hillmt: warning: {text}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = one_line
        try:
            status = _watched(argv)
            sys.stdout.flush()  # a reader gone shows here, inside the handler, not at exit
            return status
        except BrokenPipeError:
            # Python's docs (signal, "Note on SIGPIPE"): point stdout at devnull so that the exit's
            # own flush is quiet; exit as a tool killed by SIGPIPE does.
            try:
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
            except (OSError, ValueError):  # a stdout with no file descriptor (a test's capture)
                pass
            return 128 + signal.SIGPIPE


def _watched(argv) -> int:
    """The command under `cli.interrupt`'s watch: a Ctrl-C ends it as an interruption, however it surfaces."""
    with interrupt.watched():
        try:
            return _main(argv)
        except Exception:
            if not interrupt.received():
                raise
            # A Ctrl-C that a library turned into another error (`cli.interrupt`).
            return _interrupted()


def _interrupted() -> int:
    print(
        "hillmt: interrupted; a sweep keeps every batch it finished: rerun the same command with --resume",
        file=sys.stderr,
    )
    return 130


def _main(argv) -> int:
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
        if interrupt.received():
            return _interrupted()
        print(f"hillmt: run failed: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return _interrupted()
