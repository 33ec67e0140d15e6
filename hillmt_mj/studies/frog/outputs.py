"""What a swim gives: `hillmt swim --json`, its strokes, joints, thrust, energy budget and trace table."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hillmt_mj.sim.metrics import summarize
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.frog import anatomy, gait
from hillmt_mj.studies.frog.anatomy import JOINTS, SIDES
from hillmt_mj.studies.frog.frog import PREFIX, Swim, cumulative, joint_name
from hillmt_mj.studies.frog.strokes import EXTENSORS, body_speed_m_per_s, com_speed_m_per_s, foot_thrust_N


def stroke_windows(swim: Swim) -> list[tuple[float, float]]:
    """Each stroke cycle's (start, end) (s)."""
    p = swim.frog.period_s
    return [(k * p, (k + 1) * p) for k in range(swim.frog.strokes)]


def power_stroke(swim: Swim, prefix: str) -> tuple[float, float]:
    """A unit's first power stroke (s): its group's part of the first cycle.

    The extensors' is the extension, from the cycle's start to the flexors'
    onset; the flexors' is the recovery, from their onset to the cycle's end.
    """
    frog = swim.frog
    if swim.states[prefix].params.onset_s == anatomy.EXTENSOR_ONSET_S:
        return (anatomy.EXTENSOR_ONSET_S, frog.flexor_onset_s)
    return (frog.flexor_onset_s, frog.period_s)


def _within(states, start_s: float, end_s: float):
    """The States on [start_s, end_s], their condition ending there."""
    t = states.time_s
    keep = (t >= start_s - 1e-9) & (t <= end_s + 1e-9)
    arrays = {
        f.name: getattr(states, f.name)[keep]
        for f in dataclasses.fields(states)
        if isinstance(getattr(states, f.name), np.ndarray)
    }
    params = dataclasses.replace(states.params, t_end_s=end_s)
    return dataclasses.replace(states, params=params, **arrays)


def max_ce_strain(states) -> float:
    """The unit's largest CE shortening over its rest length lambda0 L_opt (1), over the whole run."""
    p = states.params
    return float(max(0.0, -np.min(states.ce_length_m)) / (p.start_length_ratio * p.optimal_length_m))


def unit_summaries(swim: Swim) -> dict:
    """Each unit's paper metrics within its first power stroke, and its max_ce_strain over the run."""
    out = {}
    for prefix, states in swim.states.items():
        start, end = power_stroke(swim, prefix)
        metrics = summarize(derive(_within(states, start, end))).as_dict()
        out[prefix] = {**metrics, "max_ce_strain": max_ce_strain(states)}
    return out


def joint_ranges(swim: Swim) -> dict:
    """Each leg joint's name to its range over the run and its limits (rad)."""
    m = swim.model
    out = {}
    for side in SIDES:
        for joint in JOINTS:
            name = joint_name(side, joint)
            try:
                j = m.joint(name)
            except KeyError:
                continue  # held
            q = swim.qpos[:, j.qposadr[0]]
            out[name] = {
                "range_rad": [float(q.min()), float(q.max())],
                "limit_rad": [float(m.jnt_range[j.id, 0]), float(m.jnt_range[j.id, 1])],
            }
    return out


def strokes(swim: Swim) -> list[dict]:
    """Each stroke cycle's start and end (s), body displacement (m), peak speed (m/s), thrust impulse (N s).

    The thrust impulse is both feet's, integrated over the cycle (trapezoid).
    """
    t, x = swim.time_s, swim.body_position_m
    speed = body_speed_m_per_s(swim)
    thrust = sum(foot_thrust_N(swim).values())
    out = []
    for start, end in stroke_windows(swim):
        k = (t >= start - 1e-9) & (t <= end + 1e-9)
        first, last = np.flatnonzero(k)[[0, -1]]
        out.append(
            {
                "start_s": float(start),
                "end_s": float(end),
                "displacement_m": float(
                    np.linalg.norm(x[last] - x[first]) * np.sign((x[last] - x[first])[0])
                ),
                "peak_speed_m_per_s": float(np.max(speed[k])),
                "thrust_impulse_N_s": float(np.trapezoid(thrust[k], t[k])),
            }
        )
    return out


