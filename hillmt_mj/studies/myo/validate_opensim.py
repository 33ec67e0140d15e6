"""The validation's OpenSim side: each converted muscle as OpenSim 4.6's DeGrooteFregly2016Muscle.

The crosscheck's model (`opensim_side.slider_model`: a muscle from the
ground to a body on a slider along its line, gravity off, explicit tendon
compliance, `min_control` 0), with three changes: the slider's coordinate is
prescribed by a SimmSpline (OpenSim's natural cubic spline) through the
recorded MT length at every sample; the excitation is the bursts over the
tone (`Excitation`); and the activation time constants are the muscle's own
(myoLeg's dynprm).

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


def build(case: Case, excitation: Excitation) -> opensim_side.Built:
    """The crosscheck's slider model (`opensim_side.slider_model`), its coordinate the case's SimmSpline."""
    osim = opensim_side.import_opensim()
    model, muscle, coordinate = opensim_side.slider_model(
        osim,
        case.unit,
        body_mass_kg=1.0,
        bursts=excitation.bursts,
        t_end_s=float(case.time_s[-1]),
        tone=excitation.tone,
        activation_time_constants_s=(case.activation_time_constant_s, case.deactivation_time_constant_s),
        name="hillmt_myo_validation",
    )
    spline = osim.SimmSpline()
    for t, length in zip(case.time_s, case.mt_length_m, strict=True):
        spline.addPoint(float(t), float(length))
    coordinate.setDefaultValue(float(case.mt_length_m[0]))
    coordinate.set_prescribed(True)
    coordinate.setPrescribedFunction(spline)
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
