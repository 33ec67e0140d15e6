"""This project's side of the crosscheck: the De Groote unit under MuJoCo, as a user builds it.

Through the public face's own functions (`attach`, `add_drag`, `Controller`, `installed`,
`set_unit_state`, `Muscle`, `Bursts`), imported from their modules: nothing under the face
imports it (tests/test_architecture.py).

- A prescribed MT length: a host of the user's own, a slider whose body
  carries a spatial tendon's end, the unit put on that tendon
  (`attach(tendon=...)`), and a Python loop of `mj_step` that sets the
  slider's position and speed to L(t), L'(t) before every step (a kinematic
  drive: the body is heavy, so the unit's pull cannot move it within a step).
- The paper's loads: mjcf/hillmt.xml's load built again (its pulley, plate,
  belt and drag), the unit on a fixed tendon of the pulley, as a user puts a
  unit on a host's own tendon (`attach(tendon=...)`, its MT length that
  tendon's), all 45 in one model (a sparse Jacobian, as `pulley.build_batch`),
  run by one `mjstep.record` at the project's default step with the implicit
  unit step (LOAD_UNIT_STEP). (`pulley.build_model` runs a De Groote unit on
  the paper's load too, with its slack length, on the unit's own tendon of MT
  length changes, `mt_length_at_rest_m` at qpos0; that is the path
  `hillmt simulate --law degroote2016` takes. Here the crosscheck takes the
  user's path instead.)

Both under the Controller, with the excitation a `Bursts` over the activation
floor, each unit started at the floor's activation (`set_unit_state`): it is
already in force equilibrium there (`attach`'s rest, at the floor's active
force). Both sampled every SAMPLE_INTERVAL_S.
"""

from __future__ import annotations

import concurrent.futures
import math

import mujoco
import numpy as np

from hillmt_mj.control import install
from hillmt_mj.control import schedule as schedule_lib
from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.control.schedule import Bursts
from hillmt_mj.model.components import add_drag, attach
from hillmt_mj.params import Muscle, Params
from hillmt_mj.sim import mjstep
from hillmt_mj.sim import unit_state as unit_state_lib
from hillmt_mj.studies.crosscheck.unit import ACTIVATION_FLOOR, SAMPLE_INTERVAL_S, Load, Trajectory, Unit

#: The MuJoCo step (s): the project's default, on the prescribed lengths and the loads.
TIMESTEP_S = mjstep.DEFAULT_TIMESTEP_S
#: How the loads' units advance (`Controller(unit_step=...)`): the implicit step. On a load the
#: unit is stiffest (a short fibre at the floor's activation: its stiffness grows as 1 / (a f_L)),
#: and there the explicit rates chatter under RK4 at the default step (docs/crosscheck), while
#: "auto" keeps a De Groote unit explicit under RK4 (`plan.implicit_units`).
LOAD_UNIT_STEP = "implicit"
SAMPLE_EVERY = round(SAMPLE_INTERVAL_S / TIMESTEP_S)
PREFIX = "unit/"
#: The driven slider's mass (kg): the unit's few newtons move it by nothing within a step.
_DRIVEN_MASS_KG = 1e6


def muscle(unit: Unit) -> Muscle:
    """The unit as this project's `Muscle(law="degroote2016")`, with De Groote's activation dynamics."""
    return Muscle(
        law="degroote2016",
        f_max_N=unit.f_max_N,
        v_max_m_per_s=unit.max_contraction_velocity_L_opt_per_s * unit.optimal_fiber_length_m,
        optimal_fiber_length_m=unit.optimal_fiber_length_m,
        tendon_slack_length_m=unit.tendon_slack_length_m,
        tendon_strain_at_f_max=unit.tendon_strain_at_f_max,
        passive_strain_at_f_max=unit.passive_strain_at_f_max,
        pennation_at_optimal_rad=unit.pennation_at_optimal_rad,
        fiber_damping=unit.fiber_damping,
        min_activation=ACTIVATION_FLOOR,
        activation_dynamics="degroote2016",
        activation_time_constant_s=0.015,
        deactivation_time_constant_s=0.060,
    )


def _bursts(bursts) -> Bursts:
    """Equal bursts at a constant period over the floor, as one `Bursts` schedule."""
    onsets = [onset for onset, _ in bursts]
    durations = {duration for _, duration in bursts}
    periods = {round(b - a, 12) for a, b in zip(onsets, onsets[1:], strict=False)}
    if len(durations) != 1 or len(periods) > 1:
        raise ValueError(f"the bursts {bursts!r} are not equal bursts at a constant period")
    period = periods.pop() if periods else None
    return Bursts(onsets[0], durations.pop(), period_s=period, count=len(bursts), baseline=ACTIVATION_FLOOR)


