"""The benchmark's in-process timings: the step cost, scaling, threads against processes."""

from __future__ import annotations

import os
import tempfile
import threading
import time
import warnings

import mujoco
import numpy as np

from hillmt_mj.control import callback, install
from hillmt_mj.model import pulley
from hillmt_mj.params import paper_grid
from hillmt_mj.sim import mjstep
from hillmt_mj.studies.bench.timing import REPEATS, _ceiling_work, _timed, machine_ceiling
from hillmt_mj.sweeps import execute, provenance, sweep, timestep

#: The dense grid of the scaling measurement: 10 x 20 x 10 = 2,000 conditions.
DENSE_GRID = {
    "mass_kg": [float(v) for v in np.geomspace(0.3e-3, 30e-3, 10)],
    "beta_kg_per_m": [float(v) for v in np.geomspace(2.5e-4, 2.5, 20)],
    "ema": [float(v) for v in np.linspace(0.025, 0.1, 10)],
}


def step_cost(dt: float, *, steps: int = 2000, repeats: int = 3) -> dict:
    """(2): cost per step of the paper-grid batch, the engine's against open-loop stepping.

    The engine steps with its compiled callback installed, as
    `engine.simulate` does. Its ctrl, xfrc_applied and userdata (the units'
    rates) are recorded after every step and replayed open-loop on the same
    compiled model with no control callback (only the units' mjcb_act_dyn
    and mjcb_act_bias, which read userdata): the same Python loop and the
    same mj_step, so the difference is the callback's. The callback sets the
    rates at each of RK4's four stages;
    the replay holds each step's last value through the step, so it tracks
    the run closely but not bit for bit (`replay_max_qpos_diff`).
    """
    conditions = paper_grid()
    m = pulley.build_batch(conditions, timestep_s=dt)
    controller = callback.Controller(m, compiled=True)
    excitation = controller._excitation
    ctrl = np.empty((steps, m.nu))
    xfrc = np.empty((steps, m.nbody, 6))
    userdata = np.empty((steps, m.nuserdata))

    def closed_loop(record: bool) -> tuple[float, np.ndarray]:
        d = mujoco.MjData(m)
        controller.bind(d)
        # 2,000 steps of full excitation take the paper's activation past 1 on purpose: a cost, not a run.
        with warnings.catch_warnings(), callback.installed(controller):
            warnings.filterwarnings("ignore", "hillmt_mj: a unit's activation passed")
            start = time.perf_counter()
            for k in range(steps):
                d.ctrl[excitation] = 1.0
                mujoco.mj_step(m, d)
                if record:
                    ctrl[k], xfrc[k], userdata[k] = d.ctrl, d.xfrc_applied, d.userdata
            seconds = time.perf_counter() - start
        return seconds / steps, d.qpos.copy()

    def open_loop() -> tuple[float, np.ndarray]:
        d = mujoco.MjData(m)
        # The units' states are user-dyntype: the replay integrates its recorded rates (userdata)
        # through mjcb_act_dyn alone, what an integrator state would do natively from ctrl.
        with install.open_loop():
            start = time.perf_counter()
            for k in range(steps):
                d.ctrl[:] = ctrl[k]
                d.xfrc_applied[:] = xfrc[k]
                d.userdata[:] = userdata[k]
                mujoco.mj_step(m, d)
            seconds = time.perf_counter() - start
        return seconds / steps, d.qpos.copy()

    _, recorded_qpos = closed_loop(record=True)
    ours, native = [], []
    for _ in range(repeats):  # interleaved; best of each
        ours.append(closed_loop(record=False)[0])
        seconds, replay_qpos = open_loop()
        native.append(seconds)
    return {
        "copies": len(conditions),  # not nu // 3: a unit's actuator count is the model's to change
        "steps": steps,
        "native_us_per_step": 1e6 * min(native),
        "engine_us_per_step": 1e6 * min(ours),
        "engine_over_native": min(ours) / min(native),
        "replay_max_qpos_diff": float(np.max(np.abs(replay_qpos - recorded_qpos))),
        "max_abs_qpos": float(np.max(np.abs(recorded_qpos))),
    }


def scaling(n_jobs: int = 2) -> dict:
    """(3): the 2,000-condition dense grid on one process and on n_jobs."""
    jobs = sweep.grid_jobs(DENSE_GRID)
    dt = timestep.choose([j.params for j in jobs]).timestep_s
    fp = provenance.fingerprint(grid=DENSE_GRID, engine_name="mujoco", timestep_s=dt, n_runs=len(jobs))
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


def _twin_batches() -> list[list]:
    """Two batches of the same size: the paper grid and its 1.1x-mass twin."""
    grid = paper_grid()
    return [grid, [p.replace(mass_kg=1.1 * p.mass_kg) for p in grid]]


