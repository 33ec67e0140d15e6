"""The misuse a new user finds (issue 40), through the real console script and the public API.

Each test reproduces one held-out check of the issue: the exact misuse, and
now a one-line refusal (exit 2 for bad input, 1 for a failed run, no
traceback) with nothing written before it, or the right result.
"""

import contextlib
import http.server
import subprocess
import sys
import threading
import time
import tracemalloc

import numpy as np
import pandas as pd
import pytest

from hillmt_mj import cli
from hillmt_mj.sweeps import batch, sweep, timestep
from tests.helpers import HILLMT, hillmt


def _one_line_error(out, *needles, status=2):
    assert out.returncode == status, (out.returncode, out.stderr)
    assert "Traceback" not in out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, out.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


def _grid(tmp_path, text, name="grid.toml"):
    path = tmp_path / name
    path.write_text("[grid]\n" + text)
    return str(path)


@pytest.mark.slow
def test_a_grid_no_automatic_step_fits_is_refused_before_the_folder_is_touched(tmp_path):
    # Item 1: a 1e6-1e7 N/m tendon is too stiff for every step of the ladder.
    grid = _grid(
        tmp_path, "mass_kg = [0.003]\nbeta_kg_per_m = [0.025]\nema = [0.1]\nstiffness_N_per_m = [1e6, 1e7]\n"
    )
    out = tmp_path / "o"
    _one_line_error(
        hillmt("sweep", "--grid", grid, "--out", str(out), "--jobs", "1", "--no-progress"),
        "--dt",
        "no step",
        "give a timestep",
    )
    assert not out.exists()
    # A folder already there is left as it was.
    out.mkdir()
    _one_line_error(
        hillmt("sweep", "--grid", grid, "--out", str(out), "--jobs", "1", "--no-progress"), "--dt"
    )
    assert list(out.iterdir()) == []


@contextlib.contextmanager
def _http_server():
    """A plain HTTP server on a free loopback port, for the block: its address as tcp://HOST:PORT."""
    server = http.server.HTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


