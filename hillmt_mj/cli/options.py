"""The `hillmt` command line's option types and shared option groups."""

from __future__ import annotations

import argparse
import math

from hillmt_mj.params import Parameter, parameters

EXIT_USAGE = 2


class UsageError(Exception):
    """Bad input: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise UsageError(message)


def number(name, *, check, allowed):
    """An argparse type: a finite float that passes `check`, else an error naming `allowed`."""

    def parse(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(value) or not check(value):
            raise argparse.ArgumentTypeError(f"{name} must be {allowed}, got {text!r}")
        return value

    return parse


def positive_float(name):
    return number(name, check=lambda v: v > 0.0, allowed="a finite number > 0")


def nonnegative_float(name):
    return number(name, check=lambda v: v >= 0.0, allowed="a finite number >= 0")


def ratio(name):
    return number(name, check=lambda v: 0.0 < v <= 1.0, allowed="in (0, 1]")


ema_ratio = ratio("--ema")

#: The option type of each of the registry's bounds (`hillmt_mj.params.BOUNDS`).
_TYPES = {"> 0": positive_float, ">= 0": nonnegative_float, "(0, 1]": ratio}


def _options(*kinds: str) -> tuple[Parameter, ...]:
    """The registry's fields of these kinds that have an option, in help order.

    The bare flags (switches) lead their group; then the paper table's column
    order where a field has a column, else Params' field order.
    """
    found = [p for p in parameters(*kinds) if p.flag is not None]
    return tuple(sorted(found, key=lambda p: (not p.switch, -1 if p.column is None else p.column)))


#: The options of `hillmt simulate`'s groups, from the registry: the condition
#: (the load's are required there; the rest default to Params'), then the
#: muscle's and the load's extensions. Each option's destination is its field.
CONDITION_OPTIONS = _options("load", "muscle", "excitation")
MUSCLE_EXTENSION_OPTIONS = _options("muscle_extension")
LOAD_EXTENSION_OPTIONS = _options("load_extension")
MEASUREMENT_OPTIONS = _options("measurement")
#: The unit's law and its fields (`--law degroote2016`): on `simulate`, and on `sweep` and `check`,
#: where each one given is a grid entry of one value (`checks.grid_values_of`).
LAW_OPTIONS = _options("muscle_law")
#: The Params fields the muscle extension options set, by argparse destination.
EXTENSION_DESTS = {p.name: p.name for p in MUSCLE_EXTENSION_OPTIONS}


def _add_option(group, parameter: Parameter) -> argparse.Action:
    """Add a registry field's option: a bare flag for a switch, else a checked number, Params' default."""
    p = parameter
    if p.switch:
        return group.add_argument(p.flag, dest=p.name, action="store_true", help=p.help)
    if p.choices:
        return group.add_argument(
            p.flag, dest=p.name, choices=p.choices, default=p.default, metavar=p.metavar,
            help=f"{p.help}; default {p.default}",
        )  # fmt: skip
    if p.default is None:  # a length not given: the law's own rule (Params says which it needs)
        return group.add_argument(
            p.flag, dest=p.name, type=_TYPES[p.bound](p.flag), default=None, metavar=p.metavar,
            help=f"{p.help}; not given by default",
        )  # fmt: skip
    return group.add_argument(
        p.flag,
        dest=p.name,
        type=_TYPES[p.bound](p.flag),
        default=p.default,
        metavar=p.metavar,
        help=f"{p.help}; default {p.default:g}",
    )


def _add_condition_options(parser, *, load_required: bool):
    group = parser.add_argument_group("condition (SI units)")
    for p in CONDITION_OPTIONS:
        if p.kind == "load":  # no default: a run names its load
            parse = _TYPES[p.bound](p.flag)
            group.add_argument(
                p.flag, dest=p.name, type=parse, required=load_required, metavar=p.metavar, help=p.help
            )
        else:
            _add_option(group, p)
    ext = parser.add_argument_group("muscle extensions beyond the paper, off by default (docs/model.md)")
    for p in MUSCLE_EXTENSION_OPTIONS:
        _add_option(ext, p)


def _add_law_options(parser, *, grid: bool):
    """The law's options; on a grid's command (`grid`), each given applies to every run of the grid.

    There each one not given is None, so that `--law paper` is told from no --law at all: a field
    not given is the grid file's, else Params' default (`checks.grid_values_of`).
    """
    where = "; each given applies to every run of the grid, one not given is the grid file's" if grid else ""
    group = parser.add_argument_group(f"the unit's law, the paper's by default (docs/model.md){where}")
    for p in LAW_OPTIONS:
        action = _add_option(group, p)
        if grid:
            action.default = None


def _add_load_extension_options(parser):
    group = parser.add_argument_group("load extensions, off by default (SI units)")
    for p in LOAD_EXTENSION_OPTIONS:
        _add_option(group, p)
    reading = parser.add_argument_group("how the metrics read the traces (the run is unchanged)")
    for p in MEASUREMENT_OPTIONS:
        _add_option(reading, p)


def timestep_option(text):
    return "auto" if text == "auto" else positive_float("--dt")(text)


def positive_int(name, *, minimum: int = 1):
    """A whole number >= minimum (default 1): the option's one lower bound, whatever the value below it."""

    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{name} must be >= {minimum}, got {text!r}")
        return value

    return parse