def _samples(fields: dict, time_s, mt_velocity_m_per_s, cos_alpha) -> dict:
    """`opensim_side.COLUMNS` from a unit's `UnitState` fields over the samples."""
    return {
        "time_s": np.asarray(time_s, dtype=float),
        "excitation": np.asarray(fields["excitation"]),
        "activation": np.asarray(fields["activation"]),
        "mt_length_m": np.asarray(fields["mt_length_m"]),
        "mt_velocity_m_per_s": np.asarray(mt_velocity_m_per_s, dtype=float),
        "tendon_force_N": np.asarray(fields["force_N"]),
        "fiber_length_m": np.asarray(fields["ce_length_m"]),
        "fiber_velocity_m_per_s": np.asarray(fields["ce_velocity_m_per_s"]),  # lengthening positive
        "tendon_length_m": np.asarray(fields["mt_length_m"]) - np.asarray(fields["ce_length_m"]) * cos_alpha,
        "cos_pennation": cos_alpha,
    }


def _cos(unit: Unit, fiber_length_m) -> np.ndarray:
    from hillmt_mj.physics import degroote

    return np.asarray(
        degroote.cos_pennation(
            np.asarray(fiber_length_m),
            optimal_fiber_length_m=unit.optimal_fiber_length_m,
            pennation_at_optimal_rad=unit.pennation_at_optimal_rad,
        ),
        dtype=float,
    ) * np.ones(np.shape(fiber_length_m))


def add_driven_slider(spec: mujoco.MjSpec, *, name: str = "", start_m: float, y_m: float = 0.0) -> str:
    """A spatial tendon from a site at (0, y, 0) to a heavy slider along x, its end at x = start_m.

    The elements are named name + origin, slider, slide (the joint), insertion and mt (the
    tendon), so that several can share a model; the slider's qpos is the tendon's length
    change from start_m. Returns the tendon's name.
    """
    spec.worldbody.add_site(name=f"{name}origin", pos=[0.0, y_m, 0.0])
    body = spec.worldbody.add_body(name=f"{name}slider", pos=[float(start_m), y_m, 0.0])
    body.add_joint(name=f"{name}slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1.0, 0.0, 0.0])
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.005, 0, 0], mass=_DRIVEN_MASS_KG, contype=0, conaffinity=0
    )
    body.add_site(name=f"{name}insertion", pos=[0.0, 0.0, 0.0])
    tendon = spec.add_tendon(name=f"{name}mt")
    tendon.wrap_site(f"{name}origin")
    tendon.wrap_site(f"{name}insertion")
    return f"{name}mt"


def driven_spec(*, timestep_s: float, integrator: int = int(mujoco.mjtIntegrator.mjINT_RK4)) -> mujoco.MjSpec:
    """An empty host for driven sliders: gravity off, at this step and integrator."""
    spec = mujoco.MjSpec()
    spec.option.timestep = timestep_s
    spec.option.integrator = integrator
    spec.option.gravity = [0.0, 0.0, 0.0]
    return spec


def drive(model, data, *, sliders, starts_m, lengths_m, speeds_m_per_s, sample_every: int) -> tuple:
    """Step a model of driven sliders through recorded MT lengths, under an installed Controller.

    Before every step each slider's position and speed are set to its MT length less its
    start (`add_driven_slider`'s start_m) and its speed at that step's start (a kinematic
    drive: the body is heavy, so the units' pull cannot move it within a step).

    Args:
        sliders: the sliders' names (`add_driven_slider`'s name + "slide"), one per column.
        starts_m: each slider's start (m), as built.
        lengths_m, speeds_m_per_s: (n steps + 1, len(sliders)): each slider's MT length (m) and
            speed (m/s) at each step's start.
        sample_every: steps per sample.

    Returns:
        (qpos, qvel, act) at every sample_every-th step from the first: arrays (samples, nq / nv / na).
    """
    starts_m = np.asarray(starts_m, dtype=float)
    qadr = np.array([model.joint(n).qposadr[0] for n in sliders])
    dadr = np.array([model.joint(n).dofadr[0] for n in sliders])
    n_steps = len(lengths_m) - 1
    n_samples = n_steps // sample_every + 1
    qpos, qvel, act = (np.empty((n_samples, n)) for n in (model.nq, model.nv, model.na))
    for k in range(n_steps + 1):
        data.qpos[qadr] = lengths_m[k] - starts_m
        data.qvel[dadr] = speeds_m_per_s[k]
        if k % sample_every == 0:
            i = k // sample_every
            qpos[i], qvel[i], act[i] = data.qpos, data.qvel, data.act
        if k < n_steps:
            mujoco.mj_step(model, data)
    return qpos, qvel, act


