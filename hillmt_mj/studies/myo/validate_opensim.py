"""The validation's OpenSim side: each converted muscle as OpenSim 4.6's DeGrooteFregly2016Muscle.

The crosscheck's model (studies/crosscheck/opensim_side.py: a muscle from
the ground to a body on a slider along its line, gravity off, explicit
tendon compliance, `min_control` 0), with three changes: the slider's
coordinate is prescribed by a SimmSpline (OpenSim's natural cubic spline)
through the recorded MT length at every sample; the excitation is the bursts
over the tone (`Excitation`); and the activation time constants are the
muscle's own (myoLeg's dynprm).

OpenSim 4.6 reads the activation time constants into function-local statics
on the first evaluation in a process (DeGrooteFregly2016Muscle.cpp,
computeStateVariableDerivatives): every muscle in one process runs with the
first one's. So `run_all` runs the muscles in a fresh process (`python -m`
this module: whatever ran before in the caller's), and refuses muscles whose constants
differ from each other (myoLeg's are all alike). The run itself is the
crosscheck's (`opensim_side.run`: Runge-Kutta-Merson, stopped at every
sample, ending early where the tendon goes slack).
"""

from __future__ import annotations

import dataclasses
import pathlib
import pickle
import subprocess
import sys
import tempfile

import numpy as np

from hillmt_mj.studies.crosscheck import opensim_side
from hillmt_mj.studies.crosscheck.unit import Unit


@dataclasses.dataclass(frozen=True, kw_only=True)
class Excitation:
    """Equal bursts of full excitation over a tone: on (onset + k period, onset + k period + duration].

    Attributes:
        tone: the excitation outside the bursts, and the starting activation (1).
        onset_s, duration_s, period_s, count: the bursts (s, s, s, 1).
    """

    tone: float
    onset_s: float
    duration_s: float
    period_s: float
    count: int

    @property
    def bursts(self) -> tuple[tuple[float, float], ...]:
        """(onset, duration) of each burst (s)."""
        return tuple((self.onset_s + k * self.period_s, self.duration_s) for k in range(self.count))


@dataclasses.dataclass(frozen=True, kw_only=True)
class Case:
    """One muscle's OpenSim run: its unit, its activation constants and its recorded MT length.

    Attributes:
        name: the muscle's name (its native actuator's).
        unit: the unit's parameters (the crosscheck's `Unit`, OpenSim's names).
        activation_time_constant_s, deactivation_time_constant_s: (s).
        time_s, mt_length_m: the recorded MT length at each sample (s, m), from t = 0.
    """

    name: str
    unit: Unit
    activation_time_constant_s: float
    deactivation_time_constant_s: float
    time_s: np.ndarray
    mt_length_m: np.ndarray


def _excitation_function(osim, excitation: Excitation, t_end_s: float):
    function = osim.PiecewiseConstantFunction()
    function.addPoint(0.0, excitation.tone)
    for onset, duration in excitation.bursts:
        function.addPoint(onset, 1.0)
        function.addPoint(onset + duration, excitation.tone)
    function.addPoint(t_end_s + 1.0, excitation.tone)
    return function


