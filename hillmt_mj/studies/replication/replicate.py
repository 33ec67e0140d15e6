"""`hillmt replicate`: the paper's results section from one command.

Runs the paper grid with its sensitivity and stiffness runs on the engine and
on the reference, draws every figure from the saved tables, and writes
REPLICATION.md with a row per quantitative claim.
"""

from __future__ import annotations

import concurrent.futures
import importlib
import pathlib

import numpy as np
import pandas as pd

from hillmt_mj.params import Params
from hillmt_mj.sim import reference
from hillmt_mj.sim.metrics import AGREEMENT_FLOORS, scaled_error, summarize
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies import generated
from hillmt_mj.studies.replication import inconsistency, readings, report, sampling
from hillmt_mj.sweeps import csvtext, execute, notice, pool, provenance, sweep, timestep
from hillmt_mj.sweeps.folder import SweepFolder
from hillmt_mj.sweeps.folder import read_table as read_table  # the old `replicate.read_table`

FIGURES = ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "power_force")
#: The figures drawn while the reference runs, the slowest first (fig4's nine log-scale panels
#: take the longest): all but power_force, which draws the second reading's table.
FIGURES_FIRST = ("fig4", "fig6", "fig8", "fig5", "fig7", "fig2", "fig3")
#: Tolerances at which the reference is re-run to show a difference from the
#: paper is not the solver's.
TOLERANCE_CHECK_RTOLS = (1e-6, 1e-8, 1e-10, 1e-12)
#: claims.csv: a row per claim, under the faithful reading and read from 10 ms samples.
CLAIMS_CSV = "claims.csv"
CLAIMS_CSV_COLUMNS = (
    "claim",
    "section",
    "unit",
    "paper",
    "engine",
    "reference",
    "verdict",
    "engine_10ms",
    "verdict_10ms",
)


def replicate(
    out_dir: str | pathlib.Path,
    *,
    progress: bool = True,
    command: list[str] | None = None,
    n_jobs: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    batch_size: int | None = None,
    workers: str = execute.DEFAULT_WORKERS,
) -> int:
    """Write the tables, traces, figures and REPLICATION.md into out_dir.

    The engine's step is chosen automatically for each SEE stiffness
    (`timestep.choose_by_group`) and the reference is sampled at the same
    step, so both tables share a time base, run by run. The 10 ms reading is
    taken from the engine sweep's own traces (`execute.run_sweep`'s readings).

    Args:
        workers: what runs the engine's batches at n_jobs > 1, "threads" or
            "processes" (`execute.execute`); the same tables either way.
        Others: as for `execute.run_sweep`.

    Returns:
        How many runs failed, over both integrators.

    The command holds out_dir's lock (`cli.checks.in_folder`).
    """
    from hillmt_mj.analysis import common

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # One pool of workers for the choice, both sweeps and the figures, started once and passed to each.
    with pool.shared(n_jobs if scheduler is None else 1) as executor:
        provenance.provenance()  # before anything in the folder changes
        values = sweep.paper_grid_values()
        jobs = sweep.grid_jobs(values, sensitivity=True, stiffnesses=sweep.OTHER_STIFFNESSES_N_PER_M)
        choice = timestep.choose_by_group([j.params for j in jobs], executor=executor, progress=progress)
        options = {
            "timestep_s": choice,
            "grid": values,
            "command": command or ["hillmt", "replicate", "--out", str(out)],
            "n_jobs": n_jobs,
            "scheduler": scheduler,
            "resume": resume,
            "progress": progress,
            "batch_size": batch_size,
            "keep_traces": common.figure_runs(jobs),
            "executor": executor,
            "workers": workers,
        }
        engine = execute.run_sweep(jobs, out, engine_name="mujoco", readings=sampling.READINGS, **options)
        tables = SweepFolder(out)
        # The figures draw from the engine's tables alone: on the shared workers, while the second
        # reading is read here and then the reference's batches queue behind them.
        started = start_figures(out, out / "figures", executor, names=FIGURES_FIRST)
        _second_reading(tables, jobs, choice, engine.readings, progress=progress)
        failed = engine.failed + execute.run_sweep(jobs, out, engine_name="reference", **options).failed
        figures = draw_figures(
            out,
            out / "figures",
            n_jobs=n_jobs if scheduler is None else 1,
            executor=executor,
            progress=progress,
            started=started,
        )
        saved = {name: tables.read_table(name) for name in ("mujoco", "reference", sampling.SECOND_TABLE)}
        second = saved[sampling.SECOND_TABLE]
        tables.write(CLAIMS_CSV, claims_csv(saved["mujoco"], saved["reference"], second))
        text = render(
            saved["mujoco"],
            saved["reference"],
            figures,
            sampled_table=second,
            by_reading=sampling.read_readings(out / sampling.READINGS_CSV),
            power_force=read_table(out / inconsistency.POWER_FORCE_CSV),
        )
        tables.write("REPLICATION.md", text)
    return failed


