"""A unit on a host's spatial tendon (`attach(tendon=...)`), both laws: MuJoCo's length and moment arms,
the start in equilibrium, the refusals, and the reference driven by the recorded MT length.

The host (tests/tendon_host.py) is two hinges whose flexor wraps a cylinder at the elbow.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.model import files, pulley, readback
from hillmt_mj.model.numerics import read_muscle
from hillmt_mj.params import Muscle
from hillmt_mj.physics import degroote, unit_law
from hillmt_mj.physics import muscle as muscle_law
from hillmt_mj.sim import mjstep, unit_state
from hillmt_mj.testing import assert_matches_reference, assert_unit_matches_reference
from tests.tendon_host import degroote_flexor, flexor_length_m, host_spec

L0 = flexor_length_m()
#: A De Groote unit whose fibre is near L_opt at qpos0: the rest between tendon and fibre.
DEGROOTE = degroote_flexor()
PAPER = Muscle(f_max_N=5.0)
BURST = hillmt_mj.Bursts(0.02, 0.1)


def _model(muscle: Muscle, *, prefix: str = "m/", armature: float | None = None) -> mujoco.MjModel:
    spec = host_spec(armature=armature)
    hillmt_mj.attach(spec, prefix=prefix, tendon="flexor", params=muscle)
    return spec.compile()


def _run(model, *, qvel=(0.0, 0.0), t_end_s: float = 0.2, compiled: bool = True):
    d = mujoco.MjData(model)
    d.qvel[:] = qvel
    controller = hillmt_mj.Controller(model, excitation={"m/": BURST}, compiled=compiled)
    return mjstep.record(model, d, controller, t_end_s=t_end_s)


@pytest.mark.parametrize("muscle", [PAPER, DEGROOTE], ids=["paper", "degroote"])
def test_the_unit_is_one_actuator_on_the_host_s_tendon(muscle):
    model = _model(muscle)
    flexor = model.tendon("flexor").id
    actuator = model.actuator("m/" + files.PREFIX + files.UNIT_ACTUATOR)
    assert model.actuator_trntype[actuator.id] == mujoco.mjtTrn.mjTRN_TENDON
    assert model.actuator_trnid[actuator.id, 0] == flexor
    assert model.nu == 1 and model.na == 3 and model.ntendon == 2  # no placeholder tendon left
    (unit,) = readback.find_units(model)
    assert unit.tendon == flexor and unit.actuator == actuator.id
    assert (unit.activation_adr, unit.ce_adr, unit.work_adr) == (0, 1, 2) and unit.store_adr == 0
    assert unit.mt_rest_length_m == model.tendon_length0[flexor]
    assert read_muscle(model, prefix="m/") == muscle


@pytest.mark.parametrize("muscle", [PAPER, DEGROOTE], ids=["paper", "degroote"])
def test_the_mt_length_and_joint_torques_are_mujoco_s_over_a_moving_run(muscle):
    """L_MT = MuJoCo's tendon length to 1e-12 m; each joint's torque = moment arm x force to 1e-9 N m."""
    model = _model(muscle)
    recording = _run(model, qvel=(0.5, 1.0), t_end_s=0.3)
    states = recording.unit_states()["m/"]
    qpos, qvel, act = recording
    flexor = model.tendon("flexor").id
    d = mujoco.MjData(model)
    controller = hillmt_mj.Controller(model)
    arms, forces = [], []
    with hillmt_mj.installed(controller, d):
        for k in range(0, len(qpos), 50):
            d.qpos[:], d.qvel[:], d.act[:] = qpos[k], qvel[k], act[k]
            d.ctrl[:] = 0.0
            d.ctrl[model.actuator("m/hillmt_mtu").id] = states["excitation"][k]
            mujoco.mj_forward(model, d)
            assert abs(states["mt_length_m"][k] - d.ten_length[flexor]) <= 1e-12
            arm = unit_state.tendon_moment_arms(model, d, flexor)
            force = states["force_N"][k]
            np.testing.assert_allclose(d.qfrc_actuator, -force * arm, rtol=0, atol=1e-9)
            assert d.actuator_force[model.actuator("m/hillmt_mtu").id] == pytest.approx(-force, abs=1e-12)
            arms.append(arm.copy())
            forces.append(force)
    arms = np.array(arms)
    # The run means something: the unit pulls, and the cylinder changes both moment arms with the pose.
    assert max(forces) > 0.15 * muscle.f_max_N
    assert np.ptp(arms[:, 0]) > 1e-3 and np.ptp(arms[:, 1]) > 1e-3


def test_a_fixed_host_tendon_works_too():
    spec = host_spec()
    hillmt_mj.attach(spec, prefix="m/", tendon="elbow_fixed", params=PAPER)
    model = spec.compile()
    (unit,) = readback.find_units(model)
    assert unit.tendon == model.tendon("elbow_fixed").id
    recording = _run(model, qvel=(0.0, -1.0), t_end_s=0.1)
    assert recording.unit_states()["m/"]["force_N"].max() > 0.0


def test_the_compiled_and_numpy_callbacks_give_the_same_bits_for_both_laws():
    spec = host_spec()
    hillmt_mj.attach(spec, prefix="m/", tendon="flexor", params=DEGROOTE)
    with pytest.warns(UserWarning, match="driven already"):
        hillmt_mj.attach(spec, prefix="p/", tendon="flexor", params=PAPER)
    model = spec.compile()
    runs = []
    for compiled in (True, False):
        d = mujoco.MjData(model)
        d.qvel[:] = (1.0, 3.0)
        controller = hillmt_mj.Controller(model, excitation={"m/": BURST, "p/": BURST}, compiled=compiled)
        runs.append(mjstep.record(model, d, controller, t_end_s=0.05))
    for a, b in zip(runs[0], runs[1], strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    ("muscle", "qvel", "timestep_s"),
    [(DEGROOTE, (-0.5, -1.0), 1e-4), (PAPER, (0.5, 1.0), 5e-5)],
    ids=["degroote", "paper"],
)
def test_the_unit_matches_the_reference_driven_by_its_recorded_mt_length(muscle, qvel, timestep_s):
    """Under prescribed joint motion (hinges of 10 kg m^2, set moving), on a multi-body host: within 0.5%.

    The paper law's massless CE at activation 0 yields at its cap as soon as the MT lengthens
    (docs/model.md), so its run shortens the MT first: its SEE goes slack, and the instant the
    CE takes the slack up is a kink that RK4 meets at first order; at 1e-4 s the CE power is
    0.54% off there (0.26% at 5e-5 s, 0.16% at 2.5e-5 s), so it runs at 5e-5 s.
    """
    model = _model(muscle, armature=10.0)
    model.opt.timestep = timestep_s
    recording = _run(model, qvel=qvel, t_end_s=0.2)
    states = recording.unit_states()["m/"]
    assert np.ptp(states["mt_length_m"]) > 0.003 and states["force_N"].max() > 0.2 * muscle.f_max_N
    result = assert_unit_matches_reference(model, recording, "m/", tolerance=0.005)
    assert set(result.errors) == {"force_N", "ce_length_m", "ce_power_W"}
    assert max(result.errors.values()) < 0.005
    # A run of another unit (a V_max 10% higher) fails: the check can fail.
    other = _model(Muscle(**{**muscle.__dict__, "v_max_m_per_s": muscle.v_max_m_per_s * 1.1}), armature=10.0)
    other.opt.timestep = timestep_s
    with pytest.raises(AssertionError, match="differs from the reference"):
        assert_unit_matches_reference(model, _run(other, qvel=qvel, t_end_s=0.2), "m/", tolerance=0.005)


def test_a_degroote_unit_on_its_own_tendon_matches_the_reference_on_its_absolute_mt_length():
    """On joints (its own fixed tendon, which measures changes only), the unit's MT length is absolute.

    The reference is driven by the tendon's measured length and the law's MT offset
    (`unit_law`), not by `UnitState.mt_length_m`, which already holds that offset.
    """
    spec = host_spec(armature=10.0)
    muscle = Muscle(**{**DEGROOTE.__dict__, "mt_length_at_rest_m": L0})
    hillmt_mj.attach(
        spec, prefix="m/", joint=("shoulder", "elbow"), moment_arm_m=(0.01, 0.012), params=muscle
    )
    model = spec.compile()
    recording = _run(model, qvel=(-0.5, -1.0), t_end_s=0.2)
    states = recording.unit_states()["m/"]
    # At qpos0 the MT is its given rest length; it then follows -sum r_i q_i (m).
    qpos, _, _ = recording
    expected = L0 - (0.01 * qpos[:, 0] + 0.012 * qpos[:, 1])
    np.testing.assert_allclose(states["mt_length_m"], expected, rtol=0, atol=1e-12)
    assert states["force_N"].max() > 0.2 * muscle.f_max_N
    result = assert_unit_matches_reference(model, recording, "m/", tolerance=0.005)
    assert max(result.errors.values()) < 0.005


def test_the_check_runs_a_given_mjdata_too():
    model = _model(DEGROOTE, armature=10.0)
    d = mujoco.MjData(model)
    d.qvel[:] = (-0.5, -1.0)
    result = assert_unit_matches_reference(
        model, d, "m/", clock=hillmt_mj.Params(onset_s=0.02, duration_s=0.1, t_end_s=0.2), tolerance=0.005
    )
    assert result.passed


# -- the start -----------------------------------------------------------------


def _first_step_ce_speed(model) -> float:
    """The CE's |rate| (m/s) at the first RK4 stage from qpos0 at activation 0 (the others see the limb move).

    Each of the four stages is below V_max too."""
    (unit,) = readback.find_units(model)
    d = mujoco.MjData(model)
    speeds = []

    def watch(m, data):
        speeds.append(abs(data.userdata[unit.store_adr + 1]))  # the CE's rate

    controller = hillmt_mj.Controller(model, then=watch)
    with hillmt_mj.installed(controller, d):
        mujoco.mj_step(model, d)
    assert len(speeds) >= 4 and max(speeds) <= unit.muscle.v_max_m_per_s
    return speeds[0]


@pytest.mark.parametrize("muscle", [PAPER, DEGROOTE], ids=["paper", "degroote"])
def test_at_qpos0_and_activation_0_no_ce_moves_faster_than_v_max_whatever_the_rest_length_s_rounding(muscle):
    model = _model(muscle)
    assert _first_step_ce_speed(model) <= 1e-9 * muscle.v_max_m_per_s
    # Saved and read back: the rest length numeric holds 6 digits, off MuJoCo's own by ~1e-7 m
    # (the rounding that sent a prototype's CE off at 10 V_max); the unit reads MuJoCo's.
    saved = mujoco.MjSpec.from_string(mujoco.MjSpec.to_xml(_spec_of(muscle))).compile()
    (unit,) = readback.find_units(saved)
    rest = float(saved.numeric("m/hillmt_mt_rest_length").data[0])
    assert rest != saved.tendon_length0[unit.tendon]
    assert _first_step_ce_speed(saved) <= 1e-6 * muscle.v_max_m_per_s


def test_a_joint_unit_s_start_reads_mujoco_s_rest_length_too():
    spec = host_spec()
    spec.joint("elbow").ref = 0.3  # a rest length of -r ref that MuJoCo's sum may round otherwise
    hillmt_mj.attach(
        spec, prefix="m/", joint=("shoulder", "elbow"), moment_arm_m=(0.011, 0.0071), params=PAPER
    )
    model = mujoco.MjSpec.from_string(spec.to_xml()).compile()
    (unit,) = readback.find_units(model)
    assert unit.mt_rest_length_m == model.tendon_length0[unit.tendon]
    assert _first_step_ce_speed(model) == 0.0


def _spec_of(muscle):
    spec = host_spec()
    hillmt_mj.attach(spec, prefix="m/", tendon="flexor", params=muscle)
    return spec


def test_a_degroote_unit_starts_in_force_equilibrium_at_qpos0():
    model = _model(DEGROOTE)
    (unit,) = readback.find_units(model)
    d = mujoco.MjData(model)
    # Outside a Controller's block the unit is inert (no force); driven, as a Controller steps it:
    assert hillmt_mj.unit_state(model, d, "m/").force_N == 0.0
    state = hillmt_mj.unit_state(model, d, "m/", driven=True)
    # The tendon carries the fibre's floor-activated and passive force, along the tendon.
    assert state.force_N > 0.0 and abs(state.ce_velocity_m_per_s) <= 1e-9 * DEGROOTE.v_max_m_per_s
    assert state.see_stretch_m > 0.0 and unit.fiber_length0_m + 0.0 == state.ce_length_m
    assert state.mt_length_m == pytest.approx(L0, abs=1e-15)


@pytest.mark.parametrize("pennation", [0.0, 0.4])
def test_the_rest_fiber_length_balances_the_tendon(pennation):
    muscle = Muscle(**{**DEGROOTE.__dict__, "pennation_at_optimal_rad": pennation})
    fiber = unit_law.rest_fiber_length(muscle, L0)
    rates = unit_law.rates(L0, 0.0, fiber, 0.0, unit_law.parameters(muscle, 0.0))
    assert abs(rates[1]) <= 1e-9 * muscle.v_max_m_per_s and rates[2] > 0.0


# -- bad input: one line, nothing changed ------------------------------------------


def _refused(spec, match, error=ValueError, **kwargs):
    before = spec.to_xml()
    with pytest.raises(error, match=match) as info:
        hillmt_mj.attach(spec, prefix="m/", **kwargs)
    assert "\n" not in str(info.value)
    assert spec.to_xml() == before


def test_tendon_goes_with_neither_joint_nor_moment_arm():
    spec = host_spec()
    _refused(spec, "tendon= goes alone", tendon="flexor", joint="elbow", params=PAPER)
    _refused(spec, "tendon= goes alone", tendon="flexor", moment_arm_m=0.01, params=PAPER)


def test_an_unknown_tendon_is_refused_naming_the_host_s():
    _refused(host_spec(), r"no tendon 'flexr'.*\['flexor', 'elbow_fixed'\]", files.ModelError, tendon="flexr")


def test_no_equilibrium_at_qpos0_is_refused_naming_the_lengths():
    long_slack = Muscle(**{**DEGROOTE.__dict__, "tendon_slack_length_m": L0 - 0.001})
    _refused(
        host_spec(),
        rf"MT length {L0:.6g} m is shorter than the tendon slack length",
        tendon="flexor",
        params=long_slack,
    )
    paper = Muscle(tendon_slack_length_m=L0 + 0.01)
    _refused(host_spec(), "not longer than the tendon slack length", tendon="flexor", params=paper)
    # On joints, the MT length at rest is the modeller's (default: L_s + L_opt cos alpha_opt).
    short = Muscle(**{**DEGROOTE.__dict__, "mt_length_at_rest_m": DEGROOTE.tendon_slack_length_m + 0.001})
    _refused(
        host_spec(), "shorter than the tendon slack length", joint="elbow", moment_arm_m=0.01, params=short
    )
    _refused(host_spec(), "mt_length_at_rest_m goes with joint=", tendon="flexor", params=short)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"law": "degroote"}, "law must be one of 'paper', 'degroote2016', got 'degroote'"),
        ({"tendon_slack_length_m": 0.0}, "tendon_slack_length_m must be a finite number > 0"),
        ({"tendon_slack_length_m": -0.1}, "tendon_slack_length_m must be a finite number > 0"),
        ({"pennation_at_optimal_rad": np.pi / 2}, r"pennation_at_optimal_rad must be below pi/2"),
        ({"activation_dynamics": "thelen"}, "activation_dynamics must be one of"),
        ({"optimal_fiber_length_m": None}, "law='degroote2016' needs optimal_fiber_length_m"),
        ({"force_length": True}, "the paper law's extensions only"),
        ({"min_activation": 0.0}, "min_activation must be in"),
    ],
)
def test_a_bad_muscle_is_refused_in_one_line(change, match):
    with pytest.raises(ValueError, match=match) as info:
        Muscle(**{**DEGROOTE.__dict__, **change})
    assert "\n" not in str(info.value)


def test_a_tendon_driven_already_gets_a_one_line_warning_naming_it():
    spec = host_spec()
    spec.add_actuator(name="motor", target="flexor", trntype=mujoco.mjtTrn.mjTRN_TENDON)
    with pytest.warns(UserWarning, match="tendon 'flexor' is driven already by actuator 'motor'") as caught:
        hillmt_mj.attach(spec, prefix="m/", tendon="flexor", params=PAPER)
    assert len(caught) == 1 and "\n" not in str(caught[0].message)
    assert caught[0].filename == __file__  # it points at the attach call
    # A second unit on it is named too.
    with pytest.warns(UserWarning, match="'m/hillmt_mtu'"):
        hillmt_mj.attach(host_spec_with(spec), prefix="n/", tendon="flexor", params=PAPER)


def host_spec_with(spec):
    spec.delete(spec.actuator("motor"))
    return spec


def test_without_a_controller_the_unit_on_a_tendon_is_inert():
    model = _model(DEGROOTE)
    recording = _run(model, qvel=(0.0, 0.0), t_end_s=0.05)
    d = mujoco.MjData(model)
    d.qpos[:], d.qvel[:], d.act[:] = recording[0][-1], recording[1][-1], recording[2][-1]
    d.ctrl[model.actuator("m/hillmt_mtu").id] = 1.0
    d.userdata[:] = [3.0, -4.0, 5.0, -5.0]  # rates and a force left in userdata are never applied
    mujoco.mj_forward(model, d)
    assert np.all(d.actuator_force == 0.0) and np.all(d.qfrc_actuator == 0.0) and not d.act_dot.any()


def test_the_law_s_defaults_are_opensim_s_as_physics_degroote_cites_them():
    m = Muscle()
    assert m.tendon_strain_at_f_max == degroote.DEFAULT_TENDON_STRAIN_AT_F_MAX
    assert m.passive_strain_at_f_max == degroote.DEFAULT_PASSIVE_STRAIN_AT_F_MAX
    assert m.activation_time_constant_s == degroote.DEFAULT_ACTIVATION_TIME_CONSTANT_S
    assert m.deactivation_time_constant_s == degroote.DEFAULT_DEACTIVATION_TIME_CONSTANT_S
    assert m.law == "paper" and m.activation_dynamics == "paper"  # the paper's unit unless asked


def test_a_degroote_unit_s_numerics_read_back_and_a_bad_law_index_is_refused():
    spec = _spec_of(Muscle(**{**DEGROOTE.__dict__, "pennation_at_optimal_rad": 0.2, "fiber_damping": 0.05}))
    model = spec.compile()
    assert read_muscle(model, prefix="m/") == Muscle(
        **{**DEGROOTE.__dict__, "pennation_at_optimal_rad": 0.2, "fiber_damping": 0.05}
    )
    spec.numeric("m/hillmt_law").data = [2.0]
    with pytest.raises(files.ModelError, match="names a law by its index in paper, degroote2016"):
        read_muscle(spec.compile(), prefix="m/")


#: Every option of the law on: pennation, fibre damping with no activation floor, De Groote's activation.
DEGROOTE_ALL = Muscle(
    **{
        **DEGROOTE.__dict__,
        "pennation_at_optimal_rad": 0.3,
        "fiber_damping": 0.1,
        "min_activation": 0.0,
        "activation_dynamics": "degroote2016",
    }
)


@pytest.mark.parametrize(
    ("residual", "active"), [(0.3, 0.5), (-0.2, 0.4), (0.5, 0.0), (0.9, 1.0), (2.0, 0.7)]
)
def test_the_damped_force_balance_is_solved(residual, active):
    v = unit_law.fiber_velocity_norm_kernel(residual, active, 0.1)
    balance = active * degroote.force_velocity_kernel(v) + 0.1 * v
    assert balance == pytest.approx(residual, abs=1e-12)
    # Past the speed cap, the cap (the undamped law's too).
    assert unit_law.fiber_velocity_norm_kernel(residual + 5.0, active, 0.1) <= unit_law.MAX_SPEED_NORM
    assert unit_law.fiber_velocity_norm_kernel(10.0, 0.0, 0.5) == unit_law.MAX_SPEED_NORM


def test_every_option_of_the_law_runs_alike_in_both_callbacks_and_matches_the_reference():
    model = _model(DEGROOTE_ALL, armature=10.0)
    runs = [_run(model, qvel=(-0.5, -1.0), t_end_s=0.2, compiled=c) for c in (True, False)]
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)
    result = assert_unit_matches_reference(model, runs[0], "m/", tolerance=0.005)
    assert max(result.errors.values()) < 0.005
    # De Groote's activation rises faster than Eq. 7's: 30 ms into the burst 0.71, where Eq. 7 is at
    # 1.6 (1 - exp(-0.3)) = 0.41.
    activation = runs[0].unit_states()["m/"]["activation"]
    assert activation[np.searchsorted(runs[0].time_s, 0.05)] > 0.6


#: The paper's unit as a De Groote muscle: V_max 0.18 m/s = 10 L_opt/s, and the tendon's stretch at
#: F_max (0.049 L_s) the paper SEE's, F_max / k = 8 mm.
PAPER_AS_DEGROOTE = {"law": "degroote2016", "optimal_fiber_length_m": 0.018, "tendon_slack_length_m": 0.163}


def test_a_degroote_unit_drives_the_paper_s_load_as_the_reference_does():
    conditions = [
        hillmt_mj.Params(mass_kg=3e-3, beta_kg_per_m=0.25, ema=0.1, **PAPER_AS_DEGROOTE),
        hillmt_mj.Params(mass_kg=30e-3, beta_kg_per_m=2.5, ema=0.05, **PAPER_AS_DEGROOTE),
    ]
    result = assert_matches_reference(conditions, timestep_s=1e-4)
    assert result.worst and all(w.scaled_error <= 1.0 for w in result.worst)
    model = pulley.build_model(conditions[0])
    (unit,) = readback.find_units(model)
    assert unit.fiber_length0_m == pytest.approx(0.018, rel=0.05)
    assert unit.mt_offset_m == pytest.approx(0.163 + 0.018, rel=1e-12)


@pytest.mark.parametrize("activation", [0.0, 0.5])
def test_the_rest_fiber_length_balances_the_tendon_by_the_published_curves(activation):
    """Far from L_opt (a long slack length leaves the fibre at about 0.6 L_opt), pennated: the tendon's
    force equals the fibre's along it, each from physics/degroote.py's public curves."""
    m = Muscle(**{**DEGROOTE.__dict__, "tendon_slack_length_m": L0 - 0.0165, "pennation_at_optimal_rad": 0.3})
    fiber = unit_law.rest_fiber_length(m, L0, activation=activation)
    assert 0.5 < fiber / m.optimal_fiber_length_m < 0.7
    cos_alpha = degroote.cos_pennation(fiber, optimal_fiber_length_m=0.03, pennation_at_optimal_rad=0.3)
    tendon = degroote.tendon_force(
        L0 - fiber * cos_alpha, tendon_slack_length_m=m.tendon_slack_length_m, f_max_N=10.0
    )
    active = max(activation, m.min_activation) * degroote.active_force_length(
        fiber, optimal_fiber_length_m=0.03
    )
    passive = degroote.passive_force_length(fiber, optimal_fiber_length_m=0.03)
    assert tendon == pytest.approx(10.0 * cos_alpha * (active + passive), rel=1e-9)


@pytest.mark.parametrize("muscle", [DEGROOTE, DEGROOTE_ALL], ids=["defaults", "every_option"])
def test_the_numpy_controller_matches_the_reference_on_the_recorded_length(muscle):
    model = _model(muscle, armature=10.0)
    recording = _run(model, qvel=(-0.5, -1.0), t_end_s=0.15, compiled=False)
    assert recording.unit_states()["m/"]["force_N"].max() > 0.2 * muscle.f_max_N
    assert max(assert_unit_matches_reference(model, recording, "m/", tolerance=0.005).errors.values()) < 0.005


def test_the_energy_stored_in_the_tendon_is_the_integral_of_its_force():
    from scipy.integrate import quad

    m = DEGROOTE
    slack = m.tendon_slack_length_m
    lengths = slack * np.array([0.98, 1.0, 1.01, 1.03, 1.049])
    energy = unit_law.tendon_energy(m, lengths)

    def force(length):
        return float(degroote.tendon_force(length, tendon_slack_length_m=slack, f_max_N=m.f_max_N))

    for length, value in zip(lengths, energy, strict=True):
        expected = quad(force, slack, length, epsabs=0.0, epsrel=1e-12)[0] if length > slack else 0.0
        assert value == pytest.approx(expected, rel=1e-10, abs=0.0)
    assert energy[-1] > 0.0


@pytest.mark.parametrize("muscle", [DEGROOTE, DEGROOTE_ALL], ids=["defaults", "every_option"])
def test_the_unit_s_rates_are_its_published_curves_composed(muscle):
    """`rates_kernel` against the composition written out from degroote.py's and muscle.py's public laws,
    with a nonzero MT offset (a unit on its own tendon) and a fibre away from L_opt."""
    fiber0, offset, change, tendon_length, a, u = 0.027, 0.004, -0.002, L0 - 0.004, 0.3, 1.0
    rate, fiber_rate, force = unit_law.rates(
        tendon_length, a, change, u, unit_law.parameters(muscle, fiber0, offset)
    )
    fiber = fiber0 + change
    alpha = muscle.pennation_at_optimal_rad
    cos_alpha = float(
        degroote.cos_pennation(fiber, optimal_fiber_length_m=0.03, pennation_at_optimal_rad=alpha)
    )
    tendon = tendon_length + offset - fiber * cos_alpha
    expected_force = float(
        degroote.tendon_force(tendon, tendon_slack_length_m=muscle.tendon_slack_length_m, f_max_N=10.0)
    )
    assert force == pytest.approx(expected_force, rel=1e-12)
    # The fibre's force along the tendon at that velocity balances the tendon's.
    along = float(
        degroote.fiber_force(
            max(a, muscle.min_activation),
            fiber,
            float(fiber_rate),
            f_max_N=10.0,
            optimal_fiber_length_m=0.03,
            max_contraction_velocity_L_opt_per_s=muscle.v_max_m_per_s / 0.03,
            fiber_damping=muscle.fiber_damping,
        )
    )
    assert along * cos_alpha == pytest.approx(expected_force, rel=1e-9)
    if muscle.activation_dynamics == "degroote2016":
        expected_rate = degroote.activation_rate(u, a)
    else:
        expected_rate = muscle_law.activation_rate(u, a, a=muscle.act_a_s, b=muscle.act_b)
    assert rate == pytest.approx(float(expected_rate), rel=1e-12)


def test_a_unit_on_its_own_tendon_starts_with_the_fibre_at_l_opt_along_the_slack_tendon():
    """On joints or the paper's load the MT length at rest defaults to L_s + L_opt cos(alpha_opt)."""
    m = Muscle(**{**DEGROOTE_ALL.__dict__, "optimal_length_m": 0.05})  # the paper law's L_opt is not used
    fiber, offset = unit_law.at_rest(m, 0.002, own_tendon=True)
    assert offset == pytest.approx(m.tendon_slack_length_m + 0.03 * np.cos(0.3) - 0.002, rel=1e-14)
    assert fiber == unit_law.rest_fiber_length(m, offset + 0.002)
    given = Muscle(**{**m.__dict__, "mt_length_at_rest_m": m.tendon_slack_length_m + 0.025})
    assert unit_law.at_rest(given, 0.002, own_tendon=True)[1] == pytest.approx(
        given.mt_length_at_rest_m - 0.002
    )
    # On a host's tendon, the tendon is the MT.
    assert unit_law.at_rest(m, L0, own_tendon=False) == (unit_law.rest_fiber_length(m, L0), 0.0)


