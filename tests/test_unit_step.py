"""The implicit unit step (`physics.unit_step`), pinned on closed forms and independent ODE solves,
and the host's integrators landing on it.

- the activation over a step: Eq. 7's closed form, De Groote's by RK4, each against scipy;
- the fibre: L-stable (a tendon stiff beyond any step lands on its force balance, a hand value
  in one 2 ms step) and second order (against Radau over the same law);
- Euler, implicitfast and RK4 hosts land on the map (act after mj_step = `step_kernel`'s);
- the compiled callback and the numpy one give the same bits;
- `unit_step="auto"`'s choice per unit, on the bound's hand value;
- a unit on a host's tendon at a host's 2 ms step, against the reference driven by its MT length.
"""

from __future__ import annotations

import json
import math
import re

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import hillmt_mj
from hillmt_mj.control import plan as plan_lib
from hillmt_mj.model import pulley
from hillmt_mj.params import Muscle, Params
from hillmt_mj.physics import muscle as muscle_lib
from hillmt_mj.physics import unit_law, unit_step
from hillmt_mj.sim import mjstep, resolution
from hillmt_mj.testing import assert_unit_matches_reference
from tests.helpers import hillmt
from tests.tendon_host import degroote_flexor, host_spec

PAPER = Params(mass_kg=0.003, beta_kg_per_m=0.25, ema=0.1)
DEGROOTE = degroote_flexor()
DEGROOTE_ACTIVATION = Muscle(**{**DEGROOTE.__dict__, "activation_dynamics": "degroote2016"})


def _plan(model, unit_step_="implicit"):
    return plan_lib.Plan(model, unit_step_=unit_step_)


def _paper_block(**changes) -> tuple[int, np.ndarray]:
    plan = _plan(pulley.build_model(PAPER))
    block = plan.blocks[0].copy()
    for index, value in changes.items():
        block[getattr(unit_step, index)] = value
    return int(plan.laws[0]), block


def _tendon_model(muscle, *, integrator=mujoco.mjtIntegrator.mjINT_RK4, timestep_s=None):
    spec = host_spec()
    if timestep_s is not None:
        spec.option.timestep = timestep_s
    spec.option.integrator = integrator
    hillmt_mj.attach(spec, prefix="m/", tendon="flexor", params=muscle)
    return spec.compile()


# --- the activation ------------------------------------------------------------------------


def test_eq7_activation_over_a_step_is_its_closed_form_and_an_ode_solve_s():
    law, p = _paper_block()
    a_s, b = p[unit_step.ACT_A], p[unit_step.ACT_B]
    assert (a_s, b) == (PAPER.act_a_s, PAPER.act_b)
    h, u, a0 = 0.01, 1.0, 0.2
    first, end = unit_step.activation_at_kernel(law, p, u, a0, h)
    solved = solve_ivp(lambda t, a: (u - b * a) / a_s, (0.0, h), [a0], rtol=1e-12, atol=1e-14,
                       t_eval=[unit_step.GAMMA * h, h]).y[0]  # fmt: skip
    np.testing.assert_allclose([first, end], solved, rtol=1e-10)
    # By hand: a relaxes onto u / b = 1.6 at rate b / a_s = 10 /s.
    assert end == pytest.approx(1.6 - 1.4 * math.exp(-0.1), rel=1e-14)


@pytest.mark.parametrize(("u", "a0"), [(1.0, 0.01), (0.0, 1.0), (0.3, 0.6)])
def test_de_groote_s_activation_over_a_2_ms_step_matches_an_ode_solve(u, a0):
    model = _tendon_model(DEGROOTE_ACTIVATION)
    plan = _plan(model)
    law, p = int(plan.laws[0]), plan.blocks[0]
    assert p[unit_step.LAW + 9] == unit_law.ACTIVATION_DEGROOTE
    h = 2e-3
    rate = [p[unit_step.LAW + 9 + k] for k in range(5)]

    def f(t, a):
        return [unit_law.activation_rate_kernel(u, a[0], *rate)]

    solved = solve_ivp(f, (0.0, h), [a0], method="Radau", rtol=1e-12, atol=1e-14,
                       t_eval=[unit_step.GAMMA * h, h]).y[0]  # fmt: skip
    got = unit_step.activation_at_kernel(law, p, u, a0, h)
    np.testing.assert_allclose(got, solved, rtol=1e-6, atol=1e-9)
    assert abs(got[1] - a0) > 1e-3  # it moved


