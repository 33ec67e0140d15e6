"""Plain helpers that more than one test module uses; not a test module (pytest collects nothing here).

No test module imports another (tests/test_architecture.py checks it): what
two of them share lives here, or as a fixture in tests/conftest.py.

- `HILLMT`, `hillmt`: the installed console script, run as a user would.
- `CONDITIONS`, `crank_host`, `run_host`: a host of the test's own, built with
  MjSpec, with a unit on each hinge (tests/test_reuse.py, tests/test_compiled.py).
- `FORCE_LENGTH`, `DEACTIVATION`, `BOTH`: the muscle extensions' switches
  (tests/test_extension_laws.py, tests/test_muscle_extensions.py).
- `stop_with_recorded_parts`: a running sweep stopped once it has parts that
  a resume keeps, for the tests that kill one (tests/test_durability.py,
  tests/test_reliability.py).
- `ENERGY`, `as_committed_before_energy`, `cells_as_committed_before_energy`: a made sweep
  table compared with one committed before its `energy_residual_1` column (tests/test_sweep.py,
  tests/test_install.py, tests/test_run_end.py).
"""

import csv
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time

import mujoco

import hillmt_mj
from hillmt_mj.params import Params
from hillmt_mj.sim import energy, mjstep

# --- the console script -------------------------------------------------------------------

# The script installed beside this interpreter, else the one on PATH.
_BESIDE = pathlib.Path(sys.executable).with_name("hillmt")
HILLMT = str(_BESIDE) if _BESIDE.exists() else shutil.which("hillmt")


def hillmt(*args):
    """Run `hillmt ARGS...`; the finished process, its output as text."""
    assert HILLMT, "the hillmt console script is not installed (pip install -e .)"
    return subprocess.run([HILLMT, *args], capture_output=True, text=True, timeout=300)


# --- a host of the test's own: one crank per condition ------------------------------------

DT_S = 1e-4
#: Short runs: the kick and its recoil are over by 0.35 s.
T_END_S = 0.35
CONDITIONS = [
    Params(t_end_s=T_END_S),  # Xenopus: between
    Params(mass_kg=3e-3, beta_kg_per_m=2.5e-4, ema=0.025, t_end_s=T_END_S),  # amplifying
    Params(mass_kg=0.03, beta_kg_per_m=2.5, ema=0.025, t_end_s=T_END_S),  # attenuating
]


def crank_host(conditions, *, quat=(1.0, 0.0, 0.0, 0.0), timestep_s=DT_S) -> mujoco.MjSpec:
    """One crank per condition, each with a unit on its hinge and drag at its rim."""
    spec = mujoco.MjSpec()
    spec.option.timestep = timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = [0.0, 0.0, 0.0]
    for i, p in enumerate(conditions):
        big_r = p.out_lever_m
        frame = spec.worldbody.add_frame(pos=[0.3 * i, 0.0, 0.0], quat=list(quat))
        crank = frame.add_body(name=f"crank{i}")
        crank.add_joint(name=f"hinge{i}", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0])
        inertia = p.mass_kg * big_r**2  # kg m^2
        crank.mass, crank.inertia, crank.explicitinertial = p.mass_kg, [inertia] * 3, True
        crank.add_site(name=f"rim{i}", pos=[0.0, -big_r, 0.0])
        hillmt_mj.attach(spec, prefix=f"u{i}/", params=p, joint=f"hinge{i}", moment_arm_m=p.in_lever_m)
        hillmt_mj.add_drag(spec, site=f"rim{i}", beta_kg_per_m=p.beta_kg_per_m)
    return spec


def run_host(m, clock: Params, *, controller=None):
    """Step a host under the paper's excitation; qpos, qvel, act per sample."""
    d = mujoco.MjData(m)
    controller = controller or hillmt_mj.Controller(m)
    if hasattr(controller, "bind"):
        controller.bind(d)  # so that a compiled one can take its drag back out
    return (d, *mjstep.record(m, d, controller, clock=clock))


# --- the muscle extensions' switches ------------------------------------------------------

FORCE_LENGTH = {"force_length": True, "start_length_ratio": 1.1}
DEACTIVATION = {"shortening_deactivation": True, "deactivation_coefficient": 2.0}
BOTH = FORCE_LENGTH | DEACTIVATION


