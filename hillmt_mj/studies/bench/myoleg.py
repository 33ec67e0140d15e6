"""(12): MyoSuite's myoLeg with its native muscles made compliant, against its own native step.

The leg model of the myo-sim package (`myo_sim.load_spec("myolegs")`, 80
muscles) on its own integrator and step (Euler, 2 ms), every excitation at
0.2, from qpos0: stepped as it comes (bare MuJoCo, native muscles), with the
triceps surae converted (`make_compliant`, under the default Controller), and
with every leg muscle converted that has a tendon (78: glmax3_l and _r map to
a negative slack length and stay native). The units take the implicit step
(`physics.unit_step`), the Controller's choice on Euler.

Each timed run is checked to have run: `d.time` reached the steps' end (MuJoCo
resets the data on a divergence and goes on from 0), no MuJoCo warning was
raised, and every state is finite. A run that fails the check gives no ratio.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.model.compliant import make_compliant
from hillmt_mj.model.notices import empty_prefix_quiet

#: Issue 31's and 38's targets: the converted triceps at most 1.1x the native step, every leg muscle
#: at most 2x (38 aims for 1.5x).
TARGET_TRICEPS = 1.1
TARGET_ALL = 2.0
TRICEPS = ("soleus_r", "gasmed_r", "gaslat_r")
#: Muscles whose mapping has no tendon (model/native.py: lengthrange0 - range0 L_opt < 0).
NO_TENDON = ("glmax3_r", "glmax3_l")
EXCITATION = 0.2


def _leg():
    import myo_sim

    with empty_prefix_quiet():
        return myo_sim.load_spec("myolegs")


def _compile(spec):
    with empty_prefix_quiet():
        return spec.compile()


class NotRunError(RuntimeError):
    """A timed run did not run as timed: reset, warned or not finite."""


def _check_ran(m: mujoco.MjModel, d: mujoco.MjData, steps: int, key: str) -> None:
    warned = {mujoco.mjtWarning(i).name: w.number for i, w in enumerate(d.warning) if w.number}
    end = steps * m.opt.timestep
    finite = bool(np.isfinite(d.act).all() and np.isfinite(d.qpos).all())
    if warned or abs(d.time - end) > 1e-9 * end or not finite:
        raise NotRunError(
            f"(12) {key}: the timed run did not run: d.time = {d.time:g} s of {end:g} s, MuJoCo warnings"
            f" {warned or 'none'}, finite states {finite}"
        )


def myoleg_cost(*, steps: int = 500, repeats: int = 3) -> dict | None:
    """Microseconds a step of the three models, best of repeats; None without myo-sim installed.

    Raises:
        NotRunError: a timed run reset, warned or went non-finite.
    """
    try:
        import myo_sim  # noqa: F401
    except ImportError:
        return None
    native = _compile(_leg())
    names = [native.actuator(i).name for i in range(native.nu)]
    models = {"native": native}
    for key, muscles in (("triceps", list(TRICEPS)), ("all", [n for n in names if n not in NO_TENDON])):
        spec = _leg()
        table = make_compliant(spec, muscles=muscles, model=native)
        models[key] = (_compile(spec), list(table["excitation_actuator"]))

    def bare() -> float:
        d = mujoco.MjData(native)
        d.ctrl[:] = EXCITATION
        start = time.perf_counter()
        mujoco.mj_step(native, d, steps)
        elapsed = time.perf_counter() - start
        _check_ran(native, d, steps, "native")
        return elapsed

    def converted(key: str) -> float:
        m, excitations = models[key]
        d = mujoco.MjData(m)
        for i in range(m.nu):
            if m.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_MUSCLE:
                d.ctrl[i] = EXCITATION  # the muscles left native
        for name in excitations:
            d.actuator(name).ctrl = EXCITATION
        controller = Controller(m)
        with installed(controller, d):
            start = time.perf_counter()
            mujoco.mj_step(m, d, steps)
            elapsed = time.perf_counter() - start
        _check_ran(m, d, steps, key)
        return elapsed

    times = {"native": [], "triceps": [], "all": []}
    for _ in range(repeats):  # interleaved: the machine's noise falls on all three alike
        times["native"].append(bare())
        times["triceps"].append(converted("triceps"))
        times["all"].append(converted("all"))
    best = {k: min(v) for k, v in times.items()}
    return {
        "steps": steps,
        "timestep_s": native.opt.timestep,
        "integrator": mujoco.mjtIntegrator(native.opt.integrator).name,
        "units_all": len(models["all"][1]),
        "native_us_per_step": 1e6 * best["native"] / steps,
        "triceps_us_per_step": 1e6 * best["triceps"] / steps,
        "all_us_per_step": 1e6 * best["all"] / steps,
        "triceps_over_native": best["triceps"] / best["native"],
        "all_over_native": best["all"] / best["native"],
    }
