"""Running a sweep: batches, worker processes or a Dask cluster, durable parts.

A sweep's jobs are cut into batches. Each batch runs as one MuJoCo model of
N copies (or N reference solves) wherever it is sent, and comes back as table
rows. Each finished batch is written to its own part file, renamed into place
so that a killed sweep leaves only whole parts; the table is assembled from
the parts, in job order, once all are done. `resume` skips the parts already
written, after checking they belong to the same sweep.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import pathlib
import sys

import pandas as pd

from hillmt_mj import engine, reference, sweep, timestep
from hillmt_mj.metrics import summarize
from hillmt_mj.sweep import COLUMNS, INPUT_COLUMNS, Job
from hillmt_mj.traces import derive

#: Most conditions per batch when none is given. The callback's numpy cost is
#: per call, not per copy, so larger batches cost less per run (about 34 ms
#: per 0.6 s run at 64 copies and 29 ms at 256, dt = 1.25e-4 s).
DEFAULT_BATCH_SIZE = 256
FLOAT_FORMAT = "%.12g"


class ResumeError(ValueError):
    """A --resume against parts written by a different sweep."""


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What a finished sweep reports."""

    table_path: pathlib.Path
    runs: int
    failed: int
    skipped: int


def run_batch(
    jobs: list[Job], engine_name: str, timestep_s: float, keep: dict[int, str], model_path: str | None = None
):
    """Run one batch where it is sent: a worker process, a Dask worker or here.

    Returns:
        (rows, traces): one table row per job, in order; and the trace tables
        of the jobs named in `keep` (run -> name).
    """
    rows, traces = [], {}
    for job, outcome in zip(jobs, _outcomes(jobs, engine_name, timestep_s, model_path), strict=True):
        rows.append(_row(job, engine_name, timestep_s, outcome))
        if job.run in keep and not isinstance(outcome, str):
            traces[keep[job.run]] = outcome.to_frame()
    return rows, traces


def _outcomes(jobs: list[Job], engine_name: str, timestep_s: float, model_path: str | None) -> list:
    """The traces of each job's run, or the reason (str) it failed."""
    if engine_name == "reference":
        out = []
        for job in jobs:
            try:
                out.append(derive(reference.simulate(job.params, sample_dt_s=timestep_s)))
            except reference.ReferenceError as err:
                out.append(str(err))
        return out
    try:
        states = engine.simulate([j.params for j in jobs], timestep_s=timestep_s, model_path=model_path)
        return [derive(s) for s in states]
    except (engine.SimulationError, FloatingPointError) as err:
        if len(jobs) == 1:
            return [str(err)]
        # One copy's warning or NaN fails its batch: rerun singly to find which.
        return [o for job in jobs for o in _outcomes([job], engine_name, timestep_s, model_path)]


