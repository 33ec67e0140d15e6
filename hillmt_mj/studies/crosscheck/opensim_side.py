"""The OpenSim side of the crosscheck: the unit as a DeGrooteFregly2016Muscle in OpenSim 4.6.

Two settings, each a muscle from a ground point to a body on a slider along
the muscle line, gravity off:

- a prescribed MT length: the slider's coordinate is prescribed (OpenSim's
  Constant, StepFunction or Sine, the trajectory's L(t));
- one of the paper's loads: the body has mass m / EMA^2, and an
  ExpressionBasedCoordinateForce puts the drag -(beta / EMA^3) q' |q'| on the
  coordinate (`unit.Load`).

The excitation is a PrescribedController's PiecewiseConstantFunction of the
bursts, over ACTIVATION_FLOOR, with the muscle's min_control set to 0 (its
default 0.01 would clip the floor). The muscle starts at the floor's
activation in force equilibrium (`Model.equilibrateMuscles`); the Manager
(Runge-Kutta-Merson, at `accuracy`) is stopped at every sample, where the
muscle's own getters are read. `opensim` is imported here only, lazily.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hillmt_mj.studies.crosscheck.unit import ACTIVATION_FLOOR, SAMPLE_INTERVAL_S, Load, Trajectory, Unit

#: Runge-Kutta-Merson's accuracy for the crosscheck's runs, and the tighter one that
#: shows what the integrator's tolerance accounts for.
ACCURACY = 1e-8
TIGHT_ACCURACY = 1e-10

#: The columns of a run's samples, SI units; lengthening velocities positive when lengthening.
COLUMNS = (
    "time_s",
    "excitation",
    "activation",
    "mt_length_m",
    "mt_velocity_m_per_s",
    "tendon_force_N",
    "fiber_length_m",
    "fiber_velocity_m_per_s",
    "tendon_length_m",
    "cos_pennation",
)


def import_opensim():
    """`opensim`, its log quieted to warnings (it logs a line per sample past V_max)."""
    try:
        import opensim
    except ImportError as err:  # pragma: no cover - the opensim extra is missing
        raise RuntimeError("hillmt crosscheck needs OpenSim 4.6: pip install 'hillmt_mj[opensim]'") from err
    opensim.Logger.setLevelString("Warn")
    return opensim


@dataclasses.dataclass
class Built:
    """A built OpenSim model of one unit, as `run` takes it: its Model, muscle, slider coordinate, bursts."""

    model: object
    muscle: object
    coordinate: object
    bursts: tuple


def excitation_function(osim, bursts, t_end_s, *, tone: float = ACTIVATION_FLOOR):
    """The bursts as a PiecewiseConstantFunction: 1 on each (onset, onset + duration], else the tone."""
    function = osim.PiecewiseConstantFunction()
    function.addPoint(0.0, tone)
    for onset, duration in bursts:
        function.addPoint(onset, 1.0)
        function.addPoint(onset + duration, tone)
    function.addPoint(max(t_end_s, bursts[-1][0] + bursts[-1][1]) + 1.0, tone)
    return function


def slider_model(
    osim,
    unit: Unit,
    *,
    body_mass_kg: float,
    bursts,
    t_end_s: float,
    tone: float = ACTIVATION_FLOOR,
    activation_time_constants_s: tuple[float, float] | None = None,
    name: str = "hillmt_crosscheck",
):
    """The unit as a DeGrooteFregly2016Muscle from the ground to a body on a slider along its line.

    Args:
        osim: the `opensim` module (`import_opensim`).
        unit: the unit's parameters, under OpenSim's names.
        body_mass_kg: the slider body's mass (kg).
        bursts: ((onset, duration), ...) of full excitation over the tone (s, s).
        t_end_s: the run's end (s).
        tone: the excitation outside the bursts, and the starting activation (1).
        activation_time_constants_s: (activation, deactivation) time constants (s); None keeps
            OpenSim's defaults (15 and 60 ms).
        name: the model's name.

    Returns:
        (Model, muscle, the slider's coordinate).
    """
    model = osim.Model()
    model.setName(name)
    model.setGravity(osim.Vec3(0.0))
    zero = osim.Vec3(0.0)
    body = osim.Body("load", body_mass_kg, zero, osim.Inertia(1e-6))
    model.addBody(body)
    joint = osim.SliderJoint("slider", model.getGround(), zero, zero, body, zero, zero)
    coordinate = joint.updCoordinate()
    coordinate.setName("mt_length")
    coordinate.setRangeMin(0.0)
    coordinate.setRangeMax(10.0)
    model.addJoint(joint)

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
    if activation_time_constants_s is not None:
        muscle.set_activation_time_constant(activation_time_constants_s[0])
        muscle.set_deactivation_time_constant(activation_time_constants_s[1])
    muscle.set_tendon_compliance_dynamics_mode("explicit")
    muscle.set_min_control(0.0)  # its default 0.01 would clip a tone below it
    muscle.set_default_activation(tone)
    # The path runs from the ground's origin to the body: its length is the coordinate.
    muscle.addNewPathPoint("origin", model.getGround(), zero)
    muscle.addNewPathPoint("insertion", body, zero)
    model.addForce(muscle)

    controller = osim.PrescribedController()
    controller.setName("excitation")
    controller.addActuator(muscle)
    controller.prescribeControlForActuator("unit", excitation_function(osim, bursts, t_end_s, tone=tone))
    model.addController(controller)
    return model, muscle, coordinate


def build_prescribed(unit: Unit, trajectory: Trajectory) -> Built:
    """The unit on a prescribed MT length L(t) (`unit.Trajectory`): its motion term as an OpenSim function."""
    osim = import_opensim()
    model, muscle, coordinate = slider_model(
        osim, unit, body_mass_kg=1.0, bursts=trajectory.bursts, t_end_s=trajectory.t_end_s
    )
    rest = unit.rest_mt_length_m
    terms = (trajectory.step_m != 0.0) + (trajectory.amplitude_m != 0.0)
    if terms > 1:
        raise ValueError(
            f"trajectory {trajectory.name!r}: OpenSim's side takes a ramp or a sinusoid, not both"
        )
    if trajectory.step_m != 0.0:
        function = osim.StepFunction(
            trajectory.step_start_s, trajectory.step_end_s, rest, rest + trajectory.step_m
        )
    elif trajectory.amplitude_m != 0.0:
        # A sin(w t - pi/2) + rest + A = rest + A (1 - cos w t).
        omega = 2.0 * math.pi * trajectory.frequency_Hz
        function = osim.Sine(trajectory.amplitude_m, omega, -0.5 * math.pi, rest + trajectory.amplitude_m)
    else:
        function = osim.Constant(rest)
    coordinate.setDefaultValue(rest)
    coordinate.set_prescribed(True)
    coordinate.setPrescribedFunction(function)
    return Built(model, muscle, coordinate, trajectory.bursts)


def build_load(unit: Unit, load: Load) -> Built:
    """The unit pulling one of the paper's loads, mapped onto the muscle line (`unit.Load`)."""
    osim = import_opensim()
    bursts = ((load.onset_s, load.duration_s),)
    model, muscle, coordinate = slider_model(
        osim, unit, body_mass_kg=load.slider_mass_kg, bursts=bursts, t_end_s=load.t_end_s
    )
    drag = osim.ExpressionBasedCoordinateForce("mt_length", f"-{load.slider_drag_kg_per_m!r}*qdot*abs(qdot)")
    drag.setName("drag")
    model.addForce(drag)
    coordinate.setDefaultValue(unit.rest_mt_length_m)
    return Built(model, muscle, coordinate, bursts)


def _initial_state(built: Built):
    state = built.model.initSystem()
    built.model.equilibrateMuscles(state)
    return state


def _read(built: Built, state) -> tuple:
    """One sample of COLUMNS from the muscle's own getters."""
    built.model.realizeDynamics(state)
    m = built.muscle
    return (
        state.getTime(),
        m.getControl(state),
        m.getActivation(state),
        m.getLength(state),
        m.getLengtheningSpeed(state),
        m.getTendonForce(state),
        m.getFiberLength(state),
        m.getFiberVelocity(state),
        m.getTendonLength(state),
        m.getCosPennationAngle(state),
    )


#: Why an OpenSim run ended: at t_end; at its first sample with a compressive (negative)
#: tendon force, a slack tendon that its explicit mode carries as a push (its curve goes to
#: -0.2 F_max) while the fibre shortens far past V_max; or its integrator stalling there.
END_REASONS = ("t_end", "slack", "stalled")


def run(built: Built, *, t_end_s: float, accuracy: float = ACCURACY, interval_s: float = SAMPLE_INTERVAL_S):
    """Integrate a built model to t_end, sampled every `interval_s`.

    The Manager stops at every sample; the bursts' edges are samples, so that
    no step straddles a switch of the excitation. The run ends early where the
    tendon goes slack (END_REASONS): the samples stop at the last one with a
    tendon force >= 0.

    Returns:
        (samples, end_reason): a dict of COLUMNS' arrays, shape (n,), and one of END_REASONS.
    """
    osim = import_opensim()
    state = _initial_state(built)
    edges = [t for onset, duration in built.bursts for t in (onset, onset + duration)]
    for edge in edges:
        if abs(edge / interval_s - round(edge / interval_s)) > 1e-9:
            raise ValueError(f"a burst edge at {edge!r} s is not a multiple of the {interval_s!r} s interval")
    manager = osim.Manager(built.model)
    manager.setIntegratorMethod(osim.Manager.IntegratorMethod_RungeKuttaMerson)
    manager.setIntegratorAccuracy(accuracy)
    state.setTime(0.0)
    manager.initialize(state)
    n = int(round(t_end_s / interval_s))
    rows = [_read(built, state)]
    end_reason = "t_end"
    for k in range(1, n + 1):
        try:
            state = manager.integrate(k * interval_s)
        except RuntimeError:  # SimTK: "Unable to advance time past ..."
            end_reason = "stalled"
            break
        row = _read(built, state)
        if row[COLUMNS.index("tendon_force_N")] < 0.0:
            end_reason = "slack"
            break
        rows.append(row)
    table = np.array(rows)
    return {name: table[:, i] for i, name in enumerate(COLUMNS)}, end_reason


def run_prescribed(unit: Unit, trajectory: Trajectory, *, accuracy: float = ACCURACY):
    """`run` of the unit on a prescribed trajectory."""
    return run(build_prescribed(unit, trajectory), t_end_s=trajectory.t_end_s, accuracy=accuracy)


def run_load(unit: Unit, load: Load, *, accuracy: float = ACCURACY):
    """`run` of the unit on one of the paper's loads."""
    return run(build_load(unit, load), t_end_s=load.t_end_s, accuracy=accuracy)
