"""The frog's gait under published definitions: limits, strokes, thrust split, contacts, timing, EMA, mass.

Every function reads only a `frog.Swim`, so it measures any frog that
describes (joints held or free, units on joints or spatial tendons, the body
free or fixed), replaying the recorded states in a scratch mjData.

Sources searched for Richards (2008, J Exp Biol 211:3181-3194, "The
kinematic determinants of anuran swimming performance: an inverse and
forward dynamics approach"): only its abstract could be read (the journal's
pages; the library holds no full text). It says: "A blade element approach
was used to estimate thrust produced by both translational and rotational
components of foot velocity", net thrust impulse "from rotational foot
motion ... ranging from 6.1 to 29.3 N ms, compared with a range of -7.0 to
4.1 N ms from foot translation", and "thrust from the foot was positive for
the first half of the power stroke, but negative for the second half". The
Methods' definitions of a stroke's onset, of the extension phase and of the
translational/rotational split (Fig. 3) were NOT found; the definitions
here are assumptions, stated in each function.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hillmt_mj.studies.frog import anatomy, replay
from hillmt_mj.studies.frog.anatomy import JOINTS, SIDES
from hillmt_mj.studies.frog.frog import PREFIX, Swim, joint_name, resting_activation, spec_of

#: The mirror plane each leg touches where it would touch the other leg (mjcf/frog.xml: a half-plane a leg).
MIRROR_GEOMS = ("frog_mirror_left", "frog_mirror_right")
#: A stroke's onset: the summed extension velocity rises through this share of its cycle's peak (1).
ONSET_SHARE = 0.1
#: A unit is "active" while its activation exceeds this share of its own peak over the run (1).
ACTIVE_SHARE = 0.05
#: The leg joints whose extension velocities sum to the leg's extension (`power_strokes`).
EXTENSION_JOINTS = ("hip", "knee", "ankle")
#: `power_strokes`' fields other than "forward", each None for a cycle with no extension.
STROKE_FIELDS = tuple(
    "onset_s extension_end_s extension_angle_rad peak_speed_s peak_speed_m_per_s"
    " peak_thrust_share_of_extension mean_thrust_N thrust_impulse_N_s"
    " rotational_thrust_impulse_N_s translational_thrust_impulse_N_s".split()
)
#: Richards & Clemente (2013): the plantaris' ankle EMA and its gear ratio 1/EMA in frogs.
PUBLISHED_ANKLE_EMA = (0.050, 0.087)
PUBLISHED_GEAR_RATIO = (11.5, 20.0)


def heading(swim: Swim) -> np.ndarray:
    """The torso's forward direction in the world (x, y, 0) at every sample, shape (n, 3).

    Always +x: the torso slides along x alone (the kick is symmetric, mjcf/frog.xml).
    """
    return np.tile([1.0, 0.0, 0.0], (len(swim.time_s), 1))


def foot_thrust_N(swim: Swim) -> dict[str, np.ndarray]:
    """Each foot's thrust (N): the water's force on its web along the torso's heading, shape (n,)."""
    forward = heading(swim)
    return {
        side: np.einsum("ij,ij->i", swim.blade_force_N[anatomy.FOOT.site.format(side=side)], forward)
        for side in SIDES
    }


def body_speed_m_per_s(swim: Swim) -> np.ndarray:
    """The torso's speed along its heading (m/s), shape (n,)."""
    v = np.concatenate([swim.body_velocity_m_per_s, np.zeros((len(swim.time_s), 1))], axis=1)
    return np.einsum("ij,ij->i", v, heading(swim))


def _free_joints(swim: Swim, side: str, joints=JOINTS):
    """The side's leg joints the model still has (held ones are welded away), as MjModel joint views."""
    m = swim.model
    return [m.joint(joint_name(side, j)) for j in joints if _has(m.joint, joint_name(side, j))]


def _has(find, name: str) -> bool:
    """Whether the model holds the object `find` (model.joint, .geom, .body) looks up by name."""
    try:
        find(name)
    except KeyError:
        return False
    return True


