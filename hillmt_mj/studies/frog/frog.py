"""A swimming Xenopus built from the unit: mjcf/frog.xml, fourteen Hill units and seven blade elements.

The frog file holds the skeleton alone: a torso that slides forward (the
kick is symmetric) and two legs of hip, knee, ankle and tarsometatarsal
hinges with soft limits. `build_spec` puts the muscles of `anatomy.MUSCLES`
on each leg with `hillmt_mj.attach` (the plantaris longus, the paper's unit,
across knee, ankle and tarsometatarsal joint), the joints' passive tissue,
and the water on the feet, thighs,
shanks and torso with `hillmt_mj.add_drag(normal=...)`, the way a user
would. `simulate` runs whole strokes: each cycle the extensors fire, then
the flexors, by schedules that run inside the callback.

Every unit's run is also given as the paper's `States` (`Swim.states`), so
that `traces` and `metrics` apply unchanged. Its "load" is its leg's foot:
the load velocity is the web's velocity through the water along its normal,
signed so that the unit's own action moves it forwards, and its drag is the
foot blade's (beta v_n^2); its EMA is its distal moment arm over the
distance from that joint to the web's centre of pressure in the start pose.
The force on the foot that is not drag ("inertial" in the traces) is then
the rest of the leg's load: its inertia, the other muscles and the body.
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np

import hillmt_mj
from hillmt_mj.model.files import MJCF_DIR, ModelError
from hillmt_mj.params import Params
from hillmt_mj.sim import unit_state
from hillmt_mj.sim.mjstep import record
from hillmt_mj.sim.states import States
from hillmt_mj.studies.frog import anatomy, replay, water
from hillmt_mj.studies.frog import path as plantaris_path
from hillmt_mj.studies.frog.anatomy import JOINTS, SIDES

FROG_XML = MJCF_DIR / "frog.xml"
FROG_SCENE_XML = MJCF_DIR / "frog_scene.xml"

#: A swim is sampled this often (s): the steps between resolve the muscles' stiff modes,
#: the samples what the outputs read.
SAMPLE_S = 1e-4
#: Names in mjcf/frog.xml start with this.
PREFIX = "frog_"
BODIES = ("free", "fixed")
#: The torso's one joint: the forward slide (the kick is symmetric: mjcf/frog.xml).
BODY_JOINTS = ("frog_x",)
#: Every unit's prefix, "{side}/{muscle}/": mirrored units carry their side.
UNIT_PREFIXES = tuple(f"{side}/{spec.name}/" for side in SIDES for spec in anatomy.MUSCLES)


def joint_name(side: str, joint: str) -> str:
    """mjcf/frog.xml's name of a leg joint, e.g. frog_left_ankle."""
    return f"{PREFIX}{side}_{joint}"


