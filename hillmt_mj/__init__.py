"""hillmt_mj: the Richards & Sawicki (2012) muscle-tendon-load model in MuJoCo.

Data flows one way: `params` -> `model` (MJCF; `attach`, `add_drag`) ->
`engine` (MuJoCo, `Controller`) or `reference` (scipy) -> `states` ->
`traces` -> `metrics` -> tables -> figures.

The component API, for a user's own MuJoCo models (docs/reuse.md):
`attach`, `add_drag`, `Controller`, `installed`.
"""

__version__ = "0.1.0"

from hillmt_mj.engine import Controller, installed  # noqa: E402
from hillmt_mj.model import ModelError, add_drag, attach  # noqa: E402
from hillmt_mj.params import Muscle, Params  # noqa: E402

__all__ = ["Controller", "ModelError", "Muscle", "Params", "add_drag", "attach", "installed"]
