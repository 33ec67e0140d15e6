"""The `hillmt` console script.

Bad input gets one line on stderr naming the parameter, the value and what is
allowed, and exit status 2; never a traceback.
"""

from __future__ import annotations

import argparse

from hillmt_mj._version import __version__
from hillmt_mj.cli.crosscheck import add_crosscheck_command
from hillmt_mj.cli.options import (
    _add_condition_options,
    _add_law_options,
    _add_load_extension_options,
    _engine_option,
    _parallel_options,
    _Parser,
    ema_ratio,
    overwrite_option,
    positive_float,
    positive_int,
    timestep_option,
    yes_option,
)

#: What `hillmt --help` opens with.
DESCRIPTION = (
    "Replicates Richards & Sawicki (2012)'s muscle-tendon-load model in MuJoCo, beside a scipy"
    " reference: one condition, sweeps, the paper's results, its extensions, a swimming frog, and"
    " checks and benchmarks of the engine."
)
#: What each command's --help opens with: a sentence that says what it does.
DESCRIPTIONS = {
    "simulate": "Runs one condition of the paper's model (a Hill muscle, a linear tendon, a pulley and a"
    " plate against drag) and prints its summary metrics.",
    "sweep": "Runs a grid of conditions on the MuJoCo engine or the scipy reference and writes their"
    " table, a row per run, into an output folder.",
    "replicate": "Reproduces the paper's results: runs its grids on both integrators, draws Figs. 2-8"
    " from the saved tables and writes REPLICATION.md, a verdict per claim.",
    "bench": "Times the engine against LSODA and against native MuJoCo stepping, and prints the speed"
    " figures docs/performance.md records.",
    "swim": "Swims a Xenopus frog for whole strokes, fourteen Hill units on its hips, knees, ankles and feet"
    " against blade-element water, and prints what it did.",
    "swim-study": "Runs the frog's study, its body free against fixed across the plantaris' EMA with"
    " its energy budget, and writes its tables, figures and FROG.md.",
    "phasemap": "Maps amplification over a dense log-mass x log-beta grid for each EMA and writes its"
    " table, a figure per EMA and PHASEMAP.md.",
    "check": "Checks the engine against the reference on a grid, or today's code against a stored"
    " sweep table, and exits 0 within tolerance, 1 not.",
    "extensions": "Runs each of the paper's named extensions on its 45-point grid, and inertial-only"
    " loads, and writes the table, a figure per extension and EXTENSIONS.md.",
    "crosscheck": "Runs the De Groote unit in OpenSim 4.6 and in hillmt_mj, on prescribed MT lengths and"
    " the paper's 45 loads, and writes CROSSCHECK.md with its tables and figures (needs opensim).",
    "myo": "Asks the paper's question at the human ankle: myoLeg's triceps surae made compliant push an"
    " inertial or a fluid load across Achilles strains, and MYO.md says where the tendon amplifies;"
    " with --validate, every converted muscle against OpenSim 4.6 on a gait (VALIDATION.md).",
}


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hillmt", description=DESCRIPTION)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sim = sub.add_parser("simulate", help="run one condition and print its summary metrics")
    _add_condition_options(sim, load_required=True)
    _add_law_options(sim, grid=False)
    _add_load_extension_options(sim)
    _engine_option(sim, auto=False)
    sim.add_argument("--json", action="store_true", help="print one JSON object")
    sim.add_argument("--trace", metavar="FILE.csv", help="write the time traces as CSV")
    sim.add_argument("--plot", metavar="FILE.png", help="plot the Fig. 2/5/6-style panels")

    sw = sub.add_parser("sweep", help="run a grid of conditions and write its table")
    sw.add_argument(
        "--grid",
        default="paper",
        metavar="paper|FILE.toml",
        help="the paper's 3x5x3 grid (default) or a TOML grid file",
    )
    sw.add_argument(
        "--sensitivity",
        action="store_true",
        help="add one run per grid point with each of mass, beta, EMA raised by 10%%",
    )
    _add_law_options(sw, grid=True)
    _engine_option(sw, auto=True)
    _parallel_options(sw)
    sw.add_argument("--out", required=True, metavar="DIR", help="output directory")
    sw.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    yes_option(sw)

    rep = sub.add_parser("replicate", help="reproduce the paper's results: sweeps, figures, REPLICATION.md")
    rep.add_argument("--out", required=True, metavar="DIR", help="output directory")
    rep.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    _parallel_options(rep)

    bench = sub.add_parser("bench", help="time the engine against LSODA and native MuJoCo stepping")
    bench.add_argument("--json", action="store_true", help="print one JSON object")
    bench.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    bench.add_argument(
        "--quick",
        action="store_true",
        help="a check that the benchmark runs, in seconds (under 20 on 2 cores): (1) on 15 of the 45 paper"
        " runs, (2), (7) without processes, (8), (9) on 8 conditions, once each; not figures to quote",
    )
    bench.add_argument(
        "--scale",
        type=int,
        metavar="N",
        help="instead: time N conditions (a multiple of 100) against 1,000 at --jobs 2, with peak memory;"
        " minutes",
    )
    bench.add_argument(
        "--scale-limit",
        type=float,
        default=900.0,
        metavar="S",
        help="with --scale: stop the N-condition sweep after S seconds and count what it did (default 900)",
    )
    bench.add_argument(
        "--scale-base",
        type=positive_int("--scale-base"),
        default=1000,
        metavar="N",
        help="with --scale: the smaller sweep it is compared with (a multiple of 100; default 1000)",
    )
    _add_swim_commands(sub)
    _add_phasemap_command(sub)
    _add_check_command(sub)
    add_crosscheck_command(sub)
    ext = sub.add_parser(
        "extensions",
        help="the paper's named extensions on its 45-point grid, and inertial-only loads:"
        " table, figures, EXTENSIONS.md",
    )
    ext.add_argument("--out", required=True, metavar="DIR", help="output directory (e.g. docs/extensions)")
    _parallel_options(ext)
    ext.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    myo = sub.add_parser(
        "myo",
        help="the paper's question at the human ankle: myoLeg's triceps surae made compliant, inertial and"
        " fluid loads, Achilles strain 2-10%%: tables, figures, MYO.md (needs myo-sim)",
    )
    myo.add_argument("--out", required=True, metavar="DIR", help="output directory (e.g. docs/myo)")
    myo.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    myo.add_argument(
        "--validate",
        action="store_true",
        help="instead: every converted myoLeg muscle against OpenSim 4.6's DeGrooteFregly2016Muscle on one"
        " recorded gait: validation.csv, myo_validation.png, VALIDATION.md (needs opensim)",
    )
    overwrite_option(myo)
    for name, command in sub.choices.items():  # tests/test_docs.py checks every command has one
        command.description = DESCRIPTIONS.get(name, command.description)
    return parser


