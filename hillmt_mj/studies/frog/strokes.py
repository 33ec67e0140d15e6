"""The frog's power strokes under Richards (2008)'s definitions: speed, thrust, its split, the joints.

Every function reads only a `frog.Swim`. Richards (2008, J Exp Biol
211:3181-3194) could be read in its abstract and its figure legends only (the
journal's pages). The Fig. 3 legend defines the stroke: "Each stroke was
defined as the period of positive COM acceleration (i.e. the period between
the onset of swimming and peak COM velocity)"; the abstract: "A blade element
approach was used to estimate thrust produced by both translational and
rotational components of foot velocity", and net thrust impulse "from
rotational foot motion ... ranging from 6.1 to 29.3 N ms, compared with a
range of -7.0 to 4.1 N ms from foot translation". How the onset is read and
where the foot's rotation is taken about were NOT found; the definitions here
are stated in each function.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hillmt_mj.studies.frog import anatomy
from hillmt_mj.studies.frog.anatomy import JOINTS, SIDES
from hillmt_mj.studies.frog.frog import PREFIX, Swim, joint_name

#: A stroke's onset: the summed extension velocity rises through this share of its cycle's peak (1).
ONSET_SHARE = 0.1
#: The leg joints whose extension velocities sum to the leg's extension (`power_strokes`).
EXTENSION_JOINTS = ("hip", "knee", "ankle")
#: `power_strokes`' fields other than "forward", each None for a cycle with no extension.
STROKE_FIELDS = tuple(
    "onset_s extension_end_s hip_extension_end_s extension_duration_s extension_angle_rad"
    " peak_speed_s peak_speed_m_per_s peak_thrust_N peak_thrust_share_of_extension"
    " peak_thrust_share_of_hip_extension peak_total_force_share_of_hip_extension"
    " mean_thrust_N kick_mean_thrust_N thrust_impulse_N_s recovery_speed_rise_m_per_s"
    " recovery_speed_rise_start_s recovery_speed_rise_end_s recovery_rise_knee_from_flexion_limit_rad"
    " recovery_rise_knee_peak_flexion_speed_rad_per_s recovery_rise_knee_peak_extension_speed_rad_per_s"
    " recovery_feet_drag_impulse_N_s recovery_feet_added_mass_impulse_N_s recovery_other_drag_impulse_N_s"
    " rotational_thrust_impulse_N_s translational_thrust_impulse_N_s".split()
) + tuple(f"{j}_{what}" for j in JOINTS for what in ("excursion_rad", "peak_speed_rad_per_s"))
#: The left leg's extensors whose MT shortening speed `power_strokes` sets beside their V_max.
EXTENSORS = ("plantaris", "hip_extensor", "knee_extensor")
STROKE_FIELDS += tuple(f"{name}_peak_mt_shortening_over_v_max" for name in EXTENSORS)


def heading(swim: Swim) -> np.ndarray:
    """The torso's forward direction in the world (x, y, 0) at every sample, shape (n, 3).

    Always +x: the torso slides along x alone (the kick is symmetric, mjcf/frog.xml).
    """
    return np.tile([1.0, 0.0, 0.0], (len(swim.time_s), 1))


def foot_thrust_N(swim: Swim) -> dict[str, np.ndarray]:
    """Each foot's thrust (N): the water's drag on its web along the torso's heading, shape (n,)."""
    forward = heading(swim)
    return {
        side: np.einsum("ij,ij->i", swim.blade_force_N[anatomy.FOOT.site.format(side=side)], forward)
        for side in SIDES
    }


def foot_reaction_N(swim: Swim) -> dict[str, np.ndarray]:
    """Each foot's acceleration reaction along the torso's heading (N), shape (n,) (`water`)."""
    if swim.reaction_force_N is None:
        raise ValueError("the swim has no acceleration reaction recorded (frog.simulate records one)")
    forward = heading(swim)
    return {
        side: np.einsum("ij,ij->i", swim.reaction_force_N[anatomy.FOOT.site.format(side=side)], forward)
        for side in SIDES
    }


def body_speed_m_per_s(swim: Swim) -> np.ndarray:
    """The torso's speed along its heading (m/s), shape (n,)."""
    v = np.concatenate([swim.body_velocity_m_per_s, np.zeros((len(swim.time_s), 1))], axis=1)
    return np.einsum("ij,ij->i", v, heading(swim))


