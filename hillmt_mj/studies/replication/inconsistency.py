"""What neither reading explains: the paper's own numbers at its lowest-power run disagree (issue 24, part 3).

The paper gives its lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1) 25 mW of
peak MT power and 0.16 mJ of peak elastic energy. The stored energy F^2/2k
fixes the peak force; the force-velocity curve bounds the MT power a peak
force can give. `power_force_runs` varies what the paper might have set
otherwise (the activation time constant a/b of Eq. 7, the load mass) and
records peak force and peak MT power under both readings, so that the report
and its figure show the paper's point outside the band the model reaches.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pandas as pd

from hillmt_mj.params import Params
from hillmt_mj.sim import integrate
from hillmt_mj.sim.metrics import summarize
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.replication import sampling
from hillmt_mj.studies.replication.readings import _grid, markdown
from hillmt_mj.sweeps import sweep

#: The paper's lowest-power run and its numbers there (section 3.3).
LOWEST_RUN = Params(mass_kg=0.3e-3, beta_kg_per_m=2.5e-4, ema=0.1)
PAPER_POWER_W = 0.025
PAPER_ENERGY_J = 0.16e-3
#: The activation time constants a/b of Eq. 7 tried (s; the paper's is 0.1), and the load masses, times its.
TIME_CONSTANTS_S = (0.01, 0.025, 0.05, 0.1)
MASS_FACTORS = (0.5, 1.0, 2.0, 4.0)
#: The table the figure draws beside the sweep tables.
POWER_FORCE_CSV = "power_force.csv"
#: The readings the table holds: every step, and 10 ms samples.
READINGS = ("every step", sampling.label(sampling.SECOND_S, 0.0))


def _lowest(table: pd.DataFrame) -> pd.Series:
    g = _grid(table)
    p = LOWEST_RUN
    at = (
        np.isclose(g.mass_kg, p.mass_kg)
        & np.isclose(g.beta_kg_per_m, p.beta_kg_per_m)
        & np.isclose(g.ema, p.ema)
    )
    return g[at].iloc[0]


def paper_force_N(params: Params = LOWEST_RUN) -> float:
    """The peak MT force the paper's 0.16 mJ needs: F = sqrt(2 k E) (N)."""
    return math.sqrt(2.0 * params.stiffness_N_per_m * PAPER_ENERGY_J)


def power_force_runs(timestep_s: float, *, model_path: str | None = None) -> pd.DataFrame:
    """Peak force and peak MT power of the lowest-power run over TIME_CONSTANTS_S x MASS_FACTORS.

    A row per run and reading (READINGS); b stays the paper's, a = tau b.
    """
    conditions = [
        LOWEST_RUN.replace(act_a_s=tau * LOWEST_RUN.act_b, mass_kg=LOWEST_RUN.mass_kg * f)
        for tau in TIME_CONSTANTS_S
        for f in MASS_FACTORS
    ]
    with warnings.catch_warnings():
        # The fast time constants take the paper's activation past 1 (it settles at u/b = 1.6),
        # as the law allows; the engine's notice of it would only repeat the point here.
        warnings.simplefilter("ignore", UserWarning)
        states = integrate.simulate(
            conditions, integrator="mujoco", timestep_s=timestep_s, model_path=model_path
        )
    rows = []
    for p, s in zip(conditions, states, strict=True):
        trace = derive(s)
        for reading, interval in zip(READINGS, (0.0, sampling.SECOND_S), strict=True):
            read = dataclasses.replace(trace, params=p.replace(sample_interval_s=interval))
            m = summarize(read)
            rows.append(
                {
                    "reading": reading,
                    "activation_time_constant_s": p.act_a_s / p.act_b,
                    "mass_kg": p.mass_kg,
                    "peak_force_N": m.peak_force_N,
                    "peak_mt_power_W": m.peak_mt_power_W,
                }
            )
    return pd.DataFrame(rows)


def _ratios(values: pd.DataFrame) -> pd.Series:
    return values.peak_mt_power_W / values.peak_force_N


def band(runs: pd.DataFrame) -> tuple[float, float]:
    """The least and greatest peak MT power over peak force (m/s) of the runs read at every step.

    Read from samples, a peak force and a peak power fall on different samples, so their ratio
    scatters; the states' own peaks bound what the equations allow.
    """
    ratios = _ratios(runs[runs.reading == READINGS[0]])
    return float(ratios.min()), float(ratios.max())


