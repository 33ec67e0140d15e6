"""The muscle extensions beyond the paper in the integrators, the model file and the console script.

The laws by hand and their held-plate closed forms: tests/test_extension_laws.py.
Here: the work state against the integral of the traces' CE power, engine
against reference with each extension on, compiled against numpy, off
against the paper model bit for bit, the MJCF numerics, and `hillmt simulate`.
"""

import json

import mujoco
import numpy as np
import pandas as pd
import pytest

import hillmt_mj
from hillmt_mj.model import files, numerics, pulley, readback
from hillmt_mj.params import Muscle, Params
from hillmt_mj.sim import mjstep, reference
from hillmt_mj.sim.metrics import summarize, worst_scaled_error
from hillmt_mj.sim.runs import run_many
from hillmt_mj.sim.states import domain_error
from hillmt_mj.sim.traces import derive
from hillmt_mj.sweeps import sweep
from tests.helpers import BOTH, DEACTIVATION, FORCE_LENGTH, hillmt

EXTENSIONS = {"force_length": FORCE_LENGTH, "deactivation": DEACTIVATION, "both": BOTH}
#: A spread of the paper's grid: amplifying, the Xenopus point, attenuating.
# Runs to t_end with force-length on (lighter, drag-free loads end at the CE's minimum length).
SPREAD = (
    Params(mass_kg=3e-3, beta_kg_per_m=2.5e-2, ema=0.025),
    Params(),
    Params(mass_kg=30e-3, beta_kg_per_m=2.5, ema=0.025),
)


# --- energy bookkeeping ---------------------------------------------------------


@pytest.mark.parametrize("engine_name", ["mujoco", "reference"])
def test_work_state_is_the_integral_of_positive_ce_power(engine_name):
    p = Params(**DEACTIVATION)
    states = mjstep.simulate([p])[0] if engine_name == "mujoco" else reference.simulate(p, sample_dt_s=1e-4)
    trace = derive(states)
    positive = np.maximum(trace.ce_power_W, 0.0)
    integral = np.concatenate(
        [[0.0], np.cumsum(0.5 * (positive[1:] + positive[:-1]) * np.diff(trace.time_s))]
    )
    assert states.ce_work_J[-1] > 1e-3
    np.testing.assert_allclose(states.ce_work_J, integral, rtol=2e-3, atol=1e-7)
    assert np.all(np.diff(states.ce_work_J) >= 0.0)


def test_the_work_state_stays_zero_with_deactivation_off():
    states = mjstep.simulate([Params(**FORCE_LENGTH)])[0]
    np.testing.assert_array_equal(states.ce_work_J, 0.0)


# --- the integrators ----------------------------------------------------------------


@pytest.mark.parametrize("name", list(EXTENSIONS))
def test_engine_agrees_with_the_reference_with_the_extension_on(name):
    conditions = [p.replace(**EXTENSIONS[name]) for p in SPREAD]
    ours = run_many(conditions, engine_name="mujoco")
    truth = run_many(conditions, engine_name="reference")
    for p, e, r in zip(conditions, ours, truth, strict=True):
        assert worst_scaled_error(e.metrics, r.metrics) <= 1.0, (p, e.metrics, r.metrics)
        assert e.metrics.classification == r.metrics.classification


@pytest.mark.slow
@pytest.mark.parametrize("name", list(EXTENSIONS))
def test_engine_agrees_with_the_reference_on_all_45_with_the_extension_on(name, paper_conditions):
    conditions = [p.replace(**EXTENSIONS[name]) for p in paper_conditions]
    dt = mjstep.DEFAULT_TIMESTEP_S
    states = mjstep.simulate(conditions, timestep_s=dt)
    worst = 0.0
    for p, s in zip(conditions, states, strict=True):
        # Every condition gives a result: a contraction ends at the CE's minimum length (`states.within_run`).
        r = reference.simulate(p, sample_dt_s=dt)
        assert domain_error(s) is None and s.end_reason == r.end_reason, p
        ours, truth = summarize(derive(s)), summarize(derive(r))
        worst = max(worst, worst_scaled_error(ours, truth))
        assert ours.classification == truth.classification
    assert worst <= 1.0


