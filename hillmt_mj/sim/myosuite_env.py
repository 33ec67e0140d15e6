"""A MyoSuite environment on compliant units: `make_compliant` applied to a made env, in place.

MyoSuite (3.0) builds each CPU environment on a compiled `MjModel` and keeps
the `MjSpec` it came from (`env.unwrapped._mj_spec`). `make_compliant_env`
converts that spec's native muscles (`make_compliant`), compiles it, and
swaps the converted model and a new `MjData` into the env, so that the env's
own `step` and `reset` run the units. The action vector means what it meant
on the native env: the actuators keep their names, indices and ctrlrange, and
the env's map from action to ctrl (`normalize_act`: MyoSuite's sigmoid on the
muscles) is kept on the converted muscles, which are no longer MuJoCo muscles
(`mjDYN_MUSCLE`), where MyoSuite would map them linearly instead.

Three things the env reads from the model would otherwise change, and are
kept as the native env has them:

- the model edits the env made after compiling (myoLeg's envs move the
  terrain out of the way and hide geoms: `geom_pos`, `geom_rgba`) are copied
  onto the converted model;
- the observation's ``"act"`` is each actuator's activation, one per
  muscle as before, not `data.act` (a unit holds three states there);
- the activation penalty (``"act_reg"`` of the reach tasks, ``"act_mag"`` of
  the walk tasks) is divided by `model.na`, which counts the units' three
  states: its weight is scaled by the converted na over the native's.

After a reset (which zeroes `data.act`, at the env's keyframe or random pose)
every unit is put in force balance (`equilibrate`). The units move only
under a `Controller`: step and reset the env inside
``with hillmt_mj.installed(hillmt_mj.Controller(env.unwrapped.model), env.unwrapped.data):``.
MyoSuite is not imported here; the env is any object with the attributes
below.
"""

from __future__ import annotations

import mujoco
import numpy as np

from hillmt_mj.model.compliant import make_compliant
from hillmt_mj.model.notices import empty_prefix_quiet
from hillmt_mj.sim.equilibrium import equilibrate

#: What a MyoSuite CPU env must have: its model and data, its spec, and its muscle mask (CtrlStageHost's).
REQUIRED = ("model", "data", "_mj_spec", "_muscle_act_ind", "_get_obs_dict", "reset")
#: The reward terms MyoSuite's leg tasks divide by model.na (reach.py's and walk.py's get_reward_dict).
ACTIVATION_TERMS = ("act_reg", "act_mag")


def _edited_fields(live: mujoco.MjModel, fresh: mujoco.MjModel) -> list[str]:
    """The model arrays the env changed after compiling: where its live model differs from its spec's."""
    edited = []
    for name in dir(live):
        if name.startswith("_"):
            continue
        a, b = getattr(live, name), getattr(fresh, name, None)
        if isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype != object:
            if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
                edited.append(name)
    return edited


def _activations(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Each stateful actuator's activation: its first state, a unit's and a native muscle's alike."""
    return data.act[model.actuator_actadr[model.actuator_actnum > 0]].copy()


def make_compliant_env(env, *, muscles="*", unconvertible: str = "skip", **make_compliant_kwargs):
    """Replace the native muscles of a made MyoSuite CPU environment by units, in place.

    Args:
        env: a MyoSuite 3.0 CPU env as `gymnasium.make` returns it (its
            wrappers kept) or its `unwrapped`; reset it after this call.
        muscles: `make_compliant`'s selection (default: every muscle).
        unconvertible: `make_compliant`'s; "skip" (default here) leaves the
            muscles that cannot be converted native (myoLeg's glmax3_r and
            glmax3_l) and names them in one warning.
        make_compliant_kwargs: further `make_compliant` arguments (law,
            tendon_strain_at_f_max, activation_dynamics, ...).

    Returns:
        `make_compliant`'s mapping table.

    Raises:
        TypeError: env lacks what a MyoSuite CPU env has (`REQUIRED`).
        ValueError: the env changed actuator fields of its compiled model
            (a muscle condition applied to the model), which the converted
            units would not carry; or a model edit that the conversion
            changed the shape of.
    """
    base = getattr(env, "unwrapped", env)
    missing = [name for name in REQUIRED if not hasattr(base, name)]
    if missing:
        raise TypeError(f"not a MyoSuite CPU environment: {type(base).__name__} has no {', '.join(missing)}")
    native, spec = base.model, base._mj_spec
    with empty_prefix_quiet():
        fresh = spec.compile()
    edited = _edited_fields(native, fresh)
    if touched := [name for name in edited if name.startswith("actuator_")]:
        raise ValueError(f"the env changed its model's {', '.join(touched)} after compiling: not converted")
    table = make_compliant(
        spec, muscles=muscles, unconvertible=unconvertible, model=fresh, **make_compliant_kwargs
    )
    with empty_prefix_quiet():
        converted = spec.compile()
    for name in edited:
        target = getattr(converted, name)
        if target.shape != getattr(native, name).shape:
            raise ValueError(f"the env's edit of {name} does not fit the converted model")
        target[...] = getattr(native, name)
    muscle_mask = np.asarray(base._muscle_act_ind).copy()  # the native map from action to ctrl
    weights = getattr(base, "rwd_keys_wt", None)
    if isinstance(weights, dict):  # a new dict: MyoSuite shares its class's default among its envs
        scale = converted.na / native.na
        base.rwd_keys_wt = {k: w * scale if k in ACTIVATION_TERMS else w for k, w in weights.items()}
    base.model, base.data = converted, mujoco.MjData(converted)
    base._muscle_act_ind = muscle_mask
    native_obs, native_reset = base._get_obs_dict, base.reset

    def get_obs_dict(accessor):
        obs = native_obs(accessor)
        if "act" in obs:
            obs["act"] = _activations(base.model, base.data)
        return obs

    def reset(*args, **kwargs):
        _, info = native_reset(*args, **kwargs)
        equilibrate(base.model, base.data)
        mujoco.mj_forward(base.model, base.data)  # the forces and sensors of the balanced fibres
        obs = base._obs_dict_to_vec(base._get_obs_dict(base._accessor))
        return base._ensure_obs_gymnasium_compliant(obs), info

    base._get_obs_dict, base.reset = get_obs_dict, reset
    return table
