"""`hillmt bench`: the engine's speed, side by side with its baselines, in one run.

Ratios measured side by side on one machine are what to quote: the machines
are shared and noisy, so absolute times move between runs. The headline ratio
counts everything a user waits for: two whole processes, `hillmt sweep` on the
paper grid (start-up, imports, the automatic timestep choice, the runs, the
metrics and the table) against a script that solves the same 45 ODEs with
scipy's LSODA and computes the same metrics and table. The timestep choice
is cached (`timestep.cache_dir`), so the sweep is timed both ways: with an
empty cache (a user's first sweep of a grid) and with the choice cached (every
later one). The benchmark keeps its caches in temporary folders, never in the
user's.
"""

from __future__ import annotations

import os
import platform

import mujoco

from hillmt_mj.studies.bench.controller import TARGET_OVER_BARE, controller_cost
from hillmt_mj.studies.bench.floor import TARGET_OVER_FLOOR, sweep_over_floor
from hillmt_mj.studies.bench.myoleg import TARGET_ALL, TARGET_TRICEPS, myoleg_cost
from hillmt_mj.studies.bench.processes import (
    TARGET_OVER_LSODA,
    _own_cache,
    paper_grid_vs_lsoda,
    replicate_process,
    whole_process,
)
from hillmt_mj.studies.bench.stepping import scaling, step_cost, threads_vs_processes
from hillmt_mj.studies.bench.tendons import TARGET_OVER_BARE as TENDON_TARGET
from hillmt_mj.studies.bench.tendons import tendon_cost
from hillmt_mj.studies.bench.timing import BASELINE_RTOL, REPEATS
from hillmt_mj.studies.bench.workers import sweep_workers
from hillmt_mj.sweeps import notice

#: What `--quick` measures: a check that the benchmark runs, in seconds (issue 29: under 20 s on 2 cores).
QUICK = (
    "(1) and (4) on 15 of the paper grid's 45 runs (every third), the step choice made once;"
    " (2) and (8) on 200 steps; (7) one thread against two only (no rollout, no spawned pool);"
    " (9) on 8 conditions, one whole process; (11) on 200 steps; each once. (0), (3), (5), (10) and (12)"
    " skipped"
)


def run_all(*, quick: bool = False, progress: bool = False) -> dict:
    """Every measurement, as one dict.

    `quick` runs what QUICK says. `progress`: a bar on stderr, an item at a time.
    """
    repeats = 1 if quick else REPEATS
    items = ["(1)", "(2)", "(7)", "(8)", "(9)", "(11)"]
    items += [] if quick else ["(12)", "(10)", "(0)", "(5)", "(5) --jobs 1", "(3)"]
    with _own_cache(), notice.bar(total=len(items), desc="bench", unit="item", progress=progress) as bar:

        def item(name, measure):
            bar.set_postfix_str(name)
            value = measure()
            bar.update(1)
            return value

        grid = item("(1)", lambda: paper_grid_vs_lsoda(repeats=repeats, quick=quick))
        dt = grid["timestep_s"]
        result = {"machine": machine(), "quick": quick, "paper_grid": grid}
        result["step_cost"] = item(
            "(2)", lambda: step_cost(dt, steps=200 if quick else 2000, repeats=1 if quick else 3)
        )
        result["threads_vs_processes"] = item(
            "(7)", lambda: threads_vs_processes(dt, repeats=repeats, processes=not quick)
        )
        result["controller"] = item(
            "(8)", lambda: controller_cost(steps=200 if quick else 2000, repeats=repeats)
        )
        result["sweep_floor"] = item("(9)", lambda: sweep_over_floor(quick=quick, repeats=repeats))
        result["tendons"] = item("(11)", lambda: tendon_cost(steps=200 if quick else 2000, repeats=repeats))
        if not quick:  # --quick skips (12), as QUICK says, whether or not myo-sim is installed
            # (12) needs myo-sim (the test extra); without it, it is None.
            result["myoleg"] = item("(12)", lambda: myoleg_cost(steps=500, repeats=repeats))
            result["sweep_workers"] = item("(10)", lambda: sweep_workers(quick=quick, repeats=repeats))
            result["whole_process"] = item("(0)", lambda: whole_process(dt))
            # Both: on a machine whose second core is taken, one process can be the faster.
            result["replicate"] = item("(5)", lambda: replicate_process(None))
            result["replicate_one_job"] = item("(5) --jobs 1", lambda: replicate_process(1))
            result["dense_grid"] = item("(3)", scaling)
    return result