def _second_reading(
    tables: SweepFolder, jobs: list[sweep.Job], steps: timestep.Steps, read: dict, *, progress: bool = False
) -> None:
    """Write the second reading's tables: the engine's runs, each read under every sampling.

    sweep_mujoco_10ms.csv (the 10 ms reading), READINGS_CSV (every claim under every
    reading) and POWER_FORCE_CSV (the lowest-power run over time constants and masses).
    `read`: the readings the engine sweep took of its own runs; the runs it lacks
    (a resume's kept parts) are stepped again.
    """
    by_run = sampling.reading_tables(jobs, steps, read=read, progress=progress)
    second = sampling.table_csv(by_run[(sampling.SECOND_S, 0.0)])
    tables.write(tables.table(sampling.SECOND_TABLE).name, second)
    by_reading = sampling.claims_by_reading(tables.read_table("mujoco"), by_run)
    tables.write(sampling.READINGS_CSV, by_reading.to_csv(index=False))
    runs = inconsistency.power_force_runs(steps.step_for(inconsistency.LOWEST_RUN))
    tables.write(inconsistency.POWER_FORCE_CSV, csvtext.float_frame_csv(runs, float_format="%.12g"))


def start_figures(
    tables_dir: pathlib.Path,
    figures_dir: pathlib.Path,
    executor: concurrent.futures.Executor | None,
    *,
    names: tuple[str, ...],
) -> dict:
    """Queue figure scripts' make() on `executor` now: name -> future; none without an executor."""
    if executor is None:
        return {}
    figures_dir.mkdir(parents=True, exist_ok=True)
    return {name: executor.submit(_make_figure, name, tables_dir, figures_dir) for name in names}


def draw_figures(
    tables_dir: pathlib.Path,
    figures_dir: pathlib.Path,
    *,
    n_jobs: int = 1,
    executor: concurrent.futures.Executor | None = None,
    progress: bool = False,
    started: dict | None = None,
) -> list[str]:
    """Run every figure script's make() on the saved tables, on n_jobs worker processes.

    The scripts are the repository's analysis/figN.py, which the build maps
    into the package as `hillmt_mj.analysis` (pyproject.toml). Each draws
    from the saved tables alone, so they can be drawn side by side; the
    paths come back in FIGURES order either way. `executor`: the command's
    shared pool, where it has one; `started`: the figures `start_figures`
    queued on it already. `progress`: a bar on stderr, a figure at a time.
    """
    figures_dir.mkdir(parents=True, exist_ok=True)
    started = dict(started or {})
    with notice.bar(total=len(FIGURES), desc="figures", unit="figure", progress=progress) as bar:
        if n_jobs <= 1 and executor is None and not started:
            made = []
            for name in FIGURES:
                made.append(_make_figure(name, tables_dir, figures_dir))
                bar.update(1)
        else:
            with pool.workers(n_jobs, executor) as executor:
                futures = {
                    name: started.get(name) or executor.submit(_make_figure, name, tables_dir, figures_dir)
                    for name in FIGURES
                }
                for _ in concurrent.futures.as_completed(futures.values()):
                    bar.update(1)
                made = [futures[name].result() for name in FIGURES]
    return [path for paths in made for path in paths]


