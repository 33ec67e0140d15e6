"""hillmt_mj: the Richards & Sawicki (2012) muscle-tendon-load model in MuJoCo.

The public face. For a user's own MuJoCo models (docs/reuse.md): `attach`,
`add_drag`, `Controller` with its excitation schedules (`Bursts`,
`Breakpoints`), `installed`, a unit's state by name (`unit_state`,
`set_unit_state`), every unit's fibre in balance (`equilibrate`); for the
paper's model: `Params` and `Muscle`.

The subpackages, each one concern, data flowing down (docs/architecture.md):
`params` -> `physics` (the laws) -> `model` (MJCF, `attach`) -> `control`
(the callback) -> `sim` (integrators, states, traces, metrics) -> `sweeps`
-> `studies` -> `analysis` (figures) -> `cli`.
"""

from hillmt_mj._version import __version__
from hillmt_mj.control.callback import Controller, InstallationError, UnknownModelError, installed
from hillmt_mj.control.schedule import Breakpoints, Bursts
from hillmt_mj.model.compliant import make_compliant
from hillmt_mj.model.components import add_drag, attach
from hillmt_mj.model.files import ModelError
from hillmt_mj.params import Muscle, Params
from hillmt_mj.sim.equilibrium import equilibrate
from hillmt_mj.sim.unit_state import UnitState, set_unit_state, unit_state

__all__ = [
    "__version__",
    "Breakpoints",
    "Bursts",
    "Controller",
    "InstallationError",
    "ModelError",
    "Muscle",
    "Params",
    "UnitState",
    "UnknownModelError",
    "add_drag",
    "attach",
    "equilibrate",
    "installed",
    "make_compliant",
    "set_unit_state",
    "unit_state",
]
