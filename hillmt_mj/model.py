"""The MJCF model: loading it, writing parameters into it, batching copies.

mjcf/hillmt.xml is the single source of truth. A batch of N conditions is N
copies of it attached into one model with MjSpec, each under the prefix
``c{i}/``, so one `mj_step` advances them all.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.resources
import pathlib

import mujoco
import numpy as np

from hillmt_mj.params import Params


def _package_mjcf_dir() -> pathlib.Path:
    """The package data folder `hillmt_mj.mjcf` (the repository's mjcf/, mapped in by the build)."""
    try:
        return pathlib.Path(str(importlib.resources.files("hillmt_mj.mjcf")))
    except ModuleNotFoundError:
        # Not installed (a bare checkout on PYTHONPATH): load_spec then names the
        # missing file in one line instead of failing at import.
        return pathlib.Path(__file__).resolve().parent / "mjcf"


#: The package's model file and its scene.
MJCF_DIR = _package_mjcf_dir()
MODEL_XML = MJCF_DIR / "hillmt.xml"
SCENE_XML = MJCF_DIR / "scene.xml"

#: Every name in the model file starts with this.
PREFIX = "hillmt_"

#: Numeric name (after PREFIX) -> Params field.
NUMERICS = {
    "f_max": "f_max_N",
    "v_max": "v_max_m_per_s",
    "stiffness": "stiffness_N_per_m",
    "act_a": "act_a_s",
    "act_b": "act_b",
    "in_lever": "in_lever_m",
    "mass": "mass_kg",
    "beta": "beta_kg_per_m",
}
# The out-lever is stored as its own numeric, R; Params carries EMA = r / R.
OUT_LEVER = "out_lever"

#: Share of the virtual mass m carried by the pulley as inertia (share m R^2);
#: the plate carries the rest. Why: docs/model.md, "The pulley coupling".
PULLEY_MASS_SHARE = 0.5

#: Default impedance of the coupling constraint: MuJoCo's stiffest.
BELT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


class ModelError(ValueError):
    """A model file that is missing or is not a muscle-tendon model of this package."""


@dataclasses.dataclass(frozen=True)
class Unit:
    """Where one muscle-tendon copy lives inside a compiled model.

    Attributes:
        prefix: the name prefix of the copy ("" for the plain model file).
        excitation, activation, ce: actuator ids.
        activation_adr, ce_adr: their addresses in mjData.act.
        tendon: id of the MT tendon.
        plate_body: body id of the plate.
        plate_dof: dof address of the plate's slide joint.
        plate_qpos: qpos address of the plate's slide joint.
        params: the condition's parameters, read from the numerics.
    """

    prefix: str
    excitation: int
    activation: int
    ce: int
    activation_adr: int
    ce_adr: int
    tendon: int
    plate_body: int
    plate_dof: int
    plate_qpos: int
    params: Params


def load_spec(path: str | pathlib.Path | None = None) -> mujoco.MjSpec:
    """Parse a model file into an MjSpec (default: the package's model)."""
    path = _readable(path)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as err:
        raise ModelError(f"model file {str(path)!r} does not parse: {err}") from None
    if spec.numeric(PREFIX + "f_max") is None:
        raise ModelError(
            f"model file {str(path)!r} is not a hillmt_mj muscle-tendon model"
            f" (it has no numeric {PREFIX}f_max)"
        )
    return spec


def model_hash(path: str | pathlib.Path | None = None) -> str:
    """SHA-256 of a model file's bytes (default: the package's model)."""
    path = _readable(path)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as err:
        raise ModelError(f"model file {str(path)!r} cannot be read: {err.strerror}") from None


def _readable(path: str | pathlib.Path | None) -> pathlib.Path:
    """The model file's path, or a one-line ModelError if it is missing or unreadable."""
    if path is None:
        path, hint = MODEL_XML, " (the package's model file: reinstall hillmt_mj, e.g. pip install .)"
    else:
        path, hint = pathlib.Path(path), ""
    if not path.exists():
        raise ModelError(f"model file {str(path)!r} does not exist{hint}")
    if not path.is_file():
        raise ModelError(f"model file {str(path)!r} is not a file{hint}")
    try:
        with path.open("rb"):
            pass
    except OSError as err:
        raise ModelError(f"model file {str(path)!r} cannot be read: {err.strerror}{hint}") from None
    return path


def apply_params(spec: mujoco.MjSpec, params: Params, *, prefix: str = "") -> None:
    """Write a condition into a spec: its numerics and the native values they set.

    Args:
        spec: a spec holding a muscle-tendon unit whose names start with
            ``prefix + PREFIX``.
        params: the condition.
        prefix: the attach prefix of the unit ("" for a plain model file).
    """
    name = prefix + PREFIX
    for numeric, field in NUMERICS.items():
        spec.numeric(name + numeric).data = [float(getattr(params, field))]
    r, big_r, m, k = params.in_lever_m, params.out_lever_m, params.mass_kg, params.stiffness_N_per_m
    spec.numeric(name + OUT_LEVER).data = [big_r]

    pulley = spec.body(name + "pulley")
    pulley.mass = PULLEY_MASS_SHARE * m
    pulley.inertia = [PULLEY_MASS_SHARE * m * big_r**2] * 3
    spec.geom(name + "wheel_in").size = [r, spec.geom(name + "wheel_in").size[1], 0.0]
    spec.geom(name + "wheel_out").size = [big_r, spec.geom(name + "wheel_out").size[1], 0.0]
    spec.body(name + "plate").pos = [0.0, -big_r, 0.0]
    spec.geom(name + "plate_geom").mass = (1.0 - PULLEY_MASS_SHARE) * m
    belt = spec.equality(name + "belt")
    belt.data[:5] = [0.0, big_r, 0.0, 0.0, 0.0]
    _set_tendon_coef(spec, name, -r)
    ce = spec.actuator(name + "ce")
    ce.gainprm[0] = k
    ce.biasprm[:3] = [0.0, -k, 0.0]


def _set_tendon_coef(spec: mujoco.MjSpec, name: str, coef: float) -> None:
    """Rebuild the MT tendon with a new coefficient (MjsWrap.coef is read-only)."""
    old = spec.tendon(name + "mt")
    spec.delete(old)
    spec.add_tendon(name=name + "mt").wrap_joint(name + "pulley_hinge", coef)


def read_params(model: mujoco.MjModel, *, prefix: str = "", template: Params | None = None) -> Params:
    """Read a unit's parameters from a compiled model's numerics.

    Args:
        model: the compiled model.
        prefix: the unit's attach prefix.
        template: supplies the fields the model does not hold (excitation
            timing); defaults to `Params()`.

    Raises:
        ModelError: a numeric is missing or the native values disagree with it.
    """
    name = prefix + PREFIX
    values = {}
    for numeric, field in NUMERICS.items():
        values[field] = _numeric(model, name + numeric)
    big_r = _numeric(model, name + OUT_LEVER)
    values["ema"] = values["in_lever_m"] / big_r
    params = (template or Params()).replace(**values)
    _check_native(model, name, params)
    return params


def _numeric(model: mujoco.MjModel, name: str) -> float:
    try:
        return float(model.numeric(name).data[0])
    except KeyError:
        raise ModelError(f"the model has no numeric {name!r}") from None


def _check_native(model: mujoco.MjModel, name: str, params: Params) -> None:
    """Refuse a model whose native values contradict its numerics."""
    m, k, r, big_r = params.mass_kg, params.stiffness_N_per_m, params.in_lever_m, params.out_lever_m
    pulley = model.body(name + "pulley").id
    plate = model.body(name + "plate").id
    tendon = model.tendon(name + "mt").id
    ce = model.actuator(name + "ce").id
    belt = model.equality(name + "belt").id
    checks = {
        "the mass carried by plate and pulley (kg)": (
            model.body_mass[plate] + model.body_inertia[pulley, 2] / big_r**2,
            m,
        ),
        "the belt's out-lever R (m)": (model.eq_data[belt, 1], big_r),
        "the MT tendon's in-lever r (m)": (-model.wrap_prm[model.tendon_adr[tendon]], r),
        "the SEE stiffness in the CE actuator's gain (N/m)": (model.actuator_gainprm[ce, 0], k),
        "the SEE stiffness in the CE actuator's bias (N/m)": (-model.actuator_biasprm[ce, 1], k),
    }
    for what, (native, numeric) in checks.items():
        if not np.isclose(native, numeric, rtol=1e-9, atol=0.0):
            raise ModelError(
                f"{what} is {native:.6g} in the model but its {name}* numerics give {numeric:.6g};"
                " load the file through hillmt_mj.model.build_model to apply the numerics"
            )


def build_model(
    params: Params | None = None,
    *,
    path: str | pathlib.Path | None = None,
    timestep_s: float | None = None,
) -> mujoco.MjModel:
    """Compile one muscle-tendon unit.

    Args:
        params: the condition; default: the numerics in the file.
        path: the model file; default: the package's.
        timestep_s: integration step (s); default: the file's.
    """
    spec = load_spec(path)
    if params is None:
        params = _params_from_spec(spec)
    apply_params(spec, params)
    _set_timestep(spec, timestep_s)
    return spec.compile()


def build_batch(
    conditions: list[Params],
    *,
    path: str | pathlib.Path | None = None,
    timestep_s: float | None = None,
) -> mujoco.MjModel:
    """Compile N copies of the model file into one model, one per condition.

    Copy i is attached under the prefix ``c{i}/`` and carries conditions[i].
    The copies share no element, so they evolve independently within one
    `mj_step`.
    """
    if not conditions:
        raise ValueError("a batch needs at least one condition")
    template = load_spec(path)
    parent = mujoco.MjSpec()
    parent.modelname = "hillmt_batch"
    parent.option.timestep = template.option.timestep
    parent.option.integrator = template.option.integrator
    parent.option.gravity = template.option.gravity
    parent.compiler.autolimits = True
    # The copies' constraints are independent: a sparse Jacobian keeps the
    # solver's cost per copy flat as N grows (dense: 2.5 -> 12 us/copy/step
    # from N = 45 to 500; sparse: 2.4 us).
    parent.option.jacobian = mujoco.mjtJacobian.mjJAC_SPARSE
    for i, params in enumerate(conditions):
        child = load_spec(path)
        apply_params(child, params)
        parent.attach(child, prefix=f"c{i}/", frame=parent.worldbody.add_frame())
    _set_timestep(parent, timestep_s)
    return parent.compile()


def _set_timestep(spec: mujoco.MjSpec, timestep_s: float | None) -> None:
    if timestep_s is None:
        return
    spec.option.timestep = timestep_s
    # As stiff as refsafe allows: a time constant of two steps.
    for eq in spec.equalities:
        if eq.name.endswith(PREFIX + "belt"):
            eq.solref = [2.0 * timestep_s, 1.0]


def _params_from_spec(spec: mujoco.MjSpec) -> Params:
    values = {field: float(spec.numeric(PREFIX + n).data[0]) for n, field in NUMERICS.items()}
    values["ema"] = values["in_lever_m"] / float(spec.numeric(PREFIX + OUT_LEVER).data[0])
    return Params(**values)


def find_units(model: mujoco.MjModel, *, template: Params | None = None) -> list[Unit]:
    """Every muscle-tendon unit in a compiled model, in id order.

    A unit is found by its ``*hillmt_f_max`` numeric; a model with none (any
    other MuJoCo model) gives an empty list.
    """
    units = []
    marker = PREFIX + "f_max"
    for i in range(model.nnumeric):
        full = model.numeric(i).name
        if not full.endswith(marker):
            continue
        prefix = full[: -len(marker)]
        name = prefix + PREFIX
        try:
            ids = {
                "excitation": model.actuator(name + "excitation").id,
                "activation": model.actuator(name + "activation").id,
                "ce": model.actuator(name + "ce").id,
                "tendon": model.tendon(name + "mt").id,
                "plate_body": model.body(name + "plate").id,
            }
            slide = model.joint(name + "plate_slide")
        except KeyError as err:
            raise ModelError(f"muscle-tendon unit {prefix!r} lacks an element: {err}") from None
        units.append(
            Unit(
                prefix=prefix,
                activation_adr=int(model.actuator_actadr[ids["activation"]]),
                ce_adr=int(model.actuator_actadr[ids["ce"]]),
                plate_dof=int(slide.dofadr[0]),
                plate_qpos=int(slide.qposadr[0]),
                params=read_params(model, prefix=prefix, template=template),
                **ids,
            )
        )
    return units
