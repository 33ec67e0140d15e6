"""A stored sweep table re-run with today's code: regression across versions, commits or timesteps.

Each row's condition is rebuilt from its input columns (the extension
columns where the table has them; defaults for the rest) and run on the
row's own integrator (`engine`) at its own step (`timestep_s`). Every summary
metric is scored against the stored value as `compare` scores the engine
against the reference, and the provenance the table's `metadata.json`
recorded (versions, commit, step, model) is set beside today's.

The engine's rows are scored at the given tolerance. The reference's rows,
re-run at their own step, are scored at the reference's own tolerance
(`reference_tolerance`): LSODA at rtol 1e-10 repeats only to its tolerance
on another machine, where round-off changes the steps it takes, and far
more closely than 0.5% anywhere, so a real change shows.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import pathlib

from hillmt_mj.params import PARAMETERS, Params
from hillmt_mj.sim import energy, integrate, reference
from hillmt_mj.sim.metrics import AGREEMENT_FLOORS, AGREEMENT_RTOL, NAMES, summarize
from hillmt_mj.sim.states import domain_error, steps_in
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.check.compare import Scored, Worst, describe, score_metrics, worst_of
from hillmt_mj.sweeps import provenance
from hillmt_mj.sweeps.folder import METADATA, read_table
from hillmt_mj.sweeps.sweep import INPUT_COLUMNS, OPTIONAL_PARAMETERS, STATUS_OK

#: Floors of the metrics AGREEMENT_FLOORS leaves out: a re-run at the same step
#: repeats to round-off, so these only keep a zero from dividing by zero.
EXTRA_FLOORS = {
    "min_ce_power_W": 1e-4,  # W
    "ce_work_J": 1e-6,  # J
    "amplification": 1e-6,
    "recoil_onset_s": 1e-9,  # s
    "inertial_drag_ratio": 1e-6,
    "ce_shortening_at_peak_ce_power_per_v_max": 1e-6,
}
FLOORS = {**AGREEMENT_FLOORS, **EXTRA_FLOORS}
#: The reference's own tolerance, as a multiple of its solver's rtol. LSODA's rtol bounds each
#: step's local error, not the metrics': a change of round-off alone (another machine; measured
#: here by moving one input of each of the 315 replication runs by one ulp) changes the steps it
#: takes and moves a metric by up to 0.2 x (1000 rtol), with its floors scaled alike
#: (`reference_floors`); a real change of 1e-4 (relative) is 1000 times over it.
REFERENCE_RTOL_FACTOR = 1000.0
#: The provenance compared, from the sweep's entry in metadata.json.
PROVENANCE_KEYS = ("package_version", "mujoco_version", "git_commit", "git_dirty", "mjcf_sha256")


class TableError(ValueError):
    """A table that cannot be read back as a sweep table."""


@dataclasses.dataclass(frozen=True)
class Regression(Scored):
    """What `check_table` returns.

    Attributes:
        table: the table's path.
        rows: one dict per table row (`{metric}_value` today's, `_truth` the table's).
        worst: the worst row of each metric, in the table's order of metrics.
        tolerance: the relative tolerance of the engine's rows (1).
        reference_tolerance: the relative tolerance of the reference's rows,
            its own (`reference_tolerance`); None where the table has none
            or every row is re-run at another step, and so at `tolerance`.
        provenance: (field, the table's, today's) for each field that differs;
            the step is a field where rows' steps differ from metadata's.
        notes: what could not be compared (no metadata.json, a table edited since).
    """

    table: pathlib.Path
    rows: list[dict]
    worst: list[Worst]
    tolerance: float
    provenance: list[tuple[str, object, object]]
    notes: list[str]
    reference_tolerance: float | None = None

    def lines(self) -> list[str]:
        return [w.line("now", "table") for w in self.worst]


def reference_tolerance(meta: dict | None) -> float:
    """The reference's own relative tolerance (1): REFERENCE_RTOL_FACTOR x the rtol its table records.

    The rtol is the one its `metadata.json` states (`reference_rtol`), else the
    reference's default (`reference.DEFAULT_RTOL`).
    """
    rtol = (meta or {}).get("reference_rtol")
    if not isinstance(rtol, (int, float)) or isinstance(rtol, bool) or not 0.0 < rtol < 1.0:
        rtol = reference.DEFAULT_RTOL
    return REFERENCE_RTOL_FACTOR * float(rtol)


def reference_floors(tolerance: float) -> dict[str, float]:
    """FLOORS scaled to a relative tolerance: they are the absolute errors allowed at AGREEMENT_RTOL."""
    return {m: floor * tolerance / AGREEMENT_RTOL for m, floor in FLOORS.items()}


def read(path: str | pathlib.Path):
    """The table, and its sweep's metadata.json entry (None where there is none)."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise TableError(f"table {str(path)!r} does not exist")
    try:
        table = read_table(path)
    except (OSError, ValueError) as err:
        raise TableError(f"table {str(path)!r} cannot be read: {err}") from None
    needed = {"run", "engine", "timestep_s", "status", *INPUT_COLUMNS, *NAMES}
    missing = sorted(needed - set(table.columns))
    if missing:
        raise TableError(f"table {str(path)!r} is not a sweep table: no column {', '.join(missing)}")
    if table.empty:
        raise TableError(f"table {str(path)!r} has no rows")
    engines = set(table["engine"].astype(str))
    if not engines <= set(integrate.INTEGRATORS):
        raise TableError(
            f"table {str(path)!r}: unknown engine {sorted(engines - set(integrate.INTEGRATORS))}"
        )
    return table, _metadata(path, table)


