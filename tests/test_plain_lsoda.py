"""The bench's plain LSODA script (the baseline of item (0)) computes what the package does.

It writes the paper's equations again by hand in numpy, so its agreement with
the reference on the paper grid also checks the shared laws
(`physics/muscle.py`) from outside them; and it must stay plain: numpy, scipy
and the standard library, none of hillmt_mj's fixed costs.
"""

import ast
import json
import math

import pandas as pd

from hillmt_mj.params import paper_grid
from hillmt_mj.sim import reference
from hillmt_mj.sim.metrics import summarize
from hillmt_mj.sim.traces import derive
from hillmt_mj.studies.bench import plain_lsoda, processes

DT_S = 2.5e-4


def test_the_plain_script_gives_the_references_metrics_on_the_paper_grid(tmp_path):
    conditions = paper_grid()
    (tmp_path / "c.json").write_text(json.dumps(processes.plain_conditions(conditions)))
    seconds = processes.run_plain_script(str(tmp_path / "c.json"), DT_S, str(tmp_path / "o.csv"))
    assert seconds > 0.0
    table = pd.read_csv(tmp_path / "o.csv")
    assert list(table.columns) == list(plain_lsoda.COLUMNS) and len(table) == len(conditions)
    for p, row in zip(conditions, table.itertuples(index=False), strict=True):
        truth = summarize(derive(reference.simulate(p, sample_dt_s=DT_S))).as_dict()
        for name in plain_lsoda.COLUMNS:
            # 1e-4: the script's rtol of 1e-6 gave at worst 9e-6 here.
            assert math.isclose(getattr(row, name), truth[name], rel_tol=1e-4), (p, name)


def test_the_plain_script_imports_only_numpy_scipy_and_the_standard_library():
    tree = ast.parse(open(plain_lsoda.__file__).read())
    roots = {
        (n.module if isinstance(n, ast.ImportFrom) else a.name).split(".")[0]
        for n in ast.walk(tree)
        if isinstance(n, (ast.Import, ast.ImportFrom))
        for a in (n.names if isinstance(n, ast.Import) else [n])
    }
    assert roots == {"csv", "json", "sys", "numpy", "scipy"}


def test_its_force_velocity_is_the_papers_at_hand_values():
    # Eq. 8a inverted: f = 0.5 -> (1 - 0.5) / (1 + 4 x 0.5) = 1/6 of V_max; f = 1 (isometric) -> 0.
    assert math.isclose(float(plain_lsoda.speed_ratio(0.5, 1.0)), 1.0 / 6.0, rel_tol=1e-15)
    assert float(plain_lsoda.speed_ratio(1.0, 1.0)) == 0.0
    # Unloaded and active: V_max; passive with no force: still; passive under force: the cap.
    assert float(plain_lsoda.speed_ratio(0.0, 1.0)) == 1.0
    assert float(plain_lsoda.speed_ratio(0.0, 0.0)) == 0.0
    assert float(plain_lsoda.speed_ratio(1.0, 0.0)) == -10.0
