"""Checks of the command line's values, each a one-line UsageError."""

from __future__ import annotations

import pathlib

from hillmt_mj.cli import plausible
from hillmt_mj.cli.options import (
    CONDITION_OPTIONS,
    LAW_OPTIONS,
    LOAD_EXTENSION_OPTIONS,
    MEASUREMENT_OPTIONS,
    MUSCLE_EXTENSION_OPTIONS,
    UsageError,
)
from hillmt_mj.params import PARAMETERS, idle


def check_engine(name):
    from hillmt_mj.sim.runs import ENGINES

    if name not in ENGINES:
        raise UsageError(f"--engine must be one of {', '.join(ENGINES)}, got {name!r}")


def check_model(path):
    """Refuse an MJCF that is missing or not a muscle-tendon model of this package."""
    if path is None:
        return None
    from hillmt_mj.model import files, numerics, pulley

    try:
        pulley.build_model(path=path)  # it silences MuJoCo's notice of its empty prefix itself
        # build_model writes the numerics into the native values; the file's own must agree.
        numerics.check_file(path)
    except (files.ModelError, ValueError) as err:
        raise UsageError(f"--model: {err}") from None
    return str(pathlib.Path(path).resolve())


def check_writable(option, path):
    """Refuse a file to write that is a directory, or whose directory is missing or not writable."""
    if path is None:
        return
    if path.endswith("/") or pathlib.Path(path).is_dir():
        raise UsageError(f"{option}: {path!r} is a directory; give the name of a file (in it, say)")
    parent = pathlib.Path(path).resolve().parent
    if not parent.is_dir():
        raise UsageError(f"{option}: directory {str(parent)!r} does not exist")
    if not can_write(parent):
        raise UsageError(f"{option}: directory {str(parent)!r} is not writable")


def check_plot(option, path):
    """`check_writable`, and refuse an image type matplotlib cannot write (by the file's extension)."""
    check_writable(option, path)
    if path is None or not pathlib.Path(path).suffix:
        return  # no extension: written as PNG to that name (`plotting.save`)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    kinds = FigureCanvasAgg.get_supported_filetypes()
    kind = pathlib.Path(path).suffix[1:].lower()
    if kind not in kinds:
        raise UsageError(f"{option}: cannot write a {kind!r} image; use one of {', '.join(sorted(kinds))}")


def can_write(directory: pathlib.Path) -> bool:
    import os

    return os.access(directory, os.W_OK | os.X_OK)


def params_of(args):
    from hillmt_mj.params import Params

    muscle = CONDITION_OPTIONS + MUSCLE_EXTENSION_OPTIONS + LAW_OPTIONS
    options = muscle + LOAD_EXTENSION_OPTIONS + MEASUREMENT_OPTIONS
    try:
        params = Params(**{p.name: getattr(args, p.name) for p in options})
    except ValueError as err:
        raise UsageError(_with_flags(str(err))) from None
    plausible.warn_idle_options(args, options)
    return params


def timestep_of(args, params):
    from hillmt_mj.sim.mjstep import DEFAULT_TIMESTEP_S

    dt = args.dt if args.dt is not None else DEFAULT_TIMESTEP_S
    check_steps(params, dt)  # a step outside the validated range: `plausible.step_warning`, after the run
    return dt


def _with_flags(message: str) -> str:
    """Params' message with the law's fields it names given their options too: `optimal_fiber_length_m
    (--optimal-fiber-length)`."""
    for p in LAW_OPTIONS:
        if p.default is None and p.name in message:
            message = message.replace(p.name, f"{p.name} ({p.flag})")
    return message


def extension_inputs(params) -> dict:
    """The muscle extensions' fields where any is set, the law's where it is not the paper's, then the
    sample interval where set.

    A paper run prints none of them.
    """
    out = {}
    if any(getattr(params, p.name) != p.default for p in MUSCLE_EXTENSION_OPTIONS):
        out = {p.name: getattr(params, p.name) for p in MUSCLE_EXTENSION_OPTIONS}
    if params.law != PARAMETERS["law"].default:
        out |= {p.name: getattr(params, p.name) for p in LAW_OPTIONS}
    measured = {p.name: getattr(params, p.name) for p in MEASUREMENT_OPTIONS}
    return out | {name: v for name, v in measured.items() if v != PARAMETERS[name].default}


def grid_jobs(args, *, model_path=None, engines=None, copies=2) -> tuple[dict, object]:
    """The grid's values and jobs from --grid and --sensitivity, with a given --dt checked against them.

    The grid is counted before it is expanded: above `sweep.LARGE_GRID_RUNS`
    runs it is refused, without --yes, with the count and what a first batch
    predicts (`estimate.first_batch`: on `engines`, default --engine, with each
    row in `copies` files). The jobs come one at a time (`sweep.GridJobs`);
    each is built once here to check it, and none is kept.
    """
    from hillmt_mj.sweeps import sweep

    values = grid_values_of(args)
    jobs = sweep.GridJobs(values, sensitivity=args.sensitivity)
    if len(jobs) > sweep.LARGE_GRID_RUNS and not args.yes:
        raise UsageError(_too_large(args, values, jobs, model_path, engines or (args.engine,), copies))
    try:
        jobs.check(progress=not getattr(args, "no_progress", False))
    except ValueError as err:
        raise UsageError(f"--grid: {_with_flags(str(err))}") from None
    if args.dt != "auto":
        check_steps(jobs[0].params, args.dt)
        plausible.warn_step(args.dt, getattr(args, "engine", "mujoco"))  # check: both integrators
    return values, jobs


