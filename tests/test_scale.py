"""Sweeps at scale (issue 21): a batch compiled once and written into, and a run recorded by
`mujoco.rollout`, each the same bits as the path it replaces.
"""

import random

import mujoco
import numpy as np
import pytest

from hillmt_mj.control import schedule
from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.model import pulley
from hillmt_mj.model.components import attach
from hillmt_mj.params import Params
from hillmt_mj.sim import mjstep
from hillmt_mj.sim.states import steps_in

DT_S = 2.5e-4


def _conditions(seed: int, n: int) -> list[Params]:
    """Random conditions within the paper's ranges, the SEE's stiffness and the added mass varied too."""
    rng = random.Random(seed)
    return [
        Params(
            mass_kg=10 ** rng.uniform(-3.5, -1.5),
            beta_kg_per_m=10 ** rng.uniform(-3.6, 0.4),
            ema=rng.uniform(0.025, 0.1),
            stiffness_N_per_m=rng.choice([1667.0, 2500.0, 5000.0]),
            foot_volume_m3=rng.choice([0.0, 1e-6]),
        )
        for _ in range(n)
    ]


def _fields(model: mujoco.MjModel) -> dict[str, bytes]:
    """Every array and byte field of a model, and its statistics, as bytes."""
    out = {}
    for name in dir(model):
        if name.startswith("_"):
            continue
        try:
            value = getattr(model, name)
        except Exception:  # a property that needs arguments or is not readable here
            continue
        if isinstance(value, np.ndarray):
            out[name] = value.tobytes()
        elif isinstance(value, bytes):
            out[name] = value
    stat = model.stat
    values = [stat.meaninertia, stat.meanmass, stat.meansize, stat.extent, *stat.center]
    out["stat"] = np.array(values).tobytes()
    return out


def _run(model: mujoco.MjModel, conditions: list[Params]) -> list[np.ndarray]:
    clock = conditions[0]
    burst = schedule.Bursts(clock.onset_s, clock.duration_s)
    controller = Controller(
        model,
        excitation={pulley.batch_prefix(i): burst for i in range(len(conditions))},
        warn_unvalidated=False,
    )
    recording = mjstep.record(model, mujoco.MjData(model), controller, t_end_s=0.1)
    return [*recording, recording.excitation]


def test_a_batch_written_into_is_a_fresh_build_field_for_field_and_runs_the_same():
    n = 12
    first = _conditions(1, n)
    pulley.build_batch(first, timestep_s=DT_S, reuse=True)  # attaches the copies
    for seed in (2, 3):
        conditions = _conditions(seed, n)
        reused = pulley.build_batch(conditions, timestep_s=DT_S, reuse=True)
        fresh = pulley.build_batch(conditions, timestep_s=DT_S)
        a, b = _fields(reused), _fields(fresh)
        assert a.keys() == b.keys()
        assert [k for k in b if a[k] != b[k]] == []
        for x, y in zip(_run(reused, conditions), _run(fresh, conditions), strict=True):
            assert x.tobytes() == y.tobytes()


def test_a_batch_attached_in_groups_is_the_batch_attached_copy_by_copy():
    conditions = _conditions(5, pulley.GROUP + 3) + [Params(dynamic_ema=True)]
    one_by_one = pulley._host(None)
    one_by_one.modelname = "hillmt_batch"
    one_by_one.option.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    for i, params in enumerate(conditions):
        attach(one_by_one, prefix=f"c{i}/", params=params)
    one_by_one.option.timestep = DT_S
    a, b = _fields(pulley.build_batch(conditions, timestep_s=DT_S)), _fields(one_by_one.compile())
    assert [k for k in b if a[k] != b[k]] == []


