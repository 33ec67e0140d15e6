"""Running a sweep: batches, worker processes or a Dask cluster, durable parts.

A sweep's jobs are cut into batches. Each batch runs as one MuJoCo model of
N copies (or N reference solves) wherever it is sent, and comes back as table
rows. Each finished batch is written to its own part file (`parts`): renamed
into place, so that a killed sweep leaves only whole parts, and recorded with
its checksum in a manifest. The table is assembled from the verified parts, in
job order, once all are done. `resume` reruns any part that fails
verification. The command that runs a sweep locks its folder once
(`lock.hold`, `cli.checks.in_folder`); nothing here takes the lock again.
"""

from __future__ import annotations

import collections
import concurrent.futures
import contextlib
import dataclasses
import hashlib
import itertools
import json
import math
import pathlib
import threading
from collections.abc import Iterable, Iterator

from hillmt_mj.model import pulley
from hillmt_mj.sim import mjstep
from hillmt_mj.sweeps import notice, parts, pool, provenance, sweep, timestep
from hillmt_mj.sweeps.batch import batches, release_freed_memory, run_batch, step_of
from hillmt_mj.sweeps.folder import SweepFolder, write_atomically
from hillmt_mj.sweeps.parquet import PARQUET_ROW_GROUP  # noqa: F401 (also the old path)
from hillmt_mj.sweeps.parquet import write_parquet as _write_parquet
from hillmt_mj.sweeps.parts import IncompleteTableError, ResumeError
from hillmt_mj.sweeps.sweep import Job

__all__ = [
    "IncompleteTableError",
    "Outcome",
    "ResumeError",
    "batches",
    "execute",
    "run_batch",
    "run_sweep",
    "step_of",
]

