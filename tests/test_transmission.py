"""The transmission, through public behaviour only: gearing, effective mass, drag.

Eq. 1: m x'' = EMA F - beta v |v|; Eq. 4: load force = EMA F; Eq. 11: the MT
length change is -EMA x, so the load velocity is the MT velocity over EMA.
The engine and the reference are run on the same conditions and each is held
to the equations written here, with the SEE force k max(L_MT - l_CE, 0)
computed in this file from the states. Two limits have closed forms or a few
lines of independent integration: a fixed end (m -> inf), where the CE works
against the SEE alone, F' = k v_CE(F, act), and a nearly free end (m, beta ->
0), where the CE shortens at V_max and the load moves at V_max / EMA.
"""

import math

import mujoco
import numpy as np
import pytest

from hillmt_mj.control import callback
from hillmt_mj.model import pulley
from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep, reference

K_N_PER_M = 1250.0
F_MAX_N = 10.0
V_MAX = 0.18
A_S, B = 0.0625, 0.625
T_END_S = 0.3
DT_S = 1e-4

CONDITIONS = {
    "xenopus": Params(mass_kg=3e-3, beta_kg_per_m=0.25, ema=0.1, t_end_s=T_END_S),
    "drag": Params(mass_kg=0.3e-3, beta_kg_per_m=2.5, ema=0.05, t_end_s=T_END_S),
    "inertia": Params(mass_kg=30e-3, beta_kg_per_m=2.5e-4, ema=0.025, t_end_s=T_END_S),
    "fixed": Params(mass_kg=1e3, beta_kg_per_m=0.25, ema=0.05, t_end_s=T_END_S),
    "free": Params(mass_kg=1e-6, beta_kg_per_m=1e-8, ema=0.05, t_end_s=T_END_S),
    # Every parameter off the file's defaults, so that none can be left unwritten.
    "other": Params(
        mass_kg=5e-3,
        beta_kg_per_m=0.1,
        ema=0.08,
        f_max_N=7.0,
        v_max_m_per_s=0.25,
        stiffness_N_per_m=2500.0,
        act_a_s=0.05,
        act_b=0.5,
        in_lever_m=0.004,
        t_end_s=T_END_S,
    ),
}
MOVING = ("xenopus", "drag", "inertia", "fixed", "other")


@pytest.fixture(scope="module")
def states():
    names = list(CONDITIONS)
    batch = mjstep.simulate([CONDITIONS[n] for n in names], timestep_s=DT_S)
    return {
        "mujoco": dict(zip(names, batch, strict=True)),
        "reference": {n: reference.simulate(CONDITIONS[n], sample_dt_s=DT_S) for n in names},
    }


#: The engine's RK4 step across the onset's singular point (docs/model.md) makes
#: the CE lengthen for one step when the SEE is stiff: at k = 2500 N/m,
#: V_max = 0.25 m/s it lengthens 71 um in the first 0.1 ms step (the reference
#: shortens 3 um), and the SEE is slack for the next 0.4 ms. It is gone by 1 ms.
ONSET_TRANSIENT_S = 1e-3


def _near_onset(t, p):
    return (t > p.onset_s - 3 * DT_S) & (t < p.onset_s + ONSET_TRANSIENT_S)


def _see_force(s):
    return s.params.stiffness_N_per_m * np.maximum(s.mt_length_m - s.ce_length_m, 0.0)


@pytest.mark.parametrize("engine_name", ["mujoco", "reference"])
@pytest.mark.parametrize("name", list(CONDITIONS))
def test_gearing_of_lengths_and_velocities(states, engine_name, name):
    """Eq. 11: L_MT = -EMA x and dL_MT/dt = -EMA v.

    The engine's belt is a soft constraint: its slip is < 1e-4 of the excursion in
    length, and in velocity < 5e-4 (the slack-tendon bounces of the free end).
    """
    s = states[engine_name][name]
    ema = CONDITIONS[name].ema
    assert s.params == CONDITIONS[name]
    scale_x = np.max(np.abs(s.mt_length_m))
    scale_v = np.max(np.abs(s.mt_velocity_m_per_s))
    assert scale_x > 0.0 and scale_v > 0.0
    np.testing.assert_allclose(s.mt_length_m, -ema * s.load_position_m, rtol=0, atol=1e-4 * scale_x)
    np.testing.assert_allclose(
        s.mt_velocity_m_per_s, -ema * s.load_velocity_m_per_s, rtol=0, atol=5e-4 * scale_v
    )
    # The velocity is the rate of the position (central differences, off the onset's kink).
    dxdt = np.gradient(s.load_position_m, s.time_s)
    scale = np.max(np.abs(s.load_velocity_m_per_s))
    keep = np.abs(s.time_s - CONDITIONS[name].onset_s) > 3 * DT_S
    keep[[0, -1]] = False
    np.testing.assert_allclose(dxdt[keep], s.load_velocity_m_per_s[keep], rtol=0, atol=2e-3 * scale)