# --- the fibre -------------------------------------------------------------------------------


def test_a_tendon_stiff_beyond_any_step_lands_on_its_force_balance_in_one_step():
    """k = 1e9 N/m (relaxation ~3e7 /s) at a 2 ms step, the MT length held: F = F_max a, by hand.

    Started 1e6 N from it: the CE lengthens at its cap through stage 1, and the step lands 0.13%
    above the balance, still lengthening where Eq. 8b's eccentric side is shallow.
    """
    k = 1e9
    law, p = _paper_block(STIFFNESS=k)
    a = 1.6  # the steady activation at u = 1: it does not move over the step
    mt_length = p[unit_step.MT_REST] + 1e-3  # the CE state starts at 0: the tendon is 1 mm long
    h = 2e-3
    # The explicit rate would shorten the CE by ~V_max h = 0.36 mm, 360x the balance's 1 um.
    got_a, x, work = unit_step.step_kernel(law, p, h, 1.0, a, 0.0, 0.0, mt_length, 0.0)
    balance = 1e-3 - PAPER.f_max_N * a / k  # k (L - L_rest - x) = F_max a, v = 0
    assert got_a == pytest.approx(a, rel=1e-15)
    force = k * (1e-3 - x)
    assert force == pytest.approx(PAPER.f_max_N * a, rel=2e-3)
    assert x == pytest.approx(balance, abs=1e-10)
    assert work == 0.0


def _degroote_block(*, pennation_rad, passive_curve="degroote2016"):
    fields = {"pennation_at_optimal_rad": pennation_rad, "passive_curve": passive_curve}
    model = _tendon_model(Muscle(**{**DEGROOTE.__dict__, **fields}))
    plan = _plan(model)
    return int(plan.laws[0]), plan.blocks[0].copy()


@pytest.mark.parametrize("passive_curve", ["degroote2016", "mujoco"])
@pytest.mark.parametrize("pennation_rad", [0.0, 0.3])
def test_de_groote_s_rate_slope_is_its_finite_difference_and_its_bias_its_force(pennation_rad, passive_curve):
    """The closed-form d rate / d fibre length against a central difference, taut and slack, both limbs,
    on either passive curve (MuJoCo's: its quadratic and its line, both C1, from 1 L_opt to its knee)."""
    law, p = _degroote_block(pennation_rad=pennation_rad, passive_curve=passive_curve)
    l_opt, slack = p[unit_step.LAW + 2], p[unit_step.LAW + 3]
    mt0 = p[unit_step.LAW + 14] * math.cos(pennation_rad) + slack
    kernel, checked = unit_step.fiber_velocity_kernel, 0
    for activation in (0.02, 0.4, 1.0):
        for mt_stretch in (-0.01, 0.004, 0.03):  # the tendon slack, then taut
            for change in np.linspace(-0.3, 0.3, 9) * l_opt:  # ascending limb to descending
                mt_length = mt0 + mt_stretch * slack
                rate, force, _, slope = unit_step.fiber_velocity_kernel(
                    law, p, change, activation, mt_length, 0.0
                )
                assert -unit_step.bias_kernel(law, p, change, activation, mt_length, 0.0) == force
                if abs(rate) >= 0.999 * unit_law.MAX_SPEED_NORM * p[unit_step.LAW + 1]:
                    assert slope == 0.0  # at a speed cap the rate does not move
                    continue
                step = 1e-7 * l_opt
                up = kernel(law, p, change + step, activation, mt_length, 0.0)[0]
                down = kernel(law, p, change - step, activation, mt_length, 0.0)[0]
                assert slope == pytest.approx((up - down) / (2.0 * step), rel=1e-5, abs=1e-6)
                checked += 1
    assert checked > 30


