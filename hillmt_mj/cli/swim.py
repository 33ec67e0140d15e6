"""`hillmt swim` and `hillmt swim-study`: the frog."""

from __future__ import annotations

import json
import pathlib
import sys

from hillmt_mj.cli import folders
from hillmt_mj.cli.checks import check_plot, check_writable, out_dir
from hillmt_mj.cli.options import EXIT_USAGE, UsageError


def cmd_swim(args) -> int:
    from hillmt_mj.studies.frog import frog, outputs, period_study

    if args.body not in frog.BODIES:
        raise UsageError(f"--body must be one of {', '.join(frog.BODIES)}, got {args.body!r}")
    for option in ("trace", "video"):
        check_writable(f"--{option}", getattr(args, option))
    check_plot("--plot", args.plot)
    if args.video:
        import importlib.util

        if importlib.util.find_spec("imageio_ffmpeg") is None:
            raise UsageError("--video needs imageio-ffmpeg: pip install -e '.[video]'")
    try:
        condition = frog.Frog(body=args.body, strokes=args.strokes, period_s=args.period, ankle_ema=args.ema)
    except ValueError as error:
        raise UsageError(str(error).replace("period_s", "--period").replace("ankle_ema", "--ema")) from None
    lo, hi = period_study.SERVED_PERIODS_S
    if not lo - 1e-9 <= condition.period_s <= hi + 1e-9:
        raise UsageError(
            f"--period {args.period:g}: the frog swims only at {period_study.served_text()}"
            " (docs/frog/periods.csv: there every stroke after the first moves it forward)"
        )
    if args.video:
        _render("probe")  # no offscreen OpenGL: refused now, not after the swim
    swim = frog.simulate(condition)
    summary = outputs.summary(swim)
    if args.trace:
        outputs.trace_frame(swim).to_csv(args.trace, index=False, float_format="%.10g")
    if args.plot:
        from hillmt_mj.analysis import plotting
        from hillmt_mj.studies.frog import plots

        figure = plots.swim_figure(
            outputs.trace_frame(swim, every=10),
            title=plot_title(args),
            limits={name: tuple(j["limit_rad"]) for name, j in summary["joints"].items()},
            foot_paths=outputs.foot_paths_m(swim, every=10),
        )
        plotting.save(figure, args.plot)
    if args.video:
        _render_video(swim, args.video)
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    else:
        _print_summary(summary)
    return 0


def _print_summary(summary: dict) -> None:
    """The summary as aligned lines, SI units in the names."""
    for name in ("body", "body_length_m", "body_displacement_m", "body_peak_speed_m_per_s"):
        _line(name, summary[name])
    _line("body_peak_speed_body_lengths_per_s", summary["body_peak_speed_body_lengths_per_s"])
    for k, stroke in enumerate(summary["strokes"], start=1):
        for name, value in stroke.items():
            _line(f"stroke {k} {name}", value)
    for name, joint in summary["joints"].items():
        lo, hi = joint["range_rad"]
        _line(
            f"{name} range_rad",
            f"{lo:.3f} .. {hi:.3f} (limits {joint['limit_rad'][0]:.3f} .. {joint['limit_rad'][1]:.3f})",
        )
    for prefix, metrics in summary["units"].items():
        for name, value in metrics.items():
            _line(prefix + name, value)
    # The stiff modes, as --json has them: a step that rings is seen here too, not only there.
    modes = summary["stiff_modes"]
    worst = modes["units"][modes["worst_unit"]]
    past = (
        f"past it at {worst['at_s']:.4g} s, {worst['share_of_samples_past_rk4_limit']:.2%} of the samples"
        if modes["worst_rate_times_step"] > modes["rk4_limit"]
        else "within it"
    )
    limit = f"RK4's limit {modes['rk4_limit']:g}: {past}"
    _line(
        "stiff_modes worst_rate_times_step",
        f"{modes['worst_rate_times_step']:.6g} ({modes['worst_unit']}; {limit})",
    )


def plot_title(args) -> str:
    """The --plot figure's title: the body, the strokes (1 stroke, 3 strokes), the period and the EMA."""
    strokes = f"{args.strokes} stroke" + ("" if args.strokes == 1 else "s")
    return f"Xenopus, body {args.body}: {strokes} of {args.period:g} s, plantaris EMA {args.ema:g}"


def _line(label: str, value) -> None:
    print(f"{label:48s} {value:.6g}" if isinstance(value, float) else f"{label:48s} {value}")


def _render_video(swim, path):
    """Render the swim into path (`_render`'s child process)."""
    import tempfile

    from hillmt_mj.studies.frog import render

    with tempfile.TemporaryDirectory() as tmp:
        run_file = pathlib.Path(tmp) / "run.npz"
        render.save_run(swim, run_file)
        _render("video", "--run", str(run_file), "--out", str(path))


def _render(*args: str) -> None:
    """Run studies.frog.render in a child process, whose MUJOCO_GL is set before MuJoCo loads.

    Raises:
        UsageError: the child's one-line refusal (exit 2: no offscreen OpenGL, say).
        RuntimeError: it failed otherwise.
    """
    import os
    import subprocess

    from hillmt_mj.studies.frog import render

    done = subprocess.run(
        [sys.executable, "-m", "hillmt_mj.studies.frog.render", *args],
        env={**os.environ, "MUJOCO_GL": render.gl_backend()},
        capture_output=True,
        text=True,
    )
    if done.returncode == EXIT_USAGE:
        lines = done.stderr.strip().splitlines() or ["rendering failed"]
        raise UsageError(lines[-1].removeprefix("hillmt: error: "))
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines() or [f"exit status {done.returncode}"]
        raise RuntimeError(f"--video: rendering failed: {lines[-1]}")


def cmd_swim_study(args) -> int:
    from hillmt_mj.studies.frog import frog_study
    from hillmt_mj.sweeps import notice

    out = out_dir("--out", args.out)
    folders.in_folder(
        folders.claim(args, out, "swim-study", grid=None),
        lambda: frog_study.run(out, progress=not args.no_progress, resume=args.resume, warn=notice.warn),
    )
    print(f"wrote {out / 'FROG.md'}")
    return 0
