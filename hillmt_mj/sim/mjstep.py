"""The MuJoCo side: models with units stepped under the Controller, recorded as `States`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hillmt_mj.control.callback import Controller, _as_index, installed
from hillmt_mj.model import files, pulley, readback
from hillmt_mj.params import Params
from hillmt_mj.physics import load
from hillmt_mj.sim.states import States, excitation, steps_in, within_stroke

#: Integration step of the engine (s): see docs/model.md, "Timestep".
DEFAULT_TIMESTEP_S = 1e-4


class SimulationError(RuntimeError):
    """A run whose state went non-finite or that MuJoCo warned about."""


def simulate(
    conditions: list[Params],
    *,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    sample_every: int = 1,
    model_path: str | None = None,
    compiled: bool = True,
    warn_unvalidated: bool = True,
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

    Returns:
        N `States`, sampled every `sample_every * timestep_s` seconds.

    Raises:
        SimulationError: a state became non-finite or MuJoCo raised a warning.
    """
    clock = _shared_clock(conditions)
    n_steps = steps_in(clock.t_end_s, timestep_s, "t_end_s")
    if n_steps % sample_every:
        raise ValueError(f"sample_every={sample_every} does not divide the {n_steps} steps")

    model = pulley.build_batch(list(conditions), path=model_path, timestep_s=timestep_s)
    data = mujoco.MjData(model)
    controller = Controller(model, compiled=compiled, warn_unvalidated=warn_unvalidated)
    controller.bind(data)
    units = controller.units
    hinge_qpos, hinge_dof, hinge_coef = _tendon_joints(model, units)

    qpos, qvel, act = record(model, data, controller, clock=clock, sample_every=sample_every)

    n_samples = n_steps // sample_every + 1
    time_s = np.arange(n_samples) * (sample_every * timestep_s)
    u = excitation(clock, time_s)
    return [
        within_stroke(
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
        for j, (params, unit) in enumerate(zip(conditions, units, strict=True))
    ]


def record(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    controller: Controller,
    *,
    clock: Params,
    sample_every: int = 1,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Step a model under the paper's square-wave excitation on every unit, recording its states.

    Every unit of `controller` gets u = 1 on [onset, onset + duration) of
    `clock`, else 0, held over each step; the run lasts `clock.t_end_s`.

    Args:
        model, data: the model and the data to step (from its current state).
        controller: the model's Controller, installed for the run.
        clock: supplies onset_s, duration_s and t_end_s (s), each a whole
            number of the model's timestep.
        sample_every: record every this many steps.

    Returns:
        qpos, qvel, act: the states at every sample, shapes (n_samples, nq),
        (n_samples, nv), (n_samples, na).

    Raises:
        SimulationError: a state became non-finite or MuJoCo raised a warning.
    """
    dt = model.opt.timestep
    n_steps = steps_in(clock.t_end_s, dt, "t_end_s")
    on = steps_in(clock.onset_s, dt, "onset_s")
    off = on + steps_in(clock.duration_s, dt, "duration_s")
    n_samples = n_steps // sample_every + 1
    qpos = np.empty((n_samples, model.nq))
    qvel = np.empty((n_samples, model.nv))
    act = np.empty((n_samples, model.na))
    # Read from the model itself, not through controller.plan(model): that
    # would register a model the compiled controller was never shown.
    if model is controller.model:
        exc = controller._excitation
    else:
        exc = _as_index(np.array([u.excitation for u in readback.find_units(model)], dtype=int))
    with installed(controller, data):
        for k in range(n_steps + 1):
            if k % sample_every == 0:
                i = k // sample_every
                qpos[i], qvel[i], act[i] = data.qpos, data.qvel, data.act
            if k == n_steps:
                break
            data.ctrl[exc] = 1.0 if on <= k < off else 0.0
            mujoco.mj_step(model, data)
    _check(data, qpos, qvel, act)
    return qpos, qvel, act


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
