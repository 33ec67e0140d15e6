"""Parameter sweeps: grids, the sensitivity analysis, and their tables.

A sweep is a list of `Job`s (a condition plus where it sits in the study); it
runs on one integrator and gives one table row per job: the inputs, every
summary metric, the run's energy balance (`energy_residual_1`, `sim.energy`),
the engine and its timestep, and the run's status.
"""

from __future__ import annotations

import dataclasses
import math
import operator
import pathlib
import tomllib
import warnings
from collections.abc import Iterable, Sequence

import numpy as np

from hillmt_mj.params import (
    PAPER_BETAS_KG_PER_M,
    PAPER_EMAS,
    PAPER_MASSES_KG,
    PARAMETERS,
    Params,
    PlausibilityWarning,
    idle,
    paper_inputs,
    parameters,
)
from hillmt_mj.sim.metrics import NAMES, power_change_pct

#: Parameters a grid may vary, in the order the grid's product runs: the
#: paper's, from the registry (`hillmt_mj.params.PARAMETERS`), in its table's order.
GRID_PARAMETERS = tuple(f for f in paper_inputs() if PARAMETERS[f].grid)
#: Parameters of the model's extensions (beyond the paper) a grid may also set,
#: after GRID_PARAMETERS in the product; switches take TOML booleans. Their
#: table columns follow INPUT_COLUMNS only where a sweep sets one away from its
#: default (`columns`), so that the paper's tables stay as they are.
EXTENSION_PARAMETERS = tuple(p.name for p in parameters("muscle_extension", "load_extension") if p.grid)
#: The unit's law and its fields (`law = "degroote2016"`, its lengths), which a grid may set too;
#: their columns appear only where a sweep sets them.
LAW_PARAMETERS = tuple(p.name for p in parameters("muscle_law") if p.grid)
#: How the metrics read the traces (the sample interval), which a grid may set too; its
#: column appears only where a sweep sets it, as the extensions' do.
MEASUREMENT_PARAMETERS = tuple(p.name for p in parameters("measurement") if p.grid)
#: The parameters whose table columns appear only where a sweep sets them, in Params' order.
OPTIONAL_PARAMETERS = tuple(
    p.name for p in parameters("muscle_extension", "muscle_law", "load_extension", "measurement") if p.grid
)
_SWITCHES = tuple(f for f in GRID_PARAMETERS + OPTIONAL_PARAMETERS if PARAMETERS[f].switch)
#: The named choices a grid may set (the law, the activation dynamics): a name or a list of names.
_CHOICES = tuple(f for f in GRID_PARAMETERS + OPTIONAL_PARAMETERS if PARAMETERS[f].choices)
#: The paper's sensitivity analysis (section 2.2): each raised by 10%, and
#: the `set` its runs carry in the table.
SENSITIVITY_SETS = {
    "mass_kg": "sensitivity_mass",
    "beta_kg_per_m": "sensitivity_beta",
    "ema": "sensitivity_ema",
}
SENSITIVITY_PARAMETERS = tuple(SENSITIVITY_SETS)
SENSITIVITY_STEP = 0.10
#: The paper's other stiffnesses (section 4.4), N/m.
OTHER_STIFFNESSES_N_PER_M = (1667.0, 2500.0, 5000.0)

#: The paper table's inputs: the grid's, then the excitation timing.
INPUT_COLUMNS = paper_inputs()
COLUMNS = (
    ("run", "set", "base_run")
    + INPUT_COLUMNS
    + ("engine", "timestep_s", "status", "error")
    + NAMES
    + ("energy_residual_1", "mt_power_change_pct")
)

#: Why and when each run ended (`states.within_run`: t_end, the crank's dead centre, the CE's
#: minimum length) and the time its metrics cover up to (s). The columns follow "error" only
#: where a sweep sets force-length, whose runs may end at the minimum length (`end_columns`),
#: so that the other tables stay as they are.
END_COLUMNS = ("end_reason", "ended_at_s")

#: The `status` of a run that succeeded; any other status is a failed run.
STATUS_OK = "ok"


def ok_rows(table):
    """The rows of a sweep table (a DataFrame) whose run succeeded, in their order."""
    return table[table["status"].astype(str).str.strip() == STATUS_OK]


class GridError(ValueError):
    """A grid file that cannot be read or describes no valid grid."""


