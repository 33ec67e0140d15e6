"""The `hillmt` command line's option types and shared option groups.
"""

from __future__ import annotations

import argparse
import math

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


ema_ratio = number("--ema", check=lambda v: 0.0 < v <= 1.0, allowed="in (0, 1]")


def _add_condition_options(parser, *, load_required: bool):
    group = parser.add_argument_group("condition (SI units)")
    for option, parse, metavar, what in _LOAD_OPTIONS:
        group.add_argument(option, type=parse, required=load_required, metavar=metavar, help=what)
    for option, parse, default, metavar, what in _MODEL_OPTIONS:
        group.add_argument(
            option, type=parse(option), default=default, metavar=metavar, help=f"{what}; default {default:g}"
        )
    ext = parser.add_argument_group("muscle extensions beyond the paper, off by default (docs/model.md)")
    ext.add_argument("--force-length", action="store_true", help="scale the CE force by Thelen's f_L")
    ext.add_argument(
        "--shortening-deactivation", action="store_true", help="work-dependent shortening deactivation"
    )
    for option, parse, field, metavar, what in _EXTENSION_OPTIONS:
        default = getattr(_muscle_defaults(), field)
        group_help = f"{what}; default {default:g}"
        ext.add_argument(option, type=parse(option), default=default, metavar=metavar, help=group_help)


def _muscle_defaults():
    from hillmt_mj.params import Muscle

    return Muscle()


#: The load's options: (option, parser, metavar, help).
_LOAD_OPTIONS = (
    ("--mass", positive_float("--mass"), "KG", "plate virtual mass m (kg)"),
    ("--beta", positive_float("--beta"), "KG_PER_M", "drag multiplier beta (kg/m)"),
    ("--ema", ema_ratio, "RATIO", "effective mechanical advantage r/R, in (0, 1]"),
)
#: Options with defaults: (option, parser, default, metavar, help).
_MODEL_OPTIONS = (
    ("--stiffness", positive_float, 1250.0, "N_PER_M", "SEE stiffness k (N/m)"),
    ("--f-max", positive_float, 10.0, "N", "CE max isometric force (N)"),
    ("--v-max", positive_float, 0.18, "M_PER_S", "CE max shortening velocity (m/s)"),
    ("--onset", nonnegative_float, 0.1, "S", "excitation onset (s)"),
    ("--duration", positive_float, 0.1, "S", "excitation duration (s)"),
    ("--t-end", positive_float, 0.6, "S", "simulated time (s)"),
)
#: The extensions' numbers: (option, parser, Muscle field (its default), metavar, help).
_EXTENSION_OPTIONS = (
    ("--optimal-length", positive_float, "optimal_length_m", "M", "CE optimal length L_opt (m)"),
    ("--fl-shape", positive_float, "fl_shape", "GAMMA", "force-length shape factor gamma"),
    ("--start-length-ratio", positive_float, "start_length_ratio", "RATIO", "CE rest length over L_opt"),
    (
        "--deactivation-coefficient",
        nonnegative_float,
        "deactivation_coefficient",
        "C",
        "c of D = c W / (F_max L_opt)",
    ),
)
#: The Params fields the extension options set, by argparse destination.
EXTENSION_DESTS = {
    "force_length": "force_length",
    "shortening_deactivation": "shortening_deactivation",
    "optimal_length": "optimal_length_m",
    "fl_shape": "fl_shape",
    "start_length_ratio": "start_length_ratio",
    "deactivation_coefficient": "deactivation_coefficient",
}


#: The load extensions' options (docs/model.md, "Extensions of the load"):
#: (option, Params field, parser, metavar, help). Defaults are Params'.
_LOAD_EXTENSION_OPTIONS = (
    (
        "--origin-distance",
        "origin_distance_m",
        positive_float,
        "M",
        "crank: MT origin's distance D from the axis (m)",
    ),
    (
        "--insertion-angle",
        "insertion_angle_rad",
        positive_float,
        "RAD",
        "crank: angle phi0 origin-axis-insertion at rest (rad)",
    ),
    (
        "--added-mass-coefficient",
        "added_mass_coefficient",
        nonnegative_float,
        "RATIO",
        "foot added mass coefficient C_a (1)",
    ),
    ("--fluid-density", "fluid_density_kg_per_m3", positive_float, "KG_PER_M3", "fluid density rho (kg/m^3)"),
    (
        "--foot-volume",
        "foot_volume_m3",
        nonnegative_float,
        "M3",
        "foot volume V_foot (m^3); 0: no added mass",
    ),
)


def _add_load_extension_options(parser):
    from hillmt_mj.params import Params

    group = parser.add_argument_group("load extensions, off by default (SI units)")
    group.add_argument(
        "--dynamic-ema",
        action="store_true",
        help="the in-lever is a crank: the EMA varies with the pulley angle, starting at --ema",
    )
    defaults = Params()
    for option, field, parse, metavar, what in _LOAD_EXTENSION_OPTIONS:
        default = getattr(defaults, field)
        group.add_argument(
            option,
            dest=field,
            type=parse(option),
            default=default,
            metavar=metavar,
            help=f"{what}; default {default:g}",
        )


def timestep_option(text):
    return "auto" if text == "auto" else positive_float("--dt")(text)


def positive_int(name):
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a whole number, got {text!r}") from None
        if value < 1:
            raise argparse.ArgumentTypeError(f"{name} must be >= 1, got {text!r}")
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


def _parallel_options(parser):
    parser.add_argument(
        "--jobs", type=positive_int("--jobs"), default=1, metavar="N", help="worker processes (default 1)"
    )
    parser.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="run the batches on the Dask cluster at ADDRESS"
    )
    parser.add_argument(
        "--resume", action="store_true", help="keep what an interrupted run of the same command finished"
    )
    parser.add_argument(
        "--batch-size",
        type=positive_int("--batch-size"),
        default=None,
        metavar="N",
        help="conditions per batch (default: up to 256; a batch is the unit of work a kill can lose)",
    )
