"""A sweep's part files: written whole, recorded in a manifest, verified before use.

Each finished batch becomes one CSV part, `runs_<first>_<last>.csv`, written
under a temporary name, fsynced and renamed into place. Its run range, row
count and SHA-256 then go into `manifest.json`, itself written the same way.
A resume trusts a part only if its bytes match the manifest and its rows are
exactly the batch's runs; any other part is named on stderr and run again.
The table is assembled from the bytes that were checked, never re-read
unchecked, and has one row per job or is not written at all.
"""

from __future__ import annotations

import hashlib
import io
import json
import pathlib
from collections.abc import Callable

import pandas as pd

from hillmt_mj.sweeps.folder import MANIFEST, SweepFolder, atomic, read_table, write_atomically
from hillmt_mj.sweeps.sweep import COLUMNS, END_COLUMNS, OPTIONAL_PARAMETERS, Job, columns, with_columns

FLOAT_FORMAT = "%.12g"
FINGERPRINT = "fingerprint.json"
#: A part's file name (`name`) as a glob: runs_FIRST_LAST.csv, each run number 8 digits.
PART_GLOB = "runs_" + "[0-9]" * 8 + "_" + "[0-9]" * 8 + ".csv"
#: What a sweep writes in a part folder, as `SweepFolder.matching` reads it (`cli.folders.PART_FILES`).
OWN_FILES = (FINGERPRINT, MANIFEST, PART_GLOB)
#: A part's columns: the table's, every optional parameter (the extensions, the sample interval)
#: after the inputs and the run's end after "error" (the table keeps only those its sweep
#: sets, `sweep.columns`), and no sensitivity column (`sweep.PowerChanges`, at assembly).
PART_COLUMNS = list(with_columns(COLUMNS[:-1], OPTIONAL_PARAMETERS, END_COLUMNS))


class ResumeError(ValueError):
    """A --resume against parts written by a different sweep."""


class IncompleteTableError(RuntimeError):
    """The parts do not add up to one verified row per job."""


def clear(parts: pathlib.Path) -> None:
    """Remove what a sweep wrote in the part folder (`OWN_FILES`) and nothing else: a user's file stays."""
    SweepFolder(parts).remove(OWN_FILES)


def name(batch: list[Job]) -> str:
    """The part file of a batch."""
    return f"runs_{batch[0].run:08d}_{batch[-1].run:08d}.csv"


def prepare(
    parts: pathlib.Path,
    *,
    fingerprint: dict,
    resume: bool,
    batches: list[list[Job]],
    warn: Callable[[str], None],
) -> dict[str, dict]:
    """Start the parts directory, or verify what a resume finds in it.

    Returns:
        The manifest: part name -> its record, for the parts that passed
        verification (none unless `resume`). It is also written to disk.

    Raises:
        ResumeError: `resume` with parts stamped with another fingerprint.
    """
    if resume and parts.is_dir():
        trusted = _check_fingerprint(parts, fingerprint, warn)
        if trusted:
            manifest = _verify(parts, batches, warn)
            _write_manifest(parts, manifest)
            return manifest
    clear(parts)
    parts.mkdir(parents=True, exist_ok=True)
    write_atomically(parts / FINGERPRINT, json.dumps(fingerprint, indent=2, sort_keys=True) + "\n")
    _write_manifest(parts, {})
    return {}


def _check_fingerprint(parts: pathlib.Path, fingerprint: dict, warn) -> bool:
    """Whether the parts were written by this sweep; False: start over."""
    stamp = parts / FINGERPRINT
    on_disk = sorted(parts.glob("runs_*.csv"))
    try:
        old = json.loads(stamp.read_text())
        if not isinstance(old, dict):
            raise ValueError("not a JSON object")
    except FileNotFoundError:
        reason = "is missing"
    except (OSError, ValueError) as err:
        reason = f"cannot be read ({getattr(err, 'strerror', None) or err})"
    else:
        if old != fingerprint:
            changed = sorted(k for k in set(old) | set(fingerprint) if old.get(k) != fingerprint.get(k))
            raise ResumeError(
                f"--resume: the parts in {str(parts)!r} were written by a different sweep"
                f" ({', '.join(changed)} differ); use a new --out or drop --resume"
            )
        return True
    if on_disk:
        warn(f"{stamp} {reason}: its {len(on_disk)} parts cannot be matched to this sweep; rerunning them")
    return False


def _verify(parts: pathlib.Path, batches: list[list[Job]], warn) -> dict[str, dict]:
    """The manifest's records of the parts that pass; each failing part named on stderr."""
    path = parts / MANIFEST
    try:
        recorded = json.loads(path.read_text())["parts"]
        if not isinstance(recorded, dict):
            raise ValueError("its parts are not a JSON object")
    except FileNotFoundError:
        recorded, reason = None, "is missing"
    except (OSError, ValueError, KeyError, TypeError) as err:
        recorded, reason = None, f"cannot be read ({getattr(err, 'strerror', None) or err!r})"
    if recorded is None:
        n = len(list(parts.glob("runs_*.csv")))
        if n:
            warn(f"{path} {reason}: its {n} parts cannot be verified; rerunning them")
        return {}
    good = {}
    for batch in batches:
        part = name(batch)
        file = parts / part
        record = recorded.get(part)
        if not file.exists() and record is None:
            continue  # never written: pending, nothing to say
        try:
            data = file.read_bytes()
        except FileNotFoundError:
            problem = "missing"
        except OSError as err:
            problem = f"cannot be read ({err.strerror})"
        else:
            problem = check(data, batch, record)
        if problem:
            warn(f"part runs {batch[0].run}-{batch[-1].run} ({part}): {problem}, rerunning")
        else:
            good[part] = record
    _warn_of_other_cuts(recorded, batches, warn)
    return good


