"""The speed paths of issue 10 keep their results: fast CSV text, streamed tables, lazy imports, RSS."""

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.sweeps import csvtext


def _frames():
    rng = np.random.default_rng(7)
    values = rng.standard_normal((300, 5)) * 10.0 ** rng.integers(-12, 12, (300, 5))
    values[3, 1] = np.nan
    values[4, 2] = np.inf
    values[5, 3] = -np.inf
    values[6, 4] = -0.0
    values[7, 0] = 0.0
    values[8, 0] = 1e-320  # subnormal
    frame = pd.DataFrame(values, columns=["time_s", "a_m", "b_N", "c_W", "d_J"])
    yield frame
    yield frame.iloc[:0]  # header only
    yield frame.assign(run=np.arange(len(frame)))  # an int column: pandas' path
    yield frame.rename(columns={"a_m": "a,m"})  # a header pandas quotes
    yield frame[["a_m"]]  # one column: a lone empty field is quoted


@pytest.mark.parametrize("float_format", ["%.10g", "%.12g", "%.3e"])
def test_float_frame_csv_is_pandas_text_byte_for_byte(float_format):
    for frame in _frames():
        expected = frame.to_csv(index=False, float_format=float_format)
        assert csvtext.float_frame_csv(frame, float_format=float_format) == expected


def test_a_real_trace_is_written_as_pandas_would(paper_engine):
    frame = paper_engine[0].trace.to_frame()
    assert all(dtype == np.float64 for dtype in frame.dtypes)  # the fast path is the one taken
    assert csvtext.float_frame_csv(frame, float_format="%.10g") == frame.to_csv(
        index=False, float_format="%.10g"
    )


def test_the_sweep_path_does_not_import_scipy_integrate_or_matplotlib():
    code = (
        "import sys, hillmt_mj.cli, hillmt_mj.sweeps.execute, hillmt_mj.sweeps.sweep,"
        " hillmt_mj.sweeps.timestep;"
        "print(sorted(m for m in ('scipy.integrate', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_importing_the_package_and_its_cli_calls_no_numba_kernel():
    """numba's first call in a process costs ~0.5 s: `hillmt --help` and a refusal pay none of it."""
    code = (
        "import sys, numba, hillmt_mj, hillmt_mj.cli;"
        "from numba.core.registry import CPUDispatcher;"
        "mods = [m for n, m in list(sys.modules.items()) if n.startswith('hillmt_mj')];"
        "kernels = [k for m in mods for k in vars(m).values() if isinstance(k, CPUDispatcher)];"
        "print(len(kernels), sorted(k.__name__ for k in kernels if k.overloads))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    count, called = out.stdout.strip().split(" ", 1)
    assert int(count) > 20 and called == "[]", out.stdout


def test_the_reference_still_imports_its_solver_when_it_runs():
    from hillmt_mj.params import Params
    from hillmt_mj.sim import reference

    states = reference.simulate(Params(mass_kg=3e-3, beta_kg_per_m=0.25, ema=0.1), sample_dt_s=1e-3)
    assert "scipy.integrate" in sys.modules
    assert np.all(np.isfinite(states.load_position_m)) and states.load_position_m[-1] != 0.0


def _table(path, *, failed_rows=(), numbers_in_text_column=False):
    """A CSV shaped like a sweep table: ints, text, floats, a mostly empty error column."""
    n = 40
    frame = pd.DataFrame(
        {
            "run": np.arange(n),
            "set": ["grid"] * 30 + ["sensitivity_mass"] * 10,
            "mass_kg": np.geomspace(3e-4, 3e-2, n),
            "status": ["ok"] * n,
            "error": [""] * n,
            "peak_mt_power_W": np.linspace(0.01, 0.2, n),
            "classification": ["amplifying", "attenuating"] * (n // 2),
            "mt_power_change_pct": [np.nan] * 30 + list(np.linspace(-5.0, 5.0, 10)),
        }
    )
    frame["error"] = frame["error"].astype(object)
    for i in failed_rows:
        frame.loc[i, ["status", "error"]] = ["failed", "MuJoCo warned: {'mjWARN_BADQACC': 1}"]
        frame.loc[i, ["peak_mt_power_W", "classification"]] = [np.nan, ""]
    if numbers_in_text_column:
        frame.loc[2, "error"] = "0.50"  # text that pandas keeps as written: only a whole read knows
    frame.to_csv(path, index=False, float_format="%.12g")
    return pd.read_csv(path, keep_default_na=False, na_values=[""])


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"failed_rows": (17,)},
        {"failed_rows": (0, 39)},
        {"failed_rows": (17,), "numbers_in_text_column": True},
    ],
)
@pytest.mark.parametrize("chunk_rows", [1, 7, 40, 65_536])
def test_streamed_parquet_is_the_in_memory_one_byte_for_byte(tmp_path, kwargs, chunk_rows):
    import io

    from hillmt_mj.sweeps import execute

    csv = tmp_path / "sweep_mujoco.csv"
    whole = _table(csv, **kwargs)
    execute._write_parquet(csv, chunk_rows=chunk_rows)
    in_memory = io.BytesIO()
    whole.to_parquet(in_memory, index=False, row_group_size=chunk_rows)
    assert (tmp_path / "sweep_mujoco.parquet").read_bytes() == in_memory.getvalue()
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "sweep_mujoco.parquet"), whole)