def _cycles(swim: Swim) -> list[np.ndarray]:
    """Each stroke cycle's sample indices, [k period, (k + 1) period] (the last sample shared)."""
    t, p = swim.time_s, swim.frog.period_s
    return [np.flatnonzero((t >= k * p - 1e-9) & (t <= (k + 1) * p + 1e-9)) for k in range(swim.frog.strokes)]


def _duration_s(flags: np.ndarray, t: np.ndarray) -> float:
    """How long a per-sample flag holds (s): its indicator's trapezoid, N steps for N set samples inside."""
    return float(np.trapezoid(flags.astype(float), t)) if len(t) > 1 else 0.0


def joint_limits(swim: Swim) -> dict:
    """Each free leg joint's time beyond its range and largest excursion past it.

    The range is the joint's in the model (jnt_range, mjcf/frog.xml's
    limits), whether or not the limit is enforced (`Frog(limits=False)`).

    Returns:
        joint name -> {"time_beyond_limit_s": total time its q is outside
        the range (s; the trapezoid of the outside indicator over the
        recorded samples, i.e. the count of outside samples times the step),
        "max_beyond_limit_rad": the largest excursion past either limit (rad;
        0 if never)}.
    """
    m, t = swim.model, swim.time_s
    out = {}
    for side in SIDES:
        for j in _free_joints(swim, side):
            q = swim.qpos[:, j.qposadr[0]]
            low, high = m.jnt_range[j.id]
            past = np.maximum(np.maximum(low - q, q - high), 0.0)
            out[j.name] = {
                "time_beyond_limit_s": _duration_s(past > 0.0, t),
                "max_beyond_limit_rad": float(past.max()),
            }
    return out


def worst_limits(limits: dict, swim: Swim) -> dict:
    """The worst joint's share of the run beyond a limit (1), the largest excursion past one (rad).

    `limits` is `joint_limits(swim)`.
    """
    run_s = float(swim.time_s[-1] - swim.time_s[0])
    times = [j["time_beyond_limit_s"] for j in limits.values()]
    excursions = [j["max_beyond_limit_rad"] for j in limits.values()]
    return {
        "worst_time_beyond_limit_share": max(times, default=0.0) / run_s if run_s > 0 else 0.0,
        "worst_beyond_limit_rad": max(excursions, default=0.0),
    }


def extension_velocity_rad_per_s(swim: Swim, *, side: str = "left") -> np.ndarray:
    """The leg's summed extension velocity (rad/s), shape (n,): hip + knee + ankle qvel, the free ones.

    Every leg joint of mjcf/frog.xml extends in its positive sense on both sides.
    """
    joints = _free_joints(swim, side, EXTENSION_JOINTS)
    return swim.qvel[:, [j.dofadr[0] for j in joints]].sum(axis=1)