def driven_host(unit: Unit) -> mujoco.MjModel:
    """The prescribed-length host: a spatial tendon from the origin to a heavy slider, with the unit."""
    spec = driven_spec(timestep_s=TIMESTEP_S)
    tendon = add_driven_slider(spec, start_m=unit.rest_mt_length_m)
    attach(spec, prefix=PREFIX, tendon=tendon, params=muscle(unit))
    return spec.compile()


def _speed(trajectory: Trajectory, t_s: float) -> float:
    """L'(t) (m/s) of `Trajectory.length_m`."""
    speed = 0.0
    if trajectory.step_m:
        width = trajectory.step_end_s - trajectory.step_start_s
        x = min(max((t_s - trajectory.step_start_s) / width, 0.0), 1.0)
        speed += trajectory.step_m * 30.0 * x * x * (1.0 - x) * (1.0 - x) / width
    if trajectory.amplitude_m:
        omega = 2.0 * math.pi * trajectory.frequency_Hz
        speed += trajectory.amplitude_m * omega * math.sin(omega * t_s)
    return speed


def run_prescribed(unit: Unit, trajectory: Trajectory) -> dict:
    """The unit on a prescribed MT length, stepped by MuJoCo under the Controller; `opensim_side.COLUMNS`."""
    model = driven_host(unit)
    data = mujoco.MjData(model)
    controller = Controller(model, excitation={PREFIX: _bursts(trajectory.bursts)})
    unit_state_lib.set_unit_state(model, data, PREFIX, activation=ACTIVATION_FLOOR)
    rest = unit.rest_mt_length_m
    n_steps = round(trajectory.t_end_s / TIMESTEP_S)
    step_times = np.arange(n_steps + 1) * TIMESTEP_S
    times = step_times[::SAMPLE_EVERY]
    # The kinematic drive: L(t) and L'(t) at each step's start.
    lengths = np.array([[float(trajectory.length_m(t, rest))] for t in step_times])
    speeds = np.array([[_speed(trajectory, t)] for t in step_times])
    with installed(controller, data):
        qpos, qvel, act = drive(
            model,
            data,
            sliders=["slide"],
            starts_m=[rest],
            lengths_m=lengths,
            speeds_m_per_s=speeds,
            sample_every=SAMPLE_EVERY,
        )
    # The excitation over the step that starts at each sample, as the schedule gives it.
    excitation = schedule_lib.values(controller.schedules[PREFIX], times, timestep_s=TIMESTEP_S)
    unit_ = unit_state_lib.find_unit(model, PREFIX)
    fields = unit_state_lib.state_fields(model, unit_, qpos=qpos, qvel=qvel, act=act, excitation=excitation)
    return _samples(fields, times, speeds[::SAMPLE_EVERY, 0], _cos(unit, fields["ce_length_m"]))


#: The paper's in-lever r (m), `Params.in_lever_m`: the out-lever is R = r / EMA.
IN_LEVER_M = Params.in_lever_m
#: The belt: the project's own (mjcf/hillmt.xml), as stiff as MuJoCo allows.
_BELT_SOLREF = (1e-9, 1.0)
_BELT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


def _add_pulley(spec: mujoco.MjSpec, prefix: str, load: Load, unit: Unit) -> None:
    """One paper load as mjcf/hillmt.xml builds it (Fig. 1B), with the unit on a tendon of its pulley.

    A pulley of in-lever r and out-lever R = r / EMA, a plate on a slide tied to
    it by the belt (x = R theta, an equality), each carrying half the virtual
    mass (the pulley as (m/2) R^2: docs/model.md), the plate's drag beta v^2
    (`add_drag`), and a fixed tendon -r theta: the MT length. The hinge's
    reference angle puts the tendon at the unit's rest length at qpos0.
    """
    r, big_r, half = IN_LEVER_M, IN_LEVER_M / load.ema, 0.5 * load.mass_kg
    pulley_body = spec.worldbody.add_body(name=prefix + "pulley")
    pulley_body.add_joint(
        name=prefix + "hinge",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0, 0, 1],
        ref=-unit.rest_mt_length_m / r,
    )
    inertia = half * big_r * big_r
    pulley_body.mass, pulley_body.inertia, pulley_body.explicitinertial = half, [inertia] * 3, True
    plate = spec.worldbody.add_body(name=prefix + "plate", pos=[0.0, -big_r, 0.0])
    plate.add_joint(name=prefix + "slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    plate.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.011, 0.001, 0.011], mass=half, contype=0, conaffinity=0
    )
    plate.add_site(name=prefix + "plate_site")
    belt = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=prefix + "slide", name2=prefix + "hinge")
    belt.data[:5] = [0.0, big_r, 0.0, 0.0, 0.0]
    belt.solref, belt.solimp = list(_BELT_SOLREF), list(_BELT_SOLIMP)
    tendon = spec.add_tendon(name=prefix + "mt")
    tendon.wrap_joint(prefix + "hinge", -r)
    add_drag(spec, site=prefix + "plate_site", beta_kg_per_m=load.beta_kg_per_m)
    attach(spec, prefix=prefix, tendon=prefix + "mt", params=muscle(unit))


