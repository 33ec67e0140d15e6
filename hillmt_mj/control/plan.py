"""The plan a Controller reads from a compiled model: its units' and drag sites' indices and laws.

`Plan.__call__` is the numpy callback (`Controller(compiled=False)`);
`compiled.pack` turns a Plan into the arrays its native twin reads. Each unit
takes the explicit rates of its laws or the implicit step (`physics.unit_step`),
as `implicit_units` chooses.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hillmt_mj.control import schedule as schedule_lib
from hillmt_mj.control.compiled import HIGH_ACTIVATION
from hillmt_mj.model import readback
from hillmt_mj.model.files import BIAS_WORD, STORE_WORDS
from hillmt_mj.physics import muscle, unit_law, unit_step

#: How a Controller advances its units' states (`Controller(unit_step=...)`).
UNIT_STEPS = ("auto", "implicit", "explicit")


def implicit_units(unit_step_: str, integrator: int, laws: np.ndarray, blocks: np.ndarray, timestep_s: float):
    """Which units take the implicit step (`unit_step`) on a host of this integrator and step: (n,) bools.

    "implicit" and "explicit" mean every unit. "auto" is implicit on MuJoCo's
    Euler, implicit and implicitfast integrators, whose explicit update of act
    diverges on a CE's stiff mode at a host's step. Under RK4 it keeps the
    explicit rates, whose fourth order the committed tables were made with,
    for each unit whose fastest relaxation RK4 holds
    (`unit_step.explicit_rate_bound_per_s` x step <= `unit_step.RK4_STABILITY_LIMIT`),
    and takes the implicit step for the others (a stiff tendon, 1e6 N/m on the
    paper's unit at 0.1 ms). Per unit, so a run never depends on its batch.

    Args:
        unit_step_: one of UNIT_STEPS.
        integrator: the host's mjtIntegrator.
        laws: (n,) law codes; blocks: (n, unit_step.BLOCK) float blocks.
        timestep_s: the host's step (s).
    """
    n = len(laws)
    if unit_step_ != "auto":
        return np.full(n, unit_step_ == "implicit")
    if integrator != mujoco.mjtIntegrator.mjINT_RK4:
        return np.ones(n, dtype=bool)
    pairs = zip(laws, blocks, strict=True)
    bounds = np.array([unit_step.explicit_rate_bound_per_s(int(w), b) for w, b in pairs])
    return bounds * timestep_s > unit_step.RK4_STABILITY_LIMIT


class Plan:
    """What the callback does to one compiled model: index arrays and parameters."""

    def __init__(self, model: mujoco.MjModel, schedules: dict | None = None, units=None, unit_step_="auto"):
        units = readback.find_units(model) if units is None else units
        drags = readback.find_drags(model)
        self.units = units
        self.drags = drags
        self.fingerprint = fingerprint(model)
        self.rk4 = model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        self.timestep_s = float(model.opt.timestep)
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
        exc = np.array([u.actuator for u in units], dtype=int)
        limited = model.actuator_ctrllimited[exc].astype(bool) if units else np.zeros(0, bool)
        ranges = model.actuator_ctrlrange[exc] if units else np.zeros((0, 2))
        self.u_lo = np.where(limited, ranges[:, 0], -np.inf)
        self.u_hi = np.where(limited, ranges[:, 1], np.inf)
        self.laws = np.array(
            [unit_law.LAW_DEGROOTE if u.muscle.law == "degroote2016" else 0 for u in units], dtype=np.int64
        )
        self.blocks = np.array(
            [
                unit_step.block(
                    u.muscle,
                    mt_rest_length_m=u.mt_rest_length_m,
                    u_lo=float(lo),
                    u_hi=float(hi),
                    fiber_length0_m=u.fiber_length0_m,
                    mt_offset_m=u.mt_offset_m,
                )  # fmt: skip
                for u, lo, hi in zip(units, self.u_lo, self.u_hi, strict=True)
            ],
            dtype=float,
        ).reshape(-1, unit_step.BLOCK)
        self.implicit_units = implicit_units(
            unit_step_, model.opt.integrator, self.laws, self.blocks, self.timestep_s
        )
        self.implicit = bool(self.implicit_units.any())
        if self.implicit and self.rk4:
            if any(u.clock_adr < 0 for u in units):
                raise readback.ModelError(
                    "the implicit unit step under RK4 reads each unit's clock sensor (prefix + hillmt_clock),"
                    " which this model lacks: rebuild it with hillmt_mj.attach"
                )
            if model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR:
                raise readback.ModelError(
                    "the implicit unit step under RK4 reads the clock sensor, and this model disables"
                    " sensors: enable them, or use unit_step='explicit'"
                )

        def ids(field):
            return np.array([getattr(u, field) for u in units], dtype=int)

        def values(field):
            return np.array([getattr(u.muscle, field) for u in units], dtype=float)

        # Copies attached in order sit at regular strides: slices are views,
        # far cheaper than fancy indexing at four calls per step.
        self.actuator = _as_index(ids("actuator"))  # ctrl: the excitation; actuator_length: the MT's
        self.activation_adr = _as_index(ids("activation_adr"))
        self.ce_adr = _as_index(ids("ce_adr"))
        self.work_adr = _as_index(ids("work_adr"))
        # Each unit's words of userdata (`files.STORE_WORDS`): its three rates, then its bias.
        store = ids("store_adr")
        self.rate_activation, self.rate_ce, self.rate_work, self.bias = (
            _as_index(store + k) for k in range(STORE_WORDS)
        )
        self.f_max = values("f_max_N")
        self.v_max = values("v_max_m_per_s")
        self.k = values("stiffness_N_per_m")
        self.a = values("act_a_s")
        self.b = values("act_b")
        self.mt_rest = np.array([u.mt_rest_length_m for u in units], dtype=float)
        # The muscle extensions (off: a factor of exactly 1 and no work rate).
        self.extensions = {name: values(name) for name in muscle.EXTENSION_FIELDS}
        self.deactivation = self.extensions["shortening_deactivation"] != 0.0
        # The De Groote units: their own rates (`unit_law`), written over the paper law's.
        self.degroote = np.array([j for j, u in enumerate(units) if u.muscle.law == "degroote2016"], int)
        group = [units[j] for j in self.degroote]
        self.dg_ids = {
            field: np.array([getattr(u, field) for u in group], dtype=int)
            for field in ("actuator", "activation_adr", "ce_adr", "store_adr")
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
        if self.implicit:
            self.clock = units[0].clock_adr
            self.implicit_index = np.flatnonzero(self.implicit_units)
            # The implicit units' rate words: what the explicit rates of the others must not overwrite.
            self.implicit_store = store[self.implicit_index]
            self.held = (self.implicit_store[:, None] + np.arange(3)).ravel()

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
                    d.ctrl[self.units[j].actuator] = schedule_lib.value_kernel(kind, self.schedule_data[j], t)
            # The excitation within its actuator's ctrlrange, as MuJoCo would clamp it.
            u = np.minimum(np.maximum(d.ctrl[self.actuator], self.u_lo), self.u_hi)
            if not self.implicit:
                self._explicit(d, u, act)
            else:
                if not self.implicit_units.all():
                    held = d.userdata[self.held]
                    self._explicit(d, u, act)
                    d.userdata[self.held] = held
                self._implicit(d, u, act)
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

    def _explicit(self, d: mujoco.MjData, u: np.ndarray, act: np.ndarray) -> None:
        """The states' rates from the laws at this stage (the explicit step), and the MT forces."""
        # The actuator's length is the MT tendon's (gear 1): less its rest length
        # (0 for a fixed tendon, whose length is the change), the MT length change.
        stretch = d.actuator_length[self.actuator] - self.mt_rest - d.act[self.ce_adr]
        force = muscle.see_force(stretch, stiffness_N_per_m=self.k)
        d.userdata[self.rate_activation] = muscle.activation_rate(u, act, a=self.a, b=self.b)
        scale = muscle.capacity_scale(d.act[self.ce_adr], d.act[self.work_adr], **self.extensions)
        shortening = muscle.ce_shortening_velocity(
            force, act, f_max_N=self.f_max, v_max_m_per_s=self.v_max, capacity_scale=scale
        )
        d.userdata[self.rate_ce] = -shortening
        work_rate = muscle.shortening_work_rate(force, shortening)
        d.userdata[self.rate_work] = np.where(self.deactivation, work_rate, 0.0)
        d.userdata[self.bias] = unit_step.biases(
            self.laws,
            self.blocks,
            d.act[self.ce_adr],
            act,
            d.actuator_length[self.actuator],
            d.act[self.work_adr],
        )
        if self.degroote.size:
            self._degroote(d, u[self.degroote])

    def _implicit(self, d: mujoco.MjData, u: np.ndarray, act: np.ndarray) -> None:
        """The implicit step's rates (`unit_step.step_rates`), held over RK4's later stages; the MT forces.

        Under RK4 a later stage's d.time is past the clock sensor's step-start
        time: the rates written at the first stage stay in userdata, so that
        all four stages carry one rate and RK4 lands on the map.
        """
        j = self.implicit_index
        act = act[j]
        ce_state, work = d.act[self.ce_adr][j], d.act[self.work_adr][j]
        length = d.actuator_length[self.actuator][j]
        store = self.implicit_store
        later = self.rk4 and d.time - d.sensordata[self.clock] > 0.25 * self.timestep_s
        if not later:
            rates = unit_step.step_rates(
                self.laws[j], self.blocks[j], self.timestep_s, u[j], act, ce_state, work, length,
                d.actuator_velocity[self.actuator][j],
            )  # fmt: skip
            for k in range(3):
                d.userdata[store + k] = rates[:, k]
        d.userdata[store + BIAS_WORD] = unit_step.biases(
            self.laws[j], self.blocks[j], ce_state, act, length, work
        )

    def _degroote(self, d: mujoco.MjData, u: np.ndarray) -> None:
        """The De Groote units' rates and MT force (`unit_law.rates_kernel`), over the paper law's."""
        ids = self.dg_ids
        rates = unit_law.rates(
            d.actuator_length[ids["actuator"]],
            d.act[ids["activation_adr"]],
            d.act[ids["ce_adr"]],
            u,
            self.dg_parameters,
        )
        store = ids["store_adr"]
        d.userdata[store] = rates[0]
        d.userdata[store + 1] = rates[1]
        d.userdata[store + 2] = 0.0
        d.userdata[store + BIAS_WORD] = -rates[2]

    def clear(self, d: mujoco.MjData) -> None:
        """Take the drag this plan wrote out of d.xfrc_applied."""
        d.xfrc_applied[self.drag_rows] = 0.0  # drag_rows is empty without drags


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


def fingerprint(model: mujoco.MjModel) -> bytes:
    """What a plan is read from: the numerics, the actuators' gains, biases and ctrlranges, the step."""
    parts = (
        model.numeric_data,
        model.actuator_gainprm,
        model.actuator_biasprm,
        model.actuator_ctrlrange,
        np.array([model.opt.timestep, model.opt.integrator, model.opt.disableflags]),
    )
    return b"".join(np.ascontiguousarray(p).tobytes() for p in parts)
