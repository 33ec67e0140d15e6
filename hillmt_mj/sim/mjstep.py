"""The MuJoCo side: models with units stepped under the Controller, recorded as `States`."""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator

import mujoco
import numpy as np

from hillmt_mj.control import schedule as schedule_lib
from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.control.plan import _as_index
from hillmt_mj.model import files, pulley, readback
from hillmt_mj.params import Params
from hillmt_mj.physics import load
from hillmt_mj.sim import unit_state as unit_state_lib
from hillmt_mj.sim.states import States, excitation, steps_in, within_run

#: Integration step of the engine (s): see docs/model.md, "Timestep".
DEFAULT_TIMESTEP_S = 1e-4


class SimulationError(RuntimeError):
    """A run whose state went non-finite or that MuJoCo warned about."""


@contextlib.contextmanager
def counted_warnings() -> Iterator[list[str]]:
    """MuJoCo's own warnings in the block, collected into the list it yields rather than printed.

    MuJoCo prints each warning on stderr itself ("WARNING: Nan, Inf or huge
    value in QACC ..."); a step that fails is a finding here, told once
    (`timestep.choose`). The handler before the block comes back after it.
    """
    seen: list[str] = []
    before = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(seen.append)
    try:
        yield seen
    finally:
        mujoco.set_mju_user_warning(before)


def simulate(
    conditions: list[Params],
    *,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    sample_every: int = 1,
    model_path: str | None = None,
    compiled: bool = True,
    warn_unvalidated: bool = True,
    reuse_model: bool = False,
    unit_step: str = "auto",
) -> list[States]:
    """Run conditions side by side in one batched model.

    The conditions must share their excitation timing and end time, so that
    one clock serves the batch; their other parameters are free.

    Args:
        conditions: the N conditions to run.
        timestep_s: integration step (s); onset, duration and end time must be
            whole numbers of it.
        sample_every: record every this many steps.
        model_path: the MJCF each copy is built from; default: the package's.
        compiled: drive it with the compiled callback (a native function
            pointer); False: the numpy one. Their states are bit-identical.
        warn_unvalidated: warn where the step lies outside the validated
            range; False where the caller checks the step itself against the
            reference (the automatic timestep, and the sweeps that use it).
        reuse_model: write the conditions into a batch of the same size
            attached earlier in this process (`pulley.build_batch(reuse=True)`):
            the same model and states, without attaching N copies again.
        unit_step: how the units advance over a step (`Controller(unit_step=...)`).

    Returns:
        N `States`, sampled every `sample_every * timestep_s` seconds.

    Raises:
        SimulationError: a state became non-finite or MuJoCo raised a warning.
    """
    return list(
        each(
            conditions,
            timestep_s=timestep_s,
            sample_every=sample_every,
            model_path=model_path,
            compiled=compiled,
            warn_unvalidated=warn_unvalidated,
            reuse_model=reuse_model,
            unit_step=unit_step,
        )
    )


def each(
    conditions: list[Params],
    *,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    sample_every: int = 1,
    model_path: str | None = None,
    compiled: bool = True,
    warn_unvalidated: bool = True,
    reuse_model: bool = False,
    unit_step: str = "auto",
):
    """`simulate`, its States made one at a time as they are asked for: the same States.

    The batch runs in the call; the iterator then copies each condition's
    columns out of the recording when it is reached, so a caller that drops
    each States holds the recording and one run's States, not all N
    (a sweep's batch: `sweeps.batch`). A failure of the run raises in the call.
    """
    clock = _shared_clock(conditions)
    n_steps = steps_in(clock.t_end_s, timestep_s, "t_end_s")
    # The burst's edges must fall on steps, as the reference's do on its samples.
    steps_in(clock.onset_s, timestep_s, "onset_s")
    steps_in(clock.duration_s, timestep_s, "duration_s")
    if n_steps % sample_every:
        raise ValueError(f"sample_every={sample_every} does not divide the {n_steps} steps")

    model = pulley.build_batch(list(conditions), path=model_path, timestep_s=timestep_s, reuse=reuse_model)
    data = mujoco.MjData(model)
    # The paper's burst on every copy, run by the Controller itself: no Python per step but the sampling.
    burst = schedule_lib.Bursts(clock.onset_s, clock.duration_s)
    prefixes = [pulley.batch_prefix(i) for i in range(len(conditions))]
    controller = Controller(
        model,
        excitation=dict.fromkeys(prefixes, burst),
        compiled=compiled,
        warn_unvalidated=warn_unvalidated,
        unit_step=unit_step,
    )
    units = controller.units
    hinge_qpos, hinge_dof, hinge_coef = _tendon_joints(model, units)

    recording = record(model, data, controller, t_end_s=clock.t_end_s, sample_every=sample_every)
    del data, controller  # the run is over: only its recording is held while the States are made
    return _states_of(
        conditions, units, recording, clock, sample_every, timestep_s, hinge_qpos, hinge_dof, hinge_coef
    )


