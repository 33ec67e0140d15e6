"""The frog's gait under published definitions: limits, contacts, activation overlap, EMA, mass.

Every function reads only a `frog.Swim`, so it measures any frog that
describes (joints held or free, units on joints or spatial tendons, the body
free or fixed), replaying the recorded states in a scratch mjData. The
power strokes (Richards 2008's definitions) are `strokes`'.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hillmt_mj.studies.frog import anatomy, replay
from hillmt_mj.studies.frog.anatomy import SIDES
from hillmt_mj.studies.frog.frog import PREFIX, Swim, resting_activation, spec_of
from hillmt_mj.studies.frog.strokes import cycles, foot_thrust_N, free_joints, has, power_strokes

#: The mirror plane each leg touches where it would touch the other leg (mjcf/frog.xml: a half-plane a leg).
MIRROR_GEOMS = ("frog_mirror_left", "frog_mirror_right")
#: A unit is "active" while its activation exceeds this share of its own peak over the run (1).
ACTIVE_SHARE = 0.05
#: Richards & Clemente (2013): the plantaris' ankle EMA and its gear ratio 1/EMA in frogs.
PUBLISHED_ANKLE_EMA = (0.050, 0.087)
PUBLISHED_GEAR_RATIO = (11.5, 20.0)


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
        for j in free_joints(swim, side):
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


def mirror_geoms(model: mujoco.MjModel) -> set[int]:
    """The mirror plane's geoms in this model (`MIRROR_GEOMS`, one half-plane a leg)."""
    return {model.geom(name).id for name in MIRROR_GEOMS if has(model.geom, name)}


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
            d.qfrc_applied[:] = 0.0
            if swim.applied_N is not None:
                replay.apply_feet(m, d, swim.applied_N[k])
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
    return [_duration_s(both[k], t[k]) / period for k in cycles(swim)]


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
    joints = free_joints(swim, side, ("ankle",))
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
    feet = sum(has(m.body, f"{PREFIX}{side}_foot") for side in SIDES)
    total = float(m.body_mass[1:].sum())
    slides = {
        f"torso_{axis}": float(m.dof_armature[m.joint(PREFIX + axis).dofadr[0]])
        if has(m.joint, PREFIX + axis)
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