def test_streamed_parquet_of_an_empty_table(tmp_path):
    from hillmt_mj.sweeps import execute

    csv = tmp_path / "t.csv"
    csv.write_text("run,set,peak_mt_power_W\n")
    execute._write_parquet(csv, chunk_rows=5)
    assert list(pd.read_parquet(tmp_path / "t.parquet").columns) == ["run", "set", "peak_mt_power_W"]


@pytest.mark.slow
def test_scale_run_reports_the_sweeps_own_peak_rss_and_its_largest_workers(tmp_path):
    from hillmt_mj.studies.bench import bench, processes

    run = processes._sweep_process(100, 2, str(tmp_path))
    assert run["finished"] and run["runs_done"] == 100
    # getrusage in the sweep's process: its own peak, and the largest of all (a worker or itself).
    assert 100.0 < run["parent_rss_MB"] <= run["max_process_rss_MB"] < 4000.0
    assert run["peak_tree_rss_MB"] >= run["max_process_rss_MB"] * 0.5
    text = bench.format_scale(
        {
            "jobs": 2,
            "limit_s": 600.0,
            "base": run,
            "large": run,
            "parent_rss_ratio": 1.0,
            "max_process_rss_ratio": 1.0,
            "peak_tree_rss_ratio": 1.0,
            "machine_ceiling": 1.5,
        }
    )
    assert "the sweep's process" in text and "EXTRAPOLATED" in text and "PASS" in text
    table = pd.read_csv(tmp_path / "sweep100" / "sweep_mujoco.csv")
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "sweep100" / "sweep_mujoco.parquet"), table)


@pytest.mark.slow
def test_reference_sweep_runs_with_its_solver_imported_lazily(tmp_path):
    from tests.helpers import hillmt

    out = hillmt("sweep", "--engine", "reference", "--dt", "1e-3", "--out", str(tmp_path), "--no-progress")
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(tmp_path / "sweep_reference.csv")
    assert len(table) == 45 and (table.status == "ok").all() and table.peak_mt_power_W.gt(0.0).all()


def test_default_batches_stop_growing_with_the_sweep():
    """A parallel sweep's batches, so its memory, are the same size at 1,000 conditions as at 100,000."""
    from hillmt_mj.sweeps.execute import DEFAULT_BATCH_SIZE, default_batch_size

    assert default_batch_size(45) == DEFAULT_BATCH_SIZE  # one batch holds the paper grid
    assert default_batch_size(100_000) == DEFAULT_BATCH_SIZE
    assert default_batch_size(100, n_jobs=2) == 13  # eight batches: four for each worker
    assert default_batch_size(3, n_jobs=2) == 1
    assert default_batch_size(100, scheduler="tcp://x:8786") == 13
    small, large = default_batch_size(1_000, n_jobs=2), default_batch_size(100_000, n_jobs=2)
    assert large == DEFAULT_BATCH_SIZE
    assert 0.95 * large <= small <= large


@pytest.mark.parametrize(
    ("conditions", "finished", "measured"),
    [(100_000, True, True), (100_000, False, False), (10_000, True, False)],
)
def test_the_scale_report_says_measured_only_for_100000_conditions_run_to_the_end(
    conditions, finished, measured
):
    from hillmt_mj.studies.bench import bench

    def run(n, wall_s, done):
        rss = {"parent_rss_MB": 350.0, "max_process_rss_MB": 350.0, "peak_tree_rss_MB": 900.0}
        return {"conditions": n, "runs_done": done, "wall_s": wall_s, "finished": done == n, **rss}

    large = run(conditions, 550.0, conditions if finished else conditions // 2)
    text = bench.format_scale(
        {
            "jobs": 2,
            "limit_s": 550.0,
            "base": run(1000, 9.0, 1000),
            "large": large,
            "parent_rss_ratio": 1.1,
            "max_process_rss_ratio": 1.1,
            "peak_tree_rss_ratio": 1.0,
            "machine_ceiling": 1.8,
        }
    )
    assert ("100000 conditions measured: 9.2 min (PASS" in text) == measured
    assert ("EXTRAPOLATED" in text) == (not measured)