def thrust_split(swim: Swim, *, side: str = "left") -> dict[str, np.ndarray]:
    """The foot's thrust (N) split additively by the source of its web's velocity, each shape (n,).

    The web's centre of pressure c moves at v = v_P + w x (c - P): v_P, the
    translation of the foot's proximal (tarsometatarsal) joint P, the foot
    body's frame origin (held or not); w x (c - P), the foot's rotation
    about it (w its angular velocity, yaw and every leg joint included).
    The blade's force F(v_n) = -beta |v_n| v_n along its normal n is not
    linear in v_n = v_P.n + (w x (c - P)).n, so any split is a choice; this
    one is additive: each part is the thrust times its component's share of
    v_n (0 where v_n = 0, as the force), so the parts sum to the whole to
    rounding. Richards 2008's own split was not found (module docstring).

    Returns:
        {"thrust_N": the recorded thrust (`foot_thrust_N`),
        "translational_N", "rotational_N": its parts}, along the torso's heading.
    """
    from hillmt_mj.model import readback
    from hillmt_mj.physics import muscle

    m = swim.model
    site = m.site(anatomy.FOOT.site.format(side=side)).id
    drag = next(dr for dr in readback.find_drags(m) if dr.site == site)
    foot = m.body(f"{PREFIX}{side}_foot").id
    d = mujoco.MjData(m)
    n = len(swim.time_s)
    v_p, v_rot, normal = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    res = np.zeros(6)
    for k in range(n):
        d.qpos[:], d.qvel[:] = swim.qpos[k], swim.qvel[k]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        # rot:lin at the foot's frame origin, world orientation
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, foot, res, 0)
        v_p[k] = res[3:]
        v_rot[k] = np.cross(res[:3], d.site_xpos[site] - d.xpos[foot])
        normal[k] = d.site_xmat[site].reshape(3, 3) @ np.asarray(drag.normal)
    along_p = np.einsum("ij,ij->i", v_p, normal)
    along_rot = np.einsum("ij,ij->i", v_rot, normal)
    along = along_p + along_rot
    force = muscle.drag_force(along, beta_kg_per_m=drag.beta_kg_per_m) * np.einsum(
        "ij,ij->i", normal, heading(swim)
    )
    moving = along != 0.0
    return {
        "thrust_N": foot_thrust_N(swim)[side],
        "translational_N": force * np.divide(along_p, along, out=np.zeros(n), where=moving),
        "rotational_N": force * np.divide(along_rot, along, out=np.zeros(n), where=moving),
    }


def power_strokes(swim: Swim) -> list[dict]:
    """Each cycle's power stroke under Richards 2008's definition: from its onset to the peak body speed.

    From the left leg's and the body's kinematics, never the excitation
    schedule (assumed definitions: module docstring):
    - onset_s: w(t), the left leg's summed hip + knee + ankle extension
      velocity (`extension_velocity_rad_per_s`), peaks in the cycle; the
      onset is the start of the run of samples around that peak where w
      exceeds ONSET_SHARE (0.1) of it (the cycle's start if w is above it
      there already);
    - extension_end_s: the first sample after the peak where w falls back
      to <= 0 (the summed extension angle peaks), else the cycle's end;
    - extension_angle_rad: the summed extension over it, w's integral (rad);
    - peak_speed_s, peak_speed_m_per_s: the body's peak speed along its
      heading between the onset and the recovery's onset (the first sample
      after the extension where w falls below -ONSET_SHARE of its peak),
      else the cycle's end (s, m/s): the stroke's end (later, the torso's
      speed spikes as the legs fold: not the power stroke's);
    - peak_thrust_share_of_extension: (time of the left foot's peak thrust
      within the extension - onset) / (extension_end - onset) (1);
    - mean_thrust_N: the left foot's thrust averaged over the stroke, onset
      to peak speed (N; None for a stroke of no duration: a held body);
    - thrust_impulse_N_s, translational_thrust_impulse_N_s,
      rotational_thrust_impulse_N_s: the left foot's thrust and its two
      parts (`thrust_split`) integrated over the stroke (N s, trapezoid);
    - forward: whether the body moved forward over the whole cycle (its
      displacement along its heading at the cycle's start > 0).
    A cycle whose leg never extends (w <= 0 throughout) has None for all but forward.

    Returns:
        One dict per cycle.
    """
    t = swim.time_s
    w = extension_velocity_rad_per_s(swim, side="left")
    speed = body_speed_m_per_s(swim)
    split = thrust_split(swim, side="left")
    forward_dir = heading(swim)[:, :2]
    out = []
    for k in _cycles(swim):
        first, last = int(k[0]), int(k[-1])
        moved = float((swim.body_position_m[last] - swim.body_position_m[first]) @ forward_dir[first])
        stroke = dict.fromkeys(STROKE_FIELDS)
        stroke["forward"] = moved > 0.0
        peak = first + int(np.argmax(w[k]))
        if w[peak] > 0.0:
            below = np.flatnonzero(w[first:peak] <= ONSET_SHARE * w[peak])
            onset = first + (int(below[-1]) + 1 if len(below) else 0)
            falls = np.flatnonzero(w[peak : last + 1] <= 0.0)
            end = peak + int(falls[0]) if len(falls) else last
            folds = np.flatnonzero(w[end : last + 1] < -ONSET_SHARE * w[peak])
            recovery = end + int(folds[0]) if len(folds) else last
            fastest = onset + int(np.argmax(speed[onset : recovery + 1]))
            top = onset + int(np.argmax(split["thrust_N"][onset : end + 1]))
            s = slice(onset, fastest + 1)
            duration = float(t[fastest] - t[onset])
            impulse = {name: float(np.trapezoid(v[s], t[s])) for name, v in split.items()}
            stroke.update(
                onset_s=float(t[onset]),
                extension_end_s=float(t[end]),
                extension_angle_rad=float(np.trapezoid(w[onset : end + 1], t[onset : end + 1])),
                peak_speed_s=float(t[fastest]),
                peak_speed_m_per_s=float(speed[fastest]),
                peak_thrust_share_of_extension=(
                    float((t[top] - t[onset]) / (t[end] - t[onset])) if end > onset else None
                ),
                mean_thrust_N=impulse["thrust_N"] / duration if duration > 0 else None,
                thrust_impulse_N_s=impulse["thrust_N"],
                rotational_thrust_impulse_N_s=impulse["rotational_N"],
                translational_thrust_impulse_N_s=impulse["translational_N"],
            )
        out.append(stroke)
    return out