def _metadata(path: pathlib.Path, table):
    meta_path = path.with_name(METADATA)
    try:
        meta = json.loads(meta_path.read_text())
        entry = meta["sweeps"][str(table["engine"].iloc[0])]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    shared = ("numpy_version", "scipy_version", "python_version", "reference_rtol")
    return {**{k: meta.get(k) for k in shared}, **entry}


def conditions(table) -> list[Params]:
    """Each row's condition: its input columns, its extension columns where present, defaults else."""
    names = [c for c in INPUT_COLUMNS + OPTIONAL_PARAMETERS if c in table.columns]
    out = []
    for i, row in table.iterrows():
        values = {n: _value(n, row[n]) for n in names}
        try:
            out.append(Params(**values))
        except (TypeError, ValueError) as err:
            raise TableError(f"row {i}: not a valid condition: {err}") from None
    return out


def _value(name: str, x):
    # pandas reads the switches as numpy bools, the numbers as numpy floats and the law's names as
    # strings; a law length not given is an empty cell (NaN), its default None.
    if isinstance(x, str):
        return x
    if isinstance(x, bool) or type(x).__name__ == "bool_":
        return bool(x)
    if x != x and PARAMETERS[name].default is None:
        return None
    return float(x)


def _provenance(meta, table, path: pathlib.Path) -> tuple[list, list[str]]:
    import mujoco

    from hillmt_mj._version import __version__
    from hillmt_mj.model import files

    notes = []
    if meta is None:
        return [], [f"no {METADATA} with this table's sweep beside it: its provenance is unknown"]
    now = {
        "package_version": __version__,
        "mujoco_version": mujoco.__version__,
        **provenance.provenance(),
        "mjcf_sha256": files.model_hash(None),
    }
    diffs = [(k, meta.get(k), now[k]) for k in PROVENANCE_KEYS if meta.get(k) != now[k]]
    steps = sorted(set(table["timestep_s"].astype(float)))
    if meta.get("timestep_s") is not None and steps != [float(meta["timestep_s"])]:
        diffs.append(("timestep_s", meta.get("timestep_s"), steps))
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    if meta.get("table_sha256") not in (None, digest):
        notes.append(f"the table differs from the one its {METADATA} recorded (edited since it was written)")
    return diffs, notes