@pytest.mark.parametrize("force_length", [False, True], ids=["paper", "thelen_force_length"])
def test_the_paper_law_s_rate_slope_is_its_finite_difference(force_length):
    """Eq. 8's inverse through the SEE force and the capacity, both branches, against a central difference."""
    law, p = _paper_block()
    e = unit_step.EXTENSIONS
    if force_length:  # Thelen's f_L in the capacity: it moves with the CE length too
        p[e], p[e + 1], p[e + 2], p[e + 3] = 1.0, 0.02, 0.45, 1.0
    k, f_max = p[unit_step.STIFFNESS], p[unit_step.F_MAX]
    kernel, checked = unit_step.fiber_velocity_kernel, 0
    for activation in (0.05, 0.5, 1.5):
        for ratio in (0.1, 0.6, 0.95, 1.2, 1.7, 1.83):  # shortening, lengthening, past the cap
            for change in (-2e-3, 0.0, 2e-3):
                stretch = ratio * f_max * activation / k
                mt_length = p[unit_step.MT_REST] + change + stretch
                rate, _, _, slope = kernel(law, p, change, activation, mt_length, 0.0)
                if rate >= 0.999 * muscle_lib.MAX_LENGTHENING_SPEED * p[unit_step.V_MAX]:
                    assert slope == 0.0
                    continue
                step = 1e-6 * stretch
                up = kernel(law, p, change + step, activation, mt_length, 0.0)[0]
                down = kernel(law, p, change - step, activation, mt_length, 0.0)[0]
                assert slope == pytest.approx((up - down) / (2.0 * step), rel=1e-5)
                assert slope < 0.0
                checked += 1
    assert checked > 40


def test_a_stage_lands_within_its_tolerance_of_the_force_balance():
    """Each stage's iterate, the ones taken without a last law evaluation included: |g| <= 1e-10 bracket."""
    rng = np.random.default_rng(0)
    law, p = _degroote_block(pennation_rad=0.2)
    shortening, lengthening = unit_step._speed_caps(law, p)
    l_opt, slack = p[unit_step.LAW + 2], p[unit_step.LAW + 3]
    mt0 = p[unit_step.LAW + 14] * math.cos(0.2) + slack
    for _ in range(300):
        gh = unit_step.GAMMA * rng.choice([1e-4, 2e-3, 1e-2])
        base, activation = rng.uniform(-0.2, 0.2) * l_opt, rng.uniform(0.0, 1.0)
        mt_length = mt0 + rng.uniform(-0.01, 0.04) * slack
        x, v = unit_step._stage(law, p, base, gh, activation, mt_length, 0.0, base)
        tolerance = 1e-10 * gh * (shortening + lengthening)
        assert abs(x - base - gh * v) <= tolerance  # the V it returns
        law_v = unit_step.fiber_velocity_kernel(law, p, x, activation, mt_length, 0.0)[0]
        assert abs(x - base - gh * law_v) <= tolerance  # the law's own V there


def _fibre_error(law, p, n_steps, *, t_end=0.02, u=1.0, a0=1.5, mt_velocity=-0.02, l0=-2e-4):
    """The CE state's error at t_end after n_steps implicit steps, against Radau on the same law."""
    mt0 = p[unit_step.MT_REST]
    a_s, b = p[unit_step.ACT_A], p[unit_step.ACT_B]

    def activation(t):
        return u / b + (a0 - u / b) * math.exp(-b * t / a_s)

    def f(t, y):
        rate = unit_step.fiber_velocity_kernel(law, p, y[0], activation(t), mt0 + mt_velocity * t, 0.0)[0]
        return [rate]

    exact = solve_ivp(f, (0.0, t_end), [l0], method="Radau", rtol=1e-12, atol=1e-15).y[0, -1]
    h = t_end / n_steps
    a, x, w = a0, l0, 0.0
    for k in range(n_steps):
        a, x, w = unit_step.step_kernel(law, p, h, u, a, x, w, mt0 + mt_velocity * k * h, mt_velocity)
    return abs(x - exact)


