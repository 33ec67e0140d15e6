"""The myoLeg's right ankle, pushed by its triceps surae made compliant, against an inertial or a fluid load.

The leg model of myo-sim (`myo_sim.load_spec("myolegs")`) is cut down to one
degree of freedom: every joint but `ankle_angle_r` is deleted (its body is
welded to its parent, the pelvis to the world), and with them the knee's 14
joint equalities; every actuator but the triceps surae is deleted (the other
muscles would add their passive force, which the paper's model has not).
The triceps (soleus_r, gasmed_r, gaslat_r) are converted by `make_compliant`
(the De Groote law) at one tendon strain at F_max for all three. Gravity and
contacts are off: the paper's load has neither. The MTP joint is welded, and
the load sits at the forefoot (the toes' origin, the MTP joint's centre):
either a point mass (inertial) or a quadratic drag site (fluid, `add_drag`).
The model runs in the unit's validated range, RK4 at 2.5e-4 s.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hillmt_mj.model.compliant import make_compliant
from hillmt_mj.model.components import add_drag
from hillmt_mj.model.notices import empty_prefix_quiet

TRICEPS = ("soleus_r", "gasmed_r", "gaslat_r")
ANKLE = "ankle_angle_r"
#: The forefoot: the toes' body origin (the MTP joint), welded to the calcaneus.
FOREFOOT_BODY = "toes_r"
LOAD_BODY = "hillmt_forefoot_mass"
LOAD_SITE = "hillmt_forefoot"
#: The unit's validated range (docs/reuse.md): RK4 at steps up to 2.5e-4 s.
TIMESTEP_S = 2.5e-4
LOADS = ("inertial", "fluid")


def leg_spec() -> mujoco.MjSpec:
    """The myoLeg's spec as myo-sim composes it (its empty-prefix notice silenced: model/notices.py)."""
    import myo_sim

    with empty_prefix_quiet():
        return myo_sim.load_spec("myolegs")


def _compile(spec: mujoco.MjSpec) -> mujoco.MjModel:
    with empty_prefix_quiet():
        return spec.compile()


def ankle_spec() -> mujoco.MjSpec:
    """The leg with the right ankle its only joint, the triceps its only actuators, no gravity or contact."""
    spec = leg_spec()
    for equality in list(spec.equalities):
        spec.delete(equality)
    for joint in list(spec.joints):
        if joint.name != ANKLE:
            spec.delete(joint)
    for actuator in list(spec.actuators):
        if actuator.name not in TRICEPS:
            spec.delete(actuator)
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return spec


@dataclasses.dataclass(frozen=True, kw_only=True)
class Ankle:
    """The bare ankle's numbers at qpos0, read from the model (SI units).

    Attributes:
        f_max_N: each triceps muscle's F_max (N), in TRICEPS order.
        v_max_m_per_s: each one's V_max (m/s).
        moment_arm_m: each one's plantarflexion moment arm at qpos0, dL/dq (m): plantarflexion is
            negative q, so shortening turns the foot that way.
        tendon_slack_length_m: each one's tendon slack length (m).
        forefoot_radius_m: the forefoot's distance from the ankle's axis (m).
        foot_inertia_kg_m2: the foot's own inertia about the ankle's axis (kg m^2).
        range_rad: the ankle's range (rad); plantarflexion is negative.
    """

    f_max_N: tuple
    v_max_m_per_s: tuple
    moment_arm_m: tuple
    tendon_slack_length_m: tuple
    forefoot_radius_m: float
    foot_inertia_kg_m2: float
    range_rad: tuple

    @property
    def torque_max_N_m(self) -> float:
        """The triceps's isometric plantarflexion torque at F_max: sum F_max r (N m)."""
        return float(np.dot(self.f_max_N, self.moment_arm_m))

    @property
    def angular_v_max_rad_per_s(self) -> float:
        """The ankle speed at which the triceps's maximal power scale sum F V_max is the torque's: rad/s."""
        return float(np.dot(self.f_max_N, self.v_max_m_per_s)) / self.torque_max_N_m


def measure() -> Ankle:
    """Read the bare ankle (no load) and the triceps's mapping."""
    from hillmt_mj.model.native import native_muscles

    spec = ankle_spec()
    model = _compile(spec)
    mapped = {m.actuator: m for m in native_muscles(model, muscles=list(TRICEPS))}
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    arms = []
    for name in TRICEPS:
        tendon = model.actuator(name).trnid[0]
        arms.append(_dlength_dq(model, tendon))
    joint = model.joint(ANKLE)
    axis, anchor = data.xaxis[joint.id], data.xanchor[joint.id]
    offset = data.xpos[model.body(FOREFOOT_BODY).id] - anchor
    radius = float(np.linalg.norm(offset - np.dot(offset, axis) * axis))
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    return Ankle(
        f_max_N=tuple(mapped[n].f_max_N for n in TRICEPS),
        v_max_m_per_s=tuple(mapped[n].v_max_m_per_s for n in TRICEPS),
        moment_arm_m=tuple(arms),
        tendon_slack_length_m=tuple(mapped[n].tendon_slack_length_m for n in TRICEPS),
        forefoot_radius_m=radius,
        foot_inertia_kg_m2=float(full[joint.dofadr[0], joint.dofadr[0]]),
        range_rad=tuple(float(x) for x in joint.range),
    )


