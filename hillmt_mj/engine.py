"""Compatibility: the old import path of the MuJoCo side's names (`hillmt_mj.engine.record`).

New code imports them from `hillmt_mj` (Controller, installed) or from
`hillmt_mj.sim.mjstep` (simulate, record) and `hillmt_mj.control.callback`.
"""

from hillmt_mj.control.callback import Controller, UnknownModelError, installed
from hillmt_mj.sim.mjstep import DEFAULT_TIMESTEP_S, SimulationError, record, simulate

__all__ = [
    "DEFAULT_TIMESTEP_S",
    "Controller",
    "SimulationError",
    "UnknownModelError",
    "installed",
    "record",
    "simulate",
]