def _states_of(
    conditions, units, recording, clock, sample_every, timestep_s, hinge_qpos, hinge_dof, hinge_coef
):
    """Each condition's States, made from the recording as the caller asks for them."""
    qpos, qvel, act = recording
    n_samples = steps_in(clock.t_end_s, timestep_s, "t_end_s") // sample_every + 1
    time_s = np.arange(n_samples) * (sample_every * timestep_s)
    u = excitation(clock, time_s)
    for j, (params, unit) in enumerate(zip(conditions, units, strict=True)):
        yield within_run(
            States(
                params=params,
                time_s=time_s,
                excitation=u,
                activation=act[:, unit.activation_adr].copy(),
                ce_length_m=act[:, unit.ce_adr].copy(),
                ce_work_J=act[:, unit.work_adr].copy(),
                mt_length_m=_mt_length(params, hinge_coef[j], qpos[:, hinge_qpos[j]]),
                mt_velocity_m_per_s=_mt_velocity(
                    params, hinge_coef[j], qpos[:, hinge_qpos[j]], qvel[:, hinge_dof[j]]
                ),
                load_position_m=qpos[:, unit.plate_qpos].copy(),
                load_velocity_m_per_s=qvel[:, unit.plate_dof].copy(),
                engine="mujoco",
                timestep_s=timestep_s,
            )
        )


class Recording(tuple):
    """What `record` returns: the tuple (qpos, qvel, act), with every unit's state besides.

    Unpacks as before, ``qpos, qvel, act = record(...)``; shapes (n_samples,
    nq), (n_samples, nv), (n_samples, na).

    Attributes:
        time_s: the sample times (s), shape (n_samples,).
        excitation: each unit's excitation over the step that starts at each
            sample (1), shape (n_samples, n_units).
        units: the units recorded, in the Controller's order.
    """

    def __new__(cls, qpos, qvel, act, *, model, units, time_s, excitation):
        out = super().__new__(cls, (qpos, qvel, act))
        out.model, out.units, out.time_s, out.excitation = model, units, time_s, excitation
        return out

    def unit_states(self) -> dict[str, dict[str, np.ndarray]]:
        """Unit prefix -> `UnitState`'s fields as arrays over the samples (SI units, see `UnitState`)."""
        qpos, qvel, act = self
        return {
            unit.prefix: unit_state_lib.state_fields(
                self.model, unit, qpos=qpos, qvel=qvel, act=act, excitation=self.excitation[:, j]
            )
            for j, unit in enumerate(self.units)
        }

    def frame(self):
        """The units' states as a pandas DataFrame: rows the samples (time_s), columns (unit, field)."""
        import pandas as pd

        columns = {
            (prefix, field): values
            for prefix, fields in self.unit_states().items()
            for field, values in fields.items()
        }
        frame = pd.DataFrame(columns, index=pd.Index(self.time_s, name="time_s"))
        frame.columns = pd.MultiIndex.from_tuples(frame.columns, names=["unit", "field"])
        return frame


