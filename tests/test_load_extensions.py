"""The load extensions: the crank in-lever (dynamic EMA) and the foot's added mass.

The crank's geometry is pinned against hand values and against MuJoCo's own
spatial tendon (its length and moment arm at several pulley angles); the runs
against energy bookkeeping on the load side (MT work = plate kinetic energy +
drag dissipation) and, in the slow tier, against the reference on the paper's
45 conditions.
"""

import json
import math

import mujoco
import numpy as np
import pytest

from hillmt_mj.model import files, numerics, pulley, readback
from hillmt_mj.params import PAPER_EMAS, Params, paper_grid
from hillmt_mj.physics import load
from hillmt_mj.sim import mjstep, reference
from hillmt_mj.sim.metrics import AGREEMENT_FLOORS, scaled_error, summarize
from hillmt_mj.sim.traces import derive
from tests.helpers import hillmt

D, R_INS = 0.015, 0.005
CRANK = Params(dynamic_ema=True, t_end_s=0.3)


def _so_far(power, t):
    return np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])


def test_crank_hand_values():
    kw = {"origin_distance_m": D, "insertion_radius_m": R_INS}
    assert load.crank_length(0.0, **kw) == pytest.approx(D - R_INS, rel=1e-12)
    assert load.crank_length(math.pi, **kw) == pytest.approx(D + R_INS, rel=1e-12)
    assert load.crank_moment_arm(math.pi / 2, **kw) == pytest.approx(
        D * R_INS / math.hypot(D, R_INS), rel=1e-12
    )
    tangent = load.tangent_angle_rad(**kw)
    assert tangent == pytest.approx(math.acos(1 / 3), rel=1e-12)
    assert load.crank_moment_arm(tangent, **kw) == pytest.approx(R_INS, rel=1e-12)
    # The moment arm is dL/dphi: a central difference of the length.
    phi, eps = np.linspace(0.2, 3.0, 9), 1e-6
    fd = (load.crank_length(phi + eps, **kw) - load.crank_length(phi - eps, **kw)) / (2 * eps)
    np.testing.assert_allclose(load.crank_moment_arm(phi, **kw), fd, rtol=1e-7)


def test_ema_at_rest_is_the_condition_ema_and_rises_beyond_the_tangent():
    for ema in PAPER_EMAS:
        p = CRANK.replace(ema=ema)
        assert load.ema_at(0.0, p) == pytest.approx(ema, rel=1e-12)
        assert load.mt_length_change(0.0, p) == 0.0
        x = np.linspace(0.0, p.insertion_angle_rad * p.out_lever_m, 2001)  # phi from phi0 down to 0
        e = load.ema_at(x, p)
        peak = int(np.argmax(e))
        # It rises as the joint extends, to r / R at the tangent, then falls to 0 at phi = 0.
        assert np.all(np.diff(e[: peak + 1]) > 0) and np.all(np.diff(e[peak:]) < 0)
        assert e.max() == pytest.approx(p.in_lever_m / p.out_lever_m, rel=1e-5)
        assert e.max() / ema == pytest.approx(2.0, abs=0.01)  # the default's stated rise factor
        assert e[-1] == pytest.approx(0.0, abs=1e-12)


def test_mujoco_tendon_is_the_closed_form_at_every_angle():
    p = CRANK.replace(ema=0.05)
    m = pulley.build_model(p)
    d = mujoco.MjData(m)
    hinge = m.joint("hillmt_pulley_hinge")
    tendon, ce = m.tendon("hillmt_mt").id, m.actuator("hillmt_mtu").id
    kw = {"origin_distance_m": p.origin_distance_m, "insertion_radius_m": p.in_lever_m}
    for theta in (0.0, 0.3, 1.0, p.insertion_angle_rad - load.tangent_angle_rad(**kw), 2.0, 2.45, 3.0, -0.4):
        d.qpos[hinge.qposadr[0]] = theta
        mujoco.mj_forward(m, d)
        phi = p.insertion_angle_rad - theta
        assert d.ten_length[tendon] == pytest.approx(load.crank_length(phi, **kw), rel=1e-12, abs=1e-15)
        # dL/dtheta = -h(phi): shortening turns the pulley positively. The unit
        # actuator's moment (gear 1) is the tendon's, stored sparse by row.
        row = slice(d.moment_rowadr[ce], d.moment_rowadr[ce] + d.moment_rownnz[ce])
        moment = dict(zip(d.moment_colind[row], d.actuator_moment[row], strict=True))
        assert moment[hinge.dofadr[0]] == pytest.approx(
            -load.crank_moment_arm(phi, **kw), rel=1e-9, abs=1e-15
        )
        assert d.ten_length[tendon] - load.mt_rest_length_m(p) == pytest.approx(
            float(load.mt_length_change(p.out_lever_m * theta, p)), abs=1e-15
        )


