"""`hillmt phasemap`: amplification over a dense log-mass x log-beta grid, per EMA.

A phase map is a sweep (`sweep.grid_jobs`, `execute.run_sweep`: the automatic
timestep and its cache, parts, resume, progress) over a dense grid spanning
the paper's ranges (mass 0.3-30 g, beta 2.5e-4-2.5 kg/m, section 2.2), plus
an inertial-only row per mass and EMA at a vanishing drag. From the saved
table alone it draws one figure per EMA (`hillmt_mj.analysis.phasemap`) and
writes PHASEMAP.md: the test of the paper's inertial/drag >= ~1.5 claim over
the whole map, and the largest amplification of a purely inertial load set
against the ~1.4 the paper cites from Galantis & Woledge (2003).
"""

from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np
import pandas as pd

from hillmt_mj.analysis import common
from hillmt_mj.analysis import phasemap as figure
from hillmt_mj.params import PAPER_BETAS_KG_PER_M, PAPER_EMAS, PAPER_MASSES_KG, Params
from hillmt_mj.studies import generated
from hillmt_mj.sweeps import execute, sweep
from hillmt_mj.sweeps.folder import SweepFolder

#: Points per axis (log-mass and log-beta) of each EMA's map by default.
DEFAULT_RESOLUTION = 60
#: The fewest points per axis a map can have (a contour needs two).
MIN_RESOLUTION = 2
#: The paper's grid span (section 2.2): mass (kg) and beta (kg/m).
MASS_RANGE_KG = (min(PAPER_MASSES_KG), max(PAPER_MASSES_KG))
BETA_RANGE_KG_PER_M = (min(PAPER_BETAS_KG_PER_M), max(PAPER_BETAS_KG_PER_M))
#: The drag multiplier of the inertial-only runs (kg/m): Params needs beta > 0,
#: and at 1e-9 kg/m the drag is below a nanonewton at the loads' speeds.
INERTIAL_ONLY_BETA_KG_PER_M = 1e-9
#: The `set` of the map's runs and of the inertial-only runs in the table.
MAP_SET = "grid"
INERTIAL_SET = "inertial_only"
#: The paper's threshold (abstract, sections 4.3 and 5): amplification needs
#: peak inertial / peak drag force >= ~1.5.
PAPER_RATIO_THRESHOLD = 1.5
#: The paper's quotes of the claim, verbatim.
PAPER_CLAIM_QUOTES = (
    "Power amplification emerged when: ... (3), peak inertial-drag force ratio ≥ ∼1.5. (abstract)",
    "Current simulations suggest that power amplification only occurs if the ratio of inertial force"
    " to drag force exceeds 1.5. (section 4.3)",
)
#: The amplification the paper cites for purely inertial loads (section 4.1).
GALANTIS_WOLEDGE_AMPLIFICATION = 1.4
GALANTIS_WOLEDGE_QUOTE = (
    "we found only a modest maximum power amplification of 1.19 compared to a higher value of ∼1.4"
    " for comparable limbs against purely inertial loads (Galantis and Woledge, 2003). (section 4.1)"
)
REPORT = "PHASEMAP.md"


def grid_values(*, resolution: int = DEFAULT_RESOLUTION, emas=PAPER_EMAS) -> dict[str, list[float]]:
    """The map's grid: log-spaced mass and beta over the paper's span, and the EMAs.

    Raises:
        ValueError: resolution below MIN_RESOLUTION, or no EMA.
    """
    if not isinstance(resolution, int) or resolution < MIN_RESOLUTION:
        raise ValueError(f"resolution must be a whole number >= {MIN_RESOLUTION}, got {resolution!r}")
    if not emas:
        raise ValueError("at least one EMA is needed")
    return {
        "mass_kg": [float(v) for v in np.geomspace(*MASS_RANGE_KG, resolution)],
        "beta_kg_per_m": [float(v) for v in np.geomspace(*BETA_RANGE_KG_PER_M, resolution)],
        "ema": [float(e) for e in emas],
    }