def _simulate_batch(conditions, dt) -> float:
    """engine.simulate on one batch (a worker's task); returns the last plate position, a check value."""
    return float(mjstep.simulate(conditions, timestep_s=dt)[-1].load_position_m[-1])


def _step_loop(m, d, exc, n_steps: int, on: int, off: int) -> None:
    """A thread's share: the engine's stepping loop on its own mjData (mj_step releases the GIL)."""
    for k in range(n_steps):
        d.ctrl[exc] = 1.0 if on <= k < off else 0.0
        mujoco.mj_step(m, d)


def threads_vs_processes(dt: float, *, repeats: int = REPEATS, processes: bool = True) -> dict:
    """Item 2: the same two batches in one thread, in two threads, by mujoco.rollout, in two processes.

    The compiled callback holds no GIL, so threads can step two models at
    once in one process: two Python threads each stepping its own mjData,
    and `mujoco.rollout` with one mjData per model (a thread each). The
    processes are today's `--jobs 2` pool (spawned), timed on a warm pool
    (`processes_s`) and with its start-up (`processes_cold_s`, what a sweep
    pays once). Interleaved, best of `repeats`. The final plate positions of
    every way must agree bit for bit. processes=False (`--quick`) leaves the
    pool and rollout out: their fields are None.
    """
    import concurrent.futures
    import multiprocessing

    from mujoco import rollout

    batches = _twin_batches()
    clock = batches[0][0]
    n_steps = round(clock.t_end_s / dt)
    on = round(clock.onset_s / dt)
    off = on + round(clock.duration_s / dt)
    models = [pulley.build_batch(b, timestep_s=dt) for b in batches]
    controller = callback.Controller(models[0], compiled=True, warn_unvalidated=False)
    controller.plan(models[1])
    exc = controller._excitation
    plate = [callback.Controller(m, warn_unvalidated=False).units[-1].plate_qpos for m in models]

    def fresh():
        datas = [mujoco.MjData(m) for m in models]
        for m, d in zip(models, datas, strict=True):
            controller.bind(d, m)
        return datas

    def serial():
        datas = fresh()
        with callback.installed(controller):
            for m, d in zip(models, datas, strict=True):
                _step_loop(m, d, exc, n_steps, on, off)
        return [float(d.qpos[q]) for d, q in zip(datas, plate, strict=True)]

    def threads():
        datas = fresh()
        with callback.installed(controller):
            workers = [
                threading.Thread(target=_step_loop, args=(m, d, exc, n_steps, on, off))
                for m, d in zip(models, datas, strict=True)
            ]
            for w in workers:
                w.start()
            for w in workers:
                w.join()
        return [float(d.qpos[q]) for d, q in zip(datas, plate, strict=True)]

    state0 = np.zeros((2, mujoco.mj_stateSize(models[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    ctrl = np.zeros((2, n_steps, models[0].nu))
    ctrl[:, on:off, exc] = 1.0

    def rolled(n_threads):
        datas = fresh()
        for m, d, s0 in zip(models, datas, state0, strict=True):
            mujoco.mj_getState(m, d, s0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        with callback.installed(controller):
            states, _ = rollout.rollout(models, datas[:n_threads], state0, ctrl)
        # FULLPHYSICS: [time, qpos, ...]
        return [float(states[i, -1, 1 + q]) for i, q in enumerate(plate)]

    context = multiprocessing.get_context("spawn")
    times = {k: [] for k in ("serial_s", "threads_s", "rollout_1_thread_s", "rollout_2_threads_s")}
    times.update(processes_s=[], processes_cold_s=[])
    finals, steps = {}, [dt] * len(batches)
    for _ in range(repeats):
        ways = [("serial_s", serial), ("threads_s", threads)]
        if processes:  # --quick: one thread against two alone
            ways += [("rollout_1_thread_s", lambda: rolled(1)), ("rollout_2_threads_s", lambda: rolled(2))]
        for key, fn in ways:
            finals[key], seconds = _timed(fn)
            times[key].append(seconds)
        if not processes:
            continue
        start = time.perf_counter()
        with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=context) as pool:
            list(pool.map(_ceiling_work, range(2)))  # both workers started and warm
            cold = time.perf_counter() - start
            finals["processes_s"], seconds = _timed(
                lambda pool=pool: list(pool.map(_simulate_batch, batches, steps))
            )
        times["processes_s"].append(seconds)
        times["processes_cold_s"].append(cold + seconds)
    best = {k: min(v) if v else None for k, v in times.items()}
    pooled = best["processes_s"] is not None
    return {
        "conditions_per_batch": len(batches[0]),
        "timestep_s": dt,
        **best,
        "threads_speedup": best["serial_s"] / best["threads_s"],
        "processes_speedup": best["serial_s"] / best["processes_s"] if pooled else None,
        "faster": ("threads" if best["threads_s"] < best["processes_s"] else "processes") if pooled else None,
        "same_results": all(v == finals["serial_s"] for v in finals.values()),
    }
