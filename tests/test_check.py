"""`hillmt check` and `hillmt_mj.testing`: engine against reference, a stored table against today's code.

The grids are tiny (4 conditions) so that the fast tier stays fast; each case
is checked both through the console script and through the pytest helpers.
"""

import json
import pathlib
import re
import shutil

import pandas as pd
import pytest

from hillmt_mj.params import Params
from hillmt_mj.testing import assert_matches_reference, assert_matches_table, assert_unit_matches_reference
from tests.helpers import CONDITIONS, crank_host, hillmt

ROOT = pathlib.Path(__file__).resolve().parents[1]
GRID = """[grid]
mass_kg = [0.003, 0.03]
beta_kg_per_m = [2.5e-4, 2.5]
ema = [0.025]
"""
#: Far past the validated steps (<= 2.5e-4 s): the MT power trace is off by about 2x the tolerance.
LARGE_DT_S = 2e-3
FAIL_LINE = re.compile(r"^FAIL: (\S+) is [\d.e+]+ x the tolerance at run (\d+) \((mass_kg=.*)\)$", re.M)
SHORT = [Params(t_end_s=0.35), Params(mass_kg=3e-3, beta_kg_per_m=2.5e-4, ema=0.025, t_end_s=0.35)]


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    path = tmp_path_factory.mktemp("grid") / "tiny.toml"
    path.write_text(GRID)
    return path


@pytest.fixture(scope="module")
def stored(tmp_path_factory, grid):
    """A sweep folder of the tiny grid, written by `hillmt sweep` (the table a user keeps)."""
    out = tmp_path_factory.mktemp("stored")
    done = hillmt("sweep", "--grid", str(grid), "--dt", "5e-4", "--out", str(out), "--no-progress")
    assert done.returncode == 0, done.stderr
    return out


def _copy(stored, tmp_path) -> pathlib.Path:
    folder = tmp_path / "copy"
    shutil.copytree(stored, folder, ignore=shutil.ignore_patterns("parts", "*.lock"))
    return folder


def test_a_small_grid_passes_at_the_default_timestep(grid, tmp_path):
    done = hillmt("check", "--grid", str(grid), "--out", str(tmp_path))
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.splitlines()[-1].startswith("PASS")
    for metric in ("peak_mt_power_W", "peak_force_N", "classification", "mt_power_W_trace"):
        assert re.search(rf"^{metric}: worst [\d.e+-]+ x tolerance \(ok\) at run \d ", done.stdout, re.M)
    runs = pd.read_csv(tmp_path / "check.csv")
    assert len(runs) == 4 and (runs["worst_scaled"] <= 1.0).all()
    assert "**PASS" in (tmp_path / "CHECK.md").read_text()
    meta = json.loads((tmp_path / "metadata.json").read_text())
    assert {"package_version", "mujoco_version", "git_commit", "command"} <= set(meta)
    assert meta["check"]["passed"] is True and meta["check"]["timestep_s"] <= 5e-4


def test_a_large_timestep_fails_naming_a_metric_and_a_condition(grid, tmp_path):
    done = hillmt("check", "--grid", str(grid), "--dt", str(LARGE_DT_S), "--out", str(tmp_path))
    assert done.returncode == 1, done.stdout + done.stderr
    found = FAIL_LINE.search(done.stdout)
    assert found, done.stdout
    metric, run, condition = found.groups()
    assert f"{metric}: worst" in done.stdout and "(FAILS)" in done.stdout
    runs = pd.read_csv(tmp_path / "check.csv")
    assert runs.loc[runs["run"] == int(run), "condition"].item() == condition
    assert runs.loc[runs["run"] == int(run), f"{metric}_scaled"].item() > 1.0
    assert "**fails**" in (tmp_path / "CHECK.md").read_text()


def test_a_stored_table_is_reproduced(stored, tmp_path):
    done = hillmt("check", "--against", str(stored / "sweep_mujoco.csv"), "--out", str(tmp_path))
    assert done.returncode == 0, done.stdout + done.stderr
    assert "provenance: versions, commit, model and timestep as recorded" in done.stdout
    assert done.stdout.splitlines()[-1].startswith("PASS")
    assert assert_matches_table(stored / "sweep_mujoco.csv").passed


def test_a_changed_timestep_is_reported_and_scored(stored):
    done = hillmt("check", "--against", str(stored / "sweep_mujoco.csv"), "--dt", "1e-4")
    assert done.returncode == 0, done.stdout + done.stderr  # 5e-4 s was accurate: 1e-4 s agrees
    assert "provenance: timestep_s was 0.0005, now 0.0001" in done.stdout
    with pytest.raises(AssertionError, match=r"is not reproduced: \S+: worst [\d.]+ x tolerance \(FAILS\)"):
        assert_matches_table(stored / "sweep_mujoco.csv", timestep_s=LARGE_DT_S)


