"""A compiled model's names through its table (model/names.py): the names MuJoCo knows, built once per model.

Issue 40: a name a model lacks, asked of MuJoCo's accessors, raised a KeyError
listing every name (about 420 us on a 128-copy batch), and reading 1,000
units back made 103,000 such calls. The speed is `hillmt bench` (9)'s; here,
that the table answers as MuJoCo does and is built once per model.
"""

import gc

import mujoco
import pytest

from hillmt_mj.control import callback
from hillmt_mj.model import files, names, pulley, readback
from hillmt_mj.params import Params


@pytest.fixture(scope="module")
def batch():
    return pulley.build_batch([Params(), Params(ema=0.05, mass_kg=0.01)])


@pytest.mark.parametrize("kind", list(names._COUNTS))
def test_the_table_holds_every_name_as_mujoco_does(batch, kind):
    table = names.table(batch, kind)
    count = getattr(batch, names._COUNTS[kind])
    named = [mujoco.mj_id2name(batch, kind, i) for i in range(count)]
    assert table == {name: i for i, name in enumerate(named) if name}
    assert len(table) > 0
    for name, i in table.items():
        assert names.find(batch, kind, name) == i == mujoco.mj_name2id(batch, kind, name)
    assert names.find(batch, kind, "c0/hillmt_no_such_name") == -1
    assert mujoco.mj_name2id(batch, kind, "c0/hillmt_no_such_name") == -1


def test_a_numeric_is_read_from_the_model_when_asked(batch):
    name = "c1/" + files.PREFIX + "mass"
    assert names.numeric(batch, name) == pytest.approx(0.01)
    assert names.numeric(batch, "c1/hillmt_no_such_numeric") is None
    m = pulley.build_batch([Params(), Params(mass_kg=0.01)])
    m.numeric_data[m.numeric_adr[m.numeric(name).id]] = 0.02  # an edit after the table was built
    assert names.numeric(m, name) == 0.02
    for i in range(m.nnumeric):  # every numeric's first value, as MuJoCo's accessor gives it
        assert names.numeric(m, m.numeric(i).name) == float(m.numeric(i).data[0])


def test_the_table_is_built_once_per_model_and_dropped_with_it(monkeypatch):
    calls = []
    real = mujoco.mj_id2name

    def counted(model, kind, i):
        calls.append(kind)
        return real(model, kind, i)

    monkeypatch.setattr(mujoco, "mj_id2name", counted)
    m = pulley.build_batch([Params()] * 3)
    first = readback.find_units(m)
    built = len(calls)
    assert built > 0
    again = readback.find_units(m)
    callback.Controller(m)  # reads the units back a third time
    assert len(calls) == built  # no name read twice from the same model
    assert [u.prefix for u in again] == [u.prefix for u in first] == ["c0/", "c1/", "c2/"]
    other = pulley.build_batch([Params()] * 2)
    assert [u.prefix for u in readback.find_units(other)] == ["c0/", "c1/"]  # its own names, not m's
    assert len(calls) > built
    held = len(names._TABLES)
    del m, first, again, other
    gc.collect()
    assert len(names._TABLES) <= held - 2


@pytest.mark.parametrize("element", ["mtu", "plate_slide"])
def test_a_unit_lacking_an_element_is_refused_in_a_short_line(element):
    spec = files.load_spec(files.MODEL_XML)
    if element == "plate_slide":  # renamed: the belt's equality holds it by name
        spec.joint(files.PREFIX + element).name = "slide"
        belt = spec.equality(files.PREFIX + "belt")
        renamed = ("slide" if n == files.PREFIX + element else n for n in (belt.name1, belt.name2))
        belt.name1, belt.name2 = renamed
    else:
        spec.delete(spec.actuator(files.PREFIX + element))
    with pytest.raises(files.ModelError, match="lacks an element") as err:
        readback.find_units(spec.compile())
    message = str(err.value)
    assert f"'{files.PREFIX}{element}'" in message and "\n" not in message
    assert len(message) < 200  # not MuJoCo's list of every name


_ACCESSORS = ("numeric", "actuator", "body", "joint", "sensor", "site", "tendon", "equality", "geom")


def test_reading_units_back_asks_mujoco_for_no_name_it_lacks(monkeypatch):
    # The slow call: a name the model lacks, whose KeyError lists every name.
    missed = []
    for accessor in _ACCESSORS:
        real = getattr(mujoco.MjModel, accessor)

        def asked(self, key, real=real, accessor=accessor):
            try:
                return real(self, key)
            except KeyError:
                missed.append((accessor, key))
                raise

        monkeypatch.setattr(mujoco.MjModel, accessor, asked)
    m = pulley.build_batch([Params(), Params(ema=0.05)])
    controller = callback.Controller(m)
    assert [u.prefix for u in controller.units] == ["c0/", "c1/"]
    assert len(readback.find_drags(m)) == 2
    assert missed == []
