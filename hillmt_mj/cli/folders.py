"""Whose results an output folder holds: a command refuses another command's or another grid's.

Each command that writes a folder (`sweep`, `replicate`, `phasemap`,
`extensions`, `swim-study`, `check --out`, `crosscheck`, `myo`) takes it under its lock, before any
work (`Claim.then`): it reads who made the folder, refuses it with one line
and exit status 2 if it holds another command's or another grid's results,
and otherwise records itself there in `hillmt-folder.json` (`folder.OWNER`):

    {"format": 1, "subcommand": "sweep", "grid": {...}, "command": ["hillmt", "sweep", ...]}

`grid` is what identifies the command's grid (`Claim.grid`; null for a
command whose grid is fixed by the code). The same command and grid may
write the folder again, and `--resume` continues it. `--overwrite` removes
what the folder's maker and this command own there (`OWNS`: tables, parts,
traces, figures, reports, metadata, each named by pattern: the names hillmt
gives, so a user's file in traces/ or parts/ is not one) and nothing else.
A folder written before the record existed is read from its metadata.json's
command and grid, or from its report.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import shlex
import sys
from collections.abc import Callable

from hillmt_mj.cli import checks
from hillmt_mj.cli.options import UsageError

#: The record's format, for a reader that finds another.
FORMAT = 1

#: What the figure scripts draw from a folder's tables into its figures/ (`replicate.FIGURES`,
#: `python -m hillmt_mj.analysis.fig5 --tables DIR`; `...analysis.phasemap`, `...analysis.extensions`).
FIGURE_FILES = (
    *(
        f"figures/{stem}{engine}.{ext}"
        for stem in ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "power_force")
        for engine in ("", "_reference")
        for ext in ("png", "pdf")
    ),
    "figures/phase_ema*.png",
    "figures/phase_ema*.pdf",
    "figures/ext_*.png",
)
#: The engines a sweep folder holds results of (`sweeps.engines`).
ENGINES = ("mujoco", "reference")
#: The traces a sweep writes: each engine's run of each figure (`analysis.traced.FIGURE_RUNS`), by name,
#: so that a trace of the user's own in traces/ is not taken for one.
TRACE_FILES = tuple(
    f"traces/{engine}_{key}.csv" for engine in ENGINES for key in ("fig2", "fig5a", "fig5b", "fig6a", "fig6b")
)
#: What a sweep writes in its part folders (`sweeps.parts`): the fingerprint, the manifest, and the
#: parts it records, by their names (`parts.PART_GLOB`: first and last run, 8 digits each); nothing else.
PART_FILES = tuple(
    f"parts/{engine}/{name}"
    for engine in ENGINES
    for name in ("fingerprint.json", "manifest.json", "runs_" + "[0-9]" * 8 + "_" + "[0-9]" * 8 + ".csv")
)
#: What every sweep writes (`execute.run_sweep`), and the figures drawn from its tables.
SWEEP_FILES = (
    "sweep_mujoco.csv",
    "sweep_mujoco.parquet",
    "sweep_reference.csv",
    "sweep_reference.parquet",
    "metadata.json",
    *PART_FILES,
    *TRACE_FILES,
    *FIGURE_FILES,
)
#: The traces `hillmt crosscheck` writes: its prescribed lengths' (`crosscheck.unit.TRAJECTORIES`)
#: and its figured loads' (`crosscheck.report.figured_loads`).
CROSSCHECK_TRACES = tuple(
    f"traces/{name}.csv"
    for name in (
        "twitch",
        "ramp",
        "sine",
        *(f"load_{pick}" for pick in ("worst", "amplifying", "between", "attenuating")),
    )
)


@dataclasses.dataclass(frozen=True, kw_only=True)
class Owns:
    """What a command writes into its folder.

    Attributes:
        report: the file that marks a folder as this command's where no
            record names its maker (a folder written before the record).
        patterns: what it owns, as `SweepFolder.matching` reads them.
        grid_of: the grid's identity (`Claim.grid`) read from an old
            folder's metadata.json; None: it cannot be read there (any grid
            of the command matches).
    """

    report: str | None
    patterns: tuple[str, ...]
    grid_of: Callable[[dict], object] | None = None


def _sweep_grid(meta: dict) -> dict:
    return {"grid": meta.get("grid"), "sensitivity": "--sensitivity" in meta.get("command", [])}


def _map_grid(meta: dict) -> dict:
    return {"grid": meta.get("grid")}


#: Each command's files, by subcommand; tests/test_overwrite.py checks them against what each writes.
OWNS = {
    "sweep": Owns(report=None, patterns=SWEEP_FILES, grid_of=_sweep_grid),
    "replicate": Owns(
        report="REPLICATION.md",
        patterns=(
            *SWEEP_FILES,
            "sweep_mujoco_10ms.csv",
            "sampling_readings.csv",
            "power_force.csv",
            "claims.csv",
            "REPLICATION.md",
        ),
    ),
    "phasemap": Owns(
        report="PHASEMAP.md",
        patterns=(*SWEEP_FILES, "phase_ema*.png", "phase_ema*.pdf", "PHASEMAP.md"),
        grid_of=_map_grid,
    ),
    "extensions": Owns(report="EXTENSIONS.md", patterns=(*SWEEP_FILES, "ext_*.png", "EXTENSIONS.md")),
    "swim-study": Owns(
        report="FROG.md",
        patterns=(
            "study.csv",
            "strokes.csv",
            "traces_free.csv",
            "traces_fixed.csv",
            "budget_free.csv",
            "periods.csv",
            "joints.csv",
            "reaction.csv",
            "path.csv",  # the plantaris on its path, before it was the default
            "swim-study-steps.json",  # the finished steps of a study stopped midway (`frog.steps`)
            "ema.png",
            "workloop.png",
            "swim.png",
            "budget.png",
            "periods.png",
            "FROG.md",
        ),
    ),
    "check": Owns(report="CHECK.md", patterns=("check.csv", "metadata.json", "CHECK.md")),
    "crosscheck": Owns(
        report="CROSSCHECK.md",
        patterns=(
            "prescribed.csv",
            "loads.csv",
            "timing.csv",
            *CROSSCHECK_TRACES,
            "crosscheck_*.png",
            "CROSSCHECK.md",
        ),
    ),
    "myo": Owns(
        report="MYO.md",
        patterns=(
            "loads.csv",
            "runs.csv",
            "traces.csv",
            "check.csv",
            "paper_central.csv",
            "myo_*.png",
            "MYO.md",
            "validation.csv",
            "validation_traces.csv",
            "validation_timing.csv",
            "VALIDATION.md",
        ),
    ),
}
ANY_COMMAND = tuple(dict.fromkeys(p for owns in OWNS.values() for p in owns.patterns))

#: A grid no record gives (an old folder's report alone): any grid of the same command matches it.
_UNKNOWN = object()


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Maker:
    """Who made a folder, as far as it says: subcommand None where nothing names it."""

    subcommand: str | None
    grid: object
    command: list[str] | None


@dataclasses.dataclass(frozen=True, kw_only=True)
class Claim:
    """A command's claim on its output folder.

    Attributes:
        out: the folder.
        subcommand: the command, a key of OWNS.
        grid: JSON data that identifies the command's grid (the grid's
            values and whatever else changes its runs); None where the code
            fixes it.
        command: the command line, as metadata.json records it.
        resume: --resume: continue the same command and grid.
        overwrite: --overwrite: remove what the folder's maker and this
            command own there first.
    """

    out: pathlib.Path
    subcommand: str
    grid: object
    command: list[str]
    resume: bool = False
    overwrite: bool = False

    def then(self, work: Callable[[], object]) -> Callable[[], object]:
        """work, after the folder is taken (`take`): what `checks.in_folder` runs under the lock."""

        def taken():
            self.take()
            return work()

        return taken

    def take(self) -> None:
        """Refuse the folder, or clear what --overwrite replaces; then record this command in it.

        Raises:
            UsageError: the folder holds another command's or another
                grid's results, and neither --overwrite nor (for results
                that nothing names) --resume was given; nothing is written.
        """
        from hillmt_mj.sweeps.folder import SweepFolder

        folder = SweepFolder(self.out)
        maker = _maker(folder)
        theirs = OWNS[maker.subcommand].patterns if maker.subcommand else ANY_COMMAND
        grid = json.loads(json.dumps(self.grid))
        present = folder.matching(theirs)
        same = maker.subcommand == self.subcommand and (maker.grid is _UNKNOWN or maker.grid == grid)
        unnamed = maker.subcommand is None  # its parts' fingerprint decides a resume
        if present and not same and not self.overwrite and not (self.resume and unnamed):
            raise UsageError(self._refusal(folder, maker, present))
        if self.overwrite:
            folder.remove((*theirs, *OWNS[self.subcommand].patterns))
        record = {"format": FORMAT, "subcommand": self.subcommand, "grid": grid, "command": self.command}
        folder.write(folder.owner.name, json.dumps(record, indent=2, sort_keys=True) + "\n")

    def _refusal(self, folder, maker: _Maker, present: list[pathlib.Path]) -> str:
        where = f"--out {str(self.out)!r}"
        listed = _listing(folder.root, present)
        if maker.subcommand is None:
            return (
                f"{where} holds hillmt results that no record names ({listed}); give --resume to continue"
                " the same command, --overwrite to replace them (other files stay), or choose another --out"
            )
        made = shlex.join(maker.command) if maker.command else f"hillmt {maker.subcommand}"
        whose = "another grid's" if maker.subcommand == self.subcommand else "another command's"
        prefix = "--resume: " if self.resume else ""
        again = " (--resume continues only the same command and grid)" if self.resume else ""
        return (
            f"{prefix}{where} holds {whose} results, from `{made}` ({listed}){again};"
            " give --overwrite to replace them (other files stay), or choose another --out"
        )


def claim(args, out: pathlib.Path, subcommand: str, *, grid: object) -> Claim:
    """This process's command's claim on out: args give its --resume and --overwrite, where it has them."""
    return Claim(
        out=out,
        subcommand=subcommand,
        grid=grid,
        command=["hillmt", *sys.argv[1:]],  # as metadata.json records it
        resume=getattr(args, "resume", False),
        overwrite=getattr(args, "overwrite", False),
    )


def in_folder(claim: Claim, work: Callable[[], object]):
    """work() under the claimed folder's lock (`checks.in_folder`), the folder taken first (`Claim.take`)."""
    return checks.in_folder(claim.out, claim.then(work))


