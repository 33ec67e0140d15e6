"""The one integrator seam: `integrate.simulate` runs either integrator and gives the same kind of States."""

import numpy as np
import pytest

from hillmt_mj.params import Params
from hillmt_mj.sim import integrate, mjstep, reference, runs

#: Short runs: the seam is under test, not the model.
SHORT = {"onset_s": 0.01, "duration_s": 0.02, "t_end_s": 0.05}
CONDITIONS = [Params(**SHORT), Params(mass_kg=30e-3, **SHORT)]
DT = 2.5e-4


def test_both_integrators_give_states_on_one_time_base():
    ours = integrate.simulate(CONDITIONS, integrator="mujoco", timestep_s=DT, warn_unvalidated=False)
    truth = integrate.simulate(CONDITIONS, integrator="reference", timestep_s=DT)
    assert len(ours) == len(truth) == len(CONDITIONS)
    for a, b, p in zip(ours, truth, CONDITIONS, strict=True):
        assert a.params == b.params == p
        assert (a.engine, b.engine) == ("mujoco", "reference")
        np.testing.assert_array_equal(a.time_s, b.time_s)
        assert a.activation.shape == b.activation.shape == a.time_s.shape


def test_it_is_what_each_side_gives_alone():
    ours = integrate.simulate(CONDITIONS[:1], integrator="mujoco", timestep_s=DT, warn_unvalidated=False)[0]
    alone = mjstep.simulate(CONDITIONS[:1], timestep_s=DT, warn_unvalidated=False)[0]
    np.testing.assert_array_equal(ours.mt_velocity_m_per_s, alone.mt_velocity_m_per_s)
    truth = integrate.simulate(CONDITIONS[:1], integrator="reference", timestep_s=DT)[0]
    solved = reference.simulate(CONDITIONS[0], sample_dt_s=DT)
    np.testing.assert_array_equal(truth.activation, solved.activation)


def test_a_sample_interval_coarser_than_the_step_thins_the_mujoco_samples():
    fine = integrate.simulate(CONDITIONS[:1], timestep_s=DT / 2, sample_dt_s=DT, warn_unvalidated=False)[0]
    truth = integrate.simulate(CONDITIONS[:1], integrator="reference", timestep_s=DT)[0]
    np.testing.assert_array_equal(fine.time_s, truth.time_s)


def test_an_unknown_integrator_is_refused_by_name():
    with pytest.raises(ValueError, match="unknown engine 'euler'"):
        integrate.simulate(CONDITIONS, integrator="euler")
    assert runs.ENGINES == integrate.INTEGRATORS == ("mujoco", "reference")
