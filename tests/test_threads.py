"""One installation for many threads: each thread's Controller joins it, none takes another's callback."""

import contextlib
import threading

import mujoco
import numpy as np
import pytest

from hillmt_mj.control import compiled, install
from hillmt_mj.control.callback import Controller, InstallationError, installed
from hillmt_mj.model import pulley
from hillmt_mj.params import paper_grid
from hillmt_mj.sim import mjstep

SHORT = {"onset_s": 0.01, "duration_s": 0.02, "t_end_s": 0.05}
DT = 2.5e-4
FIELDS = ("activation", "ce_length_m", "ce_work_J", "load_position_m", "load_velocity_m_per_s")


def _batches() -> list[list]:
    """Two batches of the same size (so that both threads reuse batch specs of one key)."""
    grid = [p.replace(**SHORT) for p in paper_grid()[:6]]
    return [grid[:3], grid[3:]]


def test_two_threads_in_one_shared_installation_give_the_states_each_gives_alone():
    batches = _batches()
    alone = [mjstep.simulate(b, timestep_s=DT) for b in batches]
    together, errors = [[], []], []
    start = threading.Barrier(2)

    def run(i):
        try:
            start.wait()
            # Several times over: each run registers and unregisters its model while the other steps.
            for _ in range(4):
                together[i].append(mjstep.simulate(batches[i], timestep_s=DT, reuse_model=True))
        except Exception as err:  # handed to the test's thread
            errors.append(err)

    held = set(compiled._held)
    with install.shared():
        threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    assert not errors, errors
    assert set(compiled._held) == held  # every run's model unregistered
    for mine, runs in zip(alone, together, strict=True):
        assert len(runs) == 4
        for states in runs:
            for a, b in zip(mine, states, strict=True):
                for field in FIELDS:
                    np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_act_dyn() is None
    assert mujoco.get_mjcb_act_bias() is None


def test_a_controller_that_runs_from_python_cannot_join_a_shared_installation():
    model = pulley.build_batch(_batches()[0], timestep_s=DT)
    plain = Controller(model, compiled=False, warn_unvalidated=False)
    with install.shared():
        with pytest.raises(InstallationError, match="cannot join a shared installation"):
            with installed(plain, mujoco.MjData(model)):
                pass
    # Nothing is left behind: the same Controller installs on its own after.
    with installed(plain, mujoco.MjData(model)):
        assert mujoco.get_mjcb_control() is not None
    assert mujoco.get_mjcb_control() is None


def test_a_shared_installation_is_one_at_a_time():
    model = pulley.build_batch(_batches()[0], timestep_s=DT)
    controller = Controller(model, warn_unvalidated=False)
    with installed(controller, mujoco.MjData(model)):
        with pytest.raises(InstallationError, match="another hillmt_mj Controller is installed"):
            with install.shared():
                pass
    with install.shared():
        with pytest.raises(InstallationError, match="by a shared installation"):
            with install.shared():
                pass
    assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_act_dyn() is None
    assert mujoco.get_mjcb_act_bias() is None


def test_one_controller_joins_from_one_thread_at_a_time():
    model = pulley.build_batch(_batches()[0], timestep_s=DT)
    controller = Controller(model, warn_unvalidated=False)
    data = mujoco.MjData(model)
    inside, leave, errors = threading.Event(), threading.Event(), []

    def hold():
        with installed(controller, data):
            inside.set()
            leave.wait()

    with install.shared():
        holder = threading.Thread(target=hold)
        holder.start()
        inside.wait()
        try:
            with pytest.raises(InstallationError, match="another thread of the shared installation"):
                with installed(controller, mujoco.MjData(model)):
                    pass
        except Exception as err:
            errors.append(err)
        finally:
            leave.set()
            holder.join()
        # Nested in one thread (a block around `record`, which installs it too): the outer block takes it out.
        with installed(controller, data), installed(controller, data):
            mujoco.mj_step(model, data)
        assert model._address not in compiled._held
    assert not errors, errors


def test_a_batch_lets_go_of_its_turn_while_it_steps_and_only_then(monkeypatch):
    turn, held_while_stepping = threading.Lock(), []
    real = mjstep._stepping

    @contextlib.contextmanager
    def spy():
        with real():
            held_while_stepping.append(turn.locked())
            yield

    monkeypatch.setattr(mjstep, "_stepping", spy)
    with mjstep.taking_turns(turn):
        mjstep.simulate(_batches()[0], timestep_s=DT)
        assert turn.locked()  # held again once the stepping is done
    assert held_while_stepping and not any(held_while_stepping)
    assert not turn.locked()


def test_nested_blocks_in_one_thread_leave_the_model_to_the_outer_one():
    # Two `record`s in a row inside one block: each nested block gives back only its own depth.
    model = pulley.build_batch(_batches()[0], timestep_s=DT)
    controller = Controller(model, warn_unvalidated=False)
    data = mujoco.MjData(model)
    with install.shared():
        with installed(controller, data):
            for _ in range(2):
                with installed(controller, data):
                    mujoco.mj_step(model, data)
                assert model._address in compiled._held  # still the outer block's
        assert model._address not in compiled._held