def mirror_geoms(model: mujoco.MjModel) -> set[int]:
    """The mirror plane's geoms in this model (`MIRROR_GEOMS`, one half-plane a leg)."""
    return {model.geom(name).id for name in MIRROR_GEOMS if _has(model.geom, name)}


#: Each leg's contact partners, as `contact_forces` names them.
PARTNERS = ("torso", "mirror", "other_leg")


def contact_forces(swim: Swim) -> dict[str, dict[str, float]]:
    """Each leg's peak normal contact force (N) over the run, per partner: torso, mirror plane, other leg.

    The states replayed as each step's start saw them (as `replay.kinematics`:
    the SEEs' bias callback on, the blades' recorded forces applied by hand),
    MuJoCo's constraint pass gives each contact's normal force
    (mj_contactForce), summed over a pair's contacts at each sample. A leg
    is every geom named "frog_{side}_...".

    Returns:
        side -> partner (`PARTNERS`) -> peak normal force (N; 0 where they never touch).
    """
    from hillmt_mj.control import install
    from hillmt_mj.model import readback

    m = swim.model
    leg = {s: {g for g in range(m.ngeom) if m.geom(g).name.startswith(PREFIX + s + "_")} for s in SIDES}
    torso = {m.geom(PREFIX + "torso_geom").id}
    mirror = mirror_geoms(m)
    peaks = {side: dict.fromkeys(PARTNERS, 0.0) for side in SIDES}
    drags = readback.find_drags(m)
    d = mujoco.MjData(m)
    f6 = np.zeros(6)
    units = replay.tendon_units(m)
    with install.open_loop():  # the SEEs' force; the blades' is set by hand
        for k in range(len(swim.time_s)):
            d.qpos[:], d.qvel[:], d.act[:] = swim.qpos[k], swim.qvel[k], swim.act[k]
            d.xfrc_applied[:] = 0.0
            mujoco.mj_fwdPosition(m, d)
            if not d.ncon:
                continue  # nothing touches: no need for the forces
            mujoco.mj_fwdVelocity(m, d)
            for dr in drags:
                replay.push(d, dr, swim.blade_force_N[m.site(dr.site).name][k])
            replay.finish(m, d, units)
            now = {side: dict.fromkeys(PARTNERS, 0.0) for side in SIDES}
            for i in range(d.ncon):
                pair = set(d.contact.geom[i])
                mujoco.mj_contactForce(m, d, i, f6)
                for side, other in zip(SIDES, SIDES[::-1], strict=True):
                    rest = pair - leg[side] if pair & leg[side] else set()
                    for partner, geoms in (("torso", torso), ("mirror", mirror), ("other_leg", leg[other])):
                        now[side][partner] += float(f6[0]) if rest & geoms else 0.0
            for side in SIDES:
                for partner in PARTNERS:
                    peaks[side][partner] = max(peaks[side][partner], now[side][partner])
    return peaks