def test_a_batch_with_the_crank_is_built_afresh():
    conditions = [Params(), Params(dynamic_ema=True)]
    pulley.build_batch(conditions, timestep_s=DT_S, reuse=True)
    reused = pulley.build_batch(conditions, timestep_s=DT_S, reuse=True)
    fresh = pulley.build_batch(conditions, timestep_s=DT_S)
    a, b = _fields(reused), _fields(fresh)
    assert [k for k in b if a[k] != b[k]] == []
    assert not any(key[0] == 2 for key in pulley._TEMPLATES)


def _python_loop(model, data, controller, n_steps, sample_every):
    """The stepping `record` did before rollout: mj_step from Python, sampled."""
    rows = n_steps // sample_every + 1
    out = [np.empty((rows, k)) for k in (model.nq, model.nv, model.na)]
    out.append(np.empty(rows))
    out.append(np.empty((rows, len(controller.units))))
    none = np.array([], dtype=int)
    with installed(controller, data):
        mjstep._step_in_python(model, data, out, controller.units, none, 0, 0, n_steps, sample_every)
    return out[:4]


@pytest.mark.parametrize("sample_every", [1, 2, 3])
def test_a_rollout_records_the_python_loops_states_bit_for_bit(monkeypatch, sample_every):
    # Chunks of 300 steps: the state is carried across rollout calls.
    monkeypatch.setattr(mjstep, "ROLLOUT_CHUNK", 300)
    conditions = _conditions(4, 6)
    clock = conditions[0]
    n_steps = steps_in(clock.t_end_s, DT_S, "t_end_s")
    runs = []
    for how in ("loop", "rollout"):
        model = pulley.build_batch(conditions, timestep_s=DT_S)
        burst = schedule.Bursts(clock.onset_s, clock.duration_s)
        prefixes = [pulley.batch_prefix(i) for i in range(len(conditions))]
        controller = Controller(model, excitation=dict.fromkeys(prefixes, burst), warn_unvalidated=False)
        data = mujoco.MjData(model)
        if how == "loop":
            runs.append(_python_loop(model, data, controller, n_steps, sample_every))
        else:
            recording = mjstep.record(
                model, data, controller, t_end_s=clock.t_end_s, sample_every=sample_every
            )
            runs.append([*recording, recording.time_s])
    for x, y in zip(*runs, strict=True):
        assert x.shape == y.shape
        assert x.tobytes() == y.tobytes()


def test_values_is_value_at_each_time():
    burst = schedule.Bursts(0.01, 0.05, period_s=0.1, count=2)
    times = np.arange(0, 0.3, DT_S)
    expected = [schedule.value(burst, t, timestep_s=DT_S) for t in times]
    assert schedule.values(burst, times, timestep_s=DT_S).tolist() == expected


def test_a_sweeps_batch_records_every_step_from_0_to_t_end_as_simulate_does():
    """`each` (a sweep batch's call, with its defaults) is `simulate` at one sample a step, bit for bit."""
    conditions = _conditions(5, 3)
    clock = conditions[0]
    n_steps = steps_in(clock.t_end_s, DT_S, "t_end_s")
    want = mjstep.simulate(conditions, timestep_s=DT_S, sample_every=1, warn_unvalidated=False)
    got = list(mjstep.each(conditions, timestep_s=DT_S, warn_unvalidated=False, reuse_model=True))
    assert len(got) == len(want) == 3
    for g, w in zip(got, want, strict=True):
        assert g.end_reason == "t_end"
        # Hand values: a sample at 0, one a step, the last at t_end.
        assert len(g.time_s) == n_steps + 1
        assert g.time_s[0] == 0.0 and g.time_s[1] == DT_S
        assert g.time_s[-1] == pytest.approx(clock.t_end_s, rel=1e-12)
        for name in ("time_s", "excitation", "activation", "ce_length_m", "ce_work_J", "mt_length_m"):
            assert getattr(g, name).shape == (n_steps + 1,)
            assert getattr(g, name).tobytes() == getattr(w, name).tobytes(), name
        for name in ("mt_velocity_m_per_s", "load_position_m", "load_velocity_m_per_s"):
            assert getattr(g, name).tobytes() == getattr(w, name).tobytes(), name