@pytest.mark.parametrize("engine_name", ["mujoco", "reference"])
@pytest.mark.parametrize("name", MOVING)
def test_newton_at_the_plate(states, engine_name, name):
    """Eq. 1 with Eqs. 2, 4: m dv/dt = EMA F - beta v |v|, from finite differences of the states."""
    s = states[engine_name][name]
    p = CONDITIONS[name]
    v = s.load_velocity_m_per_s
    accel = np.gradient(v, s.time_s)
    load = p.ema * _see_force(s)
    drag = p.beta_kg_per_m * v * np.abs(v)
    residual = p.mass_kg * accel - (load - drag)
    # Skip the samples next to the excitation's edges, where the acceleration jumps,
    # and the engine's first millisecond after the onset (see ONSET_TRANSIENT_S).
    t = s.time_s
    smooth = ~_near_onset(t, p) & (np.abs(t - p.offset_s) > 3 * DT_S)
    smooth[[0, -1]] = False
    scale = np.max(np.abs(load))
    # Measured: <= 1.2e-4 of the load force (the engine's fixed end), 1.5e-5 elsewhere.
    assert np.max(np.abs(residual[smooth])) <= 3e-4 * scale
    if name in ("xenopus", "drag", "other"):
        # The drag matters here (so its sign and size are seen): at least 2% of the load force.
        assert np.max(drag) >= 0.02 * scale


def _fixed_end_force(t_s):
    """F(t) of a CE against a fixed end, integrated here with RK4 (N).

    With the load fixed, L_MT = 0 and F = -k l_CE, so F' = k v_CE: Eq. 6 solved for
    v_CE with Eq. 8 inverted by hand (shortening: x = (1 - f)/(1 + 4f); lengthening:
    x = (1 - f)/(0.8 + 30.24 (1.8 - f))), and act from Eq. 7's closed form.
    """

    def act(t):
        on, off = 0.1, 0.2
        if t < on:
            return 0.0
        peak = (1.0 / B) * (1.0 - math.exp(-B * (min(t, off) - on) / A_S))
        return peak * math.exp(-B * max(t - off, 0.0) / A_S)

    def rate(t, force):
        a = act(t)
        if a == 0.0:
            return 0.0
        f = force / (F_MAX_N * a)
        x = (1.0 - f) / (1.0 + 4.0 * f) if f <= 1.0 else (1.0 - f) / (0.8 + 30.24 * (1.8 - f))
        return K_N_PER_M * V_MAX * x

    dt, t, force = 1e-5, 0.1, 0.0
    out = {}
    wanted = {round(x / dt) for x in t_s}
    for i in range(round(0.1 / dt), round(T_END_S / dt) + 1):
        if i in wanted:
            out[i] = force
        k1 = rate(t, force)
        k2 = rate(t + dt / 2, force + dt / 2 * k1)
        k3 = rate(t + dt / 2, force + dt / 2 * k2)
        k4 = rate(t + dt, force + dt * k3)
        force += dt * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        t += dt
    return np.array([out.get(round(x / dt), 0.0) for x in t_s])


@pytest.fixture(scope="module")
def fixed_end_force():
    t = np.arange(0, round(T_END_S / DT_S) + 1)[::10] * DT_S
    return t, _fixed_end_force(t)


@pytest.mark.parametrize("engine_name", ["mujoco", "reference"])
def test_fixed_end_limit(states, fixed_end_force, engine_name):
    t, expected = fixed_end_force
    s = states[engine_name]["fixed"]
    force = _see_force(s)[::10]
    np.testing.assert_array_equal(s.time_s[::10], t)
    # Peak force about 5.8 N; the plate of 1000 kg moves 3 um, 3e-5 of the SEE stretch.
    assert np.max(expected) == pytest.approx(5.8, abs=0.05)
    np.testing.assert_allclose(force, expected, rtol=0, atol=1e-3 * np.max(expected))


