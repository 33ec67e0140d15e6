"""(9): a 1,000-condition sweep as a whole process against MuJoCo's open-loop stepping floor.

The floor is what MuJoCo alone costs for the same conditions: the sweep's
own batches (`execute.DEFAULT_BATCH_SIZE` copies) at the sweep's own
timestep, each stepped by `mujoco.rollout` with no callback, replaying the
ctrl and xfrc_applied that the engine wrote at every step of its own run.
Everything above it in the sweep (imports, building the batches, the
Controller, traces, metrics, parts and the table) is the sweep's overhead.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

import mujoco
import numpy as np

from hillmt_mj.control import callback, install
from hillmt_mj.control import schedule as schedule_lib
from hillmt_mj.model import pulley
from hillmt_mj.sim.states import steps_in
from hillmt_mj.studies.bench.timing import REPEATS, _timed
from hillmt_mj.sweeps import execute, sweep, timestep

#: A held-out grid within the paper's ranges, on none of its points: 10 x 10 x 10.
HELD_OUT_GRID = {
    "mass_kg": [float(v) for v in np.geomspace(4e-4, 2.5e-2, 10)],
    "beta_kg_per_m": [float(v) for v in np.geomspace(4e-4, 2.0, 10)],
    "ema": [0.03, 0.035, 0.04, 0.045, 0.05, 0.06, 0.07, 0.08, 0.09, 0.095],
}
#: --quick's grid: 2 x 2 x 2, that it runs.
QUICK_GRID = {name: [values[0], values[-1]] for name, values in HELD_OUT_GRID.items()}
#: The target (issue 21): the sweep at most this many times its stepping floor.
TARGET_OVER_FLOOR = 1.3


def _grid_toml(grid: dict, path: str) -> None:
    lines = ["[grid]"] + [f"{name} = [{', '.join(repr(v) for v in values)}]" for name, values in grid.items()]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


#: What the floor replays each step: the excitations, the drag, and the units' rates and forces.
REPLAYED = (
    mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_XFRC_APPLIED | mujoco.mjtState.mjSTATE_USERDATA
)


def _replayed(batch, dt: float) -> tuple[mujoco.MjModel, np.ndarray, np.ndarray, int]:
    """A batch's model, its initial state, and the REPLAYED state of the engine's run, step by step."""
    conditions = [j.params for j in batch]
    clock = conditions[0]
    model = pulley.build_batch(conditions, timestep_s=dt)
    burst = schedule_lib.Bursts(clock.onset_s, clock.duration_s)
    prefixes = [pulley.batch_prefix(i) for i in range(len(conditions))]
    controller = callback.Controller(model, excitation=dict.fromkeys(prefixes, burst), warn_unvalidated=False)
    n_steps = steps_in(clock.t_end_s, dt, "t_end_s")
    data = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    control = np.empty((n_steps, mujoco.mj_stateSize(model, REPLAYED)))
    with callback.installed(controller, data):
        for k in range(n_steps):
            mujoco.mj_step(model, data)
            mujoco.mj_getState(model, data, control[k], REPLAYED)
    return model, state0, control, n_steps


def _floor_s(jobs, dt: float, repeats: int) -> float:
    """MuJoCo's open-loop stepping of the sweep's batches (s): the best of `repeats` per batch, summed."""
    from mujoco import rollout

    with rollout.Rollout(nthread=0) as roller:
        return sum(
            _open_loop_s(roller, batch, dt, repeats)
            for batch in execute.batches(jobs, execute.DEFAULT_BATCH_SIZE)
        )


def _open_loop_s(roller, batch, dt: float, repeats: int) -> float:
    """One batch replayed open loop by `roller`, no control callback: the best of `repeats` (s)."""
    model, state0, control, n_steps = _replayed(batch, dt)
    data = mujoco.MjData(model)
    out = np.empty((1, n_steps, state0.size))

    def replay():
        # The units' states are user-dyntype: mjcb_act_dyn alone integrates the recorded rates
        # (in userdata), as an integrator state would natively integrate them from ctrl.
        with install.open_loop():
            roller.rollout(model, data, state0[None], control[None], control_spec=REPLAYED, state=out)

    return min(_timed(replay)[1] for _ in range(repeats))


def sweep_over_floor(*, quick: bool = False, repeats: int = REPEATS) -> dict:
    """(9): `hillmt sweep --jobs 1` on the held-out grid, whole process, timestep cached, against the floor.

    The timestep is chosen first in this process, which fills the
    benchmark's own cache (`processes._own_cache`), so the timed processes
    find it cached. Each is timed best of `repeats`; the floor in this
    process, best of `repeats` per batch.
    """
    grid = QUICK_GRID if quick else HELD_OUT_GRID
    repeats = 1 if quick else repeats
    jobs = sweep.grid_jobs(grid)
    dt = timestep.choose([j.params for j in jobs]).timestep_s
    cmd = [sys.executable, "-m", "hillmt_mj.cli", "sweep", "--jobs", "1", "--no-progress"]
    sweep_s = []
    with tempfile.TemporaryDirectory() as tmp:
        grid_file = os.path.join(tmp, "held_out.toml")
        _grid_toml(grid, grid_file)
        for i in range(repeats):
            out = os.path.join(tmp, f"sweep{i}")
            run = [*cmd, "--grid", grid_file, "--out", out]
            _, seconds = _timed(lambda run=run: subprocess.run(run, check=True, stdout=subprocess.DEVNULL))
            sweep_s.append(seconds)
    floor_s = _floor_s(jobs, dt, repeats)
    return {
        "conditions": len(jobs),
        "timestep_s": dt,
        "batch_size": execute.DEFAULT_BATCH_SIZE,
        "repeats": repeats,
        "sweep_process_s": sorted(sweep_s),
        "floor_s": floor_s,
        "sweep_over_floor": min(sweep_s) / floor_s,
    }