def _row(job: Job, engine_name: str, timestep_s: float, outcome) -> dict:
    row = {"run": job.run, "set": job.set, "base_run": job.base_run}
    row.update({c: getattr(job.params, c) for c in INPUT_COLUMNS})
    row.update({"engine": engine_name, "timestep_s": timestep_s})
    if isinstance(outcome, str):
        return {**row, "status": "failed", "error": outcome}
    metrics = summarize(outcome).as_dict()
    bad = [k for k, v in metrics.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        return {**row, "status": "failed", "error": f"non-finite {', '.join(bad)}"}
    return {**row, "status": "ok", "error": "", **metrics}


def batches(jobs: list[Job], size: int) -> list[list[Job]]:
    """Consecutive batches of at most `size` jobs."""
    return [jobs[i : i + size] for i in range(0, len(jobs), size)]


def execute(
    jobs: list[Job],
    out_dir: str | pathlib.Path,
    *,
    engine_name: str,
    timestep_s: float,
    fingerprint: dict,
    n_jobs: int = 1,
    scheduler: str | None = None,
    batch_size: int | None = None,
    keep: dict[int, str] | None = None,
    resume: bool = False,
    progress: bool = True,
    model_path: str | None = None,
) -> Outcome:
    """Run jobs, write their parts and then the table `sweep_{engine}.csv`.

    Args:
        jobs: the sweep, in table order.
        out_dir: the sweep's directory.
        engine_name: "mujoco" or "reference".
        timestep_s: the engine's step and the sample interval (s).
        fingerprint: what identifies the sweep (grid, model, versions, step);
            a resume refuses parts written under another.
        n_jobs: worker processes (spawned); 1 runs here.
        scheduler: address of a Dask scheduler; overrides n_jobs.
        batch_size: conditions per batch; default: DEFAULT_BATCH_SIZE, or
            an eighth of the sweep if that is less, so that two workers get
            four batches each. It depends on the sweep alone, so a resume with
            other --jobs finds the same parts.
        keep: run -> name of the runs whose traces to write to traces/.
        resume: keep the parts already written by the same sweep.
        progress: a progress bar on stderr (runs done, rate, time left).
        model_path: the MJCF the engine builds from; default: the package's.

    Raises:
        ResumeError: `resume` with parts of a different sweep.
    """
    from tqdm import tqdm

    out = pathlib.Path(out_dir)
    parts = out / "parts" / engine_name
    keep = keep or {}
    workers = max(n_jobs, 1)
    size = batch_size or max(1, min(DEFAULT_BATCH_SIZE, math.ceil(len(jobs) / 8)))
    todo = batches(jobs, size)
    done = _prepare_parts(parts, fingerprint, resume)
    pending = [b for b in todo if _part_name(b) not in done]
    skipped = len(jobs) - sum(len(b) for b in pending)
    (out / "traces").mkdir(parents=True, exist_ok=True)

    bar = tqdm(
        total=len(jobs),
        initial=skipped,
        desc=f"{engine_name} sweep",
        unit="run",
        disable=not progress,
        file=sys.stderr,
        smoothing=0.1,
    )
    with bar:
        for batch, (rows, traces) in zip(
            pending,
            _dispatch(pending, engine_name, timestep_s, keep, workers, scheduler, model_path),
            strict=True,
        ):
            for name, frame in traces.items():
                _write_atomically(out / "traces" / f"{engine_name}_{name}.csv", frame, float_format="%.10g")
            _write_atomically(parts / _part_name(batch), pd.DataFrame(rows, columns=list(COLUMNS[:-1])))
            bar.update(len(batch))
    table_path = out / f"sweep_{engine_name}.csv"
    runs, failed = _assemble(parts, [_part_name(b) for b in todo], table_path)
    _write_parquet(table_path)
    return Outcome(table_path=table_path, runs=runs, failed=failed, skipped=skipped)


def _dispatch(pending, engine_name, timestep_s, keep, workers, scheduler, model_path):
    """Yield each batch's (rows, traces) in batch order."""
    args = [
        (b, engine_name, timestep_s, {j.run: keep[j.run] for j in b if j.run in keep}, model_path)
        for b in pending
    ]
    if scheduler is not None:
        from hillmt_mj import cluster

        yield from cluster.run(args, scheduler)
    elif workers <= 1:
        for a in args:
            yield run_batch(*a)
    else:
        import concurrent.futures
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(
            max_workers=workers, mp_context=context, initializer=_ignore_sigint
        ) as pool:
            futures = [pool.submit(run_batch, *a) for a in args]
            try:
                for f in futures:
                    yield f.result()
            finally:
                for f in futures:
                    f.cancel()


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stops the sweep cleanly."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _part_name(batch: list[Job]) -> str:
    return f"runs_{batch[0].run:08d}_{batch[-1].run:08d}.csv"


def _prepare_parts(parts: pathlib.Path, fingerprint: dict, resume: bool) -> set[str]:
    """Check or start the parts directory; return the part files already done."""
    stamp = parts / "fingerprint.json"
    if resume and stamp.exists():
        old = json.loads(stamp.read_text())
        if old != fingerprint:
            changed = sorted(k for k in set(old) | set(fingerprint) if old.get(k) != fingerprint.get(k))
            raise ResumeError(
                f"--resume: the parts in {str(parts)!r} were written by a different sweep"
                f" ({', '.join(changed)} differ); use a new --out or drop --resume"
            )
        return {p.name for p in parts.glob("runs_*.csv")}
    if parts.exists():
        for p in parts.glob("*"):
            p.unlink()
    parts.mkdir(parents=True, exist_ok=True)
    _write_atomically(stamp, json.dumps(fingerprint, indent=2, sort_keys=True) + "\n")
    return set()


def _assemble(parts: pathlib.Path, names: list[str], table_path: pathlib.Path) -> tuple[int, int]:
    """Concatenate the parts in order into the table, adding the sensitivity column.

    Reads one part at a time, so memory stays flat as the sweep grows. The
    grid's runs come first in job order, so each sensitivity run's base is
    known when it is reached.
    """
    base_power: dict[int, float] = {}
    runs = failed = 0
    tmp = table_path.with_name(table_path.name + ".tmp")
    with open(tmp, "w") as f:
        for i, name in enumerate(names):
            part = pd.read_csv(parts / name, keep_default_na=False, na_values=[""])
            grid = part["set"] == "grid"
            base_power.update(zip(part.loc[grid, "run"], part.loc[grid, "peak_mt_power_W"], strict=True))
            sens = part["set"].str.startswith("sensitivity_")
            base = part.loc[sens, "base_run"].map(base_power).astype(float)
            part["mt_power_change_pct"] = float("nan")
            part.loc[sens, "mt_power_change_pct"] = 100.0 * (part.loc[sens, "peak_mt_power_W"] / base - 1.0)
            part = part.reindex(columns=list(COLUMNS))
            part.to_csv(f, index=False, header=i == 0, float_format=FLOAT_FORMAT)
            runs += len(part)
            failed += int((part["status"] != "ok").sum())
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, table_path)
    return runs, failed