def sweep_grid(*, resolution: int = DEFAULT_RESOLUTION, emas=PAPER_EMAS) -> dict:
    """The grid metadata.json records for the map: `grid_values` and the inertial-only runs' beta."""
    return {
        **grid_values(resolution=resolution, emas=emas),
        "inertial_only_beta_kg_per_m": INERTIAL_ONLY_BETA_KG_PER_M,
    }


def jobs(values: dict[str, list[float]], *, base: Params | None = None) -> list[sweep.Job]:
    """The map's grid runs, then one inertial-only run per mass and EMA.

    Raises:
        ValueError: a point is not a valid condition (an EMA outside (0, 1]).
    """
    out = sweep.grid_jobs(values, base=base)
    base = base or Params()
    for mass in values["mass_kg"]:
        for ema in values["ema"]:
            i = len(out)
            params = base.replace(mass_kg=mass, beta_kg_per_m=INERTIAL_ONLY_BETA_KG_PER_M, ema=ema)
            out.append(sweep.Job(i, INERTIAL_SET, i, params))
    return out


def run(
    out_dir: str | pathlib.Path,
    *,
    resolution: int = DEFAULT_RESOLUTION,
    emas=PAPER_EMAS,
    engine_name: str = "mujoco",
    timestep_s: float | str = "auto",
    command: list[str] | None = None,
    n_jobs: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    batch_size: int | None = None,
    progress: bool = True,
    model_path: str | None = None,
    workers: str = execute.DEFAULT_WORKERS,
) -> execute.Outcome:
    """Run the map's sweep into out_dir, then draw its figures and write PHASEMAP.md from the table.

    Raises:
        ValueError: a bad resolution or EMA.
        execute.ResumeError: as `execute.run_sweep`; the command holds out_dir's lock.
    """
    values = grid_values(resolution=resolution, emas=emas)
    todo = jobs(values)
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    grid = sweep_grid(resolution=resolution, emas=emas)
    outcome = execute.run_sweep(
        todo,
        out,
        engine_name=engine_name,
        timestep_s=timestep_s,
        grid=grid,
        command=command or ["hillmt", "phasemap", "--out", str(out)],
        n_jobs=n_jobs,
        workers=workers,
        scheduler=scheduler,
        resume=resume,
        progress=progress,
        model_path=model_path,
        batch_size=batch_size,
    )
    figures = draw_figures(out, engine_name=engine_name, progress=progress)
    folder = SweepFolder(out)
    table = folder.read_table(engine_name)
    text = report(table, engine=engine_name, figures=[pathlib.Path(p).name for p in figures])
    folder.write(REPORT, text)
    return outcome


def draw_figures(out: pathlib.Path, *, engine_name: str, progress: bool = False) -> list[str]:
    """The study's figures, one phase map per EMA, drawn from the table in `out` and saved there.

    progress: a bar on stderr, a figure at a time.

    Returns:
        The paths written (PNG and PDF), in EMA order, largest first.
    """
    from hillmt_mj.sweeps import notice

    table = common.load_sweep(out, engine_name)
    paths = []
    emas = figure.emas(table, map_set=MAP_SET)
    with notice.bar(total=len(emas), desc="figures", unit="figure", progress=progress) as bar:
        for ema in emas:
            fig = figure.draw(
                table, ema=ema, map_set=MAP_SET, ratio_threshold=PAPER_RATIO_THRESHOLD, engine=engine_name
            )
            paths += common.save_figure(fig, out, figure.name(ema), engine_name)  # and closes it
            bar.update(1)
    return paths


# ---------------------------------------------------------------------------------------------
# What the table says.


@dataclasses.dataclass(frozen=True, kw_only=True)
class Point:
    """One run of the table: where it is and what it gave (SI)."""

    mass_kg: float
    beta_kg_per_m: float
    ema: float
    amplification: float
    inertial_drag_ratio: float

    def where(self) -> str:
        return (
            f"m = {self.mass_kg * 1e3:.4g} g, β = {self.beta_kg_per_m:.4g} kg/m, EMA = {self.ema:g}"
            f" (amplification {self.amplification:.4f}, inertial/drag {self.inertial_drag_ratio:.4g})"
        )


