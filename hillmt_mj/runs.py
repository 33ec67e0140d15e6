"""Compatibility: the old import path of `run` and `run_many` (`from hillmt_mj.runs import run`).

New code imports them from `hillmt_mj.sim.runs`.
"""

from hillmt_mj.sim.runs import ENGINES, Result, run, run_many

__all__ = ["ENGINES", "Result", "run", "run_many"]
