"""`hillmt replicate`: the paper's results section from one command.

Runs the paper grid with its sensitivity and stiffness runs on the engine and
on the reference, draws every figure from the saved tables, and writes
REPLICATION.md with a row per quantitative claim.
"""

from __future__ import annotations

import importlib
import importlib.util
import pathlib
import sys

import numpy as np
import pandas as pd

from hillmt_mj import execute, lock, reference, report, sweep, timestep
from hillmt_mj.metrics import AGREEMENT_FLOORS, scaled_error, summarize
from hillmt_mj.params import Params
from hillmt_mj.traces import derive

ANALYSIS_DIR = pathlib.Path(__file__).resolve().parent.parent / "analysis"
FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8")
#: Tolerances at which the reference is re-run to show a difference from the
#: paper is not the solver's.
TOLERANCE_CHECK_RTOLS = (1e-6, 1e-8, 1e-10, 1e-12)


def replicate(
    out_dir: str | pathlib.Path,
    *,
    progress: bool = True,
    command: list[str] | None = None,
    n_jobs: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    batch_size: int | None = None,
) -> int:
    """Write the tables, traces, figures and REPLICATION.md into out_dir.

    The engine's step is chosen automatically (`timestep.choose`) and the
    reference is sampled at the same step, so both tables share a time base.

    Returns:
        How many runs failed, over both integrators.

    Raises:
        lock.FolderInUseError: another process is writing out_dir.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # One writer for the whole folder: both sweeps, the figures and the report.
    with lock.hold(out):
        sweep.provenance()  # before anything in the folder changes
        values = sweep.paper_grid_values()
        jobs = sweep.grid_jobs(values, sensitivity=True, stiffnesses=sweep.OTHER_STIFFNESSES_N_PER_M)
        choice = timestep.choose([j.params for j in jobs])
        failed = 0
        for name in ("mujoco", "reference"):
            outcome = execute.run_sweep(
                jobs,
                out,
                engine_name=name,
                timestep_s=choice,
                grid=values,
                command=command or ["hillmt", "replicate", "--out", str(out)],
                n_jobs=n_jobs,
                scheduler=scheduler,
                resume=resume,
                progress=progress,
                batch_size=batch_size,
            )
            failed += outcome.failed
        figures = draw_figures(out, out / "figures")
        saved = {name: read_table(out / f"sweep_{name}.csv") for name in ("mujoco", "reference")}
        (out / "REPLICATION.md").write_text(render(saved["mujoco"], saved["reference"], figures))
    return failed


def read_table(path: str | pathlib.Path) -> pd.DataFrame:
    """Read a sweep table back, with empty cells as NaN and strings kept."""
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def draw_figures(tables_dir: pathlib.Path, figures_dir: pathlib.Path) -> list[str]:
    """Run every analysis/figN.py's make() on the saved tables."""
    figures_dir.mkdir(parents=True, exist_ok=True)
    _import_analysis()
    written = []
    for name in FIGURES:
        written += importlib.import_module(f"analysis.{name}").make(tables_dir, figures_dir)
    return written


def _import_analysis() -> None:
    """Make the repository's analysis/ scripts importable as the package `analysis`."""
    if "analysis" in sys.modules:
        return
    spec = importlib.util.spec_from_file_location(
        "analysis", ANALYSIS_DIR / "__init__.py", submodule_search_locations=[str(ANALYSIS_DIR)]
    )
    package = importlib.util.module_from_spec(spec)
    sys.modules["analysis"] = package
    spec.loader.exec_module(package)


def tolerance_evidence(params: Params) -> pd.DataFrame:
    """Peak MT power of one run by the reference at several tolerances."""
    rows = []
    for rtol in TOLERANCE_CHECK_RTOLS:
        atol = tuple(a * rtol / reference.DEFAULT_RTOL for a in reference.DEFAULT_ATOL)
        m = summarize(derive(reference.simulate(params, rtol=rtol, atol=atol)))
        rows.append({"rtol": rtol, "peak_mt_power_mW": 1e3 * m.peak_mt_power_W})
    return pd.DataFrame(rows)


def _agreement(e: pd.DataFrame, r: pd.DataFrame) -> pd.DataFrame:
    ok = (e.status == "ok") & (r.status == "ok")
    rows = []
    for n, floor in AGREEMENT_FLOORS.items():
        pairs = list(zip(e.loc[ok, n], r.loc[ok, n], strict=True))
        rel = max(abs(a - b) / abs(b) for a, b in pairs)
        scaled = max(scaled_error(a, b, floor) for a, b in pairs)
        rows.append(
            {
                "metric": n,
                "max relative difference": f"{rel:.2e}",
                "max error / tolerance (<= 1 passes)": f"{scaled:.2f}",
            }
        )
    same = (e.loc[ok, "classification"] == r.loc[ok, "classification"]).all()
    rows.append(
        {
            "metric": "classification",
            "max relative difference": "identical" if same else "differs",
            "max error / tolerance (<= 1 passes)": "",
        }
    )
    return pd.DataFrame(rows)


