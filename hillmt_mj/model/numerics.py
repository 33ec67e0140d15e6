"""A unit's parameters as MJCF numerics: written into a spec, read back from a model, checked
against the native values they set.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco

from hillmt_mj.model import names
from hillmt_mj.model.files import (
    DRAG_MARK,
    DYNAMIC_EMA,
    EXTENSION_NUMERICS,
    LAW_NUMERICS,
    LOAD_NUMERICS,
    MT_INSERTION_SITE,
    MT_ORIGIN_SITE,
    MT_REST_LENGTH,
    MUSCLE_NUMERICS,
    OUT_LEVER,
    PLATE_SITE,
    PREFIX,
    PULLEY_MASS_SHARE,
    ModelError,
    load_spec,
)
from hillmt_mj.params import KINDS, PARAMETERS, Muscle, Parameter, Params, parameters
from hillmt_mj.physics import load

#: The kinds whose numerics a unit's file may leave out, read then as Params'
#: defaults: files from before the load extensions read as them off, and a unit
#: with no law numerics is the paper's, with no modeller's lengths.
_OPTIONAL_KINDS = ("load_extension", "muscle_law")


def apply_params(spec: mujoco.MjSpec, params: Params) -> None:
    """Write a paper condition into a paper unit's spec: numerics and native values."""
    write_values(spec, params)
    r = params.in_lever_m
    # MjsWrap.coef is read-only: rebuild the tendon. Deleting it would take
    # its actuators along, so the new one goes in under the name first.
    old = spec.tendon(PREFIX + "mt")
    old.name = PREFIX + "mt_old"
    if params.dynamic_ema:
        _add_crank(spec, params)
    else:
        spec.add_tendon(name=PREFIX + "mt").wrap_joint(PREFIX + "pulley_hinge", -r)
    spec.delete(old)


def write_values(spec: mujoco.MjSpec, params: Params, *, prefix: str = "") -> None:
    """Write a paper condition's numerics and native values into a unit's spec, all but its MT tendon.

    `apply_params` rebuilds the tendon after; a batch compiled once
    (`pulley.BatchTemplate`) writes its in-lever into the compiled model.

    Args:
        spec: a unit's own spec (prefix ""), or a spec it is attached to.
        params: the condition.
        prefix: the unit's attach prefix in `spec`.
    """
    name = prefix + PREFIX
    apply_muscle(spec, params.muscle, name=name)
    for numeric, field in LOAD_NUMERICS.items():
        spec.numeric(name + numeric).data = [float(getattr(params, field))]
    r, big_r, m = params.in_lever_m, params.out_lever_m, params.virtual_mass_kg
    spec.numeric(name + OUT_LEVER).data = [big_r]
    spec.numeric(prefix + DRAG_MARK + PLATE_SITE).data = [float(params.beta_kg_per_m)]
    for numeric, field in EXTENSION_NUMERICS.items():
        set_numeric(spec, name + numeric, float(getattr(params, field)))
    set_numeric(spec, name + DYNAMIC_EMA, 1.0 if params.dynamic_ema else 0.0)
    set_numeric(spec, name + MT_REST_LENGTH, load.mt_rest_length_m(params))

    pulley = spec.body(name + "pulley")
    pulley.mass = PULLEY_MASS_SHARE * m
    pulley.inertia = [PULLEY_MASS_SHARE * m * big_r**2] * 3
    spec.geom(name + "wheel_in").size = [r, spec.geom(name + "wheel_in").size[1], 0.0]
    spec.geom(name + "wheel_out").size = [big_r, spec.geom(name + "wheel_out").size[1], 0.0]
    spec.body(name + "plate").pos = [0.0, -big_r, 0.0]
    spec.geom(name + "plate_geom").mass = (1.0 - PULLEY_MASS_SHARE) * m
    belt = spec.equality(name + "belt")
    belt.data[:5] = [0.0, big_r, 0.0, 0.0, 0.0]


def _add_crank(spec: mujoco.MjSpec, params: Params) -> None:
    """The crank in-lever: a spatial MT tendon from an origin on the frame to the pulley.

    The origin sits at distance D on the -x axis from the pulley axis, in the
    in-lever wheel's plane; the insertion at radius r, phi0 clockwise of the
    origin's direction, so that the pulley's positive turn (shortening)
    brings phi = phi0 - theta down (hillmt_mj.load).
    """
    d, r, phi0 = params.origin_distance_m, params.in_lever_m, params.insertion_angle_rad
    z = float(spec.geom(PREFIX + "wheel_in").pos[2])
    spec.body(PREFIX + "muscle_tendon").add_site(name=MT_ORIGIN_SITE, pos=[-d, 0.0, z], size=[0.001, 0, 0])
    spec.body(PREFIX + "pulley").add_site(
        name=MT_INSERTION_SITE, pos=[-r * math.cos(phi0), r * math.sin(phi0), z], size=[0.001, 0, 0]
    )
    tendon = spec.add_tendon(name=PREFIX + "mt")
    tendon.wrap_site(MT_ORIGIN_SITE)
    tendon.wrap_site(MT_INSERTION_SITE)