def test_a_value_changed_by_one_percent_fails_and_names_its_row(stored, tmp_path):
    folder = _copy(stored, tmp_path)
    table = folder / "sweep_mujoco.csv"
    rows = pd.read_csv(table)
    rows.loc[2, "peak_force_N"] *= 1.01
    rows.to_csv(table, index=False, float_format="%.12g")
    done = hillmt("check", "--against", str(table))
    assert done.returncode == 1, done.stdout + done.stderr
    found = FAIL_LINE.search(done.stdout)
    assert found and found.group(1) == "peak_force_N" and found.group(2) == "2", done.stdout
    assert "mass_kg=0.03, beta_kg_per_m=0.00025, ema=0.025" in found.group(3)
    assert "edited since it was written" in done.stdout
    # 1% over a 0.5% tolerance, scaled by the changed (larger) value: 1.98.
    with pytest.raises(AssertionError, match=r"peak_force_N: worst 1\.98 x tolerance \(FAILS\) at run 2 "):
        assert_matches_table(table)


@pytest.fixture(scope="module")
def stored_reference(tmp_path_factory, grid):
    """A reference sweep folder of the tiny grid: LSODA's table, which repeats only to its tolerance."""
    out = tmp_path_factory.mktemp("stored_reference")
    args = ("--grid", str(grid), "--engine", "reference", "--dt", "5e-4", "--out", str(out), "--no-progress")
    done = hillmt("sweep", *args)
    assert done.returncode == 0, done.stderr
    return out


def _nudged(stored, tmp_path, relative):
    """A copy of the stored reference table with run 2's peak force moved by `relative`."""
    table = _copy(stored, tmp_path) / "sweep_reference.csv"
    rows = pd.read_csv(table)
    before = rows.loc[2, "peak_force_N"]
    rows.loc[2, "peak_force_N"] *= 1.0 + relative
    rows.to_csv(table, index=False, float_format="%.12g")
    assert pd.read_csv(table).loc[2, "peak_force_N"] != before
    return table


def test_a_reference_table_from_another_machine_is_not_drift(stored_reference, tmp_path):
    # Moved in its last written digits (%.12g), as another machine's LSODA moves it: no drift.
    table = _nudged(stored_reference, tmp_path, 3e-12)
    done = hillmt("check", "--against", str(table))
    assert done.returncode == 0, done.stdout + done.stderr
    meta = json.loads((table.parent / "metadata.json").read_text())
    own = 1000 * meta["reference_rtol"]
    assert f"the reference's rows its own, {own:g} (1000 x its solver's rtol" in done.stdout
    verdict = "PASS: every metric within 0.005 (relative) of its truth; the reference's rows within its own"
    assert done.stdout.splitlines()[-1] == f"{verdict} {own:g}"
    assert assert_matches_table(table).reference_tolerance == pytest.approx(own)


def test_a_real_change_of_a_reference_table_is_flagged(stored_reference, tmp_path):
    # 1e-4 (relative): 50 times inside the engine's 0.5%, and 1000 times past the reference's own.
    table = _nudged(stored_reference, tmp_path, 1e-4)
    done = hillmt("check", "--against", str(table), "--out", str(tmp_path / "report"))
    assert done.returncode == 1, done.stdout + done.stderr
    found = FAIL_LINE.search(done.stdout)
    assert found and found.group(1) == "peak_force_N" and found.group(2) == "2", done.stdout
    assert "the reference's rows its own" in (tmp_path / "report" / "CHECK.md").read_text()
    check = json.loads((tmp_path / "report" / "metadata.json").read_text())["check"]
    assert check["passed"] is False and check["reference_tolerance"] < 1e-6
    with pytest.raises(
        AssertionError, match=r"peak_force_N: worst [\d.]+e\+0[23] x tolerance \(FAILS\) at run 2 "
    ):
        assert_matches_table(table)
    # At another step the reference's numbers move with its sampling: the given tolerance decides.
    assert assert_matches_table(table, timestep_s=2.5e-4).reference_tolerance is None