def com_speed_m_per_s(swim: Swim) -> np.ndarray:
    """The frog's centre of mass's speed along the torso's heading (m/s), shape (n,).

    MuJoCo's subtree velocity of the root body (mj_subtreeVel, `replay.Replay`),
    the feet's added mass left out: the water is not the frog.

    Raises:
        ValueError: the swim has none recorded.
    """
    if swim.com_velocity_m_per_s is None:
        raise ValueError("the swim has no centre-of-mass velocity recorded (frog.simulate records it)")
    return np.einsum("ij,ij->i", swim.com_velocity_m_per_s, heading(swim))


def free_joints(swim: Swim, side: str, joints=JOINTS):
    """The side's leg joints the model still has (held ones are welded away), as MjModel joint views."""
    m = swim.model
    return [m.joint(joint_name(side, j)) for j in joints if has(m.joint, joint_name(side, j))]


def has(find, name: str) -> bool:
    """Whether the model holds the object `find` (model.joint, .geom, .body) looks up by name."""
    try:
        find(name)
    except KeyError:
        return False
    return True


def cycles(swim: Swim) -> list[np.ndarray]:
    """Each stroke cycle's sample indices, [k period, (k + 1) period] (the last sample shared)."""
    t, p = swim.time_s, swim.frog.period_s
    return [np.flatnonzero((t >= k * p - 1e-9) & (t <= (k + 1) * p + 1e-9)) for k in range(swim.frog.strokes)]