@dataclasses.dataclass(frozen=True, kw_only=True)
class Frog:
    """One swimming condition.

    Attributes:
        body: "free" (the torso slides forward) or "fixed" (held still).
        strokes: whole stroke cycles to run (>= 1).
        period_s: one cycle (s), within the 0.23-0.76 s of Richards & Biewener (2007).
        ankle_ema: the plantaris' ankle EMA, r / R with R the ankle's out-lever
            (`anatomy.ANKLE_OUT_LEVER_M`); in (0, 0.5].
        held: leg joints held still in their start pose (`anatomy.JOINTS`'
            names), as the torso is with body "fixed"; a unit keeps the joints
            of its that are not held, and goes where it has none left.
        limits: the joints' soft limits, passive springs and damping, and the
            legs' contacts, on (False: every hinge turns freely and nothing
            touches, as the paper's pulley).
        muscles: the muscles each leg gets (`anatomy.MUSCLES`' names); None: all.
        paper_plantaris: the plantaris as the paper's unit: its activation
            (`anatomy.PAPER_PLANTARIS`) and its 100 ms burst, instead of the frog's.
        resting_force_N: every extensor's resting tone (N): its excitation
            between bursts is this over its F_max (`anatomy.RESTING_FORCE_N`);
            0 for the paper's excitation, off outside the burst.
        flexor_tone_ratio: the flexors' resting tone over the extensors'
            (`anatomy.FLEXOR_TONE_RATIO`: they hold the legs folded in the glide).
        timestep_s: integration step (s), RK4.
        plantaris_path: the plantaris on its spatial tendon over knee, ankle
            and tarsometatarsal joint (`path`: its ankle arm changes with the
            pose, ankle_ema its EMA in the start pose), the default; False: on
            the joints, with constant moment arms (`muscle_specs`), the paper's
            pulley (FROG.md compares them: joints.csv).
        acceleration_reaction: each foot's added mass along its web's normal
            alone, an acceleration reaction, and only while the web speeds its
            water up: the water it leaves goes into the wake (`water`); False
            (the default): the rigid mass it is in mjcf/frog.xml, in every
            direction. Not the default: FROG.md measures both. Measured by
            hand at a 0.3 s period, 10 strokes: with it the frog goes 47.8 mm
            a stroke (the rigid mass 32.1), but the feet's drag impulse over
            each cycle after the first is -0.69 N ms, so by issue 32's
            definition (`period_study.forward`: the drag's impulse, not the
            reaction's) it would not swim there.
    """

    body: str = "free"
    strokes: int = anatomy.STROKES
    period_s: float = anatomy.PERIOD_S
    ankle_ema: float = anatomy.PLANTARIS_ANKLE_EMA
    held: tuple[str, ...] = ()
    limits: bool = True
    muscles: tuple[str, ...] | None = None
    paper_plantaris: bool = False
    resting_force_N: float = anatomy.RESTING_FORCE_N
    flexor_tone_ratio: float = anatomy.FLEXOR_TONE_RATIO
    timestep_s: float = 2.5e-5
    plantaris_path: bool = True
    acceleration_reaction: bool = False

    def __post_init__(self):
        if self.body not in BODIES:
            raise ValueError(f"body must be one of {', '.join(BODIES)}, got {self.body!r}")
        if not isinstance(self.strokes, int) or isinstance(self.strokes, bool) or self.strokes < 1:
            raise ValueError(f"strokes must be a whole number >= 1, got {self.strokes!r}")
        if not _real(self.period_s) or not 0.23 <= self.period_s <= 0.76:
            raise ValueError(
                f"period_s must be within 0.23-0.76 s (Richards & Biewener 2007), got {self.period_s!r}"
            )
        if not _real(self.ankle_ema) or not 0.0 < self.ankle_ema <= 0.5:
            raise ValueError(f"ankle_ema must be in (0, 0.5], got {self.ankle_ema!r}")
        if not _real(self.timestep_s) or self.timestep_s <= 0.0:
            raise ValueError(f"timestep_s must be a finite number > 0, got {self.timestep_s!r}")
        names = [m.name for m in anatomy.MUSCLES]
        if self.muscles is not None and any(name not in names for name in self.muscles):
            raise ValueError(f"muscles must be among {', '.join(names)}, got {self.muscles!r}")
        if not _real(self.resting_force_N) or not 0.0 <= self.resting_force_N <= 0.5:
            raise ValueError(f"resting_force_N must be in [0, 0.5] N, got {self.resting_force_N!r}")
        if not _real(self.flexor_tone_ratio) or not 0.0 <= self.flexor_tone_ratio <= 5.0:
            raise ValueError(f"flexor_tone_ratio must be in [0, 5], got {self.flexor_tone_ratio!r}")
        unknown = [j for j in self.held if j not in JOINTS]
        if unknown:
            raise ValueError(f"held joints must be among {', '.join(JOINTS)}, got {unknown[0]!r}")
        steps = self.period_s / self.timestep_s
        if abs(steps - round(steps)) > 1e-9 * steps:
            raise ValueError(
                f"period_s ({self.period_s!r}) must be a whole number of steps of {self.timestep_s!r} s"
            )

    @property
    def sample_every(self) -> int:
        """Steps between the swim's samples: every `SAMPLE_S`, or every step if that is not whole."""
        steps = round(SAMPLE_S / self.timestep_s)
        return steps if steps >= 1 and abs(steps * self.timestep_s - SAMPLE_S) < 1e-12 else 1

    @property
    def t_end_s(self) -> float:
        return self.strokes * self.period_s

    @property
    def extensor_burst_s(self) -> float:
        """The extensors' burst (s): `anatomy.EXTENSOR_BURST_S` at every period; the paper's for its unit."""
        return anatomy.PAPER_BURST_S if self.paper_plantaris else anatomy.EXTENSOR_BURST_S

    @property
    def flexor_onset_s(self) -> float:
        """When the flexors fire in each cycle (s): `anatomy.FLEXOR_ONSET_S` at every period."""
        return anatomy.FLEXOR_ONSET_S

    @property
    def flexor_burst_s(self) -> float:
        """The flexors' burst (s): `anatomy.FLEXOR_BURST_S` at every period."""
        return anatomy.FLEXOR_BURST_S


