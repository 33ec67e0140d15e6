"""The second reading of the claims: the engine's traces sampled as a recorder logs them (issue 24).

The paper's results came from logged traces (Fig. 2's velocities were
differentiated from displacements) and every time it quotes is a multiple of
10 ms. This module reads the same engine runs as a recorder would: every
metric from the trace sampled every interval on t = 0, interval, 2 interval,
... (`Params.sample_interval_s`), or on a grid offset by half an interval.
It never changes a run: the faithful reading stays the model's answer, and
this one is a hypothesis about how the paper measured.

`reading_tables` reads each of the study's engine runs under every reading of
READINGS: from the readings the sweep took of its own runs' traces where it
has them (`execute.run_sweep(readings=READINGS)`, no second stepping; issue
29), stepping again only the runs it lacks (a resumed sweep's kept parts).
`claims_by_reading` scores the claims under each.
"""

from __future__ import annotations

import dataclasses
import io

import pandas as pd

from hillmt_mj.sim import energy, integrate
from hillmt_mj.sim.metrics import read_at
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.replication import report
from hillmt_mj.studies.replication.readings import markdown
from hillmt_mj.sweeps import csvtext, execute, notice, parts, sweep, timestep
from hillmt_mj.sweeps.folder import read_table

#: The second reading: 10 ms samples on a grid that holds t = 0 and the excitation onset.
SECOND_S = 0.010
#: The readings tried beside it, (interval, offset) in s: 5, 10, 12 and 20 ms, each on the
#: aligned grid and on one offset by half an interval (which misses the onset).
READINGS = tuple((d, off) for d in (0.005, 0.010, 0.012, 0.020) for off in (0.0, d / 2))
#: The 10 ms reading's table beside the faithful ones (`SweepFolder.table`): sweep_mujoco_10ms.csv.
SECOND_TABLE = "mujoco_10ms"
#: The claims under every reading, a row per claim.
READINGS_CSV = "sampling_readings.csv"


def label(interval_s: float, offset_s: float) -> str:
    """A reading's name in the report: '10 ms', or '10 ms, offset 5 ms'."""
    name = f"{interval_s * 1e3:g} ms"
    return name if offset_s == 0.0 else f"{name}, offset {offset_s * 1e3:g} ms"


def reading_tables(
    jobs: list[sweep.Job],
    timestep_s: float | timestep.Steps,
    *,
    model_path: str | None = None,
    read: dict | None = None,
    progress: bool = False,
) -> dict[tuple[float, float], pd.DataFrame]:
    """Each reading's table of the jobs' runs on the engine, each run simulated once.

    The tables have a sweep table's columns (with `sample_interval_s`) and
    the values their CSV form holds, so that the claims read them as they
    read the faithful tables.

    Args:
        jobs: the study's jobs, in table order.
        timestep_s: the engine's step (s), or a step per stiffness.
        read: run -> {reading: metrics' dict} taken already from the sweep's
            own runs (`execute.Outcome.readings`); the jobs it lacks are
            stepped here, in batches of one step each.
        progress: a bar on stderr over the runs stepped here.

    Raises:
        One of `integrate.FAILURES`: a run failed (the paper's runs do not).
    """
    read = dict(read or {})
    step = execute.step_of(timestep_s)
    missing = [j for j in jobs if j.run not in read]
    with notice.bar(
        total=len(missing), desc="10 ms reading", unit="run", progress=progress and bool(missing)
    ) as bar:
        for batch in execute.batches(missing, execute.DEFAULT_BATCH_SIZE, timestep_s):
            states = integrate.simulate(
                [j.params for j in batch],
                integrator="mujoco",
                timestep_s=step(batch[0].params),
                model_path=model_path,
            )
            for job, s in zip(batch, states, strict=True):
                trace = derive(s)
                residual = {energy.ENERGY: energy.residual_1(trace)}  # the run's, every reading's
                read[job.run] = {r: read_at(trace, *r).as_dict() | residual for r in READINGS}
            bar.update(len(batch))
    rows: dict[tuple[float, float], list[dict]] = {r: [] for r in READINGS}
    for job in jobs:
        inputs = {c: getattr(job.params, c) for c in sweep.INPUT_COLUMNS}
        head = {"run": job.run, "set": job.set, "base_run": job.base_run, **inputs}
        for interval, offset in READINGS:
            rows[(interval, offset)].append(
                {
                    **head,
                    "sample_interval_s": interval,
                    "engine": "mujoco",
                    "timestep_s": step(job.params),
                    "status": sweep.STATUS_OK,
                    "error": "",
                    **read[job.run][(interval, offset)],
                }
            )
    # The columns of a sweep that sets the interval (any value away from 0 gives the same).
    first = jobs[0]
    first = dataclasses.replace(first, params=first.params.replace(sample_interval_s=SECOND_S))
    order = sweep.columns([first])
    # Each as its CSV reads back: the claims score every reading as they score the saved tables
    # (a recoil at 240 ms is 0.24 - 0.1 = 0.13999999999999999 s before the round trip, 0.14 after).
    tables = {r: sweep.PowerChanges()(pd.DataFrame(v))[list(order)] for r, v in rows.items()}
    return {r: read_table(io.StringIO(table_csv(t))) for r, t in tables.items()}