def contacts_summary(swim: Swim) -> dict:
    """`hillmt swim --json`'s "contacts": each leg-partner pair's peak force beside the peak foot thrust (N).

    Returns:
        {"pairs": {"{side}-{partner}": {"peak_contact_force_N"}}, "peak_foot_thrust_N" (the larger
        foot's, over the run), "worst_contact_to_thrust_ratio" (the largest pair's peak over it, 1)}.
    """
    peaks = contact_forces(swim)
    thrust = max(float(np.max(v)) for v in foot_thrust_N(swim).values())
    pairs = {
        f"{side}-{partner}": {"peak_contact_force_N": force}
        for side, partners in peaks.items()
        for partner, force in partners.items()
    }
    worst = max(p["peak_contact_force_N"] for p in pairs.values())
    return {
        "pairs": pairs,
        "peak_foot_thrust_N": thrust,
        "worst_contact_to_thrust_ratio": worst / thrust if thrust > 0 else None,
    }


def activation_overlap(swim: Swim) -> list[float]:
    """Per cycle, the share of the period (1) during which an extensor and a flexor are both active.

    A unit is active while its activation exceeds its resting tone's
    (`frog.resting_activation`) by more than ACTIVE_SHARE (5%) of its
    burst's rise (its peak over the run less that rest): a burst, not the
    tone a muscle holds between bursts (a unit never activated never is);
    extensor or flexor is its muscle's `group` in anatomy.MUSCLES. The time
    is the trapezoid of the both-active indicator over the cycle's samples.
    """
    t, period = swim.time_s, swim.frog.period_s
    active = {"extensor": np.zeros(len(t), bool), "flexor": np.zeros(len(t), bool)}
    for prefix, states in swim.states.items():
        spec = spec_of(swim.frog, prefix)
        a = states.activation
        rest = resting_activation(swim.frog, spec)
        rise = float(a.max()) - rest
        if rise > 0.0:
            active[spec.group] |= a - rest > ACTIVE_SHARE * rise
    both = active["extensor"] & active["flexor"]
    return [_duration_s(both[k], t[k]) / period for k in _cycles(swim)]


def ankle_ema_over_run(swim: Swim, *, side: str = "left") -> dict[str, np.ndarray]:
    """The plantaris' ankle EMA over the run, from MuJoCo's MT path on the recorded qpos; each shape (n,).

    r(t) = |dL/dq_ankle|, the MT tendon's row of MuJoCo's tendon Jacobian
    at the ankle's dof (a fixed tendon's coefficient on joints; a spatial
    tendon's, which changes with the pose); R(t), the distance from the
    ankle's axis to the foot web's centre of pressure (its drag site);
    EMA = r / R; gear ratio = 1 / EMA.

    Returns:
        {"time_s", "moment_arm_m", "out_lever_m", "ema", "gear_ratio"}.

    Raises:
        ValueError: the swim has no plantaris on that side or its ankle is held.
    """
    from hillmt_mj.model import readback
    from hillmt_mj.sim import unit_state

    m = swim.model
    units = {u.prefix: u for u in readback.find_units(m)}
    unit = units.get(f"{side}/plantaris/")
    joints = _free_joints(swim, side, ("ankle",))
    if unit is None or not joints:
        raise ValueError(f"ankle_ema_over_run needs the {side} plantaris and a free {side} ankle")
    ankle = joints[0]
    site = m.site(anatomy.FOOT.site.format(side=side)).id
    d = mujoco.MjData(m)
    n = len(swim.time_s)
    arm, lever = np.empty(n), np.empty(n)
    for k in range(n):
        d.qpos[:] = swim.qpos[k]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_tendon(m, d)
        arm[k] = abs(unit_state.tendon_moment_arms(m, d, unit.tendon)[ankle.dofadr[0]])
        offset = d.site_xpos[site] - d.xanchor[ankle.id]
        axis = d.xaxis[ankle.id]
        lever[k] = float(np.linalg.norm(offset - (offset @ axis) * axis))
    ema = arm / lever
    return {
        "time_s": swim.time_s,
        "moment_arm_m": arm,
        "out_lever_m": lever,
        "ema": ema,
        "gear_ratio": np.divide(1.0, ema, out=np.full(n, np.inf), where=ema > 0),
    }