#: `validation`'s means over the later strokes: its key -> `strokes.power_strokes`' field.
PER_STROKE = {
    "com_peak_speed_m_per_s": "peak_speed_m_per_s",
    "peak_foot_thrust_N": "peak_thrust_N",
    "mean_foot_thrust_over_stroke_N": "mean_thrust_N",
    "kick_mean_foot_thrust_N": "kick_mean_thrust_N",
    "extension_duration_s": "extension_duration_s",
    "peak_thrust_share_of_extension": "peak_thrust_share_of_extension",
    "peak_thrust_share_of_hip_extension": "peak_thrust_share_of_hip_extension",
    "peak_total_force_share_of_hip_extension": "peak_total_force_share_of_hip_extension",
    "rotational_thrust_impulse_N_s": "rotational_thrust_impulse_N_s",
    "translational_thrust_impulse_N_s": "translational_thrust_impulse_N_s",
    "recovery_speed_rise_m_per_s": "recovery_speed_rise_m_per_s",
    "recovery_rise_knee_from_flexion_limit_rad": "recovery_rise_knee_from_flexion_limit_rad",
    "recovery_rise_knee_peak_flexion_speed_rad_per_s": "recovery_rise_knee_peak_flexion_speed_rad_per_s",
    "recovery_rise_knee_peak_extension_speed_rad_per_s": "recovery_rise_knee_peak_extension_speed_rad_per_s",
    "recovery_feet_drag_impulse_N_s": "recovery_feet_drag_impulse_N_s",
    "recovery_feet_added_mass_impulse_N_s": "recovery_feet_added_mass_impulse_N_s",
    "recovery_other_drag_impulse_N_s": "recovery_other_drag_impulse_N_s",
    **{f"{m}_peak_mt_shortening_over_v_max": f"{m}_peak_mt_shortening_over_v_max" for m in EXTENSORS},
    **{f"{j}_{w}": f"{j}_{w}" for j in JOINTS for w in ("excursion_rad", "peak_speed_rad_per_s")},
}


def validation(swim: Swim, power_strokes: list[dict]) -> dict:
    """The numbers docs/frog/FROG.md sets beside published frogs (SI), the left foot's.

    Each is under the published definition (`strokes.power_strokes`: the
    stroke runs from its onset to the peak centre-of-mass speed, Richards
    2008): the mean over every stroke after the first (the first starts from
    rest; with one stroke, that stroke's), and for the peak COM speed, the
    peak foot thrust and the recovery's rise in speed their least and largest
    over those strokes too.
    """
    later = [s for s in power_strokes[1:] if s["onset_s"] is not None] or [
        s for s in power_strokes if s["onset_s"] is not None
    ]

    def values(key: str) -> list[float]:
        return [s[key] for s in later if s[key] is not None]

    out = {key: float(np.mean(values(field))) if values(field) else None for key, field in PER_STROKE.items()}
    for key, field, unit in (
        ("com_peak_speed", "peak_speed_m_per_s", "m_per_s"),
        ("peak_foot_thrust", "peak_thrust_N", "N"),
        ("recovery_speed_rise", "recovery_speed_rise_m_per_s", "m_per_s"),
    ):
        for name, pick in (("min", min), ("max", max)):
            out[f"{key}_{name}_{unit}"] = float(pick(values(field))) if values(field) else None
    speed = out["com_peak_speed_m_per_s"]
    out["com_peak_speed_body_lengths_per_s"] = None if speed is None else speed / anatomy.BODY_LENGTH_M
    return out


def summary(swim: Swim) -> dict:
    """The `hillmt swim --json` object (SI units)."""
    x = swim.body_position_m
    speed = float(np.max(body_speed_m_per_s(swim)))
    extra = gait.summary_fields(swim)
    limits = extra.pop("joint_limits")
    joints = {name: {**joint, **limits[name]} for name, joint in joint_ranges(swim).items()}
    return {
        "units": unit_summaries(swim),
        "joints": joints,
        "strokes": strokes(swim),
        "body": swim.frog.body,
        "body_length_m": anatomy.BODY_LENGTH_M,
        "body_displacement_m": float(x[-1, 0] - x[0, 0]),
        "body_peak_speed_m_per_s": speed,
        "body_peak_speed_body_lengths_per_s": speed / anatomy.BODY_LENGTH_M,
        "validation": validation(swim, extra["power_strokes"]),
        "period_s": swim.frog.period_s,
        "ankle_ema": swim.frog.ankle_ema,
        "timestep_s": swim.frog.timestep_s,
        "stiff_modes": stiff_modes(swim),
        **extra,
    }


