"""The benchmark's whole-process timings: sweeps and LSODA scripts as the user runs them."""

from __future__ import annotations

import contextlib
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np

from hillmt_mj.params import paper_grid
from hillmt_mj.sim import mjstep, reference
from hillmt_mj.sim.metrics import summarize, worst_scaled_error
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.bench.timing import BASELINE_RTOL, REPEATS, _timed, machine_ceiling
from hillmt_mj.sweeps import timestep

#: The paper sweep's whole process against the plain LSODA script's: parity
#: (issue 21; it retired issue 10's 0.7 against the hillmt_mj-based script).
TARGET_OVER_LSODA = 1.0
#: The plain script (`plain_lsoda.py`): numpy and scipy only, at the tolerance a
#: user would choose (issue 21's, whose worst error was 0.02%).
PLAIN_SCRIPT = pathlib.Path(__file__).with_name("plain_lsoda.py")
PLAIN_RTOL = 1e-6
#: The Params fields the plain script reads.
PLAIN_FIELDS = (
    "act_a_s",
    "act_b",
    "stiffness_N_per_m",
    "f_max_N",
    "v_max_m_per_s",
    "ema",
    "beta_kg_per_m",
    "virtual_mass_kg",
    "onset_s",
    "duration_s",
    "t_end_s",
)


def plain_conditions(conditions) -> list[dict]:
    """The conditions as the plain script reads them (its CONDITIONS.json)."""
    return [{name: getattr(p, name) for name in PLAIN_FIELDS} for p in conditions]


def run_plain_script(conditions_json: str, dt: float, out_csv: str, *, rtol: float = PLAIN_RTOL) -> float:
    """Run the plain LSODA script as a whole process; its wall time (s)."""
    cmd = [sys.executable, str(PLAIN_SCRIPT), conditions_json, repr(dt), repr(rtol), out_csv]
    return _timed(lambda: subprocess.run(cmd, check=True))[1]


#: The LSODA baseline as a whole process: the paper grid at BASELINE_RTOL, sampled
#: at argv[1] seconds, with the metrics, written as a table to argv[2].
LSODA_SCRIPT = """
import sys
import pandas as pd
from hillmt_mj.sim import reference
from hillmt_mj.sim.metrics import summarize
from hillmt_mj.params import paper_grid
from hillmt_mj.sim.traces import derive
rtol = float(sys.argv[3])
atol = tuple(a * rtol / reference.DEFAULT_RTOL for a in reference.DEFAULT_ATOL)
dt = float(sys.argv[1])
runs = [reference.simulate(p, sample_dt_s=dt, method="LSODA", rtol=rtol, atol=atol) for p in paper_grid()]
rows = [summarize(derive(s)).as_dict() for s in runs]
pd.DataFrame(rows).to_csv(sys.argv[2], index=False)
"""


def whole_process(dt: float, *, repeats: int = REPEATS) -> dict:
    """(0): `hillmt sweep` on the paper grid against the LSODA script, as whole processes.

    Interleaved, best of `repeats`. The sweep chooses its own step (--dt
    auto): "cold" with an empty timestep cache, "warm" with the choice
    cached. Two LSODA scripts sample at `dt`, the step that choice gives:
    one on hillmt_mj's reference at BASELINE_RTOL (it pays the package's
    imports and numba's start, as the sweep does), and the plain script a
    user would write instead, at PLAIN_RTOL (numpy and scipy only): the
    issue-21 target is against the plain one.
    """
    hillmt = [sys.executable, "-m", "hillmt_mj.cli"]
    cold_s, warm_s, lsoda_s, plain_s = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        warm_cache = os.path.join(tmp, "warm-cache")
        plain_json = os.path.join(tmp, "conditions.json")
        pathlib.Path(plain_json).write_text(json.dumps(plain_conditions(paper_grid())))

        def sweep(out, cache):
            env = {**os.environ, timestep.CACHE_ENV: cache}
            cmd = [*hillmt, "sweep", "--out", out, "--no-progress"]
            return _timed(lambda: subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env))[1]

        sweep(os.path.join(tmp, "prime"), warm_cache)  # fills the warm cache; not timed
        for i in range(repeats):
            cold_s.append(sweep(os.path.join(tmp, f"cold{i}"), os.path.join(tmp, f"cold-cache{i}")))
            warm_s.append(sweep(os.path.join(tmp, f"warm{i}"), warm_cache))
            table = os.path.join(tmp, f"lsoda{i}.csv")
            _, seconds = _timed(
                lambda table=table: subprocess.run(
                    [sys.executable, "-c", LSODA_SCRIPT, repr(dt), table, repr(BASELINE_RTOL)], check=True
                )
            )
            lsoda_s.append(seconds)
            plain_s.append(run_plain_script(plain_json, dt, os.path.join(tmp, f"plain{i}.csv")))
    return {
        "repeats": repeats,
        "sweep_cold_cache_process_s": sorted(cold_s),
        "sweep_warm_cache_process_s": sorted(warm_s),
        "lsoda_process_s": sorted(lsoda_s),
        "cold_over_lsoda": min(cold_s) / min(lsoda_s),
        "warm_over_lsoda": min(warm_s) / min(lsoda_s),
        "plain_lsoda_process_s": sorted(plain_s),
        "plain_rtol": PLAIN_RTOL,
        "cold_over_plain": min(cold_s) / min(plain_s),
        "warm_over_plain": min(warm_s) / min(plain_s),
    }