def set_numeric(spec: mujoco.MjSpec, name: str, value: float) -> None:
    numeric = spec.numeric(name)
    if numeric is None:
        spec.add_numeric(name=name, data=[value])
    else:
        numeric.data = [value]


def apply_muscle(spec: mujoco.MjSpec, muscle: Muscle, *, name: str = PREFIX) -> None:
    """Write a unit's muscle parameters into its spec (numerics and the SEE's gains).

    `name` is how the unit's names start: its attach prefix, then ``hillmt_``.
    """
    for numeric, field in MUSCLE_NUMERICS.items():
        spec.numeric(name + numeric).data = [float(getattr(muscle, field))]  # a switch as 0.0/1.0
    _write_law(spec, muscle, name)


def _write_law(spec: mujoco.MjSpec, muscle: Muscle, name: str) -> None:
    """The law numerics: written where they differ from the defaults or are there already.

    A paper unit's spec thus stays as its file holds it (no law numerics); a
    length not given is no numeric.
    """
    for numeric, field in LAW_NUMERICS.items():
        full = name + numeric
        value = encode(PARAMETERS[field], getattr(muscle, field))
        present = spec.numeric(full)
        if value is None:
            if present is not None:
                spec.delete(present)
        elif present is not None or value != encode(PARAMETERS[field], PARAMETERS[field].default):
            set_numeric(spec, full, value)


def encode(parameter: Parameter, value) -> float | None:
    """A field's value as its numeric holds it: a choice as its index, a switch as 0/1, None as none."""
    if value is None:
        return None
    if parameter.choices is not None:
        return float(parameter.choices.index(value))
    return float(value)


def read_params(model: mujoco.MjModel, *, prefix: str = "", template: Params | None = None) -> Params:
    """Read a paper unit's condition from a compiled model's numerics.

    Args:
        model: the compiled model.
        prefix: the unit's attach prefix.
        template: supplies the fields the model does not hold (excitation
            timing); defaults to `Params()`.

    Raises:
        ModelError: a numeric is missing or the native values disagree with it.
    """
    params = _read_unit(model, prefix, template)
    _check_native(model, prefix + PREFIX, params)
    return params


def _read_unit(source: mujoco.MjModel | mujoco.MjSpec, prefix: str, template: Params | None) -> Params:
    """A paper unit's condition from its numerics: the one reader of a model and of a spec."""
    name = prefix + PREFIX
    values = _read_fields(source, name, KINDS)
    values["beta_kg_per_m"] = _numeric(source, prefix + DRAG_MARK + PLATE_SITE)
    values["ema"] = _rest_ema(values, _numeric(source, name + OUT_LEVER))
    return (template or Params()).replace(**values)


def _read_fields(source: mujoco.MjModel | mujoco.MjSpec, name: str, kinds: tuple[str, ...]) -> dict:
    """The fields of these kinds that have a numeric (`name` + its registry name), as Params takes them."""
    look = _lookup(source)
    values = {}
    for p in parameters(*kinds):
        if p.numeric is None:
            continue
        full = name + p.numeric
        value = look(full)
        if value is None:
            if p.kind not in _OPTIONAL_KINDS:
                raise ModelError(f"the model has no numeric {full!r}")
            values[p.name] = p.default
            continue
        values[p.name] = _field_value(full, p, value)
    return values


def _rest_ema(values: dict, out_lever_m: float) -> float:
    """EMA at rest, h0 / R: h0 = r, or the crank's moment arm at phi0."""
    if not values["dynamic_ema"]:
        return values["in_lever_m"] / out_lever_m
    h0 = load.crank_moment_arm(
        values["insertion_angle_rad"],
        origin_distance_m=values["origin_distance_m"],
        insertion_radius_m=values["in_lever_m"],
    )
    return float(h0) / out_lever_m


def read_muscle(model: mujoco.MjModel, *, prefix: str = "") -> Muscle:
    """Read a unit's muscle parameters from a compiled model's numerics."""
    name = prefix + PREFIX
    values = _read_fields(model, name, ("muscle", "muscle_extension", "muscle_law"))
    try:
        muscle = Muscle(**values)
    except ValueError as err:
        raise ModelError(f"unit {prefix!r}'s numerics are not a muscle: {err}") from None
    return muscle


