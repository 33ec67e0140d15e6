"""(8): the default Controller's cost on a host of the user's kind, against bare MuJoCo stepping.

A host of 10 cranks, each with a unit on its hinge, a drag site at its rim and
the paper's burst as a schedule: the Controller's whole work (rates, drag,
schedule) in a plain ``mj_step`` loop, timed against the same model stepped
with no callback at all, and against the plain numpy twin.
"""

from __future__ import annotations

import time

import mujoco

import hillmt_mj

#: Target of issue 19: the default Controller at most 3x bare MuJoCo stepping.
TARGET_OVER_BARE = 3.0


def host(n_units: int) -> mujoco.MjModel:
    """n cranks (3 g at 5 cm, RK4 at 1e-4 s), each with a unit at r = 5 mm and drag 0.25 kg/m."""
    spec = mujoco.MjSpec()
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = 1e-4  # s
    spec.option.gravity = [0.0, 0.0, 0.0]
    for i in range(n_units):
        body = spec.worldbody.add_body(name=f"crank{i}", pos=[0.2 * i, 0.0, 0.0])
        body.add_joint(name=f"hinge{i}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.08, 0.0, 0.0], mass=3e-3)
        body.add_site(name=f"rim{i}", pos=[0.0, -0.05, 0.0])
        hillmt_mj.attach(spec, prefix=f"u{i}/", joint=f"hinge{i}", moment_arm_m=0.005)
        hillmt_mj.add_drag(spec, site=f"rim{i}", beta_kg_per_m=0.25)
    return spec.compile()


def controller_cost(*, n_units: int = 10, steps: int = 2000, repeats: int = 3) -> dict:
    """Microseconds a step: bare MuJoCo, the default Controller, its plain twin; best of repeats."""
    m = host(n_units)
    burst = hillmt_mj.Bursts(0.05, 0.1)
    schedules = {f"u{i}/": burst for i in range(n_units)}

    def bare() -> float:
        d = mujoco.MjData(m)
        start = time.perf_counter()
        mujoco.mj_step(m, d, steps)
        return time.perf_counter() - start

    def controlled(compiled: bool) -> float:
        d = mujoco.MjData(m)
        with hillmt_mj.installed(hillmt_mj.Controller(m, excitation=schedules, compiled=compiled), d):
            start = time.perf_counter()
            mujoco.mj_step(m, d, steps)
            return time.perf_counter() - start

    bare_s = min(bare() for _ in range(repeats))
    default_s = min(controlled(True) for _ in range(repeats))
    plain_s = controlled(False)  # once: it is the slow oracle
    return {
        "units": n_units,
        "steps": steps,
        "bare_us_per_step": 1e6 * bare_s / steps,
        "default_us_per_step": 1e6 * default_s / steps,
        "plain_us_per_step": 1e6 * plain_s / steps,
        "default_over_bare": default_s / bare_s,
        "plain_over_bare": plain_s / bare_s,
    }