def _too_large(args, values, jobs, model_path, engines, copies) -> str:
    """The refusal of a grid above `sweep.LARGE_GRID_RUNS` runs: its count and a first batch's prediction."""
    from hillmt_mj.sweeps import estimate, sweep, timestep

    axes = " x ".join(str(len(v)) for v in values.values())
    sens = f" x {1 + len(sweep.SENSITIVITY_PARAMETERS)} (--sensitivity)" if args.sensitivity else ""
    auto = args.dt == "auto"
    step = timestep.LADDER_S[0] if auto else args.dt
    try:
        predicted = estimate.first_batch(
            jobs, engines=engines, timestep_s=step, copies=copies, model_path=model_path
        ).line(args.jobs, largest_step=auto)
    except ValueError as err:
        raise UsageError(f"--grid: {err}") from None
    return (
        f"--grid: {len(jobs):,} runs ({axes}{sens}) is more than {sweep.LARGE_GRID_RUNS:,};"
        f" {predicted}; give --yes to run it"
    )


def grid_values_of(args) -> dict:
    """--grid's values with each law option given (`--law degroote2016`, ...) as a grid entry of one value.

    A field both given as an option and named by the grid file is refused: which would apply is unclear.
    """
    values = grid_values(args.grid)
    # Not given is None on these commands (`options._add_law_options`): `--law paper` is given.
    given = {p.name: [getattr(args, p.name)] for p in LAW_OPTIONS if getattr(args, p.name) is not None}
    both = [PARAMETERS[n].flag for n in given if n in values]
    if both:
        raise UsageError(f"{', '.join(both)}: the grid file sets it too; give it in one place")
    merged = values | given
    # An option is idle where neither it nor the grid switches on what it acts with.
    on = [n for n, listed in merged.items() if any(v != PARAMETERS[n].default for v in listed)]
    for p in idle(list(given), on):
        switches = " or ".join(PARAMETERS[s].flag for s in p.acts_with)
        shown = plausible.shown(given[p.name][0])
        plausible.warn(f"{p.flag} {shown} changes nothing without {switches}: run as if not given")
    return merged


def grid_values(option_value):
    from hillmt_mj.sweeps import sweep

    if option_value == "paper":
        return sweep.paper_grid_values()
    if not option_value.endswith(".toml") and not pathlib.Path(option_value).exists():
        raise UsageError(f"--grid must be 'paper' or a TOML grid file, got {option_value!r}")
    try:
        return sweep.read_grid(option_value)
    except sweep.GridError as err:
        raise UsageError(f"--grid: {err}") from None


def check_out_dir(option, path):
    """Refuse an output folder that cannot be created or written, creating nothing."""
    out = pathlib.Path(path).absolute()
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not existing.is_dir():
        raise UsageError(f"{option}: cannot create directory {path!r}: Not a directory")
    if not can_write(existing):
        raise UsageError(f"{option}: directory {str(existing)!r} is not writable")


def chosen_step(args, jobs, *, model_path, executor=None):
    """--dt, or for --dt auto the step chosen on the grid (`timestep.choose`); none fits: a usage error.

    Chosen before the output folder is touched, so that a grid no step fits leaves nothing behind.
    """
    if args.dt != "auto":
        return args.dt
    from hillmt_mj.sweeps import sweep, timestep

    try:
        return timestep.choose(
            sweep.conditions_of(jobs),
            model_path=model_path,
            executor=executor,
            progress=not getattr(args, "no_progress", False),
        )
    except ValueError as err:
        raise UsageError(f"--dt: {err}") from None


def out_dir(option, path):
    out = pathlib.Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UsageError(f"{option}: cannot create directory {path!r}: {err.strerror}") from None
    if not can_write(out):
        raise UsageError(f"{option}: directory {path!r} is not writable")
    return out


def check_scheduler(address):
    if address is None:
        return
    import importlib.util

    if importlib.util.find_spec("distributed") is None:
        raise UsageError(
            "--scheduler needs Dask distributed: pip install 'hillmt_mj[distributed]'"
            " (or -e '.[distributed]' in a checkout)"
        )
    from hillmt_mj.sweeps import cluster

    try:
        cluster.probe(address)
    except cluster.ClusterError as err:
        raise UsageError(f"--scheduler: {err}") from None


def check_steps(params, dt):
    from hillmt_mj.sim.states import steps_in

    for option, value in (
        ("--onset", params.onset_s),
        ("--duration", params.duration_s),
        ("--t-end", params.t_end_s),
    ):
        try:
            steps_in(value, dt, option)
        except ValueError:
            raise UsageError(f"{option}={value!r} s must be a whole number of --dt={dt!r} s steps") from None
    if params.sample_interval_s > 0.0:
        try:
            steps_in(params.sample_interval_s, dt, "--sample-interval-s")
        except ValueError:
            raise UsageError(
                f"--sample-interval-s={params.sample_interval_s!r} s must be a whole number"
                f" of --dt={dt!r} s steps"
            ) from None


def in_folder(out: pathlib.Path, work):
    """work() under out's lock, taken before any work; a folder in use or a bad resume: a usage error.

    The one place a command's folder is locked: the sweeps, figures and reports
    it writes there take no lock of their own.
    """
    from hillmt_mj.sweeps import execute, lock

    try:
        with lock.hold(out):
            return work()
    except (execute.ResumeError, lock.FolderInUseError) as err:
        raise UsageError(str(err)) from None
