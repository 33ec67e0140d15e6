"""`hillmt_mj.equilibrate` (sim/equilibrium.py) on the tendon host, both laws, against hand values.

At the balance the law's fibre rate is zero, so the tendon's force is the
fibre's isometric force at its length: for De Groote F_max (a f_L + f_PE)
(no pennation here) and the tendon curve at (L_MT - L_f)/L_s, each computed
here from `degroote`'s curves; for the paper law the SEE's k x stretch equals
a F_max. The unit then holds its force while the pose and activation are held.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import hillmt_mj
from hillmt_mj.params import Muscle
from hillmt_mj.physics import degroote
from tests.tendon_host import degroote_flexor, host_spec

#: A pose that stretches the flexor past its qpos0 length (rad), and the activation held (1).
POSE = (0.1, -0.3)
ACTIVATION = 0.3
PAPER = Muscle(f_max_N=5.0)


def _host(muscle):
    spec = host_spec(armature=1e6)
    hillmt_mj.attach(spec, prefix="m/", tendon="flexor", params=muscle)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = POSE
    hillmt_mj.set_unit_state(model, data, "m/", activation=ACTIVATION)
    return model, data


def test_the_de_groote_balance_is_the_isometric_fibre_force():
    muscle = degroote_flexor()
    assert muscle.pennation_at_optimal_rad == 0.0
    model, data = _host(muscle)
    before = hillmt_mj.unit_state(model, data, "m/", driven=True)
    assert abs(before.ce_velocity_m_per_s) > 0.01  # the qpos0 rest fibre is out of balance at the pose
    hillmt_mj.equilibrate(model, data)
    s = hillmt_mj.unit_state(model, data, "m/", driven=True)
    assert s.activation == ACTIVATION and list(data.qpos) == list(POSE)
    fiber, mt = s.ce_length_m, s.mt_length_m
    norm = fiber / muscle.optimal_fiber_length_m
    isometric = muscle.f_max_N * (
        ACTIVATION * degroote.active_force_length_kernel(norm)
        + degroote.passive_force_length_kernel(norm, muscle.passive_strain_at_f_max)
    )
    stiffness = degroote.tendon_stiffness_kernel(muscle.tendon_strain_at_f_max)
    tendon = muscle.f_max_N * degroote.tendon_force_length_kernel(
        (mt - fiber) / muscle.tendon_slack_length_m, stiffness
    )
    assert 0.1 * muscle.f_max_N < s.force_N  # taut: a balance with force, not a slack tendon
    assert s.force_N == pytest.approx(isometric, rel=1e-9)
    assert s.force_N == pytest.approx(tendon, rel=1e-9)
    assert abs(s.ce_velocity_m_per_s) < 1e-9 * muscle.v_max_m_per_s


def test_the_paper_balance_is_a_f_max_on_the_see():
    model, data = _host(PAPER)
    hillmt_mj.equilibrate(model, data)
    s = hillmt_mj.unit_state(model, data, "m/", driven=True)
    assert s.force_N == pytest.approx(ACTIVATION * PAPER.f_max_N, rel=1e-9)
    assert s.see_stretch_m == pytest.approx(ACTIVATION * PAPER.f_max_N / PAPER.stiffness_N_per_m, rel=1e-9)
    assert abs(s.ce_velocity_m_per_s) < 1e-9 * PAPER.v_max_m_per_s


@pytest.mark.parametrize("muscle", [degroote_flexor(), PAPER], ids=["degroote2016", "paper"])
def test_a_balanced_unit_holds_its_force(muscle):
    """Pose and activation held (the excitation at the activation's steady value): the force stays."""
    model, data = _host(muscle)
    hillmt_mj.equilibrate(model, data)
    f0 = hillmt_mj.unit_state(model, data, "m/", driven=True).force_N
    # The excitation that holds the activation: u = a (De Groote's dynamics), u = b a (Eq. 7).
    u = ACTIVATION if muscle.activation_dynamics == "degroote2016" else muscle.act_b * ACTIVATION
    forces = []
    with hillmt_mj.installed(hillmt_mj.Controller(model), data):
        for _ in range(200):  # 20 ms
            data.ctrl[model.actuator("m/hillmt_mtu").id] = u
            data.qpos[:], data.qvel[:] = POSE, 0.0
            mujoco.mj_step(model, data)
            forces.append(hillmt_mj.unit_state(model, data, "m/", driven=True).force_N)
    assert np.max(np.abs(np.array(forces) - f0)) <= 1e-3 * muscle.f_max_N, (f0, forces[-1])


def test_a_unit_with_no_balance_gets_the_shortest_fibre_and_a_warning():
    muscle = degroote_flexor()
    spec = host_spec(armature=1e6)
    hillmt_mj.attach(spec, prefix="m/", tendon="flexor", params=muscle)
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[:] = (0.3, 0.8)  # the flexor shortened past slack length + the shortest fibre
    with pytest.warns(UserWarning, match=r"equilibrate: no force balance for 1 unit\(s\).*: m/$"):
        hillmt_mj.equilibrate(model, data)
    s = hillmt_mj.unit_state(model, data, "m/", driven=True)
    assert s.ce_length_m == pytest.approx(degroote.MIN_FIBER_LENGTH_NORM * muscle.optimal_fiber_length_m)
    assert s.force_N == 0.0