def _add_check_command(sub):
    ck = sub.add_parser(
        "check",
        help="the engine against the reference on a grid, or today's code against a stored sweep table:"
        " exit 0 within tolerance, 1 not",
    )
    ck.add_argument(
        "--grid", default=None, metavar="paper|FILE.toml", help="run this grid on both integrators"
    )
    ck.add_argument(
        "--against", default=None, metavar="TABLE.csv", help="re-run a sweep table at its own engine and step"
    )
    ck.add_argument("--sensitivity", action="store_true", help="with --grid: add the sensitivity runs")
    _add_law_options(ck, grid=True)
    ck.add_argument(
        "--tolerance",
        type=positive_float("--tolerance"),
        default=0.005,
        metavar="RTOL",
        help="relative tolerance of every metric, beside the tests' absolute floors (default 0.005)",
    )
    ck.add_argument(
        "--dt",
        type=timestep_option,
        default="auto",
        metavar="SECONDS|auto",
        help="the engine's step and both sides' sample interval (s), or auto (default): with --grid the"
        " sweeps' choice, with --against each row's own step",
    )
    ck.add_argument(
        "--model",
        default=None,
        metavar="FILE.xml",
        help="with --grid: the MJCF to build from (default: the package's)",
    )
    from hillmt_mj.sweeps.pool import default_jobs

    ck.add_argument(
        "--jobs",
        type=positive_int("--jobs"),
        default=default_jobs(),
        metavar="N",
        help=f"worker processes (default: this machine's cores, {default_jobs()} here)",
    )
    ck.add_argument(
        "--out", default=None, metavar="DIR", help="write CHECK.md, check.csv and metadata.json here"
    )
    yes_option(ck)
    overwrite_option(ck)


