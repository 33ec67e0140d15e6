"""Pools are passed down, not found through a global: the timestep choice and runner use the one given."""

import concurrent.futures
import dataclasses
import multiprocessing

from hillmt_mj.params import Params
from hillmt_mj.sweeps import execute, pool, provenance, sweep, timestep

SHORT = {"onset_s": 0.01, "duration_s": 0.02, "t_end_s": 0.05}


class CountingPool(concurrent.futures.ThreadPoolExecutor):
    """Threads that count the work handed to them (the reference solves share no state)."""

    def __init__(self):
        super().__init__(max_workers=2)
        self.submitted = 0

    def submit(self, *args, **kwargs):
        self.submitted += 1
        return super().submit(*args, **kwargs)


class CountingProcesses(concurrent.futures.ProcessPoolExecutor):
    """One spawned worker that counts the work handed to it (MuJoCo's callback is per process)."""

    def __init__(self):
        super().__init__(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
        self.submitted = 0

    def submit(self, *args, **kwargs):
        self.submitted += 1
        return super().submit(*args, **kwargs)


def test_the_timestep_choice_solves_the_reference_on_the_pool_it_is_given():
    conditions = [Params(**SHORT), Params(mass_kg=30e-3, **SHORT)]
    with CountingPool() as given:
        on_pool = timestep.choose(conditions, cache=False, executor=given)
    assert given.submitted == len(timestep.checked_conditions(conditions))
    assert on_pool == timestep.choose(conditions, cache=False)  # here, the same choice


def test_the_runner_sends_its_batches_to_the_pool_it_is_given(tmp_path):
    grid = {"mass_kg": [0.3e-3, 30e-3], "beta_kg_per_m": [2.5e-4], "ema": [0.1, 0.025]}
    jobs = [dataclasses.replace(j, params=j.params.replace(**SHORT)) for j in sweep.grid_jobs(grid)]
    fp = provenance.fingerprint(grid=grid, engine_name="mujoco", timestep_s=2.5e-4, n_runs=len(jobs))
    kwargs = {"engine_name": "mujoco", "timestep_s": 2.5e-4, "fingerprint": fp, "progress": False}
    with CountingProcesses() as given:
        shared = execute.execute(jobs, tmp_path / "a", n_jobs=2, batch_size=1, executor=given, **kwargs)
    assert given.submitted == len(jobs)
    here = execute.execute(jobs, tmp_path / "b", batch_size=1, **kwargs)
    assert shared.table_path.read_bytes() == here.table_path.read_bytes()


def test_shared_hands_back_the_pool_it_is_given_and_starts_none_for_one_worker():
    with CountingPool() as given, pool.shared(4, given) as executor:
        assert executor is given
    with pool.shared(1) as executor:
        assert executor is None
