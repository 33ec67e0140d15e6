"""`hillmt swim-study --resume`: each finished step of the study kept in its folder, so that a rerun skips it.

The study is a run of steps (a swim per EMA and body, the plantaris on its
joints, a swim per period), seconds to a minute each, past 5 min in all. Each
step's rows go into STEPS_FILE as it finishes, with the SHA-256 of each table
it wrote and the code's fingerprint (the package's sources and MuJoCo's
version). A resumed study takes a step from there where the fingerprint
matches and its tables are as recorded, and reruns it otherwise; a study
that finishes removes the file. A plain run (no --resume) starts afresh.
"""

from __future__ import annotations

import hashlib
import json
import pathlib
from collections.abc import Callable

from hillmt_mj.sweeps.folder import write_atomically

#: The record of the finished steps, in the study's folder (`cli.folders.OWNS["swim-study"]`).
STEPS_FILE = "swim-study-steps.json"
#: The record's format, for a reader that finds another.
FORMAT = 1


def fingerprint() -> dict:
    """What a kept step must have been computed by: these sources, this MuJoCo."""
    import mujoco

    from hillmt_mj.sweeps import timestep

    package = pathlib.Path(__file__).resolve().parents[2]  # hillmt_mj/
    return {"package_sources_sha256": timestep.sources_digest(package), "mujoco_version": mujoco.__version__}


class Steps:
    """The study's finished steps, read at the start (with --resume) and written as each finishes."""

    def __init__(self, out: pathlib.Path, *, resume: bool, warn: Callable[[str], None]):
        self.out = pathlib.Path(out)
        self.path = self.out / STEPS_FILE
        self.key = fingerprint()
        self.kept = 0
        self._warn = warn
        self._done: dict[str, dict] = self._read(warn) if resume else {}

    def _read(self, warn) -> dict[str, dict]:
        try:
            record = json.loads(self.path.read_text())
        except FileNotFoundError:
            return {}
        except (OSError, ValueError) as err:
            reason = getattr(err, "strerror", None) or err
            warn(f"--resume: {self.path} cannot be read ({reason}); every step runs")
            return {}
        if not isinstance(record, dict) or record.get("format") != FORMAT or record.get("code") != self.key:
            warn(f"--resume: {self.path} was written by other code; every step runs")
            return {}
        steps = record.get("steps")
        return steps if isinstance(steps, dict) else {}

    def get(self, name: str) -> dict | None:
        """The finished step's payload; None where it did not finish or a table it wrote has changed."""
        step = self._done.get(name)
        if not isinstance(step, dict) or not isinstance(step.get("files"), dict):
            return None
        for file, sha256 in step["files"].items():
            path = self.out / file
            if not path.is_file() or hashlib.sha256(path.read_bytes()).hexdigest() != sha256:
                return None
        self.kept += 1
        return step["payload"]

    def put(self, name: str, payload: dict, *, files: tuple[str, ...] = ()) -> None:
        """Record a finished step: its payload (JSON: its rows) and the tables it wrote, by SHA-256."""
        digests = {f: hashlib.sha256((self.out / f).read_bytes()).hexdigest() for f in files}
        self._done[name] = {"payload": _plain(payload), "files": digests}
        record = {"format": FORMAT, "code": self.key, "steps": self._done}
        # Keys in their order, not sorted: a row's order is its table's column order.
        write_atomically(self.path, json.dumps(record, indent=1) + "\n")

    def run(self, name: str, compute: Callable[[], tuple[dict, tuple[str, ...]]]) -> dict:
        """The step's payload: kept (`get`), else compute() -> (payload, the tables it wrote), recorded."""
        kept = self.get(name)
        if kept is not None:
            return kept
        payload, files = compute()
        self.put(name, payload, files=files)
        return payload

    def finish(self, *, of: int) -> None:
        """The study is whole (of steps in all): say how many were kept, and its record goes."""
        if self.kept:
            self._warn(f"--resume: {self.kept} of {of} steps kept from before")
        self.path.unlink(missing_ok=True)


def _plain(value):
    """value with numpy's scalars as Python's (JSON writes those), exactly: a float's repr round-trips."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    item = getattr(value, "item", None)
    return item() if callable(item) and not isinstance(value, (str, bytes)) else value
