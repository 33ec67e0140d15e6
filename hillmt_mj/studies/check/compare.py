"""Both integrators on the same conditions, each metric's error over its tolerance.

A metric's scaled error is |engine - reference| over max(tolerance |reference|,
floor), with the absolute floors the test suite uses for values near zero
(`metrics.AGREEMENT_FLOORS`): at most 1 agrees. The MT power trace is scored
too: its largest difference over time, over the reference trace's largest
magnitude, over the tolerance. The classifications must be equal.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hillmt_mj.params import Params
from hillmt_mj.sim import energy, integrate
from hillmt_mj.sim.metrics import AGREEMENT_FLOORS, AGREEMENT_RTOL, summarize
from hillmt_mj.sim.states import domain_error
from hillmt_mj.sim.traces import derive
from hillmt_mj.sweeps import execute, pool, timestep

#: The metrics scored, with the floors the tests use (W, N, J).
CHECKED = tuple(AGREEMENT_FLOORS)
#: The name the MT power trace's score goes under.
TRACE = "mt_power_W_trace"
#: The classification's name; it agrees or not, and scores 0 or inf.
CLASSIFICATION = "classification"
#: Every scored name, in report order.
SCORED = (*CHECKED, "amplification", CLASSIFICATION, TRACE)
#: Most conditions per MuJoCo batch (one model of N copies): a sweep's.
BATCH_SIZE = execute.DEFAULT_BATCH_SIZE


def scaled(value: float, truth: float, *, rtol: float, floor: float) -> float:
    """|value - truth| over max(rtol |truth|, floor), 0 where both are the same non-finite value."""
    if value == truth:
        return 0.0
    if not (math.isfinite(value) and math.isfinite(truth)):
        return math.inf
    bound = max(rtol * abs(truth), floor)
    return abs(value - truth) / bound if bound > 0.0 else math.inf


def trace_error(power_W: np.ndarray, truth_W: np.ndarray) -> float:
    """The largest |difference| of two power traces over time, over the truth's largest |value| (1)."""
    scale = float(np.max(np.abs(truth_W)))
    diff = float(np.max(np.abs(power_W - truth_W)))
    return diff / scale if scale > 0.0 else (0.0 if diff == 0.0 else math.inf)


def describe(params: Params) -> str:
    """A condition in one line: the load, then every field set away from its default."""
    default = Params()
    shown = ["mass_kg", "beta_kg_per_m", "ema"]
    shown += [
        f.name
        for f in dataclasses.fields(Params)
        if f.name not in shown and getattr(params, f.name) != getattr(default, f.name)
    ]
    # 6 significant digits: an EMA read back from a host as 0.09999999999999999 reads 0.1.
    return ", ".join(f"{name}={_short(getattr(params, name))}" for name in shown)


