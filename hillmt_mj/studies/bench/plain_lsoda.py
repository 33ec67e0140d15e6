"""The script a researcher would write instead of hillmt_mj: the paper's ODE in numpy, scipy's LSODA.

Run as a file, never imported by the package (`processes.whole_process`,
item (0) of `hillmt bench`): it imports numpy, scipy and the standard
library only, so its process pays none of hillmt_mj's fixed costs (mujoco,
numba, pandas). It writes the paper's own equations again by hand (Eqs. 1,
7-11; the constants of Eq. 8 as the paper prints them), so a test holding
its metrics to the reference's also checks the shared laws from outside
(`tests/test_plain_lsoda.py`).

Usage: python plain_lsoda.py CONDITIONS.json SAMPLE_DT_S RTOL OUT.csv, where
CONDITIONS.json is a list of objects with the Params fields it reads.
"""

import csv
import json
import sys

import numpy as np
from scipy.integrate import solve_ivp

#: Absolute tolerances: act (1), l_ce (m), x (m), v (m/s).
ATOL = (1e-8, 1e-10, 1e-9, 1e-8)
#: Metrics it writes, each named as in a sweep's table.
COLUMNS = ("peak_mt_power_W", "peak_ce_power_W", "amplification", "peak_force_N")


def speed_ratio(force_N, capacity_N):
    """CE shortening speed over V_max at this force and capacity F_max act (N): Eq. 8 inverted, capped."""
    force_N, capacity_N = np.asarray(force_N, float), np.asarray(capacity_N, float)
    f = np.divide(force_N, capacity_N, out=np.zeros_like(force_N), where=capacity_N > 0.0)
    shortening = (1.0 - f) / (1.0 + f / 0.25)  # Eq. 8a
    lengthening = np.maximum((1.0 - f) / np.maximum(0.8 + 7.56 / 0.25 * (1.8 - f), 1e-300), -10.0)  # 8b
    ratio = np.where(f <= 1.0, shortening, lengthening)
    return np.where(capacity_N > 0.0, ratio, np.where(force_N > 0.0, -10.0, 0.0))


def run(c: dict, dt_s: float, rtol: float) -> dict:
    """One condition's metrics, sampled every dt_s."""
    k, f_max, v_max = c["stiffness_N_per_m"], c["f_max_N"], c["v_max_m_per_s"]
    ema, beta, mass = c["ema"], c["beta_kg_per_m"], c["virtual_mass_kg"]

    def rhs(t, y, u):
        act, l_ce, x, v = y
        force = k * max(-ema * x - l_ce, 0.0)  # SEE on the MT length change -EMA x (Eqs. 9-11)
        shortening = v_max * float(speed_ratio(force, f_max * act))
        act_rate = (u - c["act_b"] * act) / c["act_a_s"]  # Eq. 7
        return [act_rate, -shortening, v, (ema * force - beta * v * abs(v)) / mass]  # Eq. 1

    # Solved piecewise between the excitation's edges, sampled on the one grid of dt_s.
    edges = [0.0, c["onset_s"], c["onset_s"] + c["duration_s"], c["t_end_s"]]
    times = np.arange(round(c["t_end_s"] / dt_s) + 1) * dt_s
    y0, pieces = np.zeros(4), []
    for i in range(3):
        t0, t1 = edges[i], edges[i + 1]
        inside = times[(times > t0 + 1e-12) & (times < t1 - 1e-12)]
        t_eval = np.concatenate([[t0], inside, [t1]])
        u = 1.0 if i == 1 else 0.0
        sol = solve_ivp(rhs, (t0, t1), y0, method="LSODA", t_eval=t_eval, args=(u,), rtol=rtol, atol=ATOL)
        pieces.append(sol.y[:, :-1])
        y0 = sol.y[:, -1]
    act, l_ce, x, v = np.concatenate([*pieces, y0[:, None]], axis=1)
    force = k * np.maximum(-ema * x - l_ce, 0.0)
    mt_power = force * ema * v
    ce_power = force * v_max * speed_ratio(force, f_max * act)
    # The CE's power limit: F_max V_max x (1 - x) / (1 + 4 x) is largest where 1 - 2x - 4x^2 = 0.
    x = (np.sqrt(5.0) - 1.0) / 4.0
    limit_W = f_max * v_max * x * (1.0 - x) / (1.0 + 4.0 * x)
    return {
        "peak_mt_power_W": mt_power.max(),
        "peak_ce_power_W": ce_power.max(),
        "amplification": mt_power.max() / limit_W,  # the paper's: peak MT power over the CE's limit
        "peak_force_N": force.max(),
    }


def main(argv: list[str]) -> None:
    conditions_path, dt_s, rtol, out = argv
    with open(conditions_path) as f:
        conditions = json.load(f)
    rows = [run(c, float(dt_s), float(rtol)) for c in conditions]
    with open(out, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main(sys.argv[1:])
