"""One writer per output folder: an exclusive `fcntl.flock` on a lock file.

The kernel drops a flock when its holder exits, however it exits, so a
killed sweep never leaves the folder locked: the next command takes the lock
at once and finds the stale file harmless. The lock is taken without waiting;
a second command into a folder in use is refused before it does any work.

The command takes it once, before any work (`cli.checks.in_folder`), and
holds it across everything it writes there: a study's sweeps, figures and
report take no lock of their own. It is not re-entrant: a second `hold` of
a folder this process holds is refused like any other.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import pathlib

#: The lock file's name inside the folder; removed when the holder finishes.
LOCK_NAME = "hillmt.lock"


class FolderInUseError(ValueError):
    """Another process holds the folder's lock."""


@contextlib.contextmanager
def hold(folder: str | pathlib.Path):
    """Hold the folder's lock for the span of the block.

    Args:
        folder: an existing directory.

    Raises:
        FolderInUseError: another process holds it; nothing was written.
    """
    key = pathlib.Path(folder).resolve()
    fd = _acquire(key / LOCK_NAME, key)
    try:
        yield
    finally:
        # Unlink while still holding, so no one can lock the old file after us.
        with contextlib.suppress(FileNotFoundError):
            os.unlink(key / LOCK_NAME)
        os.close(fd)


def _acquire(path: pathlib.Path, folder: pathlib.Path) -> int:
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise FolderInUseError(
                f"folder {str(folder)!r} is in use by another hillmt process (PID {holder});"
                " wait for it to finish or choose another --out"
            ) from None
        # The holder before us may have unlinked the file we opened: lock the one on disk.
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
            return fd
        os.close(fd)


def _holder(fd: int) -> str:
    """The PID the holder wrote, or 'unknown' if it has not written it yet."""
    try:
        text = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
    except OSError:
        return "unknown"
    return text if text.isdigit() else "unknown"