def _make_figure(name: str, tables_dir: pathlib.Path, figures_dir: pathlib.Path) -> list[str]:
    """One figure script's make(): the paths it wrote."""
    return importlib.import_module(f"hillmt_mj.analysis.{name}").make(tables_dir, figures_dir)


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


def _steps_text(table: pd.DataFrame) -> str:
    """The engine's steps by stiffness, as the report gives them: 'dt = 0.00025 s at k = 1250 N/m; ...'."""
    by_step: dict[float, list[float]] = {}
    for k, dt in table[["stiffness_N_per_m", "timestep_s"]].drop_duplicates().itertuples(index=False):
        by_step.setdefault(float(dt), []).append(float(k))

    def names(ks):
        return " and ".join(
            [", ".join(f"{k:g}" for k in ks[:-1]), f"{ks[-1]:g}"] if len(ks) > 1 else [f"{ks[0]:g}"]
        )

    return "dt = " + "; ".join(
        f"{dt:g} s at k = {names(ks)} N/m" for dt, ks in sorted(by_step.items(), reverse=True)
    )


def _claims_gap(claims: pd.DataFrame) -> float:
    """Largest engine-reference difference over the numeric claims (%)."""
    gaps = []
    for e, r in zip(claims["engine_value"], claims["reference_value"], strict=True):
        for a, b in zip(np.atleast_1d(e), np.atleast_1d(r), strict=True):
            if isinstance(a, float) and np.isfinite(a) and b:
                gaps.append(abs(100.0 * (a / b - 1.0)))
    return max(gaps)


def claims_table(
    engine_table: pd.DataFrame, reference_table: pd.DataFrame, sampled_table: pd.DataFrame | None = None
) -> pd.DataFrame:
    """`report.evaluate`'s frame with its verdict in words and, given the 10 ms table, its reading."""
    claims = report.evaluate(engine_table, reference_table)
    claims["verdict"] = np.where(claims["reproduced"], "reproduced", "not reproduced")
    if sampled_table is not None:
        scored = sampling.score(sampled_table)
        claims["engine_10ms"] = [v for v, _ in scored]
        claims["reproduced_10ms"] = [ok for _, ok in scored]
        claims["verdict_10ms"] = np.where(claims["reproduced_10ms"], "reproduced", "not reproduced")
    return claims


def claims_csv(engine_table: pd.DataFrame, reference_table: pd.DataFrame, sampled_table: pd.DataFrame) -> str:
    """The text of claims.csv: a row per claim, CLAIMS_CSV_COLUMNS, as REPLICATION.md's table shows them."""
    return claims_table(engine_table, reference_table, sampled_table)[list(CLAIMS_CSV_COLUMNS)].to_csv(
        index=False
    )


