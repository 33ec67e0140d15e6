"""The MJCF model file: loads, steps cleanly, carries its parameters."""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from hillmt_mj.control import callback
from hillmt_mj.model import files, numerics, pulley, readback
from hillmt_mj.params import Params


def _warnings(data):
    return {i: int(data.warning[i].number) for i in range(len(data.warning)) if data.warning[i].number}


@pytest.mark.parametrize("path", [files.MODEL_XML, files.SCENE_XML])
def test_plain_load_steps_one_second_without_warnings(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    with callback.installed(callback.Controller(m), d):
        d.ctrl[m.actuator("hillmt_mtu").id] = 1.0
        mujoco.mj_step(m, d, round(1.0 / m.opt.timestep))
    assert _warnings(d) == {}
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.act))
    assert d.qpos[m.joint("hillmt_plate_slide").qposadr[0]] > 0.0  # the muscle pulled the plate


def test_every_name_is_prefixed():
    root = ET.parse(files.MODEL_XML).getroot()
    names = [el.get("name") for el in root.iter() if el.get("name")]
    classes = [el.get("class") for el in root.iter("default") if el.get("class")]
    assert names and all(n.startswith(files.PREFIX) for n in names + classes)


def test_numerics_match_the_native_values_of_the_file():
    m = mujoco.MjModel.from_xml_path(str(files.MODEL_XML))
    params = numerics.read_params(m)
    assert params.ema == pytest.approx(0.1)
    assert params.mass_kg == pytest.approx(3e-3)


def test_edited_numerics_change_the_simulation(tmp_path):
    text = files.MODEL_XML.read_text().replace(
        '<numeric name="hillmt_mass" data="0.003"/>', '<numeric name="hillmt_mass" data="0.03"/>'
    )
    path = tmp_path / "heavy.xml"
    path.write_text(text)
    (tmp_path / files.MUSCLE_XML.name).write_bytes(files.MUSCLE_XML.read_bytes())  # its include
    m = pulley.build_model(path=path)
    assert numerics.read_params(m).mass_kg == pytest.approx(0.03)
    # Plain loading of the edited file is refused: native masses disagree.
    with pytest.raises(files.ModelError, match="mass"):
        callback.Controller(mujoco.MjModel.from_xml_path(str(path)))


def test_not_a_muscle_tendon_model(tmp_path):
    path = tmp_path / "other.xml"
    path.write_text("<mujoco><worldbody><body><joint/><geom size='0.1'/></body></worldbody></mujoco>")
    with pytest.raises(files.ModelError, match="not a hillmt_mj"):
        files.load_spec(path)
    with pytest.raises(files.ModelError, match="does not exist"):
        files.load_spec(tmp_path / "missing.xml")


def test_callback_drives_another_model_by_structure():
    ours = mujoco.MjModel.from_xml_path(str(files.MODEL_XML))
    other = mujoco.MjModel.from_xml_path(str(files.MODEL_XML))
    d = mujoco.MjData(other)
    d.ctrl[:] = [1.0]
    d.userdata[:] = [5.0, 7.0, 9.0, 11.0]  # overwritten
    with callback.installed(callback.Controller(ours), d):
        mujoco.mj_forward(other, d)
    # Eq. 7 at act = 0, u = 1: d act/dt = u / a = 16 /s; at rest the CE does not move;
    # with shortening deactivation off, the CE work state has no rate; the SEE is slack.
    np.testing.assert_array_equal(d.userdata, [1.0 / 0.0625, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(d.act_dot, [1.0 / 0.0625, 0.0, 0.0])
    assert d.actuator_force[0] == 0.0


def test_batch_copies_carry_their_own_conditions():
    conditions = [Params(ema=0.1), Params(ema=0.025, mass_kg=0.03, beta_kg_per_m=2.5)]
    m = pulley.build_batch(conditions)
    units = readback.find_units(m)
    assert [u.prefix for u in units] == ["c0/", "c1/"]
    for unit, params in zip(units, conditions, strict=True):
        assert unit.params.ema == pytest.approx(params.ema)
        assert unit.params.mass_kg == pytest.approx(params.mass_kg)
        assert unit.params.beta_kg_per_m == pytest.approx(params.beta_kg_per_m)


@pytest.mark.parametrize(("off", "refused"), [(1e-5, False), (-1e-5, False), (1e-4, True), (-1e-4, True)])
def test_a_native_value_may_stray_by_a_saved_models_rounding_and_no_more(off, refused):
    # A saved model keeps 6 significant digits (numerics.SAVED_RTOL = 2e-5 of the value);
    # the 3 g virtual mass, plate and pulley, written 1e-4 off is an edit, not a rounding.
    m = pulley.build_model()
    m.body_mass[m.body(files.PREFIX + "plate").id] *= 1.0 + off
    m.body_inertia[m.body(files.PREFIX + "pulley").id] *= 1.0 + off
    if refused:
        with pytest.raises(files.ModelError, match="mass carried by plate and pulley"):
            callback.Controller(m)
    else:
        callback.Controller(m)
