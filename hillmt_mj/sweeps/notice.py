"""One-line notices of the sweeps (a part rerun, an unreadable cache file) and progress bars, on stderr."""

from __future__ import annotations

import sys


def warn(message: str) -> None:
    """Print `hillmt: message` on stderr: what a command's `warn=` defaults to."""
    print(f"hillmt: {message}", file=sys.stderr)


def bar(*, total: int | None, desc: str, unit: str, progress: bool = True, initial: int = 0):
    """The commands' one progress bar style (tqdm on stderr): what is done, its rate, the time left.

    Args:
        total: how many units the work holds; None where not known.
        desc: what the work is ("mujoco sweep", "figures").
        unit: what one unit is ("run", "figure").
        progress: False: a bar that shows nothing (`--no-progress`).
        initial: units already done (a resumed sweep's).
    """
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=initial,
        desc=desc,
        unit=unit,
        disable=not progress,
        file=sys.stderr,
        smoothing=0.1,
    )
