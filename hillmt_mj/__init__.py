"""hillmt_mj: the Richards & Sawicki (2012) muscle-tendon-load model in MuJoCo.

The public face. For a user's own MuJoCo models (docs/reuse.md): `attach`,
`add_drag`, `Controller`, `installed`; for the paper's model: `Params`,
`Muscle`, and `run` (one condition on either integrator).

The subpackages, each one concern, data flowing down (docs/architecture.md):
`params` -> `physics` (the laws) -> `model` (MJCF, `attach`) -> `control`
(the callback) -> `sim` (integrators, states, traces, metrics) -> `sweeps`
-> `studies` -> `analysis` (figures) -> `cli`.
"""

from hillmt_mj._version import __version__
from hillmt_mj.control.callback import Controller, installed
from hillmt_mj.model.components import add_drag, attach
from hillmt_mj.model.files import ModelError
from hillmt_mj.params import Muscle, Params

__all__ = ["__version__", "Controller", "ModelError", "Muscle", "Params", "add_drag", "attach", "installed"]