def read_readings(source) -> pd.DataFrame:
    """READINGS_CSV read back: every cell the text the report shows (a path or file-like object)."""
    return read_table(source, dtype=str)


def table_csv(table: pd.DataFrame) -> str:
    """A reading's table as its CSV text, with the sweep tables' float format."""
    return csvtext.float_frame_csv(table, float_format=parts.FLOAT_FORMAT)


def score(table: pd.DataFrame) -> list[tuple[str, bool]]:
    """Each claim's value (as REPLICATION.md shows it) and verdict, read from one table, in CLAIMS order."""
    out = []
    for c in report.CLAIMS:
        value = c.compute(table)
        ok, _ = report._verdict(c.paper, value, half_digit=report._half_digit(c), scale=c.scale)
        out.append((report._fmt(value, c), bool(ok)))
    return out


def claims_by_reading(
    faithful: pd.DataFrame, tables: dict[tuple[float, float], pd.DataFrame]
) -> pd.DataFrame:
    """A row per claim: its value and verdict at every step, then under each reading of `tables`."""
    frame = pd.DataFrame({"claim": [c.claim for c in report.CLAIMS]})
    for name, table in [("every step", faithful)] + [(label(*r), t) for r, t in tables.items()]:
        scored = score(table)
        frame[name] = [v for v, _ in scored]
        frame[f"{name}: verdict"] = ["reproduced" if ok else "not reproduced" for _, ok in scored]
    return frame


# -- the report ----------------------------------------------------------------------

#: The claims the specificity table shows, by the column it gives each.
SHOWN = {
    "lowest-power run (mW)": "MT power of the paper's lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1)",
    "lowest run": "Where the lowest MT power occurs",
    "largest amplification": "Largest amplification",
    "recoil, amplifying (ms)": "Recoil onset of amplifying runs (80 to 100 ms)",
    "recoil, attenuating (ms)": "Recoil onset of attenuating runs (later than ~140 ms)",
    "highest-load run (mW)": "Highest-load run (30 g, beta 2.5, EMA 0.025): MT power",
    "largest at 3 g, EMA 0.1 (mW)": "Largest MT power at 3 g, EMA 0.1",
}
#: The same claims' paper values, as the report shows them.
PAPER_ROW = {
    "lowest-power run (mW)": "25",
    "lowest run": "0.3 g, beta 0.00025, EMA 0.1",
    "largest amplification": "1.19",
    "recoil, amplifying (ms)": "80 to 100",
    "recoil, attenuating (ms)": ">= 140",
    "highest-load run (mW)": "32",
    "largest at 3 g, EMA 0.1 (mW)": "148",
}


def _verdicts(readings: pd.DataFrame, name: str) -> pd.Series:
    return readings[f"{name}: verdict"].astype(str) == "reproduced"


