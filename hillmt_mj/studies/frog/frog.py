"""A swimming frog built from the unit: mjcf/frog.xml plus two units and three drag sites.

The frog file holds the skeleton alone (torso on a slide, two hips). `build`
puts one muscle-tendon unit on each hip with `hillmt_mj.attach` and drag on
both feet and the torso with `hillmt_mj.add_drag`, the way a user would;
`simulate` drives both units with the paper's excitation and returns what
each limb did as the paper's `States`, so that `traces` and `metrics` apply
unchanged.

What "the load" means with a moving body. The paper's load is a plate moving
along a line at velocity v, feeling drag beta v^2. Here each limb's load
position is R theta (m; theta the hip angle), as the paper's x = R theta,
and its load velocity is the foot's velocity relative to the water (the
world frame: the water is still), signed along the foot's arc:
``|v_foot| sign(v_foot . t)`` with t the arc's tangent. So the traces' drag
force is the foot's true drag magnitude beta |v_foot|^2, and their drag power
is the power the water takes from the foot. With the body held still v_foot
is R theta' t exactly and this is the paper's plate. With the body free, part
of the foot's sweep goes into carrying the body forwards, the water-relative
speed is lower, and the traces' "inertial force" (EMA F minus drag) is the
rest of the limb's load: its own inertia and the body's reaction.

The hip has no limit. The paper's CE has no force-length limit, so its
pulley keeps turning after the excitation (5.2 rad by 0.6 s at the Xenopus
condition). The limbs start folded forwards (mjcf/frog.xml), so the first
half-turn sweeps each foot backwards through the water and pushes the body
on; past it the foot swings forwards again and pulls the body back. A joint
limit would stop that, but would also make the fixed-body frog differ from
the paper's model, which this module keeps.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

import hillmt_mj
from hillmt_mj.model.files import MJCF_DIR, ModelError
from hillmt_mj.params import Params
from hillmt_mj.sim.metrics import Metrics, summarize
from hillmt_mj.sim.mjstep import record
from hillmt_mj.sim.states import States, excitation, steps_in
from hillmt_mj.sim.traces import Trace, derive

FROG_XML = MJCF_DIR / "frog.xml"
FROG_SCENE_XML = MJCF_DIR / "frog_scene.xml"

#: Names in mjcf/frog.xml start with this.
PREFIX = "frog_"
SIDES = ("left", "right")
#: Each side's unit is attached under this prefix: "left/", "right/".
UNIT_PREFIXES = tuple(f"{side}/" for side in SIDES)
BODIES = ("free", "fixed")

#: Torso drag (an assumption; mjcf/frog.xml says why): beta = Cd rho A / 2 (kg/m).
TORSO_FRONTAL_AREA_M2 = 4e-4
TORSO_DRAG_COEFFICIENT = 0.25
WATER_DENSITY_KG_PER_M3 = 1000.0
TORSO_BETA_KG_PER_M = TORSO_DRAG_COEFFICIENT * WATER_DENSITY_KG_PER_M3 * TORSO_FRONTAL_AREA_M2 / 2.0

#: The limb's own inertia about its centre of mass (kg m^2): mjcf/frog.xml's, negligible beside m R^2.
LIMB_OWN_INERTIA_KG_M2 = 1e-11


@dataclasses.dataclass(frozen=True, kw_only=True)
class Frog:
    """One swimming condition.

    Attributes:
        params: each limb's condition, as the paper's: limb and foot virtual
            mass m (kg), foot drag beta (kg/m), EMA with the in-lever r (m;
            the out-lever hip-to-foot is R = r / EMA), the muscle, and the
            excitation's onset, duration and end time (s).
        body: "free" (the torso slides along the swimming direction) or
            "fixed" (the torso held still: the paper's condition).
        torso_mass_kg: the torso's mass (kg); default: mjcf/frog.xml's 24 g.
        torso_beta_kg_per_m: the torso's drag multiplier (kg/m).
        timestep_s: integration step (s), RK4.
    """

    params: Params = dataclasses.field(default_factory=Params)
    body: str = "free"
    torso_mass_kg: float | None = None
    torso_beta_kg_per_m: float = TORSO_BETA_KG_PER_M
    timestep_s: float = 1e-4

    def __post_init__(self):
        if self.body not in BODIES:
            raise ValueError(f"body must be one of {', '.join(BODIES)}, got {self.body!r}")
        for name in ("torso_beta_kg_per_m", "timestep_s"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not np.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        mass = self.torso_mass_kg
        if mass is not None and not (isinstance(mass, (int, float)) and np.isfinite(mass) and mass > 0):
            raise ValueError(f"torso_mass_kg must be a finite number > 0, got {self.torso_mass_kg!r}")


def build_spec(frog: Frog, *, path=None) -> mujoco.MjSpec:
    """The frog's spec: the skeleton file, sized to the condition, two units and three drag sites.

    Args:
        frog: the condition.
        path: the skeleton's MJCF (default mjcf/frog.xml; the scene file for rendering).
    """
    p = frog.params
    spec = mujoco.MjSpec.from_file(str(path or FROG_XML))
    if spec.joint(PREFIX + "left_hip") is None:
        raise ModelError(f"{str(path)!r} holds no frog (no joint {PREFIX}left_hip)")
    r, big_r = p.in_lever_m, p.out_lever_m
    if frog.torso_mass_kg is not None:
        spec.body(PREFIX + "torso").mass = frog.torso_mass_kg
    for side, sign in zip(SIDES, (1.0, -1.0), strict=True):
        limb = spec.body(f"{PREFIX}{side}_limb")
        # The virtual mass at the foot: the hip sees m R^2, as the paper's pulley.
        limb.mass = p.mass_kg
        limb.ipos = [0.0, sign * big_r, 0.0]
        spec.site(f"{PREFIX}{side}_foot").pos = [0.0, sign * big_r, 0.0]
        spec.geom(f"{PREFIX}{side}_fin").pos = [0.0, sign * big_r, 0.0]
        shank = spec.geom(f"{PREFIX}{side}_shank")
        shank.fromto = [0.0, 0.0, 0.0, 0.0, sign * (big_r - 0.007), 0.0]
        # The drawn muscle (sites only): insertion at the in-lever, origin straight ahead of it.
        insertion = spec.site(f"{PREFIX}{side}_insertion")
        insertion.pos = [r, 0.0, insertion.pos[2]]
        origin = spec.site(f"{PREFIX}{side}_origin")
        origin.pos = [origin.pos[0], sign * (abs(limb.pos[1]) - r), origin.pos[2]]
        # Both hips' positive angle sweeps the foot backwards (mjcf/frog.xml).
        hip = f"{PREFIX}{side}_hip"
        hillmt_mj.attach(spec, prefix=f"{side}/", params=p.muscle, joint=hip, moment_arm_m=r)
        hillmt_mj.add_drag(spec, site=f"{PREFIX}{side}_foot", beta_kg_per_m=p.beta_kg_per_m)
    hillmt_mj.add_drag(spec, site=PREFIX + "torso_drag", beta_kg_per_m=frog.torso_beta_kg_per_m)
    if frog.body == "fixed":
        # No joint: the torso is welded to the world, its displacement exactly 0.
        spec.delete(spec.joint(PREFIX + "swim"))
    spec.option.timestep = frog.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    return spec


def build(frog: Frog, *, path=None) -> mujoco.MjModel:
    """The compiled frog (see `build_spec`)."""
    return build_spec(frog, path=path).compile()


@dataclasses.dataclass(frozen=True)
class Swim:
    """One kick of the frog, sampled every step.

    Attributes:
        frog: the condition.
        model: the compiled model it ran in.
        time_s: sample times (s), shape (n,).
        qpos, qvel, act: MuJoCo's states per sample.
        states: per unit prefix ("left/", "right/"), the limb as the paper's States.
        body_position_m, body_velocity_m_per_s: the torso along the swimming
            direction (m, m/s); zeros with the body fixed.
        foot_velocity_m_per_s: per unit prefix, the foot's world velocity
            (m/s), shape (n, 3).
        kinetic_energy_J: per body name, its kinetic energy (J), shape (n,).
    """

    frog: Frog
    model: mujoco.MjModel
    time_s: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    act: np.ndarray
    states: dict
    body_position_m: np.ndarray
    body_velocity_m_per_s: np.ndarray
    foot_velocity_m_per_s: dict
    kinetic_energy_J: dict

    @property
    def traces(self) -> dict[str, Trace]:
        return {prefix: derive(s) for prefix, s in self.states.items()}

    @property
    def metrics(self) -> dict[str, Metrics]:
        return {prefix: summarize(trace) for prefix, trace in self.traces.items()}


def simulate(frog: Frog) -> Swim:
    """Run one kick: both units get the paper's excitation (params' onset and duration).

    Raises:
        hillmt_mj.engine.SimulationError: a state went non-finite or MuJoCo warned.
    """
    p, dt = frog.params, frog.timestep_s
    n = steps_in(p.t_end_s, dt, "t_end_s")
    m = build(frog)
    d = mujoco.MjData(m)
    controller = hillmt_mj.Controller(m)
    qpos, qvel, act = record(m, d, controller, clock=p)
    time_s = np.arange(n + 1) * dt
    feet, energy = _kinematics(m, qpos, qvel)
    units = {u.prefix: u for u in controller.units}
    states = {}
    for side, prefix in zip(SIDES, UNIT_PREFIXES, strict=True):
        unit, hip = units[prefix], m.joint(f"{PREFIX}{side}_hip")
        theta, omega = qpos[:, hip.qposadr[0]], qvel[:, hip.dofadr[0]]
        coef = m.wrap_prm[m.tendon_adr[unit.tendon]]  # -r (m/rad)
        tangent = feet[prefix]["tangent"]
        v_foot = feet[prefix]["velocity"]
        along = np.einsum("ij,ij->i", v_foot, tangent)
        states[prefix] = States(
            params=p,
            time_s=time_s,
            excitation=excitation(p, time_s),
            activation=act[:, unit.activation_adr].copy(),
            ce_length_m=act[:, unit.ce_adr].copy(),
            ce_work_J=act[:, unit.work_adr].copy(),
            mt_length_m=coef * theta,
            mt_velocity_m_per_s=coef * omega,
            load_position_m=p.out_lever_m * theta,
            # The foot's water-relative speed, signed along its arc (module docstring).
            load_velocity_m_per_s=np.linalg.norm(v_foot, axis=1) * np.sign(along),
            engine="mujoco",
            timestep_s=dt,
        )
    if frog.body == "free":
        swim = m.joint(PREFIX + "swim")
        body_x, body_v = qpos[:, swim.qposadr[0]].copy(), qvel[:, swim.dofadr[0]].copy()
    else:
        body_x, body_v = np.zeros(n + 1), np.zeros(n + 1)
    return Swim(
        frog=frog,
        model=m,
        time_s=time_s,
        qpos=qpos,
        qvel=qvel,
        act=act,
        states=states,
        body_position_m=body_x,
        body_velocity_m_per_s=body_v,
        foot_velocity_m_per_s={prefix: feet[prefix]["velocity"] for prefix in UNIT_PREFIXES},
        kinetic_energy_J=energy,
    )


def _kinematics(m: mujoco.MjModel, qpos: np.ndarray, qvel: np.ndarray):
    """Per sample: each foot's world velocity and arc tangent, each body's kinetic energy.

    Recomputed from the recorded states in a scratch mjData, with no control
    callback involved, so it reads the states the run reached.
    """
    d = mujoco.MjData(m)
    n = len(qpos)
    res = np.zeros(6)
    feet = {}
    for side, prefix in zip(SIDES, UNIT_PREFIXES, strict=True):
        feet[prefix] = {
            "site": m.site(f"{PREFIX}{side}_foot").id,
            "joint": m.joint(f"{PREFIX}{side}_hip").id,
            "velocity": np.empty((n, 3)),
            "tangent": np.empty((n, 3)),
        }
    bodies = [m.body(i).name for i in range(1, m.nbody)]
    energy = {name: np.empty(n) for name in bodies}
    for k in range(n):
        d.qpos[:], d.qvel[:] = qpos[k], qvel[k]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        for foot in feet.values():
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, foot["site"], res, 0)
            foot["velocity"][k] = res[3:]
            j = foot["joint"]
            arm = d.site_xpos[foot["site"]] - d.xanchor[j]
            t = np.cross(d.xaxis[j], arm)
            foot["tangent"][k] = t / np.linalg.norm(t)
        for i, name in enumerate(bodies, start=1):
            # Velocity at the centre of mass, in the body's principal frame.
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, i, res, 1)
            energy[name][k] = 0.5 * (m.body_mass[i] * res[3:] @ res[3:] + m.body_inertia[i] @ res[:3] ** 2)
    return feet, energy


@dataclasses.dataclass(frozen=True)
class Budget:
    """Where the CE's work went, as running totals over the kick (J), each shape (n,).

    ce_work_J = see_energy_J + limb_kinetic_J + body_kinetic_J + foot_drag_J
    + body_drag_J + residual_J, summed over both limbs.

    Attributes:
        time_s: sample times (s).
        ce_work_J: net work done by both CEs (time integral of CE power).
        see_energy_J: elastic energy held in both SEEs.
        limb_kinetic_J: kinetic energy of both limbs (world frame).
        body_kinetic_J: kinetic energy of the torso.
        foot_drag_J: energy the water took from both feet (integral of beta |v|^3).
        body_drag_J: energy the water took from the torso.
        residual_J: what the others leave unexplained: integration error.
    """

    time_s: np.ndarray
    ce_work_J: np.ndarray
    see_energy_J: np.ndarray
    limb_kinetic_J: np.ndarray
    body_kinetic_J: np.ndarray
    foot_drag_J: np.ndarray
    body_drag_J: np.ndarray
    residual_J: np.ndarray

    @property
    def closure(self) -> float:
        """max |residual| over max CE work (1): 0 for a budget that closes exactly."""
        return float(np.max(np.abs(self.residual_J)) / np.max(np.abs(self.ce_work_J)))

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame({f.name: getattr(self, f.name) for f in dataclasses.fields(self)})


def _cumulative(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Running trapezoidal integral of y over t, starting at 0."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


def budget(swim: Swim) -> Budget:
    """The kick's energy budget (see `Budget`), from the run's traces and kinematics."""
    t = swim.time_s
    traces = swim.traces
    ce_power = sum(tr.ce_power_W for tr in traces.values())
    see = sum(tr.elastic_energy_J for tr in traces.values())
    beta_foot = swim.frog.params.beta_kg_per_m
    foot_power = sum(beta_foot * np.linalg.norm(v, axis=1) ** 3 for v in swim.foot_velocity_m_per_s.values())
    body_power = swim.frog.torso_beta_kg_per_m * np.abs(swim.body_velocity_m_per_s) ** 3
    limbs = sum(swim.kinetic_energy_J[f"{PREFIX}{side}_limb"] for side in SIDES)
    torso = swim.kinetic_energy_J[PREFIX + "torso"]
    parts = {
        "ce_work_J": _cumulative(ce_power, t),
        "see_energy_J": see,
        "limb_kinetic_J": limbs,
        "body_kinetic_J": torso,
        "foot_drag_J": _cumulative(foot_power, t),
        "body_drag_J": _cumulative(body_power, t),
    }
    residual = parts["ce_work_J"] - sum(v for k, v in parts.items() if k != "ce_work_J")
    return Budget(time_s=t, residual_J=residual, **parts)


def summary(swim: Swim) -> dict:
    """The `hillmt swim --json` object: each unit's metrics and the body's motion."""
    return {
        "units": {prefix: m.as_dict() for prefix, m in swim.metrics.items()},
        "body": swim.frog.body,
        "body_displacement_m": float(swim.body_position_m[-1] - swim.body_position_m[0]),
        "body_peak_speed_m_per_s": float(np.max(np.abs(swim.body_velocity_m_per_s))),
        "timestep_s": swim.frog.timestep_s,
    }


def trace_frame(swim: Swim):
    """One table of the kick: time, the body, and each unit's traces under its prefix."""
    import pandas as pd

    columns = {
        "time_s": swim.time_s,
        "body_position_m": swim.body_position_m,
        "body_velocity_m_per_s": swim.body_velocity_m_per_s,
    }
    for prefix, trace in swim.traces.items():
        frame = trace.to_frame().drop(columns="time_s")
        columns.update({prefix + c: frame[c].to_numpy() for c in frame.columns})
    return pd.DataFrame(columns)
