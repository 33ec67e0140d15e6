"""The compiled control callback against the numpy one: the same bits, the same reach.

`Controller(compiled=True)` runs `hillmt_mj.compiled`, installed as a native
function pointer; `compiled=False` is the numpy callback. Both call the same
law kernels of `muscle`, so their states must agree bit for bit.
"""

import copy

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.control import callback
from hillmt_mj.params import paper_grid
from hillmt_mj.sim import mjstep
from tests.helpers import CONDITIONS, crank_host, run_host

FIELDS = ("activation", "ce_length_m", "mt_length_m", "load_position_m", "load_velocity_m_per_s")


def test_the_paper_batch_is_bit_identical():
    conditions = paper_grid()
    ours = mjstep.simulate(conditions, timestep_s=2.5e-4, compiled=True)
    plain = mjstep.simulate(conditions, timestep_s=2.5e-4, compiled=False)
    for a, b in zip(ours, plain, strict=True):
        for field in FIELDS:
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert np.ptp(ours[0].load_position_m) > 0.0  # it moved


def _host_with_shared_drag():
    """Cranks with units on hinges and drag at the rim, plus a second drag site on crank 0."""
    spec = crank_host(CONDITIONS)
    body = spec.body("crank0")
    body.add_site(name="hub", pos=[0.02, 0.01, 0.0])
    hillmt_mj.add_drag(spec, site="hub", beta_kg_per_m=0.1)
    return spec.compile()


@pytest.fixture(scope="module")
def host():
    return _host_with_shared_drag()


def test_a_host_with_units_on_hinges_and_drag_sites_is_bit_identical(host):
    d_c, *compiled_run = run_host(host, CONDITIONS[0], controller=hillmt_mj.Controller(host, compiled=True))
    d_p, *plain_run = run_host(host, CONDITIONS[0], controller=hillmt_mj.Controller(host, compiled=False))
    for a, b in zip(compiled_run, plain_run, strict=True):
        np.testing.assert_array_equal(a, b)
    assert np.ptp(compiled_run[0]) > 0.0


def test_drag_is_written_then_released(host):
    d = mujoco.MjData(host)
    d.qvel[:] = 1.0  # rad/s
    plain = mujoco.MjData(host)
    plain.qvel[:] = 1.0
    with hillmt_mj.installed(hillmt_mj.Controller(host, compiled=False)):
        mujoco.mj_forward(host, plain)
        expected = plain.xfrc_applied.copy()
    controller = hillmt_mj.Controller(host, compiled=True)
    controller.bind(d)
    with hillmt_mj.installed(controller):
        mujoco.mj_forward(host, d)
        np.testing.assert_array_equal(d.xfrc_applied, expected)
        assert expected[host.body("crank0").id].any()
    assert not d.xfrc_applied.any()


def test_an_unbound_data_with_drag_warns(host):
    d = mujoco.MjData(host)
    d.qvel[:] = 1.0
    with pytest.warns(UserWarning, match="not given"):
        with hillmt_mj.installed(hillmt_mj.Controller(host, compiled=True)):
            mujoco.mj_forward(host, d)


def test_then_takes_the_python_path_and_gives_the_same_bits(host):
    calls = []
    controller = hillmt_mj.Controller(host, compiled=True, then=lambda m, d: calls.append(1))
    _, *chained = run_host(host, CONDITIONS[0], controller=controller)
    _, *native = run_host(host, CONDITIONS[0], controller=hillmt_mj.Controller(host, compiled=True))
    assert len(calls) == 4 * round(CONDITIONS[0].t_end_s / host.opt.timestep)  # RK4: 4 calls a step
    for a, b in zip(chained, native, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_copy_it_has_not_read_is_driven_by_its_structure(host):
    _, *original = run_host(host, CONDITIONS[0], controller=hillmt_mj.Controller(host, compiled=True))
    twin = copy.copy(host)
    _, *copied = run_host(twin, CONDITIONS[0], controller=hillmt_mj.Controller(host, compiled=True))
    for a, b in zip(original, copied, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_model_it_has_not_read_raises_after_the_block(host):
    other = copy.copy(host)
    other.numeric("u0/hillmt_f_max").data[0] = 20.0  # N: another structure than the Controller's model
    d = mujoco.MjData(other)
    with pytest.raises(callback.UnknownModelError, match="plan"):
        with hillmt_mj.installed(hillmt_mj.Controller(host, compiled=True)):  # d not named
            mujoco.mj_step(other, d, 10)
    # Named through its data, the same model is read before the first step and driven.
    _, *named = run_host(other, CONDITIONS[0], controller=hillmt_mj.Controller(host, compiled=True))
    _, *own = run_host(other, CONDITIONS[0], controller=hillmt_mj.Controller(other, compiled=True))
    for a, b in zip(named, own, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_copy_it_has_read_runs_in_threads_like_the_plain_path(host):
    rollout = pytest.importorskip("mujoco.rollout")
    twin = copy.deepcopy(host)
    n = 1500  # 0.15 s: the excitation is on from 0.1 s
    ctrl = np.zeros((2, n, host.nu))
    for u in hillmt_mj.Controller(host).units:
        ctrl[:, 1000:, u.actuator] = 1.0
    state0 = np.zeros(mujoco.mj_stateSize(host, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    mujoco.mj_getState(host, mujoco.MjData(host), state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    out = {}
    for compiled in (True, False):
        controller = hillmt_mj.Controller(host, compiled=compiled)
        controller.plan(twin)
        datas = [mujoco.MjData(host), mujoco.MjData(host)]
        for d in datas:
            controller.bind(d)
        with hillmt_mj.installed(controller):
            out[compiled], _ = rollout.rollout(
                [host, twin], datas, np.tile(state0, (2, 1)), ctrl
            )  # a thread per mjData
    assert np.abs(out[True][0, -1]).max() > 0.0
    np.testing.assert_array_equal(out[True], out[False])
