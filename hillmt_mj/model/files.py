"""The package's MJCF files, the names inside them, and reading them into an MjSpec."""

from __future__ import annotations

import hashlib
import importlib.resources
import pathlib
import re

import mujoco

from hillmt_mj.params import MUSCLE_FIELDS, PARAMETERS, parameters


def _package_mjcf_dir() -> pathlib.Path:
    """The package data folder `hillmt_mj.mjcf` (the repository's mjcf/, mapped in by the build)."""
    try:
        return pathlib.Path(str(importlib.resources.files("hillmt_mj.mjcf")))
    except ModuleNotFoundError:
        # Not installed (a bare checkout on PYTHONPATH): load_spec then names the
        # missing file in one line instead of failing at import.
        return pathlib.Path(__file__).resolve().parents[1] / "mjcf"


#: The package's model files.
MJCF_DIR = _package_mjcf_dir()
MODEL_XML = MJCF_DIR / "hillmt.xml"
MUSCLE_XML = MJCF_DIR / "hillmt_muscle.xml"
SCENE_XML = MJCF_DIR / "scene.xml"

#: Every name in the model files starts with this.
PREFIX = "hillmt_"

#: Muscle numeric name (after PREFIX) -> Muscle/Params field. These maps are
#: the registry's (`hillmt_mj.params.PARAMETERS`, each field's `numeric`).
MUSCLE_NUMERICS = {p.numeric: p.name for p in parameters("muscle", "muscle_extension")}
#: The law's and a modeller's lengths (after PREFIX) -> Muscle field: a file may leave them out
#: (the paper law, no lengths given); a named choice holds its name's index, a length not
#: given is no numeric at all.
LAW_NUMERICS = {p.numeric: p.name for p in parameters("muscle_law")}
assert tuple(MUSCLE_NUMERICS.values()) + tuple(LAW_NUMERICS.values()) == MUSCLE_FIELDS
#: The paper load's numerics (after PREFIX) -> Params field. The out-lever is
#: stored as its own numeric, R; Params carries EMA = r / R. Beta is the plate
#: drag element's (DRAG_MARK).
LOAD_NUMERICS = {p.numeric: p.name for p in parameters("load") if p.numeric is not None}
OUT_LEVER = "out_lever"
#: The load extensions' numbers (after PREFIX) -> Params field; a file
#: without them reads as the extensions off (Params' defaults).
#: DYNAMIC_EMA holds 1 (on) or 0 (off).
EXTENSION_NUMERICS = {p.numeric: p.name for p in parameters("load_extension") if not p.switch}
DYNAMIC_EMA = PARAMETERS["dynamic_ema"].numeric
#: A unit's MT rest length (m), subtracted from its tendon's length in the SEE
#: stretch: 0 (or absent) for a fixed tendon, L(phi0) for the crank's spatial one.
MT_REST_LENGTH = "mt_rest_length"
#: A unit's one actuator (after PREFIX): ctrl the excitation, actuator_force the MT force,
#: three states in act (activation, CE length change, CE work), mjcf/hillmt_muscle.xml.
UNIT_ACTUATOR = "mtu"
#: The unit's words of mjData.userdata, from its actuator's dynprm[0] on: the rates of its three
#: states, then its MT force (N, negative: tension), written by the Controller's mjcb_control
#: and read by its mjcb_act_dyn and mjcb_act_bias.
STORE_WORDS = 4
#: Which of them is the bias (the other three are the states' rates, in act's order).
BIAS_WORD = 3
#: A unit whose actuator is a host's, under the host's name (`make_compliant`): the numeric
#: prefix + PREFIX + ACTUATOR_ALIAS + that actuator's name, as DRAG_MARK + a site's name marks drag.
ACTUATOR_ALIAS = "actuator_is:"
#: The elements of the layout before one actuator a unit (after PREFIX): a model saved in it is
#: refused, with how to rebuild it.
OLD_LAYOUT_ACTUATORS = ("excitation", "ce", "force")
#: The crank's sites: the MT origin on the frame, its insertion on the pulley.
MT_ORIGIN_SITE = PREFIX + "mt_origin"
MT_INSERTION_SITE = PREFIX + "mt_insertion"

#: A drag element is a numeric DRAG_MARK + site name holding beta (kg/m). An
#: attach prefix lands before both, so the site's name is what surrounds it.
DRAG_MARK = PREFIX + "drag:"
#: The paper plate's drag site (after the unit's prefix).
PLATE_SITE = PREFIX + "plate_site"

#: Share of the virtual mass m carried by the pulley as inertia (share m R^2);
#: the plate carries the rest. Why: docs/model.md, "The pulley coupling".
PULLEY_MASS_SHARE = 0.5

#: Default impedance of the coupling constraint: MuJoCo's stiffest.
BELT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


class ModelError(ValueError):
    """A model file or spec that is missing or is not what hillmt_mj needs."""


def load_spec(path: str | pathlib.Path | None = None) -> mujoco.MjSpec:
    """Parse a unit's model file into an MjSpec (default: the paper unit's).

    Raises:
        ModelError: the file is missing, unreadable, does not parse, or holds no unit.
    """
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
    """SHA-256 of a model file's bytes and of the files it includes (default: the paper unit's)."""
    path = _readable(path)
    try:
        digest = hashlib.sha256(path.read_bytes())
        for name in re.findall(r'<include\s+file="([^"]+)"', path.read_text()):
            digest.update(_readable(path.parent / name).read_bytes())
        return digest.hexdigest()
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
