"""hillmt_mj: the Richards & Sawicki (2012) muscle-tendon-load model in MuJoCo.

Data flows one way: `params` -> `model` (MJCF) -> `engine` (MuJoCo) or
`reference` (scipy) -> `states` -> `traces` -> `metrics` -> tables -> figures.
"""

__version__ = "0.1.0"
