"""A unit's state by name: `unit_state(model, data, prefix)`, and `set_unit_state` to start one.

Read from the state MuJoCo integrates (qpos, qvel, act and the excitation's
ctrl), never from the stage values an RK4 step leaves in actuator_length or
ten_length, and through the same laws the Controller applies: what the unit
is doing at this instant, consistent with the next step.

One convention, the traces' (`traces`, the paper's Fig. 2): lengths are
absolute (m), each with its change from rest as a separate ``*_change_m``
field; velocities are the rates of those lengths, negative when shortening;
MT and CE powers are positive when the element delivers work (shortening
under tension), the SEE's during recoil.

With no Controller installed the unit is inert (its CE frozen, its SEE
pulling nothing: `control.see`), and its state says so.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hillmt_mj.control import see
from hillmt_mj.model import readback
from hillmt_mj.model.files import ModelError
from hillmt_mj.physics import degroote, load, muscle, unit_law


@dataclasses.dataclass(frozen=True)
class UnitState:
    """One muscle-tendon unit at one instant, in the traces' convention (`traces`).

    Lengths are absolute, with their changes from rest (the CE at lambda0
    L_opt, the MT at the host's reference pose) as ``*_change_m``; velocities
    are those lengths' rates, negative when shortening. The MT's length is
    the CE's plus the tendon's: the paper's SEE is a linear spring with no
    slack length, so at rest the MT is the CE's rest length lambda0 L_opt; a
    unit given a slack length L_s adds it (its SEE stretch is then the
    tendon's length less L_s). A De Groote unit's CE is its fibre, at
    pennation alpha: L_MT = L_f cos(alpha) + L_s + stretch.

    Attributes:
        excitation: neural excitation u (1), within its ctrlrange.
        activation: CE activation (1); the paper's law settles at u/b = 1.6.
        ce_length_m: CE length L_CE = lambda0 L_opt + Delta L_CE (m).
        ce_length_change_m: Delta L_CE, the CE's change from its rest length
            lambda0 L_opt (m); negative when shortened.
        ce_velocity_m_per_s: d L_CE / dt (m/s), negative when shortening;
            0 for an inert unit, whose CE is frozen.
        force_N: MT force, the SEE's tension (N), >= 0; 0 for an inert unit.
        see_stretch_m: SEE stretch L_MT - L_CE = Delta L_MT - Delta L_CE (m);
            < 0 when slack.
        mt_length_m: MT length (m): on a host's tendon (`attach(tendon=...)`),
            MuJoCo's length of it; on the unit's own tendon, which measures
            changes only, L_CE + L_s + SEE stretch = lambda0 L_opt + L_s +
            Delta L_MT, L_s = 0 without a slack length.
        mt_length_change_m: Delta L_MT, the MT tendon's change from its
            length at the host's reference pose (m); negative when shortened.
        mt_velocity_m_per_s: d L_MT / dt (m/s), negative when shortening.
        mt_power_W: F times the MT shortening velocity (W).
        ce_power_W: F times the CE shortening velocity (W).
        see_power_W: the SEE's, MT less CE power (W); positive during recoil.
        driven: whether a Controller drives the unit (`driven=` of
            `unit_state`); False: the unit is inert.
    """

    excitation: float
    activation: float
    ce_length_m: float
    ce_length_change_m: float
    ce_velocity_m_per_s: float
    force_N: float
    see_stretch_m: float
    mt_length_m: float
    mt_length_change_m: float
    mt_velocity_m_per_s: float
    mt_power_W: float
    ce_power_W: float
    see_power_W: float
    driven: bool = True


def find_unit(model: mujoco.MjModel, prefix: str) -> readback.Unit:
    """The unit of `model` attached under `prefix`.

    Raises:
        ModelError: the model has no unit with that prefix.
    """
    found = readback.find_units(model, prefix=prefix)
    if found:
        return found[0]
    units = readback.find_units(model)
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
    model,
    unit,
    *,
    excitation,
    activation,
    ce_change_m,
    ce_work_J,
    mt_length_m,
    mt_velocity_m_per_s,
    driven=True,
):
    """`UnitState` fields as arrays of any shape, by the Controller's laws (driven) or inert.

    Args:
        mt_length_m: the MT tendon's length as MuJoCo measures it (m).
        mt_velocity_m_per_s: its rate (m/s), negative when shortening.
        driven: False: no Controller drives the unit, so its CE holds still
            and its SEE pulls nothing (a model saved before the unit was
            inert, with an affine SEE, still pulls).
    """
    m = unit.muscle
    lo, hi = (
        model.actuator_ctrlrange[unit.actuator]
        if model.actuator_ctrllimited[unit.actuator]
        else (-np.inf, np.inf)
    )
    u = np.minimum(np.maximum(excitation, lo), hi)
    if m.law == "degroote2016":
        return _degroote_states(unit, u, activation, ce_change_m, mt_length_m, mt_velocity_m_per_s, driven)
    mt_change = mt_length_m - unit.mt_rest_length_m
    stretch = mt_change - ce_change_m
    force = muscle.see_force(stretch, stiffness_N_per_m=m.stiffness_N_per_m)
    scale = muscle.capacity_scale(
        ce_change_m, ce_work_J, **{f: getattr(m, f) for f in muscle.EXTENSION_FIELDS}
    )
    shortening = muscle.ce_shortening_velocity(
        force, activation, f_max_N=m.f_max_N, v_max_m_per_s=m.v_max_m_per_s, capacity_scale=scale
    )
    if not driven:
        shortening = np.zeros_like(shortening)  # the CE's state holds still without the Controller
        force = np.zeros_like(force)  # the MT force is the Controller's bias (`control.see`)
    mt_power = force * -mt_velocity_m_per_s
    ce_power = force * shortening
    rest_m = m.start_length_ratio * m.optimal_length_m
    if model.tendon(unit.tendon).name == unit.prefix + readback.PREFIX + "mt":
        # The unit's own tendon measures changes only: the MT is the CE, then the SEE, at rest
        # the CE's rest length and the slack length (none: 0).
        mt_absolute = rest_m + (m.tendon_slack_length_m or 0.0) + mt_change
    else:  # a host's tendon: MuJoCo's length is the MT's own
        mt_absolute = mt_length_m
    return {
        "excitation": u,
        "activation": activation,
        "ce_length_m": rest_m + ce_change_m,
        "ce_length_change_m": ce_change_m,
        "ce_velocity_m_per_s": 0.0 - shortening,  # the traces' sign (0.0 -: no -0.0 for a frozen CE)
        "force_N": force,
        "see_stretch_m": stretch,
        "mt_length_m": mt_absolute,
        "mt_length_change_m": mt_change,
        "mt_velocity_m_per_s": mt_velocity_m_per_s,
        "mt_power_W": mt_power,
        "ce_power_W": ce_power,
        "see_power_W": mt_power - ce_power,
    }


def _degroote_states(unit, u, activation, fiber_change_m, mt_length_m, mt_velocity_m_per_s, driven) -> dict:
    """`UnitState`'s fields of a De Groote unit (`unit_law`): the fibre is the CE, the tendon the SEE.

    The CE's length and velocity are the fibre's own (not along the tendon);
    its power is the fibre's along the tendon, F d(L_f cos alpha)/dt. Inert
    (not driven): the fibre holds still and the unit pulls nothing.
    """
    m = unit.muscle
    _, fiber_rate, force = unit_law.rates(
        mt_length_m,
        activation,
        fiber_change_m,
        u,
        unit_law.parameters(m, unit.fiber_length0_m, unit.mt_offset_m),
    )
    if not driven:
        fiber_rate, force = np.zeros_like(fiber_rate), np.zeros_like(force)
    change = np.asarray(fiber_change_m, dtype=float)
    fiber = unit.fiber_length0_m + change
    cos_alpha = degroote.cos_pennation(
        fiber,
        optimal_fiber_length_m=m.optimal_fiber_length_m,
        pennation_at_optimal_rad=m.pennation_at_optimal_rad,
    )
    mt = np.asarray(mt_length_m) + unit.mt_offset_m  # the MT's absolute length (m)
    mt_power = force * -np.asarray(mt_velocity_m_per_s)
    # The fibre's shortening along the tendon: d(L_f cos alpha)/dt = dL_f/dt / cos alpha (constant thickness).
    ce_power = force * (-fiber_rate / cos_alpha)
    return {
        "excitation": u,
        "activation": activation,
        "ce_length_m": fiber,
        "ce_length_change_m": change,
        "ce_velocity_m_per_s": 0.0 + fiber_rate,  # the traces' sign (0.0 +: no -0.0 for a frozen fibre)
        "force_N": force,
        "see_stretch_m": mt - fiber * cos_alpha - m.tendon_slack_length_m,
        "mt_length_m": mt,
        "mt_length_change_m": np.asarray(mt_length_m) - unit.mt_rest_length_m,
        "mt_velocity_m_per_s": mt_velocity_m_per_s,
        "mt_power_W": mt_power,
        "ce_power_W": ce_power,
        "see_power_W": mt_power - ce_power,
    }


def state_fields(model, unit, *, qpos, qvel, act, excitation, driven=True) -> dict:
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
        driven=driven,
    )


def unit_state(
    model: mujoco.MjModel, data: mujoco.MjData, prefix: str, *, driven: bool | None = None
) -> UnitState:
    """The state of the unit attached under `prefix`, read from data's integrated state.

    Args:
        model, data: the model and its data.
        prefix: the unit's attach prefix.
        driven: None (default): as the unit is now, driven inside a
            Controller's `installed` block and inert outside one; True: as a
            Controller drives it (to read, after a block, the state it
            stepped); False: inert.

    Raises:
        ModelError: the model has no unit with that prefix.
    """
    unit = find_unit(model, prefix)
    driven = see.installed() if driven is None else bool(driven)
    fields = state_fields(
        model,
        unit,
        qpos=data.qpos,
        qvel=data.qvel,
        act=data.act,
        excitation=float(data.ctrl[unit.actuator]),
        driven=driven,
    )
    return UnitState(**{k: float(v) for k, v in fields.items()}, driven=driven)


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
