"""The one seam between the two integrators: conditions in, `States` out.

"engine" names the choice between them everywhere (the table's `engine`
column, `--engine`): "mujoco" is the MuJoCo model stepped with RK4
(`mjstep`), "reference" the scipy solve of the same equations (`reference`).
Sweeps, the timestep choice, single runs and the studies all run through
`simulate`, so the choice is made here only.
"""

from __future__ import annotations

from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep, reference
from hillmt_mj.sim.states import DomainError, States

#: The integrators, by the name the tables and `--engine` give them.
INTEGRATORS = ("mujoco", "reference")
#: What a failed run raises, on either integrator.
FAILURES = (mjstep.SimulationError, reference.ReferenceError, DomainError, FloatingPointError)


def simulate(
    conditions: list[Params],
    *,
    integrator: str = "mujoco",
    timestep_s: float = mjstep.DEFAULT_TIMESTEP_S,
    sample_dt_s: float | None = None,
    model_path: str | None = None,
    warn_unvalidated: bool = True,
    reuse_model: bool = False,
    unit_step: str = "auto",
) -> list[States]:
    """Run conditions on one integrator; both give States on the same time base.

    Args:
        conditions: the conditions; for "mujoco" they must share their
            excitation timing and end time (they run as one batched model).
        integrator: "mujoco" or "reference".
        timestep_s: the MuJoCo step (s); the reference's sample interval
            where sample_dt_s is not given.
        sample_dt_s: the sample interval of both (s), a whole number of
            timestep_s; default: timestep_s.
        model_path: the MJCF the MuJoCo model builds from; default: the package's.
        warn_unvalidated: warn where the MuJoCo step lies outside the validated
            range; False where the caller checks it against the reference.
        reuse_model: MuJoCo: write the conditions into a batch of the same
            size compiled earlier in this process (`mjstep.simulate`).
        unit_step: MuJoCo: how the units advance over a step (`Controller(unit_step=...)`).

    Returns:
        One `States` per condition, in order.

    Raises:
        ValueError: an unknown integrator.
        One of FAILURES: a run failed (MuJoCo: the whole batch fails).
    """
    sample_dt_s = timestep_s if sample_dt_s is None else sample_dt_s
    if integrator == "mujoco":
        return mjstep.simulate(
            conditions,
            timestep_s=timestep_s,
            sample_every=round(sample_dt_s / timestep_s),
            model_path=model_path,
            warn_unvalidated=warn_unvalidated,
            unit_step=unit_step,
            reuse_model=reuse_model,
        )
    if integrator == "reference":
        return [reference.simulate(p, sample_dt_s=sample_dt_s) for p in conditions]
    raise ValueError(f"unknown engine {integrator!r}; choose one of {', '.join(INTEGRATORS)}")


def simulate_each(conditions: list[Params], *, then=None, **options) -> list:
    """`simulate`, each run's result or the reason (str) it failed, rather than one failure for all.

    One copy's warning or NaN fails a MuJoCo batch: the batch is rerun one
    condition at a time to find which. The reference solves one condition at
    a time anyway, so a failure costs only its own run.

    Args:
        conditions: as `simulate`.
        then: applied to each run's `States` (a failure it raises counts as that run's);
            default: the States themselves.
        **options: `simulate`'s keyword arguments.

    Returns:
        One `then(States)`, or the failure's message, per condition, in order.
    """
    if options.get("integrator", "mujoco") == "reference" and len(conditions) > 1:
        return [o for p in conditions for o in simulate_each([p], then=then, **options)]
    try:
        states = simulate(conditions, **options)
        return [s if then is None else then(s) for s in states]
    except FAILURES as err:
        if len(conditions) == 1:
            return [str(err)]
        return [o for p in conditions for o in simulate_each([p], then=then, **options)]