def test_numerics_round_trip_and_contradictions_are_refused():
    p = Params(
        dynamic_ema=True, ema=0.025, origin_distance_m=0.02, insertion_angle_rad=2.2, foot_volume_m3=3e-6
    )
    m = pulley.build_model(p)
    back = numerics.read_params(m)
    for field in ("dynamic_ema", "origin_distance_m", "insertion_angle_rad", "foot_volume_m3", "mass_kg"):
        assert getattr(back, field) == getattr(p, field)
    assert back.ema == pytest.approx(0.025, rel=1e-12)
    assert readback.find_units(m)[0].mt_rest_length_m == pytest.approx(load.mt_rest_length_m(p), rel=1e-15)
    # The pulley and plate carry the virtual mass, split as docs/model.md says, with the crank's R.
    big_r = p.out_lever_m
    assert m.body("hillmt_plate").mass[0] + m.body("hillmt_pulley").inertia[2] / big_r**2 == pytest.approx(
        p.virtual_mass_kg, rel=1e-12
    )
    m.numeric("hillmt_mt_rest_length").data[0] = 0.0
    with pytest.raises(files.ModelError, match="the MT rest length"):
        readback.find_units(m)
    off = pulley.build_model(Params())
    assert off.ntendon == 1 and off.wrap_type[0] == mujoco.mjtWrap.mjWRAP_JOINT
    assert readback.find_units(off)[0].mt_rest_length_m == 0.0


def test_a_batch_mixes_crank_and_fixed_units_and_both_paths_give_the_same_bits():
    conditions = [CRANK, Params(t_end_s=0.3), CRANK.replace(mass_kg=0.3e-3, foot_volume_m3=1e-6)]
    fast = mjstep.simulate(conditions, compiled=True)
    plain = mjstep.simulate(conditions, compiled=False)
    for a, b in zip(fast, plain, strict=True):
        for field in ("activation", "ce_length_m", "mt_length_m", "load_position_m", "load_velocity_m_per_s"):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    alone = mjstep.simulate([Params(t_end_s=0.3)])[0]
    np.testing.assert_array_equal(fast[1].mt_length_m, alone.mt_length_m)


@pytest.mark.parametrize("which", ["engine", "reference"])
def test_mt_work_on_the_crank_is_the_loads_kinetic_energy_plus_drag(which):
    p = CRANK.replace(foot_volume_m3=2e-6)
    states = mjstep.simulate([p])[0] if which == "engine" else reference.simulate(p)
    tr = derive(states)
    # The geometry's power identity: -F dL/dt = EMA(x) F v (the engine's MT from the
    # pulley angle, its load force from the plate: they differ by the belt's slip).
    np.testing.assert_allclose(
        tr.mt_power_W,
        tr.load_force_N * tr.load_velocity_m_per_s,
        rtol=0,
        atol=1e-3 * np.max(np.abs(tr.mt_power_W)),
    )
    mt_work = _so_far(tr.mt_power_W, tr.time_s)
    kinetic = 0.5 * p.virtual_mass_kg * tr.load_velocity_m_per_s**2
    residual = mt_work - kinetic - _so_far(tr.drag_power_W, tr.time_s)
    assert np.max(np.abs(residual)) <= 0.01 * np.max(np.abs(mt_work))
    # And the MT length the states hold is the crank's closed form of the plate position.
    np.testing.assert_allclose(
        tr.mt_length_m,
        load.mt_length_change(tr.load_position_m, p),
        atol=1e-4 * np.max(np.abs(tr.mt_length_m)),
    )


