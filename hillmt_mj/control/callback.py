"""The Controller: the callback that drives a model's muscle-tendon units and drag sites.

The callback injects what MuJoCo has no native element for: the activation law
(Eq. 7), the massless CE's force-velocity law (Eq. 8) and the fluid drag (Eq. 2,
at every drag site, or along a blade's normal). It is stateless: every state lives
in mjData (qpos, qvel, act, the excitation in ctrl), so `mj_getState`/`mj_setState`
capture a whole run. It finds its units and drag sites by name in whatever model
it is called with, and touches no other actuator, ctrl or xfrc_applied row.

Two paths, the same laws (`muscle`'s kernels) and the same bits:

- the plain path (`Controller(compiled=False)`, the default): a Python
  callback acting on every unit at once with numpy;
- the compiled path (`Controller(compiled=True)`, which `simulate` uses):
  `hillmt_mj.compiled`, installed by `installed` as a native function pointer
  that MuJoCo calls with no Python and no GIL. With a user's `then`, it falls
  back to a Python callback that runs the compiled plan and then `then`.
"""

from __future__ import annotations

import warnings
import weakref

import mujoco
import numpy as np

from hillmt_mj.control import install
from hillmt_mj.control import schedule as schedule_lib
from hillmt_mj.control.install import InstallationError, installed  # noqa: F401 (installing lives there)
from hillmt_mj.model import readback
from hillmt_mj.physics import muscle, unit_law

#: What the units were validated for against the reference (docs/reuse.md):
#: RK4 at steps up to the automatic timestep's largest pick on the paper grid.
VALIDATED_INTEGRATORS = (mujoco.mjtIntegrator.mjINT_RK4,)
VALIDATED_MAX_TIMESTEP_S = 2.5e-4

#: How many models other than its own a Controller keeps plans for.
_MAX_PLANS = 64

#: An activation above this is reported once per Controller: the paper's law
#: settles at u/b = 1.6 under sustained excitation (docs/reuse.md).
HIGH_ACTIVATION = 1.05


