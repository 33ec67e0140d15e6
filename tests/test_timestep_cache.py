"""The timestep choice's cache: a hit is the same choice, any change of input misses, damage recovers."""

from __future__ import annotations

import json
import pathlib
import shutil

import pytest

from hillmt_mj import _version
from hillmt_mj.model import files
from hillmt_mj.params import Params, paper_grid
from hillmt_mj.sweeps import timestep
from tests.helpers import hillmt

#: A small sweep: four paper conditions (two masses x two drags at one EMA), cheap to check.
CONDITIONS = [p for p in paper_grid() if p.ema == 0.1][:4]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv(timestep.CACHE_ENV, str(folder))
    return folder


@pytest.fixture
def checks(monkeypatch):
    """Counts the real checks (`timestep._check`) that choose runs."""
    calls = []
    real = timestep._check

    def counted(*args, **kwargs):
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(timestep, "_check", counted)
    return calls


def test_cache_dir_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv(timestep.CACHE_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert timestep.cache_dir() == tmp_path / "xdg" / "hillmt_mj"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert timestep.cache_dir() == tmp_path / "home" / ".cache" / "hillmt_mj"
    monkeypatch.setenv(timestep.CACHE_ENV, str(tmp_path / "mine"))
    assert timestep.cache_dir() == tmp_path / "mine"


def test_a_hit_gives_the_same_choice_without_checking_again(cache, checks):
    first = timestep.choose(CONDITIONS)
    assert not first.from_cache and len(checks) == 1
    files = list(cache.glob("timestep-*.json"))
    assert len(files) == 1 and not list(cache.glob("*.tmp"))
    second = timestep.choose(CONDITIONS)
    assert second.from_cache and len(checks) == 1
    assert second == first and second.as_dict() == first.as_dict()
    # Exact floats: the evidence read back is the evidence computed, bit for bit.
    assert second.tried == first.tried and second.worst_scaled_error == first.worst_scaled_error
    # cache=False always checks, and it agrees with the cache.
    assert timestep.choose(CONDITIONS, cache=False) == first and len(checks) == 2


def test_another_grid_ladder_model_or_version_is_another_key(tmp_path, monkeypatch):
    box = timestep.checked_conditions(CONDITIONS)
    key = timestep.cache_key(box, ladder=timestep.LADDER_S)
    assert timestep.cache_key(list(box), ladder=timestep.LADDER_S) == key  # a hash of values, not identities
    other_grid = timestep.checked_conditions([p.replace(mass_kg=p.mass_kg * 1.5) for p in CONDITIONS])
    assert timestep.cache_key(other_grid, ladder=timestep.LADDER_S) != key
    one_param = [box[0].replace(t_end_s=0.5), *box[1:]]
    assert timestep.cache_key(one_param, ladder=timestep.LADDER_S) != key
    assert timestep.cache_key(box, ladder=timestep.LADDER_S[:-1]) != key
    # The same model bytes elsewhere are the same model; one changed byte is another.
    copy = tmp_path / "mjcf"
    shutil.copytree(files.MJCF_DIR, copy)
    assert timestep.cache_key(box, ladder=timestep.LADDER_S, model_path=copy / "hillmt.xml") == key
    included = copy / "hillmt_muscle.xml"
    included.write_text(included.read_text() + "\n<!-- edited -->\n")
    assert timestep.cache_key(box, ladder=timestep.LADDER_S, model_path=copy / "hillmt.xml") != key
    monkeypatch.setattr(_version, "__version__", _version.__version__ + ".post1")
    assert timestep.cache_key(box, ladder=timestep.LADDER_S) != key


def test_a_new_version_misses_and_checks_again(cache, checks, monkeypatch):
    first = timestep.choose(CONDITIONS)
    monkeypatch.setattr(_version, "__version__", _version.__version__ + ".post1")
    again = timestep.choose(CONDITIONS)
    assert not again.from_cache and len(checks) == 2 and again == first
    assert len(list(cache.glob("timestep-*.json"))) == 2


@pytest.mark.parametrize(
    "damage",
    [
        b"",
        b"{not json",
        b"\xff\xfe binary",
        b"[1, 2]",
        b'{"format": 1, "timestep_s": 0.00025}',
        b'{"format": 1, "timestep_s": 0.0003, "worst_scaled_error": 0.5, "checked": 4,'
        b' "tried": [[0.0005, 2.0], [0.0003, 0.5]]}',
    ],
    ids=["empty", "truncated", "binary", "not-an-object", "missing-fields", "not-on-the-ladder"],
)
def test_a_damaged_cache_file_is_noticed_once_and_recomputed(cache, checks, damage):
    first = timestep.choose(CONDITIONS)
    (path,) = cache.glob("timestep-*.json")
    path.write_bytes(damage)
    notices = []
    again = timestep.choose(CONDITIONS, warn=notices.append)
    assert again == first and not again.from_cache and len(checks) == 2
    assert len(notices) == 1 and str(path) in notices[0] and "\n" not in notices[0]
    # It was rewritten whole: the next call is a hit.
    assert timestep.choose(CONDITIONS).from_cache and len(checks) == 2


def test_an_unwritable_cache_is_a_notice_not_an_error(tmp_path, monkeypatch, checks):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    monkeypatch.setenv(timestep.CACHE_ENV, str(blocker / "cache"))  # under a file: cannot be made
    notices = []
    choice = timestep.choose(CONDITIONS, warn=notices.append)
    assert choice.timestep_s in timestep.LADDER_S and not choice.from_cache
    assert len(notices) == 1 and "cannot be written" in notices[0]


def test_sweep_records_where_its_choice_came_from(cache, tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text("[grid]\nmass_kg = [0.003, 0.03]\nbeta_kg_per_m = [2.5e-4, 0.25]\nema = [0.1]\n")

    def sweep(name):
        out = hillmt("sweep", "--grid", str(grid), "--out", str(tmp_path / name), "--no-progress")
        assert out.returncode == 0, out.stderr
        meta = json.loads((tmp_path / name / "metadata.json").read_text())
        return out, meta["sweeps"]["mujoco"], (tmp_path / name / "sweep_mujoco.csv").read_bytes()

    _, cold, cold_table = sweep("cold")
    _, warm, warm_table = sweep("warm")
    assert cold["timestep_choice_source"] == "computed" and warm["timestep_choice_source"] == "cache"
    assert warm["timestep_choice"] == cold["timestep_choice"] and warm_table == cold_table
    (path,) = cache.glob("timestep-*.json")
    path.write_text("{")
    out, again, table = sweep("damaged")
    assert again["timestep_choice_source"] == "computed" and table == cold_table
    assert "Traceback" not in out.stderr
    (notice,) = [line for line in out.stderr.splitlines() if "timestep cache" in line]
    assert notice.startswith(f"hillmt: timestep cache file {path} cannot be used (")
    assert notice.endswith("); choosing again")


def test_the_sources_digest_covers_every_subpackage(tmp_path):
    # After the layout the sources sit in subpackages: an edit anywhere below must miss the cache.
    (tmp_path / "sim").mkdir()
    (tmp_path / "top.py").write_text("x = 1\n")
    (tmp_path / "sim" / "law.py").write_text("k = 1250.0\n")
    before = timestep.sources_digest(tmp_path)
    (tmp_path / "sim" / "law.py").write_text("k = 1250.5\n")
    edited = timestep.sources_digest(tmp_path)
    (tmp_path / "sim" / "new.py").write_text("")
    added = timestep.sources_digest(tmp_path)
    assert len({before, edited, added}) == 3
    package = pathlib.Path(timestep.__file__).resolve().parents[1]
    assert timestep._sources_digest() == timestep.sources_digest(package)
    assert (package / "physics" / "muscle.py").exists()  # a subpackage's file, which the digest reads


#: Two stiffnesses of the small sweep: a step each (issue 29).
TWO_STIFFNESSES = CONDITIONS + [p.replace(stiffness_N_per_m=5000.0) for p in CONDITIONS]


def test_a_step_per_stiffness_is_each_group_s_own_choice(cache, checks):
    steps = timestep.choose_by_group(TWO_STIFFNESSES)
    assert [key for key, _ in steps.groups] == [1250.0, 5000.0] and len(checks) == 2
    everywhere = timestep.spread(TWO_STIFFNESSES)
    for key, choice in steps.groups:
        members = [p for p in TWO_STIFFNESSES if p.stiffness_N_per_m == key]
        among = [p for p in everywhere if p.stiffness_N_per_m == key]
        box = timestep.checked_conditions(members, among=among)
        assert all(p.stiffness_N_per_m == key for p in box) and choice.checked == len(box)
        # The group's choice is the rule's on its own conditions, cached under its own key.
        assert choice == timestep._check(box, timestep.LADDER_S, None, None)
        assert (cache / f"timestep-{timestep.cache_key(box, ladder=timestep.LADDER_S)}.json").is_file()
        for p in members:
            assert steps.step_for(p) == choice.timestep_s
    # The stiffer group needs the smaller step: what a step per group saves.
    assert steps.step_for(TWO_STIFFNESSES[0]) > steps.step_for(TWO_STIFFNESSES[-1])
    with pytest.raises(KeyError, match="stiffness_N_per_m"):
        steps.step_for(CONDITIONS[0].replace(stiffness_N_per_m=2500.0))
    recorded = steps.as_dict()
    assert recorded["by"] == "stiffness_N_per_m" and len(recorded["groups"]) == 2
    assert [g["timestep_s"] for g in recorded["groups"]] == [c.timestep_s for _, c in steps.groups]
    again = timestep.choose_by_group(TWO_STIFFNESSES)
    assert again == steps and again.from_cache and not steps.from_cache and len(checks) == 4


def test_mujoco_s_warnings_on_rejected_steps_are_one_line(capfd):
    """A step that goes unstable: MuJoCo's own warnings are counted and told once, not printed raw."""
    notices = []
    # A hundredth of the paper's lightest plate under its largest drag (the extensions' inertial
    # set goes there): the ladder's top step goes unstable.
    light = [Params(mass_kg=3e-5, beta_kg_per_m=2.5, ema=0.025)]
    choice = timestep.choose(light, cache=False, warn=notices.append)
    failed = [dt for dt, err in choice.tried if err == float("inf")]
    out, err = capfd.readouterr()
    assert failed and "WARNING" not in out + err
    assert len(notices) == 1 and "MuJoCo warned" in notices[0] and f"{len(failed)} step(s)" in notices[0]
    assert timestep.choose(CONDITIONS, cache=False, warn=notices.append) and len(notices) == 1
    import mujoco

    assert mujoco.get_mju_user_warning() is None  # MuJoCo's own handler is back


def test_the_choice_shows_a_bar_only_when_asked(cache, capfd):
    timestep.choose(CONDITIONS, cache=False, progress=True, label="my choice")
    assert "my choice" in capfd.readouterr().err
    timestep.choose(CONDITIONS, cache=False)
    assert capfd.readouterr().err == ""