@dataclasses.dataclass(frozen=True)
class Job:
    """One run of a sweep.

    Attributes:
        run: its row index in the table.
        set: "grid", one of SENSITIVITY_SETS' values, or "stiffness".
        base_run: the grid run it perturbs (itself for grid runs).
        params: the condition.
    """

    run: int
    set: str
    base_run: int
    params: Params


def paper_grid_values() -> dict[str, list[float]]:
    """The paper's 3 x 5 x 3 grid (section 2.2)."""
    return {
        "mass_kg": list(PAPER_MASSES_KG),
        "beta_kg_per_m": list(PAPER_BETAS_KG_PER_M),
        "ema": list(PAPER_EMAS),
    }


def read_grid(path: str | pathlib.Path) -> dict[str, list[float]]:
    """Read a TOML grid file.

    The file's [grid] table names each parameter's values, as a list or as a
    log-spaced range::

        [grid]
        mass_kg = [0.0003, 0.003, 0.03]
        beta_kg_per_m = {logspace = [2.5e-4, 2.5, 9]}   # start, stop, count
        ema = [0.1, 0.05, 0.025]

    Parameters it leaves out keep their defaults. A load parameter left out,
    and a parameter set while the switches it acts with are all off, are
    each warned of in one line (`PlausibilityWarning`, `grid_warnings`).

    Raises:
        GridError: the file is missing, unreadable, malformed, names an
            unknown parameter or gives an empty list.
    """
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise GridError(f"grid file {str(path)!r} does not exist") from None
    except OSError as err:
        raise GridError(f"grid file {str(path)!r} cannot be read: {err.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise GridError(f"grid file {str(path)!r} is not valid TOML: {err}") from None
    grid = data.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise GridError(f"grid file {str(path)!r} has no [grid] table of parameters")
    values = {}
    allowed = GRID_PARAMETERS + OPTIONAL_PARAMETERS
    for name, spec in grid.items():
        if name not in allowed:
            raise GridError(
                f"grid file {str(path)!r}: unknown parameter {name!r}; allowed: {', '.join(allowed)}"
            )
        if name in _SWITCHES:
            values[name] = _switch_values(path, name, spec)
        elif name in _CHOICES:
            values[name] = _choice_values(path, name, spec)
        else:
            values[name] = _grid_values(path, name, spec)
    for line in grid_warnings(path, values):
        warnings.warn(line, PlausibilityWarning, stacklevel=2)
    return values


def grid_warnings(path, values: dict[str, list]) -> list[str]:
    """What a grid file's values would run with no word: a load parameter left out (its default for
    every run), and a parameter whose switches (`Parameter.acts_with`) the grid leaves all off."""
    where = f"grid file {str(path)!r}"
    out = []
    for p in parameters("load"):
        if p.grid and p.name not in values:
            unit = "" if p.unit == "1" else " " + p.unit
            out.append(f"{where} leaves out {p.name}: every run has the default, {p.default:g}{unit}")
    on = [name for name, listed in values.items() if any(v != PARAMETERS[name].default for v in listed)]
    for p in idle(values, on):
        switches = " or ".join(p.acts_with)
        out.append(f"{where}: {p.name} changes no run: it acts only with {switches}, left at the default")
    return out


def _switch_values(path, name, spec) -> list[bool]:
    where = f"grid file {str(path)!r}: {name}"
    if isinstance(spec, bool):
        return [spec]
    if not isinstance(spec, list) or not spec or not all(isinstance(v, bool) for v in spec):
        raise GridError(f"{where} is a switch: give true, false or a list of them, got {spec!r}")
    return list(spec)


def _choice_values(path, name, spec) -> list[str]:
    where = f"grid file {str(path)!r}: {name}"
    allowed = PARAMETERS[name].choices
    listed = [spec] if isinstance(spec, str) else spec
    if not isinstance(listed, list) or not listed or not all(v in allowed for v in listed):
        names = ", ".join(map(repr, allowed))
        raise GridError(f"{where} is one of {names}, or a list of them; got {spec!r}")
    return list(listed)


def _grid_values(path, name, spec) -> list[float]:
    where = f"grid file {str(path)!r}: {name}"
    if isinstance(spec, dict):
        if set(spec) != {"logspace"} or not isinstance(spec["logspace"], list) or len(spec["logspace"]) != 3:
            raise GridError(f"{where} must be a list or {{logspace = [start, stop, count]}}")
        start, stop, count = spec["logspace"]
        if not all(_is_number(v) for v in (start, stop)) or start <= 0 or stop <= 0:
            raise GridError(f"{where}: logspace start and stop must be numbers > 0")
        if not isinstance(count, int) or count < 1:
            raise GridError(f"{where}: logspace count must be an integer >= 1")
        return [float(v) for v in np.geomspace(start, stop, count)]
    if not isinstance(spec, list):
        raise GridError(f"{where} must be a list of numbers")
    if not spec:
        raise GridError(f"{where} is an empty list")
    if not all(_is_number(v) for v in spec):
        raise GridError(f"{where} must hold only numbers, got {spec!r}")
    return [float(v) for v in spec]


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


#: Runs above which a command asks for --yes before it runs a grid (`cli.checks.grid_jobs`): a
#: 100,000-run sweep costs about 15 min of CPU time at 10 ms a run and writes about 0.2 GB.
LARGE_GRID_RUNS = 100_000


def grid_size(
    values: dict[str, list], *, sensitivity: bool = False, stiffnesses: tuple[float, ...] = ()
) -> int:
    """How many runs `grid_jobs` gives, from the axes' lengths alone (nothing is expanded)."""
    points = math.prod(len(values[n]) for n in GRID_PARAMETERS + OPTIONAL_PARAMETERS if n in values)
    return points * (1 + (len(SENSITIVITY_PARAMETERS) if sensitivity else 0) + len(stiffnesses))


class GridJobs(Sequence):
    """The jobs of a grid, its sensitivity and its stiffness runs, made one at a time when asked for.

    A read-only sequence: its length is counted from the axes (`grid_size`),
    and job i is decoded from i (mixed radix over the axes, the last fastest,
    as `itertools.product` runs). No job is kept, so memory stays flat
    however large the grid; each is built anew (`Params.replace`) each time
    it is reached. Order, runs and conditions: `grid_jobs`'s.
    """

    def __init__(self, values, *, sensitivity=False, stiffnesses=(), base=None):
        self._base = base or Params()
        self._names = tuple(n for n in GRID_PARAMETERS + OPTIONAL_PARAMETERS if n in values)
        self._axes = tuple(tuple(values[n]) for n in self._names)
        self._points = math.prod(len(a) for a in self._axes)
        self._raised = SENSITIVITY_PARAMETERS if sensitivity else ()
        self._stiffnesses = tuple(stiffnesses)
        self._n = grid_size(values, sensitivity=sensitivity, stiffnesses=stiffnesses)

    def __len__(self) -> int:
        return self._n

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self._job(i) for i in range(*index.indices(self._n))]
        i = operator.index(index)
        if i < 0:
            i += self._n
        if not 0 <= i < self._n:
            raise IndexError(f"job {index} of {self._n}")
        return self._job(i)

    def __iter__(self):
        return (self._job(i) for i in range(self._n))

    def _point(self, g: int) -> Params:
        point = {}
        for name, axis in zip(reversed(self._names), reversed(self._axes), strict=True):
            g, k = divmod(g, len(axis))
            point[name] = axis[k]
        return self._base.replace(**point)

    def _job(self, i: int) -> Job:
        n, raised = self._points, len(self._raised)
        if i < n:
            return Job(i, "grid", i, self._point(i))
        if i < n * (1 + raised):
            g, k = divmod(i - n, raised)
            name = self._raised[k]
            p = self._point(g)
            value = getattr(p, name) * (1.0 + SENSITIVITY_STEP)
            return Job(i, SENSITIVITY_SETS[name], g, p.replace(**{name: value}))
        k, g = divmod(i - n * (1 + raised), n)
        return Job(i, "stiffness", g, self._point(g).replace(stiffness_N_per_m=self._stiffnesses[k]))

    def params(self) -> Sequence:
        """The jobs' conditions, as a sequence made one at a time as this one is."""
        return _Conditions(self)

    def check(self, *, progress: bool = False) -> None:
        """Build every job once, keeping none.

        Args:
            progress: a progress bar on stderr where the grid is above LARGE_GRID_RUNS
                (some 40 us a job: 40 s for a million).

        Raises:
            ValueError: a grid point is not a valid condition.
        """
        from hillmt_mj.sweeps import notice

        shown = progress and self._n > LARGE_GRID_RUNS
        with notice.bar(total=self._n, desc="checking the grid", unit="job", progress=shown) as bar:
            for i in range(0, self._n, _CHECKED_AT_ONCE):
                for _ in self[i : i + _CHECKED_AT_ONCE]:
                    pass
                bar.update(min(_CHECKED_AT_ONCE, self._n - i))


