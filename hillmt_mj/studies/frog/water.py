"""The feet's added mass as an acceleration reaction along the web's normal (issue 41).

The water a foot's web accelerates pushes back on it along the web's normal n
alone: F = -m_a (a . n) n at the web's centre of pressure, m_a = C_a rho V
(`anatomy.FOOT_ADDED_MASS_KG`, the paper's 3 g virtual foot less the foot's
0.525 g), a that point's acceleration in the world frame, the water at rest.
Moving edge-on, along the web, the foot carries no water. And only while the
web speeds that water up, (a . n)(v . n) >= 0 (v the point's velocity): when
the web slows along its normal, the water it set moving goes on into the
wake (a shed vortex) instead of pushing the foot, and so the body, on; the
reaction is then 0. So the water only takes energy through it, m_a (a . n)(v . n)
>= 0, and never hands momentum back to the frog.

How it is applied, and why so. MuJoCo has no mass that acts along one axis
of a body: a body's mass is a scalar, and its ellipsoid fluid model
(`fluidshape="ellipsoid"`) adds no force proportional to acceleration
(measured: a 0.525 g plate at rest under 1 mN along its normal accelerates
at exactly F/m with it on). An explicit force -m_a (a_prev . n) n from the
last evaluation's acceleration is a feedback whose gain is m_a over the
foot's effective mass along n without it: `feedback_gains` measures 5.2 in
the start pose and fully extended, past 1, so it diverges (measured: the
default swim with it, the feet's inertial down to their own 0.525 g, stopped
at 0.1 ms, four steps in, on MuJoCo's bad-acceleration warning). Instead m_a stays in the foot's
inertial at the web's centre (mjcf/frog.xml), where MuJoCo's mass matrix
carries it implicitly in every direction, and `AccelerationReaction`, a
`then=` callback of the Controller, gives back its part across the normal:
+m_a (a - (a . n) n), from the last evaluation's acceleration (d.qacc when
the callback runs), and all of it, +m_a a, while the web slows along its
normal. Converged, the two sum to -m_a (a . n) n, or to 0. That feedback's
gain is below 1 (its matrix is (M + m_a J'J)^-1 m_a J_t'J_t, or with J in
place of J_t, M positive definite, so every eigenvalue is B / (A + B) with
A > 0: 0.72 measured in the start pose, 0.34-0.37 fully extended, for the
part across the normal), so the lag decays within a few evaluations (four a
step) instead of growing.

Not the frog's default (`frog.Frog.acceleration_reaction`): FROG.md measures
the swim with it beside the rigid mass.

It writes qfrc_applied (the Controller writes only ctrl and the drag bodies'
xfrc_applied rows) and logs each foot's force at each sample's step start, so
that a replay (`replay.kinematics`) applies the same force.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hillmt_mj.studies.frog import anatomy
from hillmt_mj.studies.frog.anatomy import SIDES


def foot_sites(m: mujoco.MjModel) -> list[int]:
    """The model's foot web sites (`anatomy.FOOT`), left then right."""
    return [m.site(anatomy.FOOT.site.format(side=side)).id for side in SIDES]


def _point_terms(m: mujoco.MjModel, d: mujoco.MjData, site: int, jacp: np.ndarray, jdot: np.ndarray):
    """The site's translational Jacobian and its time derivative (3 x nv), and its normal (world)."""
    mujoco.mj_jacSite(m, d, jacp, None, site)
    mujoco.mj_jacDot(m, d, jdot, None, d.site_xpos[site], m.site_bodyid[site])
    normal = d.site_xmat[site].reshape(3, 3) @ np.asarray(anatomy.FOOT.normal)
    return jacp, jdot, normal


def site_acceleration(m: mujoco.MjModel, d: mujoco.MjData, site: int, qacc: np.ndarray) -> np.ndarray:
    """A site's world-frame acceleration (m/s^2) for the joint accelerations qacc: J qacc + dJ/dt qvel.

    Needs d's kinematics and velocities (mj_fwdPosition, mj_fwdVelocity).
    """
    jacp, jdot = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jacp, None, site)
    mujoco.mj_jacDot(m, d, jdot, None, d.site_xpos[site], m.site_bodyid[site])
    return jacp @ qacc + jdot @ d.qvel