def extension_velocity_rad_per_s(swim: Swim, *, side: str = "left") -> np.ndarray:
    """The leg's summed extension velocity (rad/s), shape (n,): hip + knee + ankle qvel, the free ones.

    Every leg joint of mjcf/frog.xml extends in its positive sense on both sides.
    """
    joints = free_joints(swim, side, EXTENSION_JOINTS)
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
    """Each cycle's power stroke under Richards 2008's definition: from its onset to the peak COM speed.

    From the left leg's and the centre of mass's kinematics, never the
    excitation schedule (module docstring):
    - onset_s: w(t), the left leg's summed hip + knee + ankle extension
      velocity (`extension_velocity_rad_per_s`), peaks in the cycle; the
      onset is the start of the run of samples around that peak where w
      exceeds ONSET_SHARE (0.1) of it (the cycle's start if w is above it
      there already);
    - extension_end_s: the first sample after the peak where w falls back
      to <= 0 (the summed extension angle peaks), else the cycle's end;
      extension_duration_s: from the onset to it (s);
    - hip_extension_end_s: the hip's full extension, the first sample after
      the hip's fastest extension where its velocity falls to <= 0, else the
      cycle's end (s);
    - extension_angle_rad: the summed extension over the extension, w's integral (rad);
    - {joint}_excursion_rad, {joint}_peak_speed_rad_per_s: each left leg
      joint's extension from the onset to extension_end (rad, positive
      extending) and its fastest extension between them (rad/s);
    - peak_speed_s, peak_speed_m_per_s: the centre of mass's peak speed along
      the heading (`com_speed_m_per_s`) between the onset and the recovery's
      onset (the first sample after the extension where w falls below
      -ONSET_SHARE of its peak), else the cycle's end: the stroke's end;
    - peak_thrust_N: the left foot's peak thrust over the extension (N);
    - peak_thrust_share_of_extension, ..._of_hip_extension: (its time -
      onset) over (extension_end - onset), or over (hip_extension_end -
      onset) (1); peak_total_force_share_of_hip_extension: the same for the
      foot's drag plus its acceleration reaction (`foot_reaction_N`), the
      whole force of the water on the web; None where there is no reaction;
    - mean_thrust_N: the left foot's thrust averaged over the stroke, onset
      to peak speed; kick_mean_thrust_N: over the extension (N; None for no duration);
    - thrust_impulse_N_s, translational_thrust_impulse_N_s,
      rotational_thrust_impulse_N_s: the left foot's thrust and its two
      parts (`thrust_split`) integrated over the stroke (N s, trapezoid);
    - recovery_speed_rise_m_per_s: the centre of mass's largest rise in
      speed from the stroke's end (its peak) to the cycle's end, the
      recovery and glide: max over t1 < t2 of v(t2) - v(t1) (m/s; 0 where it
      only slows; Gal & Blake 1988: a frog's body slows through recovery);
      recovery_speed_rise_start_s, recovery_speed_rise_end_s: when that rise
      starts (its lowest speed) and ends (its highest) (s);
      recovery_rise_knee_from_flexion_limit_rad: the left knee's angle at the
      end of its fold (its most flexed over the rise) less its flexion limit
      (rad; 0 at the limit, negative past it);
      recovery_rise_knee_peak_flexion_speed_rad_per_s: its fastest flexion
      from the rise's start to that sample (rad/s, positive flexing): what it
      folds into its tissue and limit with;
      recovery_rise_knee_peak_extension_speed_rad_per_s: its fastest extension
      from there to the rise's end (rad/s): how fast it rebounds;
    - recovery_feet_drag_impulse_N_s, recovery_feet_added_mass_impulse_N_s,
      recovery_other_drag_impulse_N_s: over that rise (from its lowest to its
      highest speed), the impulse along the heading (N s) of both feet's drag,
      of both feet's acceleration reaction (`foot_reaction_N`; with the rigid
      added mass, -m_a times the web's acceleration) and of every other blade:
      what speeds the centre of mass up (None without a reaction recorded);
    - {muscle}_peak_mt_shortening_over_v_max: each left extensor's (EXTENSORS)
      fastest MT shortening over the extension over its CE's V_max (1): past
      1 the joints move faster than the CE can shorten (None without states);
    - forward: whether the body moved forward over the whole cycle (its
      displacement along its heading at the cycle's start > 0).
    A cycle whose leg never extends (w <= 0 throughout) has None for all but forward.

    Returns:
        One dict per cycle.
    """
    t = swim.time_s
    w = extension_velocity_rad_per_s(swim, side="left")
    speed = com_speed_m_per_s(swim)
    split = thrust_split(swim, side="left")
    total = split["thrust_N"] + foot_reaction_N(swim)["left"] if swim.reaction_force_N is not None else None
    joints = {j.name.removeprefix(f"{PREFIX}left_"): j for j in free_joints(swim, "left")}
    forward_dir = heading(swim)[:, :2]
    out = []
    for k in cycles(swim):
        first, last = int(k[0]), int(k[-1])
        moved = float((swim.body_position_m[last] - swim.body_position_m[first]) @ forward_dir[first])
        stroke = dict.fromkeys(STROKE_FIELDS)
        stroke["forward"] = moved > 0.0
        peak = first + int(np.argmax(w[k]))
        if w[peak] <= 0.0:
            out.append(stroke)
            continue
        below = np.flatnonzero(w[first:peak] <= ONSET_SHARE * w[peak])
        onset = first + (int(below[-1]) + 1 if len(below) else 0)
        end = _falls(w, peak, last)
        folds = np.flatnonzero(w[end : last + 1] < -ONSET_SHARE * w[peak])
        recovery = end + int(folds[0]) if len(folds) else last
        fastest = onset + int(np.argmax(speed[onset : recovery + 1]))
        hip_end = end
        if "hip" in joints:
            hip_v = swim.qvel[:, joints["hip"].dofadr[0]]
            hip_end = _falls(hip_v, onset + int(np.argmax(hip_v[onset : last + 1])), last)
        top = onset + int(np.argmax(split["thrust_N"][onset : end + 1]))
        s = slice(onset, fastest + 1)
        duration = float(t[fastest] - t[onset])
        impulse = {name: float(np.trapezoid(v[s], t[s])) for name, v in split.items()}
        kick = slice(onset, end + 1)
        for name, j in joints.items():
            q, v = swim.qpos[:, j.qposadr[0]], swim.qvel[:, j.dofadr[0]]
            stroke[f"{name}_excursion_rad"] = float(q[end] - q[onset])
            stroke[f"{name}_peak_speed_rad_per_s"] = float(np.max(v[kick]))
        stroke.update(
            onset_s=float(t[onset]),
            extension_end_s=float(t[end]),
            hip_extension_end_s=float(t[hip_end]),
            extension_duration_s=float(t[end] - t[onset]),
            extension_angle_rad=float(np.trapezoid(w[kick], t[kick])),
            peak_speed_s=float(t[fastest]),
            peak_speed_m_per_s=float(speed[fastest]),
            peak_thrust_N=float(split["thrust_N"][top]),
            peak_thrust_share_of_extension=_share(t, onset, top, end),
            peak_thrust_share_of_hip_extension=_share(t, onset, top, hip_end),
            peak_total_force_share_of_hip_extension=(
                None if total is None else _share(t, onset, onset + int(np.argmax(total[kick])), hip_end)
            ),
            mean_thrust_N=impulse["thrust_N"] / duration if duration > 0 else None,
            kick_mean_thrust_N=(
                float(np.trapezoid(split["thrust_N"][kick], t[kick]) / (t[end] - t[onset]))
                if end > onset
                else None
            ),
            thrust_impulse_N_s=impulse["thrust_N"],
            rotational_thrust_impulse_N_s=impulse["rotational_N"],
            translational_thrust_impulse_N_s=impulse["translational_N"],
        )
        rise, low, high = _largest_rise(speed[fastest : last + 1])
        window = fastest + np.array([low, high])
        stroke.update(
            recovery_speed_rise_m_per_s=rise,
            recovery_speed_rise_start_s=float(t[window[0]]),
            recovery_speed_rise_end_s=float(t[window[1]]),
        )
        if "knee" in joints:
            knee = joints["knee"]
            q, v = swim.qpos[:, knee.qposadr[0]], swim.qvel[:, knee.dofadr[0]]
            folded = window[0] + int(np.argmin(q[window[0] : window[1] + 1]))  # the fold's end
            stroke["recovery_rise_knee_from_flexion_limit_rad"] = float(
                q[folded] - swim.model.jnt_range[knee.id, 0]
            )
            stroke["recovery_rise_knee_peak_flexion_speed_rad_per_s"] = float(
                -np.min(v[window[0] : folded + 1])
            )
            stroke["recovery_rise_knee_peak_extension_speed_rad_per_s"] = float(
                np.max(v[folded : window[1] + 1])
            )
        _recovery_impulses(swim, stroke, window)
        for name in EXTENSORS:
            states = swim.states.get(f"left/{name}/")
            if states is not None:
                shortening = -states.mt_velocity_m_per_s[kick].min() / states.params.v_max_m_per_s
                stroke[f"{name}_peak_mt_shortening_over_v_max"] = float(shortening)
        out.append(stroke)
    return out