def check_table(
    path: str | pathlib.Path, *, tolerance: float = AGREEMENT_RTOL, timestep_s: float | None = None
) -> Regression:
    """Re-run every row of a sweep table on its own integrator and step, and score each metric.

    Args:
        path: the table (a sweep's `sweep_{engine}.csv`; its `metadata.json` beside it).
        tolerance: the relative tolerance of the engine's rows (1); the
            reference's rows, at their own step, are scored at the
            reference's own (`reference_tolerance`), at timestep_s at this.
        timestep_s: re-run every row at this step instead (s): does a changed
            step move the numbers? It is reported as a provenance difference.

    Raises:
        TableError: the file is missing or is not a sweep table.
    """
    path = pathlib.Path(path)
    table, meta = read(path)
    params = conditions(table)
    diffs, notes = _provenance(meta, table, path)
    if timestep_s is not None:
        recorded = sorted(set(table["timestep_s"].astype(float)))
        if recorded != [timestep_s]:
            diffs.append(("timestep_s", recorded[0] if len(recorded) == 1 else recorded, timestep_s))
    # At another step the reference's numbers move with its sampling: the given tolerance decides.
    own = timestep_s is None and (table["engine"].astype(str) == "reference").any()
    ref_tol = reference_tolerance(meta) if own else None
    rows = []
    for (_, stored), p in zip(table.iterrows(), params, strict=True):
        if ref_tol is not None and str(stored["engine"]) == "reference":
            rows.append(_row(stored, p, ref_tol, timestep_s, reference_floors(ref_tol)))
        else:
            rows.append(_row(stored, p, tolerance, timestep_s, FLOORS))
    return Regression(
        table=path,
        rows=rows,
        worst=worst_of(rows, ("status", *NAMES)),
        tolerance=tolerance,
        provenance=diffs,
        notes=notes,
        reference_tolerance=ref_tol,
    )


def _row(stored, p: Params, tolerance: float, timestep_s: float | None, floors: dict) -> dict:
    """One table row re-run (at its own step, or timestep_s): status, then each metric against the table's."""
    engine = str(stored["engine"])
    step = float(stored["timestep_s"]) if timestep_s is None else timestep_s
    row = {
        "run": int(stored["run"]),
        "condition": describe(p),
        "params": p,
        "engine": engine,
        "timestep_s": step,
    }
    was_ok = str(stored["status"]).strip() == STATUS_OK
    try:
        for what in ("onset_s", "duration_s", "t_end_s"):
            steps_in(getattr(p, what), step, what)
    except ValueError as err:  # a step that does not divide the row's timing: an edited table
        raise TableError(f"run {row['run']}: {err}") from None
    try:
        (states,) = integrate.simulate([p], integrator=engine, timestep_s=step, warn_unvalidated=False)
        problem = domain_error(states)
    except integrate.FAILURES as err:
        problem = str(err)
    if not problem:  # the run checks itself as the sweep's did (`sim.energy`)
        trace = derive(states)
        row[f"{energy.ENERGY}_value"] = residual = energy.residual_1(trace)
        problem = energy.problem(residual)
    now_ok = not problem
    row.update(status_value="ok" if now_ok else "failed", status_truth="ok" if was_ok else "failed")
    row["status_scaled"] = 0.0 if now_ok == was_ok else math.inf
    row["error"] = problem or ""
    if now_ok and was_ok:
        mine = summarize(trace).as_dict()
        truth = {m: _stored(stored[m]) for m in NAMES}
        score_metrics(row, mine, truth, rtol=tolerance, metrics=NAMES, floors=floors)
        if energy.ENERGY in stored:  # a table from before the column has none to show
            row[f"{energy.ENERGY}_truth"] = _stored(stored[energy.ENERGY])
    return row


def _stored(x):
    return x if isinstance(x, str) else float(x)
