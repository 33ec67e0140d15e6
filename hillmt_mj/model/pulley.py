"""The paper's model, mjcf/hillmt.xml: one unit (`build_model`) or a batch of N copies (`build_batch`),
both built with `attach`.
"""

from __future__ import annotations

import collections
import pathlib
import threading

import mujoco

from hillmt_mj.model.components import attach, make_room
from hillmt_mj.model.files import PREFIX, load_spec, model_hash
from hillmt_mj.model.notices import empty_prefix_quiet
from hillmt_mj.model.numerics import write_values
from hillmt_mj.params import Params

#: Batch specs attached once, by (copies, model file's hash, timestep): the
#: latest few keys, each with the specs not in use now (one per thread that
#: builds batches at once: a spec is taken out while a batch is written into
#: it and compiled). Attaching a 256-copy batch takes 0.4 s, compiling it
#: 0.03 s (docs/performance.md, "Sweeps at scale").
_TEMPLATES: collections.OrderedDict = collections.OrderedDict()
_TEMPLATES_LOCK = threading.Lock()
TEMPLATES_KEPT = 2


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
    # Unprefixed names are the point here (the model is the file's own): MuJoCo's notice of them is not.
    with empty_prefix_quiet():
        attach(host, prefix="", params=params, path=path)
        _set_timestep(host, timestep_s)
        return host.compile()


def forget_templates() -> None:
    """Drop the batch specs kept for reuse (`build_batch(reuse=True)`): a sweep's, once its batches are done.

    Each 128-copy spec holds about 40 MB; a sweep's process keeps up to one
    per thread and size until the next build otherwise, through the table's
    assembly (docs/performance.md, issue 21).
    """
    with _TEMPLATES_LOCK:
        _TEMPLATES.clear()


def build_batch(
    conditions: list[Params],
    *,
    path: str | pathlib.Path | None = None,
    timestep_s: float | None = None,
    reuse: bool = False,
) -> mujoco.MjModel:
    """Compile N paper units into one model, one per condition.

    Copy i is attached under the prefix ``c{i}/`` and carries conditions[i].
    The copies share no element, so they evolve independently within one
    `mj_step`.

    Args:
        conditions: the N conditions.
        path: the unit's model file; default: the package's.
        timestep_s: integration step (s); default: the file's.
        reuse: write the conditions into a batch spec of the same size,
            file and step attached earlier in this process, and compile that:
            the same model, field for field, as a fresh build
            (tests/test_scale.py), without attaching N copies again. A batch
            with dynamic EMA (the crank: another structure) is built afresh.
    """
    if not conditions:
        raise ValueError("a batch needs at least one condition")
    if not reuse or any(p.dynamic_ema or p.law != "paper" for p in conditions):
        return _batch_spec(conditions, path, timestep_s).compile()
    key = (len(conditions), model_hash(path), timestep_s)
    with _TEMPLATES_LOCK:
        free = _TEMPLATES.get(key)
        spec = free.pop() if free else None
    if spec is None:
        # Attached once with this batch's own values: its first compile is a fresh build.
        spec = _batch_spec(conditions, path, timestep_s)
    else:
        for i, params in enumerate(conditions):
            write_values(spec, params, prefix=batch_prefix(i))
    try:
        model = spec.compile()
    finally:
        with _TEMPLATES_LOCK:
            _TEMPLATES.setdefault(key, []).append(spec)
            _TEMPLATES.move_to_end(key)
            while len(_TEMPLATES) > TEMPLATES_KEPT:
                _TEMPLATES.popitem(last=False)
    _write_in_levers(model, conditions)
    return model


#: Copies per group of a batch spec: each group is attached as one spec.
#: `MjSpec.attach` costs in proportion to the spec attached to, so N copies
#: attached one by one cost O(N^2) (1.2 s for 256); in groups of 16, 0.4 s.
GROUP = 16
#: The group's prefix in the host; a copy's in its group is ``{i}/``.
_BATCH_LETTER = "c"


def _batch_spec(conditions: list[Params], path, timestep_s: float | None) -> mujoco.MjSpec:
    """The batch's spec: copy i under ``c{i}/``, attached a group at a time.

    Copy i goes into its group under ``{i}/`` and the group into the host
    under ``c``, so its names are ``c{i}/...`` as if attached alone; the
    compiled model is the same, field for field (tests/test_scale.py).
    """
    host = _host(path)
    host.modelname = "hillmt_batch"
    # The copies' constraints are independent: a sparse Jacobian keeps the
    # solver's cost per copy flat as N grows (dense: 2.5 -> 12 us/copy/step
    # from N = 45 to 500; sparse: 2.4 us).
    host.option.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    for start in range(0, len(conditions), GROUP):
        group = _host(path)
        for i in range(start, min(start + GROUP, len(conditions))):
            attach(group, prefix=f"{i}/", params=conditions[i], path=path)
        make_room(host, group)
        host.attach(group, prefix=_BATCH_LETTER, frame=host.worldbody.add_frame())
    _set_timestep(host, timestep_s)
    return host


def _write_in_levers(model: mujoco.MjModel, conditions: list[Params]) -> None:
    """Each copy's in-lever r as its MT tendon's coefficient -r, then the constants that follow from it.

    A spec's wrap coefficient is read-only (`apply_params` rebuilds the
    tendon instead), so a reused spec compiles with its first batch's; the
    compiler's own `mj_setConst` then recomputes what depends on it
    (tendon_length0, the inverse weights, actuator_length0 and acc0).
    """
    stale = False
    for i, params in enumerate(conditions):
        wrap = model.tendon_adr[model.tendon(batch_prefix(i) + PREFIX + "mt").id]
        if model.wrap_prm[wrap] != -params.in_lever_m:
            model.wrap_prm[wrap] = -params.in_lever_m
            stale = True
    if stale:
        mujoco.mj_setConst(model, mujoco.MjData(model))


def _set_timestep(spec: mujoco.MjSpec, timestep_s: float | None) -> None:
    # After attaching, so that attach sees the unit's own step. The belt's
    # solref follows by itself: refsafe holds it at two steps of the model.
    if timestep_s is not None:
        spec.option.timestep = timestep_s


def batch_prefix(i: int) -> str:
    """The attach prefix of copy i of a batch: `_BATCH_LETTER`, then ``{i}/``."""
    return f"{_BATCH_LETTER}{i}/"
