"""A unit on any host, checked against the reference driven by its own recorded MT length.

Whatever the host (one hinge, a multi-body limb, a free-floating body, a
spatial tendon over wrapping geoms), the unit sees its load only through its
MT length L_MT(t). Recorded from the MuJoCo run, that length drives the
scipy reference of the unit's ODE alone (`sim.reference.simulate_unit`):
what is checked is the unit's law and how MuJoCo integrated it, at the host's
timestep, not the host's own dynamics.

Each trace is scored as its largest difference over time over the reference
trace's largest magnitude (the force, the CE power) or its range (the CE
length): at most the tolerance agrees.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hillmt_mj.control.callback import Controller
from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep, reference
from hillmt_mj.sim import unit_state as unit_state_lib
from hillmt_mj.sim.metrics import AGREEMENT_RTOL

#: The traces scored, each against its scale: "peak" (largest |value|) or "range".
TRACES = {"force_N": "peak", "ce_length_m": "range", "ce_power_W": "peak"}


@dataclasses.dataclass(frozen=True)
class UnitComparison:
    """A unit's recorded traces against the reference's on the same L_MT(t).

    Attributes:
        prefix: the unit.
        errors: trace name -> its largest difference over its scale (1).
        tolerance: the relative tolerance (1).
        unit: the unit's traces (`UnitState` fields as arrays over the samples).
        reference: the reference's traces on the recorded L_MT(t).
        time_s: the sample times (s).
    """

    prefix: str
    errors: dict
    tolerance: float
    unit: dict
    reference: dict
    time_s: np.ndarray

    @property
    def passed(self) -> bool:
        return all(e <= self.tolerance for e in self.errors.values())

    def worst(self) -> tuple[str, float]:
        """The trace with the largest error, and that error (1)."""
        name = max(self.errors, key=self.errors.get)
        return name, self.errors[name]

    def line(self) -> str:
        name, error = self.worst()
        return (
            f"unit {self.prefix!r}: {name} differs from the reference on its recorded MT length by"
            f" {error:.3g} of its scale (tolerance {self.tolerance:g})"
        )


def _recording(model, data_or_recording, clock: Params | None) -> mjstep.Recording:
    """The recording given, or the model run from the data's state under its Controller with clock's burst."""
    if isinstance(data_or_recording, mjstep.Recording):
        return data_or_recording
    if isinstance(data_or_recording, mujoco.MjData):
        return mjstep.record(model, data_or_recording, Controller(model), clock=clock or Params())
    raise ValueError(
        "data_or_recording must be an MjData to run, or the Recording of a run (hillmt_mj.sim.mjstep.record),"
        f" got {type(data_or_recording).__name__}"
    )


def check_unit(
    model: mujoco.MjModel,
    data_or_recording,
    prefix: str | None = None,
    *,
    clock: Params | None = None,
    tolerance: float = AGREEMENT_RTOL,
) -> UnitComparison:
    """Score one unit of a run against the reference driven by the run's own L_MT(t).

    Args:
        model: the compiled host.
        data_or_recording: a `mjstep.Recording` of a run of `model`, or an
            MjData to run from (under `Controller(model)`, every unit given
            clock's burst).
        prefix: the unit; default: the model's only unit.
        clock: with an MjData, the burst's onset, duration and end (s); default the paper's.
        tolerance: the relative tolerance (1).

    Raises:
        ValueError: no such unit, or several and no prefix.
    """
    recording = _recording(model, data_or_recording, clock)
    units = recording.units
    if prefix is None:
        if len(units) != 1:
            raise ValueError(f"the model has {len(units)} units: name one by its prefix")
        prefix = units[0].prefix
    j = next((k for k, u in enumerate(units) if u.prefix == prefix), None)
    if j is None:
        raise ValueError(f"the recording has no unit {prefix!r} (its units: {[u.prefix for u in units]})")
    # The unit as `model` holds it: the law checked is the model's, the states the recording's.
    unit = unit_state_lib.find_unit(model, prefix)
    qpos, qvel, act = recording
    mine = unit_state_lib.state_fields(
        model, unit, qpos=qpos, qvel=qvel, act=act, excitation=recording.excitation[:, j]
    )
    # The MT tendon's length as MuJoCo measures it (on the unit's own tendon a change from rest, which
    # the law's offset turns absolute), the same kinematics on both sides.
    length, velocity = unit_state_lib.mt_kinematics(model, unit, qpos, qvel)
    start = [act[0, unit.activation_adr], act[0, unit.ce_adr]]
    if unit.muscle.law == "paper" and unit.muscle.shortening_deactivation:
        start.append(act[0, unit.work_adr])
    states = reference.simulate_unit(
        unit,
        time_s=recording.time_s,
        mt_length_m=length,
        excitation=mine["excitation"],
        start=np.array(start),
    )
    work = states[2] if states.shape[0] == 3 else np.zeros(states.shape[1])
    truth = unit_state_lib.states_of(
        model,
        unit,
        excitation=mine["excitation"],
        activation=states[0],
        ce_change_m=states[1],
        ce_work_J=work,
        mt_length_m=length,
        mt_velocity_m_per_s=velocity,
    )
    errors = {name: _error(mine[name], truth[name], scale) for name, scale in TRACES.items()}
    return UnitComparison(
        prefix=prefix, errors=errors, tolerance=tolerance, unit=mine, reference=truth, time_s=recording.time_s
    )


def _error(value: np.ndarray, truth: np.ndarray, scale: str) -> float:
    """The largest |value - truth| over the truth's peak |value| or its range (1)."""
    truth = np.asarray(truth, dtype=float)
    size = float(np.max(np.abs(truth)) if scale == "peak" else np.ptp(truth))
    diff = float(np.max(np.abs(np.asarray(value) - truth)))
    if size == 0.0:
        return 0.0 if diff == 0.0 else float("inf")
    return diff / size
