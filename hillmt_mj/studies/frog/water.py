"""The feet's added mass as an acceleration reaction along the web's normal (issue 41).

The water a foot's web accelerates pushes back on it along the web's normal n
alone: F = -m_a (a . n) n at the web's centre of pressure, m_a = C_a rho V
(`anatomy.FOOT_ADDED_MASS_KG`, the paper's 3 g virtual foot less the foot's
0.525 g), a that point's acceleration in the world frame, the water at rest.
Moving edge-on, along the web, the foot carries no water. With the wake rule
(`frog.Frog(added_mass="shed")`, the default) it acts only while the web
speeds that water up, f (v . n) <= 0 (v the point's velocity, f = F . n):
when the web slows along its normal, the water it set moving goes on into the
wake (a shed vortex) instead of pushing the foot, and so the body, on; the
reaction is then 0. So the water only takes energy through it and never hands
momentum back to the frog.

How it is applied, and why so. MuJoCo has no mass that acts along one axis
of a body: a body's mass is a scalar, and its ellipsoid fluid model
(`fluidshape="ellipsoid"`) adds no force proportional to acceleration
(measured: a 0.525 g plate at rest under 1 mN along its normal accelerates
at exactly F/m with it on). So m_a comes out of the foot's inertial
(`frog.build_spec`) and the reaction is an applied force, like the drag. It
depends on the acceleration it causes: an algebraic loop. An explicit force
from the last evaluation's acceleration, -m_a (a_prev . n) n, is a feedback
whose gain is m_a over the foot's effective mass along n (`feedback_gains`:
5.2 in the start pose, past 1), so it diverges (measured: the swim with it
stopped at 0.1 ms, four steps in, on MuJoCo's bad-acceleration warning).
`ImplicitReaction` solves the loop in each evaluation instead.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hillmt_mj.studies.frog import anatomy
from hillmt_mj.studies.frog.anatomy import SIDES


def foot_sites(m: mujoco.MjModel) -> list[int]:
    """The model's foot web sites (`anatomy.FOOT`), left then right."""
    return [m.site(anatomy.FOOT.site.format(side=side)).id for side in SIDES]


def drop_added_mass(spec: mujoco.MjSpec, side: str) -> None:
    """The foot's inertial without its added mass: the plate's own, at its own centre.

    mjcf/frog.xml's inertial is the plate (its own mass, at the web geom's
    centre) and m_a at the web site, about their common centre; taking the
    point mass out moves the centre to the plate's and, by the parallel-axis
    theorem, removes both bodies' offsets from the inertia across the foot's
    long (local x) axis, on which both lie.
    """
    foot = spec.body(f"frog_{side}_foot")
    web = spec.geom(f"frog_{side}_web")
    site = spec.site(anatomy.FOOT.site.format(side=side))
    m_a, total = anatomy.FOOT_ADDED_MASS_KG, float(foot.mass)
    own = total - m_a
    plate, point = np.asarray(web.pos, dtype=float), np.asarray(site.pos, dtype=float)
    centre = np.asarray(foot.ipos, dtype=float)
    inertia = np.asarray(foot.inertia, dtype=float).copy()
    offsets = own * np.sum((plate - centre) ** 2) + m_a * np.sum((point - centre) ** 2)
    inertia[1:] -= offsets  # y and z: both points lie on the local x axis
    foot.mass, foot.ipos, foot.inertia = own, plate, inertia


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


def feedback_gains(m: mujoco.MjModel, d: mujoco.MjData, *, added_mass_kg: float) -> dict[str, float]:
    """The lagged-acceleration feedback's gain (spectral radius, 1), were the reaction applied explicitly.

    At d's pose (mj_forward done), with M the mass matrix of a model whose
    feet carry their own mass only and J_n the web sites' Jacobians along
    their normals: -m_a (a_prev . n) n from the last evaluation's acceleration
    feeds a_prev back through M^-1 m_a J_n' J_n ("explicit"). Below 1 a lag
    decays; above, it grows each evaluation.
    """
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    jacp, jdot = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    rows = []
    for site in foot_sites(m):
        jacp, _, n = _point_terms(m, d, site, jacp, jdot)
        rows.append(n @ jacp)
    jn = np.array(rows)
    loop = np.linalg.solve(full, added_mass_kg * jn.T @ jn)
    return {"explicit": float(np.max(np.abs(np.linalg.eigvals(loop))))}


#: `ImplicitReaction`'s probe force along each web's normal (N): small beside the feet's
#: tens of mN, large beside the constraint solver's tolerance (its response is linear in it).
PROBE_N = 1e-3