@dataclasses.dataclass(frozen=True, kw_only=True)
class ClaimCheck:
    """The paper's inertial/drag >= threshold claim, over the map's successful runs.

    Attributes:
        runs: map runs; failed: those that failed (not checked).
        amplifying: successful runs classified amplifying.
        violations: amplifying runs whose inertial/drag ratio is below the threshold.
        smallest: the amplifying run with the smallest ratio (None when none amplifies).
        per_ema: EMA -> (amplifying, violations).
        above_not_amplifying: successful runs at or above the threshold that do not amplify.
    """

    threshold: float
    runs: int
    failed: int
    amplifying: int
    violations: tuple[Point, ...]
    smallest: Point | None
    per_ema: dict
    above_not_amplifying: int

    @property
    def holds(self) -> bool:
        return not self.violations


def _points(rows: pd.DataFrame) -> list[Point]:
    return [
        Point(
            mass_kg=float(r.mass_kg),
            beta_kg_per_m=float(r.beta_kg_per_m),
            ema=float(r.ema),
            amplification=float(r.amplification),
            inertial_drag_ratio=float(r.inertial_drag_ratio),
        )
        for r in rows.itertuples()
    ]


def check_claim(table: pd.DataFrame, *, threshold: float = PAPER_RATIO_THRESHOLD) -> ClaimCheck:
    """Test "amplification needs inertial/drag >= threshold" on the map's rows of a sweep table."""
    rows = table[table["set"] == MAP_SET]
    ok = sweep.ok_rows(rows)
    amplifying = ok[ok["classification"] == "amplifying"]
    ratio = amplifying["inertial_drag_ratio"].astype(float)
    violations = tuple(sorted(_points(amplifying[ratio < threshold]), key=lambda p: p.inertial_drag_ratio))
    smallest = _points(amplifying.loc[[ratio.idxmin()]])[0] if len(amplifying) else None
    per_ema = {}
    for ema in sorted(rows["ema"].astype(float).unique(), reverse=True):
        at = amplifying[np.isclose(amplifying["ema"].astype(float), ema, rtol=1e-9)]
        per_ema[float(ema)] = (len(at), int((at["inertial_drag_ratio"].astype(float) < threshold).sum()))
    above = ok[ok["inertial_drag_ratio"].astype(float) >= threshold]
    return ClaimCheck(
        threshold=threshold,
        runs=len(rows),
        failed=len(rows) - len(ok),
        amplifying=len(amplifying),
        violations=violations,
        smallest=smallest,
        per_ema=per_ema,
        above_not_amplifying=int((above["classification"] != "amplifying").sum()),
    )


@dataclasses.dataclass(frozen=True, kw_only=True)
class InertialOnly:
    """The largest amplification of the inertial-only runs.

    Attributes:
        runs, failed: inertial-only runs, and those that failed.
        best: the run of largest amplification (None when none succeeded).
        at_edge: the best run's m/EMA² (the mass the muscle sees, kg: without drag the
            dynamics depend on nothing else) is the smallest or largest searched, so the
            maximum may lie outside the range searched.
        span_kg: the smallest and largest m/EMA² searched (kg).
        per_ema: EMA -> its best Point.
    """

    beta_kg_per_m: float
    runs: int
    failed: int
    best: Point | None
    at_edge: bool
    span_kg: tuple[float, float]
    per_ema: dict


def inertial_only(table: pd.DataFrame) -> InertialOnly:
    """The inertial-only rows' largest amplification, overall and per EMA."""
    rows = table[table["set"] == INERTIAL_SET]
    ok = sweep.ok_rows(rows)
    per_ema = {}
    for ema in sorted(ok["ema"].astype(float).unique(), reverse=True):
        at = ok[np.isclose(ok["ema"].astype(float), ema, rtol=1e-9)]
        per_ema[float(ema)] = _points(at.loc[[at["amplification"].astype(float).idxmax()]])[0]
    best = max(per_ema.values(), key=lambda p: p.amplification) if per_ema else None
    seen = (ok["mass_kg"].astype(float) / ok["ema"].astype(float) ** 2).to_numpy()
    span = (float(seen.min()), float(seen.max())) if len(seen) else (math.nan, math.nan)
    edge = best is not None and any(math.isclose(best.mass_kg / best.ema**2, m, rel_tol=1e-9) for m in span)
    return InertialOnly(
        beta_kg_per_m=float(rows["beta_kg_per_m"].iloc[0]) if len(rows) else INERTIAL_ONLY_BETA_KG_PER_M,
        runs=len(rows),
        failed=len(rows) - len(ok),
        best=best,
        at_edge=edge,
        span_kg=span,
        per_ema=per_ema,
    )