def _dlength_dq(model: mujoco.MjModel, tendon: int, h: float = 1e-6) -> float:
    """dL/dq of a tendon over the ankle at qpos0, by central difference (m/rad)."""
    data = mujoco.MjData(model)
    lengths = []
    for q in (h, -h):
        data.qpos[:] = model.qpos0
        data.qpos[model.joint(ANKLE).qposadr[0]] += q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_tendon(model, data)
        lengths.append(float(data.ten_length[tendon]))
    return (lengths[0] - lengths[1]) / (2.0 * h)


def build(*, load: str, strain: float, mass_kg: float = 0.0, beta_kg_per_m: float = 0.0):
    """The ankle with its load and its triceps compliant at one tendon strain, compiled at RK4 2.5e-4 s.

    Args:
        load: "inertial" (a point mass at the forefoot) or "fluid" (drag at the forefoot).
        strain: every triceps tendon's strain at F_max (1).
        mass_kg: the forefoot mass (kg), for "inertial".
        beta_kg_per_m: the forefoot's drag coefficient (kg/m), for "fluid".

    Returns:
        (model, mapping table).
    """
    if load not in LOADS:
        raise ValueError(f"load must be one of {LOADS}, got {load!r}")
    spec = ankle_spec()
    toes = spec.body(FOREFOOT_BODY)
    calcn = toes.parent
    pos = [float(x) for x in toes.pos]
    if load == "inertial":
        body = calcn.add_body(name=LOAD_BODY, pos=pos)
        # A point mass: a tiny inertia keeps MuJoCo's mass matrix positive definite.
        body.mass = mass_kg
        body.inertia = [1e-9, 1e-9, 1e-9]
        body.explicitinertial = True
    calcn.add_site(name=LOAD_SITE, pos=pos)
    if load == "fluid":
        add_drag(spec, site=LOAD_SITE, beta_kg_per_m=beta_kg_per_m)
    with empty_prefix_quiet():
        # De Groote's activation and passive curve, as the committed study was run and its report states
        # (make_compliant's defaults are now MuJoCo's own muscle activation and passive curve).
        table = make_compliant(
            spec, muscles=list(TRICEPS), tendon_strain_at_f_max=strain, activation_dynamics="degroote2016",
            passive="degroote2016",
        )  # fmt: skip
        model = spec.compile()
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.timestep = TIMESTEP_S
    return model, table


def paper_central_groups():
    """The paper's central condition's dimensionless loads: (inertial mu, drag delta) (1).

    mu = m / EMA^2 V_max / (F_max T): the time the mass the muscle sees takes
    to reach V_max under F_max, over the burst T; delta = beta / EMA^3
    V_max^2 / F_max: the drag at V_max of the MT over F_max.
    """
    from hillmt_mj.params import PAPER_BETAS_KG_PER_M, PAPER_EMAS, PAPER_MASSES_KG, Params

    p = Params()
    mass, beta, ema = PAPER_MASSES_KG[1], PAPER_BETAS_KG_PER_M[2], PAPER_EMAS[1]
    mu = mass / ema**2 * p.v_max_m_per_s / (p.f_max_N * p.duration_s)
    delta = beta / ema**3 * p.v_max_m_per_s**2 / p.f_max_N
    return {"mass_kg": mass, "beta_kg_per_m": beta, "ema": ema, "mu": mu, "delta": delta}


def human_loads(ankle: Ankle, *, burst_s: float, mu: float, delta: float) -> dict:
    """The forefoot's mass and drag coefficient that give the ankle the paper's dimensionless loads.

    The inertia the ankle sees, I = mu tau_max T / omega_max, is the foot's
    own plus the forefoot mass's m R^2; the drag torque at omega_max,
    beta R^3 omega_max^2, is delta tau_max.
    """
    tau, omega, radius = ankle.torque_max_N_m, ankle.angular_v_max_rad_per_s, ankle.forefoot_radius_m
    inertia = mu * tau * burst_s / omega
    mass = (inertia - ankle.foot_inertia_kg_m2) / radius**2
    if not mass > 0:
        raise ValueError(
            f"the foot alone ({ankle.foot_inertia_kg_m2:.4g} kg m^2) exceeds the load's inertia {inertia:.4g}"
        )
    beta = delta * tau / (radius**3 * omega**2)
    return {"inertia_kg_m2": inertia, "mass_kg": mass, "beta_kg_per_m": beta}