def build(case: Case, excitation: Excitation) -> opensim_side.Built:
    """The muscle on a slider prescribed by a SimmSpline through its recorded MT length."""
    osim = opensim_side.import_opensim()
    unit = case.unit
    model = osim.Model()
    model.setName("hillmt_myo_validation")
    model.setGravity(osim.Vec3(0.0))
    zero = osim.Vec3(0.0)
    body = osim.Body("end", 1.0, zero, osim.Inertia(1e-6))
    model.addBody(body)
    joint = osim.SliderJoint("slider", model.getGround(), zero, zero, body, zero, zero)
    coordinate = joint.updCoordinate()
    coordinate.setName("mt_length")
    coordinate.setRangeMin(0.0)
    coordinate.setRangeMax(10.0)
    model.addJoint(joint)
    spline = osim.SimmSpline()
    for t, length in zip(case.time_s, case.mt_length_m, strict=True):
        spline.addPoint(float(t), float(length))
    coordinate.setDefaultValue(float(case.mt_length_m[0]))
    coordinate.set_prescribed(True)
    coordinate.setPrescribedFunction(spline)

    muscle = osim.DeGrooteFregly2016Muscle()
    muscle.setName("unit")
    muscle.set_max_isometric_force(unit.f_max_N)
    muscle.set_optimal_fiber_length(unit.optimal_fiber_length_m)
    muscle.set_tendon_slack_length(unit.tendon_slack_length_m)
    muscle.set_max_contraction_velocity(unit.max_contraction_velocity_L_opt_per_s)
    muscle.set_tendon_strain_at_one_norm_force(unit.tendon_strain_at_f_max)
    muscle.set_passive_fiber_strain_at_one_norm_force(unit.passive_strain_at_f_max)
    muscle.set_pennation_angle_at_optimal(unit.pennation_at_optimal_rad)
    muscle.set_fiber_damping(unit.fiber_damping)
    muscle.set_activation_time_constant(case.activation_time_constant_s)
    muscle.set_deactivation_time_constant(case.deactivation_time_constant_s)
    muscle.set_tendon_compliance_dynamics_mode("explicit")
    muscle.set_min_control(0.0)  # its default 0.01 would clip a tone below it
    muscle.set_default_activation(excitation.tone)
    muscle.addNewPathPoint("origin", model.getGround(), zero)
    muscle.addNewPathPoint("insertion", body, zero)
    model.addForce(muscle)

    controller = osim.PrescribedController()
    controller.setName("excitation")
    controller.addActuator(muscle)
    t_end_s = float(case.time_s[-1])
    controller.prescribeControlForActuator("unit", _excitation_function(osim, excitation, t_end_s))
    model.addController(controller)
    return opensim_side.Built(model, muscle, coordinate, excitation.bursts)


def run(case: Case, excitation: Excitation, *, t_end_s: float, accuracy: float = opensim_side.ACCURACY):
    """`opensim_side.run` of one case: (samples, end reason). Run it through `run_all` (the statics)."""
    return opensim_side.run(build(case, excitation), t_end_s=t_end_s, accuracy=accuracy)


def run_all(cases, excitation: Excitation, *, t_end_s: float, accuracy: float = opensim_side.ACCURACY):
    """Every case in one fresh Python process (`python -m` this module), in order.

    Returns:
        [(samples, end reason), ...], `opensim_side.run`'s, one per case.

    Raises:
        ValueError: the cases' activation constants differ (one process holds one pair: above).
        RuntimeError: the process failed (its stderr's tail is in the message).
    """
    constants = {(c.activation_time_constant_s, c.deactivation_time_constant_s) for c in cases}
    if len(constants) > 1:
        raise ValueError(
            "OpenSim 4.6 keeps one pair of activation constants per process; these cases have"
            f" {sorted(constants)}"
        )
    with tempfile.TemporaryDirectory(prefix="hillmt-validate-") as folder:
        given, taken = pathlib.Path(folder) / "cases.pickle", pathlib.Path(folder) / "runs.pickle"
        given.write_bytes(pickle.dumps((list(cases), excitation, t_end_s, accuracy)))
        done = subprocess.run(
            [sys.executable, "-m", __name__, str(given), str(taken)],
            capture_output=True,
            text=True,
            check=False,
        )
        if done.returncode != 0:
            raise RuntimeError(f"OpenSim's side failed (exit {done.returncode}): {done.stderr[-2000:]}")
        return pickle.loads(taken.read_bytes())


def _main(given: str, taken: str) -> None:
    cases, excitation, t_end_s, accuracy = pickle.loads(pathlib.Path(given).read_bytes())
    runs = [run(case, excitation, t_end_s=t_end_s, accuracy=accuracy) for case in cases]
    pathlib.Path(taken).write_bytes(pickle.dumps(runs))


if __name__ == "__main__":
    _main(*sys.argv[1:3])
