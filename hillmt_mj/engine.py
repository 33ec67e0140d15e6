"""The MuJoCo engine: the MJCF model stepped headless under a control callback.

The callback injects what MuJoCo has no native element for: the activation
law (Eq. 7), the massless CE's force-velocity law (Eq. 8) and the fluid drag
(Eq. 2). It is stateless: every state lives in mjData (qpos, qvel, act, and
the excitation in ctrl), so `mj_getState`/`mj_setState` capture a whole run.
It acts on every muscle-tendon unit of the model it was built for, all at
once with numpy, and on no other model.
"""

from __future__ import annotations

import contextlib

import mujoco
import numpy as np

from hillmt_mj import model as model_lib
from hillmt_mj import muscle
from hillmt_mj.params import Params
from hillmt_mj.states import States, excitation, steps_in

#: Integration step of the engine (s): see docs/model.md, "Timestep".
DEFAULT_TIMESTEP_S = 1e-4


class Controller:
    """The `mjcb_control` callback for the units of one compiled model.

    Args:
        model: a compiled model holding one or more muscle-tendon units.
    """

    def __init__(self, model: mujoco.MjModel):
        units = model_lib.find_units(model)
        self.model = model
        self.units = units

        def ids(field):
            return np.array([getattr(u, field) for u in units], dtype=int)

        def values(field):
            return np.array([getattr(u.params, field) for u in units], dtype=float)

        # Copies attached in order sit at regular strides: slices are views,
        # far cheaper than fancy indexing at four calls per step.
        self._excitation = _as_index(ids("excitation"))
        self._activation = _as_index(ids("activation"))
        self._ce = _as_index(ids("ce"))
        self._activation_adr = _as_index(ids("activation_adr"))
        self._ce_adr = _as_index(ids("ce_adr"))
        self._plate_body = _as_index(ids("plate_body"))
        self._plate_dof = _as_index(ids("plate_dof"))
        self._f_max = values("f_max_N")
        self._v_max = values("v_max_m_per_s")
        self._k = values("stiffness_N_per_m")
        self._a = values("act_a_s")
        self._b = values("act_b")
        self._beta = values("beta_kg_per_m")

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if m is not self.model or not self.units:
            return
        act = d.act[self._activation_adr]
        # The CE actuator's length is the MT tendon's length change (gear 1).
        stretch = d.actuator_length[self._ce] - d.act[self._ce_adr]
        force = muscle.see_force(stretch, stiffness_N_per_m=self._k)
        d.ctrl[self._activation] = muscle.activation_rate(d.ctrl[self._excitation], act, a=self._a, b=self._b)
        d.ctrl[self._ce] = -muscle.ce_shortening_velocity(
            force, act, f_max_N=self._f_max, v_max_m_per_s=self._v_max
        )
        d.xfrc_applied[self._plate_body, 0] = muscle.drag_force(
            d.qvel[self._plate_dof], beta_kg_per_m=self._beta
        )


def _as_index(ids: np.ndarray) -> slice | np.ndarray:
    """A slice when ids form an arithmetic progression, else the ids."""
    if ids.size == 1:
        return slice(int(ids[0]), int(ids[0]) + 1)
    step = int(ids[1] - ids[0])
    if step > 0 and np.all(np.diff(ids) == step):
        return slice(int(ids[0]), int(ids[-1]) + 1, step)
    return ids


@contextlib.contextmanager
def installed(callback):
    """Install `callback` as mjcb_control for a block; restore the old one after.

    The previous callback comes back even when the block raises.
    """
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(callback)
    try:
        yield callback
    finally:
        mujoco.set_mjcb_control(previous)


class SimulationError(RuntimeError):
    """A run whose state went non-finite or that MuJoCo warned about."""


def simulate(
    conditions: list[Params],
    *,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    sample_every: int = 1,
    model_path: str | None = None,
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

    Returns:
        N `States`, sampled every `sample_every * timestep_s` seconds.

    Raises:
        SimulationError: a state became non-finite or MuJoCo raised a warning.
    """
    clock = _shared_clock(conditions)
    n_steps = steps_in(clock.t_end_s, timestep_s, "t_end_s")
    on = steps_in(clock.onset_s, timestep_s, "onset_s")
    off = on + steps_in(clock.duration_s, timestep_s, "duration_s")
    if n_steps % sample_every:
        raise ValueError(f"sample_every={sample_every} does not divide the {n_steps} steps")

    model = model_lib.build_batch(list(conditions), path=model_path, timestep_s=timestep_s)
    data = mujoco.MjData(model)
    controller = Controller(model)
    units = controller.units
    hinge_qpos, hinge_dof, hinge_coef = _tendon_joints(model, units)

    n_samples = n_steps // sample_every + 1
    qpos = np.empty((n_samples, model.nq))
    qvel = np.empty((n_samples, model.nv))
    act = np.empty((n_samples, model.na))
    exc = controller._excitation
    with installed(controller):
        for k in range(n_steps + 1):
            if k % sample_every == 0:
                i = k // sample_every
                qpos[i], qvel[i], act[i] = data.qpos, data.qvel, data.act
            if k == n_steps:
                break
            data.ctrl[exc] = 1.0 if on <= k < off else 0.0
            mujoco.mj_step(model, data)
        _check(data, qpos, qvel, act)

    time_s = np.arange(n_samples) * (sample_every * timestep_s)
    u = excitation(clock, time_s)
    return [
        States(
            params=params,
            time_s=time_s,
            excitation=u,
            activation=act[:, unit.activation_adr].copy(),
            ce_length_m=act[:, unit.ce_adr].copy(),
            mt_length_m=hinge_coef[j] * qpos[:, hinge_qpos[j]],
            mt_velocity_m_per_s=hinge_coef[j] * qvel[:, hinge_dof[j]],
            load_position_m=qpos[:, unit.plate_qpos].copy(),
            load_velocity_m_per_s=qvel[:, unit.plate_dof].copy(),
            engine="mujoco",
            timestep_s=timestep_s,
        )
        for j, (params, unit) in enumerate(zip(conditions, units, strict=True))
    ]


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
    """
    adr, dof, coef = [], [], []
    for unit in units:
        wrap = model.tendon_adr[unit.tendon]
        if model.tendon_num[unit.tendon] != 1 or model.wrap_type[wrap] != mujoco.mjtWrap.mjWRAP_JOINT:
            raise model_lib.ModelError(f"unit {unit.prefix!r}: the MT tendon must span one joint")
        joint = model.wrap_objid[wrap]
        adr.append(model.jnt_qposadr[joint])
        dof.append(model.jnt_dofadr[joint])
        coef.append(model.wrap_prm[wrap])
    return np.array(adr, dtype=int), np.array(dof, dtype=int), np.array(coef, dtype=float)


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
