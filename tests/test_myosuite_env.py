"""MyoSuite's own myoLeg environments on the converted leg, stepped by the native env's action vectors.

`make_compliant_env` (hillmt_mj/sim/myosuite_env.py) converts a made MyoSuite
env's muscles in place. Each env here is made twice, native and converted,
with the network cut (the sockets refuse to connect): MyoSuite takes its
models from the installed myo-sim package and fetches nothing. The native env
steps bare, the converted one inside a Controller's block.
"""

from __future__ import annotations

import socket
import warnings

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.sim.myosuite_env import make_compliant_env

STAND = "myoLegStandRandom-v0"  # the reach task: stand, the pelvis at a target, from a random pose
WALK = "myoLegWalk-v0"
STEPS = 10  # env steps (MyoSuite's frame_skip of host steps each)
SEED = 1


def _refuse(*args, **kwargs):
    raise OSError("the network is cut in tests/test_myosuite_env.py")


@pytest.fixture(scope="module")
def envs():
    """env id -> (native env, converted env, mapping table), made and converted offline."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(socket.socket, "connect", _refuse)
        patch.setattr(socket.socket, "connect_ex", _refuse)
        pytest.importorskip("myosuite")
        from myosuite.utils import gym

        made = {}
        for env_id in (STAND, WALK):
            native, converted = gym.make(env_id), gym.make(env_id)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the one line naming glmax3_r and glmax3_l
                table = make_compliant_env(converted)
            made[env_id] = native, converted, table
        yield made


def _names(env) -> list[str]:
    m = env.unwrapped.model
    return [m.actuator(i).name for i in range(m.nu)]


def _actions(env) -> list[np.ndarray]:
    """STEPS action vectors drawn uniformly over the action space, the same on every call."""
    rng = np.random.default_rng(SEED)
    space = env.action_space
    return [rng.uniform(space.low, space.high).astype(space.dtype) for _ in range(STEPS)]


def _warnings(d: mujoco.MjData) -> dict:
    return {mujoco.mjtWarning(i).name: w.number for i, w in enumerate(d.warning) if w.number}


def _run(env, actions, converted: bool) -> list[dict]:
    """Reset at SEED and step by `actions`: per step, what the env returned and its data then held."""
    base = env.unwrapped
    out = []

    def go():
        env.reset(seed=SEED)
        for action in actions:
            obs, reward, terminated, _, info = env.step(action)
            m, d = base.model, base.data
            out.append(
                {
                    "ctrl": d.ctrl.copy(),
                    "force_N": d.actuator_force.copy(),
                    "activation": d.act[m.actuator_actadr].copy(),
                    "obs": obs,
                    "reward": reward,
                    "terminated": terminated,
                    "obs_dict": info["obs_dict"],
                }
            )

    if converted:
        with hillmt_mj.installed(hillmt_mj.Controller(base.model), base.data):
            go()
    else:
        go()
    return out


@pytest.mark.slow
def test_the_converted_env_keeps_the_native_ones_actions_and_observations(envs):
    for native, converted, table in envs.values():
        assert _names(converted) == _names(native)
        assert converted.action_space == native.action_space
        assert converted.observation_space == native.observation_space
        assert sorted(table.loc[~table["converted"], "actuator"]) == ["glmax3_l", "glmax3_r"]
        assert int(table["converted"].sum()) == native.unwrapped.model.nu - 2
        m = converted.unwrapped.model
        muscles = m.actuator_dyntype == mujoco.mjtDyn.mjDYN_MUSCLE
        assert muscles.sum() == 2  # the two left native; the units are MuJoCo muscles no more
        assert converted.unwrapped._muscle_act_ind.all()  # yet MyoSuite maps every action as a muscle's
        for field in ("geom_pos", "geom_rgba"):  # the env's edits of its model (the terrain moved away)
            np.testing.assert_array_equal(getattr(m, field), getattr(native.unwrapped.model, field))


@pytest.mark.slow
@pytest.mark.parametrize("env_id", [STAND, WALK])
def test_a_random_action_vector_steps_both_envs_alike(envs, env_id):
    native, converted, _ = envs[env_id]
    actions = _actions(native)
    done = {}
    for key, env in (("native", native), ("converted", converted)):
        done[key] = _run(env, actions, converted=key == "converted")
        d, m = env.unwrapped.data, env.unwrapped.model
        assert d.time == pytest.approx(STEPS * env.unwrapped.frame_skip * m.opt.timestep, rel=1e-12), key
        assert _warnings(d) == {}, key
        assert np.isfinite(d.qpos).all() and np.isfinite(d.act).all(), key
        for step in done[key]:
            assert np.isfinite(step["force_N"]).all() and env.observation_space.contains(step["obs"]), key
            assert not step["terminated"], key
    for a, b in zip(done["native"], done["converted"], strict=True):
        np.testing.assert_array_equal(b["ctrl"], a["ctrl"])  # the same action, the same excitations


@pytest.mark.slow
def test_an_action_on_soleus_r_alone_pulls_soleus_r_on_both(envs):
    native, converted, _ = envs[STAND]
    names = _names(native)
    soleus = names.index("soleus_r")
    rest = np.full(native.action_space.shape, native.action_space.low, dtype=np.float32)
    push = rest.copy()
    push[soleus] = native.action_space.high[soleus]
    for key, env in (("native", native), ("converted", converted)):
        still = _run(env, [rest] * STEPS, converted=key == "converted")
        pushed = _run(env, [push] * STEPS, converted=key == "converted")
        for step, (a, b) in enumerate(zip(still, pushed, strict=True)):
            changed = np.abs(b["force_N"] - a["force_N"])
            assert names[int(np.argmax(changed))] == "soleus_r", (key, step)
            assert b["force_N"][soleus] < a["force_N"][soleus], (key, step)  # more tension (negative)
            assert names[int(np.argmax(b["obs_dict"]["act"]))] == "soleus_r", (key, step)


@pytest.mark.slow
def test_the_observed_activation_is_one_per_muscle_and_the_reward_the_native_ones(envs):
    native, converted, _ = envs[STAND]
    base = converted.unwrapped
    actions = _actions(native)
    for step in _run(converted, actions, converted=True):
        obs = step["obs_dict"]
        np.testing.assert_array_equal(obs["act"], step["activation"])
        # MyoSuite's act_reg divides by model.na (three states a unit): weighed back, the native's reward.
        assert base.model.na > native.unwrapped.model.na
        want = native.unwrapped.get_reward_dict(obs)["dense"]
        assert base.get_reward_dict(obs)["dense"] == pytest.approx(want, rel=1e-12, abs=1e-12)


@pytest.mark.slow
def test_a_reset_puts_every_unit_in_force_balance(envs):
    _, converted, _ = envs[STAND]
    base = converted.unwrapped
    with hillmt_mj.installed(hillmt_mj.Controller(base.model), base.data):
        converted.reset(seed=SEED + 1)  # a random pose
    assert not np.array_equal(base.data.qpos, base.model.key_qpos[0])
    again = mujoco.MjData(base.model)
    again.qpos[:], again.qvel[:], again.act[:] = base.data.qpos, base.data.qvel, base.data.act
    hillmt_mj.equilibrate(base.model, again)
    np.testing.assert_array_equal(again.act, base.data.act)


def test_an_object_that_is_not_a_myosuite_env_is_refused():
    with pytest.raises(TypeError, match="not a MyoSuite CPU environment"):
        make_compliant_env(object())
