"""The control callback is installed only for a run and always restored."""

import mujoco
import numpy as np
import pytest

from hillmt_mj.control import callback
from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep

SHORT = Params(mass_kg=3e-3, beta_kg_per_m=0.25, ema=0.05, t_end_s=0.25)


def _sentinel(m, d):
    pass


def test_installed_restores_the_previous_callback_even_when_raising():
    mujoco.set_mjcb_control(_sentinel)
    try:
        with pytest.raises(RuntimeError, match="boom"):
            with callback.installed(lambda m, d: None):
                assert mujoco.get_mjcb_control() is not _sentinel
                raise RuntimeError("boom")
        assert mujoco.get_mjcb_control() is _sentinel
    finally:
        mujoco.set_mjcb_control(None)


def test_runs_are_identical_before_and_after_a_run_that_raised():
    first = mjstep.simulate([SHORT])[0]
    # A timestep far too large for the lightest load blows the explicit unit step up.
    with pytest.raises(mjstep.SimulationError):
        mjstep.simulate(
            [Params(mass_kg=0.3e-3, beta_kg_per_m=2.5e-4, ema=0.1)], timestep_s=0.05, unit_step="explicit"
        )
    assert mujoco.get_mjcb_control() is None
    second = mjstep.simulate([SHORT])[0]
    for name in ("activation", "ce_length_m", "mt_length_m", "load_position_m", "load_velocity_m_per_s"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))


def test_whole_state_is_in_mjdata():
    from hillmt_mj.model import pulley

    m = pulley.build_model(SHORT)
    d = mujoco.MjData(m)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    restored = mujoco.MjData(m)
    with callback.installed(callback.Controller(m), d, restored):
        d.ctrl[m.actuator("hillmt_mtu").id] = 1.0
        mujoco.mj_step(m, d, 500)
        saved = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, saved, spec)
        mujoco.mj_step(m, d, 300)
        after = d.qpos.copy()
        mujoco.mj_setState(m, restored, saved, spec)
        mujoco.mj_step(m, restored, 300)
    np.testing.assert_array_equal(restored.qpos, after)
