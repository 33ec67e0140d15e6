"""`hillmt bench --quick` and `hillmt sweep --scheduler`, through the console script."""

from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from tests.helpers import hillmt

#: Console-script integration runs of whole sweeps: the slow tier (CI runs it).
pytestmark = pytest.mark.slow


def test_bench_quick_runs_every_quick_measurement(tmp_path, monkeypatch):
    user_cache = tmp_path / "user-cache"
    monkeypatch.setenv("HILLMT_CACHE_DIR", str(user_cache))
    out = hillmt("bench", "--quick", "--json")
    assert out.returncode == 0, out.stderr
    assert not user_cache.exists()  # the bench keeps its timestep cache to itself
    result = json.loads(out.stdout)
    assert result["quick"] is True
    assert "dense_grid" not in result and "whole_process" not in result and "sweep_workers" not in result
    assert "replicate" not in result
    assert "myoleg" not in result  # skipped as --quick, not "myo-sim is not installed" (issue 40, item 8)
    g, s = result["paper_grid"], result["step_cost"]
    for value in (
        g["engine_s"],
        g["engine_warm_cache_s"],
        g["engine_steps_only_s"],
        g["lsoda_s"],
        g["timestep_choice_s"],
        g["timestep_s"],
    ):
        assert math.isfinite(value) and value > 0.0
    assert g["engine_over_lsoda"] == pytest.approx(g["engine_s"] / g["lsoda_s"])
    # The step it times is accurate: the engine within the 0.5% tolerance of the reference.
    assert g["engine_worst_error_over_tolerance"] <= 1.0
    assert g["lsoda_worst_error_over_tolerance"] <= 1.0
    assert s["copies"] == 45 and s["native_us_per_step"] > 0.0 and s["engine_us_per_step"] > 0.0
    assert s["engine_over_native"] == pytest.approx(s["engine_us_per_step"] / s["native_us_per_step"])
    # The open-loop replay follows the run it replays (it holds each step's ctrl through RK4's stages).
    assert 0.0 <= s["replay_max_qpos_diff"] < s["max_abs_qpos"]
    assert g["runs"] == 15  # --quick: every third of the 45 paper runs
    # One thread against two (--quick leaves rollout and the pool out): the same states.
    t = result["threads_vs_processes"]
    assert t["same_results"] is True and t["faster"] is None
    for key in ("serial_s", "threads_s"):
        assert math.isfinite(t[key]) and t[key] > 0.0
    for key in ("rollout_1_thread_s", "rollout_2_threads_s", "processes_s", "processes_cold_s"):
        assert t[key] is None
    c = result["controller"]
    assert c["units"] == 10 and c["bare_us_per_step"] > 0.0
    assert c["default_over_bare"] == pytest.approx(c["default_us_per_step"] / c["bare_us_per_step"])
    k = result["tendons"]
    assert k["units"] == 10 and k["bare_us_per_step"] > 0.0
    assert k["default_over_bare"] == pytest.approx(k["default_us_per_step"] / k["bare_us_per_step"])
    f = result["sweep_floor"]
    assert f["conditions"] == 8 and f["floor_s"] > 0.0 and min(f["sweep_process_s"]) > 0.0
    assert f["sweep_over_floor"] == pytest.approx(min(f["sweep_process_s"]) / f["floor_s"])


def test_bench_scale_refuses_a_size_it_cannot_lay_out():
    out = hillmt("bench", "--scale", "150")
    assert out.returncode == 2 and "multiple of 100" in out.stderr and "Traceback" not in out.stderr
    out = hillmt("bench", "--scale", "1000", "--scale-limit", "-1")
    assert out.returncode == 2 and "--scale-limit must be a positive" in out.stderr


@pytest.mark.slow
def test_bench_quick_text_says_it_is_quick():
    out = hillmt("bench", "--quick")
    assert out.returncode == 0, out.stderr
    assert "(1) paper grid" in out.stdout and "with its step choice" in out.stdout
    assert "quick" in out.stdout.splitlines()[-1]


@pytest.mark.slow
def test_sweep_on_a_dask_scheduler_gives_the_local_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    grid = tmp_path / "grid.toml"
    grid.write_text("[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [2.5e-4, 0.25]\nema = [0.1, 0.025]\n")
    args = ("sweep", "--grid", str(grid), "--dt", "2e-4", "--batch-size", "2", "--no-progress")
    local = hillmt(*args, "--out", str(tmp_path / "local"))
    assert local.returncode == 0, local.stderr
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        remote = hillmt(*args, "--scheduler", cluster.scheduler_address, "--out", str(tmp_path / "dask"))
    assert remote.returncode == 0, remote.stderr
    table = (tmp_path / "dask" / "sweep_mujoco.csv").read_bytes()
    assert table == (tmp_path / "local" / "sweep_mujoco.csv").read_bytes()
    assert len(pd.read_csv(tmp_path / "dask" / "sweep_mujoco.csv")) == 4


def test_a_timed_myoleg_run_that_reset_warned_or_went_non_finite_is_refused():
    """(12) checks what it timed ran: d.time at the end, no MuJoCo warning, finite states."""
    import mujoco

    from hillmt_mj.studies.bench.myoleg import NotRunError, _check_ran

    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>"
    )
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, 10)
    _check_ran(m, d, 10, "ok")
    with pytest.raises(NotRunError, match=r"d.time = 0.02 s of 0.04 s"):
        _check_ran(m, d, 20, "reset")
    d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 1
    with pytest.raises(NotRunError, match="mjWARN_BADQACC"):
        _check_ran(m, d, 10, "warned")
    d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 0
    d.qpos[0] = float("nan")
    with pytest.raises(NotRunError, match="finite states False"):
        _check_ran(m, d, 10, "nan")
