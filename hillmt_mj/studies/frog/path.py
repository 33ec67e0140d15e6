"""The plantaris along a spatial tendon over knee, ankle and tarsometatarsal joint (mjcf/frog.xml).

Each leg's `frog_{side}_plantaris_path` runs through six sites on its
segments' +y side: two 1 mm either side of the knee's axis, just behind it
(a small knee flexor); one on the back of the shank, 15 mm above the ankle;
the heel, a point on the tarsus' line `heel_offset_m` behind the ankle's
axis; two 1 mm either side of the tarsometatarsal axis, 1.82 mm to its
plantar side. Every straight piece crosses one joint, so each joint's
moment arm r = -dL/dq depends on that joint's angle alone. Sites only, no
wrapping geoms: a straight piece between two sites cannot change sides as
a wrap can.

The heel is the ASSUMPTION that makes the ankle's arm change with the pose:
a point at e behind the axis gives r close to e sin(theta), theta the
ankle's included angle. `set_heel` places it so that r in the start pose is
Frog.ankle_ema times `anatomy.ANKLE_OUT_LEVER_M`.

Measured (MuJoCo's ten_J, each joint swept over its whole range, 301
angles, with the other joints at the start pose and again at the extended
pose: the same to 1e-15 m; tests/test_frog_path.py):
- knee -0.998 to -0.187 mm (-0.984 in the start pose; the joint-attached
  plantaris' -1 mm), tarsometatarsal +1.368 to +1.820 mm (+1.499 in the
  start pose; +1.5 mm), hip 0;
- ankle, largest (= the heel's offset) near a right angle, smallest at
  full extension: EMA 0.05, heel 3.15 mm: +0.51 to +3.15 mm; EMA 0.07,
  heel 4.76 mm: +0.89 to +4.76 mm (EMA 0.027-0.145 of the 32.8 mm
  out-lever); EMA 0.087, heel 6.35 mm: +1.39 to +6.35 mm.
Over a swim (EMA 0.07, 3 strokes, `gait.plantaris_ankle_ema`, r over the
ankle-to-web distance): 0.050-0.150 at a 0.5 s period, gear ratio 6.7-19.9,
against Richards & Clemente's 0.05-0.087 (gear ratio 11.5-20): the heel's
geometry, not tuned (FROG.md; the top is near a right angle).
The swim on the path, the default (3 strokes, the flexors' resting tone twice
the extensors', `anatomy.FLEXOR_TONE_RATIO`): stroke displacements 0.23 s:
49.9, 30.6, 23.6 mm; 0.3 s: 52.2, 34.1, 31.6; 0.5 s: 58.6, 40.8, 37.7
(ten strokes: steady at 37.5); 0.7 s: 64.7, 44.1, 41.5; no contact; the
knee alone past a limit, 0.04 rad at most. With equal tones the glide's pose
drifted: the ankle unfolded (the arm near a right angle is twice its
start's), and the second stroke went backwards (0.5 s: 80, -3.1, 42 mm;
0.7 s: 95, -30, 50), strokes 3-10 forward; lowering the plantaris' tone
alone to 0.05 N also swam (73, 30, 74 mm), and so did an ankle flexor 1.5
times as strong, but twice as strong its tarsi struck the mirror plane at
15 times the peak foot thrust: the gait was decided by where the glide left
the legs, which the flexors' postural tone now fixes.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from hillmt_mj.model.files import ModelError
from hillmt_mj.sim.unit_state import tendon_moment_arms
from hillmt_mj.studies.frog import anatomy

#: The path's sites in order, "{side}" filled in (mjcf/frog.xml).
SITES = tuple(
    "frog_{side}_plantaris_" + name
    for name in ("knee_proximal", "knee_distal", "shank", "heel", "tmt_proximal", "tmt_distal")
)
HEEL = SITES[3]
#: The site the heel's piece starts from, on the shank.
SHANK = SITES[2]


def tendon_name(side: str) -> str:
    """The path's spatial tendon in mjcf/frog.xml, e.g. frog_left_plantaris_path."""
    return f"frog_{side}_plantaris_path"


@functools.cache
def _start_pose_geometry(xml: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The left leg's ankle axis (1), shank site from the ankle (m) and heel direction (1), start pose.

    Each shape (3,), world frame. The right leg is the mirror image; the
    heel's offset lies on the tarsus' axis, so it is the same on both sides.
    """
    m = mujoco.MjModel.from_xml_path(xml)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    ankle = m.joint("frog_left_ankle").id
    shank = d.site_xpos[m.site(SHANK.format(side="left")).id] - d.xanchor[ankle]
    tarsus = m.body("frog_left_tarsus").id
    backwards = d.xmat[tarsus].reshape(3, 3) @ np.array([-1.0, 0.0, 0.0])
    return d.xaxis[ankle].copy(), shank, backwards


def heel_offset_m(ankle_arm_m: float, *, xml: str) -> float:
    """The heel's distance behind the ankle's axis (m) for the ankle arm `ankle_arm_m` in the start pose.

    The piece from the shank site S (at w from the ankle's axis) to the heel
    H = e u (u the tarsus' backward direction) has the ankle arm
    e |a . (u x w)| / |w - e u|; setting it to r gives the quadratic
    e^2 (c^2 - r^2) + 2 r^2 (u . w) e - r^2 |w|^2 = 0, c = |a . (u x w)|.

    Raises:
        ModelError: no heel behind the ankle gives that arm (r >= c).
    """
    axis, w, u = _start_pose_geometry(xml)
    c = abs(float(axis @ np.cross(u, w)))
    r2 = ankle_arm_m * ankle_arm_m
    if not 0.0 < ankle_arm_m < c:
        raise ModelError(
            f"no heel gives the plantaris an ankle arm of {ankle_arm_m * 1e3:.3g} mm in the start pose"
        )
    uw, ww = float(u @ w), float(w @ w)
    return (-r2 * uw + np.sqrt(r2 * r2 * uw * uw + r2 * ww * (c * c - r2))) / (c * c - r2)


def set_heel(spec: mujoco.MjSpec, *, ankle_arm_m: float, xml: str) -> float:
    """Move both heels to give the ankle arm `ankle_arm_m` (m) in the start pose; returns the offset (m)."""
    offset = heel_offset_m(ankle_arm_m, xml=xml)
    for side in anatomy.SIDES:
        spec.site(HEEL.format(side=side)).pos = [-offset, 0.0, 0.0]
    return offset


def prepare(spec: mujoco.MjSpec, *, used: bool, ankle_arm_m: float, xml: str) -> bool:
    """Set both heels for `ankle_arm_m` (m) where the plantaris goes on its paths; else delete the paths.

    Without a unit on them the model is the joint-attached frog's. Returns `used`.
    """
    if used:
        set_heel(spec, ankle_arm_m=ankle_arm_m, xml=xml)
    else:
        for side in anatomy.SIDES:
            spec.delete(spec.tendon(tendon_name(side)))
    return used


def moment_arms_m(m: mujoco.MjModel, d: mujoco.MjData, tendon: int) -> np.ndarray:
    """A tendon's moment arms r = -dL/dq at d's pose (m per dof unit), shape (nv,); d's kinematics done."""
    return -tendon_moment_arms(m, d, tendon)
