"""This project's side of the crosscheck: the De Groote unit under MuJoCo.

Not yet wired: it needs `Muscle(law="degroote2016")` (issue 30, items 1-3),
which lands from the h-tendon branch.
"""

from __future__ import annotations

_MISSING = "this project's De Groote unit (Muscle(law='degroote2016')) is not in this build yet"


def run_prescribed(unit, trajectory):
    raise RuntimeError(_MISSING)


def run_loads(unit, loads):
    raise RuntimeError(_MISSING)
