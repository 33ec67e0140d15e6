"""`hillmt myo --validate`: every converted myoLeg muscle against OpenSim 4.6 on one recorded gait.

Fast: the error measure on hand values; the committed report and figure come
from the committed tables; the gait stays in the joints' ranges and on the
knee's equalities, is periodic after its fade-in with the left leg half a
cycle behind, and its speeds are its angles' and lengths' derivatives; a unit
OpenSim's muscle is not is refused; OpenSim's spline-prescribed slider
follows the recorded MT length and speed; a unit with the same parameters
agrees within the target and one with its tendon strain 2% off does not (so
the comparison can fail); a two-muscle run tables a converted and an
unconvertible muscle. Slow: the whole validation rerun reproduces the
committed table.
"""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np
import pandas as pd
import pytest

from hillmt_mj.studies.crosscheck.compare import FORCE_TOL_OF_PEAK
from hillmt_mj.studies.myo import gait, validate, validate_opensim, validate_report, validate_study

ROOT = pathlib.Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs" / "myo"
#: The spline's fit to the recorded samples: MT length (m) at the knots, and the speed (m/s)
#: against MuJoCo's tendon velocity (a natural cubic spline through 1 ms knots of a 1 Hz motion).
SPLINE_LENGTH_TOL_M = 1e-9
SPLINE_SPEED_TOL_M_PER_S = 1e-5


def test_the_force_error_is_the_worst_and_rms_difference_over_the_peak():
    worst, rms = validate.force_errors(np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 1.0, 4.0, 2.0]), 4.0)
    assert worst == pytest.approx(2.0 / 4.0)
    assert rms == pytest.approx(np.sqrt((0 + 0 + 4 + 1) / 4) / 4.0)


def test_the_errors_are_taken_where_both_sides_have_a_sample():
    theirs = {"time_s": np.arange(7) * 1e-3, "tendon_force_N": np.arange(7.0)}
    # Ours every 2 ms and past OpenSim's end: compared at 0, 2, 4, 6 ms only.
    ours = {"time_s": np.arange(5) * 2e-3, "tendon_force_N": np.array([0.0, 2.0, 4.0, 6.0, 99.0])}
    f_ours, f_theirs = validate.on_common_samples("m", ours, theirs)
    np.testing.assert_array_equal(f_ours, [0.0, 2.0, 4.0, 6.0])
    np.testing.assert_array_equal(f_theirs, [0.0, 2.0, 4.0, 6.0])
    shifted = {**ours, "time_s": ours["time_s"] + 1e-3}
    with pytest.raises(ValueError, match="one time base"):
        validate.on_common_samples("m", shifted, theirs)


def test_committed_report_is_what_the_code_renders_from_the_committed_tables():
    assert (COMMITTED / validate.REPORT).read_text() == validate_report.render(COMMITTED)


def test_committed_report_has_a_row_per_myoleg_muscle_and_each_says_within_or_why_not():
    table = pd.read_csv(COMMITTED / validate.TABLE, keep_default_na=False, na_values=[""])
    report = (COMMITTED / validate.REPORT).read_text()
    rows = [line for line in report.splitlines() if line.startswith("| ") and not line.startswith("| muscle")]
    assert len(rows) == len(table) == 80
    assert int(table["converted"].sum()) == 78
    assert set(table.loc[~table["converted"], "muscle"]) == {"glmax3_r", "glmax3_l"}
    for row, (_, entry) in zip(rows, table.iterrows(), strict=True):
        assert row.startswith(f"| {entry['muscle']} |")
        assert row.rstrip(" |").endswith(validate_report.verdict(entry).rstrip())
    converted = table[table["converted"]]
    within = converted["force_error_max_of_peak"] <= FORCE_TOL_OF_PEAK
    assert (within == converted["within_tolerance"]).all()


def test_committed_figure_is_drawn_from_the_committed_tables(tmp_path):
    from hillmt_mj.analysis import myo_validation

    paths = myo_validation.make(COMMITTED, tmp_path, target_of_peak=FORCE_TOL_OF_PEAK)
    assert [pathlib.Path(p).name for p in paths] == list(myo_validation.FIGURES)
    assert all((COMMITTED / name).is_file() for name in myo_validation.FIGURES)


@pytest.fixture(scope="module")
def leg():
    pytest.importorskip("myo_sim")
    return validate.units(["soleus_r", "vasmed_r"])  # an ankle and a knee muscle (the equalities)


