"""Choosing the engine's timestep for accuracy.

The massless CE is stiff where activation is low: its relaxation rate is
about k V_max |dv/df| / (F_max act), which grows as act decays after the
excitation and with the SEE stiffness k. So no one step suits every
condition. `choose` takes the largest step of a halving ladder at which the
engine meets the 0.5% agreement tolerance against the reference on every
checked condition: the corners of the conditions' parameter box (where the
stiffest condition lies, since the stiffness is monotone in each parameter)
and SPREAD conditions taken evenly through the sweep itself.

A sweep of several SEE stiffnesses can take a step per stiffness instead
(`choose_by_group`, `Steps`): each group of the same k is its own choice,
on its own corners, so that the soft groups are not stepped at the stiffest
group's step (`hillmt replicate`'s 180 runs at k = 1250 N/m pass at 2.5e-4 s,
where k = 5000 needs 6.25e-5 s; issue 29).

The choice costs more than a small sweep's own runs, so it is cached: one
JSON file per key in the user cache directory (`cache_dir`). The key is a
hash of everything the choice depends on: the checked conditions' Params,
the ladder and the acceptance rule, the model's hash, the package's version
and sources, and MuJoCo's version. A cache file that cannot be read is
reported in one line and recomputed. MuJoCo's own warnings on the steps that
fail (an unstable step's "Nan, Inf or huge value in QACC") are counted and
told in one line, not printed one by one.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
import pathlib
from collections.abc import Iterable, Sequence

from hillmt_mj.model import files
from hillmt_mj.params import Params
from hillmt_mj.sim import integrate, mjstep
from hillmt_mj.sim.metrics import summarize, worst_scaled_error
from hillmt_mj.sim.states import DomainError, domain_error, steps_in
from hillmt_mj.sim.traces import derive
from hillmt_mj.sweeps import folder, notice
from hillmt_mj.sweeps.sweep import GRID_PARAMETERS

#: Candidate steps (s), largest first; each halves the one before.
LADDER_S = tuple(5e-4 / 2**i for i in range(7))
#: Accept a step when its worst error over tolerance is at most this.
SAFETY = 1.0
#: How many of the sweep's own conditions are checked besides the corners.
SPREAD = 16
#: Parameters whose range spans the box: those a grid may vary.
BOX_PARAMETERS = GRID_PARAMETERS
#: Overrides the cache directory (default: $XDG_CACHE_HOME/hillmt_mj or ~/.cache/hillmt_mj).
CACHE_ENV = "HILLMT_CACHE_DIR"
#: The cache files' layout; a change of layout is a change of key.
CACHE_FORMAT = 1
#: What `choose_by_group` gives a step each: conditions of the same SEE stiffness (the CE's
#: relaxation rate grows with k, so the stiffest group alone needs the smallest step).
GROUP_PARAMETER = "stiffness_N_per_m"


@dataclasses.dataclass(frozen=True)
class Choice:
    """A chosen timestep and its evidence.

    Attributes:
        timestep_s: the step (s).
        worst_scaled_error: the checked conditions' largest error over tolerance.
        checked: how many conditions were checked (corners and spread).
        tried: (step s, worst scaled error) for every step tried, largest first.
        from_cache: whether it was read from the cache rather than computed
            in this call; not part of the choice (equality ignores it).
    """

    timestep_s: float
    worst_scaled_error: float
    checked: int
    tried: tuple[tuple[float, float], ...]
    from_cache: bool = dataclasses.field(default=False, compare=False)

    def as_dict(self) -> dict:
        """The choice and its rule, as metadata.json records it (where it came from is recorded apart)."""
        evidence = {k: v for k, v in dataclasses.asdict(self).items() if k != "from_cache"}
        return {"rule": self.rule(), **evidence}

    @staticmethod
    def rule() -> str:
        """The acceptance rule in words."""
        return (
            f"largest of {len(LADDER_S)} halving steps from {LADDER_S[0]:g} s whose worst error"
            f" is <= {SAFETY:g} x the 0.5% tolerance on the box's corners and {SPREAD} spread conditions"
        )


@dataclasses.dataclass(frozen=True)
class Steps:
    """A step per group of conditions of the same GROUP_PARAMETER, each its own `Choice`.

    Attributes:
        groups: (the group's GROUP_PARAMETER value, its choice), in the
            order the groups first appear in the conditions.
    """

    groups: tuple[tuple[float, Choice], ...]

    def step_for(self, params: Params) -> float:
        """The step (s) of the group `params` belongs to.

        Raises:
            KeyError: no group has its GROUP_PARAMETER value.
        """
        value = getattr(params, GROUP_PARAMETER)
        for key, choice in self.groups:
            if key == value:
                return choice.timestep_s
        raise KeyError(f"no timestep chosen for {GROUP_PARAMETER} = {value!r}")

    @property
    def from_cache(self) -> bool:
        """Whether every group's choice was read from the cache."""
        return all(choice.from_cache for _, choice in self.groups)

    def as_dict(self) -> dict:
        """Each group's choice and the rule, as metadata.json records them."""
        return {
            "by": GROUP_PARAMETER,
            "rule": f"for each {GROUP_PARAMETER} apart, {Choice.rule()}",
            "groups": [
                {GROUP_PARAMETER: key, **{k: v for k, v in c.as_dict().items() if k != "rule"}}
                for key, c in self.groups
            ],
        }

    def as_steps(self) -> list[list[float]]:
        """[[group value, step s], ...]: the steps alone, as a sweep's fingerprint holds them."""
        return [[key, c.timestep_s] for key, c in self.groups]


def corners(conditions: Iterable[Params]) -> list[Params]:
    """The corners of the box the conditions span (at most 2^6 each, no repeats).

    Conditions that differ outside the box (an extension on, another timing)
    are other models: each such group gets the corners of its own box, in the
    order the groups first appear.
    """
    # Each group's first condition and its box's [min, max] per parameter, in one pass keeping no
    # condition (a grid made one at a time, `sweep.GridJobs`, stays unexpanded).
    groups: dict[Params, tuple[Params, dict[str, list]]] = {}
    origin = None
    for p in conditions:
        origin = p if origin is None else origin
        key = p.replace(**{name: getattr(origin, name) for name in BOX_PARAMETERS})
        if key not in groups:
            groups[key] = (p, {name: [getattr(p, name)] * 2 for name in BOX_PARAMETERS})
            continue
        for name, span in groups[key][1].items():
            value = getattr(p, name)
            span[0], span[1] = min(span[0], value), max(span[1], value)
    out = []
    for first, box in groups.values():
        spans = {name: sorted(set(span)) for name, span in box.items()}
        for combo in itertools.product(*spans.values()):
            corner = first.replace(**dict(zip(spans, combo, strict=True)))
            if corner not in out:
                out.append(corner)
    return out


def spread(conditions: Sequence[Params]) -> list[Params]:
    """Up to SPREAD of the conditions, taken evenly through them."""
    stride = max(1, len(conditions) // SPREAD)
    return list(conditions[::stride][:SPREAD])


def checked_conditions(conditions: list[Params], *, among: list[Params] | None = None) -> list[Params]:
    """What `choose` checks: the box's corners, then up to SPREAD of the conditions taken evenly.

    among: the spread conditions instead (`choose_by_group`: the whole sweep's spread
    that falls in the group).
    """
    box = corners(conditions)
    return box + [p for p in (spread(conditions) if among is None else among) if p not in box]


def choose(
    conditions: list[Params],
    *,
    ladder: tuple[float, ...] = LADDER_S,
    model_path: str | None = None,
    cache: bool = True,
    warn=None,
    executor: concurrent.futures.Executor | None = None,
    progress: bool = False,
    label: str = "timestep choice",
) -> Choice:
    """The largest step of `ladder` that is accurate on the checked conditions.

    Args:
        conditions: the sweep's conditions.
        ladder: candidate steps (s), largest first.
        model_path: the MJCF the engine builds from; default: the package's.
        cache: read the choice from the cache where it is there, and store
            it there when computed; False always computes and stores nothing.
        warn: called with each one-line notice (an unreadable or unwritable
            cache file); default: printed to stderr.
        executor: worker processes to run the reference solves on while
            the engine steps here (a command's shared pool); None: here.
        progress: a progress bar on stderr while the choice is computed
            (reference solves and steps tried); none for a cached choice.
        label: the bar's name.

    Raises:
        ValueError: the excitation's timing is not a whole number of the
            ladder's largest step, or no step is accurate enough.
    """
    box = checked_conditions(conditions)
    _check_timing(box, ladder)
    warn = warn or notice.warn
    show = {"progress": progress, "label": label, "warn": warn}
    if not cache:
        return _check(box, ladder, model_path, executor, **show)
    path = _cache_path(box, ladder, model_path)
    cached = _read_cached(path, ladder, warn)
    if cached is not None:
        return cached
    choice = _check(box, ladder, model_path, executor, **show)
    _store(path, choice, warn)
    return choice


def choose_by_group(
    conditions: list[Params],
    *,
    ladder: tuple[float, ...] = LADDER_S,
    model_path: str | None = None,
    cache: bool = True,
    warn=None,
    executor: concurrent.futures.Executor | None = None,
    progress: bool = False,
    label: str = "timestep choice",
) -> Steps:
    """A step for each group of the conditions of the same GROUP_PARAMETER: `choose`'s rule, per group.

    Each group checks the corners of its own box and the conditions of the
    whole sweep's spread (`spread`) that fall in it, under the same ladder
    and 0.5% rule, and is cached apart. The groups come in the order they
    first appear. With `executor`, every group's reference solves are queued
    on it at once, while the engine tries the groups' steps here one group
    at a time. Arguments and errors: as `choose`'s; each bar names its group.
    """
    warn = warn or notice.warn
    groups: dict[float, list[Params]] = {}
    for p in conditions:
        groups.setdefault(getattr(p, GROUP_PARAMETER), []).append(p)
    everywhere = spread(conditions)
    boxes = {
        key: checked_conditions(members, among=[p for p in everywhere if getattr(p, GROUP_PARAMETER) == key])
        for key, members in groups.items()
    }
    chosen, todo = {}, {}
    for key, box in boxes.items():
        _check_timing(box, ladder)
        path = _cache_path(box, ladder, model_path) if cache else None
        cached = _read_cached(path, ladder, warn) if cache else None
        if cached is not None:
            chosen[key] = cached
        else:
            todo[key] = (box, path)
    queued = {}
    if executor is not None:
        # The reference's solves of every group at once: the workers keep busy while the engine steps.
        queued = {key: [executor.submit(_truth, p, ladder[0]) for p in box] for key, (box, _) in todo.items()}
    for key, (box, path) in todo.items():
        show = {"progress": progress, "label": f"{label}, k = {key:g} N/m", "warn": warn}
        chosen[key] = _check(box, ladder, model_path, executor, pending=queued.get(key), **show)
        if path is not None:
            _store(path, chosen[key], warn)
    return Steps(tuple((key, chosen[key]) for key in boxes))


def _check_timing(box: list[Params], ladder: tuple[float, ...]) -> None:
    """ValueError where the excitation's timing is not a whole number of the ladder's largest step."""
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


def _cache_path(box: list[Params], ladder: tuple[float, ...], model_path: str | None) -> pathlib.Path:
    return cache_dir() / f"timestep-{cache_key(box, ladder=ladder, model_path=model_path)}.json"


def _check(
    box: list[Params],
    ladder: tuple[float, ...],
    model_path: str | None,
    executor,
    *,
    progress: bool = False,
    label: str = "timestep choice",
    warn=None,
    pending: list | None = None,
) -> Choice:
    """Try the ladder's steps against the reference on `box`, largest first.

    The bar counts the reference's solves and the steps tried (the last
    rungs, never reached, are not waited for). MuJoCo's warnings on the
    steps that fail are told in one line through `warn`. `pending`: the
    reference's solves of `box` queued on `executor` already.
    """
    warn = warn or notice.warn
    with notice.bar(total=len(box) + len(ladder), desc=label, unit="check", progress=progress) as bar:
        with mjstep.counted_warnings() as seen:
            choice, failed = _try_ladder(box, ladder, model_path, executor, bar, pending)
        bar.total = bar.n  # the rungs below the accepted one are not tried
    if seen:
        warn(
            f"{label}: MuJoCo warned {len(seen)} times on the {failed} step(s) that went unstable"
            f" (first: {seen[0].strip()!r}); those steps were rejected"
        )
    return choice


def _try_ladder(box, ladder, model_path, executor, bar, pending=None) -> tuple[Choice, int]:
    """`_check`'s work: (the choice, how many steps failed in MuJoCo)."""
    sample_dt = ladder[0]
    if executor is not None:
        # The reference solves run on the command's shared workers while the engine steps here.
        if pending is None:
            pending = [executor.submit(_truth, p, sample_dt) for p in box]
        truth = None
    else:
        truth = []
        for p in box:
            truth.append(_or_none(_truth, p, sample_dt))
            bar.update(1)
    tried, failed = [], 0
    for dt in ladder:
        bar.set_postfix_str(f"dt = {dt:g} s", refresh=False)
        try:
            # Each step is checked against the reference right here.
            states = integrate.simulate(
                box,
                integrator="mujoco",
                timestep_s=dt,
                sample_dt_s=sample_dt,
                model_path=model_path,
                warn_unvalidated=False,
            )
        except mjstep.SimulationError:
            tried.append((dt, float("inf")))
            failed += 1
            bar.update(1)
            continue
        if truth is None:
            truth = []
            for f in pending:
                truth.append(_result(f))
                bar.update(1)
        bar.update(1)
        # A condition outside the model's domain (`states.domain_error`) checks no step: its
        # runs fail in any sweep, on either integrator.
        worst = max(
            worst_scaled_error(summarize(derive(s)), t)
            for s, t in zip(states, truth, strict=True)
            if t is not None and not domain_error(s)
        )
        tried.append((dt, worst))
        if worst <= SAFETY:
            choice = Choice(timestep_s=dt, worst_scaled_error=worst, checked=len(box), tried=tuple(tried))
            return choice, failed
    raise ValueError(
        f"automatic timestep: no step down to {ladder[-1]:g} s is accurate enough; give a timestep"
    )


def _result(future):
    """A pending `_truth`'s metrics, or None where the run left the model's domain."""
    try:
        return future.result()
    except DomainError:
        return None


def _or_none(function, *args):
    try:
        return function(*args)
    except DomainError:
        return None


def _truth(p: Params, sample_dt: float):
    """The reference's metrics of one checked condition, sampled every sample_dt seconds."""
    (states,) = integrate.simulate([p], integrator="reference", timestep_s=sample_dt)
    return summarize(derive(states))


def cache_dir() -> pathlib.Path:
    """Where choices are cached: $HILLMT_CACHE_DIR, else $XDG_CACHE_HOME/hillmt_mj or ~/.cache/hillmt_mj."""
    if os.environ.get(CACHE_ENV):
        return pathlib.Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "hillmt_mj"


def cache_key(box: list[Params], *, ladder: tuple[float, ...], model_path: str | None = None) -> str:
    """SHA-256 of everything a choice on `box` depends on (floats written exactly, by repr)."""
    import mujoco

    from hillmt_mj._version import __version__

    payload = {
        "format": CACHE_FORMAT,
        "conditions": [dataclasses.asdict(p) for p in box],
        "ladder": [float(dt) for dt in ladder],
        "safety": SAFETY,
        "mjcf_sha256": files.model_hash(model_path),
        "package_version": __version__,
        "package_sources_sha256": _sources_digest(),
        "mujoco_version": mujoco.__version__,
    }
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


@functools.cache
def _sources_digest() -> str:
    """`sources_digest` of this package: an edited checkout is another package."""
    return sources_digest(pathlib.Path(__file__).resolve().parents[1])  # hillmt_mj/


def sources_digest(root: pathlib.Path) -> str:
    """SHA-256 of every Python source below `root`, subpackages included, with their relative paths."""
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _read_cached(path: pathlib.Path, ladder: tuple[float, ...], warn) -> Choice | None:
    """The cached choice at `path`; None where there is none or it cannot be used (with a notice)."""
    try:
        data = json.loads(path.read_text())
        choice = _choice_from(data, ladder)
    except (FileNotFoundError, NotADirectoryError):
        return None  # not cached (an unusable folder is reported when the choice is stored)
    except (OSError, ValueError, TypeError, KeyError, AttributeError) as err:
        reason = getattr(err, "strerror", None) or err
        warn(f"timestep cache file {path} cannot be used ({reason}); choosing again")
        return None
    return choice


def _choice_from(data, ladder: tuple[float, ...]) -> Choice:
    """A Choice from a cache file's JSON, checked field by field (ValueError where it does not fit)."""
    if not isinstance(data, dict) or data.get("format") != CACHE_FORMAT:
        raise ValueError("not a timestep cache file of this version")
    tried = tuple((float(dt), float(err)) for dt, err in data["tried"])
    choice = Choice(
        timestep_s=float(data["timestep_s"]),
        worst_scaled_error=float(data["worst_scaled_error"]),
        checked=int(data["checked"]),
        tried=tried,
        from_cache=True,
    )
    fits = (
        choice.timestep_s in ladder
        and math.isfinite(choice.worst_scaled_error)
        and 0.0 <= choice.worst_scaled_error <= SAFETY
        and choice.checked > 0
        and tried
        and tried[-1] == (choice.timestep_s, choice.worst_scaled_error)
        and [dt for dt, _ in tried] == list(ladder[: len(tried)])
    )
    if not fits:
        raise ValueError("its fields are inconsistent")
    return choice


def _store(path: pathlib.Path, choice: Choice, warn) -> None:
    """Write the choice to `path` whole or not at all (a temporary file renamed); a failure is a notice."""
    evidence = {k: v for k, v in dataclasses.asdict(choice).items() if k != "from_cache"}
    text = json.dumps({"format": CACHE_FORMAT, **evidence}, indent=1) + "\n"
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        folder.write_atomically(path, text)
    except OSError as err:
        warn(f"timestep cache file {path} cannot be written ({err.strerror or err}); not cached")
