"""One-line notices of the sweeps (a part rerun, an unreadable cache file), on stderr."""

from __future__ import annotations

import sys


def warn(message: str) -> None:
    """Print `hillmt: message` on stderr: what a command's `warn=` defaults to."""
    print(f"hillmt: {message}", file=sys.stderr)
