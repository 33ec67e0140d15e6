"""(12): MyoSuite's myoLeg with its native muscles made compliant, against its own native step.

The leg model of the myo-sim package (`myo_sim.load_spec("myolegs")`, 80
muscles) on its own integrator and step (Euler, 2 ms), every excitation at
0.2, from qpos0: stepped as it comes (bare MuJoCo, native muscles), with the
triceps surae converted (`make_compliant`, under the default Controller), and
with every leg muscle converted that has a tendon (78: glmax3_l and _r map to
a negative slack length and stay native).
"""

from __future__ import annotations

import time
import warnings

import mujoco

from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.model.compliant import make_compliant

#: Issue 31's targets: the converted triceps at most 1.1x the native step, every leg muscle at most 2x.
TARGET_TRICEPS = 1.1
TARGET_ALL = 2.0
TRICEPS = ("soleus_r", "gasmed_r", "gaslat_r")
#: Muscles whose mapping has no tendon (model/native.py: lengthrange0 - range0 L_opt < 0).
NO_TENDON = ("glmax3_r", "glmax3_l")
EXCITATION = 0.2


def _leg():
    import myo_sim

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")
        return myo_sim.load_spec("myolegs")


def _compile(spec):
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")
        return spec.compile()


def myoleg_cost(*, steps: int = 500, repeats: int = 3) -> dict | None:
    """Microseconds a step of the three models, best of repeats; None without myo-sim installed."""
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
        return time.perf_counter() - start

    def converted(key: str) -> float:
        m, excitations = models[key]
        d = mujoco.MjData(m)
        for i in range(m.nu):
            if m.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_MUSCLE:
                d.ctrl[i] = EXCITATION  # the muscles left native
        for name in excitations:
            d.actuator(name).ctrl = EXCITATION
        with warnings.catch_warnings():
            # Timed on the leg's own options on purpose: the Controller's note that they lie outside
            # the validated range (docs/reuse.md gives the errors there) is not news here.
            warnings.filterwarnings("ignore", message="hillmt_mj: this model runs its muscle-tendon units")
            controller = Controller(m)
        with installed(controller, d):
            start = time.perf_counter()
            mujoco.mj_step(m, d, steps)
            return time.perf_counter() - start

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