def _add_phasemap_command(sub):
    from hillmt_mj.params import PAPER_EMAS

    pm = sub.add_parser(
        "phasemap",
        help="amplification over a dense log-mass x log-beta grid per EMA (the paper's span):"
        " table, figures, PHASEMAP.md",
    )
    pm.add_argument("--out", required=True, metavar="DIR", help="output directory")
    pm.add_argument(
        "--resolution",
        type=positive_int("--resolution", minimum=2),  # phasemap.MIN_RESOLUTION: a contour needs two
        default=60,
        metavar="N",
        help="points per axis of each EMA's map: mass 0.3-30 g and beta 2.5e-4-2.5 kg/m, log-spaced"
        " (default 60)",
    )
    pm.add_argument(
        "--ema",
        type=ema_ratio,
        nargs="+",
        default=list(PAPER_EMAS),
        metavar="RATIO",
        help="the EMAs to map, each in (0, 1] (default: the paper's 0.1 0.05 0.025)",
    )
    _engine_option(pm, auto=True)
    _parallel_options(pm)
    pm.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def _add_swim_commands(sub):
    swim = sub.add_parser(
        "swim",
        help="a Xenopus swims whole strokes: fourteen Hill units on hip, knee, ankle and foot (the plantaris"
        " the paper's), blade-element water; body free or fixed",
    )
    swim.add_argument(
        "--body", default="free", metavar="free|fixed", help="free (default), or fixed: the torso held still"
    )
    swim.add_argument(
        "--strokes",
        type=positive_int("--strokes"),
        default=3,
        metavar="N",
        help="stroke cycles to run (default 3)",
    )
    swim.add_argument(
        "--period",
        type=positive_float("--period"),
        default=0.5,
        metavar="S",
        # The range `period_study.SERVED_PERIODS_S` accepts (not imported here: it pulls in matplotlib).
        help="one stroke cycle (s; default 0.5), within 0.3-0.76 s: the periods the frog swims at"
        " (docs/frog/periods.csv), of the published 0.23-0.76 s (Richards & Biewener 2007)",
    )
    swim.add_argument(
        "--ema",
        type=positive_float("--ema"),
        default=0.07,
        metavar="EMA",
        help="the plantaris' ankle EMA (default 0.07; published 0.050-0.087)",
    )
    swim.add_argument("--json", action="store_true", help="print one JSON object")
    swim.add_argument("--trace", metavar="FILE.csv", help="write the time traces as CSV")
    swim.add_argument(
        "--plot",
        metavar="FILE.png",
        help="plot joint angles against their limits, foot paths, thrust, body speed and the work loops",
    )
    swim.add_argument(
        "--video", metavar="FILE.mp4", help="render the strokes offscreen (needs OpenGL and hillmt_mj[video])"
    )
    study = sub.add_parser(
        "swim-study",
        help="the frog free vs fixed across the plantaris EMA, energy budget: tables, figures, FROG.md",
    )
    study.add_argument("--out", required=True, metavar="DIR", help="output directory (e.g. docs/frog)")
    either = study.add_mutually_exclusive_group()
    either.add_argument(
        "--resume",
        action="store_true",
        help="keep the swims an interrupted swim-study of the same code finished in --out",
    )
    overwrite_option(either)
    study.add_argument("--no-progress", action="store_true", help="hide the progress bar")