def render(
    engine_table: pd.DataFrame,
    reference_table: pd.DataFrame,
    figures: list[str],
    *,
    sampled_table: pd.DataFrame | None = None,
    by_reading: pd.DataFrame | None = None,
    power_force: pd.DataFrame | None = None,
) -> str:
    """The text of REPLICATION.md.

    Args:
        engine_table, reference_table: the faithful sweep tables.
        figures: the figures' file names.
        sampled_table: the engine's table read from 10 ms samples; with
            by_reading (`sampling.claims_by_reading`), the report gives the
            second reading beside the first. None: the first alone.
        power_force: `inconsistency.power_force_runs`' table; with the two
            above, the section on what neither reading explains.
    """
    claims = claims_table(engine_table, reference_table, sampled_table)
    columns = [
        "claim",
        "section",
        "unit",
        "paper",
        "engine",
        "reference",
        "engine - reference",
        "verdict",
        "how",
    ]
    shown = claims[columns]
    n_ok = int(claims["reproduced"].sum())
    headline = f"**{n_ok} of {len(claims)} claims reproduced.**"
    second: list[str] = []
    if sampled_table is not None and by_reading is not None:
        shown = claims[columns + ["engine_10ms", "verdict_10ms"]].rename(
            columns={"engine_10ms": "engine, 10 ms", "verdict_10ms": "verdict, 10 ms"}
        )
        n_10 = int(claims["reproduced_10ms"].sum())
        headline = (
            f"**{n_ok} of {len(claims)} claims reproduced** under the faithful reading;"
            f' **{n_10} of {len(claims)}** read from 10 ms samples ("The 10 ms reading").'
        )
        second = sampling.section(by_reading)
        if power_force is not None:
            second += inconsistency.section(engine_table, sampled_table, power_force)
    lowest = Params(mass_kg=0.3e-3, beta_kg_per_m=2.5e-4, ema=0.1)
    evidence = tolerance_evidence(lowest)
    spread = evidence.peak_mt_power_mW.max() - evidence.peak_mt_power_mW.min()
    pngs = [pathlib.Path(f) for f in figures if f.endswith(".png")]
    n_runs = len(engine_table)
    return "\n".join(
        [
            generated.header("replicate", "docs/replication"),
            "",
            "# Replication of Richards & Sawicki (2012)",
            "",
            "Generated by `hillmt replicate`; every number below is computed from the sweep tables beside",
            f"this file ({n_runs} runs per integrator: the 45-point grid, its 135 sensitivity runs and",
            "the grid at k = 1667, 2500 and 5000 N/m), by the MuJoCo engine (RK4; at each stiffness the",
            "largest step accurate on its runs' corners, metadata.json:",
            f"{_steps_text(engine_table)}) and by the scipy reference",
            f"({reference.DEFAULT_METHOD}, rtol = {reference.DEFAULT_RTOL:g}, sampled at the same times).",
            "A claim is reproduced when the engine's value is within 5% of a value the paper states",
            "(for a set of runs, every run's value) or, for a value the paper gives as '~X', within the",
            "larger of 5% and half a unit of the last digit it gives ('~5%': 4.5 to 5.5), so that no",
            "verdict is stricter than the paper's own precision; inside a range or bound the paper",
            "states with no slack; or equal to a place or name it states.",
            "",
            headline,
            "",
            "## Claims",
            "",
            readings.markdown(shown),
            "",
            "## Why some claims are not reproduced",
            "",
            f"The engine and the reference differ by at most {_claims_gap(claims):.2g}% on any numeric claim",
            "(column 'engine - reference'), so a difference from the paper is the model's as written in",
            "section 2.1, not either integrator's. The reference does not move with its tolerance: the",
            "lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1) at four tolerances gives peak MT powers",
            f"within {spread:.2g} mW of each other:",
            "",
            readings.markdown(
                evidence.assign(peak_mt_power_mW=evidence.peak_mt_power_mW.map(lambda v: f"{v:.5f}"))
            ),
            "",
            "Each claim not reproduced, with its evidence from the engine's table:",
            "",
            *report.explanations(engine_table, claims),
            "Where the paper's numbers and ours part, possible causes (not verified) are details the",
            "paper does not state: how Simulink sampled and differentiated its traces (its Fig. 2 notes",
            "velocities were differentiated from displacements), its solver settings, and the paper's",
            "rounding of beta to orders of magnitude in its text. The model was not tuned to close any gap.",
            "",
            *second,
            "## Not checked",
            "",
            "Fig. 7's caption says 'the height of each cell in the grid represents an increase or",
            "decrease of 14.2%': the scale of the figure's grid, not a bound on the effects, so it is",
            "not a claim to check. The largest effect of a +10% change here is",
            f"{readings.largest_effect_pct(engine_table):.1f}% (engine).",
            "",
            "## Engine against reference over all runs",
            "",
            readings.markdown(_agreement(engine_table, reference_table)),
            "",
            "## Figures",
            "",
            *[f"![{p.stem}](figures/{p.name})" for p in pngs],
            "",
        ]
    )