def _short(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else repr(value)


@dataclasses.dataclass(frozen=True)
class Worst:
    """The worst run of one scored metric.

    Attributes:
        metric: its name (one of SCORED).
        scaled_error: its error over tolerance (<= 1 agrees).
        run: the run's index.
        condition: the run's condition (`describe`).
        value: the value checked (engine, or today's run).
        truth: the value it is checked against (reference, or the table's).
    """

    metric: str
    scaled_error: float
    run: int
    condition: str
    value: object
    truth: object

    @property
    def passed(self) -> bool:
        return self.scaled_error <= 1.0

    def line(self, value_name: str, truth_name: str) -> str:
        verdict = "ok" if self.passed else "FAILS"
        return (
            f"{self.metric}: worst {self.scaled_error:.3g} x tolerance ({verdict}) at run {self.run}"
            f" ({self.condition}): {value_name} {_show(self.value)}, {truth_name} {_show(self.truth)}"
        )


def _show(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def worst_of(rows: list[dict], metrics: tuple[str, ...]) -> list[Worst]:
    """Per metric, the row of largest scaled error (`{m}_scaled`, `{m}_value`, `{m}_truth` keys)."""
    out = []
    for m in metrics:
        scored = [r for r in rows if f"{m}_scaled" in r and not _missing(r[f"{m}_scaled"])]
        if not scored:
            continue
        row = max(scored, key=lambda r: r[f"{m}_scaled"])
        out.append(
            Worst(
                m,
                float(row[f"{m}_scaled"]),
                int(row["run"]),
                row["condition"],
                row[f"{m}_value"],
                row[f"{m}_truth"],
            )
        )
    return out


def _missing(x) -> bool:
    return isinstance(x, float) and math.isnan(x)


def score_metrics(row: dict, mine: dict, truth: dict, *, rtol: float, metrics, floors: dict) -> None:
    """Fill row's `{m}_value`, `{m}_truth`, `{m}_scaled` for each metric (classification: equal or inf)."""
    for m in metrics:
        row[f"{m}_value"], row[f"{m}_truth"] = mine[m], truth[m]
        if isinstance(truth[m], str) or isinstance(mine[m], str):
            row[f"{m}_scaled"] = 0.0 if mine[m] == truth[m] else math.inf
        else:
            row[f"{m}_scaled"] = scaled(float(mine[m]), float(truth[m]), rtol=rtol, floor=floors.get(m, 0.0))


def compare_batch(
    runs: list[int], conditions: list[Params], timestep_s: float, rtol: float, model_path: str | None = None
) -> list[dict]:
    """One row per condition: both integrators' metrics, and each one's error over tolerance.

    The conditions share their excitation timing (they run as one MuJoCo model).
    A run that fails on one side only scores inf on every metric; one that
    fails on both (outside the model's domain) agrees.
    """
    engine = _engine(conditions, timestep_s, model_path)
    rows = []
    for run, p, mine in zip(runs, conditions, engine, strict=True):
        truth = _reference(p, timestep_s)
        row = {"run": run, "condition": describe(p), "params": p}
        if isinstance(mine, str) or isinstance(truth, str):
            both = isinstance(mine, str) and isinstance(truth, str)
            row["status"] = "both failed" if both else "failed"
            row["error"] = "; ".join(
                f"{side}: {o}" for side, o in (("mujoco", mine), ("reference", truth)) if isinstance(o, str)
            )
            for m in SCORED:
                row[f"{m}_value"] = mine if isinstance(mine, str) else "ran"
                row[f"{m}_truth"] = truth if isinstance(truth, str) else "ran"
                row[f"{m}_scaled"] = 0.0 if both else math.inf
            rows.append(row)
            continue
        score_pair(row, mine, truth, rtol)
        # Each side's energy balance (both within `energy.ENERGY_RESIDUAL_TOL`, or `_traces` failed it).
        row[f"{energy.ENERGY}_value"], row[f"{energy.ENERGY}_truth"] = map(energy.residual_1, (mine, truth))
        rows.append(row)
    return rows


def score_pair(row: dict, mine, truth, rtol: float) -> None:
    """Fill row with the scores of one run's engine traces `mine` against the reference's `truth`."""
    row.update(status="ok", error="")
    a, b = summarize(mine).as_dict(), summarize(truth).as_dict()
    floors = {**AGREEMENT_FLOORS, "amplification": 0.0}
    score_metrics(row, a, b, rtol=rtol, metrics=SCORED[:-1], floors=floors)
    # Both values at the sample where the traces differ most.
    at = int(np.argmax(np.abs(mine.mt_power_W - truth.mt_power_W)))
    row[f"{TRACE}_value"] = float(mine.mt_power_W[at])
    row[f"{TRACE}_truth"] = float(truth.mt_power_W[at])
    row["trace_worst_time_s"] = float(truth.time_s[at])
    row[f"{TRACE}_scaled"] = trace_error(mine.mt_power_W, truth.mt_power_W) / rtol


def _engine(conditions, timestep_s, model_path) -> list:
    """Each condition's MuJoCo traces, or why it failed (str); a failed batch is rerun singly."""
    return integrate.simulate_each(
        conditions,
        then=_traces,
        integrator="mujoco",
        timestep_s=timestep_s,
        model_path=model_path,
        warn_unvalidated=False,
    )


def _reference(p: Params, timestep_s: float):
    try:
        (states,) = integrate.simulate([p], integrator="reference", timestep_s=timestep_s)
    except integrate.FAILURES as err:
        return str(err)
    return _traces(states)


def _traces(states):
    """A run's traces, or why it failed: outside the model's domain, or its energy books do not close."""
    problem = domain_error(states)
    if problem:
        return problem
    trace = derive(states)
    return energy.problem(energy.residual_1(trace)) or trace  # the run checks itself (`sim.energy`)


def batches(conditions: list[Params], n_jobs: int) -> list[tuple[list[int], list[Params]]]:
    """(runs, conditions) batches that share their excitation timing; about 2 per worker when n_jobs > 1."""
    groups: dict[tuple, list[int]] = {}
    for i, p in enumerate(conditions):
        groups.setdefault((p.onset_s, p.duration_s, p.t_end_s), []).append(i)
    size = BATCH_SIZE if n_jobs <= 1 else max(1, min(BATCH_SIZE, math.ceil(len(conditions) / (2 * n_jobs))))
    out = []
    for runs in groups.values():
        for k in range(0, len(runs), size):
            chunk = runs[k : k + size]
            out.append((chunk, [conditions[i] for i in chunk]))
    return out


class Scored:
    """A result with a worst run per metric (`worst`): whether all pass, and the one furthest out."""

    worst: list[Worst]

    @property
    def passed(self) -> bool:
        return all(w.passed for w in self.worst)

    def failing(self) -> Worst | None:
        """The metric furthest out of tolerance, None when all pass."""
        bad = [w for w in self.worst if not w.passed]
        return max(bad, key=lambda w: w.scaled_error) if bad else None


@dataclasses.dataclass(frozen=True)
class Comparison(Scored):
    """What `check_conditions` returns.

    Attributes:
        rows: one dict per run (`compare_batch`), in run order.
        worst: the worst run of each scored metric, in SCORED order.
        tolerance: the relative tolerance (1).
        timestep_s: the engine's step, and both sides' sample interval (s).
        timestep_choice: the automatic choice's record, or "given".
    """

    rows: list[dict]
    worst: list[Worst]
    tolerance: float
    timestep_s: float
    timestep_choice: object

    def lines(self) -> list[str]:
        return [w.line("engine", "reference") for w in self.worst]


def check_conditions(
    conditions: list[Params],
    *,
    tolerance: float = AGREEMENT_RTOL,
    timestep_s: float | str = "auto",
    n_jobs: int = 1,
    model_path: str | None = None,
) -> Comparison:
    """Run conditions on the engine and the reference, and score every metric.

    Args:
        conditions: the conditions (any the sweeps accept, extensions included).
        tolerance: the relative tolerance (1); the floors stay the tests'.
        timestep_s: the engine's step (s), or "auto": the sweeps' choice
            (`timestep.choose`, accurate to 0.5% on the conditions' corners).
        n_jobs: worker processes (spawned); 1 runs here.
        model_path: the MJCF the engine builds from; default: the package's.

    Raises:
        ValueError: no conditions, or no automatic timestep fits them.
    """
    if not conditions:
        raise ValueError("no conditions to check")
    with pool.shared(n_jobs) as executor:
        if timestep_s == "auto":
            choice = timestep.choose(conditions, model_path=model_path, executor=executor)
            step, record = choice.timestep_s, choice.as_dict()
        else:
            step, record = float(timestep_s), "given"
        work = batches(conditions, n_jobs)
        if executor is None:
            done = [compare_batch(runs, ps, step, tolerance, model_path) for runs, ps in work]
        else:
            futures = [
                executor.submit(compare_batch, runs, ps, step, tolerance, model_path) for runs, ps in work
            ]
            done = [f.result() for f in futures]
    rows = sorted((r for batch in done for r in batch), key=lambda r: r["run"])
    return Comparison(
        rows=rows, worst=worst_of(rows, SCORED), tolerance=tolerance, timestep_s=step, timestep_choice=record
    )