@pytest.mark.parametrize("engine_name", ["mujoco", "reference"])
def test_nearly_free_end_moves_the_load_at_vmax_over_ema(states, engine_name):
    """With m, beta -> 0 the force vanishes, the CE shortens at V_max (Eq. 8a at f = 0)
    and the load moves at V_max / EMA. The tension-only SEE goes slack and bounces
    (at m = 1 mg the force peaks at 0.04 N), which leaves a 2% ripple in the velocity.
    """
    s = states[engine_name]["free"]
    p = CONDITIONS["free"]
    late = s.time_s >= p.onset_s + 0.02
    np.testing.assert_allclose(s.load_velocity_m_per_s[late] * p.ema / V_MAX, 1.0, atol=0.025)
    np.testing.assert_allclose(-s.ce_length_m[-1] / (V_MAX * (T_END_S - p.onset_s)), 1.0, atol=0.01)
    np.testing.assert_allclose(
        p.ema * s.load_position_m[-1] / (V_MAX * (T_END_S - p.onset_s)), 1.0, atol=0.015
    )
    assert np.max(_see_force(s)) < 0.01 * F_MAX_N


@pytest.mark.parametrize("engine_name", ["mujoco", "reference"])
@pytest.mark.parametrize("name", ["xenopus", "other"])
def test_activation_trace_is_eq_7_closed_form(states, engine_name, name):
    s = states[engine_name][name]
    t = s.time_s
    np.testing.assert_allclose(s.activation, _activation_closed_form(s.params, t), rtol=1e-6, atol=1e-9)
    on, off = 0.1, 0.2
    np.testing.assert_array_equal(s.excitation, ((t >= on - 1e-12) & (t < off - 1e-12)).astype(float))


def test_the_other_condition_moves_like_the_reference(states):
    """The engine with every parameter changed follows the reference's force to 0.5% of its peak."""
    e, r = states["mujoco"]["other"], states["reference"]["other"]
    keep = ~_near_onset(e.time_s, e.params)
    engine_force, reference_force = _see_force(e)[keep], _see_force(r)[keep]
    np.testing.assert_allclose(engine_force, reference_force, rtol=0, atol=5e-3 * np.max(reference_force))


def test_reference_samples_at_the_engines_default_step_by_default():
    s = reference.simulate(Params(t_end_s=0.3))
    np.testing.assert_allclose(np.diff(s.time_s), mjstep.DEFAULT_TIMESTEP_S, rtol=1e-9)
    assert mjstep.DEFAULT_TIMESTEP_S == 1e-4
    assert s.engine == "reference" and np.isnan(s.timestep_s)


def _activation_closed_form(p, t):
    rise = (1.0 / p.act_b) * (
        1.0 - np.exp(-p.act_b * (np.clip(t, p.onset_s, p.offset_s) - p.onset_s) / p.act_a_s)
    )
    return rise * np.exp(-p.act_b * np.maximum(t - p.offset_s, 0.0) / p.act_a_s)


@pytest.mark.parametrize(
    ("params", "sample_dt_s"),
    [
        (Params(onset_s=0.0, duration_s=0.05, t_end_s=0.1), 1e-4),  # no rest before the onset
        (Params(onset_s=0.02, duration_s=0.03, t_end_s=0.05), 1e-4),  # the run ends at the offset
        (Params(onset_s=0.01, duration_s=0.01, t_end_s=0.03), 2e-5),  # samples finer than the edge tolerance
    ],
)
def test_reference_segments_at_the_excitation_edges(params, sample_dt_s):
    s = reference.simulate(params, sample_dt_s=sample_dt_s)
    assert s.time_s[-1] == pytest.approx(params.t_end_s, rel=1e-12)
    np.testing.assert_allclose(s.activation, _activation_closed_form(params, s.time_s), rtol=1e-6, atol=1e-9)
    assert np.all(np.diff(s.ce_length_m[s.time_s > params.onset_s]) < 0.0)  # the CE shortens from the onset


@pytest.mark.parametrize("sample_every", [1, 4])
def test_states_share_one_time_base_from_zero_to_t_end(sample_every):
    """Every trace has a sample per time, the clock's: 0, dt, ..., t_end (the last included)."""
    p = Params(t_end_s=0.25)
    dt = 2.5e-4
    (s,) = mjstep.simulate([p], timestep_s=dt, sample_every=sample_every)
    n = round(p.t_end_s / (dt * sample_every)) + 1
    np.testing.assert_allclose(s.time_s, np.arange(n) * dt * sample_every, rtol=0, atol=1e-12)
    for name in ("excitation", "activation", "ce_length_m", "mt_length_m", "load_position_m", "ce_work_J"):
        assert getattr(s, name).shape == (n,), name


def test_record_samples_every_step_by_default():
    clock = Params(onset_s=0.002, duration_s=0.002, t_end_s=0.01)
    model = pulley.build_model(clock)
    data = mujoco.MjData(model)
    controller = callback.Controller(model, compiled=True)
    with callback.installed(controller):
        qpos, _, _ = mjstep.record(model, data, controller, clock=clock)
    assert qpos.shape[0] == round(clock.t_end_s / model.opt.timestep) + 1