def test_compiled_and_numpy_paths_are_bit_identical_with_the_extensions_on():
    conditions = [p.replace(**ext) for p in SPREAD for ext in EXTENSIONS.values()] + [Params()]
    ours = mjstep.simulate(conditions, timestep_s=2.5e-4, compiled=True)
    plain = mjstep.simulate(conditions, timestep_s=2.5e-4, compiled=False)
    for a, b in zip(ours, plain, strict=True):
        for field in ("activation", "ce_length_m", "ce_work_J", "mt_length_m", "load_velocity_m_per_s"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_off_is_the_paper_model_bit_for_bit_whatever_the_extensions_parameters():
    idle = {
        "optimal_length_m": 0.05,
        "fl_shape": 0.2,
        "start_length_ratio": 1.3,
        "deactivation_coefficient": 3.0,
    }
    conditions = list(SPREAD)
    for compiled in (True, False):
        plain = mjstep.simulate(conditions, compiled=compiled)
        idled = mjstep.simulate([p.replace(**idle) for p in conditions], compiled=compiled)
        for a, b in zip(plain, idled, strict=True):
            for field in ("activation", "ce_length_m", "mt_length_m", "load_velocity_m_per_s"):
                np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    a, b = reference.simulate(SPREAD[1]), reference.simulate(SPREAD[1].replace(**idle))
    np.testing.assert_array_equal(a.ce_length_m, b.ce_length_m)
    np.testing.assert_array_equal(derive(a).mt_power_W, derive(b).mt_power_W)


def test_each_extension_changes_the_run():
    base = run_many([Params()], engine_name="mujoco")[0].metrics
    for name, ext in EXTENSIONS.items():
        on = run_many([Params(**ext)], engine_name="mujoco")[0].metrics
        assert on.peak_force_N < base.peak_force_N, name


# --- the MJCF numerics and a unit on a host's joint ------------------------------


def test_the_numerics_carry_the_extensions():
    p = Params(**BOTH, optimal_length_m=0.03, fl_shape=0.3)
    m = pulley.build_model(p)
    assert numerics.read_params(m) == p
    assert m.numeric("hillmt_force_length").data[0] == 1.0
    (unit,) = readback.find_units(m)
    assert unit.muscle == p.muscle
    assert m.actuator_dyntype[unit.actuator] == mujoco.mjtDyn.mjDYN_USER  # its rates: the Controller's
    assert unit.work_adr == m.actuator_actadr[unit.actuator] + 2  # the CE work, its third state


def test_a_switch_numeric_must_be_0_or_1():
    m = pulley.build_model()
    m.numeric("hillmt_force_length").data[0] = 0.5
    with pytest.raises(files.ModelError, match="switch and must be 0 or 1"):
        numerics.read_params(m)


def test_a_unit_on_a_host_joint_carries_the_extensions():
    spec = mujoco.MjSpec()
    body = spec.worldbody.add_body(name="arm")
    body.add_joint(name="hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    body.add_geom(size=[0.01, 0, 0], mass=0.01)
    m_in = Muscle(force_length=True, start_length_ratio=0.9, shortening_deactivation=True)
    hillmt_mj.attach(spec, prefix="u/", params=m_in, joint="hinge", moment_arm_m=0.005)
    (unit,) = readback.find_units(spec.compile())
    assert unit.muscle == m_in


# --- the console script ---------------------------------------------------------------


def _simulate(*flags):
    out = hillmt("simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--json", *flags)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def test_cli_flags_reach_the_model():
    paper = _simulate()
    assert "force_length" not in paper  # a paper run prints only the paper's inputs
    fl = _simulate(
        "--force-length", "--optimal-length", "0.02", "--fl-shape", "0.45", "--start-length-ratio", "1.1"
    )
    assert fl["force_length"] is True and fl["start_length_ratio"] == 1.1
    want = run_many([Params(**FORCE_LENGTH)])[0].metrics
    assert fl["peak_mt_power_W"] == want.peak_mt_power_W
    sd = _simulate("--shortening-deactivation", "--deactivation-coefficient", "2")
    assert sd["shortening_deactivation"] is True and sd["deactivation_coefficient"] == 2.0
    assert sd["peak_mt_power_W"] == run_many([Params(**DEACTIVATION)])[0].metrics.peak_mt_power_W


@pytest.mark.parametrize(
    ("flag", "value"),
    [
        ("--optimal-length", "0"),
        ("--fl-shape", "-1"),
        ("--start-length-ratio", "nan"),
        ("--deactivation-coefficient", "-0.5"),
        ("--fl-shape", "wide"),
    ],
)
def test_cli_bad_extension_values_are_one_line_errors(flag, value):
    out = hillmt("simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", flag, value)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and flag in out.stderr
    assert "Traceback" not in out.stderr


def test_cli_switches_take_no_value():
    out = hillmt("simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--force-length", "1")
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr.count("\n") == 1


# --- sweep grid files ----------------------------------------------------------------


def test_a_grid_file_sets_the_extensions(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text("[grid]\nema = [0.1]\nforce_length = [false, true]\nstart_length_ratio = [1.0, 1.2]\n")
    values = sweep.read_grid(path)
    assert values["force_length"] == [False, True]
    jobs = sweep.grid_jobs(values)
    assert [(j.params.force_length, j.params.start_length_ratio) for j in jobs] == [
        (False, 1.0),
        (False, 1.2),
        (True, 1.0),
        (True, 1.2),
    ]
    assert sweep.extension_columns(jobs) == ("force_length", "start_length_ratio")
    cols = sweep.columns(jobs)
    at = cols.index("t_end_s")
    assert cols[at + 1 : at + 3] == ("force_length", "start_length_ratio")
    paper = sweep.grid_jobs(sweep.paper_grid_values())
    assert sweep.extension_columns(paper) == () and sweep.columns(paper) == sweep.COLUMNS


@pytest.mark.parametrize("spec", ["force_length = [1, 0]", "force_length = []", "fl_shape = [true]"])
def test_a_grid_file_with_bad_extension_values_is_refused(tmp_path, spec):
    path = tmp_path / "g.toml"
    path.write_text(f"[grid]\n{spec}\n")
    with pytest.raises(sweep.GridError) as err:
        sweep.read_grid(path)
    assert "\n" not in str(err.value)


def test_a_sweep_of_the_extensions_records_them_in_its_table(tmp_path):
    path = tmp_path / "g.toml"
    path.write_text("[grid]\nmass_kg = [0.003, 0.03]\nforce_length = [false, true]\ndynamic_ema = true\n")
    out = hillmt(
        "sweep", "--grid", str(path), "--out", str(tmp_path / "out"), "--dt", "5e-5", "--no-progress"
    )
    assert out.returncode == 0, out.stderr
    table = pd.read_csv(tmp_path / "out" / "sweep_mujoco.csv")
    after_inputs = table.columns[table.columns.get_loc("t_end_s") + 1 : table.columns.get_loc("engine")]
    assert list(after_inputs) == ["force_length", "dynamic_ema"]  # only what the grid sets
    assert table["force_length"].tolist() == [False, True, False, True]
    assert table["dynamic_ema"].all()
    # The row of the run with force-length on is what the engine gives for that condition.
    row = table.iloc[3]
    p = Params(mass_kg=0.03, force_length=True, dynamic_ema=True)
    (s,) = mjstep.simulate([p], timestep_s=5e-5, warn_unvalidated=False)
    assert summarize(derive(s)).peak_mt_power_W == pytest.approx(row["peak_mt_power_W"], rel=1e-9)
