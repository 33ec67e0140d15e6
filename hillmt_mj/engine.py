"""The MuJoCo engine: models with muscle-tendon units stepped under a callback.

The callback injects what MuJoCo has no native element for: the activation
law (Eq. 7), the massless CE's force-velocity law (Eq. 8) and the fluid drag
(Eq. 2, at every drag site). It is stateless: every state lives in mjData
(qpos, qvel, act, and the excitation in ctrl), so `mj_getState`/`mj_setState`
capture a whole run. It finds its units and drag sites by name in whatever
model it is called with, acts on every one of them at once with numpy, and
touches no other actuator, ctrl or xfrc_applied row.
"""

from __future__ import annotations

import contextlib
import warnings
import weakref

import mujoco
import numpy as np

from hillmt_mj import model as model_lib
from hillmt_mj import muscle
from hillmt_mj.params import Params
from hillmt_mj.states import States, excitation, steps_in

#: Integration step of the engine (s): see docs/model.md, "Timestep".
DEFAULT_TIMESTEP_S = 1e-4

#: What the units were validated for against the reference (docs/reuse.md):
#: RK4 at steps up to the automatic timestep's largest pick on the paper grid.
VALIDATED_INTEGRATORS = (mujoco.mjtIntegrator.mjINT_RK4,)
VALIDATED_MAX_TIMESTEP_S = 2.5e-4

#: How many models other than its own a Controller keeps plans for.
_MAX_PLANS = 64


class _Plan:
    """What the callback does to one compiled model: index arrays and parameters."""

    def __init__(self, model: mujoco.MjModel):
        units = model_lib.find_units(model)
        drags = model_lib.find_drags(model)
        self.units = units
        self.drags = drags

        def ids(field):
            return np.array([getattr(u, field) for u in units], dtype=int)

        def values(field):
            return np.array([getattr(u.muscle, field) for u in units], dtype=float)

        # Copies attached in order sit at regular strides: slices are views,
        # far cheaper than fancy indexing at four calls per step.
        self.excitation = _as_index(ids("excitation"))
        self.activation = _as_index(ids("activation"))
        self.ce = _as_index(ids("ce"))
        self.activation_adr = _as_index(ids("activation_adr"))
        self.ce_adr = _as_index(ids("ce_adr"))
        self.f_max = values("f_max_N")
        self.v_max = values("v_max_m_per_s")
        self.k = values("stiffness_N_per_m")
        self.a = values("act_a_s")
        self.b = values("act_b")

        site = np.array([d.site for d in drags], dtype=int)
        body = np.array([d.body for d in drags], dtype=int)
        self.drag_site = _as_index(site)
        self.drag_body = _as_index(body)
        self.drag_root = model.body_rootid[body]
        self.drag_beta = np.array([d.beta_kg_per_m for d in drags], dtype=float)
        # Sites that share a body add up; unique bodies are simply assigned.
        self.drag_shared = len(set(body.tolist())) < len(drags)
        self.drag_rows = np.unique(body)

    def __call__(self, d: mujoco.MjData) -> None:
        if self.units:
            act = d.act[self.activation_adr]
            # The CE actuator's length is the MT tendon's length change (gear 1).
            stretch = d.actuator_length[self.ce] - d.act[self.ce_adr]
            force = muscle.see_force(stretch, stiffness_N_per_m=self.k)
            d.ctrl[self.activation] = muscle.activation_rate(d.ctrl[self.excitation], act, a=self.a, b=self.b)
            d.ctrl[self.ce] = -muscle.ce_shortening_velocity(
                force, act, f_max_N=self.f_max, v_max_m_per_s=self.v_max
            )
        if self.drags:
            # cvel is [angular; linear at the subtree centre of mass of the
            # body's root], in the world frame: move the linear part to the site.
            cvel = d.cvel[self.drag_body]
            site_pos = d.site_xpos[self.drag_site]
            arm = site_pos - d.subtree_com[self.drag_root]
            velocity = cvel[:, 3:] + np.cross(cvel[:, :3], arm)
            force = muscle.drag_force(velocity, beta_kg_per_m=self.drag_beta, axis=-1)
            torque = np.cross(site_pos - d.xipos[self.drag_body], force)
            if self.drag_shared:
                d.xfrc_applied[self.drag_rows] = 0.0
                np.add.at(d.xfrc_applied, self.drag_body, np.hstack([force, torque]))
            else:
                d.xfrc_applied[self.drag_body, :3] = force
                d.xfrc_applied[self.drag_body, 3:] = torque

    def clear(self, d: mujoco.MjData) -> None:
        """Take the drag this plan wrote out of d.xfrc_applied."""
        if self.drags:
            d.xfrc_applied[self.drag_rows] = 0.0