#: Jobs `GridJobs.check` builds between two updates of its bar.
_CHECKED_AT_ONCE = 10_000


class _Conditions(Sequence):
    """The conditions of a GridJobs, one at a time."""

    def __init__(self, jobs: GridJobs):
        self._jobs = jobs

    def __len__(self) -> int:
        return len(self._jobs)

    def __getitem__(self, index):
        found = self._jobs[index]
        return [j.params for j in found] if isinstance(index, slice) else found.params


def grid_jobs(
    values: dict[str, list[float]],
    *,
    sensitivity: bool = False,
    stiffnesses: tuple[float, ...] = (),
    base: Params | None = None,
) -> list[Job]:
    """The jobs of a grid, then its sensitivity and stiffness runs.

    Args:
        values: parameter name -> values; the product runs in GRID_PARAMETERS
            order (mass-major, as the paper's tables).
        sensitivity: add, for each grid point, one run per parameter of
            SENSITIVITY_PARAMETERS raised by 10% (after all the grid's runs).
        stiffnesses: repeat the grid at each of these SEE stiffnesses (N/m).
        base: the defaults of the parameters the grid leaves out.

    Returns:
        A list; `GridJobs` gives the same jobs one at a time, for a grid too large to hold.

    Raises:
        ValueError: a grid point is not a valid condition.
    """
    return list(GridJobs(values, sensitivity=sensitivity, stiffnesses=stiffnesses, base=base))