def test_the_fibre_step_is_second_order():
    """Halving the step divides the error by about 4 (first order: 2), the MT length moving."""
    law, p = _paper_block()
    errors = [_fibre_error(law, p, n) for n in (10, 20, 40)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(3.3 < r < 4.7 for r in ratios), (errors, ratios)


# --- the hosts' integrators land on the map --------------------------------------------------


@pytest.mark.parametrize(
    "integrator",
    [getattr(mujoco.mjtIntegrator, f"mjINT_{name}") for name in ("EULER", "IMPLICITFAST", "RK4")],
    ids=["euler", "implicitfast", "rk4"],
)
@pytest.mark.parametrize("muscle", [Muscle(f_max_N=5.0), DEGROOTE], ids=["paper", "degroote"])
def test_a_host_step_lands_the_states_on_the_implicit_map(integrator, muscle):
    model = _tendon_model(muscle, integrator=integrator, timestep_s=2e-3)
    controller = hillmt_mj.Controller(model, unit_step="implicit", warn_unvalidated=False)
    (unit,) = controller.units
    plan = controller.plan(model)
    d = mujoco.MjData(model)
    d.qvel[:] = (2.0, -3.0)  # rad/s: the MT length moves over the step
    adr = [unit.activation_adr, unit.ce_adr, unit.work_adr]
    with hillmt_mj.installed(controller, d):
        for _ in range(3):  # some steps first, from rest, so the states are not at their start
            d.ctrl[unit.actuator] = 0.7
            mujoco.mj_step(model, d)
        mujoco.mj_forward(model, d)
        before = d.act[adr].copy()
        length, velocity = d.actuator_length[unit.actuator], d.actuator_velocity[unit.actuator]
        mujoco.mj_step(model, d)
    expected = unit_step.step_kernel(int(plan.laws[0]), plan.blocks[0], 2e-3, 0.7, *before, length, velocity)
    np.testing.assert_allclose(d.act[adr], expected, rtol=1e-12, atol=1e-15)
    assert abs(d.act[adr[1]] - before[1]) > 1e-9  # the fibre moved


def test_the_compiled_implicit_step_gives_the_numpy_one_s_bits():
    for integrator in (mujoco.mjtIntegrator.mjINT_EULER, mujoco.mjtIntegrator.mjINT_RK4):
        model = _tendon_model(DEGROOTE, integrator=integrator, timestep_s=1e-3)
        runs = []
        for compiled in (True, False):
            d = mujoco.MjData(model)
            d.qvel[:] = (0.5, 1.0)
            controller = hillmt_mj.Controller(
                model, excitation={"m/": hillmt_mj.Bursts(0.02, 0.1)}, compiled=compiled, unit_step="implicit"
            )
            runs.append(mjstep.record(model, d, controller, t_end_s=0.2))
        for a, b in zip(runs[0], runs[1], strict=True):
            np.testing.assert_array_equal(a, b)
        assert np.ptp(runs[0][2]) > 0.0


# --- "auto" ---------------------------------------------------------------------------------


def test_auto_is_implicit_off_rk4_and_under_rk4_where_the_explicit_rate_cannot_hold():
    law, p = _paper_block()
    # k V_max |g'(0)| / (F_max u_hi / b) = 1250 x 0.18 x 5 / (10 x 1.6), by hand.
    assert unit_step.explicit_rate_bound_per_s(law, p) == pytest.approx(70.3125, rel=1e-12)
    stiff = p.copy()
    stiff[unit_step.STIFFNESS] = 1e6
    laws, blocks = np.array([law, law]), np.stack([p, stiff])
    rk4, euler = mujoco.mjtIntegrator.mjINT_RK4, mujoco.mjtIntegrator.mjINT_EULER
    choose = plan_lib.implicit_units
    np.testing.assert_array_equal(choose("auto", rk4, laws, blocks, 1e-4), [False, True])
    # De Groote's units have no bound here: under RK4 they keep the explicit rates (docs/model.md).
    muscle = Muscle(law="degroote2016", optimal_fiber_length_m=0.02, tendon_slack_length_m=0.1633)
    block = unit_step.block(
        muscle, mt_rest_length_m=0.0, u_lo=0.0, u_hi=1.0, fiber_length0_m=0.02, mt_offset_m=0.18
    )
    dg_law, dg = unit_law.LAW_DEGROOTE, np.array(block)
    assert unit_step.explicit_rate_bound_per_s(dg_law, dg) == 0.0
    np.testing.assert_array_equal(choose("auto", rk4, np.array([dg_law]), dg[None], 1e-3), [False])
    np.testing.assert_array_equal(choose("auto", euler, np.array([dg_law]), dg[None], 1e-3), [True])
    np.testing.assert_array_equal(choose("auto", euler, laws, blocks, 1e-4), [True, True])
    np.testing.assert_array_equal(choose("explicit", euler, laws, blocks, 1e-4), [False, False])
    # At the bound's edge: 2.785 / 70.3125 /s = 39.6 ms.
    assert not plan_lib.implicit_units("auto", rk4, laws[:1], blocks[:1], 0.0396)[0]
    assert plan_lib.implicit_units("auto", rk4, laws[:1], blocks[:1], 0.0397)[0]


def test_a_batch_mixing_explicit_and_implicit_units_runs_each_as_alone():
    """A stiff copy beside a paper one: each copy's states are those of its run alone."""
    stiff = Params(mass_kg=0.003, beta_kg_per_m=0.25, ema=0.1, stiffness_N_per_m=1e6)
    short = {"t_end_s": 0.25}
    together = mjstep.simulate([Params(**{**PAPER.__dict__, **short}), Params(**{**stiff.__dict__, **short})])
    for p, batched in zip([PAPER, stiff], together, strict=True):
        (alone,) = mjstep.simulate([Params(**{**p.__dict__, **short})])
        for name in ("activation", "ce_length_m", "load_velocity_m_per_s"):
            np.testing.assert_array_equal(getattr(batched, name), getattr(alone, name))


def test_an_unknown_unit_step_is_refused_in_one_line():
    model = pulley.build_model(PAPER)
    line = r"^unit_step must be one of 'auto', 'implicit', 'explicit', got 'rk4'$"
    with pytest.raises(ValueError, match=line):
        hillmt_mj.Controller(model, unit_step="rk4")


# --- a host's own step ----------------------------------------------------------------------


@pytest.mark.parametrize("muscle", [Muscle(f_max_N=5.0), DEGROOTE], ids=["paper", "degroote"])
def test_a_unit_on_a_host_s_tendon_at_a_2_ms_euler_step_matches_the_reference(muscle):
    """The host's own options (Euler, 2 ms): within 1% of the reference driven by the recorded MT length."""
    model = _tendon_model(muscle, integrator=mujoco.mjtIntegrator.mjINT_EULER, timestep_s=2e-3)
    d = mujoco.MjData(model)
    d.qvel[:] = (0.5, 1.0)
    controller = hillmt_mj.Controller(model, excitation={"m/": hillmt_mj.Bursts(0.02, 0.1)})
    recording = mjstep.record(model, d, controller, t_end_s=0.3)
    assert_unit_matches_reference(model, recording, "m/", tolerance=0.01)
    burst = {"m/": hillmt_mj.Bursts(0.02, 0.1)}
    explicit = hillmt_mj.Controller(model, excitation=burst, unit_step="explicit")
    with pytest.raises((mjstep.SimulationError, AssertionError)):  # what the implicit step fixes
        d = mujoco.MjData(model)
        d.qvel[:] = (0.5, 1.0)
        recording = mjstep.record(model, d, explicit, t_end_s=0.3)
        assert_unit_matches_reference(model, recording, "m/", tolerance=0.01)


# --- never a confident wrong answer ------------------------------------------------------------


def _simulate(*args):
    done = hillmt("simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--json", *args)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@pytest.mark.parametrize("stiffness", ["1e6", "1e7"])
def test_simulate_with_a_stiff_tendon_is_right_or_fails_with_its_reason(stiffness):
    """Before the implicit step: 1e6 N/m answered 1.89, "amplifying", and 1e7 every metric 0 (exit 0).

    Measured at the default 1e-4 s: 1e6 lands 0.019% off the reference; 1e7 lands 0.30% off, but its
    energy books close only to 0.6% (over the 0.5% that `sim.energy` allows), so it fails, saying so.
    """
    args = ["--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--json", "--stiffness", stiffness]
    done = hillmt("simulate", *args)
    truth = _simulate("--stiffness", stiffness, "--engine", "reference")
    if done.returncode == 0:
        ours = json.loads(done.stdout)
        assert ours["amplification"] == pytest.approx(truth["amplification"], rel=5e-3)
        assert ours["classification"] == truth["classification"] == "between"
        assert 0.0 < ours["step_change_1"] <= resolution.TOLERANCE_1
    else:
        assert done.returncode == 1 and done.stdout == ""
        assert done.stderr.startswith("hillmt: run failed: ") and done.stderr.count("\n") == 1, done.stderr
    assert (done.returncode == 0) == (stiffness == "1e6")  # as measured


def test_simulate_fails_a_step_that_does_not_resolve_its_run():
    """30 g, 1e6 N/m at 0.3125 ms: its energy books close (0.36%), yet it is 0.51% off the reference.

    The step change, 0.46%, says so; a light load at 1 ms (0.77% off) fails its energy books first.
    """
    args = ["--mass", "0.03", "--beta", "0.25", "--ema", "0.1", "--stiffness", "1e6", "--dt", "3.125e-4"]
    done = hillmt("simulate", *args)
    assert done.returncode == 1 and done.stdout == ""
    (line,) = done.stderr.splitlines()
    assert re.search(r"does not resolve this run: its metrics move by 0\.4\d% at half the step", line), line
    light = hillmt("simulate", "--mass", "0.0003", "--beta", "0.00025", "--ema", "0.1", "--dt", "0.001")
    assert light.returncode == 1 and "energy balance off by" in light.stderr