def _stiffness_effects(t: pd.DataFrame) -> pd.DataFrame:
    """Change of peak MT power with k over the grid: of its largest value, and per point."""
    grid = t[(t["set"] == "grid") & (t.status == "ok")].set_index("run").peak_mt_power_W
    rows = []
    for k in sweep.OTHER_STIFFNESSES_N_PER_M:
        s = t[(t["set"] == "stiffness") & np.isclose(t.stiffness_N_per_m, k) & (t.status == "ok")]
        per_point = 100.0 * (s.peak_mt_power_W.to_numpy() / grid.reindex(s.base_run).to_numpy() - 1.0)
        rows.append(
            {
                "k (N/m)": f"{k:g}",
                "largest peak MT power (%)": f"{100.0 * (s.peak_mt_power_W.max() / grid.max() - 1.0):+.2f}",
                "median over the 45 points (%)": f"{np.median(per_point):+.2f}",
                "range over the 45 points (%)": f"{per_point.min():+.1f} to {per_point.max():+.1f}",
            }
        )
    return pd.DataFrame(rows)


def _claims_gap(claims: pd.DataFrame) -> float:
    """Largest engine-reference difference over the numeric claims (%)."""
    gaps = []
    for e, r in zip(claims["engine_value"], claims["reference_value"], strict=True):
        for a, b in zip(np.atleast_1d(e), np.atleast_1d(r), strict=True):
            if isinstance(a, float) and np.isfinite(a) and b:
                gaps.append(abs(100.0 * (a / b - 1.0)))
    return max(gaps)


def _markdown(frame: pd.DataFrame) -> str:
    cols = list(frame.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in frame.iterrows():
        lines.append("| " + " | ".join(str(row[c]) for c in cols) + " |")
    return "\n".join(lines)


def render(engine_table: pd.DataFrame, reference_table: pd.DataFrame, figures: list[str]) -> str:
    """The text of REPLICATION.md."""
    claims = report.evaluate(engine_table, reference_table)
    claims["verdict"] = np.where(claims["reproduced"], "reproduced", "not reproduced")
    shown = claims[
        ["claim", "section", "unit", "paper", "engine", "reference", "engine - reference", "verdict", "how"]
    ]
    n_ok = int(claims["reproduced"].sum())
    lowest = Params(mass_kg=0.3e-3, beta_kg_per_m=2.5e-4, ema=0.1)
    evidence = tolerance_evidence(lowest)
    spread = evidence.peak_mt_power_mW.max() - evidence.peak_mt_power_mW.min()
    pngs = [pathlib.Path(f) for f in figures if f.endswith(".png")]
    n_runs = len(engine_table)
    dt = float(engine_table["timestep_s"].iloc[0])
    return "\n".join(
        [
            "# Replication of Richards & Sawicki (2012)",
            "",
            "Generated by `hillmt replicate`; every number below is computed from the sweep tables beside",
            f"this file ({n_runs} runs per integrator: the 45-point grid, its 135 sensitivity runs and",
            f"the grid at k = 1667, 2500 and 5000 N/m), by the MuJoCo engine (RK4, dt = {dt:g} s, the",
            "largest step accurate on the grid's corners: metadata.json) and by the scipy reference",
            f"({reference.DEFAULT_METHOD}, rtol = {reference.DEFAULT_RTOL:g}, sampled at the same times).",
            "A claim is reproduced when the engine's value is within 5% of the paper's (a count or a",
            "place: equal; a range: inside it, with 5% slack).",
            "",
            f"**{n_ok} of {len(claims)} claims reproduced.**",
            "",
            "## Claims",
            "",
            _markdown(shown),
            "",
            "## Why some claims are not reproduced",
            "",
            f"The engine and the reference differ by at most {_claims_gap(claims):.2g}% on any numeric claim",
            "(column 'engine - reference'), so a difference from the paper is the model's as written in",
            "section 2.1, not either integrator's. The reference does not move with its tolerance: the",
            "lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1) at four tolerances gives peak MT powers",
            f"within {spread:.2g} mW of each other:",
            "",
            _markdown(evidence.assign(peak_mt_power_mW=evidence.peak_mt_power_mW.map(lambda v: f"{v:.5f}"))),
            "",
            "The stiffness claim (section 4.4: ~1% smaller peak powers at k = 1667, 2500 and 5000 N/m)",
            "is not reproduced for the largest power of the grid; over the grid's points the change of",
            "peak MT power spreads as follows (engine):",
            "",
            _markdown(_stiffness_effects(engine_table)),
            "",
            "Where the paper's numbers and ours part, possible causes (not verified) are details the",
            "paper does not state: how Simulink sampled and differentiated its traces (its Fig. 2 notes",
            "velocities were differentiated from displacements), its solver settings, and the paper's",
            "rounding of beta to orders of magnitude in its text. The model was not tuned to close any gap.",
            "",
            "## Engine against reference over all runs",
            "",
            _markdown(_agreement(engine_table, reference_table)),
            "",
            "## Figures",
            "",
            *[f"![{p.stem}](figures/{p.name})" for p in pngs],
            "",
        ]
    )