def machine() -> dict:
    return {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "mujoco": mujoco.__version__,
    }


STOPPED_PEAK = "NOT shown: the run was stopped before its peak"


def _met(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def format_text(result: dict) -> str:
    g, s, m = result["paper_grid"], result["step_cost"], result["machine"]
    lines = [f"machine: {m['processor']}, {m['cpus']} CPUs, {m['platform']}, MuJoCo {m['mujoco']}"]
    if "whole_process" in result:
        w = result["whole_process"]
        lines.append(
            f"(0) whole processes, paper grid, best of {w['repeats']}: hillmt sweep (--dt auto)"
            f" {min(w['sweep_cold_cache_process_s']):.2f} s with an empty timestep cache,"
            f" {min(w['sweep_warm_cache_process_s']):.2f} s with it cached;"
            f" LSODA scripts: plain (numpy and scipy, rtol {w['plain_rtol']:g})"
            f" {min(w['plain_lsoda_process_s']):.2f} s, on hillmt_mj's reference (rtol {BASELINE_RTOL:g})"
            f" {min(w['lsoda_process_s']):.2f} s; sweep / plain script = {w['cold_over_plain']:.2f} cold"
            f" ({_met(w['cold_over_plain'] <= TARGET_OVER_LSODA)}), {w['warm_over_plain']:.2f} warm"
            f" ({_met(w['warm_over_plain'] <= TARGET_OVER_LSODA)}; target <= {TARGET_OVER_LSODA:g});"
            f" sweep / hillmt_mj script = {w['cold_over_lsoda']:.2f} cold, {w['warm_over_lsoda']:.2f} warm"
        )
    lines += [
        f"(1) paper grid, {g['runs']} runs in one process: engine {g['engine_s']:.2f} s with its step"
        f" choice made afresh (dt = {g['timestep_s']:g} s; the choice alone {g['timestep_choice_s']:.2f} s),"
        f" {g['engine_warm_cache_s']:.2f} s with it cached, {g['engine_steps_only_s']:.2f} s without it;"
        f" LSODA rtol {BASELINE_RTOL:g}: {g['lsoda_s']:.2f} s; engine / LSODA = {g['engine_over_lsoda']:.2f}",
        f"(2) step cost, {s['copies']} copies, {s['steps']} steps: open-loop replay of the recorded ctrl and"
        f" xfrc_applied, no callback, {s['native_us_per_step']:.1f} us; engine (compiled callback)"
        f" {s['engine_us_per_step']:.1f} us; engine / open loop = {s['engine_over_native']:.2f}"
        f" ({_met(s['engine_over_native'] <= 1.3)}; target <= 1.3);"
        f" replay's largest qpos difference {s['replay_max_qpos_diff']:.1e}"
        f" (largest |qpos| {s['max_abs_qpos']:.2g})",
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
    if "threads_vs_processes" in result:
        t = result["threads_vs_processes"]
        pooled = (
            f" mujoco.rollout 1 thread {t['rollout_1_thread_s']:.2f} s, 2 threads"
            f" {t['rollout_2_threads_s']:.2f} s; two spawned processes {t['processes_s']:.2f} s on a warm"
            f" pool, {t['processes_cold_s']:.2f} s with its start-up;"
            if t.get("processes_s") is not None
            else " (--quick: no rollout, no spawned processes);"
        )
        speedups = f"speed-up threads {t['threads_speedup']:.2f}" + (
            f", processes {t['processes_speedup']:.2f}; faster on a warm pool: {t['faster']}"
            if t.get("processes_s") is not None
            else ""
        )
        lines.append(
            f"(7) two batches of {t['conditions_per_batch']} at dt = {t['timestep_s']:g} s: one thread"
            f" {t['serial_s']:.2f} s; two threads (mj_step on two mjData, compiled callback, no GIL)"
            f" {t['threads_s']:.2f} s;{pooled} {speedups}; same results: {t['same_results']}"
        )
    if "controller" in result:
        c = result["controller"]
        lines.append(
            f"(8) the default Controller, {c['units']} units on a host's hinges with drag and schedules,"
            f" {c['steps']} steps: bare MuJoCo {c['bare_us_per_step']:.1f} us a step, the Controller"
            f" {c['default_us_per_step']:.1f} us ({c['default_over_bare']:.2f}x;"
            f" {_met(c['default_over_bare'] <= TARGET_OVER_BARE)}; target <= {TARGET_OVER_BARE:g}x),"
            f" its plain twin {c['plain_us_per_step']:.0f} us ({c['plain_over_bare']:.0f}x)"
        )
    if "tendons" in result:
        c = result["tendons"]
        lines.append(
            f"(11) the default Controller, {c['units']} De Groote units on spatial tendons over wrapping"
            f" cylinders, {c['steps']} steps: bare MuJoCo {c['bare_us_per_step']:.1f} us a step, the"
            f" Controller {c['default_us_per_step']:.1f} us ({c['default_over_bare']:.2f}x;"
            f" {_met(c['default_over_bare'] <= TENDON_TARGET)}; target <= {TENDON_TARGET:g}x;"
            f" in CPU time {c['cpu_default_over_bare']:.2f}x)"
        )
    if "sweep_floor" in result:
        f = result["sweep_floor"]
        lines.append(
            f"(9) held-out grid, {f['conditions']} conditions at dt = {f['timestep_s']:g} s, batches of"
            f" {f['batch_size']}: hillmt sweep --jobs 1, whole process, timestep cached, best of"
            f" {f['repeats']}: {min(f['sweep_process_s']):.2f} s; MuJoCo's open-loop stepping of the same"
            f" batches (mujoco.rollout, recorded ctrl and xfrc_applied, no callback): {f['floor_s']:.2f} s;"
            f" sweep / floor = {f['sweep_over_floor']:.2f}"
            f" ({_met(f['sweep_over_floor'] <= TARGET_OVER_FLOOR)}; target <= {TARGET_OVER_FLOOR:g})"
        )
    if "sweep_workers" in result:
        w = result["sweep_workers"]
        lines.append(
            f"(10) held-out grid, {w['conditions']} conditions at dt = {w['timestep_s']:g} s,"
            f" whole processes, timestep cached, best of {w['repeats']}: hillmt sweep --jobs 2"
            f" --workers threads {min(w['threads_s']):.2f} s,"
            f" --workers processes {min(w['processes_s']):.2f} s,"
            f" --jobs 1 {min(w['one_job_s']):.2f} s; speed-up threads {w['threads_speedup']:.2f},"
            f" processes {w['processes_speedup']:.2f}; faster: {w['faster']};"
            f" tables identical: {w['tables_identical']};"
            f" this machine's own 2-process ceiling: {w['machine_ceiling']:.2f}"
        )
    if result.get("myoleg") is not None:
        y = result["myoleg"]
        lines.append(
            f"(12) MyoSuite's myoLeg (myo-sim), {y['integrator']} at {y['timestep_s']:g} s,"
            f" {y['steps']} steps, excitations 0.2: native {y['native_us_per_step']:.0f} us a step;"
            f" triceps surae compliant"
            f" {y['triceps_us_per_step']:.0f} us ({y['triceps_over_native']:.2f}x;"
            f" {_met(y['triceps_over_native'] <= TARGET_TRICEPS)}; target <= {TARGET_TRICEPS:g}x);"
            f" {y['units_all']} leg muscles compliant {y['all_us_per_step']:.0f} us"
            f" ({y['all_over_native']:.2f}x; {_met(y['all_over_native'] <= TARGET_ALL)};"
            f" target <= {TARGET_ALL:g}x)"
        )
    elif "myoleg" in result:
        lines.append("(12) MyoSuite's myoLeg: skipped, myo-sim is not installed (pip install myo-sim)")
    if "replicate" in result:
        r, one = result["replicate"], result.get("replicate_one_job")
        also = f"; --jobs 1: {one['replicate_process_s']:.1f} s" if one else ""
        lines.append(
            f"(5) hillmt replicate --jobs {r['jobs']} ({r['how']}), whole process, empty timestep cache:"
            f" {r['replicate_process_s']:.1f} s ({_met(r['replicate_process_s'] <= 30.0)}; target <= 30 s)"
            + also
        )
    if result.get("quick"):
        lines.append(f"(quick, not figures to quote: {QUICK})")
    return "\n".join(lines)


def format_scale(result: dict) -> str:
    """`hillmt bench --scale N`'s lines."""
    small, large = result["base"], result["large"]

    def one(r):
        largest = "killed" if r["max_process_rss_MB"] is None else f"{r['max_process_rss_MB']:.0f} MB"
        parent = "killed" if r.get("parent_rss_MB") is None else f"{r['parent_rss_MB']:.0f} MB"
        done = "" if r["finished"] else f", STOPPED at the {result['limit_s']:.0f} s limit"
        return (
            f"{r['conditions']} conditions, {r['runs_done']} runs done{done}: {r['wall_s']:.1f} s"
            f" ({1e3 * r['wall_s'] / max(r['runs_done'], 1):.1f} ms a run);"
            f" peak RSS: the sweep's process {parent}, largest process {largest},"
            f" process tree {r['peak_tree_rss_MB']:.0f} MB"
        )

    keys = ("parent_rss_ratio", "max_process_rss_ratio", "peak_tree_rss_ratio")
    ratios = [result[k] for k in keys if result.get(k) is not None]
    largest = "-" if result["max_process_rss_ratio"] is None else f"{result['max_process_rss_ratio']:.2f}"
    parent = "-" if result.get("parent_rss_ratio") is None else f"{result['parent_rss_ratio']:.2f}"
    rate = large["wall_s"] / max(large["runs_done"], 1)
    if large["conditions"] == 100_000 and large["finished"]:
        # The size, run to the end: measured.
        timing = (
            f"    100000 conditions measured: {large['wall_s'] / 60:.1f} min"
            f" ({_met(large['wall_s'] <= 600.0)}; target <= 10 min)"
        )
    else:
        # At the same rate, how long the 100,000 conditions would take: extrapolated, not measured.
        timing = (
            f"    100000 conditions at {1e3 * rate:.1f} ms a run: {rate * 1e5 / 60:.1f} min"
            f" (EXTRAPOLATED from the {large['conditions']}-condition run, not measured;"
            f" {_met(rate * 1e5 <= 600.0)}; target <= 10 min)"
        )
    return "\n".join(
        [
            f"(6) hillmt sweep --jobs {result['jobs']}, whole processes, --dt auto, empty timestep cache:",
            f"    {one(small)}",
            f"    {one(large)}",
            timing,
            f"    peak RSS ratio {large['conditions']} / {small['conditions']}: the sweep's process {parent},"
            f" largest process {largest}, process tree {result['peak_tree_rss_ratio']:.2f}"
            f" ({_met(max(ratios) <= 1.2) if large['finished'] else STOPPED_PEAK}; target <= 1.2)",
            f"    this machine's own 2-process ceiling, measured after: {result['machine_ceiling']:.2f}",
        ]
    )