def extension_columns(jobs: list[Job]) -> tuple[str, ...]:
    """The OPTIONAL_PARAMETERS some job sets away from its default: the table's extra inputs."""
    default = Params()
    return tuple(
        name
        for name in OPTIONAL_PARAMETERS
        if any(getattr(j.params, name) != getattr(default, name) for j in jobs)
    )


def end_columns(jobs: list[Job]) -> tuple[str, ...]:
    """END_COLUMNS where some job sets force-length, else none: the table's record of each run's end."""
    return END_COLUMNS if any(j.params.force_length for j in jobs) else ()


def with_columns(
    base: tuple[str, ...], extensions: tuple[str, ...], ends: tuple[str, ...]
) -> tuple[str, ...]:
    """`base` (COLUMNS or a prefix of it) with `extensions` after INPUT_COLUMNS and `ends` after "error"."""
    at = base.index(INPUT_COLUMNS[-1]) + 1
    after = base.index("error") + 1
    return base[:at] + extensions + base[at:after] + ends + base[after:]


def columns(jobs: Iterable[Job]) -> tuple[str, ...]:
    """A sweep's table columns: COLUMNS, with `extension_columns` after INPUT_COLUMNS and `end_columns`.

    One pass over the jobs, keeping none (a grid made one job at a time: `GridJobs`).
    """
    default = Params()
    found, ends = set(), False
    for job in jobs:
        found.update(n for n in OPTIONAL_PARAMETERS if getattr(job.params, n) != getattr(default, n))
        ends = ends or bool(job.params.force_length)
    extensions = tuple(n for n in OPTIONAL_PARAMETERS if n in found)
    return with_columns(COLUMNS, extensions, END_COLUMNS if ends else ())


def conditions_of(jobs: Sequence[Job]) -> Sequence[Params]:
    """The jobs' conditions: made one at a time for a `GridJobs`, else a list."""
    return jobs.params() if isinstance(jobs, GridJobs) else [j.params for j in jobs]


class PowerChanges:
    """The table's `mt_power_change_pct`: each sensitivity run's change from its grid run.

    Called with the table's rows a part at a time, in job order (the grid's
    runs come first, so each sensitivity run's base is known when it is
    reached), as `parts.assemble` reads them; computed from the parts' stored
    values, so a resumed sweep's table equals an unbroken one's.
    """

    def __init__(self):
        self._base_power_W: dict[int, float] = {}

    def __call__(self, rows):
        """The rows with the column filled: the change (%) for sensitivity runs, empty for the others."""
        grid = rows["set"] == "grid"
        self._base_power_W.update(zip(rows.loc[grid, "run"], rows.loc[grid, "peak_mt_power_W"], strict=True))
        sens = rows["set"].str.startswith("sensitivity_")
        base = rows.loc[sens, "base_run"].map(self._base_power_W).astype(float)
        rows["mt_power_change_pct"] = float("nan")
        rows.loc[sens, "mt_power_change_pct"] = power_change_pct(rows.loc[sens, "peak_mt_power_W"], base)
        return rows