def test_a_table_from_an_older_version_reports_the_difference(stored, tmp_path):
    folder = _copy(stored, tmp_path)
    meta = json.loads((folder / "metadata.json").read_text())
    meta["sweeps"]["mujoco"]["package_version"] = "0.0.1"
    meta["sweeps"]["mujoco"]["mujoco_version"] = "3.1.0"
    (folder / "metadata.json").write_text(json.dumps(meta))
    done = hillmt("check", "--against", str(folder / "sweep_mujoco.csv"))
    assert done.returncode == 0, done.stdout + done.stderr  # the numbers still agree
    assert re.search(r"^provenance: package_version was '0\.0\.1', now '\d", done.stdout, re.M)
    assert re.search(r"^provenance: mujoco_version was '3\.1\.0', now '", done.stdout, re.M)
    result = assert_matches_table(folder / "sweep_mujoco.csv")
    assert {k for k, _, _ in result.provenance} == {"package_version", "mujoco_version"}


def test_the_reference_helper_passes_and_fails_as_the_command():
    result = assert_matches_reference(SHORT)
    assert result.passed and len(result.rows) == 2
    with pytest.raises(
        AssertionError,
        match=r"mt_power_W_trace: worst [\d.]+ x tolerance \(FAILS\) at run 0 "
        r"\(mass_kg=0\.003, beta_kg_per_m=0\.25, ema=0\.1, t_end_s=0\.35\): engine [\d.]+, "
        r"reference [\d.]+",
    ):
        assert_matches_reference(SHORT, timestep_s=LARGE_DT_S)


def test_a_tighter_tolerance_fails_what_the_default_passes():
    result = assert_matches_reference(SHORT[0], timestep_s=5e-4)
    worst = max(w.scaled_error for w in result.worst)
    assert 0.0 < worst <= 1.0
    with pytest.raises(AssertionError, match="FAILS"):
        assert_matches_reference(SHORT[0], timestep_s=5e-4, tolerance=0.005 * worst / 2)


def test_a_unit_on_your_own_hinge_is_checked_at_the_equivalent_ema():
    for p in CONDITIONS:
        result = assert_unit_matches_reference(crank_host([p]).compile(), clock=p)
        got = result.rows[0]["params"]
        assert got.ema == pytest.approx(p.ema) and got.mass_kg == pytest.approx(p.mass_kg)
    too_coarse = crank_host([CONDITIONS[0]], timestep_s=LARGE_DT_S).compile()
    with (
        pytest.warns(UserWarning, match="validated"),
        pytest.raises(AssertionError, match=r"FAILS.*unit [\d.]+"),
    ):
        assert_unit_matches_reference(too_coarse, clock=CONDITIONS[0])


def test_a_multi_body_host_is_refused():
    with pytest.raises(ValueError, match="only a model of one hinge"):
        assert_unit_matches_reference(crank_host(CONDITIONS[:2]).compile())


@pytest.mark.parametrize(
    "args, message",
    [
        ((), "give one of --grid G or --against TABLE"),
        (("--grid", "paper", "--against", "x.csv"), "give one of --grid G or --against TABLE"),
        (("--against", "missing.csv"), "--against: table 'missing.csv' does not exist"),
        (("--grid", "paper", "--tolerance", "-1"), "--tolerance must be a finite number > 0"),
        (("--grid", "paper", "--dt", "3e-4"), "--onset=0.1 s must be a whole number of --dt=0.0003 s steps"),
        (("--against", "{table}", "--sensitivity"), "--against re-runs the table's own conditions"),
        (("--against", "{table}", "--dt", "3e-4"), "--against: run 0: onset_s=0.1 s is not a whole number"),
        (("--against", "{other}"), "is not a sweep table: no column"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message, stored, tmp_path):
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    args = [a.format(table=stored / "sweep_mujoco.csv", other=other) for a in args]
    done = hillmt("check", *args)
    assert done.returncode == 2, done.stdout + done.stderr
    assert done.stderr.count("\n") == 1 and message in done.stderr, done.stderr


@pytest.mark.slow
def test_the_paper_grid_passes_through_the_command(tmp_path):
    done = hillmt("check", "--grid", "paper", "--jobs", "2", "--out", str(tmp_path))
    assert done.returncode == 0, done.stdout + done.stderr
    assert len(pd.read_csv(tmp_path / "check.csv")) == 45


def test_an_edited_step_is_bad_input(stored, tmp_path):
    folder = _copy(stored, tmp_path)
    table = folder / "sweep_mujoco.csv"
    rows = pd.read_csv(table)
    rows.loc[1, "timestep_s"] = 3e-4
    rows.to_csv(table, index=False, float_format="%.12g")
    done = hillmt("check", "--against", str(table))
    assert done.returncode == 2 and done.stderr.startswith("hillmt: error: --against: run 1: "), done.stderr


def test_the_docs_example_runs():
    text = (ROOT / "docs" / "regression.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks
    exec(compile("\n".join(blocks), "docs/regression.md", "exec"), {})  # noqa: S102