class _Plan:
    """What the callback does to one compiled model: index arrays and parameters."""

    def __init__(self, model: mujoco.MjModel, schedules: dict | None = None, units=None):
        units = readback.find_units(model) if units is None else units
        drags = readback.find_drags(model)
        self.units = units
        self.drags = drags
        self.fingerprint = _fingerprint(model)
        schedules = schedules or {}
        for prefix in schedules:
            unit = next((u for u in units if u.prefix == prefix), None)
            if unit is not None and unit.clock_adr < 0:
                raise readback.ModelError(
                    f"unit {prefix!r} has no clock sensor ({prefix}hillmt_clock) for its excitation"
                    " schedule: rebuild it with hillmt_mj.attach"
                )
        self.schedules = [schedules.get(u.prefix) for u in units]
        self.schedule_codes = [schedule_lib.encode(sc, model.opt.timestep) for sc in self.schedules]
        self.schedule_data = [np.array(data, dtype=np.float64) for _, data in self.schedule_codes]
        exc = np.array([u.excitation for u in units], dtype=int)
        limited = model.actuator_ctrllimited[exc].astype(bool) if units else np.zeros(0, bool)
        ranges = model.actuator_ctrlrange[exc] if units else np.zeros((0, 2))
        self.u_lo = np.where(limited, ranges[:, 0], -np.inf)
        self.u_hi = np.where(limited, ranges[:, 1], np.inf)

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
        self.mt_rest = np.array([u.mt_rest_length_m for u in units], dtype=float)
        # The muscle extensions (off: a factor of exactly 1 and no work rate).
        self.work = _as_index(ids("work"))
        self.work_adr = _as_index(ids("work_adr"))
        self.extensions = {name: values(name) for name in muscle.EXTENSION_FIELDS}
        self.deactivation = self.extensions["shortening_deactivation"] != 0.0
        # The force actuators (units on a host's tendon, De Groote units): ctrl = -F each stage.
        self.force_of = np.array(
            [j for j, u in enumerate(units) if u.force >= 0 and u.muscle.law == "paper"], int
        )
        self.force = np.array([units[j].force for j in self.force_of], dtype=int)
        # The De Groote units: their own rates (`unit_law`), written over the paper law's.
        self.degroote = np.array([j for j, u in enumerate(units) if u.muscle.law == "degroote2016"], int)
        group = [units[j] for j in self.degroote]
        self.dg_ids = {
            field: np.array([getattr(u, field) for u in group], dtype=int)
            for field in ("excitation", "activation", "ce", "work", "force", "activation_adr", "ce_adr")
        }
        self.dg_parameters = np.array(
            [unit_law.parameters(u.muscle, u.fiber_length0_m, u.mt_offset_m) for u in group], dtype=float
        ).reshape(-1, unit_law.N_PARAMETERS)
        site = np.array([d.site for d in drags], dtype=int)
        body = np.array([d.body for d in drags], dtype=int)
        self.drag_site = _as_index(site)
        self.drag_body = _as_index(body)
        self.drag_root = model.body_rootid[body]
        self.drag_beta = np.array([d.beta_kg_per_m for d in drags], dtype=float)
        self.drag_normal = np.array([d.normal or (0.0, 0.0, 0.0) for d in drags], dtype=float).reshape(-1, 3)
        self.drag_blade = np.array([d.normal is not None for d in drags], dtype=bool)
        # Sites that share a body add up; unique bodies are simply assigned.
        self.drag_shared = len(set(body.tolist())) < len(drags)
        self.drag_rows = np.unique(body)
        self._packed = None

    def packed(self, model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
        """The plan as the compiled callback reads it (`compiled.pack`), built once."""
        if self._packed is None:
            from hillmt_mj.control import compiled

            self._packed = compiled.pack(self, model)
        return self._packed

    def __call__(self, d: mujoco.MjData) -> bool:
        """Write the rates and drag for d; True where an activation passed HIGH_ACTIVATION."""
        high = False
        if self.units:
            act = d.act[self.activation_adr]
            high = bool(np.any(act > HIGH_ACTIVATION))
            for j, (kind, _) in enumerate(self.schedule_codes):
                if kind != schedule_lib.NONE:
                    # The step's start time: the clock sensor, computed once per step.
                    t = d.sensordata[self.units[j].clock_adr]
                    d.ctrl[self.units[j].excitation] = schedule_lib.value_kernel(
                        kind, self.schedule_data[j], t
                    )
            # The excitation within its actuator's ctrlrange, as MuJoCo would clamp it.
            u = np.minimum(np.maximum(d.ctrl[self.excitation], self.u_lo), self.u_hi)
            # The CE actuator's length is the MT tendon's (gear 1): less its rest
            # length (0 for a fixed tendon, whose length is the change), the MT length change.
            stretch = d.actuator_length[self.ce] - self.mt_rest - d.act[self.ce_adr]
            force = muscle.see_force(stretch, stiffness_N_per_m=self.k)
            d.ctrl[self.activation] = muscle.activation_rate(u, act, a=self.a, b=self.b)
            scale = muscle.capacity_scale(d.act[self.ce_adr], d.act[self.work_adr], **self.extensions)
            shortening = muscle.ce_shortening_velocity(
                force, act, f_max_N=self.f_max, v_max_m_per_s=self.v_max, capacity_scale=scale
            )
            d.ctrl[self.ce] = -shortening
            d.ctrl[self.work] = np.where(
                self.deactivation, muscle.shortening_work_rate(force, shortening), 0.0
            )
            if self.force.size:
                d.ctrl[self.force] = -force[self.force_of]
            if self.degroote.size:
                self._degroote(d, u[self.degroote])
        if self.drags:
            # cvel is [angular; linear at the subtree centre of mass of the
            # body's root], in the world frame: move the linear part to the site.
            cvel = d.cvel[self.drag_body]
            site_pos = d.site_xpos[self.drag_site]
            arm = site_pos - d.subtree_com[self.drag_root]
            velocity = cvel[:, 3:] + np.cross(cvel[:, :3], arm)
            force = muscle.drag_force(velocity, beta_kg_per_m=self.drag_beta, axis=-1)
            if self.drag_blade.any():  # a blade meets only the velocity along its normal
                frames = d.site_xmat[self.drag_site].reshape(-1, 3, 3)
                normal = np.einsum("kij,kj->ki", frames, self.drag_normal)
                blade = muscle.drag_force(np.sum(velocity * normal, axis=-1), beta_kg_per_m=self.drag_beta)
                force = np.where(self.drag_blade[:, None], blade[:, None] * normal, force)
            torque = np.cross(site_pos - d.xipos[self.drag_body], force)
            if self.drag_shared:
                d.xfrc_applied[self.drag_rows] = 0.0
                np.add.at(d.xfrc_applied, self.drag_body, np.hstack([force, torque]))
            else:
                d.xfrc_applied[self.drag_body, :3] = force
                d.xfrc_applied[self.drag_body, 3:] = torque
        return high

    def _degroote(self, d: mujoco.MjData, u: np.ndarray) -> None:
        """The De Groote units' rates and MT force (`unit_law.rates_kernel`), over the paper law's."""
        ids = self.dg_ids
        rates = unit_law.rates(
            d.actuator_length[ids["ce"]],
            d.act[ids["activation_adr"]],
            d.act[ids["ce_adr"]],
            u,
            self.dg_parameters,
        )
        d.ctrl[ids["activation"]] = rates[0]
        d.ctrl[ids["ce"]] = rates[1]
        d.ctrl[ids["work"]] = 0.0
        d.ctrl[ids["force"]] = -rates[2]

    def clear(self, d: mujoco.MjData) -> None:
        """Take the drag this plan wrote out of d.xfrc_applied."""
        d.xfrc_applied[self.drag_rows] = 0.0  # drag_rows is empty without drags


class Controller:
    """The `mjcb_control` callback for muscle-tendon units and drag sites.

    It drives every unit (`attach`) and every drag site (`add_drag`) of the
    model it is called with, and nothing else. It matches a model by
    structure, not identity: a copy, a pickled copy or another model works
    too, each read once and remembered. On a model with no units and no drag
    it does nothing. Install it with `installed`, which also installs the
    `mjcb_act_dyn` that lets the units' states move: outside the block they
    hold still.

    Compiled (the default), `installed` puts it in place as a native function
    pointer (`hillmt_mj.control.compiled`): every mjData of its model and of
    the models it has read (`plan(m)`, before the block) is driven, in any
    thread, with no Python per step. A copy of one of those models (copy,
    deepcopy, pickle, the models of `mujoco.rollout`) is recognised by its
    structure (sizes, numerics, actuator gains) and driven by that model's
    plan. Every other model is read before the first step when you name
    its mjData, ``installed(controller, d1, d2, ...)`` (or call `plan(m)`):
    a model it meets for the first time inside MuJoCo, unnamed, cannot be
    read there, so such calls do nothing and `installed` raises
    `UnknownModelError` after the block.
    With `then`, or called as a Python callable (inside its block only: outside one
    it raises `InstallationError`), it runs the compiled plan from Python (any
    model, read on first sight) and then `then`.
    ``compiled=False`` runs the plain numpy twin, the test oracle: the same
    laws and the same bits, a Python call per control call, and any model
    read on first sight.

    The model's numerics are read again at each `installed` entry where they
    changed since (an edit of a unit's F_max, say, is seen, never ignored).

    Args:
        model: the model it is built for: read now, so that errors show here.
        then: a control callback ``then(m, d)`` of the user's, called after.
        excitation: unit prefix -> its excitation schedule (`Bursts`, or
            breakpoints as a list of (t, u) pairs), evaluated in the callback
            at each step's start time; units not named keep the ctrl you set.
        compiled: run the compiled callback rather than the numpy one.
        warn_unvalidated: warn (once) where a model's integrator or timestep
            lies outside what the units were validated for.

    Raises:
        ModelError: a unit or drag element of the model is malformed.
        ValueError: `excitation` names no unit of the model, or a schedule is malformed.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        then=None,
        excitation=None,
        compiled: bool = True,
        warn_unvalidated: bool = True,
    ):
        self.model = model
        self.then = then
        self.compiled = compiled
        self._registered = None
        units = readback.find_units(model)
        self._schedules = schedule_lib.schedules(excitation, [u.prefix for u in units])
        self._plan = _Plan(model, self._schedules, units)
        self._plans: dict[int, tuple[mujoco.MjModel, _Plan]] = {}
        self._written: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
        self._warned = not warn_unvalidated
        self._high = False
        self._warned_high = False
        self._warn_if_unvalidated(model, self._plan)

    @property
    def units(self) -> list[readback.Unit]:
        """The units of the model it was built for."""
        return self._plan.units

    @property
    def schedules(self) -> dict:
        """Unit prefix -> the excitation schedule the callback evaluates."""
        return dict(self._schedules)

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
        plan = _Plan(m, self._schedules)
        self._warn_if_unvalidated(m, plan)
        if len(self._plans) >= _MAX_PLANS:
            self._plans.pop(next(iter(self._plans)))
        self._plans[id(m)] = (m, plan)  # the model is held, so its id stays its own
        return plan

    def _refresh(self) -> None:
        """Read again every held model whose numerics or timestep changed since it was read."""
        if self._plan.fingerprint != _fingerprint(self.model):
            self._plan = _Plan(self.model, self._schedules)
        for key, (m, plan) in list(self._plans.items()):
            if plan.fingerprint != _fingerprint(m):
                self._plans[key] = (m, _Plan(m, self._schedules))

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if not install.is_installed(self):
            # Outside its block the units' states hold still, and the drag it would write stays in
            # d.xfrc_applied for every later plain mj_step: refused rather than half done.
            raise InstallationError(
                "a Controller runs only inside its block, `with hillmt_mj.installed(controller, d):`"
                " (there the units' states move, and its drag is taken out of d.xfrc_applied after)"
            )
        plan = self.plan(m)
        if self.compiled:
            from hillmt_mj.control import compiled

            compiled.apply(*plan.packed(m), d)
        elif plan(d):
            self._high = True
        if plan.drags and d not in self._written:
            self._written[d] = plan
        if self.then is not None:
            self.then(m, d)

    def bind(self, d: mujoco.MjData, m: mujoco.MjModel | None = None) -> None:
        """Name an mjData the block steps (model m, default its own): read now, its drag removed after."""
        if self.compiled:
            from hillmt_mj.control import compiled

            compiled.check_data(d)
        plan = self.plan(m if m is not None else d.model)
        if plan.drags:
            self._written[d] = plan

    def _install(self):
        """What `installed` sets: the native pointer (compiled, no `then`) or self."""
        from hillmt_mj.control import compiled

        compiled.reset_counters()
        return self._join()

    def _join(self):
        """Register its models with the native callback, counters left as they are (a shared installation's).

        Returns the native pointer; self where it runs from Python (numpy, or a `then`).
        """
        from hillmt_mj.control import compiled

        self._refresh()
        if not self.compiled or self.then is not None:
            return self
        pointer = compiled.native_callback()
        self._registered = [self.model] + [held[0] for held in self._plans.values()]
        for m in self._registered:
            compiled.register(m, *self.plan(m).packed(m))
        return pointer

    def _uninstall(self, *, shared: bool = False) -> UnknownModelError | None:
        """Unregister what `_install` registered; the error to raise if it met a model it lacked.

        Args:
            shared: it ran inside `install.shared`, whose counters cover every
                thread's models since that began: neither the drag record,
                which other threads' mjData fill, nor the calls with an
                unregistered model, which other threads' model building
                makes (`mj_setConst` runs the installed callback), is checked.
        """
        from hillmt_mj.control import compiled

        if self.compiled and compiled.high_activation():
            self._high = True
        self._warn_if_high()
        registered = self._registered
        if registered is None:
            return None
        for m in registered:
            compiled.unregister(m)
        self._registered = None
        written, unrecorded = compiled.written_data()
        strays = set() if shared else written - {d._address for d in self._written}
        unknown = 0 if shared else compiled.unknown_calls()
        if strays or (unrecorded and not shared):
            warnings.warn(
                f"hillmt_mj: the compiled Controller wrote drag to {len(strays) + unrecorded} mjData it was"
                " not given (installed(controller, d), or Controller.bind); their xfrc_applied keep the last"
                " drag",
                stacklevel=4,
            )
        if unknown:
            return UnknownModelError(
                f"the compiled Controller was called {unknown} times with a model it had not read, and did"
                " nothing for it; call controller.plan(m) for each model before installing it, or use"
                " compiled=False"
            )
        return None

    def release(self) -> None:
        """Take the drag forces it wrote out of every mjData it wrote them to."""
        for d, plan in list(self._written.items()):
            plan.clear(d)
        self._written.clear()

    def _warn_if_high(self) -> None:
        if self._high and not self._warned_high:
            self._warned_high = True
            warnings.warn(
                f"hillmt_mj: a unit's activation passed {HIGH_ACTIVATION:g}: the paper's activation law"
                " (a dact/dt + b act = u) settles at u/b = 1.6 under sustained excitation, so the CE force"
                " reaches act F_max; for an activation that settles at 1 with the paper's time constant,"
                " set act_a_s = 0.1 and act_b = 1 (docs/reuse.md)",
                stacklevel=5,
            )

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


class UnknownModelError(RuntimeError):
    """The compiled callback was called with a model it had not read."""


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


def _fingerprint(model: mujoco.MjModel) -> bytes:
    """What a plan is read from: the numerics, the actuators' gains, biases and ctrlranges, the step."""
    parts = (
        model.numeric_data,
        model.actuator_gainprm,
        model.actuator_biasprm,
        model.actuator_ctrlrange,
        np.array([model.opt.timestep]),
    )
    return b"".join(np.ascontiguousarray(p).tobytes() for p in parts)
