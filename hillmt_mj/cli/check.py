"""`hillmt check`: the engine against the reference on a grid, or today's code against a stored table.

Exit 0 when every metric is within tolerance, 1 when any is not (the last
line names the worst metric and its run), 2 on bad input.
"""

from __future__ import annotations

import pathlib
import sys

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import check_model, grid_jobs, grid_values_of, out_dir
from hillmt_mj.cli.options import UsageError


def cmd_check(args) -> int:
    if (args.grid is None) == (args.against is None):
        raise UsageError("give one of --grid G or --against TABLE")
    if args.against is not None and (args.model is not None or args.sensitivity):
        raise UsageError(
            "--against re-runs the table's own conditions and model: drop --model, --sensitivity"
        )
    if not args.out:
        return _check(args, None)
    out = out_dir("--out", args.out)
    if args.against is not None:
        grid = {"against": str(pathlib.Path(args.against).resolve())}
    else:
        grid = {"grid": grid_values_of(args), "sensitivity": args.sensitivity}
    return folders.in_folder(folders.claim(args, out, "check", grid=grid), lambda: _check(args, out))


def _check(args, out) -> int:
    """The check, its lines printed and, given out, its report written there."""
    from hillmt_mj.studies.check import against, compare, report

    command = ["hillmt", *sys.argv[1:]]
    if args.against is not None:
        step = None if args.dt == "auto" else args.dt  # auto: each row's own step
        try:
            result = against.check_table(args.against, tolerance=args.tolerance, timestep_s=step)
        except against.TableError as err:
            raise UsageError(f"--against: {err}") from None
        title, grid = f"Check of {args.against} against today's code", None
    else:
        result, grid = _grid_check(args, compare)
        title = "Check of the engine against the reference"
    for line in [*report.tolerance_lines(result), *report.provenance_lines(result), *result.lines()]:
        print(line)
    if out is not None:
        print(f"report: {report.write(out, result, command=command, title=title, grid=grid)}")
    print(report.verdict(result))
    return 0 if result.passed else 1


def _grid_check(args, compare):
    model_path = check_model(args.model)
    # Both integrators run every condition; check.csv holds one row of each.
    values, jobs = grid_jobs(args, model_path=model_path, engines=("mujoco", "reference"), copies=1)
    try:
        result = compare.check_conditions(
            [j.params for j in jobs],
            tolerance=args.tolerance,
            timestep_s=args.dt,
            n_jobs=args.jobs,
            model_path=model_path,
        )
    except ValueError as err:  # no automatic step fits
        raise UsageError(f"--dt: {err}") from None
    print(f"{len(jobs)} conditions, timestep {result.timestep_s:g} s, tolerance {args.tolerance:g}")
    return result, values
