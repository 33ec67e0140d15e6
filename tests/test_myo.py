"""`hillmt myo`: the paper's question at the human ankle (myoLeg's triceps surae, compliant)."""

import pathlib

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.analysis import myo as figures
from hillmt_mj.params import Params
from hillmt_mj.studies.myo import report, study
from tests.helpers import hillmt

COMMITTED = pathlib.Path(__file__).resolve().parents[1] / "docs" / "myo"
#: The rerun against the committed tables: the same code on the same MuJoCo agrees to round-off;
#: this leaves room for another CPU's last bits (powers in W, angles in rad, forces in N).
RERUN_RTOL = 1e-5
RERUN_ATOL = 1e-6


def test_committed_report_is_what_the_code_renders_from_the_committed_tables():
    assert (COMMITTED / study.REPORT).read_text() == report.render(COMMITTED)


def test_committed_figures_are_drawn_from_the_committed_tables(tmp_path):
    for name in figures.FIGURES:
        assert (COMMITTED / name).stat().st_size > 0
    runs = pd.read_csv(COMMITTED / "runs.csv")
    fig = figures.draw_amplification(runs)
    lines = {ln.get_label(): ln for ln in fig.axes[0].get_lines() if not ln.get_label().startswith("_")}
    assert len(lines) == runs.groupby(["load", "start_ankle_rad"]).ngroups
    for (load, q0), rows in runs.groupby(["load", "start_ankle_rad"]):
        line = lines[f"{load}, start {q0:g} rad"]
        np.testing.assert_array_equal(line.get_ydata(), rows["amplification"].to_numpy())
        np.testing.assert_array_equal(line.get_xdata(), 100 * rows["tendon_strain_at_f_max"].to_numpy())
    paths = figures.make(COMMITTED, tmp_path)
    assert sorted(pathlib.Path(p).name for p in paths) == sorted(figures.FIGURES)


def test_switch_strain_by_hand():
    rows = pd.DataFrame({"tendon_strain_at_f_max": [0.02, 0.04, 0.06], "amplification": [1.2, 1.1, 0.9]})
    # 1.1 -> 0.9 between 4% and 6%: crosses 1 halfway.
    assert report.switch_strain(rows) == pytest.approx(0.05)
    assert report.switch_strain(rows.assign(amplification=[1.2, 1.1, 1.05])) is None


def test_committed_loads_carry_the_paper_central_groups_over():
    loads = pd.read_csv(COMMITTED / "loads.csv").set_index("quantity")["value"]
    p = Params()
    # The paper's central condition, by hand: 3 g, beta 0.025 kg/m, EMA 0.05, F_max 10 N, V_max 0.18 m/s.
    mu = 3e-3 / 0.05**2 * 0.18 / (10.0 * 0.1)
    delta = 0.025 / 0.05**3 * 0.18**2 / 10.0
    assert (p.f_max_N, p.v_max_m_per_s, p.duration_s) == (10.0, 0.18, 0.1)
    assert loads["mu"] == pytest.approx(mu, rel=1e-6)
    assert loads["delta"] == pytest.approx(delta, rel=1e-6)
    names = ("soleus_r", "gasmed_r", "gaslat_r")
    tau = sum(loads[f"{n}_f_max_N"] * loads[f"{n}_moment_arm_m"] for n in names)
    omega = sum(loads[f"{n}_f_max_N"] * loads[f"{n}_v_max_m_per_s"] for n in names) / tau
    radius, burst = loads["forefoot_radius_m"], loads["burst_s"]
    inertia = loads["foot_inertia_kg_m2"] + loads["forefoot_mass_kg"] * radius**2
    assert inertia * omega / (tau * burst) == pytest.approx(mu, rel=1e-5)
    assert loads["forefoot_beta_kg_per_m"] * radius**3 * omega**2 / tau == pytest.approx(delta, rel=1e-5)
    # The mapping's soleus (issue 31's checked numbers).
    assert loads["soleus_r_f_max_N"] == pytest.approx(5322.19, abs=0.01)


def test_committed_reference_check_covers_each_load_and_unit_within_half_a_percent():
    checks = pd.read_csv(COMMITTED / "check.csv")
    assert sorted(set(zip(checks["load"], checks["unit"], strict=True))) == sorted(
        (load, unit) for load in ("inertial", "fluid") for unit in ("soleus_r", "gasmed_r", "gaslat_r")
    )
    errors = checks[["force_N_error", "ce_length_m_error", "ce_power_W_error"]].to_numpy()
    assert (errors <= 0.005).all() and checks["passed"].all()


def test_myo_without_out_is_a_usage_error():
    done = hillmt("myo")
    assert done.returncode == 2
    assert "--out" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.slow
def test_rerun_reproduces_the_committed_tables(tmp_path):
    pytest.importorskip("myo_sim")
    done = hillmt("myo", "--out", str(tmp_path), "--no-progress")
    assert done.returncode == 0, done.stderr
    assert "wrote" in done.stdout
    for name in study.TABLES:
        now, committed = pd.read_csv(tmp_path / name), pd.read_csv(COMMITTED / name)
        assert list(now.columns) == list(committed.columns), name
        assert len(now) == len(committed), name
        for column in committed.columns:
            if pd.api.types.is_numeric_dtype(committed[column]) and committed[column].dtype != bool:
                np.testing.assert_allclose(
                    now[column],
                    committed[column],
                    rtol=RERUN_RTOL,
                    atol=RERUN_ATOL,
                    err_msg=f"{name}:{column}",
                )
            else:
                assert now[column].tolist() == committed[column].tolist(), f"{name}:{column}"
    assert (tmp_path / study.REPORT).read_text() == report.render(tmp_path)


def test_the_study_s_ankle_is_one_joint_pushed_by_the_triceps_alone_and_starts_in_equilibrium():
    pytest.importorskip("myo_sim")
    import mujoco

    from hillmt_mj.sim.unit_state import unit_state
    from hillmt_mj.studies.myo import ankle, runs

    model, table = ankle.build(load="inertial", strain=0.06, mass_kg=10.0)
    assert model.nq == model.nv == 1 and model.joint(0).name == "ankle_angle_r"
    assert model.neq == 0 and not model.opt.gravity.any()
    assert (model.opt.integrator, model.opt.timestep) == (mujoco.mjtIntegrator.mjINT_RK4, 2.5e-4)
    assert sorted(table["actuator"]) == sorted(ankle.TRICEPS)
    # Nothing but the units acts: no actuator left with MuJoCo's muscle gain.
    assert not (model.actuator_gaintype == mujoco.mjtGain.mjGAIN_MUSCLE).any()
    assert model.body(ankle.LOAD_BODY).mass[0] == 10.0
    data = runs.start(model)
    assert data.qpos[0] == runs.START_ANKLE_RAD
    for name in ankle.TRICEPS:
        state = unit_state(model, data, name + "/", driven=True)  # as the Controller would step it
        # Passive force held by the tendon: the fibre does not move at the start.
        assert state.force_N > 0.0
        assert abs(state.ce_velocity_m_per_s) < 1e-9