def _engine_option(parser, *, auto: bool):
    parser.add_argument("--engine", default="mujoco", help="mujoco (default) or reference")
    parser.add_argument(
        "--model", default=None, metavar="FILE.xml", help="the MJCF to build from (default: the package's)"
    )
    if auto:
        parser.add_argument(
            "--dt",
            type=timestep_option,
            default="auto",
            metavar="SECONDS|auto",
            help="engine timestep and sample interval (s), or auto (default): the largest step"
            " accurate to 0.5%% against the reference on the grid's corners and a spread of its points",
        )
    else:
        parser.add_argument(
            "--dt",
            type=positive_float("--dt"),
            default=None,
            metavar="SECONDS",
            help="engine timestep and sample interval (s; default 1e-4)",
        )


def _workers_option(parser):
    from hillmt_mj.sweeps.pool import DEFAULT_WORKERS, WORKERS

    parser.add_argument(
        "--workers",
        choices=WORKERS,
        default=DEFAULT_WORKERS,
        help=f"what runs the engine's batches at --jobs N > 1 (default {DEFAULT_WORKERS}): threads of this"
        " process under one installation of the compiled callback (no start-up, no pickling), or spawned"
        " worker processes; the same table, byte for byte. The reference always runs on processes (its"
        " solver holds the GIL)",
    )


def _parallel_options(parser):
    from hillmt_mj.sweeps.pool import default_jobs

    parser.add_argument(
        "--jobs",
        type=positive_int("--jobs"),
        default=default_jobs(),
        metavar="N",
        help="workers: threads or processes, as --workers says (default: this machine's cores,"
        f" {default_jobs()} here)",
    )
    _workers_option(parser)
    parser.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="run the batches on the Dask cluster at ADDRESS"
    )
    either = parser.add_mutually_exclusive_group()
    either.add_argument(
        "--resume",
        action="store_true",
        help="keep what an interrupted run of the same command and grid finished",
    )
    overwrite_option(either)
    parser.add_argument(
        "--batch-size",
        type=positive_int("--batch-size"),
        default=None,
        metavar="N",
        help="conditions per batch (default: up to 128; a batch is the unit of work a kill can lose)",
    )


def yes_option(parser):
    """--yes: run a grid above `sweep.LARGE_GRID_RUNS` runs, which is refused without it."""
    from hillmt_mj.sweeps.sweep import LARGE_GRID_RUNS

    parser.add_argument(
        "--yes",
        action="store_true",
        help=f"run a grid of more than {LARGE_GRID_RUNS:,} runs (without it such a grid is refused with its"
        " count and the time and disk a first batch of its runs predicts)",
    )


def overwrite_option(parser):
    """--overwrite: the one way into a folder that holds another command's or another grid's results."""
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="replace what --out holds of another command or grid: first remove the tables, parts, traces,"
        " figures, reports and metadata hillmt wrote there (any other file stays)",
    )
