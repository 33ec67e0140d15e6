"""Every trace of `hillmt_mj/sim/traces.py`, from hand-built states and by energy bookkeeping.

Part 1 feeds `derive` states made up here (they need not be a solution) and
checks each trace against its definition, written again here with the paper's
equations from the oracle `tests/paper_oracle.py`. Part 2 checks the definitions
on real runs of the reference: the work each element does, integrated over time, must equal
the change of the energy it stores, element by element.
"""

import numpy as np
import pytest

from hillmt_mj.params import Params
from hillmt_mj.sim.runs import run
from hillmt_mj.sim.states import States
from hillmt_mj.sim.traces import derive
from tests import paper_oracle

P = Params(
    mass_kg=2e-3,
    beta_kg_per_m=0.5,
    ema=0.05,
    f_max_N=7.0,
    v_max_m_per_s=0.3,
    stiffness_N_per_m=2000.0,
    onset_s=0.0,
    duration_s=0.005,
    t_end_s=0.01,
)


@pytest.fixture(scope="module")
def made_up():
    n = 41
    t = np.linspace(0.0, 0.01, n)
    rng = np.random.default_rng(7)
    act = rng.uniform(0.2, 1.0, n)
    ce = rng.uniform(-0.01, 0.0, n)
    # Stretches from slack (-2 mm) to 8 mm: forces 0 to 16 N, f up to 11 (past the cap).
    mt = ce + rng.uniform(-0.002, 0.008, n)
    states = States(
        params=P,
        time_s=t,
        excitation=(t < 0.005).astype(float),
        activation=act,
        ce_length_m=ce,
        mt_length_m=mt,
        mt_velocity_m_per_s=rng.uniform(-0.3, 0.1, n),
        load_position_m=-mt / P.ema,
        load_velocity_m_per_s=rng.uniform(-2.0, 6.0, n),
        engine="test",
        timestep_s=1e-4,
    )
    return states, derive(states)


def test_forces(made_up):
    s, tr = made_up
    force = P.stiffness_N_per_m * np.maximum(s.mt_length_m - s.ce_length_m, 0.0)  # Eq. 10
    assert np.any(force == 0.0) and np.any(force > 10.0)
    v = s.load_velocity_m_per_s
    np.testing.assert_allclose(tr.mt_force_N, force, rtol=1e-14)
    np.testing.assert_allclose(tr.load_force_N, P.ema * force, rtol=1e-14)  # Eq. 4
    # Eq. 1: the inertial force m a is what the load force leaves after drag.
    np.testing.assert_allclose(
        tr.inertial_force_N, P.ema * force - P.beta_kg_per_m * v * np.abs(v), rtol=1e-12
    )
    np.testing.assert_allclose(tr.drag_force_N, P.beta_kg_per_m * v**2, rtol=1e-14)  # Eq. 2


def test_lengths_and_velocities(made_up):
    s, tr = made_up
    force = P.stiffness_N_per_m * np.maximum(s.mt_length_m - s.ce_length_m, 0.0)
    ce_velocity = -np.array(
        [
            paper_oracle.ce_shortening_speed(f, a, f_max_N=P.f_max_N, v_max_m_per_s=P.v_max_m_per_s)
            for f, a in zip(force, s.activation, strict=True)
        ]
    )
    np.testing.assert_allclose(tr.ce_velocity_m_per_s, ce_velocity, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(tr.see_length_m, s.mt_length_m - s.ce_length_m, rtol=1e-14)
    np.testing.assert_allclose(tr.see_velocity_m_per_s, s.mt_velocity_m_per_s - ce_velocity, rtol=1e-9)
    for name in ("time_s", "excitation", "activation", "ce_length_m", "mt_length_m", "load_position_m"):
        np.testing.assert_array_equal(getattr(tr, name), getattr(s, name))
    np.testing.assert_array_equal(tr.mt_velocity_m_per_s, s.mt_velocity_m_per_s)
    np.testing.assert_array_equal(tr.load_velocity_m_per_s, s.load_velocity_m_per_s)
    assert (tr.params, tr.engine, tr.timestep_s) == (P, "test", 1e-4)


def test_powers_and_energy(made_up):
    s, tr = made_up
    force = P.stiffness_N_per_m * np.maximum(s.mt_length_m - s.ce_length_m, 0.0)
    ce_velocity = tr.ce_velocity_m_per_s  # pinned by test_lengths_and_velocities
    v = s.load_velocity_m_per_s
    # Power delivered = force x shortening velocity (velocities are negative when shortening).
    np.testing.assert_allclose(tr.mt_power_W, force * -s.mt_velocity_m_per_s, rtol=1e-14)
    np.testing.assert_allclose(tr.ce_power_W, force * -ce_velocity, rtol=1e-14)
    np.testing.assert_allclose(
        tr.see_power_W, force * -(s.mt_velocity_m_per_s - ce_velocity), rtol=1e-9, atol=1e-15
    )
    np.testing.assert_allclose(tr.drag_power_W, P.beta_kg_per_m * np.abs(v) ** 3, rtol=1e-14)
    np.testing.assert_allclose(tr.elastic_energy_J, force**2 / (2.0 * P.stiffness_N_per_m), rtol=1e-14)


def test_to_frame_has_one_column_per_trace(made_up):
    _, tr = made_up
    frame = tr.to_frame()
    assert len(frame) == tr.time_s.size
    assert "params" not in frame and "engine" not in frame and "timestep_s" not in frame
    np.testing.assert_array_equal(frame["mt_power_W"], tr.mt_power_W)
    assert frame.shape[1] == 20


def _so_far(power, t):
    """Cumulative trapezoidal integral from 0 (J)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))])


BOOKKEEPING = [
    Params(mass_kg=3e-3, beta_kg_per_m=0.25, ema=0.1, t_end_s=0.3),
    Params(mass_kg=30e-3, beta_kg_per_m=2.5, ema=0.025, t_end_s=0.3),
    Params(mass_kg=3e-3, beta_kg_per_m=2.5e-4, ema=0.025, t_end_s=0.3),
]


@pytest.mark.parametrize("params", BOOKKEEPING)
def test_energy_bookkeeping_per_element(params):
    """Work done = energy stored, element by element, on a reference run (trapezoid at 0.1 ms)."""
    tr = run(params, engine_name="reference").trace
    t, v, m = tr.time_s, tr.load_velocity_m_per_s, params.mass_kg
    kinetic = 0.5 * m * v**2
    drag_work = _so_far(tr.drag_power_W, t)
    ce_work = _so_far(tr.ce_power_W, t)
    scale = np.max(np.abs(ce_work))
    assert scale > 1e-3  # J: the runs do work
    tol = 1e-4 * scale

    def same(a, b):
        np.testing.assert_allclose(a, b, rtol=0, atol=tol)

    same(_so_far(tr.see_power_W, t), -tr.elastic_energy_J)  # SEE: recoil releases what was stored
    same(_so_far(tr.inertial_force_N * v, t), kinetic)  # plate: m a v = d(m v^2 / 2)/dt
    same(_so_far(tr.mt_power_W, t), kinetic + drag_work)  # MT power reaches the load
    same(_so_far(tr.load_force_N * v, t), _so_far(tr.mt_power_W, t))  # the lever loses nothing
    same(ce_work, tr.elastic_energy_J + kinetic + drag_work)
    same(_so_far(tr.drag_force_N * np.abs(v), t), drag_work)
    # Each piece is not negligible, so a wrong sign or factor on it shows.
    assert np.max(tr.elastic_energy_J) > 0.02 * scale
    assert np.max(drag_work) > 0.02 * scale or np.max(kinetic) > 0.02 * scale