def _real(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and bool(np.isfinite(value))


def muscle_specs(frog: Frog):
    """Each leg's muscles for this condition: `anatomy.MUSCLES` with the plantaris at frog.ankle_ema."""
    arm = frog.ankle_ema * anatomy.ANKLE_OUT_LEVER_M
    out = []
    for spec in anatomy.MUSCLES:
        if frog.muscles is not None and spec.name not in frog.muscles:
            continue
        if spec.name == "plantaris":
            arms = tuple(
                arm if j == "ankle" else a for j, a in zip(spec.joints, spec.moment_arms_m, strict=True)
            )
            muscle = anatomy.PAPER_PLANTARIS if frog.paper_plantaris else spec.muscle
            spec = dataclasses.replace(spec, moment_arms_m=arms, muscle=muscle)
        out.append(spec)
    return tuple(out)


def build_spec(frog: Frog, *, path=None) -> mujoco.MjSpec:
    """The frog's spec: the skeleton file, its muscles and its blade elements.

    Args:
        frog: the condition.
        path: the skeleton's MJCF (default mjcf/frog.xml; the scene file for rendering).

    Raises:
        ModelError: the file holds no frog.
    """
    spec = mujoco.MjSpec.from_file(str(path or FROG_XML))
    if spec.joint(joint_name("left", "ankle")) is None:
        raise ModelError(f"{str(path)!r} holds no frog (no joint {joint_name('left', 'ankle')})")
    on_path = plantaris_path.prepare(
        spec,
        used=frog.plantaris_path and (frog.muscles is None or "plantaris" in frog.muscles),
        ankle_arm_m=frog.ankle_ema * anatomy.ANKLE_OUT_LEVER_M,
        xml=str(path or FROG_XML),
    )
    if frog.body == "fixed":
        # No joint: the torso is welded to the world, its displacement exactly 0.
        for name in BODY_JOINTS:
            spec.delete(spec.joint(name))
    for side in SIDES:
        for joint in JOINTS:
            j = spec.joint(joint_name(side, joint))
            if joint in frog.held:
                spec.delete(j)  # welded in the start pose the file draws
            elif not frog.limits:
                j.limited, j.stiffness, j.damping = mujoco.mjtLimited.mjLIMITED_FALSE, [0.0] * 3, [0.0] * 3
            else:
                _add_tissue(spec, j)
        for muscle in muscle_specs(frog):
            kept = [
                (j, a) for j, a in zip(muscle.joints, muscle.moment_arms_m, strict=True) if j not in frog.held
            ]
            if not kept:
                continue
            if on_path and muscle.name == "plantaris":
                where = {"tendon": plantaris_path.tendon_name(side)}
            else:
                joints = tuple(joint_name(side, j) for j, _ in kept)
                where = {"joint": joints, "moment_arm_m": tuple(a for _, a in kept)}
            hillmt_mj.attach(spec, prefix=f"{side}/{muscle.name}/", params=muscle.muscle, **where)
        for blade in anatomy.LEG_BLADES:
            hillmt_mj.add_drag(
                spec,
                site=blade.site.format(side=side),
                beta_kg_per_m=blade.beta_kg_per_m,
                normal=blade.normal,
            )
    if frog.body == "free":
        for blade in anatomy.TORSO_BLADES:
            hillmt_mj.add_drag(spec, site=blade.site, beta_kg_per_m=blade.beta_kg_per_m, normal=blade.normal)
    if not frog.limits:
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    spec.option.timestep = frog.timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    return spec


def tissue_name(side: str, joint: str) -> str:
    """The passive tissue's fixed tendon on a leg joint, e.g. frog_left_knee_tissue."""
    return joint_name(side, joint) + "_tissue"


def _add_tissue(spec: mujoco.MjSpec, joint) -> None:
    """The joint's passive tissue: a spring on a fixed tendon, zero inside its dead band.

    The dead band runs from the start pose (the leg folded at rest: the
    tissue resists folding it further) to `anatomy.TISSUE_MARGIN_RAD` short
    of full extension.
    """
    tendon = spec.add_tendon(name=joint.name + "_tissue")
    tendon.wrap_joint(joint.name, 1.0)
    tendon.springlength = [joint.ref, joint.range[1] - anatomy.TISSUE_MARGIN_RAD]
    tendon.stiffness = [anatomy.tissue_stiffness_N_m_per_rad(), 0.0, 0.0]


def build(frog: Frog, *, path=None) -> mujoco.MjModel:
    """The compiled frog (see `build_spec`)."""
    return build_spec(frog, path=path).compile()


def spec_of(frog: Frog, prefix: str) -> anatomy.MuscleSpec:
    """A unit's muscle in this condition (`muscle_specs`: the plantaris at its EMA, with its activation)."""
    name = prefix.split("/")[1]
    return next(spec for spec in muscle_specs(frog) if spec.name == name)


def schedules(frog: Frog, prefixes) -> dict:
    """Each unit's excitation: extensors then flexors, every cycle, frog.strokes times."""
    out = {}
    for prefix in prefixes:
        muscle = spec_of(frog, prefix)
        if muscle.group == "extensor":
            onset, burst = anatomy.EXTENSOR_ONSET_S, frog.extensor_burst_s
        else:
            onset, burst = frog.flexor_onset_s, frog.flexor_burst_s
        baseline = resting_excitation(frog, muscle)
        out[prefix] = hillmt_mj.Bursts(
            onset, burst, period_s=frog.period_s, count=frog.strokes, baseline=baseline
        )
    return out


def resting_force_N(frog: Frog, spec: anatomy.MuscleSpec) -> float:
    """A muscle's resting tone (N): frog.resting_force_N, times frog.flexor_tone_ratio for a flexor."""
    return frog.resting_force_N * (frog.flexor_tone_ratio if spec.group == "flexor" else 1.0)


def resting_activation(frog: Frog, spec: anatomy.MuscleSpec) -> float:
    """A muscle's activation between bursts (1): its resting tone over F_max (its CE's capacity, the tone)."""
    return resting_force_N(frog, spec) / spec.muscle.f_max_N


def resting_excitation(frog: Frog, spec: anatomy.MuscleSpec) -> float:
    """A muscle's excitation between bursts (1): `resting_activation` times b (act settles at u / b)."""
    return resting_activation(frog, spec) * spec.muscle.act_b


@dataclasses.dataclass(frozen=True)
class Swim:
    """A run of whole strokes, sampled every step.

    Attributes:
        frog: the condition.
        model: the compiled model it ran in.
        time_s: sample times (s), shape (n,).
        qpos, qvel, act: MuJoCo's states per sample.
        states: per unit prefix, its run as the paper's States (module docstring).
        body_position_m: the torso's (x, y) (m), shape (n, 2); zeros with the body fixed.
        body_velocity_m_per_s: the torso's (x, y) velocity (m/s), shape (n, 2).
        blade_force_N: per blade site name, the water's force on it (N, world
            frame), shape (n, 3); the feet's x components are their thrust.
        blade_velocity_m_per_s: per blade site, its velocity through the water (m/s), shape (n, 3).
        kinetics: per sample, the energy terms of `outputs.budget` (J or W), each shape (n,).
        com_velocity_m_per_s: the frog's centre of mass's velocity (m/s, world), shape (n, 3),
            its feet's added mass left out (`replay.Replay`).
        reaction_force_N: per foot web site, the water's acceleration reaction on it (N, world), shape (n, 3).
        applied_N: each foot's force `water.AccelerationReaction` applied (N, world), shape
            (n, 2, 3), left then right; None with the rigid added mass.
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
    blade_force_N: dict
    blade_velocity_m_per_s: dict
    kinetics: dict
    com_velocity_m_per_s: np.ndarray | None = None
    reaction_force_N: dict | None = None
    applied_N: np.ndarray | None = None


def simulate(frog: Frog) -> Swim:
    """Run frog.strokes cycles from the start pose, every unit at rest.

    Raises:
        hillmt_mj.sim.mjstep.SimulationError: a state went non-finite or MuJoCo warned.
    """
    m = build(frog)
    d = mujoco.MjData(m)
    units = {u.prefix: u for u in hillmt_mj.Controller(m).units}
    reaction = (
        water.AccelerationReaction(
            m, added_mass_kg=anatomy.FOOT_ADDED_MASS_KG, sample_every=frog.sample_every
        )
        if frog.acceleration_reaction
        else None
    )
    controller = hillmt_mj.Controller(m, excitation=schedules(frog, units), then=reaction)
    for prefix in units:
        spec = spec_of(frog, prefix)
        hillmt_mj.set_unit_state(m, d, prefix, activation=resting_activation(frog, spec))
    recording = record(m, d, controller, t_end_s=frog.t_end_s, sample_every=frog.sample_every)
    qpos, qvel, act = recording
    time_s = recording.time_s
    applied = None
    if reaction is not None:
        with hillmt_mj.installed(controller, d):
            mujoco.mj_forward(m, d)  # the last sample's step start, which no step follows
        applied = reaction.applied(len(time_s))
    replayed = replay.kinematics(m, qpos, qvel, act, applied=applied)
    blades, velocities, normals = replayed.force, replayed.velocity, replayed.normal
    feet = {side: anatomy.FOOT.site.format(side=side) for side in SIDES}
    states = {}
    for j, (prefix, unit) in enumerate(units.items()):
        side = prefix.split("/")[0]
        muscle = spec_of(frog, prefix)
        kept = [
            (jn, a) for jn, a in zip(muscle.joints, muscle.moment_arms_m, strict=True) if jn not in frog.held
        ]
        distal_joint, arm = kept[-1]
        # +1 where the unit's own action (extension, or flexion) moves the web along its +normal.
        sign = (1.0 if side == "left" else -1.0) * (1.0 if arm > 0 else -1.0)
        v_n = np.einsum("ij,ij->i", velocities[feet[side]], normals[feet[side]]) * sign
        length, rate = unit_state.mt_kinematics(m, unit, qpos, qvel)
        states[prefix] = States(
            params=unit_params(frog, muscle, distal_joint, abs(arm)),
            time_s=time_s,
            excitation=recording.excitation[:, j],
            activation=act[:, unit.activation_adr].copy(),
            ce_length_m=act[:, unit.ce_adr].copy(),
            ce_work_J=act[:, unit.work_adr].copy(),
            mt_length_m=length - unit.mt_rest_length_m,
            mt_velocity_m_per_s=rate,
            load_position_m=cumulative(v_n, time_s),
            load_velocity_m_per_s=v_n,
            engine="mujoco",
            timestep_s=frog.timestep_s,
        )
    n = len(time_s)
    if frog.body == "free":
        x = m.joint(BODY_JOINTS[0])
        position, velocity = np.zeros((n, 2)), np.zeros((n, 2))
        position[:, 0], velocity[:, 0] = qpos[:, x.qposadr[0]], qvel[:, x.dofadr[0]]
    else:
        position, velocity = np.zeros((n, 2)), np.zeros((n, 2))
    return Swim(
        frog=frog,
        model=m,
        time_s=time_s,
        qpos=qpos,
        qvel=qvel,
        act=act,
        states=states,
        body_position_m=position,
        body_velocity_m_per_s=velocity,
        blade_force_N=blades,
        blade_velocity_m_per_s=velocities,
        kinetics=replayed.terms,
        com_velocity_m_per_s=replayed.com_velocity_m_per_s,
        reaction_force_N=replayed.reaction_force_N,
        applied_N=applied,
    )


@functools.cache
def distal_out_lever_m(joint: str) -> float:
    """The distance from a leg joint to the foot web's centre of pressure in the start pose (m).

    Read once per joint from mjcf/frog.xml: every unit of every swim asks for it.
    """
    m = mujoco.MjModel.from_xml_path(str(FROG_XML))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    site = d.site_xpos[m.site(anatomy.FOOT.site.format(side="left")).id]
    return float(np.linalg.norm(site - d.xanchor[m.joint(joint_name("left", joint)).id]))


def unit_params(frog: Frog, muscle, distal_joint: str, arm_m: float) -> Params:
    """A unit's condition as the paper's: its muscle, its foot's drag, its nominal EMA, its burst."""
    flexor = muscle.group == "flexor"
    onset = frog.flexor_onset_s if flexor else anatomy.EXTENSOR_ONSET_S
    burst = frog.flexor_burst_s if flexor else frog.extensor_burst_s
    big_r = anatomy.ANKLE_OUT_LEVER_M if distal_joint == "ankle" else distal_out_lever_m(distal_joint)
    return Params(
        **dataclasses.asdict(muscle.muscle),
        mass_kg=3e-3,  # the foot's virtual mass (mjcf/frog.xml); the traces do not read it
        beta_kg_per_m=anatomy.FOOT.beta_kg_per_m,
        ema=min(arm_m / big_r, 1.0),
        in_lever_m=arm_m,
        onset_s=onset,
        duration_s=burst,
        t_end_s=frog.t_end_s,
    )


def cumulative(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Running trapezoidal integral of y over t, starting at 0 (y's units times s)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])


#: The condition under which the plantaris alone is the paper's model: the
#: body and the other joints held, the ankle free of limits, springs, tissue
#: and tone, the paper's unit (its activation) and its one 100 ms burst over
#: the paper's 0.6 s.
PAPER_CHECK = dict(
    body="fixed",
    held=("hip", "knee", "tmt"),
    limits=False,
    muscles=("plantaris",),
    resting_force_N=0.0,
    paper_plantaris=True,
    strokes=1,
    period_s=0.6,
    plantaris_path=False,
)