# --- a sweep stopped where a test needs it -------------------------------------------------


def _recorded_parts(parts_dir: pathlib.Path) -> list[str]:
    """The parts the manifest records whose files are on disk (the manifest is replaced atomically)."""
    from hillmt_mj.sweeps.folder import MANIFEST

    try:
        recorded = json.loads((parts_dir / MANIFEST).read_text())["parts"]
    except (OSError, ValueError, KeyError, TypeError):  # not written yet
        return []
    return sorted(name for name in recorded if (parts_dir / name).is_file())


def stop_with_recorded_parts(
    parts_dir: pathlib.Path, count: int, proc, *, timeout_s: float = 300.0
) -> list[str]:
    """Wait until the sweep `proc` has `count` parts in its manifest, then stop it (SIGSTOP).

    A part file comes before its manifest entry, and only a recorded part is
    kept by a resume, so the test waits for the manifest, not for a fixed delay
    or a file: the state is checked again once the process is stopped, and the
    caller kills or signals it in that state (SIGCONT after a signal that must
    be handled). Fails if the sweep ends first or takes longer than timeout_s.

    Returns:
        The recorded parts' names at the stop.
    """
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if len(_recorded_parts(parts_dir)) >= count:
            os.kill(proc.pid, signal.SIGSTOP)
            recorded = _recorded_parts(parts_dir)  # it can only have grown before the stop
            assert len(recorded) >= count, recorded
            return recorded
        assert proc.poll() is None, ("the sweep ended before it was stopped", proc.communicate())
        time.sleep(0.02)
    proc.kill()
    raise AssertionError(
        f"the sweep recorded fewer than {count} parts in {timeout_s:g} s", proc.communicate()
    )


# --- a rod hanging from a hinge, under gravity (tests/test_inert.py) ----------------------


def hanging_arm(*, unit: bool, timestep_s: float, arm_kg: float = 0.5, arm_m: float = 0.3) -> mujoco.MjSpec:
    """A uniform rod on a hinge (axis y), held out along +x at q = 0; a unit "u/" on the hinge, or none.

    The unit's moment arm is -0.02 m, so the falling arm (q > 0) stretches its MT by 0.02 q (m):
    a SEE that pulls is felt.
    """
    spec = mujoco.MjSpec()
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = timestep_s
    body = spec.worldbody.add_body(name="arm")
    body.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 1.0, 0.0])
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, arm_m, 0, 0], size=[0.01, 0, 0], mass=arm_kg
    )
    if unit:
        hillmt_mj.attach(spec, prefix="u/", joint="hinge", moment_arm_m=-0.02)
    return spec


# --- tables committed before the energy balance -------------------------------------------

#: The run's energy balance column (issue 40), which the tables committed before it lack.
ENERGY = "energy_residual_1"


def as_committed_before_energy(made, committed):
    """The made table (a DataFrame) without `ENERGY` where the committed one predates that column.

    Its residuals are checked first: each ok row's within `energy.ENERGY_RESIDUAL_TOL`. A committed
    table that has the column is compared with it: the made table is returned as it is.
    """
    if ENERGY not in made.columns or ENERGY in committed.columns:
        return made
    ok = made.loc[made["status"] == "ok", ENERGY]
    assert len(ok) and (ok.abs() <= energy.ENERGY_RESIDUAL_TOL).all(), ok.abs().max()
    return made.drop(columns=[ENERGY])


def cells_as_committed_before_energy(made_text: str, committed_text: str) -> tuple[list, list]:
    """(made, committed): each CSV text's rows of cells, string for string as written.

    Where the committed table predates `ENERGY`, the made one's column is checked (each value
    written within `energy.ENERGY_RESIDUAL_TOL`) and left out of its rows.
    """
    made, committed = (list(csv.reader(t.splitlines())) for t in (made_text, committed_text))
    if ENERGY in made[0] and ENERGY not in committed[0]:
        at = made[0].index(ENERGY)
        residuals = [abs(float(row[at])) for row in made[1:] if row[at]]
        assert residuals and max(residuals) <= energy.ENERGY_RESIDUAL_TOL, max(residuals, default=None)
        made = [row[:at] + row[at + 1 :] for row in made]
    return made, committed
