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

from hillmt_mj.control import install
from hillmt_mj.control import plan as plan_lib
from hillmt_mj.control import schedule as schedule_lib
from hillmt_mj.control.install import InstallationError, installed  # noqa: F401 (installing lives there)
from hillmt_mj.model import readback

#: What the units' explicit rates were validated for against the reference (docs/reuse.md):
#: RK4 at steps up to the automatic timestep's largest pick on the paper grid. The implicit
#: unit step (`unit_step`) is stable at any step under every integrator (docs/model.md).
VALIDATED_INTEGRATORS = (mujoco.mjtIntegrator.mjINT_RK4,)
VALIDATED_MAX_TIMESTEP_S = 2.5e-4
#: The implicit step's: every integrator at MyoSuite's 2 ms (myoLeg, a unit on a host's tendon).
VALIDATED_IMPLICIT_MAX_TIMESTEP_S = 2e-3
#: How many models other than its own a Controller keeps plans for.
_MAX_PLANS = 64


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
        unit_step: how the units' states advance over a host step:
            "implicit", the stiff-stable map of `hillmt_mj.physics.unit_step`
            (exact activation, an L-stable second-order fibre) that every
            integrator lands on; "explicit", the laws' rates at each stage;
            "auto" (default): `implicit_units` chooses per unit, implicit on
            Euler, implicit and implicitfast, and under RK4 where its explicit
            step cannot hold the unit's fastest relaxation.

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
        unit_step: str = "auto",
    ):
        if unit_step not in plan_lib.UNIT_STEPS:  # a bad name fails here, in one line
            names = ", ".join(map(repr, plan_lib.UNIT_STEPS))
            raise ValueError(f"unit_step must be one of {names}, got {unit_step!r}")
        self.unit_step = unit_step
        self.model = model
        self.then = then
        self.compiled = compiled
        self._registered = None
        units = readback.find_units(model)
        self._schedules = schedule_lib.schedules(excitation, [u.prefix for u in units])
        self._plan = plan_lib.Plan(model, self._schedules, units, unit_step)
        self._plans: dict[int, tuple[mujoco.MjModel, plan_lib.Plan]] = {}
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
        return self._plan.actuator

    def plan(self, m: mujoco.MjModel) -> plan_lib.Plan:
        """What the callback does to model m (read once per model)."""
        if m is self.model:
            return self._plan
        held = self._plans.get(id(m))
        if held is not None and held[0] is m:
            return held[1]
        plan = plan_lib.Plan(m, self._schedules, unit_step_=self.unit_step)
        self._warn_if_unvalidated(m, plan)
        if len(self._plans) >= _MAX_PLANS:
            self._plans.pop(next(iter(self._plans)))
        self._plans[id(m)] = (m, plan)  # the model is held, so its id stays its own
        return plan

    def _refresh(self) -> None:
        """Read again every held model whose numerics or timestep changed since it was read."""
        if self._plan.fingerprint != plan_lib.fingerprint(self.model):
            self._plan = plan_lib.Plan(self.model, self._schedules, unit_step_=self.unit_step)
        for key, (m, plan) in list(self._plans.items()):
            if plan.fingerprint != plan_lib.fingerprint(m):
                self._plans[key] = (m, plan_lib.Plan(m, self._schedules, unit_step_=self.unit_step))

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
                f"hillmt_mj: a unit's activation passed {plan_lib.HIGH_ACTIVATION:g}: the paper's activation"
                " law (a dact/dt + b act = u) settles at u/b = 1.6 under sustained excitation, so the CE"
                " force reaches act F_max; for an activation that settles at 1 with the paper's time"
                " constant, set act_a_s = 0.1 and act_b = 1 (docs/reuse.md)",
                stacklevel=5,
            )

    def _warn_if_unvalidated(self, m: mujoco.MjModel, plan: plan_lib.Plan) -> None:
        """Warn, once per Controller, where a model's options lie outside the validated range."""
        if self._warned or not plan.units:
            return
        problems = []
        explicit = not plan.implicit_units.all()
        if explicit and m.opt.integrator not in VALIDATED_INTEGRATORS:
            problems.append(f"integrator {mujoco.mjtIntegrator(m.opt.integrator).name}")
        limit = VALIDATED_MAX_TIMESTEP_S if explicit else VALIDATED_IMPLICIT_MAX_TIMESTEP_S
        if m.opt.timestep > limit:
            problems.append(f"timestep {m.opt.timestep:g} s")
        if m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_REFSAFE and any(u.params for u in plan.units):
            problems.append("refsafe disabled (the paper unit's belt needs it)")
        if problems:
            self._warned = True
            warnings.warn(
                f"hillmt_mj: this model runs its muscle-tendon units at {', '.join(problems)}; they were"
                f" validated against the reference with RK4 at steps <= {VALIDATED_MAX_TIMESTEP_S:g} s"
                f" (explicit), and at steps <= {VALIDATED_IMPLICIT_MAX_TIMESTEP_S:g} s under every"
                " integrator (unit_step='implicit', docs/model.md), so expect errors above the 0.5%"
                " tolerance",
                stacklevel=3,
            )


class UnknownModelError(RuntimeError):
    """The compiled callback was called with a model it had not read."""