class Controller:
    """The `mjcb_control` callback for muscle-tendon units and drag sites.

    It drives every unit (`model.attach`) and every drag site
    (`model.add_drag`) of the model it is called with, and nothing else. It
    matches a model by structure, not identity: a copy, a pickled copy or
    another model works too, each read once and remembered. On a model with
    no units and no drag it does nothing.

    Args:
        model: the model it is built for: read now, so that errors show here.
        then: a control callback ``then(m, d)`` of the user's, called after.
        warn_unvalidated: warn (once) where a model's integrator or timestep
            lies outside what the units were validated for.

    Raises:
        ModelError: a unit or drag element of the model is malformed.
    """

    def __init__(self, model: mujoco.MjModel, *, then=None, warn_unvalidated: bool = True):
        self.model = model
        self.then = then
        self._plan = _Plan(model)
        self._plans: dict[int, tuple[mujoco.MjModel, _Plan]] = {}
        self._written: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._warned = not warn_unvalidated
        self._warn_if_unvalidated(model, self._plan)

    @property
    def units(self) -> list[model_lib.Unit]:
        """The units of the model it was built for."""
        return self._plan.units

    @property
    def _excitation(self):
        """ctrl indices of the excitation inputs of its model's units."""
        return self._plan.excitation

    def plan(self, m: mujoco.MjModel) -> _Plan:
        """What the callback does to model m (read once per model)."""
        if m is self.model:
            return self._plan
        held = self._plans.get(id(m))
        if held is not None and held[0] is m:
            return held[1]
        plan = _Plan(m)
        self._warn_if_unvalidated(m, plan)
        if len(self._plans) >= _MAX_PLANS:
            self._plans.pop(next(iter(self._plans)))
        self._plans[id(m)] = (m, plan)  # the model is held, so its id stays its own
        return plan

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        plan = self.plan(m)
        plan(d)
        if plan.drags and d not in self._written:
            self._written[d] = plan
        if self.then is not None:
            self.then(m, d)

    def release(self) -> None:
        """Take the drag forces it wrote out of every mjData it wrote them to."""
        for d, plan in list(self._written.items()):
            plan.clear(d)
        self._written.clear()

    def _warn_if_unvalidated(self, m: mujoco.MjModel, plan: _Plan) -> None:
        """Warn, once per Controller, where a model's options lie outside the validated range."""
        if self._warned or not plan.units:
            return
        problems = []
        if m.opt.integrator not in VALIDATED_INTEGRATORS:
            problems.append(f"integrator {mujoco.mjtIntegrator(m.opt.integrator).name}")
        if m.opt.timestep > VALIDATED_MAX_TIMESTEP_S:
            problems.append(f"timestep {m.opt.timestep:g} s")
        if m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_REFSAFE and any(u.params for u in plan.units):
            problems.append("refsafe disabled (the paper unit's belt needs it)")
        if problems:
            self._warned = True
            warnings.warn(
                f"hillmt_mj: this model runs its muscle-tendon units at {', '.join(problems)}; they were"
                f" validated against the reference with RK4 at steps <= {VALIDATED_MAX_TIMESTEP_S:g} s"
                " (docs/reuse.md), so expect errors above the 0.5% tolerance",
                stacklevel=3,
            )


def _as_index(ids: np.ndarray) -> slice | np.ndarray:
    """A slice when ids form an arithmetic progression, else the ids."""
    if ids.size == 0:
        return ids
    if ids.size == 1:
        return slice(int(ids[0]), int(ids[0]) + 1)
    step = int(ids[1] - ids[0])
    if step > 0 and np.all(np.diff(ids) == step):
        return slice(int(ids[0]), int(ids[-1]) + 1, step)
    return ids


@contextlib.contextmanager
def installed(callback):
    """Install `callback` as mjcb_control for a block; restore the old one after.

    The previous callback comes back even when the block raises, and a
    callback with a ``release()`` (a `Controller`) takes its drag forces out
    of xfrc_applied, so that none is left behind.
    """
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(callback)
    try:
        yield callback
    finally:
        mujoco.set_mjcb_control(previous)
        release = getattr(callback, "release", None)
        if release is not None:
            release()


class SimulationError(RuntimeError):
    """A run whose state went non-finite or that MuJoCo warned about."""


def simulate(
    conditions: list[Params],
    *,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    sample_every: int = 1,
    model_path: str | None = None,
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
    on = steps_in(clock.onset_s, timestep_s, "onset_s")
    off = on + steps_in(clock.duration_s, timestep_s, "duration_s")
    if n_steps % sample_every:
        raise ValueError(f"sample_every={sample_every} does not divide the {n_steps} steps")

    model = model_lib.build_batch(list(conditions), path=model_path, timestep_s=timestep_s)
    data = mujoco.MjData(model)
    controller = Controller(model, warn_unvalidated=warn_unvalidated)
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
