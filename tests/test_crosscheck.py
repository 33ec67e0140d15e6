"""`hillmt crosscheck`: OpenSim 4.6 as the outside reference (issue 30, item 5).

The fast tests build the OpenSim side on one condition and check what it is
(the load's mapping onto the muscle line, the excitation and its floor, the
starting equilibrium, the prescribed L(t)), and that `import hillmt_mj` never
imports opensim. The slow test reruns the whole crosscheck and checks the
committed docs/crosscheck against it.
"""

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from hillmt_mj.physics import degroote
from hillmt_mj.studies.crosscheck import opensim_side, unit

ROOT = pathlib.Path(__file__).resolve().parent.parent
UNIT = unit.Unit()


def test_import_hillmt_mj_does_not_import_opensim():
    code = "import sys, hillmt_mj, hillmt_mj.cli; assert 'opensim' not in sys.modules, 'opensim imported'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_load_on_the_muscle_line_has_the_pulleys_energy():
    """x = y / EMA: the plate's kinetic energy and drag power, written in the MT coordinate y."""
    load = unit.Load(mass_kg=3e-3, beta_kg_per_m=0.025, ema=0.05)
    y_dot = 0.37  # MT shortening velocity (m/s)
    x_dot = y_dot / load.ema
    assert 0.5 * load.slider_mass_kg * y_dot**2 == pytest.approx(0.5 * load.mass_kg * x_dot**2, rel=1e-14)
    assert load.slider_drag_kg_per_m * y_dot**3 == pytest.approx(load.beta_kg_per_m * x_dot**3, rel=1e-14)
    # Eq. 1 with Eq. 4: F EMA - beta x'^2 = m x''; in y: F = m/EMA^2 y'' + beta/EMA^3 y'^2.
    force, y_ddot = 2.0, 11.0
    assert (
        force * load.ema - load.beta_kg_per_m * x_dot** 2 - load.mass_kg * y_ddot / load.ema
        == pytest.approx(
            load.ema * (force - load.slider_mass_kg * y_ddot - load.slider_drag_kg_per_m * y_dot**2),
            rel=1e-12,
        )
    )


def test_paper_loads_are_the_papers_grid():
    from hillmt_mj.params import paper_grid

    loads = unit.paper_loads()
    assert len(loads) == 45
    assert [(lo.mass_kg, lo.beta_kg_per_m, lo.ema) for lo in loads] == [
        (p.mass_kg, p.beta_kg_per_m, p.ema) for p in paper_grid()
    ]


def test_our_loads_run_as_each_would_alone_and_in_two_threads_as_in_one():
    """The batch's loads share no element: each run is its own alone, to the belts' solver round-off.

    Measured: 1.2e-11 of the peak MT power at most over the 45 loads.
    """
    from hillmt_mj.studies.crosscheck import compare, ours

    loads = unit.paper_loads()[6:10]
    batch = ours.run_loads(UNIT, loads)
    for load, run in zip(loads, batch, strict=True):
        alone = ours.run_loads(UNIT, [load])[0]
        assert compare.mt_power_W(alone).max() > 1e-3  # it moved
        for column in ("tendon_force_N", "fiber_length_m", "mt_velocity_m_per_s"):
            np.testing.assert_allclose(
                run[column], alone[column], rtol=1e-9, atol=1e-9 * np.abs(alone[column]).max()
            )
    threaded = ours.run_loads(UNIT, loads, threads=2)
    for one, two in zip(batch, threaded, strict=True):
        np.testing.assert_allclose(two["tendon_force_N"], one["tendon_force_N"], rtol=1e-9, atol=1e-12)


@pytest.fixture(scope="module")
def built_load():
    load = unit.Load(mass_kg=3e-3, beta_kg_per_m=0.25, ema=0.05)
    built = opensim_side.build_load(UNIT, load)
    state = opensim_side._initial_state(built)
    return load, built, state


def test_the_opensim_load_is_the_mapped_slider(built_load):
    load, built, state = built_load
    model = built.model
    body = model.getBodySet().get("load")
    assert body.getMass() == pytest.approx(load.mass_kg / load.ema**2, rel=1e-15)
    assert model.getGravity().get(1) == 0.0
    drag = model.getForceSet().get("drag")
    built.coordinate.setSpeedValue(state, -0.2)
    model.realizeDynamics(state)
    osim = opensim_side.import_opensim()
    drag = osim.ExpressionBasedCoordinateForce.safeDownCast(drag)
    assert drag.getForceMagnitude(state) == pytest.approx(
        load.beta_kg_per_m / load.ema**3 * 0.2 * 0.2, rel=1e-12
    )
    built.coordinate.setSpeedValue(state, 0.0)
    # The muscle's path is the coordinate: its length and speed.
    assert built.muscle.getLength(state) == pytest.approx(built.coordinate.getValue(state), rel=1e-15)