#: Violations listed in PHASEMAP.md; the rest are counted.
LISTED = 10


def report(table: pd.DataFrame, *, engine: str, figures: list[str]) -> str:
    """PHASEMAP.md's text, computed from a phase-map sweep table alone."""
    rows = table[table["set"] == MAP_SET]
    masses = np.sort(rows["mass_kg"].astype(float).unique())
    betas = np.sort(rows["beta_kg_per_m"].astype(float).unique())
    emas = sorted(rows["ema"].astype(float).unique(), reverse=True)
    steps = sorted(table["timestep_s"].astype(float).unique())
    claim = check_claim(table)
    inert = inertial_only(table)
    lines = [
        generated.header("phasemap", "docs/extensions/phasemap"),
        "",
        "# Phase maps: amplification over mass x β, the inertial/drag claim, inertial-only loads",
        "",
        "Generated by `hillmt phasemap` from the table beside it; every number below is computed from"
        " that table.",
        "",
        f"- Engine: {engine}; timestep {', '.join(f'{s:g}' for s in steps)} s.",
        f"- Grid per EMA: {len(masses)} masses x {len(betas)} β, log-spaced over the paper's span"
        f" (section 2.2): mass {masses.min() * 1e3:g}-{masses.max() * 1e3:g} g,"
        f" β {betas.min():g}-{betas.max():g} kg/m; EMA {', '.join(f'{e:g}' for e in emas)}.",
        f"- Runs: {claim.runs} on the maps ({claim.failed} failed), {inert.runs} inertial-only"
        f" ({inert.failed} failed).",
        f"- Figures: {', '.join(f'`{f}`' for f in figures)}." if figures else "- Figures: none.",
        "",
        "## Does amplification need inertial/drag ≥ ~1.5?",
        "",
        "The paper says:",
        "",
        *[f"> {q}" for q in PAPER_CLAIM_QUOTES],
        "",
        "The ratio is the model's `inertial_drag_ratio`: peak |m a| over peak β v² at the load.",
        "",
        "| EMA | amplifying runs | of them with ratio < 1.5 |",
        "|---|---|---|",
        *[f"| {ema:g} | {n} | {v} |" for ema, (n, v) in claim.per_ema.items()],
        f"| all | {claim.amplifying} | {len(claim.violations)} |",
        "",
    ]
    if claim.amplifying == 0:
        lines.append("No run of the maps amplifies, so the claim is not tested here.")
    elif claim.holds:
        lines.append(
            f"**It holds** over the whole map: every one of the {claim.amplifying} amplifying runs has"
            f" inertial/drag ≥ {claim.threshold:g}. The smallest ratio among them is"
            f" {claim.smallest.inertial_drag_ratio:.4g}, at {claim.smallest.where()}."
        )
    else:
        lines.append(
            f"**It fails** at {len(claim.violations)} of the {claim.amplifying} amplifying runs, whose"
            f" inertial/drag is below {claim.threshold:g}. The smallest ratio among amplifying runs is"
            f" {claim.smallest.inertial_drag_ratio:.4g}, at {claim.smallest.where()}. The failures,"
            " smallest ratio first:"
        )
        lines.append("")
        lines += [f"- {p.where()}" for p in claim.violations[:LISTED]]
        if len(claim.violations) > LISTED:
            lines.append(f"- ... and {len(claim.violations) - LISTED} more.")
        strongest = max(claim.violations, key=lambda p: p.amplification)
        lines += [
            "",
            f"The largest amplification among the failures is {strongest.amplification:.4f}, at"
            f" {strongest.where()}.",
        ]
    lines += [
        "",
        f"The threshold is necessary at most, not sufficient: {claim.above_not_amplifying} successful map"
        f" runs have inertial/drag ≥ {claim.threshold:g} and do not amplify.",
        "",
        "## Inertial-only loads against Galantis & Woledge (2003)",
        "",
        "The paper says:",
        "",
        f"> {GALANTIS_WOLEDGE_QUOTE}",
        "",
        f"β = 0 is refused by the model (Params needs β > 0), so the inertial-only runs use"
        f" β = {inert.beta_kg_per_m:g} kg/m: a vanishing drag. They span the maps' masses at each EMA.",
        "",
    ]
    if inert.best is None:
        lines.append("No inertial-only run succeeded.")
    else:
        lines += [
            "| EMA | largest amplification | at mass (g) | m/EMA² there (kg) | inertial/drag there |",
            "|---|---|---|---|---|",
            *[
                f"| {ema:g} | {p.amplification:.4f} | {p.mass_kg * 1e3:.4g} | {p.mass_kg / ema**2:.4g}"
                f" | {p.inertial_drag_ratio:.3g} |"
                for ema, p in inert.per_ema.items()
            ],
            "",
            f"The largest amplification with a purely inertial load is **{inert.best.amplification:.4f}**,"
            f" at m = {inert.best.mass_kg * 1e3:.4g} g, EMA = {inert.best.ema:g} (the muscle sees the mass"
            f" m/EMA² = {inert.best.mass_kg / inert.best.ema**2:.4g} kg), against the ~"
            f"{GALANTIS_WOLEDGE_AMPLIFICATION:g} the paper cites:"
            f" {_compare(inert.best.amplification, GALANTIS_WOLEDGE_AMPLIFICATION)}.",
            "",
            "Without drag the dynamics depend on mass and EMA only through m/EMA², the mass the muscle"
            f" sees; the runs span m/EMA² = {inert.span_kg[0]:.4g}-{inert.span_kg[1]:.4g} kg, and the"
            " maximum "
            + (
                "sits at an end of that span, so the model's maximum may lie beyond it."
                if inert.at_edge
                else "lies inside that span."
            ),
            "",
            *_drag_share(table, inert.best),
            "The paper's model extends Galantis & Woledge's by time-dependent activation-deactivation"
            " and fluid effects (section 4.4), so the comparison is of magnitude, not a replication.",
        ]
    lines += [
        "",
        "What time-varying EMA (dynamic gearing) adds to the inertial-only amplification is in"
        " `hillmt extensions` (docs/extensions/EXTENSIONS.md), beside the other extensions.",
        "",
    ]
    return "\n".join(lines)