def stiff_modes(swim: Swim) -> dict:
    """Each unit's CE stiff mode times the step, against RK4's stability limit, over the swim's samples.

    The rate is `muscle.ce_relaxation_rate_per_s` at each sample's force,
    activation and force-length factor; RK4 holds it while rate x dt <=
    `anatomy.RK4_REAL_LIMIT` (2.785). Past it the step amplifies the CE's
    length error instead of damping it (a stretched, almost inactive CE:
    anatomy.RESTING_FORCE_N). Read at the samples (every `frog.SAMPLE_S`), not every step.

    Returns:
        {"rk4_limit", "worst_rate_times_step" (1), "worst_unit", "units": prefix ->
        {"max_rate_times_step" (1), "at_s" (s), "share_of_samples_past_rk4_limit" (1)}}.
    """
    from hillmt_mj.physics import muscle as law

    dt = swim.frog.timestep_s
    units = {}
    for prefix, states in swim.states.items():
        m = states.params
        scale = law.capacity_scale(states.ce_length_m, states.ce_work_J, **law.extension_arguments(m))
        rate = law.ce_relaxation_rate_per_s(
            derive(states).mt_force_N,
            states.activation,
            f_max_N=m.f_max_N,
            v_max_m_per_s=m.v_max_m_per_s,
            stiffness_N_per_m=m.stiffness_N_per_m,
            capacity_scale=scale,
        )
        z = rate * dt
        k = int(np.argmax(z))
        units[prefix] = {
            "max_rate_times_step": float(z[k]),
            "at_s": float(states.time_s[k]),
            "share_of_samples_past_rk4_limit": float(np.mean(z > anatomy.RK4_REAL_LIMIT)),
        }
    worst = max(units, key=lambda p: units[p]["max_rate_times_step"])
    return {
        "rk4_limit": anatomy.RK4_REAL_LIMIT,
        "worst_rate_times_step": units[worst]["max_rate_times_step"],
        "worst_unit": worst,
        "units": units,
    }


@dataclasses.dataclass(frozen=True)
class Budget:
    """Where the CEs' work went, as running totals over the swim (J), each shape (n,).

    ce_work_J = see_energy_J + kinetic_J + spring_J + damping_J + drag_J +
    added_mass_J + limit_J + residual_J, every unit and blade summed.

    Attributes:
        time_s: sample times (s).
        ce_work_J: net work of every CE (time integral of CE power).
        see_energy_J: elastic energy held in every SEE.
        kinetic_J: kinetic energy of the frog, the torso's added mass (its slide's
            armature) in, the feet's out (their kinetic energy is the water's, in added_mass_J).
        spring_J: energy held in the joints' passive springs.
        damping_J: energy the joints' passive damping took.
        drag_J: energy the water took through every blade element.
        added_mass_J: energy the water took through the feet's acceleration reaction
            (`water`; negative while it gives it back).
        limit_J: energy the soft joint limits took (negative while they give it back).
        residual_J: what the others leave unexplained: integration error.
    """

    time_s: np.ndarray
    ce_work_J: np.ndarray
    see_energy_J: np.ndarray
    kinetic_J: np.ndarray
    spring_J: np.ndarray
    damping_J: np.ndarray
    drag_J: np.ndarray
    added_mass_J: np.ndarray
    limit_J: np.ndarray
    residual_J: np.ndarray

    @property
    def closure(self) -> float:
        """max |residual| over max |CE work| (1): 0 for a budget that closes exactly."""
        return float(np.max(np.abs(self.residual_J)) / np.max(np.abs(self.ce_work_J)))

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame({f.name: getattr(self, f.name) for f in dataclasses.fields(self)})


