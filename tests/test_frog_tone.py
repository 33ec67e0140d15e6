"""The frog's resting tones: the extensors' force, the flexors' postural tone, and RK4's floor under them.

Hand values and the tones' moments at rest, read from MuJoCo; no swim is run.
"""

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.sim import unit_state
from hillmt_mj.studies.frog import anatomy, frog, strokes


@pytest.mark.parametrize("paper_plantaris", [False, True])
def test_the_resting_tone_is_the_extensors_force_and_twice_it_in_the_flexors(paper_plantaris):
    # The paper's plantaris settles at u / b with b = 0.625: its excitation is the tone's share times b.
    condition = frog.Frog(body="fixed", paper_plantaris=paper_plantaris)
    for spec in frog.muscle_specs(condition):
        u = frog.resting_excitation(condition, spec)
        # Activation settles at u / b, and F_max x activation is the tone.
        tone = anatomy.RESTING_FORCE_N * (2.0 if spec.group == "flexor" else 1.0)
        assert spec.muscle.f_max_N * u / spec.muscle.act_b == pytest.approx(tone, rel=1e-12), spec.name


def test_the_tone_floor_is_rk4s_limit_on_the_stiff_mode():
    # The paper's plantaris lengthening at V_max (|g'| = 39.05) at the frog's 2.5e-5 s:
    # k V_max |g'| dt / 2.785 = 1250 x 0.18 x 39.05 x 2.5e-5 / 2.785 N.
    floor = anatomy.tone_floor_N(anatomy.PLANTARIS, timestep_s=2.5e-5)
    assert floor == pytest.approx(1250.0 * 0.18 * 39.05 * 2.5e-5 / 2.785, rel=1e-9)
    # At the floor the CE's rate times the step is RK4's limit.
    from hillmt_mj.physics import muscle as law

    p = anatomy.PLANTARIS
    rate = law.ce_relaxation_rate_per_s(
        float(law.force_velocity(-1.0)) * floor,
        floor / p.f_max_N,
        f_max_N=p.f_max_N,
        v_max_m_per_s=p.v_max_m_per_s,
        stiffness_N_per_m=p.stiffness_N_per_m,
    )
    assert rate * 2.5e-5 == pytest.approx(anatomy.RK4_REAL_LIMIT, rel=1e-9)
    # The ring measured at dt 1e-4 s: the 5 N ankle flexor at 3% activation, lengthening at
    # 0.8 V_max, was below this floor (4.1%).
    ankle = next(s.muscle for s in anatomy.MUSCLES if s.name == "ankle_flexor")
    ring = anatomy.tone_floor_N(ankle, timestep_s=1e-4, lengthening_share_of_v_max=0.8)
    assert ring / ankle.f_max_N == pytest.approx(0.041, abs=5e-4) and ring / ankle.f_max_N > 0.03


@pytest.mark.parametrize("on_path", [True, False])
@pytest.mark.parametrize("ema", [0.05, 0.07, 0.087])
def test_the_resting_tones_flex_every_leg_joint_in_the_start_pose(on_path, ema):
    # The glide's pose is held: settled at rest (every SEE carrying its unit's tone) the units'
    # net moment on each leg joint flexes it, onto its passive tissue there (anatomy.FLEXOR_TONE_RATIO).
    condition = frog.Frog(ankle_ema=ema, plantaris_path=on_path, strokes=1)
    m = frog.build(condition)
    d = mujoco.MjData(m)
    units = {u.prefix: u for u in hillmt_mj.Controller(m).units}
    for prefix, unit in units.items():
        # Settled between bursts: the CE has shortened until its SEE carries the tone, F / k.
        spec = frog.spec_of(condition, prefix)
        stretch = frog.resting_force_N(condition, spec) / spec.muscle.stiffness_N_per_m
        hillmt_mj.set_unit_state(
            m,
            d,
            prefix,
            activation=frog.resting_excitation(condition, spec) / spec.muscle.act_b,
            ce_length_m=unit.fiber_length0_m - stretch,
        )
    with hillmt_mj.installed(hillmt_mj.Controller(m, excitation=frog.schedules(condition, units)), d):
        mujoco.mj_forward(m, d)
        # By hand: each unit's tone F times its arm r = -dL/dq, summed per joint.
        moments = np.zeros(m.nv)
        for prefix in units:
            tone = frog.resting_force_N(condition, frog.spec_of(condition, prefix))
            assert hillmt_mj.unit_state(m, d, prefix).force_N == pytest.approx(tone, rel=1e-9)
            # r = -dL/dq of the unit's MT tendon (its own fixed tendon, or the plantaris' path).
            moments += tone * -unit_state.tendon_moment_arms(m, d, units[prefix].tendon)
    for side in anatomy.SIDES:
        for joint in anatomy.JOINTS:
            dof = m.joint(frog.joint_name(side, joint)).dofadr[0]
            assert moments[dof] < 0.0, (side, joint, moments[dof])  # flexing (extension is +)
            assert d.qfrc_actuator[dof] == pytest.approx(moments[dof], rel=1e-6, abs=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("ratio", [1.0, 1.5, 3.0])
def test_the_gait_does_not_hang_on_the_flexor_tone_ratio(ratio):
    # anatomy.FLEXOR_TONE_RATIO is a qualitative assumption (the flexors hold the glide's pose),
    # not a tuned number: over 1.5-3 every stroke moves the body forward with no contact. With
    # equal tones nothing holds the pose, the ankle unfolds in the glide, and stroke 2 goes back.
    from hillmt_mj.studies.frog import gait

    swim = frog.simulate(frog.Frog(flexor_tone_ratio=ratio))
    forward = [s["forward"] for s in strokes.power_strokes(swim)]
    if ratio == 1.0:
        assert forward == [True, False, True]
    else:
        assert all(forward), forward
        assert gait.contacts_summary(swim)["worst_contact_to_thrust_ratio"] == 0.0


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("flexor_tone_ratio", -1.0, "flexor_tone_ratio must be in [0, 5], got -1.0"),
        ("flexor_tone_ratio", float("nan"), "flexor_tone_ratio must be in [0, 5], got nan"),
        ("flexor_tone_ratio", True, "flexor_tone_ratio must be in [0, 5], got True"),
        ("resting_force_N", 0.6, "resting_force_N must be in [0, 0.5] N, got 0.6"),
    ],
)
def test_a_tone_out_of_range_is_refused_in_one_line(field, value, message):
    with pytest.raises(ValueError) as err:
        frog.Frog(**{field: value})
    assert str(err.value) == message