def stiffness_points(engine_table: pd.DataFrame, sampled_table: pd.DataFrame) -> pd.DataFrame:
    """Section 4.4's '~1% decreases' over the 45 points at each other k, under both readings."""
    rows = []
    for reading, t in zip(READINGS, (engine_table, sampled_table), strict=True):
        grid = _grid(t).set_index("run").peak_mt_power_W
        for k in sweep.OTHER_STIFFNESSES_N_PER_M:
            s = sweep.ok_rows(t[(t["set"] == "stiffness") & np.isclose(t.stiffness_N_per_m, k)])
            change = 100.0 * (s.peak_mt_power_W.to_numpy() / grid.reindex(s.base_run).to_numpy() - 1.0)
            rows.append(
                {
                    "reading": reading,
                    "k (N/m)": f"{k:g}",
                    "points within 1.5% of -1%": int(np.sum(np.abs(change + 1.0) <= 1.5)),
                    "points that rise": int(np.sum(change > 0.0)),
                    "points that fall": int(np.sum(change < 0.0)),
                    "range (%)": f"{change.min():+.1f} to {change.max():+.1f}",
                }
            )
    return pd.DataFrame(rows)


def section(engine_table: pd.DataFrame, sampled_table: pd.DataFrame, runs: pd.DataFrame) -> list[str]:
    """The markdown lines of REPLICATION.md's section on what neither reading explains."""
    lo, hi = band(runs)
    force = paper_force_N()
    own = {r: _lowest(t) for r, t in zip(READINGS, (engine_table, sampled_table), strict=True)}
    second = own[READINGS[1]]
    sampled_ratio = second.peak_mt_power_W / second.peak_force_N
    most_force = PAPER_POWER_W / lo
    taus = ", ".join(f"{1e3 * t:g}" for t in TIME_CONSTANTS_S)
    masses = ", ".join(f"{f:g}" for f in MASS_FACTORS)
    k = LOWEST_RUN.stiffness_N_per_m
    least_mW, sampled_mW = 1e3 * lo * force, 1e3 * sampled_ratio * force
    most_mJ = 1e3 * most_force**2 / (2.0 * k)
    mw = {r: 1e3 * own[r].peak_mt_power_W for r in READINGS}
    mj = {r: 1e3 * own[r].peak_elastic_energy_J for r in READINGS}
    return [
        "## What neither reading explains",
        "",
        "At its lowest-power run (0.3 g, beta 2.5e-4, EMA 0.1) the paper gives 25 mW of peak MT",
        "power and 0.16 mJ of peak elastic energy; under its own equations the two disagree. The",
        f"energy F^2/2k at k = {k:g} N/m needs a peak force of {force:.2f} N, and the force-velocity",
        "curve bounds the MT power a peak force gives: at this run, with activation time constants",
        f"a/b of {taus} ms and load masses x {masses}, peak MT power over peak force stays",
        f"within {lo:.3f} to {hi:.3f} m/s. So {force:.2f} N implies at least {least_mW:.0f} mW",
        f"({sampled_mW:.0f} mW at this run's ratio read from 10 ms samples, {sampled_ratio:.3f} m/s);",
        f"and 25 mW implies at most {most_force:.2f} N, or {most_mJ:.3f} mJ.",
        f"The run gives {mw[READINGS[0]]:.1f} mW and {mj[READINGS[0]]:.3f} mJ at every step,",
        f"{mw[READINGS[1]]:.1f} mW and {mj[READINGS[1]]:.3f} mJ",
        "from 10 ms samples:",
        "no reading of the traces gives both of the paper's numbers, whose point lies outside the band",
        "the model reaches (the figure: peak MT power against peak force over the grid under both",
        "readings, and over the time constants and masses above).",
        "",
        "![power_force](figures/power_force.png)",
        "",
        "Section 4.4's 'small (~1%) decreases in peak power values observed over the parameter space' at",
        "k = 1667, 2500 and 5000 N/m conflicts with the equations under both readings: over the 45 points,",
        "most changes lie more than 1.5 points from -1%, and more points rise than fall:",
        "",
        markdown(stiffness_points(engine_table, sampled_table)),
        "",
    ]