class AccelerationReaction:
    """The `then=` callback: the feet's rigid added mass given back across each web's normal.

    Every call it sets d.qfrc_applied to sum over the feet of J' m_a (a - (a . n) n),
    a = J d.qacc + dJ/dt qvel from the last evaluation's acceleration, v = J qvel,
    or J' m_a a where the web slows along its normal, (a . n)(v . n) < 0 (module docstring).

    Args:
        model: the frog (its feet carry m_a at their web sites).
        added_mass_kg: m_a, each foot's (kg).
        sample_every: steps between the samples whose forces `log` keeps.
    """

    def __init__(self, model: mujoco.MjModel, *, added_mass_kg: float, sample_every: int = 1):
        self.model = model
        self.added_mass_kg = added_mass_kg
        self.sample_every = sample_every
        self.sites = foot_sites(model)
        self._jacp, self._jdot = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        #: sample index -> each foot's force (N, world frame, shape (2, 3)) at that sample's step start.
        self.log: dict[int, np.ndarray] = {}

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if m.nv != self.model.nv:
            return  # another model under the same Controller: not the frog's
        qfrc = np.zeros(m.nv)
        forces = np.empty((len(self.sites), 3))
        for i, site in enumerate(self.sites):
            jacp, jdot, n = _point_terms(m, d, site, self._jacp, self._jdot)
            a = jacp @ d.qacc + jdot @ d.qvel
            along = float(a @ n)
            carried = along * float(n @ (jacp @ d.qvel)) >= 0.0  # the web speeds its water up
            forces[i] = self.added_mass_kg * (a - along * n if carried else a)
            qfrc += jacp.T @ forces[i]
        d.qfrc_applied[:] = qfrc
        # RK4 calls at t, t + h/2 (twice) and t + h; a step's own start comes last at its time.
        half_steps = round(2.0 * d.time / m.opt.timestep)
        if half_steps % 2 == 0 and (half_steps // 2) % self.sample_every == 0:
            self.log[half_steps // 2 // self.sample_every] = forces

    def applied(self, n: int) -> np.ndarray:
        """Each foot's logged force at samples 0..n-1 (N, world frame), shape (n, 2, 3), left then right.

        Raises:
            ValueError: a sample was never logged.
        """
        missing = [k for k in range(n) if k not in self.log]
        if missing:
            raise ValueError(f"no acceleration reaction logged at sample {missing[0]}")
        return np.stack([self.log[k] for k in range(n)])


def feedback_gains(m: mujoco.MjModel, d: mujoco.MjData, *, added_mass_kg: float) -> dict[str, float]:
    """The lagged-acceleration feedback's gain (spectral radius, 1) of each way to apply the reaction.

    At d's pose (mj_forward done), with M the mass matrix as built (m_a in each
    foot's inertial) and J, J_n, J_t the web sites' Jacobians (all, along the
    normal, across it):
    - "explicit": the mass out of the inertial, -m_a (a_prev . n) n applied:
      (M - m_a J'J)^-1 m_a J_n'J_n;
    - "rigid_minus_tangential" (`AccelerationReaction` while the web speeds its
      water up): (M)^-1 m_a J_t'J_t;
    - "rigid_minus_all" (while it slows: the water left in the wake): (M)^-1 m_a J'J.
    Below 1 a lag decays; above, it grows each evaluation.
    """
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    jn, jt, jall = (np.zeros((0, m.nv)) for _ in range(3))
    jacp, jdot = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for site in foot_sites(m):
        jacp, _, n = _point_terms(m, d, site, jacp, jdot)
        along = n @ jacp
        across = jacp - np.outer(n, along)
        jn, jt, jall = np.vstack([jn, along]), np.vstack([jt, across]), np.vstack([jall, jacp])
    bare = full - added_mass_kg * jall.T @ jall

    def radius(matrix, feedback):
        return float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(matrix, feedback)))))

    return {
        "explicit": radius(bare, added_mass_kg * jn.T @ jn),
        "rigid_minus_tangential": radius(full, added_mass_kg * jt.T @ jt),
        "rigid_minus_all": radius(full, added_mass_kg * jall.T @ jall),
    }
