"""A unit's state by name: `unit_state(model, data, prefix)`, and `set_unit_state` to start one.

Read from the state MuJoCo integrates (qpos, qvel, act and the excitation's
ctrl), never from the stage values an RK4 step leaves in actuator_length or
ten_length, and through the same laws the Controller applies: what the unit
is doing at this instant, consistent with the next step.

Sign conventions are the paper's (Fig. 2, `traces`): the CE velocity is
positive when shortening; MT and CE powers are positive when the element
delivers work (shortening under tension), the SEE's during recoil.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hillmt_mj.model import readback
from hillmt_mj.model.files import ModelError
from hillmt_mj.physics import degroote, load, muscle, unit_law


@dataclasses.dataclass(frozen=True)
class UnitState:
    """One muscle-tendon unit at one instant.

    Attributes:
        excitation: neural excitation u (1), within its ctrlrange.
        activation: CE activation (1); the paper's law settles at u/b = 1.6.
        ce_length_m: CE length L_CE = lambda0 L_opt + Delta L_CE (m).
        ce_velocity_m_per_s: CE shortening velocity (m/s), positive when shortening.
        force_N: MT force, the SEE's tension (N), >= 0.
        see_stretch_m: SEE stretch L_MT - rest - Delta L_CE (m); < 0 when slack.
        mt_length_m: the MT tendon's length (m), as MuJoCo measures it; its
            rest length at the reference pose is that less `see_stretch_m`
            less Delta L_CE.
        mt_power_W: F times the MT shortening velocity (W).
        ce_power_W: F times the CE shortening velocity (W).
        see_power_W: the SEE's, MT less CE power (W); positive during recoil.
    """

    excitation: float
    activation: float
    ce_length_m: float
    ce_velocity_m_per_s: float
    force_N: float
    see_stretch_m: float
    mt_length_m: float
    mt_power_W: float
    ce_power_W: float
    see_power_W: float


def find_unit(model: mujoco.MjModel, prefix: str) -> readback.Unit:
    """The unit of `model` attached under `prefix`.

    Raises:
        ModelError: the model has no unit with that prefix.
    """
    units = readback.find_units(model)
    for unit in units:
        if unit.prefix == prefix:
            return unit
    raise ModelError(
        f"the model has no muscle-tendon unit {prefix!r} (its units: {[u.prefix for u in units]})"
    )


def mt_kinematics(model: mujoco.MjModel, unit: readback.Unit, qpos, qvel) -> tuple:
    """The unit's MT length (m) and lengthening velocity (m/s) from qpos and qvel (any leading shape)."""
    qpos, qvel = np.asarray(qpos), np.asarray(qvel)
    if unit.params is not None and unit.params.dynamic_ema:
        p = unit.params
        joint = model.joint(unit.prefix + readback.PREFIX + "pulley_hinge")
        angle, rate = qpos[..., joint.qposadr[0]], qvel[..., joint.dofadr[0]]
        change = load.mt_length_change(p.out_lever_m * angle, p)
        return unit.mt_rest_length_m + change, -load.ema_at(p.out_lever_m * angle, p) * p.out_lever_m * rate
    start, n = model.tendon_adr[unit.tendon], model.tendon_num[unit.tendon]
    if any(model.wrap_type[w] != mujoco.mjtWrap.mjWRAP_JOINT for w in range(start, start + n)):
        return _spatial_kinematics(model, unit.tendon, qpos, qvel)
    length = np.zeros(qpos.shape[:-1])
    velocity = np.zeros(qvel.shape[:-1])
    for w in range(start, start + n):
        joint = model.wrap_objid[w]
        length = length + model.wrap_prm[w] * qpos[..., model.jnt_qposadr[joint]]
        velocity = velocity + model.wrap_prm[w] * qvel[..., model.jnt_dofadr[joint]]
    return length, velocity


def _spatial_kinematics(model: mujoco.MjModel, tendon: int, qpos, qvel) -> tuple:
    """A spatial tendon's length (m) and lengthening velocity (m/s), MuJoCo's own, at each qpos and qvel.

    MuJoCo's tendon pass on a scratch mjData (kinematics, then the tendon and
    its Jacobian): the length and dL/dt = J qvel that a step starting there sees.
    """
    d = mujoco.MjData(model)
    flat_q = qpos.reshape(-1, model.nq)
    flat_v = qvel.reshape(-1, model.nv)
    length = np.empty(flat_q.shape[0])
    velocity = np.empty(flat_q.shape[0])
    for k in range(flat_q.shape[0]):
        d.qpos[:] = flat_q[k]
        mujoco.mj_kinematics(model, d)
        mujoco.mj_comPos(model, d)
        mujoco.mj_tendon(model, d)
        length[k] = d.ten_length[tendon]
        velocity[k] = tendon_moment_arms(model, d, tendon) @ flat_v[k]
    return length.reshape(qpos.shape[:-1]), velocity.reshape(qvel.shape[:-1])


def tendon_moment_arms(model: mujoco.MjModel, data: mujoco.MjData, tendon: int) -> np.ndarray:
    """A tendon's row of MuJoCo's tendon Jacobian, dL/dq (m per dof unit), dense, shape (nv,).

    MuJoCo 4 holds ten_J sparse (the model's ten_J_rowadr, _rownnz, _colind).
    """
    row = np.zeros(model.nv)
    adr, nnz = model.ten_J_rowadr[tendon], model.ten_J_rownnz[tendon]
    row[model.ten_J_colind[adr : adr + nnz]] = data.ten_J[adr : adr + nnz]
    return row


