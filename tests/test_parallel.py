"""Batching, worker processes and Dask change how a sweep runs, never its numbers.

The copies in a batched model share no element, and MuJoCo's solver treats
them independently, so the tolerance here is zero: tables must be
bit-identical whatever the batch size, the number of jobs or the scheduler.
"""

import pandas as pd
import pytest

from hillmt_mj.sim import reference
from hillmt_mj.sim.metrics import AGREEMENT_FLOORS, scaled_error, summarize
from hillmt_mj.sim.traces import derive
from hillmt_mj.sweeps import execute, provenance, sweep, timestep
from tests.helpers import hillmt

#: Console-script integration runs of whole sweeps: the slow tier (CI runs it).
pytestmark = pytest.mark.slow

GRID = {"mass_kg": [0.3e-3, 30e-3], "beta_kg_per_m": [2.5e-4, 2.5], "ema": [0.1, 0.025]}
DT = 2e-4


def _jobs():
    return sweep.grid_jobs(GRID, sensitivity=True)


def _run(tmp_path, name, **kwargs):
    fp = provenance.fingerprint(grid=GRID, engine_name="mujoco", timestep_s=DT, n_runs=len(_jobs()))
    out = execute.execute(
        _jobs(),
        tmp_path / name,
        engine_name="mujoco",
        timestep_s=DT,
        fingerprint=fp,
        progress=False,
        **kwargs,
    )
    return out.table_path.read_bytes()


def test_tables_are_identical_whatever_the_batch_size(tmp_path):
    one = _run(tmp_path, "b1", batch_size=1)
    assert _run(tmp_path, "b7", batch_size=7) == one
    assert _run(tmp_path, "b64", batch_size=64) == one
    table = pd.read_csv(tmp_path / "b1" / "sweep_mujoco.csv")
    assert len(table) == 32 and list(table.run) == list(range(32))


def test_two_worker_processes_give_the_same_table(tmp_path):
    one = _run(tmp_path, "j1", batch_size=5)
    assert _run(tmp_path, "j2", n_jobs=2, batch_size=5, workers="processes") == one


def test_two_threads_give_the_same_table(tmp_path):
    one = _run(tmp_path, "j1", batch_size=5)
    assert _run(tmp_path, "t2", n_jobs=2, batch_size=5, workers="threads") == one
    assert _run(tmp_path, "t3", n_jobs=3, batch_size=2, workers="threads") == one


@pytest.mark.slow
@pytest.mark.parametrize(
    ("n_workers", "threads_per_worker"),
    [(2, 1), (1, 2)],  # (1, 2): `dask worker`'s default, a thread a core, sharing one installation
)
def test_dask_local_cluster_gives_the_same_rows(tmp_path, n_workers, threads_per_worker):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=n_workers, threads_per_worker=threads_per_worker, processes=True, dashboard_address=None
    ) as c:
        on_dask = _run(tmp_path, "dask", scheduler=c.scheduler_address, batch_size=4)
    assert on_dask == _run(tmp_path, "local", batch_size=4)


def test_cli_jobs_option(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text("[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [2.5e-4, 0.25]\nema = [0.1, 0.025]\n")
    outs = []
    for jobs in ("1", "2"):
        out = tmp_path / f"j{jobs}"
        res = hillmt("sweep", "--grid", str(grid), "--dt", "2e-4", "--jobs", jobs, "--out", str(out))
        assert res.returncode == 0, res.stderr
        outs.append((out / "sweep_mujoco.csv").read_bytes())
    assert outs[0] == outs[1]


@pytest.mark.slow
def test_automatic_timestep_meets_the_tolerance_on_every_run():
    grid = {
        "mass_kg": [0.3e-3, 3e-3],
        "beta_kg_per_m": [2.5e-4, 2.5],
        "ema": [0.1, 0.025],
        "stiffness_N_per_m": [1250.0, 5000.0],
    }
    jobs = sweep.grid_jobs(grid)
    choice = timestep.choose([j.params for j in jobs])
    assert choice.timestep_s in timestep.LADDER_S and choice.worst_scaled_error <= timestep.SAFETY
    rows, _, _ = execute.run_batch(jobs, "mujoco", choice.timestep_s, {})
    for job, row in zip(jobs, rows, strict=True):
        truth = summarize(derive(reference.simulate(job.params, sample_dt_s=choice.timestep_s)))
        for name, floor in AGREEMENT_FLOORS.items():
            assert scaled_error(row[name], getattr(truth, name), floor) <= 1.0, (job, name)
    # The step above the chosen one fails somewhere: the choice is the largest.
    if choice.tried[:-1]:
        assert choice.tried[-2][1] > timestep.SAFETY