def specificity(readings: pd.DataFrame) -> pd.DataFrame:
    """The claims under each reading: how many hold, and the values that tell the readings apart.

    Args:
        readings: `claims_by_reading`'s frame (or READINGS_CSV read back).
    """
    names = [c.removesuffix(": verdict") for c in readings.columns if c.endswith(": verdict")]
    by_claim = readings.set_index("claim")
    rows = [{"reading": "paper", "claims reproduced": "", **PAPER_ROW}]
    for name in names:
        held = int(_verdicts(readings, name).sum())
        row = {"reading": name, "claims reproduced": f"{held} of {len(readings)}"}
        row |= {col: by_claim.loc[claim, name] for col, claim in SHOWN.items()}
        rows.append(row)
    return pd.DataFrame(rows)


def changed(readings: pd.DataFrame, second: str) -> tuple[list[str], list[str], list[str]]:
    """The claims the second reading gains, those it loses, and those neither reading reproduces."""
    first, other = _verdicts(readings, "every step"), _verdicts(readings, second)
    claims = readings["claim"].astype(str)
    return list(claims[~first & other]), list(claims[first & ~other]), list(claims[~first & ~other])


def section(readings: pd.DataFrame) -> list[str]:
    """The markdown lines of REPLICATION.md's section on the 10 ms reading.

    Args:
        readings: `claims_by_reading`'s frame (or READINGS_CSV read back).
    """
    second = label(SECOND_S, 0.0)
    gained, lost, neither = changed(readings, second)
    by_claim = readings.set_index("claim")
    n_first, n_second = (int(_verdicts(readings, n).sum()) for n in ("every step", second))
    names = [c.removesuffix(": verdict") for c in readings.columns if c.endswith(": verdict")][1:]
    # A reading tells the paper's apart where it reproduces every claim the 10 ms reading does.
    held = {n: set(readings.claim[_verdicts(readings, n)]) for n in names}
    missed = {n: sorted(held[second] - held[n]) for n in names if n != second}
    telling = [second] + [n for n, m in missed.items() if not m]
    nearest = min(missed, key=lambda n: (len(missed[n]), names.index(n)))

    def moves(claims):
        values = by_claim[["every step", second]]
        return "; ".join(f"{c} ({values.loc[c].iloc[0]} -> {values.loc[c].iloc[1]})" for c in claims)

    return [
        "## The 10 ms reading",
        "",
        "A second reading of the same engine runs: a documented hypothesis about how the paper",
        "measured, never a change to the model, whose answer stays the faithful reading above. Every",
        "metric is read from the traces sampled every 10 ms on t = 0, 10 ms, 20 ms, ..., a grid that",
        "holds the excitation onset (`hillmt simulate --sample-interval-s 0.01`, or `sample_interval_s`",
        "in a grid file); velocities and powers are the states' own at the samples, not differences",
        "between them. The evidence for it is in the paper's text: Fig. 2's caption says velocities",
        "were differentiated from displacement traces, so its results came from logged traces; and",
        "every time it quotes is a multiple of 10 ms ('between 0.18 and 0.2 s', '~140 ms', '~100 ms').",
        "",
        f"Read from 10 ms samples, {n_second} of {len(readings)} claims are reproduced"
        f" ({n_first} at every step).",
        f"It reproduces, besides every claim the faithful reading does{' but those below' if lost else ''}: "
        + (moves(gained) or "none")
        + ".",
        *([f"It loses: {moves(lost)}.", ""] if lost else [""]),
        "The true peak of a short burst of power falls between samples, so a sampled peak is lower;",
        "recoil times become multiples of the interval. The readings are specific, not fitted: the same",
        "runs read at 5, 10, 12 and 20 ms, on the aligned grid and on one offset by half an interval",
        "(which misses the onset):",
        "",
        markdown(specificity(readings)),
        "",
        (
            f"Of the {len(names)} readings, only aligned 10 ms reproduces all {n_second} of its claims"
            if len(telling) == 1
            else f"{' and '.join(telling[1:])} also reproduce every claim the 10 ms reading does"
        )
        + f"; the nearest other, {nearest} ({len(held[nearest])} of {len(readings)}), misses "
        + "; ".join(missed[nearest])
        + f". The full table of every claim under every reading is {READINGS_CSV}.",
        "",
        "Neither reading explains: " + "; ".join(neither) + ". The explanations above hold for both;"
        " no sampling of the traces reconciles the lowest-power run's stored energy with its power"
        " (the next section).",
        "",
    ]
