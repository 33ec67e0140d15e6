"""The 45 paper loads as whole processes on each side: OpenSim 4.6 against hillmt_mj.

`python -m hillmt_mj.studies.crosscheck.timing SIDE OUT.csv` runs one side's
45 loads (OpenSim at its crosscheck accuracy, 1 ms samples; ours through the
MuJoCo engine as `hillmt crosscheck` runs them, 1 ms samples, in one thread
and in two) and writes each run's peak MT power;
`measure` times each as a whole process, python's start and imports included.
Both processes import hillmt_mj (the OpenSim side reads the unit and the loads
from it): `measure` also times that import alone, so that OpenSim's own share
can be read off.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time

import numpy as np
import pandas as pd

#: Each side, and for ours the threads its loads are stepped in (`ours.run_loads(threads=...)`).
SIDES = {"opensim": None, "hillmt_mj": 1, "hillmt_mj_2_threads": 2}
_MODULE = "hillmt_mj.studies.crosscheck.timing"


def _peaks(side: str) -> list[float]:
    from hillmt_mj.studies.crosscheck import compare, opensim_side, ours
    from hillmt_mj.studies.crosscheck.unit import Unit, paper_loads

    unit, loads = Unit(), paper_loads()
    if side == "opensim":
        runs = [opensim_side.run_load(unit, load)[0] for load in loads]
    else:
        runs = ours.run_loads(unit, loads, threads=SIDES[side])
    return [float(compare.mt_power_W(samples).max()) for samples in runs]


def _timed(command: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def _checked_peaks_W(path: str, *, side: str, runs: int) -> np.ndarray:
    """The peak MT powers a timed process wrote, refused unless every one of its runs gave one."""
    peaks = pd.read_csv(path)["peak_mt_power_W"].to_numpy()
    if len(peaks) != runs or not (np.isfinite(peaks) & (peaks > 0)).all():
        raise RuntimeError(
            f"timing: the {side} process did not give a finite peak MT power for each of {runs} loads"
        )
    return peaks


def measure(*, repeats: int = 1) -> pd.DataFrame:
    """Each side's 45 loads as a whole process, best of `repeats` (interleaved); and `import hillmt_mj` alone.

    What was timed is checked to have run: every process gives a finite peak MT power for
    each load, and each of ours is within the crosscheck's `compare.METRIC_RTOL` of OpenSim's.

    Returns:
        One row per side (and the import): side, runs, wall_s, command, and for ours
        `worst_peak_mt_power_error` (relative, against OpenSim's process; NaN for OpenSim's
        own row and the import).
    """
    from hillmt_mj.studies.crosscheck.compare import METRIC_RTOL
    from hillmt_mj.studies.crosscheck.unit import paper_loads

    n = len(paper_loads())
    import_only = [sys.executable, "-c", "import hillmt_mj"]
    best = dict.fromkeys([*SIDES, "import"], np.inf)
    peaks: dict[str, np.ndarray] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(repeats):
            for side in SIDES:
                out = f"{tmp}/{side}.csv"
                best[side] = min(best[side], _timed([sys.executable, "-m", _MODULE, side, out]))
                peaks[side] = _checked_peaks_W(out, side=side, runs=n)
            best["import"] = min(best["import"], _timed(import_only))
    rows = []
    for side in SIDES:
        error = np.nan
        if side != "opensim":
            error = float(np.max(np.abs(peaks[side] / peaks["opensim"] - 1.0)))
            if error > METRIC_RTOL:
                raise RuntimeError(
                    f"timing: {side}'s peak MT powers are {error:.2%} off OpenSim's, past {METRIC_RTOL:.1%}"
                )
        rows.append(
            {
                "side": side,
                "runs": n,
                "wall_s": best[side],
                "command": f"python -m {_MODULE} {side} OUT.csv",
                "worst_peak_mt_power_error": error,
            }
        )
    rows.append(
        {
            "side": "import hillmt_mj alone",
            "runs": 0,
            "wall_s": best["import"],
            "command": 'python -c "import hillmt_mj"',
            "worst_peak_mt_power_error": np.nan,
        }
    )
    return pd.DataFrame(rows)


if __name__ == "__main__":
    _side, _out = sys.argv[1], sys.argv[2]
    if _side not in SIDES:
        raise SystemExit(f"usage: python -m {_MODULE} {{{'|'.join(SIDES)}}} OUT.csv")
    pd.DataFrame({"peak_mt_power_W": _peaks(_side)}).to_csv(_out, index=False)
