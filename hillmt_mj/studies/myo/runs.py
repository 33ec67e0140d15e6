"""One run of the ankle study: the triceps's burst against the forefoot's load, summed over the units."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hillmt_mj.control.callback import Controller
from hillmt_mj.params import Params
from hillmt_mj.physics import unit_law
from hillmt_mj.sim import mjstep
from hillmt_mj.sim import unit_state as unit_state_lib
from hillmt_mj.sim.unit_state import set_unit_state
from hillmt_mj.studies.myo import ankle

#: The burst: the paper's 100 ms square wave of full excitation, from 10 ms; the run ends at 150 ms
#: (the burst's end plus one deactivation time constant, 40 ms).
CLOCK = Params(onset_s=0.01, duration_s=0.1, t_end_s=0.15)
#: The start: dorsiflexed 0.2 rad, so that the foot has the ankle's plantarflexion range and more
#: to travel (range -0.698 to 0.524 rad); the fibres start in equilibrium there, passive force and all.
START_ANKLE_RAD = 0.2
#: Samples every 2 ms (8 RK4 steps): the traces the figures draw.
SAMPLE_EVERY = 8


@dataclasses.dataclass(frozen=True)
class Run:
    """A run's recording and its triceps's traces summed over the units (SI units, arrays over samples)."""

    model: mujoco.MjModel
    recording: mjstep.Recording
    traces: dict


def run(
    *,
    load: str,
    strain: float,
    mass_kg: float = 0.0,
    beta_kg_per_m: float = 0.0,
    start_ankle_rad: float = START_ANKLE_RAD,
) -> Run:
    """Build the ankle at one strain and load, and run the burst from rest at start_ankle_rad (rad)."""
    model, _ = ankle.build(load=load, strain=strain, mass_kg=mass_kg, beta_kg_per_m=beta_kg_per_m)
    data = start(model, ankle_rad=start_ankle_rad)
    recording = mjstep.record(model, data, Controller(model), clock=CLOCK, sample_every=SAMPLE_EVERY)
    states = recording.unit_states()
    qpos, qvel, _ = recording
    joint = model.joint(ankle.ANKLE)
    traces = {
        "time_s": recording.time_s,
        "ankle_angle_rad": qpos[:, joint.qposadr[0]],
        "ankle_velocity_rad_per_s": qvel[:, joint.dofadr[0]],
    }
    for field in ("force_N", "mt_power_W", "ce_power_W", "see_power_W"):
        traces[field] = np.sum([s[field] for s in states.values()], axis=0)
    for name, s in states.items():
        traces[f"{name.rstrip('/')}_force_N"] = s["force_N"]
    return Run(model=model, recording=recording, traces=traces)


def start(model: mujoco.MjModel, *, ankle_rad: float = START_ANKLE_RAD) -> mujoco.MjData:
    """The ankle at ankle_rad (rad), at rest, each unit's fibre in force equilibrium at its MT length."""
    data = mujoco.MjData(model)
    data.qpos[model.joint(ankle.ANKLE).qposadr[0]] = ankle_rad
    mujoco.mj_forward(model, data)
    for name in ankle.TRICEPS:
        unit = unit_state_lib.find_unit(model, name + "/")
        length = float(data.ten_length[unit.tendon]) + unit.mt_offset_m
        set_unit_state(
            model,
            data,
            name + "/",
            activation=0.0,
            ce_length_m=unit_law.rest_fiber_length(unit.muscle, length),
        )
    mujoco.mj_forward(model, data)
    return data