def _largest_rise(v: np.ndarray) -> tuple[float, int, int]:
    """max over i <= j of v[j] - v[i] (v's units, 0 for a v that never rises), and that i and j."""
    if not len(v):
        return 0.0, 0, 0
    rise = v - np.minimum.accumulate(v)
    j = int(np.argmax(rise))
    return float(rise[j]), int(np.argmin(v[: j + 1])), j


def _recovery_impulses(swim: Swim, stroke: dict, window: np.ndarray) -> None:
    """Fill `stroke`'s recovery impulses (N s, along the heading) over samples window[0]..window[1]."""
    if swim.reaction_force_N is None:
        return
    t = swim.time_s[window[0] : window[1] + 1]
    forward = heading(swim)[window[0] : window[1] + 1]
    feet = {anatomy.FOOT.site.format(side=side) for side in SIDES}

    def impulse(forces) -> float:
        along = sum(np.einsum("ij,ij->i", f[window[0] : window[1] + 1], forward) for f in forces)
        return float(np.trapezoid(along, t)) if len(t) > 1 else 0.0

    stroke["recovery_feet_drag_impulse_N_s"] = impulse([swim.blade_force_N[f] for f in feet])
    stroke["recovery_feet_added_mass_impulse_N_s"] = impulse(list(swim.reaction_force_N.values()))
    stroke["recovery_other_drag_impulse_N_s"] = impulse(
        [f for name, f in swim.blade_force_N.items() if name not in feet]
    )


def _falls(v: np.ndarray, peak: int, last: int) -> int:
    """The first sample from peak to last where v is <= 0, else last."""
    falls = np.flatnonzero(v[peak : last + 1] <= 0.0)
    return peak + int(falls[0]) if len(falls) else last


def _share(t: np.ndarray, onset: int, at: int, end: int) -> float | None:
    """(t[at] - t[onset]) / (t[end] - t[onset]) (1); None for an empty span."""
    return float((t[at] - t[onset]) / (t[end] - t[onset])) if end > onset else None
