"""`--law degroote2016` on `simulate`, `sweep` and `check`, and the law's fields in grid files (issue 40).

Each run's amplification is over its own law's CE power limit (224.6 mW for
De Groote at the paper's F_max and V_max, `physics/laws.py`), not the paper
law's 171.9 mW.
"""

import json

import pandas as pd
import pytest

from hillmt_mj.physics import laws
from hillmt_mj.sim import energy
from tests.helpers import hillmt

#: The crosscheck's De Groote unit (docs/crosscheck), on the paper's Xenopus condition.
LAW = ["--law", "degroote2016", "--optimal-fiber-length", "0.02", "--tendon-slack-length", "0.1633"]
ONE = "[grid]\nmass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n"
LAW_GRID = ONE + 'law = "degroote2016"\noptimal_fiber_length_m = [0.02]\ntendon_slack_length_m = [0.1633]\n'
LIMIT_W = {
    name: law.ce_power_limit(f_max_N=10.0, v_max_m_per_s=0.18)[0] for name, law in laws.BY_NAME.items()
}


def _grid(tmp_path, text):
    path = tmp_path / "g.toml"
    path.write_text(text)
    return str(path)


def _table(folder, engine="mujoco"):
    return pd.read_csv(folder / f"sweep_{engine}.csv", keep_default_na=False, na_values=[""])


def test_simulate_runs_the_law_over_its_own_limit():
    out = hillmt("simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", *LAW, "--json")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert got["law"] == "degroote2016" and got["optimal_fiber_length_m"] == 0.02
    assert got["amplification"] == pytest.approx(got["peak_mt_power_W"] / LIMIT_W["degroote2016"], rel=1e-9)
    assert abs(got["energy_residual_1"]) <= energy.ENERGY_RESIDUAL_TOL
    # The paper law on the same load: another unit, its own limit.
    paper = json.loads(
        hillmt("simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--json").stdout
    )
    assert "law" not in paper and paper["peak_mt_power_W"] != pytest.approx(got["peak_mt_power_W"], rel=1e-2)
    assert paper["amplification"] == pytest.approx(paper["peak_mt_power_W"] / LIMIT_W["paper"], rel=1e-9)


def test_simulate_names_the_options_a_law_needs():
    out = hillmt("simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--law", "degroote2016")
    assert out.returncode == 2 and out.stderr.count("\n") == 1, out.stderr
    assert "--optimal-fiber-length" in out.stderr and "--tendon-slack-length" in out.stderr


@pytest.mark.parametrize("where", ["options", "grid file"])
def test_sweep_runs_the_law_from_its_options_or_its_grid_file(tmp_path, where):
    grid = _grid(tmp_path, ONE if where == "options" else LAW_GRID)
    extra = LAW if where == "options" else []
    out = hillmt(
        "sweep", "--grid", grid, *extra, "--dt", "1e-4", "--out", str(tmp_path / "o"), "--no-progress"
    )
    assert out.returncode == 0, out.stderr
    (row,) = _table(tmp_path / "o").to_dict("records")
    assert row["law"] == "degroote2016" and row["tendon_slack_length_m"] == 0.1633
    assert "mt_length_at_rest_m" not in row  # not given: no column, the law's own rule
    assert row["amplification"] == pytest.approx(row["peak_mt_power_W"] / LIMIT_W["degroote2016"], rel=1e-9)
    assert abs(row["energy_residual_1"]) <= energy.ENERGY_RESIDUAL_TOL
    # The table is one `check --against` reruns: the law and its lengths read back from its cells.
    again = hillmt(
        "check", "--against", str(tmp_path / "o" / "sweep_mujoco.csv"), "--out", str(tmp_path / "c")
    )
    assert again.returncode == 0 and again.stdout.splitlines()[-1].startswith("PASS"), again.stdout
    (checked,) = pd.read_csv(tmp_path / "c" / "check.csv").to_dict("records")
    # The rerun's energy balance beside the table's: the same run, the same books.
    assert checked["energy_residual_1_truth"] == pytest.approx(row["energy_residual_1"], rel=1e-9, abs=1e-15)
    assert checked["energy_residual_1_value"] == pytest.approx(row["energy_residual_1"], rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("flag", ["--law paper", "--tendon-slack-length 0.2"])
def test_an_option_the_grid_file_sets_too_is_refused_before_any_work(tmp_path, flag):
    # `--law paper` is given, though it is the default: it must not give way to the grid's law in silence.
    out = hillmt("sweep", "--grid", _grid(tmp_path, LAW_GRID), *flag.split(), "--out", str(tmp_path / "o"))
    assert out.returncode == 2 and out.stderr.count("\n") == 1, out.stderr
    assert f"{flag.split()[0]}: the grid file sets it too; give it in one place" in out.stderr
    assert not (tmp_path / "o").exists()


def test_a_law_field_without_the_law_warns_unless_the_grid_sets_the_law(tmp_path):
    args = ["--mt-length-at-rest", "0.19", "--dt", "1e-4", "--no-progress"]
    out = hillmt("sweep", "--grid", _grid(tmp_path, ONE), *args, "--out", str(tmp_path / "a"))
    assert out.returncode == 0, out.stderr
    assert "--mt-length-at-rest 0.19 changes nothing without --law: run as if not given" in out.stderr
    assert "law" not in _table(tmp_path / "a").columns  # the paper law's run: no law column
    out = hillmt("sweep", "--grid", _grid(tmp_path, LAW_GRID), *args, "--out", str(tmp_path / "b"))
    assert out.returncode == 0, out.stderr
    assert "changes nothing" not in out.stderr
    assert _table(tmp_path / "b")["mt_length_at_rest_m"].tolist() == [0.19]


def test_check_runs_the_law_on_both_engines_and_fails_a_run_whose_books_do_not_close(tmp_path):
    # The paper's lightest, least loaded condition: the fibre chatters at its speed cap at 1e-4 s.
    chatters = "[grid]\nmass_kg = [0.0003]\nbeta_kg_per_m = [0.00025]\nema = [0.1]\n"
    out = hillmt(
        "check", "--grid", _grid(tmp_path, chatters), *LAW, "--dt", "1e-4", "--out", str(tmp_path / "o")
    )
    assert out.returncode == 1, out.stdout + out.stderr
    assert "law='degroote2016'" in out.stdout and "engine energy balance off by" in out.stdout
    rows = pd.read_csv(tmp_path / "o" / "check.csv")
    assert rows["status"].tolist() == ["failed"] and rows["error"][0].startswith("mujoco: energy balance off")
    # A step that suits it: the books close on both sides and the metrics agree.
    out = hillmt(
        "check", "--grid", _grid(tmp_path, chatters), *LAW, "--dt", "1e-5", "--out", str(tmp_path / "p")
    )
    assert out.returncode == 0 and out.stdout.splitlines()[-1].startswith("PASS"), out.stdout
    (row,) = pd.read_csv(tmp_path / "p" / "check.csv").to_dict("records")
    # Each side's books, as measured (3.4e-7 on the engine): within the tolerance on both.
    for side in ("value", "truth"):
        assert abs(row[f"energy_residual_1_{side}"]) <= energy.ENERGY_RESIDUAL_TOL, row
