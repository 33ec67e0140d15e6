"""`hillmt swim` and `hillmt swim-study`: the frog."""

from __future__ import annotations

import json
import pathlib
import sys

from hillmt_mj.cli.checks import check_writable, out_dir
from hillmt_mj.cli.options import EXIT_USAGE, UsageError


def cmd_swim(args) -> int:
    from hillmt_mj.studies.frog import frog

    if args.body not in frog.BODIES:
        raise UsageError(f"--body must be one of {', '.join(frog.BODIES)}, got {args.body!r}")
    for option in ("trace", "plot", "video"):
        check_writable(f"--{option}", getattr(args, option))
    if args.video:
        import importlib.util

        if importlib.util.find_spec("imageio_ffmpeg") is None:
            raise UsageError("--video needs imageio-ffmpeg: pip install -e '.[video]'")
    swim = frog.simulate(frog.Frog(body=args.body))
    summary = frog.summary(swim)
    if args.trace:
        frog.trace_frame(swim).to_csv(args.trace, index=False, float_format="%.10g")
    if args.plot:
        from hillmt_mj.analysis import plotting
        from hillmt_mj.studies.frog import frog_study

        title = f"frog, body {args.body}: m = 3 g, beta = 0.25 kg/m, EMA = 0.1 per limb"
        plotting.save(frog_study.swim_figure(frog.trace_frame(swim), title=title), args.plot)
    if args.video:
        _render_video(swim, args.video)
    if args.json:
        print(json.dumps(summary, allow_nan=False))
    else:
        for name in ("body", "body_displacement_m", "body_peak_speed_m_per_s", "timestep_s"):
            value = summary[name]
            print(f"{name:42s} {value:.6g}" if isinstance(value, float) else f"{name:42s} {value}")
        for prefix, metrics in summary["units"].items():
            for name, value in metrics.items():
                label = prefix + name
                print(f"{label:42s} {value:.6g}" if isinstance(value, float) else f"{label:42s} {value}")
    return 0


def _render_video(swim, path):
    """Render in a child process, whose MUJOCO_GL is set before MuJoCo loads (hillmt_mj.render)."""
    import os
    import subprocess
    import tempfile

    from hillmt_mj.studies.frog import render

    with tempfile.TemporaryDirectory() as tmp:
        run_file = pathlib.Path(tmp) / "run.npz"
        render.save_run(swim, run_file)
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "hillmt_mj.studies.frog.render",
                "video",
                "--run",
                str(run_file),
                "--out",
                str(path),
            ],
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

    out = out_dir("--out", args.out)
    frog_study.run(out)
    print(f"wrote {out / 'FROG.md'}")
    return 0