def test_the_gait_stays_in_range_on_the_knee_equalities_and_starts_at_rest(leg):
    import mujoco

    _, _, native = leg
    t = np.linspace(0.0, gait.T_END_S, 241)
    angles = gait.joint_angles(t)
    assert all(abs(dq[0]) == 0.0 for _, dq in angles.values())
    data = mujoco.MjData(native)
    for k in range(0, len(t), 40):
        data.qpos[:], data.qvel[:] = gait.pose(native, {n: (q[k], dq[k]) for n, (q, dq) in angles.items()})
        mujoco.mj_forward(native, data)
        equality = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert np.max(np.abs(data.efc_pos[equality])) < 1e-12
        assert np.max(np.abs(data.efc_vel[equality])) < 1e-12
    with pytest.raises(ValueError, match="outside its range"):
        gait.pose(native, {"knee_angle_r": (-0.1, 0.0)})


def test_the_gait_is_periodic_after_its_fade_in_and_the_left_leg_half_a_cycle_behind():
    period = gait.GAIT_PERIOD_S
    t = gait.RAMP_S + np.linspace(0.0, period, 50)
    now, later, left_later = (
        gait.joint_angles(t),
        gait.joint_angles(t + period),
        gait.joint_angles(t + period / 2),
    )
    for name in gait.JOINT_HARMONICS:
        np.testing.assert_allclose(now[name + "_r"][0], later[name + "_r"][0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(now[name + "_r"][0], left_later[name + "_l"][0], rtol=0, atol=1e-12)
        assert np.ptp(now[name + "_r"][0]) > 0.1  # every driven joint moves (rad)


def test_the_gait_speeds_are_its_angles_derivatives():
    t = np.linspace(0.0, gait.T_END_S, 1201)
    h = 1e-6
    angles, ahead, behind = gait.joint_angles(t), gait.joint_angles(t + h), gait.joint_angles(t - h)
    for name, (_, dq) in angles.items():
        np.testing.assert_allclose(dq, (ahead[name][0] - behind[name][0]) / (2 * h), rtol=0, atol=1e-6)


def test_the_recorded_tendon_speed_is_its_lengths_derivative(leg):
    _, muscles, native = leg
    t = np.arange(0.0, gait.T_END_S, 0.05)
    h = 1e-6
    lengths, speeds = gait.record(native, list(muscles), t)
    ahead, _ = gait.record(native, list(muscles), t + h)
    behind, _ = gait.record(native, list(muscles), t - h)
    assert np.all(np.ptp(lengths, axis=0) > 1e-3)  # each MT length moves by millimetres
    np.testing.assert_allclose(speeds, (ahead - behind) / (2 * h), rtol=0, atol=1e-6)


def test_a_unit_that_opensims_muscle_is_not_is_refused(leg):
    _, muscles, _ = leg
    m = muscles["soleus_r"]
    validate.refuse_unlike_opensim("soleus_r", m)
    with pytest.raises(ValueError, match="OpenSim's muscle needs"):
        validate.refuse_unlike_opensim("soleus_r", dataclasses.replace(m, activation_dynamics="mujoco"))
    with pytest.raises(ValueError, match="not above the unit's floor"):
        validate.refuse_unlike_opensim(
            "soleus_r", dataclasses.replace(m, min_activation=validate.EXCITATION.tone)
        )


def test_opensim_follows_the_recorded_length_and_agrees_and_a_wrong_tendon_does_not(leg):
    pytest.importorskip("opensim")
    _, muscles, native = leg
    name = "soleus_r"
    m = muscles[name]
    step_times = np.arange(round(gait.T_END_S / validate.TIMESTEP_S) + 1) * validate.TIMESTEP_S
    lengths, speeds = gait.record(native, [name], step_times)
    ours = validate.run_ours({name: m}, lengths, speeds)[name]
    sample = slice(None, None, validate.STUDY_HOST.sample_every)
    case = validate_opensim.Case(
        name=name,
        unit=validate.opensim_unit(m),
        activation_time_constant_s=m.activation_time_constant_s,
        deactivation_time_constant_s=m.deactivation_time_constant_s,
        time_s=step_times[sample],
        mt_length_m=lengths[sample, 0],
    )
    stiffer = dataclasses.replace(
        case,
        unit=dataclasses.replace(case.unit, tendon_strain_at_f_max=0.98 * case.unit.tendon_strain_at_f_max),
    )
    (same, end), (wrong, _) = validate_opensim.run_all(
        [case, stiffer], validate.EXCITATION, t_end_s=gait.T_END_S
    )
    assert end == "t_end"
    np.testing.assert_allclose(same["time_s"], ours["time_s"], atol=1e-9)
    np.testing.assert_allclose(same["mt_length_m"], lengths[sample, 0], rtol=0, atol=SPLINE_LENGTH_TOL_M)
    np.testing.assert_allclose(
        same["mt_velocity_m_per_s"], speeds[sample, 0], rtol=0, atol=SPLINE_SPEED_TOL_M_PER_S
    )
    np.testing.assert_allclose(ours["mt_length_m"], lengths[sample, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(same["activation"], ours["activation"], rtol=0, atol=1e-6)
    peak = np.max(np.abs(same["tendon_force_N"]))
    assert np.max(np.abs(ours["tendon_force_N"] - same["tendon_force_N"])) / peak <= FORCE_TOL_OF_PEAK
    assert np.max(np.abs(ours["tendon_force_N"] - wrong["tendon_force_N"])) / peak > FORCE_TOL_OF_PEAK


def test_run_all_refuses_muscles_with_other_activation_constants(leg):
    _, muscles, _ = leg
    m = muscles["soleus_r"]
    case = validate_opensim.Case(
        name="soleus_r",
        unit=validate.opensim_unit(m),
        activation_time_constant_s=m.activation_time_constant_s,
        deactivation_time_constant_s=m.deactivation_time_constant_s,
        time_s=np.zeros(1),
        mt_length_m=np.zeros(1),
    )
    other = dataclasses.replace(case, activation_time_constant_s=2 * m.activation_time_constant_s)
    with pytest.raises(ValueError, match="one pair of activation constants"):
        validate_opensim.run_all([case, other], validate.EXCITATION, t_end_s=gait.T_END_S)


def test_a_two_muscle_run_tables_a_converted_and_an_unconvertible_muscle(tmp_path):
    pytest.importorskip("myo_sim")
    pytest.importorskip("opensim")
    result = validate.simulate(["soleus_r", "glmax3_r"], traced=("soleus_r",), progress=lambda line: None)
    committed = pd.read_csv(COMMITTED / validate.TABLE, keep_default_na=False, na_values=[""])
    table = result.table.set_index("muscle")
    assert list(table.index) == ["glmax3_r", "soleus_r"]  # the model's order
    assert set(result.table.columns) == set(committed.columns)
    assert not table.loc["glmax3_r", "converted"] and "tendon slack length" in table.loc["glmax3_r", "reason"]
    assert table.loc["soleus_r", "within_tolerance"]
    # myoLeg's own integrator is Euler: "auto" takes the implicit unit step there (control/plan.py).
    assert table.loc["soleus_r", "host_step_unit_step"] == "implicit"
    mine = committed.set_index("muscle").loc["soleus_r"]
    assert table.loc["soleus_r", "force_error_max_of_peak"] == pytest.approx(
        mine["force_error_max_of_peak"], rel=1e-3
    )
    assert set(result.traces["muscle"]) == {"soleus_r"}


@pytest.mark.slow
def test_rerun_reproduces_the_committed_table(tmp_path):
    pytest.importorskip("myo_sim")
    pytest.importorskip("opensim")
    validate_study.run(tmp_path, progress=lambda line: None)
    now = pd.read_csv(tmp_path / validate.TABLE, keep_default_na=False, na_values=[""])
    committed = pd.read_csv(COMMITTED / validate.TABLE, keep_default_na=False, na_values=[""])
    assert list(now.columns) == list(committed.columns)
    assert now["muscle"].tolist() == committed["muscle"].tolist()
    for column in committed.columns:
        if column.startswith("force_error") or column == "activation_error_max":
            # The errors, to 1% of the target: OpenSim's adaptive steps may differ by round-off.
            np.testing.assert_allclose(now[column], committed[column], rtol=0, atol=1e-2 * FORCE_TOL_OF_PEAK)
        elif pd.api.types.is_float_dtype(committed[column]):
            np.testing.assert_allclose(now[column], committed[column], rtol=1e-5, err_msg=column)
        else:
            assert now[column].tolist() == committed[column].tolist(), column
    assert (tmp_path / validate.REPORT).read_text() == validate_report.render(tmp_path)