def _maker(folder) -> _Maker:
    """Who made the folder: its record, else its metadata.json's command, else its report."""
    record = _read_json(folder.owner)
    if isinstance(record, dict) and record.get("subcommand") in OWNS:
        command = record.get("command")
        command = [str(c) for c in command] if isinstance(command, list) else None
        return _Maker(subcommand=record["subcommand"], grid=record.get("grid"), command=command)
    meta = _read_json(folder.metadata)
    command = meta.get("command") if isinstance(meta, dict) else None
    if isinstance(command, list) and len(command) > 1 and command[1] in OWNS:
        grid_of = OWNS[command[1]].grid_of
        grid = _UNKNOWN if grid_of is None else json.loads(json.dumps(grid_of(meta)))
        return _Maker(subcommand=command[1], grid=grid, command=[str(c) for c in command])
    for subcommand, owns in OWNS.items():
        if owns.report is not None and (folder.root / owns.report).is_file():
            return _Maker(subcommand=subcommand, grid=_UNKNOWN, command=None)
    return _Maker(subcommand=None, grid=_UNKNOWN, command=None)


def _read_json(path: pathlib.Path):
    """The file's JSON, or None where it is missing or cannot be read."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


#: Entries a refusal names before it counts the rest.
LISTED = 6


def _listing(root: pathlib.Path, paths: list[pathlib.Path]) -> str:
    """The entries of `paths` under root: files by name, a subfolder with its count of files."""
    entries: dict[str, int] = {}
    for path in paths:
        rel = path.relative_to(root)
        if len(rel.parts) > 1:
            top = rel.parts[0] + "/"
            entries[top] = entries.get(top, 0) + 1
        elif path.is_dir() and not path.is_symlink():
            entries[rel.name + "/"] = entries.get(rel.name + "/", 0) + sum(
                1 for p in path.rglob("*") if p.is_file()
            )
        else:
            entries[rel.name] = 0
    names = [
        f"{name} ({n} file{'s' if n != 1 else ''})" if name.endswith("/") else name
        for name, n in entries.items()
    ]
    shown = names[:LISTED]
    if len(names) > LISTED:
        shown.append(f"and {len(names) - LISTED} more")
    return ", ".join(shown)