def paper_grid_vs_lsoda(*, repeats: int = REPEATS, quick: bool = False) -> dict:
    """(1) and (4): the 45 paper runs on the engine and on LSODA, and their errors.

    The engine's time includes its timestep choice made afresh, as a sweep
    of a grid not yet cached pays it; `engine_warm_cache_s` reads the choice
    from the cache instead, and `engine_steps_only_s` leaves it out.
    `quick`: every third of the 45 runs, and the choice timed once (the
    engine's time is that choice's plus its steps').
    """
    conditions = paper_grid()[::3] if quick else paper_grid()
    choice, choose_s = _timed(lambda: timestep.choose(conditions, cache=False))
    dt = choice.timestep_s
    atol = tuple(a * BASELINE_RTOL / reference.DEFAULT_RTOL for a in reference.DEFAULT_ATOL)

    def ours_run(cache=False):
        chosen = timestep.choose(conditions, cache=cache).timestep_s
        return [summarize(derive(s)) for s in mjstep.simulate(conditions, timestep_s=chosen)]

    timestep.choose(conditions)  # fills the (bench's own) cache for the warm runs

    def ours_steps_only():
        return [summarize(derive(s)) for s in mjstep.simulate(conditions, timestep_s=dt)]

    def lsoda_run():
        return [
            summarize(
                derive(reference.simulate(p, sample_dt_s=dt, method="LSODA", rtol=BASELINE_RTOL, atol=atol))
            )
            for p in conditions
        ]

    # Interleaved, best of REPEATS: the least disturbed time of each.
    engine_times, warm_times, steps_times, lsoda_times = [], [], [], []
    for _ in range(repeats):
        if quick:  # the choice above, and the steps below: not a second choice
            ours, seconds = _timed(ours_steps_only)
            engine_times.append(choose_s + seconds)
        else:
            ours, seconds = _timed(ours_run)
            engine_times.append(seconds)
        _, seconds = _timed(lambda: ours_run(cache=True))
        warm_times.append(seconds)
        _, seconds = _timed(ours_steps_only)
        steps_times.append(seconds)
        baseline, seconds = _timed(lsoda_run)
        lsoda_times.append(seconds)
    engine_s, lsoda_s = min(engine_times), min(lsoda_times)
    truth = [summarize(derive(reference.simulate(p, sample_dt_s=dt))) for p in conditions]
    engine_error = max(worst_scaled_error(o, t) for o, t in zip(ours, truth, strict=True))
    lsoda_error = max(worst_scaled_error(b, t) for b, t in zip(baseline, truth, strict=True))
    return {
        "runs": len(conditions),
        "timestep_s": dt,
        "timestep_choice_s": choose_s,
        "engine_s": engine_s,
        "engine_warm_cache_s": min(warm_times),
        "engine_steps_only_s": min(steps_times),
        "lsoda_s": lsoda_s,
        "engine_over_lsoda": engine_s / lsoda_s,
        "engine_worst_error_over_tolerance": engine_error,
        "lsoda_worst_error_over_tolerance": lsoda_error,
    }


def replicate_process(n_jobs: int | None = None) -> dict:
    """(5): `hillmt replicate` as a whole process, with an empty timestep cache.

    n_jobs: its --jobs; None: the default (`pool.default_jobs`, this machine's cores), as a user runs it.
    """
    from hillmt_mj.sweeps.pool import default_jobs

    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, timestep.CACHE_ENV: os.path.join(tmp, "cache")}
        cmd = [sys.executable, "-m", "hillmt_mj.cli", "replicate", "--out", os.path.join(tmp, "out")]
        cmd += ["--no-progress"] + ([] if n_jobs is None else ["--jobs", str(n_jobs)])
        _, seconds = _timed(lambda: subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env))
    how = "the default" if n_jobs is None else "given"
    return {"jobs": default_jobs() if n_jobs is None else n_jobs, "how": how, "replicate_process_s": seconds}


