"""(11): De Groote units on spatial tendons under the default Controller, against bare MuJoCo stepping.

A host of 10 two-hinge arms, each with a flexor routed as a spatial tendon
over a wrapping cylinder at its elbow and a De Groote unit on it
(`attach(tendon=...)`), each with a burst as its schedule: the Controller's
whole work (the units' rates and MT forces at every RK4 stage) in a plain
``mj_step`` loop, timed against the same model stepped with no callback at
all (its units then inert: their states hold and their actuators' user
bias is 0, while MuJoCo still computes every tendon and its wrapping).
"""

from __future__ import annotations

import time

import mujoco

from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.control.schedule import Bursts
from hillmt_mj.model.components import attach
from hillmt_mj.params import Muscle

#: Target of issue 30: the default Controller at most 1.3x bare stepping.
TARGET_OVER_BARE = 1.3

_ARM = """
<mujoco>
  <option timestep="1e-4" integrator="RK4" gravity="0 0 0"/>
  <worldbody>
    <site name="origin" pos="-0.05 0.03 0"/>
    <body name="upper">
      <joint name="shoulder" axis="0 0 1" armature="1e-3"/>
      <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.005" mass="0.02"/>
      <geom name="wrap" type="cylinder" pos="0.1 0 0" size="0.012 0.01" contype="0" conaffinity="0"/>
      <site name="side" pos="0.1 0.03 0"/>
      <body name="forearm" pos="0.1 0 0">
        <joint name="elbow" axis="0 0 1" armature="1e-3"/>
        <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.004" mass="0.01"/>
        <site name="insertion" pos="0.04 0.008 0"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="flexor">
      <site site="origin"/><geom geom="wrap" sidesite="side"/><site site="insertion"/>
    </spatial>
  </tendon>
</mujoco>
"""


def host(n_units: int) -> mujoco.MjModel:
    """n wrapped arms side by side, each with a De Groote unit on its spatial flexor."""
    spec = mujoco.MjSpec()
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = 1e-4  # s
    spec.option.gravity = [0.0, 0.0, 0.0]
    arm = mujoco.MjSpec.from_string(_ARM)
    length0 = float(arm.compile().tendon_length0[0])
    muscle = Muscle(
        law="degroote2016",
        f_max_N=10.0,
        v_max_m_per_s=0.3,
        optimal_fiber_length_m=0.03,
        tendon_slack_length_m=length0 - 0.029,
    )
    for i in range(n_units):
        frame = spec.worldbody.add_frame(pos=[0.3 * i, 0.0, 0.0])
        spec.attach(mujoco.MjSpec.from_string(_ARM), prefix=f"arm{i}/", frame=frame)
        attach(spec, prefix=f"u{i}/", tendon=f"arm{i}/flexor", params=muscle)
    return spec.compile()


def tendon_cost(*, n_units: int = 10, steps: int = 2000, repeats: int = 3) -> dict:
    """Microseconds a step, bare MuJoCo and the default Controller: best of interleaved repeats.

    Wall time, and this process's CPU time besides: on a shared machine the
    CPU time leaves out the waits for a core, which move the wall time by
    tens of percent between runs.
    """
    m = host(n_units)
    schedules = {f"u{i}/": Bursts(0.01, 0.1) for i in range(n_units)}

    def timed(step) -> tuple[float, float]:
        wall, cpu = time.perf_counter(), time.process_time()
        step()
        return time.perf_counter() - wall, time.process_time() - cpu

    def bare() -> tuple[float, float]:
        d = mujoco.MjData(m)
        return timed(lambda: mujoco.mj_step(m, d, steps))

    def controlled() -> tuple[float, float]:
        d = mujoco.MjData(m)
        with installed(Controller(m, excitation=schedules), d):
            return timed(lambda: mujoco.mj_step(m, d, steps))

    controlled()  # the compiled plan's first call, outside the timing
    pairs = [(bare(), controlled()) for _ in range(repeats)]
    bare_s = min(b[0] for b, _ in pairs)
    default_s = min(c[0] for _, c in pairs)
    bare_cpu = min(b[1] for b, _ in pairs)
    default_cpu = min(c[1] for _, c in pairs)
    return {
        "units": n_units,
        "steps": steps,
        "bare_us_per_step": 1e6 * bare_s / steps,
        "default_us_per_step": 1e6 * default_s / steps,
        "default_over_bare": default_s / bare_s,
        "cpu_default_over_bare": default_cpu / bare_cpu if bare_cpu > 0.0 else float("nan"),
    }