#: Most conditions per batch when none is given. With the compiled callback a
#: copy-step costs the same from 64 copies to 256, while a batch's memory (its
#: spec, model and recording) grows with its copies: a 1,000-condition sweep
#: at --jobs 1 took 11.7-11.9 s at 64-192 copies against 12.2-12.7 s at 256,
#: and peaked at 357 MB against 466 MB (docs/performance.md, issue 21).
DEFAULT_BATCH_SIZE = 128
#: Batches a parallel sweep is cut into at least (two workers get four each),
#: so that no worker waits long for another's last batch.
PARALLEL_BATCHES = 8
#: Batches queued per worker process: enough that no worker waits for the
#: parent, few enough that results do not pile up in it.
IN_FLIGHT_PER_WORKER = 2
WORKERS, DEFAULT_WORKERS = pool.WORKERS, pool.DEFAULT_WORKERS


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What a finished sweep reports.

    Attributes:
        readings: run -> {(interval s, offset s): metrics' dict} of the
            further readings asked for (`execute`'s `readings`), for the ok
            runs this call stepped (none of the parts a resume kept).
    """

    table_path: pathlib.Path
    runs: int
    failed: int
    skipped: int
    readings: dict = dataclasses.field(default_factory=dict, compare=False, repr=False)


def default_batch_size(n_conditions: int, *, n_jobs: int = 1, scheduler: str | None = None) -> int:
    """Conditions per batch when none is given: DEFAULT_BATCH_SIZE, or less to give workers several each.

    At n_jobs 1 with no scheduler, DEFAULT_BATCH_SIZE (a kill loses up to one
    batch of runs). With workers or a cluster, also at most a PARALLEL_BATCHES-th
    of the sweep. Beyond PARALLEL_BATCHES x DEFAULT_BATCH_SIZE conditions the
    size no longer depends on the sweep's, so neither does a batch's memory.
    """
    if n_jobs <= 1 and scheduler is None:
        return DEFAULT_BATCH_SIZE
    return max(1, min(DEFAULT_BATCH_SIZE, math.ceil(n_conditions / PARALLEL_BATCHES)))


def execute(
    jobs: list[Job],
    out_dir: str | pathlib.Path,
    *,
    engine_name: str,
    timestep_s: float | timestep.Steps,
    fingerprint: dict,
    n_jobs: int = 1,
    scheduler: str | None = None,
    batch_size: int | None = None,
    keep: dict[int, str] | None = None,
    resume: bool = False,
    progress: bool = True,
    model_path: str | None = None,
    warn=None,
    executor: concurrent.futures.Executor | None = None,
    workers: str = DEFAULT_WORKERS,
    readings: tuple[tuple[float, float], ...] = (),
) -> Outcome:
    """Run jobs, write their parts and then the tables `sweep_{engine}.csv` and `.parquet`.

    Args:
        jobs: the sweep, in table order.
        out_dir: the sweep's directory; the command holds its lock (`lock.hold`).
        engine_name: "mujoco" or "reference".
        timestep_s: the engine's step and the sample interval (s), or a
            step per group of stiffness (`timestep.Steps`): each batch
            holds one group's jobs.
        fingerprint: what identifies the sweep (grid, model, versions, step);
            a resume refuses parts written under another.
        n_jobs: worker processes (spawned); 1 runs here.
        scheduler: address of a Dask scheduler; overrides n_jobs.
        batch_size: conditions per batch; default: `default_batch_size`
            (at most DEFAULT_BATCH_SIZE; a kill loses up to one batch of
            runs). A resume finds the parts of the same batch size: give
            batch_size to resume a sweep under other --jobs.
        keep: run -> name of the runs whose traces to write to traces/.
        resume: keep the parts already written by the same sweep that pass
            verification; rerun the others.
        progress: a progress bar on stderr (runs done, rate, time left).
        model_path: the MJCF the engine builds from; default: the package's.
        warn: called with each one-line notice (a part rerun); default:
            printed to stderr.
        executor: the worker pool to run the batches on (a command's shared
            pool, `pool.shared`), with n_jobs its workers; None: n_jobs > 1
            starts one for the sweep.
        workers: at n_jobs > 1, what runs the engine's batches (one of
            WORKERS): "threads", n threads of this process under one shared
            installation of the compiled callback (no start-up, no pickling;
            `executor` then serves the reference only), or "processes", the
            pool. The tables are the same bytes either way. The reference
            runs on processes whatever this says.

    Raises:
        ResumeError: `resume` with parts of a different sweep.
        IncompleteTableError: the parts do not give one verified row per job.
    """
    out = SweepFolder(pathlib.Path(out_dir))
    out.root.mkdir(parents=True, exist_ok=True)
    warn = warn or notice.warn
    folder = out.parts(engine_name)
    keep = keep or {}
    size = batch_size or default_batch_size(len(jobs), n_jobs=n_jobs, scheduler=scheduler)
    todo = batches(jobs, size, timestep_s)
    manifest = parts.prepare(folder, fingerprint=fingerprint, resume=resume, batches=todo, warn=warn)
    kept = set(manifest)  # the parts a resume keeps: verified, each one of this sweep's batches
    skipped = sum(record["rows"] for record in manifest.values())

    def pending():  # made one batch at a time, on each pass: the grid is never held whole
        return (b for b in todo if parts.name(b) not in kept)

    out.traces.mkdir(parents=True, exist_ok=True)

    bar = notice.bar(
        total=len(jobs), initial=skipped, desc=f"{engine_name} sweep", unit="run", progress=progress
    )
    if workers not in WORKERS:
        raise ValueError(f"unknown workers {workers!r}; choose one of {', '.join(WORKERS)}")
    if workers == "threads" and engine_name == "mujoco" and scheduler is None and n_jobs > 1:
        dispatched = _on_threads(pending(), engine_name, timestep_s, keep, n_jobs, model_path, readings)
    else:
        dispatched = _dispatch(
            pending(),
            engine_name,
            timestep_s,
            keep,
            max(n_jobs, 1),
            scheduler,
            model_path,
            executor,
            readings,
        )
    read: dict = {}
    with bar:
        for batch, (rows, traces, batch_read) in zip(pending(), dispatched, strict=True):
            for name, text in traces.items():
                write_atomically(out.trace(engine_name, name), text)
            parts.write(folder, batch, rows, manifest)
            read.update(batch_read)
            bar.update(len(batch))
    if skipped < len(jobs) and engine_name == "mujoco":
        # The batches are done: their kept specs go before the table is assembled.
        pulley.forget_templates()
        release_freed_memory()
    table_path = out.table(engine_name)
    runs, failed = parts.assemble(folder, todo, manifest, table_path, sweep.PowerChanges())
    _write_parquet(table_path)
    return Outcome(table_path=table_path, runs=runs, failed=failed, skipped=skipped, readings=read)


def _arguments(pending, engine_name, timestep_s, keep, model_path, readings=()) -> Iterator[tuple]:
    """`run_batch`'s arguments for each pending batch (each batch at its own step), one at a time."""
    step = step_of(timestep_s)
    return (
        (
            b,
            engine_name,
            step(b[0].params),
            {j.run: keep[j.run] for j in b if j.run in keep},
            model_path,
            tuple(readings),
        )
        for b in pending
    )


def _dispatch(
    pending, engine_name, timestep_s, keep, workers, scheduler, model_path, executor=None, readings=()
):
    """Yield each batch's `run_batch` result in batch order: on the cluster, `executor`, n workers or here."""
    args = _arguments(pending, engine_name, timestep_s, keep, model_path, readings)
    if scheduler is not None:
        from hillmt_mj.sweeps import cluster

        yield from cluster.run(_run_on_worker, args, scheduler)
    elif workers <= 1 and executor is None:
        for a in args:
            yield run_batch(*a)
    else:
        with pool.workers(workers, executor) as executor:
            yield from _windowed(executor, args, workers)


def _on_threads(pending, engine_name, timestep_s, keep, n_threads: int, model_path, readings=()):
    """Yield each engine batch's `run_batch` result in batch order, run on n threads of this process.

    The compiled callback is installed once for all of them
    (`install.shared`); each batch's Controller registers its model into it.
    rollout and the callback hold no GIL, so the threads step at once; the
    rest of a batch (building, traces, metrics) takes turns, one thread at
    a time (`mjstep.taking_turns`).
    """
    from hillmt_mj.control import install

    turn = threading.Lock()
    args = ((turn, *a) for a in _arguments(pending, engine_name, timestep_s, keep, model_path, readings))
    with install.shared(), pool.threads(n_threads) as executor:
        yield from _windowed(executor, args, n_threads, task=_run_in_turn)


def _run_in_turn(turn: threading.Lock, *args):
    """run_batch(*args), its Python in turn with the other threads' (`mjstep.taking_turns`)."""
    with mjstep.taking_turns(turn):
        return run_batch(*args)


#: A Dask worker's threads (`dask worker` starts one a core by default) share
#: one installation of the compiled callback and take turns at a batch's Python,
#: as `_on_threads`'s do; the installation lasts while any of them runs a batch.
_WORKER_TURN = threading.Lock()
_WORKER_INSTALLATION_LOCK = threading.Lock()
_worker_installation: dict = {"batches": 0, "block": None}


def _run_on_worker(jobs, engine_name, *rest):
    """run_batch on a Dask worker: an engine batch under its threads' one installation, in turn with them."""
    if engine_name != "mujoco":  # the reference installs nothing
        return run_batch(jobs, engine_name, *rest)
    with _worker_installed():
        return _run_in_turn(_WORKER_TURN, jobs, engine_name, *rest)


@contextlib.contextmanager
def _worker_installed():
    """The worker's shared installation (`install.shared`): entered by its first batch, left by its last."""
    from hillmt_mj.control import install

    state = _worker_installation
    with _WORKER_INSTALLATION_LOCK:
        if state["batches"] == 0:
            block = install.shared()
            block.__enter__()
            state["block"] = block
        state["batches"] += 1
    try:
        yield
    finally:
        with _WORKER_INSTALLATION_LOCK:
            state["batches"] -= 1
            if state["batches"] == 0:
                block, state["block"] = state["block"], None
                block.__exit__(None, None, None)


def _windowed(executor: concurrent.futures.Executor, args: Iterable[tuple], workers: int, task=None):
    """Yield task(*a) (default run_batch) for each a in order, from `executor`, a few in flight at a time.

    Each future is dropped once its rows are handed on, so the parent holds
    a few batches' rows, not the sweep's.
    """
    task = task or run_batch
    todo = iter(args)
    window = collections.deque(
        executor.submit(task, *a) for a in itertools.islice(todo, IN_FLIGHT_PER_WORKER * workers)
    )
    try:
        while window:
            result = window.popleft().result()
            following = next(todo, None)
            if following is not None:
                window.append(executor.submit(task, *following))
            yield result
            del result
    finally:
        for f in window:
            f.cancel()


def run_sweep(
    jobs: list[Job],
    out_dir: str | pathlib.Path,
    *,
    engine_name: str,
    timestep_s: float | str | timestep.Choice | timestep.Steps,
    grid: dict,
    command: list[str],
    n_jobs: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    model_path: str | None = None,
    batch_size: int | None = None,
    keep_traces: dict[int, str] | None = None,
    executor: concurrent.futures.Executor | None = None,
    workers: str = DEFAULT_WORKERS,
    readings: tuple[tuple[float, float], ...] = (),
) -> Outcome:
    """Run a sweep into out_dir: its table, the traces asked for and metadata.json.

    Args:
        timestep_s: the engine's step (s); "auto" to choose it on the
            sweep's corners (`timestep.choose`); or a choice already made,
            one (`timestep.Choice`) or a step per stiffness (`timestep.Steps`).
            The step is recorded in every row, the choice in metadata.json.
        keep_traces: run -> name of the runs whose traces to write to
            traces/ (the figures' runs: `analysis.common.figure_runs`); default: none.
        executor: a worker pool already started (`pool.shared`), used for the
            timestep choice and the sweep; None: n_jobs > 1 starts one for both.
        Others: as for `execute`; the command holds out_dir's lock.
    """
    out = SweepFolder(pathlib.Path(out_dir))
    out.root.mkdir(parents=True, exist_ok=True)
    # One pool of workers for the timestep choice's reference solves and the sweep, started once.
    with pool.shared(n_jobs if scheduler is None else 1, executor) as executor:
        provenance.provenance()  # before anything is written, so our own writes do not count as changes
        if timestep_s == "auto":
            choice = timestep.choose(
                sweep.conditions_of(jobs), model_path=model_path, executor=executor, progress=progress
            )
        else:
            choice = timestep_s
        if isinstance(choice, timestep.Choice):
            timestep_s = stamped = choice.timestep_s
        elif isinstance(choice, timestep.Steps):
            stamped = choice.as_steps()
        else:
            choice, stamped = None, timestep_s
        stamp = provenance.fingerprint(
            grid=grid, engine_name=engine_name, timestep_s=stamped, n_runs=len(jobs), model_path=model_path
        )
        outcome = execute(
            jobs,
            out.root,
            engine_name=engine_name,
            timestep_s=timestep_s,
            fingerprint=stamp,
            n_jobs=n_jobs,
            scheduler=scheduler,
            keep=keep_traces,
            resume=resume,
            progress=progress,
            model_path=model_path,
            batch_size=batch_size,
            executor=executor,
            workers=workers,
            readings=readings,
        )
        entry = {
            **stamp,
            "timestep_choice": choice.as_dict() if choice else "given",
            # Where the choice came from differs from run to run: "cache", "computed" or "given".
            "timestep_choice_source": ("cache" if choice.from_cache else "computed") if choice else "given",
            "failed": outcome.failed,
            "table": outcome.table_path.name,
            "table_sha256": _sha256(outcome.table_path),
            "parquet": outcome.table_path.with_suffix(".parquet").name,
            "command": command,
            **provenance.provenance(),
        }
        _write_metadata(out, engine_name, entry, grid=grid, command=command, model_path=model_path)
    return outcome


def _write_metadata(out: SweepFolder, engine_name: str, entry: dict, **common) -> None:
    """Rewrite metadata.json: this sweep's entry, and the others' whose tables are unchanged.

    Each entry under "sweeps" describes its table alone (grid, step, runs,
    versions, command); the top-level fields describe the command that wrote
    the file last. An entry whose table is gone or has changed since is dropped.
    """
    path = out.metadata
    try:
        old = json.loads(path.read_text()).get("sweeps", {})
        if not isinstance(old, dict):
            raise ValueError("its sweeps are not a JSON object")
    except FileNotFoundError:
        old = {}
    except (OSError, ValueError, AttributeError) as err:
        notice.warn(f"{path} cannot be read ({getattr(err, 'strerror', None) or err}); rewriting it")
        old = {}
    sweeps = {}
    for name, other in old.items():
        if name == engine_name:
            continue
        table = out.root / str(other.get("table", "")) if isinstance(other, dict) else None
        if table is not None and table.is_file() and other.get("table_sha256") == _sha256(table):
            sweeps[name] = other
        else:
            notice.warn(f"{path}: dropping the {name} entry: its table is missing, changed or unrecorded")
    sweeps[engine_name] = entry
    meta = {**provenance.metadata(engines=sorted(sweeps), out_dir=out.root, **common), "sweeps": sweeps}
    write_atomically(path, json.dumps(meta, indent=2, sort_keys=True) + "\n")


def _sha256(path: pathlib.Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