def scale_grid(n: int) -> dict:
    """n conditions (a multiple of 100) over the paper's ranges: 10 masses x n/100 drags x 10 EMAs."""
    if n < 100 or n % 100:
        raise ValueError(f"--scale must be a multiple of 100 conditions, at least 100; got {n}")
    return {
        "mass_kg": [float(v) for v in np.geomspace(0.3e-3, 30e-3, 10)],
        "beta_kg_per_m": [float(v) for v in np.geomspace(2.5e-4, 2.5, n // 100)],
        "ema": [float(v) for v in np.linspace(0.025, 0.1, 10)],
    }


#: Runs `hillmt argv[1:]` in this process, then prints, on its last line, the
#: peak resident set (kB) of this process (the command itself, parent of any
#: workers) and of its largest child (a worker), from getrusage.
_RSS_WRAPPER = """
import resource, sys
from hillmt_mj.cli import main
rc = main(sys.argv[1:])
own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
child = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
print("peak_rss_kB", own, child)
sys.exit(rc)
"""


def _tree_rss_kb(pid: int) -> int:
    """The summed VmRSS (kB) of a process and all its descendants, from /proc; 0 where gone."""
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        try:
            with open(f"/proc/{p}/status") as f:
                total += next((int(line.split()[1]) for line in f if line.startswith("VmRSS:")), 0)
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as f:
                    todo += [int(c) for c in f.read().split()]
        except (OSError, ValueError):
            continue
    return total


def _sweep_process(n: int, n_jobs: int, tmp: str, limit_s: float | None = None) -> dict:
    """One whole-process `hillmt sweep` of `scale_grid(n)` at --jobs n_jobs (--dt auto, empty cache).

    Past `limit_s` the sweep is killed and the runs its parts hold are counted.
    """
    import signal

    grid = scale_grid(n)
    grid_file = os.path.join(tmp, f"grid{n}.toml")
    with open(grid_file, "w") as f:
        f.write("[grid]\n" + "".join(f"{k} = {[float(v) for v in vs]!r}\n" for k, vs in grid.items()))
    out = os.path.join(tmp, f"sweep{n}")
    env = {**os.environ, timestep.CACHE_ENV: os.path.join(tmp, f"cache{n}")}
    cmd = [sys.executable, "-c", _RSS_WRAPPER, "sweep"]
    cmd += ["--grid", grid_file, "--out", out, "--jobs", str(n_jobs), "--no-progress"]
    peak = [0]
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, env=env, start_new_session=True)

    def sample():
        while proc.poll() is None:
            peak[0] = max(peak[0], _tree_rss_kb(proc.pid))
            time.sleep(0.2)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    finished = True
    try:
        stdout, _ = proc.communicate(timeout=limit_s)
    except subprocess.TimeoutExpired:
        finished = False
        os.killpg(proc.pid, signal.SIGKILL)  # its own session: the wrapper, the sweep and its workers
        stdout, _ = proc.communicate()
    seconds = time.perf_counter() - start
    sampler.join()
    done = 0
    for part in pathlib.Path(out, "parts", "mujoco").glob("runs_*.csv"):
        first, last = part.stem.split("_")[1:]
        done += int(last) - int(first) + 1
    if finished and proc.returncode:
        raise RuntimeError(f"the {n}-condition sweep failed (exit status {proc.returncode})")
    return {
        "conditions": n,
        "finished": finished,
        "runs_done": done,
        "wall_s": seconds,
        # getrusage in the sweep's own process: its peak, and its largest worker's.
        "parent_rss_MB": int(stdout.split()[-2]) / 1024 if finished else None,
        "max_process_rss_MB": max(map(int, stdout.split()[-2:])) / 1024 if finished else None,
        "peak_tree_rss_MB": peak[0] / 1024,
    }


def scale(n: int, *, base: int = 1000, n_jobs: int = 2, limit_s: float = 900.0) -> dict:
    """(6): n conditions against `base` at --jobs n_jobs: wall time and peak memory, whole processes.

    Peak memory two ways: the largest resident set of any one process
    (getrusage RUSAGE_CHILDREN of a wrapper) and the peak of the summed
    resident sets of the sweep's process tree (/proc, sampled every 0.2 s).
    The large sweep is stopped after `limit_s`; then its rate is what it had done.
    """
    with tempfile.TemporaryDirectory() as tmp:
        small = _sweep_process(base, n_jobs, tmp)
        large = _sweep_process(n, n_jobs, tmp, limit_s=limit_s)
    rss, parent = large["max_process_rss_MB"], large["parent_rss_MB"]
    return {
        "jobs": n_jobs,
        "limit_s": limit_s,
        "base": small,
        "large": large,
        "parent_rss_ratio": parent / small["parent_rss_MB"] if parent is not None else None,
        "max_process_rss_ratio": rss / small["max_process_rss_MB"] if rss is not None else None,
        "peak_tree_rss_ratio": large["peak_tree_rss_MB"] / small["peak_tree_rss_MB"],
        "machine_ceiling": machine_ceiling(),
    }


@contextlib.contextmanager
def _own_cache():
    """The benchmark's timestep cache: an empty temporary folder, not the user's."""
    old = os.environ.get(timestep.CACHE_ENV)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ[timestep.CACHE_ENV] = tmp
        try:
            yield
        finally:
            if old is None:
                del os.environ[timestep.CACHE_ENV]
            else:
                os.environ[timestep.CACHE_ENV] = old