def test_the_opensim_muscle_is_the_unit_with_its_floor(built_load):
    _, built, state = built_load
    m = built.muscle
    assert m.get_min_control() == 0.0
    assert m.getConcreteClassName() == "DeGrooteFregly2016Muscle"
    assert m.get_tendon_compliance_dynamics_mode() == "explicit"
    assert (m.get_max_isometric_force(), m.get_optimal_fiber_length()) == (
        UNIT.f_max_N,
        UNIT.optimal_fiber_length_m,
    )
    assert m.get_tendon_slack_length() == UNIT.tendon_slack_length_m
    assert m.get_max_contraction_velocity() == UNIT.max_contraction_velocity_L_opt_per_s
    assert UNIT.max_contraction_velocity_L_opt_per_s * UNIT.optimal_fiber_length_m == pytest.approx(
        0.18, rel=1e-15
    )
    # F_max / k of the paper's SEE (8 mm) at 4.9% strain.
    assert UNIT.tendon_slack_length_m * 0.049 == pytest.approx(10.0 / 1250.0, rel=1e-15)
    assert m.getActivation(state) == unit.ACTIVATION_FLOOR


def test_the_opensim_unit_starts_in_force_equilibrium_by_our_law(built_load):
    """equilibrateMuscles' tendon force is F_max (a f_L f_V(0) + f_PE) at its fibre length, by our kernels."""
    _, built, state = built_load
    built.model.realizeDynamics(state)
    m = built.muscle
    assert m.getLength(state) == pytest.approx(UNIT.rest_mt_length_m, rel=1e-15)
    fiber_norm = m.getFiberLength(state) / UNIT.optimal_fiber_length_m
    expected = degroote.fiber_force_kernel(unit.ACTIVATION_FLOOR, fiber_norm, 0.0, UNIT.f_max_N, 0.6, 0.0)
    assert m.getTendonForce(state) == pytest.approx(expected, rel=1e-6)
    kt = degroote.tendon_stiffness_kernel(UNIT.tendon_strain_at_f_max)
    lt = (UNIT.rest_mt_length_m - m.getFiberLength(state)) / UNIT.tendon_slack_length_m
    assert m.getTendonForce(state) == pytest.approx(
        UNIT.f_max_N * degroote.tendon_force_length_kernel(lt, kt), rel=1e-9
    )


def test_the_opensim_excitation_is_the_bursts_over_the_floor():
    trajectory = unit.TRAJECTORIES[2]  # three bursts
    built = opensim_side.build_prescribed(UNIT, trajectory)
    controller = built.model.getControllerSet().get("excitation")
    osim = opensim_side.import_opensim()
    function = osim.PrescribedController.safeDownCast(controller).get_ControlFunctions(0).get(0)
    for t in np.arange(0.0, trajectory.t_end_s, 5e-4) + 2.5e-4:  # between the samples: no edge ties
        on = any(onset < t < onset + duration for onset, duration in trajectory.bursts)
        assert function.calcValue(osim.Vector(1, float(t))) == (1.0 if on else unit.ACTIVATION_FLOOR)


@pytest.mark.parametrize("trajectory", unit.TRAJECTORIES, ids=lambda t: t.name)
def test_the_opensim_prescribed_length_is_the_trajectory(trajectory):
    built = opensim_side.build_prescribed(UNIT, trajectory)
    osim = opensim_side.import_opensim()
    function = built.coordinate.getPrescribedFunction()
    times = np.linspace(0.0, trajectory.t_end_s, 401)
    theirs = np.array([function.calcValue(osim.Vector(1, float(t))) for t in times])
    np.testing.assert_allclose(theirs, trajectory.length_m(times, UNIT.rest_mt_length_m), rtol=0, atol=1e-10)
    if trajectory.step_m:  # the step is the ramp: quintic and C2 at its ends
        mid = 0.5 * (trajectory.step_start_s + trajectory.step_end_s)
        assert float(trajectory.length_m(mid, 0.0)) == pytest.approx(0.5 * trajectory.step_m, rel=1e-14)
    if trajectory.amplitude_m:
        half = 0.5 / trajectory.frequency_Hz
        assert float(trajectory.length_m(half, 0.0)) == pytest.approx(2 * trajectory.amplitude_m, rel=1e-14)
    assert float(trajectory.length_m(0.0, 0.0)) == 0.0  # at rest


def test_an_opensim_twitch_runs_and_is_sampled_every_millisecond():
    samples, end = opensim_side.run_prescribed(UNIT, unit.TRAJECTORIES[0])
    assert end == "t_end"
    np.testing.assert_allclose(np.diff(samples["time_s"]), 1e-3, rtol=1e-9)
    assert samples["time_s"][-1] == pytest.approx(unit.TRAJECTORIES[0].t_end_s)
    np.testing.assert_allclose(samples["mt_length_m"], UNIT.rest_mt_length_m, rtol=1e-12)
    # The twitch rises well above the floor's force and falls back towards it.
    force = samples["tendon_force_N"]
    assert force.max() > 5 * force[0] and force[-1] < 0.2 * force.max()
    assert math.isclose(samples["activation"][0], unit.ACTIVATION_FLOOR)