def loads_model(unit: Unit, loads, *, timestep_s: float) -> mujoco.MjModel:
    """The paper loads in one model, load i under `load_prefix(i)`: its pulley, plate, drag and tendon.

    The loads share no element, so each evolves as alone; a sparse Jacobian keeps the
    belts' solver cost per load flat (`pulley.build_batch`).
    """
    spec = mujoco.MjSpec()
    spec.compiler.degree = False  # the hinges' reference angles are in radians
    spec.option.timestep = timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    for i, load in enumerate(loads):
        _add_pulley(spec, load_prefix(i), load, unit)
    return spec.compile()


def load_prefix(i: int) -> str:
    """The prefix of load i's elements in `loads_model`."""
    return f"load{i}/"


def run_loads(
    unit: Unit, loads, *, timestep_s: float = TIMESTEP_S, unit_step: str = LOAD_UNIT_STEP, threads: int = 1
) -> list[dict]:
    """The paper loads under the Controller, sampled every 1 ms; `opensim_side.COLUMNS` each, in order.

    Args:
        unit: the unit, on every load.
        loads: `Load`s sharing one burst and t_end.
        timestep_s: the MuJoCo step (s).
        unit_step: `Controller(unit_step=...)`.
        threads: the loads split into this many models, each stepped in its own thread at once
            (`mujoco.rollout` and the compiled callback hold no GIL; `install.shared`).
    """
    if threads == 1:
        return _run_batch(unit, loads, timestep_s=timestep_s, unit_step=unit_step)
    parts = [list(loads[i::threads]) for i in range(threads)]
    with install.shared(), concurrent.futures.ThreadPoolExecutor(threads) as pool:
        futures = [
            pool.submit(_run_batch, unit, part, timestep_s=timestep_s, unit_step=unit_step) for part in parts
        ]
        runs = [future.result() for future in futures]
    # Load i ran as part i % threads's (i // threads)-th.
    return [runs[i % threads][i // threads] for i in range(len(loads))]


def _run_batch(unit: Unit, loads, *, timestep_s: float, unit_step: str) -> list[dict]:
    """`run_loads` in one model under one Controller."""
    clocks = {(load.onset_s, load.duration_s, load.t_end_s) for load in loads}
    if len(clocks) != 1:
        raise ValueError(f"the loads of one run share their burst and t_end, got {sorted(clocks)}")
    onset_s, duration_s, t_end_s = clocks.pop()
    model = loads_model(unit, loads, timestep_s=timestep_s)
    data = mujoco.MjData(model)
    prefixes = [load_prefix(i) for i in range(len(loads))]
    bursts = _bursts(((onset_s, duration_s),))
    controller = Controller(model, excitation=dict.fromkeys(prefixes, bursts), unit_step=unit_step)
    for prefix in prefixes:
        unit_state_lib.set_unit_state(model, data, prefix, activation=ACTIVATION_FLOOR)
    every = round(SAMPLE_INTERVAL_S / timestep_s)
    recording = mjstep.record(model, data, controller, t_end_s=t_end_s, sample_every=every)
    fields = recording.unit_states()
    qpos, qvel, _ = recording
    runs = []
    for prefix in prefixes:
        unit_ = next(u for u in recording.units if u.prefix == prefix)
        _, mt_velocity = unit_state_lib.mt_kinematics(model, unit_, qpos, qvel)
        samples = fields[prefix]
        runs.append(_samples(samples, recording.time_s, mt_velocity, _cos(unit, samples["ce_length_m"])))
    return runs