class ImplicitReaction:
    """The `then=` callback: F = -m_a (a . n) n on each web, a that same evaluation's acceleration.

    The feet carry only their own mass (`frog.build_spec` takes m_a out of
    their inertials), and the water's reaction is an applied force, like the
    drag, at the web's centre of pressure. It depends on the acceleration it
    causes (an algebraic loop), so it is solved, not lagged: each evaluation
    it runs the rest of MuJoCo's forward pass (actuation, acceleration,
    constraints) once with no reaction, giving b0_i = n_i . a_i, then once per
    foot with a probe force along n_j, giving the response G_ij = d(n_i . a_i)
    / d f_j (the constraint solver's included: a joint on its soft stop answers
    a push too; with no constraint active, G = n J M^-1 J' n exactly, from the
    mass matrix), and sets f = -m_a (I + m_a G)^-1 b0, so that f_i = -m_a n_i .
    a_i holds for the acceleration MuJoCo then computes with it (to the
    solver's tolerance and G's linearity: `consistency` measures it). Lagging
    a instead, -m_a (a_prev . n) n, is a feedback of gain m_a G', above 1 at
    the frog's feet (`feedback_gains`' "explicit": 5.2) and diverges.

    With shed, the web carries its water only while it speeds it up along its
    normal, f_i (v_i . n_i) <= 0: where the solved f_i would push the web on
    (the web slowing, its water going on into the wake as a shed vortex) f_i is
    0 and the other foot's is solved again, so the water never hands its
    momentum back to the frog. Without, the reaction is a potential flow's:
    the water's momentum m_a (v . n) n comes back when the web stops.

    It writes d.qfrc_applied (J' F at each web site; the Controller owns the
    drag bodies' xfrc_applied rows), and `log`s each foot's force at each
    sample's step start, for the replay (`replay.kinematics(applied=...)`).

    Args:
        model: the frog, its feet without m_a in their inertials.
        added_mass_kg: m_a, each foot's (kg).
        shed: the web sheds its water while it slows along its normal.
        sample_every: steps between the samples whose forces `log` keeps.
    """

    def __init__(self, model: mujoco.MjModel, *, added_mass_kg: float, shed: bool, sample_every: int = 1):
        self.model = model
        self.added_mass_kg = added_mass_kg
        self.shed = shed
        self.sample_every = sample_every
        self.sites = foot_sites(model)
        # Each web's chain of dofs, root to foot: the left and right feet's sums then run over the
        # same terms in the same order, so that a mirrored frog's two feet stay equal to the bit.
        self.chains = [chain_dofs(model, site) for site in self.sites]
        self._jacp = [np.zeros((3, model.nv)) for _ in self.sites]
        self._jdot = [np.zeros((3, model.nv)) for _ in self.sites]
        #: sample index -> each foot's force (N, world frame, shape (2, 3)) at that sample's step start.
        self.log: dict[int, np.ndarray] = {}

    def _along(self, m, d, pushes, normals, bias) -> np.ndarray:
        """Each web's acceleration along its normal (m/s^2) with qfrc_applied = pushes (nv)."""
        d.qfrc_applied[:] = pushes
        mujoco.mj_fwdAcceleration(m, d)
        mujoco.mj_fwdConstraint(m, d)
        return np.array(
            [n @ (j[:, c] @ d.qacc[c]) for j, n, c in zip(self._jacp, normals, self.chains, strict=True)]
        ) + np.asarray(bias)

    def _spread(self, m, parts) -> np.ndarray:
        """sum_i J_i' n_i f_i (nv) from each foot's parts, J_i' n_i f_i over its chain."""
        out = np.zeros(m.nv)
        for c, part in zip(self.chains, parts, strict=True):
            out[c] += part
        return out

    def solve(self, m: mujoco.MjModel, d: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, list]:
        """(f, n, J'n): each foot's force along its normal (N), f_i = -m_a n_i . a_i (class docstring),
        its normal (world) and J_i' n_i over its chain; leaves d.qfrc_applied 0."""
        normals, bias, pulls, speeds = [], [], [], []
        for i, site in enumerate(self.sites):
            jacp, jdot, n = _point_terms(m, d, site, self._jacp[i], self._jdot[i])
            c = self.chains[i]
            normals.append(n)
            bias.append(float(n @ (jdot[:, c] @ d.qvel[c])))
            pulls.append(jacp[0, c] * n[0] + jacp[1, c] * n[1] + jacp[2, c] * n[2])
            speeds.append(float(n @ (jacp[:, c] @ d.qvel[c])))
        mujoco.mj_fwdActuation(m, d)
        b0 = self._along(m, d, np.zeros(m.nv), normals, bias)
        feet = len(self.sites)
        response = np.empty((feet, feet))
        if d.nefc == 0:  # no constraint answers: the response is the mass matrix's alone, n J M^-1 J' n
            solved = np.empty((feet, m.nv))
            mujoco.mj_solveM(
                m,
                d,
                solved,
                np.array(
                    [
                        self._spread(m, [p if k == j else 0.0 * p for k, p in enumerate(pulls)])
                        for j in range(feet)
                    ]
                ),
            )
            for i, (p, c) in enumerate(zip(pulls, self.chains, strict=True)):
                response[i] = [float(p @ solved[j, c]) for j in range(feet)]
        else:
            for j in range(feet):
                push = self._spread(m, [PROBE_N * p if k == j else 0.0 * p for k, p in enumerate(pulls)])
                response[:, j] = (self._along(m, d, push, normals, bias) - b0) / PROBE_N
        free = np.ones(feet, dtype=bool)
        f = np.zeros(feet)
        for _ in range(feet + 1):
            f[:] = 0.0
            k = np.flatnonzero(free)
            f[k] = _solve_mirrored(
                np.eye(len(k)) + self.added_mass_kg * response[np.ix_(k, k)], -self.added_mass_kg * b0[k]
            )
            pushing_on = free & (f * np.array(speeds) > 0.0)
            if not self.shed or not pushing_on.any():
                break
            free &= ~pushing_on
        d.qfrc_applied[:] = 0.0
        return f, np.array(normals), pulls

    def __call__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if m.nv != self.model.nv:
            return  # another model under the same Controller: not the frog's
        f, normals, pulls = self.solve(m, d)
        d.qfrc_applied[:] = self._spread(m, [p * fi for p, fi in zip(pulls, f, strict=True)])
        #: The last evaluation's forces (N, world, (2, 3)) and whether a constraint answered the probes.
        self.last, self.constrained = f[:, None] * normals, d.nefc > 0
        # RK4 calls at t, t + h/2 (twice) and t + h; a step's own start comes last at its time.
        half_steps = round(2.0 * d.time / m.opt.timestep)
        if half_steps % 2 == 0 and (half_steps // 2) % self.sample_every == 0:
            self.log[half_steps // 2 // self.sample_every] = f[:, None] * normals

    def applied(self, n: int) -> np.ndarray:
        """Each foot's logged force at samples 0..n-1 (N, world frame), shape (n, 2, 3), left then right.

        Raises:
            ValueError: a sample was never logged.
        """
        missing = [k for k in range(n) if k not in self.log]
        if missing:
            raise ValueError(f"no acceleration reaction logged at sample {missing[0]}")
        return np.stack([self.log[k] for k in range(n)])


def chain_dofs(m: mujoco.MjModel, site: int) -> np.ndarray:
    """The dofs a site moves with, root to the site's body (MuJoCo's dof tree)."""
    body = m.site_bodyid[site]
    while m.body_dofnum[body] == 0 and body > 0:
        body = m.body_parentid[body]
    dof, chain = m.body_dofadr[body] + m.body_dofnum[body] - 1, []
    while dof >= 0:
        chain.append(int(dof))
        dof = m.dof_parentid[dof]
    return np.array(chain[::-1], dtype=int)


def _solve_mirrored(a: np.ndarray, r: np.ndarray) -> np.ndarray:
    """a x = r for up to two unknowns by Cramer's rule: swapping them swaps x exactly (a mirrored frog)."""
    if len(r) == 0:
        return np.zeros(0)
    if len(r) == 1:
        return r / a[0, 0]
    if len(r) == 2:
        det = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
        return np.array([a[1, 1] * r[0] - a[0, 1] * r[1], a[0, 0] * r[1] - a[1, 0] * r[0]]) / det
    return np.linalg.solve(a, r)


def consistency(m: mujoco.MjModel, d: mujoco.MjData, forces: np.ndarray, *, added_mass_kg: float) -> float:
    """How far the applied forces are from -m_a (a . n) n with the acceleration they gave (N).

    forces: each foot's applied force (N, world, (2, 3)); d: after mj_forward with them.
    Returns the largest |f_i + m_a n_i . a_i| over the feet.
    """
    worst = 0.0
    jacp, jdot = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    for site, force in zip(foot_sites(m), forces, strict=True):
        _, _, n = _point_terms(m, d, site, jacp, jdot)
        a = site_acceleration(m, d, site, d.qacc)
        worst = max(worst, abs(float(force @ n) + added_mass_kg * float(a @ n)))
    return worst
