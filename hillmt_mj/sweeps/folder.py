"""A sweep folder: where its files live, how its tables are read, how anything in it is written.

One folder holds a sweep's tables (`sweep_{engine}.csv` and `.parquet`, one
pair per engine), the traces of the runs the figures show (`traces/`), the
part files of each engine's sweep with their manifest (`parts/{engine}/`),
`metadata.json` and the study's report (REPLICATION.md, PHASEMAP.md, ...).
`SweepFolder` names those paths; `read_table` is the one way a table is read
back and `write_atomically` (on `atomic`) the one way a file is written. The
command that writes a folder locks it once (`lock.hold`), before any work,
then records itself in `hillmt-folder.json` (OWNER, `cli.folders`); what a
command owns there is named by patterns (`matching`) and removed only
through them (`remove`), so that a file of the user's own is never touched.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import pathlib
import secrets
import shutil
from collections.abc import Iterable

import pandas as pd

#: A part folder's record of its parts (`parts`).
MANIFEST = "manifest.json"
#: The sweep's files' description (`execute.run_sweep`).
METADATA = "metadata.json"
#: Which command and grid made the folder (`cli.folders`; docs/reliability.md).
OWNER = "hillmt-folder.json"


def read_table(source, **kwargs) -> pd.DataFrame:
    """Read a sweep table (or a part) back: empty cells as NaN, every other text kept as written.

    Args:
        source: a path or a file-like object of CSV text.
        kwargs: passed to `pandas.read_csv` (e.g. chunksize).
    """
    # keep_default_na=False: a cell such as "NA" or "null" in an error message stays text.
    return pd.read_csv(source, keep_default_na=False, na_values=[""], **kwargs)


@contextlib.contextmanager
def atomic(path: str | pathlib.Path):
    """A temporary path beside `path` to write; renamed onto `path` when the block ends without error.

    The temporary file is fsynced before the rename, so `path` holds either
    its old content or the whole new one, however the process dies. On an
    error the temporary file is removed and `path` is left as it was. The
    name is unique, so two processes writing one path (a shared cache) do not
    write into each other's file.
    """
    path = pathlib.Path(path)
    # Not created here (as mkstemp would, mode 0600): the writer creates it under the user's umask.
    tmp = path.with_name(f"{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        yield tmp
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_atomically(path: str | pathlib.Path, content: str | bytes) -> None:
    """Write a file whole or not at all (`atomic`)."""
    data = content.encode() if isinstance(content, str) else content
    with atomic(path) as tmp, open(tmp, "xb") as f:
        f.write(data)


@dataclasses.dataclass(frozen=True)
class SweepFolder:
    """The paths of one sweep folder, its tables read back and its files written.

    Attributes:
        root: the folder.
    """

    root: pathlib.Path

    def __post_init__(self):
        object.__setattr__(self, "root", pathlib.Path(self.root))

    def table(self, engine: str) -> pathlib.Path:
        """The engine's table (CSV)."""
        return self.root / f"sweep_{engine}.csv"

    def parquet(self, engine: str) -> pathlib.Path:
        """The engine's table's Parquet copy."""
        return self.table(engine).with_suffix(".parquet")

    @property
    def traces(self) -> pathlib.Path:
        """The folder of the traced runs' tables."""
        return self.root / "traces"

    def trace(self, engine: str, name: str) -> pathlib.Path:
        """The trace table of the run `name` (a figure key) on the engine."""
        return self.traces / f"{engine}_{name}.csv"

    def parts(self, engine: str) -> pathlib.Path:
        """The folder of the engine's part files."""
        return self.root / "parts" / engine

    def manifest(self, engine: str) -> pathlib.Path:
        """The manifest of the engine's parts."""
        return self.parts(engine) / MANIFEST

    @property
    def metadata(self) -> pathlib.Path:
        """metadata.json: what wrote each table, and how."""
        return self.root / METADATA

    def read_table(self, engine: str = "mujoco") -> pd.DataFrame:
        """The engine's table (`read_table`)."""
        return read_table(self.table(engine))

    def write(self, name: str, content: str | bytes) -> pathlib.Path:
        """Write the file `name` (relative to the folder) atomically; returns its path."""
        path = self.root / name
        write_atomically(path, content)
        return path

    @property
    def owner(self) -> pathlib.Path:
        """hillmt-folder.json: which command and grid made the folder."""
        return self.root / OWNER

    def matching(self, patterns: Iterable[str]) -> list[pathlib.Path]:
        """What the patterns name in the folder, sorted; nothing outside what they name.

        Args:
            patterns: paths relative to the folder, each a glob (`pathlib`'s:
                `traces/*.csv`) naming files, or ending in "/" (`parts/`) to
                name a folder with all in it. A file pattern also names the
                temporary files `atomic` leaves beside its files when killed.
        """
        found = set()
        for pattern in patterns:
            if pattern.endswith("/"):
                path = self.root / pattern.rstrip("/")
                if path.is_dir() or path.is_symlink():
                    found.add(path)
                continue
            for glob in (pattern, f"{pattern}.*.tmp"):
                found.update(p for p in self.root.glob(glob) if p.is_file() or p.is_symlink())
        return sorted(found)

    def remove(self, patterns: Iterable[str]) -> list[pathlib.Path]:
        """Remove what the patterns name (`matching`), then each subfolder that leaves empty; what went."""
        gone = self.matching(patterns)
        for path in gone:
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink(missing_ok=True)
        # Each folder a removed file was in, and the folders above it up to the root, deepest first.
        parents = {q for p in gone for q in p.parents if q != self.root and self.root in q.parents}
        for parent in sorted(parents, key=lambda p: len(p.parts), reverse=True):
            with contextlib.suppress(OSError):  # not empty: a file of the user's own stays, and its folder
                parent.rmdir()
        return gone