def _write_parquet(table_path: pathlib.Path) -> None:
    """A Parquet copy of the table beside it, where pyarrow is installed."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return
    table = pd.read_csv(table_path, keep_default_na=False, na_values=[""])
    tmp = table_path.with_suffix(".parquet.tmp")
    table.to_parquet(tmp, index=False)
    os.replace(tmp, table_path.with_suffix(".parquet"))


def _write_atomically(path: pathlib.Path, content, *, float_format: str = FLOAT_FORMAT) -> None:
    """Write a file whole or not at all: to a temporary name, fsync, rename."""
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w") as f:
        if isinstance(content, pd.DataFrame):
            content.to_csv(f, index=False, float_format=float_format)
        else:
            f.write(content)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def run_sweep(
    jobs: list[Job],
    out_dir: str | pathlib.Path,
    *,
    engine_name: str,
    timestep_s: float | str | timestep.Choice,
    grid: dict,
    command: list[str],
    n_jobs: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    model_path: str | None = None,
    batch_size: int | None = None,
) -> Outcome:
    """Run a sweep into out_dir: its table, its figure traces and metadata.json.

    Args:
        timestep_s: the engine's step (s); "auto" to choose it on the
            sweep's corners (`timestep.choose`); or a choice already made.
            The step is recorded in every row, the choice in metadata.json.
        Others: as for `execute`.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if timestep_s == "auto":
        choice = timestep.choose([j.params for j in jobs], model_path=model_path)
    else:
        choice = timestep_s
    if isinstance(choice, timestep.Choice):
        timestep_s = choice.timestep_s
    else:
        choice = None
    stamp = sweep.fingerprint(
        grid=grid, engine_name=engine_name, timestep_s=timestep_s, n_runs=len(jobs), model_path=model_path
    )
    outcome = execute(
        jobs,
        out,
        engine_name=engine_name,
        timestep_s=timestep_s,
        fingerprint=stamp,
        n_jobs=n_jobs,
        scheduler=scheduler,
        keep=sweep.figure_runs(jobs),
        resume=resume,
        progress=progress,
        model_path=model_path,
        batch_size=batch_size,
    )
    meta_path = out / "metadata.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    sweeps = meta.get("sweeps", {})
    sweeps[engine_name] = {
        "timestep_s": timestep_s,
        "timestep_choice": choice.as_dict() if choice else "given",
        "runs": outcome.runs,
        "failed": outcome.failed,
        "table": outcome.table_path.name,
    }
    common = sweep.metadata(grid=grid, command=command, engines=sorted(sweeps), model_path=model_path)
    _write_atomically(meta_path, json.dumps({**common, "sweeps": sweeps}, indent=2, sort_keys=True) + "\n")
    return outcome
