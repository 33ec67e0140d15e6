"""Reference-vs-engine regression checks for your own pytest suite (docs/regression.md).

Each helper returns its result when every metric is within tolerance and
raises an AssertionError naming the worst metric, its condition and both
values when one is not::

    from hillmt_mj.params import Params
    from hillmt_mj.testing import assert_matches_reference

    def test_my_muscle_is_accurate():
        assert_matches_reference([Params(stiffness_N_per_m=5000.0)], timestep_s=1e-4)

The implementation is `hillmt_mj.studies.check`; this module is its public face.
"""

from __future__ import annotations

from hillmt_mj.params import Params
from hillmt_mj.sim.metrics import AGREEMENT_RTOL
from hillmt_mj.studies.check import against, compare, host, prescribed

__all__ = ["assert_matches_reference", "assert_matches_table", "assert_unit_matches_reference"]


def _raise_unless_passed(result, value_name: str, truth_name: str, what: str):
    worst = result.failing()
    if worst is not None:
        raise AssertionError(f"{what}: {worst.line(value_name, truth_name)}")
    return result


def assert_matches_reference(
    conditions: Params | list[Params],
    *,
    tolerance: float = AGREEMENT_RTOL,
    timestep_s: float | str = "auto",
    n_jobs: int = 1,
) -> compare.Comparison:
    """Assert that the MuJoCo engine matches the scipy reference on these conditions.

    Scores the peak metrics (with the test suite's absolute floors), the
    amplification, the classification and the MT power trace.

    Args:
        conditions: one condition or several (extensions included).
        tolerance: the relative tolerance (1).
        timestep_s: the engine's step (s), or "auto": the sweeps' choice.
        n_jobs: worker processes (spawned); 1 runs here.

    Returns:
        The comparison (`rows`, `worst`), when every metric passes.

    Raises:
        AssertionError: a metric out of tolerance; the message names it, its
            condition, the engine's and the reference's values.
    """
    conditions = [conditions] if isinstance(conditions, Params) else list(conditions)
    result = compare.check_conditions(conditions, tolerance=tolerance, timestep_s=timestep_s, n_jobs=n_jobs)
    return _raise_unless_passed(result, "engine", "reference", "engine does not match the reference")


def assert_matches_table(
    path, *, tolerance: float = AGREEMENT_RTOL, timestep_s: float | None = None
) -> against.Regression:
    """Assert that today's code reproduces a stored sweep table, each row on its own engine and step.

    Differences of provenance alone (versions, commit) do not fail; they are
    in the result's `provenance`. With `timestep_s` (s), every row is re-run
    at that step instead: whether a changed step moves the numbers.

    Raises:
        AssertionError: a metric or a run's status differs beyond tolerance;
            the message names it, the row's run and condition, today's and the
            table's values.
        ValueError: the file is missing or is not a sweep table.
    """
    result = against.check_table(path, tolerance=tolerance, timestep_s=timestep_s)
    return _raise_unless_passed(result, "now", "table", f"{path} is not reproduced")


def assert_unit_matches_reference(
    model,
    data_or_recording=None,
    prefix: str | None = None,
    *,
    clock: Params | None = None,
    tolerance: float = AGREEMENT_RTOL,
):
    """Assert that a unit of your own host matches the reference.

    With `data_or_recording`, any host (multi-body, free-floating, a unit on
    a spatial tendon): the unit's run is scored against the reference ODE of
    the unit alone, driven by the MT length L_MT(t) recorded from that run
    (`hillmt_mj.studies.check.prescribed`): its force, CE length and CE power
    traces, each within `tolerance` of the reference trace's peak (or range).
    Without, the host must be one hinge with one unit and one drag site and
    nothing else acting on it: then it is the paper's model with mass I / R²,
    EMA r / R, and its metrics are scored against the paper condition's
    reference (`hillmt_mj.studies.check.host`).

    Args:
        model: the compiled host (RK4; its timestep is the engine's step).
        data_or_recording: an MjData to run from (under `Controller(model)`,
            every unit given clock's burst), or a `mjstep.record` Recording of
            a run you made; None: the single-hinge check.
        prefix: the unit to check; default: the model's only unit.
        clock: the excitation's onset, duration and end time (s); default:
            the paper's.
        tolerance: the relative tolerance (1).

    Returns:
        The comparison (a `prescribed.UnitComparison`, or for the hinge a
        `compare.Comparison`), when it passes.

    Raises:
        ValueError: (the hinge check) the host is not such a hinge; or no such unit.
        AssertionError: a trace or metric out of tolerance; the message names it.
    """
    if data_or_recording is None:
        result = host.check_hinge(model, clock=clock, tolerance=tolerance)
        return _raise_unless_passed(result, "unit", "reference", "unit does not match the reference")
    result = prescribed.check_unit(model, data_or_recording, prefix, clock=clock, tolerance=tolerance)
    if not result.passed:
        raise AssertionError(f"unit does not match the reference: {result.line()}")
    return result