def test_crosscheck_without_opensim_is_one_line_and_status_2(tmp_path):
    code = (
        "import sys; sys.modules['opensim'] = None\n"  # as if the extra were not installed
        "from hillmt_mj.cli import main\n"
        f"sys.exit(main(['crosscheck', '--out', {str(tmp_path / 'out')!r}]))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "hillmt: error: crosscheck needs OpenSim 4.6: pip install 'hillmt_mj[opensim]' (or -e '.[opensim]')"
    ]
    assert not (tmp_path / "out").exists()


# --- The committed docs/crosscheck ------------------------------------------------------------
COMMITTED = ROOT / "docs" / "crosscheck"


def _committed():
    from hillmt_mj.studies.crosscheck import study

    return study.read_tables(COMMITTED)


def test_committed_report_is_what_render_writes_from_the_committed_tables():
    from hillmt_mj.studies.crosscheck import report, study

    prescribed, loads, timing = _committed()
    figures = study.figure_names(prescribed, loads)
    assert all((COMMITTED / name).is_file() for name in figures)
    text = report.render(prescribed, loads, timing, figures=figures)
    assert text == (COMMITTED / "CROSSCHECK.md").read_text()


def test_committed_report_says_what_writes_it():
    from hillmt_mj.studies import generated

    first = (COMMITTED / "CROSSCHECK.md").read_text().splitlines()[0]
    assert first == generated.header("crosscheck", "docs/crosscheck")
    readme = (COMMITTED / "README.md").read_text()
    assert "hillmt crosscheck --out docs/crosscheck" in readme and "do not edit by hand" in readme


def test_committed_tables_meet_the_issues_targets():
    from hillmt_mj.studies.crosscheck import compare, report

    prescribed, loads, timing = _committed()
    assert list(prescribed["trajectory"]) == [t.name for t in unit.TRAJECTORIES]
    assert (prescribed["force_error_of_peak"] <= compare.FORCE_TOL_OF_PEAK).all()
    assert len(loads) == 45
    assert [(r.mass_kg, r.beta_kg_per_m, r.ema) for r in loads.itertuples()] == [
        (lo.mass_kg, lo.beta_kg_per_m, lo.ema) for lo in unit.paper_loads()
    ]
    assert (loads["class_ours"] == loads["class_opensim"]).all()
    assert (loads[["peak_mt_power_error", "amplification_error"]].abs() <= compare.METRIC_RTOL).all().all()
    assert report.targets_met(prescribed, loads)
    # Every run compared over a window of OpenSim's that reaches past its peak MT power.
    assert set(loads["opensim_end"]) <= set(opensim_side.END_REASONS)
    assert set(timing["side"]) >= {"opensim", "hillmt_mj"}


def test_the_verdict_misses_a_single_class_or_a_large_error():
    from hillmt_mj.studies.crosscheck import report

    prescribed, loads, _ = _committed()
    assert report.targets_met(prescribed, loads)
    flipped = loads.copy()
    flipped.loc[3, "class_ours"] = (
        "attenuating" if flipped.loc[3, "class_opensim"] != "attenuating" else "between"
    )
    assert not report.targets_met(prescribed, flipped)
    off = loads.copy()
    off.loc[7, "amplification_error"] = 0.0051
    assert not report.targets_met(prescribed, off)
    wide = prescribed.copy()
    wide.loc[1, "force_error_of_peak"] = 0.0051
    assert not report.targets_met(wide, loads)


def test_the_power_limit_is_the_largest_power_of_the_force_velocity_curve():
    from hillmt_mj.studies.crosscheck import compare

    x = np.linspace(0.0, 1.0, 100001)
    power = x * np.array([degroote.force_velocity_kernel(-v) for v in x])
    assert compare.power_limit(UNIT)[1] == pytest.approx(x[np.argmax(power)], abs=2e-5)
    v_max = UNIT.max_contraction_velocity_L_opt_per_s * UNIT.optimal_fiber_length_m
    assert compare.power_limit_W(UNIT) == pytest.approx(UNIT.f_max_N * v_max * power.max(), rel=1e-9)


@pytest.mark.slow
def test_the_whole_crosscheck_reruns_to_the_committed_tables(tmp_path):
    """Both sides run again (not the timing); the tables are the committed ones, the report renders."""
    import pandas as pd

    from hillmt_mj.studies.crosscheck import study

    outcome = study.run(tmp_path, progress=lambda line: None, with_timing=False)
    assert outcome.met
    prescribed, loads, timing = study.read_tables(tmp_path)
    assert timing is None
    committed_prescribed, committed_loads, _ = _committed()
    for ran, committed in ((prescribed, committed_prescribed), (loads, committed_loads)):
        assert list(ran.columns) == list(committed.columns)
        numeric = ran.select_dtypes("number").columns
        pd.testing.assert_frame_equal(ran.drop(columns=numeric), committed.drop(columns=numeric))
        # Printed to 10 digits; the last digits may move with the machine's floating point.
        np.testing.assert_allclose(ran[numeric], committed[numeric], rtol=1e-7, atol=1e-15)
    for name in study.figure_names(prescribed, loads):
        assert (tmp_path / name).is_file()
    assert (tmp_path / "CROSSCHECK.md").read_text().startswith("<!-- Generated by `hillmt crosscheck")
