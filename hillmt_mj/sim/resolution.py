"""Whether a run's step resolves it: the run again at half the step, its metrics compared.

The implicit unit step (`physics.unit_step`) keeps a unit stable at any step,
so a step too coarse no longer blows up: it gives a smooth, wrong answer (a
light load at k = 1250 N/m and 1 ms: -0.8% of peak MT power; docs/model.md).
Step halving measures that error where it occurs: for a method of order p the
error at h is about 2^p / (2^p - 1) times the change to h / 2 (4/3 for the
second-order implicit step, 16/15 for RK4's explicit rates). A change within
`TOLERANCE_1` holds the run's error within the project's 0.5% tolerance
against the reference.
"""

from __future__ import annotations

from hillmt_mj.params import Params
from hillmt_mj.sim import runs

#: The metrics compared: the peaks and the work that every table reports.
STEP_METRICS = ("peak_mt_power_W", "peak_ce_power_W", "peak_force_N", "ce_work_J")
#: The largest relative change to half the step that a run may show (1): 0.5% x 3/4, less a margin.
TOLERANCE_1 = 3e-3


def step_change_1(result: runs.Result, params: Params, *, timestep_s: float, **options) -> float:
    """The largest relative change of `STEP_METRICS` when the run is redone at half its step (1).

    Args:
        result: the run at `timestep_s` (`runs.run`).
        params: its condition.
        timestep_s: its MuJoCo step (s).
        **options: the rest of `runs.run`'s keyword arguments, as the run had them.
    """
    halved = runs.run(params, timestep_s=0.5 * timestep_s, **options).metrics
    change = 0.0
    for name in STEP_METRICS:
        fine, coarse = getattr(halved, name), getattr(result.metrics, name)
        scale = max(abs(fine), abs(coarse))
        if scale > 0.0:
            change = max(change, abs(coarse - fine) / scale)
    return change


def unresolved(change_1: float, timestep_s: float) -> str | None:
    """The one-line reason a run at `timestep_s` (s) with this step change (1) is not counted, or None."""
    if change_1 <= TOLERANCE_1:
        return None
    return (
        f"--dt {timestep_s:g} s does not resolve this run: its metrics move by {change_1:.2%} at half"
        f" the step (at most {TOLERANCE_1:.1%} keeps it within 0.5% of the reference); use a smaller --dt"
    )
