"""The paper's model, mjcf/hillmt.xml: one unit (`build_model`) or a batch of N copies (`build_batch`),
both built with `attach`.
"""

from __future__ import annotations

import pathlib
import warnings

import mujoco

from hillmt_mj.model.components import attach
from hillmt_mj.model.files import load_spec
from hillmt_mj.params import Params


def _host(path: str | pathlib.Path | None) -> mujoco.MjSpec:
    """An empty host with the unit file's options, so that attach meets no conflict."""
    template = load_spec(path)
    host = mujoco.MjSpec()
    host.option.timestep = template.option.timestep
    host.option.integrator = template.option.integrator
    host.option.gravity = template.option.gravity
    host.compiler.autolimits = True
    return host


def build_model(
    params: Params | None = None,
    *,
    path: str | pathlib.Path | None = None,
    timestep_s: float | None = None,
) -> mujoco.MjModel:
    """Compile one paper unit, its names unprefixed.

    Args:
        params: the condition; default: the numerics in the file.
        path: the model file; default: the package's.
        timestep_s: integration step (s); default: the file's.
    """
    host = _host(path)
    host.modelname = "hillmt"
    attach(host, prefix="", params=params, path=path)
    _set_timestep(host, timestep_s)
    with warnings.catch_warnings():
        # Unprefixed names are the point here: the model is the file's own.
        warnings.filterwarnings("ignore", message="Attaching a spec with an empty prefix")
        return host.compile()


def build_batch(
    conditions: list[Params],
    *,
    path: str | pathlib.Path | None = None,
    timestep_s: float | None = None,
) -> mujoco.MjModel:
    """Compile N paper units into one model, one per condition.

    Copy i is attached under the prefix ``c{i}/`` and carries conditions[i].
    The copies share no element, so they evolve independently within one
    `mj_step`.
    """
    if not conditions:
        raise ValueError("a batch needs at least one condition")
    host = _host(path)
    host.modelname = "hillmt_batch"
    # The copies' constraints are independent: a sparse Jacobian keeps the
    # solver's cost per copy flat as N grows (dense: 2.5 -> 12 us/copy/step
    # from N = 45 to 500; sparse: 2.4 us).
    host.option.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    for i, params in enumerate(conditions):
        attach(host, prefix=batch_prefix(i), params=params, path=path)
    _set_timestep(host, timestep_s)
    return host.compile()


def _set_timestep(spec: mujoco.MjSpec, timestep_s: float | None) -> None:
    # After attaching, so that attach sees the unit's own step. The belt's
    # solref follows by itself: refsafe holds it at two steps of the model.
    if timestep_s is not None:
        spec.option.timestep = timestep_s


def batch_prefix(i: int) -> str:
    """The attach prefix of copy i of a batch."""
    return f"c{i}/"