def record(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    controller: Controller,
    *,
    clock: Params | None = None,
    t_end_s: float | None = None,
    sample_every: int = 1,
) -> Recording:
    """Step a model under its Controller from data's current state, recording its states.

    A unit with an excitation schedule (``Controller(excitation=...)``) runs
    it. With `clock`, every other unit gets the paper's square wave: u = 1 on
    [onset, onset + duration) of `clock`, else 0, held over each step.
    Without, the other units keep the ctrl you set.

    Args:
        model, data: the model and the data to step (from its current state).
        controller: the model's Controller, installed for the run.
        clock: supplies onset_s, duration_s and t_end_s (s), each a whole
            number of the model's timestep.
        t_end_s: how long to run (s), a whole number of steps; default clock's.
        sample_every: record every this many steps.

    Returns:
        A `Recording`: qpos, qvel, act at every sample, and every unit's state.

    Raises:
        ValueError: no duration given, or a time is not a whole number of steps.
        SimulationError: a state became non-finite or MuJoCo raised a warning.
    """
    if not isinstance(controller, Controller):
        raise ValueError(
            f"record needs the model's hillmt_mj.Controller, got {controller!r}: stepped without one,"
            " the units would not move"
        )
    dt = model.opt.timestep
    if t_end_s is None:
        if clock is None:
            raise ValueError("record needs t_end_s or a clock")
        t_end_s = clock.t_end_s
    n_steps = steps_in(t_end_s, dt, "t_end_s")
    n_samples = n_steps // sample_every + 1
    # Read from the model itself, not through controller.plan(model): that
    # would register a model the compiled controller was never shown.
    units = controller.units if model is controller.model else readback.find_units(model)
    scheduled = controller.schedules
    driven = [u for u in units if u.prefix not in scheduled] if clock is not None else []
    exc = _as_index(np.array([u.actuator for u in driven], dtype=int))
    on = off = 0
    if driven:
        on = steps_in(clock.onset_s, dt, "onset_s")
        off = on + steps_in(clock.duration_s, dt, "duration_s")
    held = np.empty((n_samples, len(units)))
    if driven:
        qpos, qvel, act = (np.empty((n_samples, k)) for k in (model.nq, model.nv, model.na))
        times = np.empty(n_samples)
        with installed(controller, data):
            out = (qpos, qvel, act, times, held)
            _step_in_python(model, data, out, units, exc, on, off, n_steps, sample_every)
    else:
        # Every unit's excitation runs inside the callback: MuJoCo steps the whole run, no Python per step.
        with installed(controller, data):
            qpos, qvel, act, times = _roll_out(model, data, n_steps, sample_every)
        held[:] = data.ctrl[[u.actuator for u in units]]
    _check(data, qpos, qvel, act)
    columns = {}
    for j, unit in enumerate(units):
        if unit.prefix in scheduled:
            # The schedule as the callback evaluates it at each step's start time, once per schedule.
            schedule = scheduled[unit.prefix]
            if schedule not in columns:
                columns[schedule] = schedule_lib.values(schedule, times, timestep_s=dt)
            held[:, j] = columns[schedule]
    return Recording(qpos, qvel, act, model=model, units=units, time_s=times, excitation=held)


def _step_in_python(model, data, out, units, exc, on, off, n_steps: int, sample_every: int) -> None:
    """Step with mj_step, setting the driven units' square wave before each step; sample into `out`."""
    qpos, qvel, act, times, held = out
    for k in range(n_steps + 1):
        data.ctrl[exc] = 1.0 if on <= k < off else 0.0
        if k % sample_every == 0:
            i = k // sample_every
            qpos[i], qvel[i], act[i] = data.qpos, data.qvel, data.act
            times[i] = data.time
            held[i] = data.ctrl[[u.actuator for u in units]]
        if k == n_steps:
            break
        mujoco.mj_step(model, data)


#: Steps per `mujoco.rollout` call: bounds the state buffer (ROLLOUT_CHUNK x nstate floats).
ROLLOUT_CHUNK = 1200

# Per thread: the lock `taking_turns` holds for it, let go while rollout steps.
_turns = threading.local()


@contextlib.contextmanager
def taking_turns(lock: threading.Lock):
    """Hold `lock` for the block, except while `record` steps the model through `mujoco.rollout`.

    Threads of one sweep that each run their batches inside it take turns
    at the Python of a batch (building, the Controller, traces, metrics)
    and step at once: rollout and the compiled callback hold no GIL. Two
    threads in Python at once would each wait up to the interpreter's switch
    interval (5 ms) for the GIL after every short call that lets it go
    (numba's nogil kernels, MuJoCo's functions), which made a batch's traces
    and metrics 100 times slower beside a busy thread here
    (docs/performance.md, "Threads against processes").
    """
    with lock:
        _turns.lock = lock
        try:
            yield
        finally:
            _turns.lock = None


@contextlib.contextmanager
def _stepping():
    """Let go of this thread's `taking_turns` lock, if any, for the block."""
    lock = getattr(_turns, "lock", None)
    if lock is None:
        yield
        return
    lock.release()
    try:
        yield
    finally:
        lock.acquire()


