"""The installed `hillmt` console script, run as a user would."""

import json

import pandas as pd
import pytest

from hillmt_mj.sim.metrics import NAMES
from tests.helpers import hillmt


def test_simulate_json_trace_and_plot(tmp_path):
    trace, plot = tmp_path / "t.csv", tmp_path / "p.png"
    out = hillmt(
        "simulate",
        "--mass",
        "0.003",
        "--beta",
        "0.00025",
        "--ema",
        "0.025",
        "--json",
        "--trace",
        str(trace),
        "--plot",
        str(plot),
    )
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)
    assert set(NAMES) <= set(row)
    assert row["mass_kg"] == 0.003 and row["engine"] == "mujoco"
    assert row["classification"] == "amplifying"
    frame = pd.read_csv(trace)
    assert {"time_s", "activation", "mt_force_N", "mt_power_W", "see_power_W", "drag_power_W"} <= set(frame)
    assert frame["time_s"].iloc[-1] == pytest.approx(0.6)
    assert plot.stat().st_size > 10_000


def test_simulate_reference_engine_text_output():
    out = hillmt("simulate", "--mass", "0.03", "--beta", "2.5", "--ema", "0.025", "--engine", "reference")
    assert out.returncode == 0, out.stderr
    assert "classification" in out.stdout and "attenuating" in out.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--mass", "0", "--beta", "0.25", "--ema", "0.1"], "--mass"),
        (["--mass", "nan", "--beta", "0.25", "--ema", "0.1"], "--mass"),
        (["--mass", "0.003", "--beta", "abc", "--ema", "0.1"], "--beta"),
        (["--mass", "0.003", "--beta", "0.25", "--ema", "1.5"], "--ema"),
        (["--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--engine", "bullet"], "--engine"),
        (["--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--onset", "0.55"], "t_end"),
        (["--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--dt", "-1"], "--dt"),
        (["--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--trace", "/no/such/dir/t.csv"], "--trace"),
    ],
)
def test_bad_input_is_one_line_and_status_2(args, message):
    out = hillmt("simulate", *args)
    assert out.returncode == 2
    assert message in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert "Traceback" not in out.stderr
