"""`hillmt bench`: the engine's speed, side by side with its baselines, in one run.

Ratios measured side by side on one machine are what to quote: the machines
are shared and noisy, so absolute times move between runs. The headline ratio
counts everything a user waits for: two whole processes, `hillmt sweep` on the
paper grid (start-up, imports, the automatic timestep choice, the runs, the
metrics and the table) against a script that solves the same 45 ODEs with
scipy's LSODA and computes the same metrics and table.
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

from hillmt_mj import engine, execute, model, reference, sweep, timestep
from hillmt_mj.metrics import summarize, worst_scaled_error
from hillmt_mj.params import paper_grid
from hillmt_mj.traces import derive

#: The LSODA baseline's tolerance (issue: "scipy's LSODA at rtol = 1e-8").
BASELINE_RTOL = 1e-8
#: Timings are the best of this many interleaved repeats.
REPEATS = 3
#: The dense grid of the scaling measurement: 10 x 20 x 10 = 2,000 conditions.
DENSE_GRID = {
    "mass_kg": [float(v) for v in np.geomspace(0.3e-3, 30e-3, 10)],
    "beta_kg_per_m": [float(v) for v in np.geomspace(2.5e-4, 2.5, 20)],
    "ema": [float(v) for v in np.linspace(0.025, 0.1, 10)],
}


def _timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


#: The LSODA baseline as a whole process: the paper grid at BASELINE_RTOL, sampled
#: at argv[1] seconds, with the metrics, written as a table to argv[2].
LSODA_SCRIPT = """
import sys
import pandas as pd
from hillmt_mj import reference
from hillmt_mj.metrics import summarize
from hillmt_mj.params import paper_grid
from hillmt_mj.traces import derive
rtol = float(sys.argv[3])
atol = tuple(a * rtol / reference.DEFAULT_RTOL for a in reference.DEFAULT_ATOL)
dt = float(sys.argv[1])
runs = [reference.simulate(p, sample_dt_s=dt, method="LSODA", rtol=rtol, atol=atol) for p in paper_grid()]
rows = [summarize(derive(s)).as_dict() for s in runs]
pd.DataFrame(rows).to_csv(sys.argv[2], index=False)
"""


def whole_process(dt: float, *, repeats: int = REPEATS) -> dict:
    """(0): `hillmt sweep` on the paper grid against the LSODA script, as whole processes.

    Interleaved, best of `repeats`. The sweep chooses its own step (--dt auto);
    the LSODA script samples at `dt`, the step that choice gives.
    """
    hillmt = [sys.executable, "-m", "hillmt_mj.cli"]
    sweep_s, lsoda_s = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats):
            out = os.path.join(tmp, f"sweep{i}")
            _, seconds = _timed(
                lambda out=out: subprocess.run(
                    [*hillmt, "sweep", "--out", out, "--no-progress"], check=True, stdout=subprocess.DEVNULL
                )
            )
            sweep_s.append(seconds)
            table = os.path.join(tmp, f"lsoda{i}.csv")
            _, seconds = _timed(
                lambda table=table: subprocess.run(
                    [sys.executable, "-c", LSODA_SCRIPT, repr(dt), table, repr(BASELINE_RTOL)], check=True
                )
            )
            lsoda_s.append(seconds)
    return {
        "sweep_process_s": min(sweep_s),
        "lsoda_process_s": min(lsoda_s),
        "sweep_over_lsoda": min(sweep_s) / min(lsoda_s),
    }


def paper_grid_vs_lsoda(*, repeats: int = REPEATS) -> dict:
    """(1) and (4): the 45 paper runs on the engine and on LSODA, and their errors.

    The engine's time includes its timestep choice, which every `--dt auto`
    run pays; `engine_steps_only_s` leaves it out.
    """
    conditions = paper_grid()
    choice, choose_s = _timed(lambda: timestep.choose(conditions))
    dt = choice.timestep_s
    atol = tuple(a * BASELINE_RTOL / reference.DEFAULT_RTOL for a in reference.DEFAULT_ATOL)

    def ours_run():
        chosen = timestep.choose(conditions).timestep_s
        return [summarize(derive(s)) for s in engine.simulate(conditions, timestep_s=chosen)]

    def ours_steps_only():
        return [summarize(derive(s)) for s in engine.simulate(conditions, timestep_s=dt)]

    def lsoda_run():
        return [
            summarize(
                derive(reference.simulate(p, sample_dt_s=dt, method="LSODA", rtol=BASELINE_RTOL, atol=atol))
            )
            for p in conditions
        ]

    # Interleaved, best of REPEATS: the least disturbed time of each.
    engine_times, steps_times, lsoda_times = [], [], []
    for _ in range(repeats):
        ours, seconds = _timed(ours_run)
        engine_times.append(seconds)
        _, seconds = _timed(ours_steps_only)
        steps_times.append(seconds)
        baseline, seconds = _timed(lsoda_run)
        lsoda_times.append(seconds)
    engine_s, lsoda_s = min(engine_times), min(lsoda_times)
    truth = [summarize(derive(reference.simulate(p, sample_dt_s=dt))) for p in conditions]
    engine_error = max(worst_scaled_error(o, t) for o, t in zip(ours, truth, strict=True))
    lsoda_error = max(worst_scaled_error(b, t) for b, t in zip(baseline, truth, strict=True))
    return {
        "timestep_s": dt,
        "timestep_choice_s": choose_s,
        "engine_s": engine_s,
        "engine_steps_only_s": min(steps_times),
        "lsoda_s": lsoda_s,
        "engine_over_lsoda": engine_s / lsoda_s,
        "engine_worst_error_over_tolerance": engine_error,
        "lsoda_worst_error_over_tolerance": lsoda_error,
    }


def step_cost(dt: float, *, steps: int = 2000) -> dict:
    """(2): cost per step of the paper-grid batch, with the callback and without."""
    m = model.build_batch(paper_grid(), timestep_s=dt)
    excitation = engine.Controller(m)._excitation

    def run(with_callback: bool) -> float:
        d = mujoco.MjData(m)
        d.ctrl[excitation] = 1.0
        if with_callback:
            with engine.installed(engine.Controller(m)):
                _, s = _timed(lambda: mujoco.mj_step(m, d, steps))
        else:
            _, s = _timed(lambda: mujoco.mj_step(m, d, steps))
        return s / steps

    native = min(run(False) for _ in range(3))
    ours = min(run(True) for _ in range(3))
    return {
        "copies": m.nu // 3,
        "native_us_per_step": 1e6 * native,
        "engine_us_per_step": 1e6 * ours,
        "engine_over_native": ours / native,
    }


def scaling(n_jobs: int = 2) -> dict:
    """(3): the 2,000-condition dense grid on one process and on n_jobs."""
    jobs = sweep.grid_jobs(DENSE_GRID)
    dt = timestep.choose([j.params for j in jobs]).timestep_s
    fp = sweep.fingerprint(grid=DENSE_GRID, engine_name="mujoco", timestep_s=dt, n_runs=len(jobs))
    times = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in (1, n_jobs):
            _, times[n] = _timed(
                lambda n=n: execute.execute(
                    jobs,
                    os.path.join(tmp, f"j{n}"),
                    engine_name="mujoco",
                    timestep_s=dt,
                    fingerprint=fp,
                    n_jobs=n,
                    progress=False,
                )
            )
        same = (
            open(os.path.join(tmp, "j1", "sweep_mujoco.csv"), "rb").read()
            == open(os.path.join(tmp, f"j{n_jobs}", "sweep_mujoco.csv"), "rb").read()
        )
    return {
        "conditions": len(jobs),
        "timestep_s": dt,
        "one_job_s": times[1],
        f"{n_jobs}_jobs_s": times[n_jobs],
        "speedup": times[1] / times[n_jobs],
        "tables_identical": same,
        "machine_ceiling": machine_ceiling(),
    }


def run_all(*, quick: bool = False) -> dict:
    """Every measurement; `quick` runs (1), (2) and (4) once each, briefly, and skips (0) and (3)."""
    grid = paper_grid_vs_lsoda(repeats=1 if quick else REPEATS)
    result = {
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "mujoco": mujoco.__version__,
        },
        "quick": quick,
        "paper_grid": grid,
        "step_cost": step_cost(grid["timestep_s"], steps=200 if quick else 2000),
    }
    if not quick:
        result["whole_process"] = whole_process(grid["timestep_s"])
        result["dense_grid"] = scaling()
    return result


def format_text(result: dict) -> str:
    g, s, m = result["paper_grid"], result["step_cost"], result["machine"]
    lines = [f"machine: {m['processor']}, {m['cpus']} CPUs, {m['platform']}, MuJoCo {m['mujoco']}"]
    if "whole_process" in result:
        w = result["whole_process"]
        lines.append(
            "(0) whole processes, paper grid: hillmt sweep (step choice included)"
            f" {w['sweep_process_s']:.2f} s;"
            f" LSODA rtol {BASELINE_RTOL:g} script {w['lsoda_process_s']:.2f} s;"
            f" sweep / LSODA = {w['sweep_over_lsoda']:.2f}"
        )
    lines += [
        f"(1) paper grid, 45 runs in one process: engine {g['engine_s']:.2f} s with its step choice"
        f" (dt = {g['timestep_s']:g} s; {g['engine_steps_only_s']:.2f} s without it);"
        f" LSODA rtol {BASELINE_RTOL:g}: {g['lsoda_s']:.2f} s; engine / LSODA = {g['engine_over_lsoda']:.2f}",
        f"(2) step cost, {s['copies']} copies: native mj_step {s['native_us_per_step']:.1f} us,"
        f" engine {s['engine_us_per_step']:.1f} us; engine / native = {s['engine_over_native']:.2f}",
    ]
    if "dense_grid" in result:
        d = result["dense_grid"]
        lines.append(
            f"(3) dense grid, {d['conditions']} runs at dt = {d['timestep_s']:g} s:"
            f" 1 job {d['one_job_s']:.1f} s,"
            f" 2 jobs {d['2_jobs_s']:.1f} s; speed-up {d['speedup']:.2f};"
            f" tables identical: {d['tables_identical']};"
            f" this machine's own 2-process ceiling: {d['machine_ceiling']:.2f}"
        )
    lines.append(
        f"(4) worst error / tolerance (0.5%) on the paper grid: engine"
        f" {g['engine_worst_error_over_tolerance']:.3f}, LSODA rtol {BASELINE_RTOL:g}"
        f" {g['lsoda_worst_error_over_tolerance']:.4f}"
    )
    if result.get("quick"):
        lines.append("(quick: one repeat, 200 steps; (0) and (3) skipped; not figures to quote)")
    return "\n".join(lines)


def _ceiling_work(_=None) -> float:
    """A fixed engine workload; returns its wall time (s)."""
    conditions = paper_grid()[:32]
    _, seconds = _timed(lambda: engine.simulate(conditions, timestep_s=1.25e-4))
    return seconds


def machine_ceiling() -> float:
    """How much faster two processes do twice the work than one does once.

    Shared machines rarely give a second core's full speed; this is the
    speed-up any two-job run can reach here, measured beside it.
    """
    import concurrent.futures
    import multiprocessing

    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
        list(pool.map(_ceiling_work, range(2)))  # start both workers first
        one = pool.submit(_ceiling_work).result()
        _, both = _timed(lambda: list(pool.map(_ceiling_work, range(2))))
    return 2.0 * one / both