def _roll_out(model, data, n_steps: int, sample_every: int):
    """Step n_steps with `mujoco.rollout` from data's state; data ends at the last state.

    The same mj_step on the same mjData as a Python loop, its state carried
    between chunks in data itself (warm start included), so the states are
    the loop's bit for bit (tests/test_scale.py).

    Returns:
        qpos, qvel, act and time at every sample: with sample_every 1,
        views of the one state buffer rollout wrote (no copy); else copied
        out of a chunk-sized buffer.
    """
    from mujoco import rollout

    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    nstate = mujoco.mj_stateSize(model, spec)
    # FULLPHYSICS is [time, qpos, qvel, act, ...]: the columns of each.
    q0, v0, a0 = 1, 1 + model.nq, 1 + model.nq + model.nv
    a1 = a0 + model.na
    columns = ((q0, v0), (v0, a0), (a0, a1), (0, 1))
    every = sample_every == 1
    chunk = max(sample_every, ROLLOUT_CHUNK // sample_every * sample_every)
    whole = np.empty((n_steps + 1 if every else 1 + min(chunk, n_steps), nstate))
    mujoco.mj_getState(model, data, whole[0], spec)
    n_samples = n_steps // sample_every + 1
    if every:
        out = whole[:, q0:v0], whole[:, v0:a0], whole[:, a0:a1], whole[:, 0]
    else:
        out = tuple(np.empty((n_samples, hi - lo)) for lo, hi in columns[:3]) + (np.empty(n_samples),)
        for array, (lo, hi) in zip(out, columns, strict=True):
            array[0] = whole[0, lo:hi].reshape(array[0].shape)
    state0 = np.empty(nstate)
    with rollout.Rollout(nthread=0) as roller:
        done = 0
        while done < n_steps:
            n = min(chunk, n_steps - done)
            mujoco.mj_getState(model, data, state0, spec)
            # Row r of `states` is the state after step done + r + 1.
            states = whole[1 + done : 1 + done + n] if every else whole[1 : 1 + n]
            warm = data.qacc_warmstart[None].copy()
            with _stepping():
                roller.rollout(model, data, state0[None], nstep=n, state=states[None], initial_warmstart=warm)
            if not every:
                # Keep the rows on a sample.
                first = (-(done + 1)) % sample_every
                picked = states[first::sample_every]
                start = (done + 1 + first) // sample_every
                rows = slice(start, start + len(picked))
                for array, (lo, hi) in zip(out, columns, strict=True):
                    array[rows] = picked[:, lo:hi].reshape(array[rows].shape)
            done += n
    return out


def _shared_clock(conditions: list[Params]) -> Params:
    if not conditions:
        raise ValueError("simulate needs at least one condition")
    first = conditions[0]
    for p in conditions[1:]:
        if (p.onset_s, p.duration_s, p.t_end_s) != (first.onset_s, first.duration_s, first.t_end_s):
            raise ValueError("conditions in one batch must share onset_s, duration_s and t_end_s")
    return first


def _tendon_joints(model: mujoco.MjModel, units) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """qpos address, dof address and coefficient of each unit's MT tendon joint.

    The MT length is recorded from the joint rather than mjData.ten_length,
    which after an RK4 step holds the last stage's value, not the new state's.
    A crank's spatial tendon (dynamic EMA) gives its pulley's hinge, and a
    coefficient NaN: its length is `load`'s closed form of the angle.
    """
    adr, dof, coef = [], [], []
    for unit in units:
        if unit.params is not None and unit.params.dynamic_ema:
            joint = model.joint(unit.prefix + files.PREFIX + "pulley_hinge").id
            adr.append(model.jnt_qposadr[joint])
            dof.append(model.jnt_dofadr[joint])
            coef.append(np.nan)
            continue
        wrap = model.tendon_adr[unit.tendon]
        if model.tendon_num[unit.tendon] != 1 or model.wrap_type[wrap] != mujoco.mjtWrap.mjWRAP_JOINT:
            raise files.ModelError(f"unit {unit.prefix!r}: the MT tendon must span one joint")
        joint = model.wrap_objid[wrap]
        adr.append(model.jnt_qposadr[joint])
        dof.append(model.jnt_dofadr[joint])
        coef.append(model.wrap_prm[wrap])
    return np.array(adr, dtype=int), np.array(dof, dtype=int), np.array(coef, dtype=float)


def _mt_length(params: Params, coef: float, angle_rad: np.ndarray) -> np.ndarray:
    """MT length change (m) from the pulley angle: coef * angle, or the crank's L(phi0 - angle) - L(phi0)."""
    if not params.dynamic_ema:
        return coef * angle_rad
    return load.mt_length_change(params.out_lever_m * angle_rad, params)


def _mt_velocity(
    params: Params, coef: float, angle_rad: np.ndarray, rate_rad_per_s: np.ndarray
) -> np.ndarray:
    """MT velocity (m/s): coef * rate, or the crank's -h(phi) * rate."""
    if not params.dynamic_ema:
        return coef * rate_rad_per_s
    return -load.ema_at(params.out_lever_m * angle_rad, params) * params.out_lever_m * rate_rad_per_s


def _check(data: mujoco.MjData, *arrays: np.ndarray) -> None:
    warnings = {
        mujoco.mjtWarning(i).name: int(data.warning[i].number)
        for i in range(len(data.warning))
        if data.warning[i].number
    }
    if warnings:
        raise SimulationError(f"MuJoCo warned: {warnings}")
    for a in arrays:
        if not np.all(np.isfinite(a)):
            raise SimulationError("a state became NaN or infinite")
