"""One entry point for a run on either integrator: params -> traces -> metrics."""

from __future__ import annotations

import dataclasses

from hillmt_mj.params import Params
from hillmt_mj.sim import integrate, mjstep
from hillmt_mj.sim.metrics import Metrics, summarize
from hillmt_mj.sim.states import DomainError, domain_error
from hillmt_mj.sim.traces import Trace, derive

ENGINES = integrate.INTEGRATORS


@dataclasses.dataclass(frozen=True)
class Result:
    """What one run returns: its traces and their summary."""

    trace: Trace
    metrics: Metrics


def run_many(
    conditions: list[Params],
    *,
    engine_name: str = "mujoco",
    timestep_s: float = mjstep.DEFAULT_TIMESTEP_S,
    model_path: str | None = None,
    warn: bool = True,
    unit_step: str = "auto",
) -> list[Result]:
    """Run conditions on one integrator; the engine runs them as one batch.

    Args:
        conditions: the conditions; for the engine they must share their
            excitation timing and end time.
        engine_name: "mujoco" or "reference".
        timestep_s: the engine's step, and the sample interval of both (s).
        model_path: the MJCF the engine builds from; default: the package's.
        warn: warn where the engine's step lies outside the validated range
            (False: the caller says so itself, as `hillmt simulate` does).
        unit_step: the engine's unit step (`Controller(unit_step=...)`).

    Raises:
        DomainError: a run left the model's domain (`states.domain_error`).
    """
    states = integrate.simulate(
        conditions,
        integrator=engine_name,
        timestep_s=timestep_s,
        model_path=model_path,
        warn_unvalidated=warn,
        unit_step=unit_step,
    )
    results = []
    for s in states:
        problem = domain_error(s)
        if problem:
            raise DomainError(problem)
        trace = derive(s)
        results.append(Result(trace=trace, metrics=summarize(trace)))
    return results


def run(params: Params, **kwargs) -> Result:
    """Run one condition; keyword arguments as for `run_many`."""
    return run_many([params], **kwargs)[0]