def _warn_of_other_cuts(recorded: dict, batches: list[list[Job]], warn) -> None:
    """One notice where the manifest's parts were cut at another batch size than this run's: they rerun."""
    names = {name(b) for b in batches}
    other = [r for p, r in recorded.items() if p not in names and isinstance(r, dict)]
    sizes = [r["rows"] for r in other if isinstance(r.get("rows"), int) and r["rows"] > 0]
    if sizes and batches:
        first = next(iter(batches))
        warn(
            f"--resume: {len(other)} finished parts were cut at --batch-size {max(sizes)}, this run at"
            f" {len(first)}; their runs rerun (resume with --batch-size {max(sizes)} to keep them)"
        )


def record(data: bytes, batch: list[Job]) -> dict:
    """What the manifest holds for a part: its run range, rows and SHA-256."""
    return {
        "first_run": batch[0].run,
        "last_run": batch[-1].run,
        "rows": len(batch),
        "sha256": hashlib.sha256(data).hexdigest(),
    }


def check(data: bytes, batch: list[Job], recorded: dict | None) -> str | None:
    """What is wrong with a part's bytes, or None if it is the batch's part as recorded."""
    problem = _content_problem(data, batch)
    if problem:
        return problem
    if recorded is None:
        return "not in the manifest"
    if recorded != record(data, batch):
        return "its checksum differs from the manifest's"
    return None


def _content_problem(data: bytes, batch: list[Job]) -> str | None:
    """Why the bytes are not one row per run of the batch, or None."""
    expected = len(batch)
    try:
        frame = _parse(data)
    except ValueError:  # pandas' parser and empty-data errors, bad UTF-8
        return "not a part table (cannot be parsed)"
    if list(frame.columns) != PART_COLUMNS:
        return "not a part table (unexpected columns)"
    if not data.endswith(b"\n"):
        return f"cut off mid-row ({len(frame) - 1} of {expected} rows whole)"
    if len(frame) != expected:
        return f"{_rows(len(frame))} of {expected}"
    if frame["run"].astype(str).tolist() != [str(j.run) for j in batch]:
        return f"its rows are not runs {batch[0].run}-{batch[-1].run}"
    return None


def _rows(n: int) -> str:
    return f"{n} row" if n == 1 else f"{n} rows"


def _parse(data: bytes) -> pd.DataFrame:
    return read_table(io.BytesIO(data))


def encode(rows: list[dict]) -> bytes:
    """A part's bytes: its rows as CSV, in PART_COLUMNS."""
    return pd.DataFrame(rows, columns=PART_COLUMNS).to_csv(index=False, float_format=FLOAT_FORMAT).encode()


def write(parts: pathlib.Path, batch: list[Job], rows: list[dict], manifest: dict[str, dict]) -> None:
    """Write a batch's part, then record it in the manifest."""
    data = encode(rows)
    write_atomically(parts / name(batch), data)
    manifest[name(batch)] = record(data, batch)
    _write_manifest(parts, manifest)


def _write_manifest(parts: pathlib.Path, manifest: dict[str, dict]) -> None:
    write_atomically(parts / MANIFEST, json.dumps({"parts": manifest}, indent=2, sort_keys=True) + "\n")


def assemble(
    parts: pathlib.Path,
    batches: list[list[Job]],
    manifest: dict[str, dict],
    table_path: pathlib.Path,
    add_columns: Callable[[pd.DataFrame], pd.DataFrame] | None = None,
) -> tuple[int, int]:
    """Concatenate the verified parts in order into the table.

    Reads one part at a time, so memory stays flat as the sweep grows.

    Args:
        parts: the part folder.
        batches: the sweep's batches, in job order.
        manifest: the verified parts' records.
        table_path: the table to write.
        add_columns: called with each part's rows in order, returns them with
            the columns computed across parts (the sensitivity column,
            `sweep.PowerChanges`); the table's columns missing then are empty.

    Returns:
        (runs, failed) in the table.

    Raises:
        IncompleteTableError: a part is unrecorded or changed since it was
            checked; no table is written.
    """
    table_columns = list(columns(j for b in batches for j in b))  # one pass, no job kept
    runs = failed = 0
    expected = sum(len(b) for b in batches)
    with atomic(table_path) as tmp, open(tmp, "w") as f:
        for i, batch in enumerate(batches):
            part = _verified(parts, batch, manifest)
            if add_columns is not None:
                part = add_columns(part)
            part = part.reindex(columns=table_columns)
            part.to_csv(f, index=False, header=i == 0, float_format=FLOAT_FORMAT)
            runs += len(part)
            failed += int((part["status"] != "ok").sum())
        if runs != expected:  # each part was checked; this guards the sum itself
            raise IncompleteTableError(f"the table would have {runs} rows of {expected}; not written")
    return runs, failed


def _verified(parts: pathlib.Path, batch: list[Job], manifest: dict[str, dict]) -> pd.DataFrame:
    """A part's rows, from bytes that match the manifest."""
    part = name(batch)
    try:
        data = (parts / part).read_bytes()
    except OSError as err:
        problem = f"cannot be read ({err.strerror})"
    else:
        problem = check(data, batch, manifest.get(part))
    if problem:
        raise IncompleteTableError(
            f"part runs {batch[0].run}-{batch[-1].run} ({parts / part}) changed while the sweep ran:"
            f" {problem}; the table is not written: rerun with --resume"
        )
    return _parse(data)