def states_of(
    model, unit, *, excitation, activation, ce_change_m, ce_work_J, mt_length_m, mt_velocity_m_per_s
):
    """`UnitState` fields as arrays of any shape, by the Controller's laws."""
    m = unit.muscle
    lo, hi = (
        model.actuator_ctrlrange[unit.excitation]
        if model.actuator_ctrllimited[unit.excitation]
        else (-np.inf, np.inf)
    )
    u = np.minimum(np.maximum(excitation, lo), hi)
    if m.law == "degroote2016":
        return _degroote_states(unit, u, activation, ce_change_m, mt_length_m, mt_velocity_m_per_s)
    stretch = mt_length_m - unit.mt_rest_length_m - ce_change_m
    force = muscle.see_force(stretch, stiffness_N_per_m=m.stiffness_N_per_m)
    scale = muscle.capacity_scale(
        ce_change_m, ce_work_J, **{f: getattr(m, f) for f in muscle.EXTENSION_FIELDS}
    )
    shortening = muscle.ce_shortening_velocity(
        force, activation, f_max_N=m.f_max_N, v_max_m_per_s=m.v_max_m_per_s, capacity_scale=scale
    )
    mt_power = force * -mt_velocity_m_per_s
    ce_power = force * shortening
    return {
        "excitation": u,
        "activation": activation,
        "ce_length_m": m.start_length_ratio * m.optimal_length_m + ce_change_m,
        "ce_velocity_m_per_s": shortening,
        "force_N": force,
        "see_stretch_m": stretch,
        "mt_length_m": mt_length_m,
        "mt_power_W": mt_power,
        "ce_power_W": ce_power,
        "see_power_W": mt_power - ce_power,
    }


def _degroote_states(unit, u, activation, fiber_change_m, mt_length_m, mt_velocity_m_per_s) -> dict:
    """`UnitState`'s fields of a De Groote unit (`unit_law`): the fibre is the CE, the tendon the SEE."""
    m = unit.muscle
    _, fiber_rate, force = unit_law.rates(
        mt_length_m,
        activation,
        fiber_change_m,
        u,
        unit_law.parameters(m, unit.fiber_length0_m, unit.mt_offset_m),
    )
    fiber = unit.fiber_length0_m + np.asarray(fiber_change_m, dtype=float)
    cos_alpha = degroote.cos_pennation(
        fiber,
        optimal_fiber_length_m=m.optimal_fiber_length_m,
        pennation_at_optimal_rad=m.pennation_at_optimal_rad,
    )
    mt_power = force * -np.asarray(mt_velocity_m_per_s)
    # The fibre's shortening along the tendon: d(L_f cos alpha)/dt = dL_f/dt / cos alpha (constant thickness).
    ce_power = force * (-fiber_rate / cos_alpha)
    return {
        "excitation": u,
        "activation": activation,
        "ce_length_m": fiber,
        "ce_velocity_m_per_s": -fiber_rate,
        "force_N": force,
        "see_stretch_m": np.asarray(mt_length_m)
        + unit.mt_offset_m
        - fiber * cos_alpha
        - m.tendon_slack_length_m,
        "mt_length_m": mt_length_m,
        "mt_power_W": mt_power,
        "ce_power_W": ce_power,
        "see_power_W": mt_power - ce_power,
    }


def state_fields(model, unit, *, qpos, qvel, act, excitation) -> dict:
    """`UnitState`'s fields from integrated states: one sample (1-d qpos, qvel, act) or many (2-d, rows)."""
    act = np.asarray(act)
    length, velocity = mt_kinematics(model, unit, qpos, qvel)
    return states_of(
        model,
        unit,
        excitation=excitation,
        activation=act[..., unit.activation_adr],
        ce_change_m=act[..., unit.ce_adr],
        ce_work_J=act[..., unit.work_adr],
        mt_length_m=length,
        mt_velocity_m_per_s=velocity,
    )


def unit_state(model: mujoco.MjModel, data: mujoco.MjData, prefix: str) -> UnitState:
    """The state of the unit attached under `prefix`, read from data's integrated state.

    Raises:
        ModelError: the model has no unit with that prefix.
    """
    unit = find_unit(model, prefix)
    fields = state_fields(
        model,
        unit,
        qpos=data.qpos,
        qvel=data.qvel,
        act=data.act,
        excitation=float(data.ctrl[unit.excitation]),
    )
    return UnitState(**{k: float(v) for k, v in fields.items()})


def set_unit_state(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    prefix: str,
    *,
    activation: float | None = None,
    ce_length_m: float | None = None,
) -> None:
    """Start a unit from a given activation (1) and absolute CE length (m), in data.act.

    The CE length is L_CE = lambda0 L_opt + Delta L_CE; at lambda0 L_opt (the
    default state) the CE is at its rest length.

    Raises:
        ModelError: the model has no unit with that prefix.
        ValueError: a value is not a finite number (or the activation is < 0).
    """
    unit = find_unit(model, prefix)
    if activation is not None:
        if not np.isfinite(activation) or activation < 0.0:
            raise ValueError(f"activation must be a finite number >= 0, got {activation!r}")
        data.act[unit.activation_adr] = float(activation)
    if ce_length_m is not None:
        if not np.isfinite(ce_length_m) or ce_length_m <= 0.0:
            raise ValueError(f"ce_length_m must be a finite length > 0 (m), got {ce_length_m!r}")
        data.act[unit.ce_adr] = float(ce_length_m) - unit.fiber_length0_m