def test_added_mass_is_exactly_a_shift_of_the_mass():
    with_added = Params(mass_kg=3e-3, added_mass_coefficient=0.7, foot_volume_m3=4e-6, t_end_s=0.3)
    assert with_added.virtual_mass_kg == pytest.approx(3e-3 + 0.7 * 1000 * 4e-6, rel=1e-15)
    shifted = Params(mass_kg=with_added.virtual_mass_kg, t_end_s=0.3)
    a, b = mjstep.simulate([with_added, shifted])
    for field in ("ce_length_m", "load_position_m", "load_velocity_m_per_s"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    plain = mjstep.simulate([Params(mass_kg=3e-3, t_end_s=0.3)])[0]
    assert not np.array_equal(a.load_position_m, plain.load_position_m)


def test_disc_added_mass_hand_value():
    # beta = 0.25 kg/m: A = 5 cm^2 (section 2.2), a = 12.6 mm, (8/3) rho a^3 = 5.35 g.
    a = math.sqrt(5e-4 / math.pi)
    assert load.disc_added_mass_kg(0.25) == pytest.approx(8 / 3 * 1000 * a**3, rel=1e-12)
    assert load.disc_added_mass_kg(0.25) == pytest.approx(5.354e-3, rel=1e-3)
    volume = load.disc_volume_m3(0.25)
    assert load.DISC_ADDED_MASS_COEFFICIENT * 1000 * volume == pytest.approx(
        load.disc_added_mass_kg(0.25), rel=1e-12
    )
    # At fixed beta it scales as beta^1.5 / sqrt(rho): a thinner fluid needs a larger plate.
    assert load.disc_added_mass_kg(2.5) / load.disc_added_mass_kg(0.25) == pytest.approx(10**1.5, rel=1e-12)
    ratio = load.disc_added_mass_kg(2.5, fluid_density_kg_per_m3=1.2) / load.disc_added_mass_kg(2.5)
    assert ratio == pytest.approx(math.sqrt(1000 / 1.2), rel=1e-12)


def test_bad_extension_parameters_are_one_line_errors():
    for kwargs, match in [
        ({"dynamic_ema": True, "origin_distance_m": 0.004}, "origin_distance_m must exceed"),
        ({"insertion_angle_rad": 3.5}, r"insertion_angle_rad must be in \(0, pi\)"),
        ({"foot_volume_m3": -1e-6}, "foot_volume_m3 must be"),
        ({"added_mass_coefficient": float("nan")}, "added_mass_coefficient must be"),
        ({"fluid_density_kg_per_m3": 0.0}, "fluid_density_kg_per_m3 must be"),
        ({"dynamic_ema": 1}, "dynamic_ema must be True or False"),
    ]:
        with pytest.raises(ValueError, match=match):
            Params(**kwargs)


def test_simulate_flags_reach_the_model():
    base = ["simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--t-end", "0.3", "--json"]
    off = json.loads(hillmt(*base).stdout)
    crank = hillmt(*base, "--dynamic-ema", "--origin-distance", "0.02", "--insertion-angle", "2.3")
    assert crank.returncode == 0, crank.stderr
    crank = json.loads(crank.stdout)
    assert crank["dynamic_ema"] is True and crank["origin_distance_m"] == 0.02
    assert crank["peak_mt_power_W"] != off["peak_mt_power_W"]
    added = hillmt(
        *base, "--foot-volume", "2e-6", "--added-mass-coefficient", "0.5", "--fluid-density", "1000"
    )
    added = json.loads(added.stdout)
    assert added["virtual_mass_kg"] == pytest.approx(0.004, rel=1e-12)
    shifted = json.loads(hillmt(*base[:2], "0.004", *base[3:]).stdout)
    assert added["peak_mt_power_W"] == shifted["peak_mt_power_W"]
    for flag, value in [
        ("--origin-distance", "0.001"),
        ("--insertion-angle", "4"),
        ("--foot-volume", "-1"),
        ("--fluid-density", "0"),
    ]:
        out = hillmt(*base, "--dynamic-ema", flag, value)
        assert out.returncode == 2 and out.stderr.count("\n") == 1 and "Traceback" not in out.stderr, (
            out.stderr
        )


@pytest.mark.slow
def test_crank_engine_agrees_with_the_reference_on_all_45():
    # The crank makes the light loads stiffer to integrate: at 1e-4 s the worst
    # scaled error is 1.4 (0.3 g, beta 2.5e-4, EMA 0.1); at 5e-5 s it is 0.22.
    dt = 5e-5
    conditions = paper_grid(dynamic_ema=True)
    runs = mjstep.simulate(conditions, timestep_s=dt, sample_every=2)
    for p, e in zip(conditions, runs, strict=True):
        me = summarize(derive(e))
        mr = summarize(derive(reference.simulate(p)))
        for name, floor in AGREEMENT_FLOORS.items():
            err = scaled_error(getattr(me, name), getattr(mr, name), floor)
            assert err <= 1.0, f"{name} at {p}: scaled error {err:.3f}"
        assert me.classification == mr.classification, p


def test_the_fixed_lever_is_the_papers_eq_11_and_scalars_stay_scalars():
    p = Params(ema=0.05)
    x = np.array([-0.01, 0.0, 0.02, 0.3])
    np.testing.assert_array_equal(load.mt_length_change(x, p), -0.05 * x)
    assert load.ema_at(x, p) == 0.05
    states = reference.simulate(p.replace(t_end_s=0.3))
    np.testing.assert_array_equal(states.mt_length_m, -0.05 * states.load_position_m)
    assert isinstance(load.disc_added_mass_kg(0.25), float) and isinstance(load.disc_volume_m3(0.25), float)
    assert load.disc_added_mass_kg([0.25, 2.5]).shape == (2,) and load.disc_volume_m3([0.25, 2.5]).shape == (
        2,
    )


def test_a_crank_run_ends_at_dead_centre_on_both_integrators():
    # The Xenopus condition's plate drives the default crank to dead centre at about 0.21 s.
    p = Params(dynamic_ema=True)
    (ours,) = mjstep.simulate([p], timestep_s=1e-4)
    truth = reference.simulate(p, sample_dt_s=1e-4)
    for s in (ours, truth):
        phi = load.crank_angle_rad(s.load_position_m, p)
        assert s.time_s[-1] < p.t_end_s  # ended early...
        assert np.all(phi > 0.0)  # ...keeping only the stroke...
        assert phi[-1] < 0.01  # ...up to the last sample before dead centre (a step turns ~0.004 rad)
    assert len(ours.time_s) == len(truth.time_s)
    # The paper's fixed lever has no dead centre: the same plate runs to t_end.
    (fixed,) = mjstep.simulate([p.replace(dynamic_ema=False)], timestep_s=1e-4)
    assert fixed.time_s[-1] == pytest.approx(p.t_end_s)