def _field_value(numeric: str, parameter: Parameter, value: float):
    """A numeric's value as its Params field takes it: a switch 0/1 as a bool, a choice's index as a name."""
    if parameter.choices is not None:
        if value not in range(len(parameter.choices)):
            raise ModelError(
                f"numeric {numeric!r} names a {parameter.name} by its index in"
                f" {', '.join(parameter.choices)}; got {value!r}"
            )
        return parameter.choices[int(value)]
    if not parameter.switch:
        return value
    if value not in (0.0, 1.0):
        raise ModelError(f"numeric {numeric!r} is a switch and must be 0 or 1, got {value!r}")
    return value == 1.0


def _lookup(source: mujoco.MjModel | mujoco.MjSpec) -> Callable[[str], float | None]:
    """A function of a numeric's full name: its first value, or None where `source` has none."""
    if isinstance(source, mujoco.MjSpec):

        def in_spec(name):
            numeric = source.numeric(name)
            return None if numeric is None else float(numeric.data[0])

        return in_spec

    # Through the model's name table: a miss asked of MuJoCo costs a KeyError listing every name.
    return lambda name: names.numeric(source, name)


def _numeric(source: mujoco.MjModel | mujoco.MjSpec, name: str) -> float:
    value = _lookup(source)(name)
    if value is None:
        raise ModelError(f"the model has no numeric {name!r}")
    return value


def numeric_or(model: mujoco.MjModel, name: str, default: float) -> float:
    value = _lookup(model)(name)
    return default if value is None else value


#: How far a native value may stray from its numerics (relative): a saved
#: model holds 6 significant digits (MuJoCo's to_xml), each value rounded by up
#: to 5e-6 on its own, so a product of two can differ by 1e-5; an edit by hand
#: is far larger.
SAVED_RTOL = 2e-5


def _refuse(what: str, native: float, numeric: float, name: str) -> None:
    # np.isclose(native, numeric, rtol=SAVED_RTOL, atol=0) on two floats, without numpy's per-call
    # cost (a 256-copy batch checks 2,500 values).
    finite = math.isfinite(native) and math.isfinite(numeric)
    if not (native == numeric or (finite and abs(native - numeric) <= SAVED_RTOL * abs(numeric))):
        raise ModelError(
            f"{what} is {native:.6g} in the model but its {name}* numerics give {numeric:.6g};"
            " build it through hillmt_mj.attach or hillmt_mj.model.pulley.build_model to apply the numerics"
        )


def _check_native(model: mujoco.MjModel, name: str, params: Params) -> None:
    """Refuse a paper unit whose native values contradict its numerics."""
    m, r, big_r = params.virtual_mass_kg, params.in_lever_m, params.out_lever_m
    pulley = model.body(name + "pulley").id
    plate = model.body(name + "plate").id
    tendon = model.tendon(name + "mt").id
    belt = model.equality(name + "belt").id
    carried = model.body_mass[plate] + model.body_inertia[pulley, 2] / big_r**2
    _refuse("the (virtual) mass carried by plate and pulley (kg)", carried, m, name)
    _refuse("the belt's out-lever R (m)", model.eq_data[belt, 1], big_r, name)
    wrap = model.tendon_adr[tendon]
    rest = load.mt_rest_length_m(params)
    if params.dynamic_ema:
        if model.tendon_num[tendon] != 2 or any(
            model.wrap_type[wrap + k] != mujoco.mjtWrap.mjWRAP_SITE for k in range(2)
        ):
            raise ModelError(
                f"unit {name!r} has dynamic EMA on, but its MT tendon is not a crank of two sites"
            )
        _refuse("the crank's MT length at rest (m)", model.tendon_length0[tendon], rest, name)
    else:
        if model.tendon_num[tendon] != 1 or model.wrap_type[wrap] != mujoco.mjtWrap.mjWRAP_JOINT:
            raise ModelError(f"unit {name!r} has dynamic EMA off, but its MT tendon does not span one joint")
        _refuse("the MT tendon's in-lever r (m)", -model.wrap_prm[wrap], r, name)
    _refuse("the MT rest length (m)", numeric_or(model, name + MT_REST_LENGTH, 0.0), rest, name)


def check_file(path) -> None:
    """Refuse a paper unit's model file whose native values, as written, contradict its numerics.

    `attach`, and so `pulley.build_model`, writes the numerics into the native
    values before it compiles, so a check of what it built never sees the
    file's own values (an edited ``hillmt_mass`` alone would run as the file's
    numerics say). The file is compiled here as it is and read back.

    Raises:
        ModelError: the file is not a paper unit, or a native value disagrees with its numerics.
    """
    try:
        read_params(load_spec(path).compile())
    except ModelError as err:
        raise ModelError(f"model file {str(path)!r}: {err}") from None


def params_from_spec(spec: mujoco.MjSpec) -> Params:
    """A paper unit's condition from its spec's numerics (excitation timing: Params' defaults)."""
    return _read_unit(spec, "", None)