def plantaris_ankle_ema(swim: Swim, strokes: list[dict]) -> dict | None:
    """`hillmt swim --json`'s "plantaris_ankle_ema": its range over the extensions, beside the published.

    Args:
        strokes: `power_strokes(swim)`; the extension phases run from each
            onset_s to its extension_end_s.

    Returns:
        {"min", "max": over the extensions, "at_start": at the first onset (1), "gear_ratio": [1/max,
        1/min], "published", "published_gear_ratio": Richards & Clemente 2013's}, or None (no
        plantaris, no free ankle or no extension).
    """
    phases = [(s["onset_s"], s["extension_end_s"]) for s in strokes if s["onset_s"] is not None]
    try:
        run = ankle_ema_over_run(swim, side="left")
    except ValueError:
        return None
    t = run["time_s"]
    inside = np.zeros(len(t), bool)
    for onset, end in phases:
        inside |= (t >= onset - 1e-12) & (t <= end + 1e-12)
    if not inside.any():
        return None
    ema = run["ema"][inside]
    low, high = float(ema.min()), float(ema.max())
    return {
        "min": low,
        "max": high,
        "at_start": float(run["ema"][int(np.argmin(np.abs(t - phases[0][0])))]),
        "gear_ratio": [1.0 / high, 1.0 / low],
        "published": list(PUBLISHED_ANKLE_EMA),
        "published_gear_ratio": list(PUBLISHED_GEAR_RATIO),
    }


def masses(swim: Swim) -> dict:
    """The frog's real mass and its added masses (kg).

    The feet's added mass (`anatomy.FOOT_ADDED_MASS_KG` each) is lumped into their
    inertials in mjcf/frog.xml, real mass in every direction; the torso's is
    its slides' armature (None with the body fixed: no slides).

    Returns:
        {"body_mass_kg": the model's mass less the feet's added mass,
        "added_mass_kg": {"feet", "torso_x"}, "model_mass_kg"}.
    """
    m = swim.model
    feet = sum(_has(m.body, f"{PREFIX}{side}_foot") for side in SIDES)
    total = float(m.body_mass[1:].sum())
    slides = {
        f"torso_{axis}": float(m.dof_armature[m.joint(PREFIX + axis).dofadr[0]])
        if _has(m.joint, PREFIX + axis)
        else None
        for axis in ("x",)
    }
    return {
        "body_mass_kg": total - feet * anatomy.FOOT_ADDED_MASS_KG,
        "added_mass_kg": {"feet": feet * anatomy.FOOT_ADDED_MASS_KG, **slides},
        "model_mass_kg": total,
    }


def summary_fields(swim: Swim) -> dict:
    """The fields this module adds to `hillmt swim --json` (outputs.summary), "joints" merged there."""
    limits = joint_limits(swim)
    strokes = power_strokes(swim)
    return {
        "joint_limits": limits,
        **worst_limits(limits, swim),
        "power_strokes": strokes,
        "contacts": contacts_summary(swim),
        "activation_overlap_share_of_cycle": max(activation_overlap(swim), default=0.0),
        "plantaris_ankle_ema": plantaris_ankle_ema(swim, strokes),
        "mass": masses(swim),
    }