def _drag_share(table: pd.DataFrame, best: Point) -> list[str]:
    """How much of the gap to Galantis & Woledge's ~1.4 removing the drag closes, in this model."""
    ok = sweep.ok_rows(table[table["set"] == MAP_SET])
    if ok.empty:
        return []
    top = _points(ok.loc[[ok["amplification"].astype(float).idxmax()]])[0]
    gap = GALANTIS_WOLEDGE_AMPLIFICATION - top.amplification
    closed = best.amplification - top.amplification
    share = (
        f" ({closed / gap * 100:.0f}% of the gap to {GALANTIS_WOLEDGE_AMPLIFICATION:g})" if gap > 0 else ""
    )
    return [
        f"With drag, the maps' largest amplification is {top.amplification:.4f}, at {top.where()}."
        f" Removing the drag raises it by {closed:.4f}{share}: within this model, fluid loading"
        " (the paper's guess, section 4.1) "
        + (
            "explains little of the difference from ~1.4."
            if gap > 0 and closed / gap < 0.5
            else "is a large part of it."
        ),
        "",
    ]


def _compare(value: float, cited: float) -> str:
    if value < cited:
        return f"{(1 - value / cited) * 100:.1f}% below it"
    return f"{(value / cited - 1) * 100:.1f}% above it"
