"""What `hillmt check` writes into its folder: CHECK.md, the per-run errors as CSV, metadata.json."""

from __future__ import annotations

import json
import math
import pathlib

import pandas as pd

from hillmt_mj.studies.check.against import REFERENCE_RTOL_FACTOR
from hillmt_mj.sweeps import provenance
from hillmt_mj.sweeps.folder import METADATA, SweepFolder

#: The per-run table's name.
TABLE = "check.csv"
REPORT = "CHECK.md"


def verdict(result) -> str:
    """One line: passed, or the worst metric out of tolerance and its run."""
    worst = result.failing()
    if worst is None:
        own = getattr(result, "reference_tolerance", None)
        also = f"; the reference's rows within its own {own:g}" if own is not None else ""
        return f"PASS: every metric within {result.tolerance:g} (relative) of its truth{also}"
    return (
        f"FAIL: {worst.metric} is {worst.scaled_error:.3g} x the tolerance at run {worst.run}"
        f" ({worst.condition})"
    )


def tolerance_lines(result) -> list[str]:
    """Where a table's reference rows are scored at the reference's own tolerance, one line that says so."""
    own = getattr(result, "reference_tolerance", None)
    if own is None:
        return []
    return [
        f"tolerance: the engine's rows {result.tolerance:g} (relative); the reference's rows its own,"
        f" {own:g} ({REFERENCE_RTOL_FACTOR:g} x its solver's rtol {own / REFERENCE_RTOL_FACTOR:g}),"
        " within which a rerun on another machine repeats it"
    ]


def provenance_lines(result) -> list[str]:
    """What differs in provenance (an against-table check), and what could not be compared."""
    lines = [f"provenance: {k} was {a!r}, now {b!r}" for k, a, b in getattr(result, "provenance", [])]
    if hasattr(result, "provenance") and not result.provenance and not result.notes:
        lines.append("provenance: versions, commit, model and timestep as recorded")
    return lines + [f"note: {n}" for n in getattr(result, "notes", [])]


def frame(rows: list[dict]) -> pd.DataFrame:
    """The per-run table: inputs, status and every metric's value, truth and scaled error."""
    out = []
    for r in rows:
        p = r["params"]
        row = {"run": r["run"], "mass_kg": p.mass_kg, "beta_kg_per_m": p.beta_kg_per_m, "ema": p.ema}
        row.update({k: v for k, v in r.items() if k not in ("run", "params")})
        scores = [v for k, v in r.items() if k.endswith("_scaled")]
        row["worst_scaled"] = max(scores) if scores else math.nan
        out.append(row)
    return pd.DataFrame(out)


def write(
    out_dir: str | pathlib.Path, result, *, command: list[str], title: str, grid: dict | None
) -> pathlib.Path:
    """Write CHECK.md, check.csv and metadata.json (a sweep's provenance) into out_dir; CHECK.md's path."""
    folder = SweepFolder(pathlib.Path(out_dir))
    folder.write(TABLE, frame(result.rows).to_csv(index=False, float_format="%.12g"))
    meta = {
        **provenance.metadata(
            grid=grid or {}, command=command, engines=sorted({*_engines(result)}), out_dir=folder.root
        ),
        "check": {
            "tolerance": result.tolerance,
            "reference_tolerance": getattr(result, "reference_tolerance", None),
            "timestep_s": getattr(result, "timestep_s", None),
            "timestep_choice": getattr(result, "timestep_choice", None),
            "against": str(getattr(result, "table", "")) or None,
            "passed": result.passed,
            "table": TABLE,
        },
    }
    folder.write(METADATA, json.dumps(meta, indent=2, sort_keys=True, default=str) + "\n")
    lines = [
        f"# {title}",
        "",
        f"`{' '.join(command)}`",
        "",
        f"**{verdict(result)}.**",
        "",
        "A scaled error is |value - truth| / max(tolerance |truth|, floor), with the test suite's floors;"
        " at most 1 agrees.",
        "",
        "| metric | worst scaled error | run | condition | value | truth | |",
        "|---|---|---|---|---|---|---|",
    ]
    for w in result.worst:
        lines.append(
            f"| {w.metric} | {w.scaled_error:.3g} | {w.run} | {w.condition} | {_cell(w.value)} |"
            f" {_cell(w.truth)} | {'ok' if w.passed else '**fails**'} |"
        )
    extra = tolerance_lines(result) + provenance_lines(result)
    if extra:
        lines += ["", *[f"- {x}" for x in extra]]
    made = (
        f"hillmt_mj {meta['package_version']}, MuJoCo {meta['mujoco_version']},"
        f" commit {meta.get('git_commit') or 'unknown'}{' (modified)' if meta.get('git_dirty') else ''}"
    )
    lines += ["", f"Run with {made}. Per-run errors: `{TABLE}`; provenance and command: `{METADATA}`.", ""]
    return folder.write(REPORT, "\n".join(lines))


def _cell(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def _engines(result):
    engines = {r.get("engine") for r in result.rows if r.get("engine")}
    return engines or {"mujoco", "reference"}