def test_units_of_either_law_on_joints_are_one_actuator_each_with_their_own_words():
    spec = host_spec()
    hillmt_mj.attach(
        spec, prefix="m/", joint=("shoulder", "elbow"), moment_arm_m=(0.01, 0.008), params=DEGROOTE
    )
    hillmt_mj.attach(spec, prefix="p/", joint="elbow", moment_arm_m=0.01, params=PAPER)
    model = spec.compile()
    degroote_unit, paper_unit = readback.find_units(model)
    assert degroote_unit.actuator == model.actuator("m/hillmt_mtu").id and model.nu == 2
    assert (degroote_unit.store_adr, paper_unit.store_adr, model.nuserdata) == (0, 4, 8)
    assert degroote_unit.mt_offset_m == pytest.approx(DEGROOTE.tendon_slack_length_m + 0.03, rel=1e-12)
    recording = _run(model, t_end_s=0.06)
    assert recording.unit_states()["m/"]["force_N"].max() > 0.5


def test_the_paper_law_with_a_modeller_s_lengths_starts_its_fibre_at_the_slack_tendon():
    muscle = Muscle(optimal_fiber_length_m=0.025, tendon_slack_length_m=L0 - 0.02, optimal_length_m=0.05)
    model = _model(muscle)
    (unit,) = readback.find_units(model)
    assert unit.fiber_length0_m == pytest.approx(0.02, rel=1e-12)
    # Its L_opt is the optimal fibre length, lambda0 the rest fibre over it.
    assert unit.muscle.optimal_length_m == 0.025
    assert unit.muscle.start_length_ratio == pytest.approx(0.02 / 0.025, rel=1e-12)
    state = hillmt_mj.unit_state(model, mujoco.MjData(model), "m/")
    assert state.ce_length_m == pytest.approx(0.02, rel=1e-12) and state.force_N == 0.0