def budget(swim: Swim) -> Budget:
    """The swim's energy budget (see `Budget`), from its traces and kinetics."""
    t, k = swim.time_s, swim.kinetics
    traces = [derive(s) for s in swim.states.values()]
    parts = {
        "ce_work_J": cumulative(sum(tr.ce_power_W for tr in traces), t),
        "see_energy_J": sum(tr.elastic_energy_J for tr in traces),
        "kinetic_J": k["kinetic_J"] - k["kinetic_J"][0],
        "spring_J": k["spring_J"] - k["spring_J"][0],
        "damping_J": cumulative(k["damping_W"], t),
        "drag_J": cumulative(k["drag_W"], t),
        "added_mass_J": cumulative(k["added_mass_W"], t),
        "limit_J": cumulative(k["limit_W"], t),
    }
    residual = parts["ce_work_J"] - sum(v for name, v in parts.items() if name != "ce_work_J")
    return Budget(time_s=t, residual_J=residual, **parts)


def clearances_m(swim: Swim, *, every: int = 50) -> dict[str, float]:
    """The smallest gap over the swim (m) between the torso and each leg segment, and between the legs.

    Uses MuJoCo's geom distance (negative when two geoms overlap). The thigh
    is jointed to the torso at its surface, so it is checked against the
    other leg only; the shank, which starts at the knee, keeps the knee clear.
    """
    m = swim.model
    d = mujoco.MjData(m)
    torso = m.geom(PREFIX + "torso_geom").id
    segments = ("thigh_geom", "shank_geom", "tarsus_geom", "web")
    fromto = np.zeros(6)
    out = {}
    pairs = [
        (f"torso-{side}_{s}", torso, m.geom(f"{PREFIX}{side}_{s}").id) for side in SIDES for s in segments[1:]
    ]
    pairs += [
        (f"left_{a}-right_{b}", m.geom(f"{PREFIX}left_{a}").id, m.geom(f"{PREFIX}right_{b}").id)
        for a in segments
        for b in segments
    ]
    for k in range(0, len(swim.time_s), every):
        d.qpos[:] = swim.qpos[k]
        mujoco.mj_kinematics(m, d)
        for name, g1, g2 in pairs:
            gap = mujoco.mj_geomDistance(m, d, g1, g2, 0.05, fromto)
            out[name] = min(out.get(name, np.inf), gap)
    return {name: float(v) for name, v in out.items()}


def foot_paths_m(swim: Swim, *, every: int = 1) -> dict[str, np.ndarray]:
    """Each foot web's centre of pressure in the torso's frame (m), (x forward, y left), shape (n, 2)."""
    m = swim.model
    d = mujoco.MjData(m)
    torso = m.body(PREFIX + "torso").id
    sites = {side: m.site(anatomy.FOOT.site.format(side=side)).id for side in SIDES}
    rows = range(0, len(swim.time_s), every)
    out = {side: np.empty((len(rows), 2)) for side in SIDES}
    for i, k in enumerate(rows):
        d.qpos[:] = swim.qpos[k]
        mujoco.mj_kinematics(m, d)
        frame = d.xmat[torso].reshape(3, 3)
        for side, site in sites.items():
            out[side][i] = (frame.T @ (d.site_xpos[site] - d.xpos[torso]))[:2]
    return out


def trace_frame(swim: Swim, *, every: int = 1):
    """One table of the swim: time, the body, each foot's thrust, each joint, each unit's traces."""
    import pandas as pd

    rows = slice(None, None, every)
    columns = {
        "time_s": swim.time_s[rows],
        "body_x_m": swim.body_position_m[rows, 0],
        "body_y_m": swim.body_position_m[rows, 1],
        "body_speed_m_per_s": body_speed_m_per_s(swim)[rows],
        "com_speed_m_per_s": com_speed_m_per_s(swim)[rows],
    }
    for side, thrust in foot_thrust_N(swim).items():
        columns[f"{side}_foot_thrust_N"] = thrust[rows]
    for name in joint_ranges(swim):
        columns[name + "_rad"] = swim.qpos[rows, swim.model.joint(name).qposadr[0]]
    for prefix, states in swim.states.items():
        frame = derive(states).to_frame().drop(columns="time_s")
        columns.update({prefix + c: frame[c].to_numpy()[rows] for c in frame.columns})
    return pd.DataFrame(columns)