def test_a_scheduler_address_where_an_http_server_listens_is_one_line_in_bounded_time(tmp_path):
    # Item 2: Dask's own connect timeout never ends a handshake the peer does not answer.
    grid = _grid(tmp_path, "mass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    out = tmp_path / "o"
    with _http_server() as address:
        start = time.monotonic()
        done = hillmt("sweep", "--grid", grid, "--out", str(out), "--scheduler", address, "--no-progress")
        elapsed_s = time.monotonic() - start
    _one_line_error(done, "--scheduler", "no Dask scheduler answers", address)
    # CONNECT_TIMEOUT_S (5 s) and GRACE_S (1 s), and the process's start; it hung 100 s and more.
    assert elapsed_s < 30.0, elapsed_s
    assert not out.exists()


# --- item 3: a grid is counted before it is expanded ------------------------------------------

#: 1000 values on each of mass, beta and EMA: a billion runs (the issue's 1000^3 logspace grid).
BILLION = (
    "mass_kg = {logspace = [3e-4, 0.3, 1000]}\n"
    "beta_kg_per_m = {logspace = [2.5e-4, 2.5, 1000]}\n"
    "ema = {logspace = [0.01, 1.0, 1000]}\n"
)


def _peak_rss_kb(*args) -> tuple[subprocess.CompletedProcess, int]:
    """Run `hillmt ARGS` from a fresh interpreter: the process and its peak resident memory (kB)."""
    probe = (
        "import resource, subprocess, sys\n"
        "done = subprocess.run(sys.argv[1:], capture_output=True, text=True, timeout=300)\n"
        "sys.stdout.write(done.stdout + '\\n' + str(done.returncode) + '\\n'"
        " + str(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss))\n"
        "sys.stderr.write(done.stderr)\n"
    )
    run = subprocess.run([sys.executable, "-c", probe, HILLMT, *args], capture_output=True, text=True)
    *_, status, peak = run.stdout.splitlines()
    return subprocess.CompletedProcess(args, int(status), "", run.stderr), int(peak)


@pytest.mark.slow
def test_a_billion_run_grid_is_refused_with_its_count_at_flat_memory(tmp_path):
    # Item 3: the grid grew RSS 180 MB/s in silence (3.9 GB after 15 s), with no output and no folder.
    grid = _grid(tmp_path, BILLION)
    out = tmp_path / "o"
    done, peak_kb = _peak_rss_kb("sweep", "--grid", grid, "--out", str(out), "--jobs", "2", "--no-progress")
    _one_line_error(
        done,
        "--grid: 1,000,000,000 runs (1000 x 1000 x 1000) is more than 100,000",
        "a first batch of 128 runs",
        "of CPU time",
        "at --jobs 2",
        "of tables on disk",
        "give --yes to run it",
    )
    assert not out.exists()
    # The interpreter, MuJoCo, pandas and one 128-copy model: about 0.4 GB; a held grid is 100s of GB.
    assert peak_kb < 1_000_000, peak_kb
    # check --grid counts it the same way.
    _one_line_error(hillmt("check", "--grid", grid), "1,000,000,000 runs", "--yes")


def test_a_grid_is_made_one_job_at_a_time_in_the_order_of_the_list(tmp_path):
    values = {"mass_kg": [3e-4, 3e-3, 0.03], "beta_kg_per_m": [2.5e-4, 0.025], "ema": [0.025, 0.1]}
    for extra in ({}, {"sensitivity": True}, {"stiffnesses": (40.0, 400.0)}):
        listed = sweep.grid_jobs(values, **extra)
        made = sweep.GridJobs(values, **extra)
        assert len(made) == len(listed) == sweep.grid_size(values, **extra)
        assert list(made) == listed
        assert [made[i] for i in range(-len(listed), len(listed))] == listed + listed
        assert made[2:9:3] == listed[2:9:3]
        with pytest.raises(IndexError):
            made[len(listed)]
    # A billion runs are counted, and any one of them made, without expanding the others.
    # The paper's largest mass, beta and EMA at the last index, so that every point is plausible.
    scales = {"mass_kg": 0.03, "beta_kg_per_m": 2.5, "ema": 1.0}
    billion = sweep.GridJobs(
        {name: [top * (k + 1) / 1000 for k in range(1000)] for name, top in scales.items()}
    )
    assert len(billion) == 10**9
    last = billion[10**9 - 1]
    assert (last.run, last.params.mass_kg, last.params.beta_kg_per_m, last.params.ema) == (
        10**9 - 1,
        0.03,
        2.5,
        1.0,
    )
    job = billion[123_456_789]  # mass index 123, beta 456, EMA 789: the last the fastest
    assert (job.params.mass_kg, job.params.beta_kg_per_m, job.params.ema) == (
        0.03 * 124 / 1000,
        2.5 * 457 / 1000,
        0.79,
    )


def test_a_sweeps_passes_over_a_grid_hold_no_more_than_a_batch():
    # What a sweep does with its jobs before and while it runs them: their columns, the corners the
    # timestep is chosen on, and the batches. A list of the grid's jobs is held whole; a GridJobs is not.
    values = {"mass_kg": list(np.geomspace(3e-4, 0.03, 10)), "beta_kg_per_m": list(np.geomspace(1e-3, 1, 10))}
    values["ema"] = list(np.linspace(0.02, 0.2, 50))  # 5,000 runs

    def peak_bytes(make):
        tracemalloc.start()
        try:
            jobs = make()
            sweep.columns(jobs)
            timestep.corners(sweep.conditions_of(jobs))
            for _ in batch.batches(jobs, 128):
                pass
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    held = peak_bytes(lambda: sweep.grid_jobs(values))
    streamed = peak_bytes(lambda: sweep.GridJobs(values))
    assert held > 5e6, held  # the whole grid: about 1 kB a job
    assert streamed < 1e6, streamed  # a batch of 128 jobs and the axes


def test_a_large_grid_runs_with_yes(tmp_path, monkeypatch, capsys):
    # The refusal, and --yes past it, at a threshold lowered to a grid this test can run.
    monkeypatch.setattr(sweep, "LARGE_GRID_RUNS", 1)
    grid = _grid(tmp_path, "mass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1, 0.05]\n")
    out = tmp_path / "o"
    argv = ["sweep", "--grid", grid, "--out", str(out), "--dt", "5e-4", "--no-progress"]
    assert cli.main(argv) == 2
    assert "2 runs (1 x 1 x 2) is more than 1;" in capsys.readouterr().err
    assert not out.exists()
    assert cli.main([*argv, "--yes"]) == 0
    assert "2 runs, 0 failed" in capsys.readouterr().out
    assert len(pd.read_csv(out / "sweep_mujoco.csv")) == 2
