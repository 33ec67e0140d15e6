"""Choosing the engine's timestep for accuracy.

The massless CE is stiff where activation is low: its relaxation rate is
about k V_max |dv/df| / (F_max act), which grows as act decays after the
excitation and with the SEE stiffness k. So no one step suits every
condition. `choose` takes the largest step of a halving ladder at which the
engine meets the 0.5% agreement tolerance against the reference on every
checked condition: the corners of the conditions' parameter box (where the
stiffest condition lies, since the stiffness is monotone in each parameter)
and SPREAD conditions taken evenly through the sweep itself.
"""

from __future__ import annotations

import dataclasses
import itertools

from hillmt_mj import engine, reference
from hillmt_mj.metrics import summarize, worst_scaled_error
from hillmt_mj.params import Params
from hillmt_mj.states import steps_in
from hillmt_mj.sweep import GRID_PARAMETERS
from hillmt_mj.traces import derive

#: Candidate steps (s), largest first; each halves the one before.
LADDER_S = tuple(5e-4 / 2**i for i in range(7))
#: Accept a step when its worst error over tolerance is at most this.
SAFETY = 1.0
#: How many of the sweep's own conditions are checked besides the corners.
SPREAD = 16
#: Parameters whose range spans the box: those a grid may vary.
BOX_PARAMETERS = GRID_PARAMETERS


@dataclasses.dataclass(frozen=True)
class Choice:
    """A chosen timestep and its evidence.

    Attributes:
        timestep_s: the step (s).
        worst_scaled_error: the checked conditions' largest error over tolerance.
        checked: how many conditions were checked (corners and spread).
        tried: (step s, worst scaled error) for every step tried, largest first.
    """

    timestep_s: float
    worst_scaled_error: float
    checked: int
    tried: tuple[tuple[float, float], ...]

    def as_dict(self) -> dict:
        return {
            "rule": f"largest of {len(LADDER_S)} halving steps from {LADDER_S[0]:g} s whose worst error"
            f" is <= {SAFETY:g} x the 0.5% tolerance on the box's corners and {SPREAD} spread conditions",
            **dataclasses.asdict(self),
        }


def corners(conditions: list[Params]) -> list[Params]:
    """The corners of the box the conditions span (at most 2^6, no repeats)."""
    first = conditions[0]
    spans = {}
    for name in BOX_PARAMETERS:
        values = [getattr(p, name) for p in conditions]
        spans[name] = sorted({min(values), max(values)})
    out = []
    for combo in itertools.product(*spans.values()):
        out.append(first.replace(**dict(zip(spans, combo, strict=True))))
    return out


def choose(
    conditions: list[Params], *, ladder: tuple[float, ...] = LADDER_S, model_path: str | None = None
) -> Choice:
    """The largest step of `ladder` that is accurate on the checked conditions.

    Raises:
        ValueError: the excitation's timing is not a whole number of the
            ladder's largest step, or no step is accurate enough.
    """
    stride = max(1, len(conditions) // SPREAD)
    box = corners(conditions)
    box += [p for p in conditions[::stride][:SPREAD] if p not in box]
    sample_dt = ladder[0]
    p = box[0]  # the batch shares one clock, so one condition's timing speaks for all
    for what, value in (("onset_s", p.onset_s), ("duration_s", p.duration_s), ("t_end_s", p.t_end_s)):
        try:
            steps_in(value, sample_dt, what)
        except ValueError:
            raise ValueError(
                f"automatic timestep: {what}={value!r} s must be a whole number of {sample_dt:g} s;"
                " or give the timestep"
            ) from None
    truth = [summarize(derive(reference.simulate(p, sample_dt_s=sample_dt))) for p in box]
    tried = []
    for dt in ladder:
        try:
            # Each step is checked against the reference right here.
            states = engine.simulate(
                box,
                timestep_s=dt,
                sample_every=round(sample_dt / dt),
                model_path=model_path,
                warn_unvalidated=False,
            )
        except engine.SimulationError:
            tried.append((dt, float("inf")))
            continue
        worst = max(worst_scaled_error(summarize(derive(s)), t) for s, t in zip(states, truth, strict=True))
        tried.append((dt, worst))
        if worst <= SAFETY:
            return Choice(timestep_s=dt, worst_scaled_error=worst, checked=len(box), tried=tuple(tried))
    raise ValueError(
        f"automatic timestep: no step down to {ladder[-1]:g} s is accurate enough; give a timestep"
    )
