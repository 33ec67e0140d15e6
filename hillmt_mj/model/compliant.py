"""`make_compliant`: a MuJoCo model's native muscles replaced by units with elastic tendons, on their tendons.

Each selected `muscle` actuator is read as a unit's parameters
(model/native.py: F_max, optimal fibre length, tendon slack length, V_max),
and becomes a unit with the De Groote (2016) law, activating by the native
muscle's own MuJoCo law and dynprm, on the tendon it pulled
(`components.attach_in_place`), so MuJoCo keeps supplying the path's length
and moment arms, and the model keeps its actuator layout: nu, names, order.
Muscles left out stay native, and so, under
``unconvertible="skip"``, do selected ones the mapping refuses (myoLeg's
glmax3_r and glmax3_l), each with its reason in the mapping table.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Mapping

import mujoco

from hillmt_mj.model.components import attach_in_place
from hillmt_mj.model.files import PREFIX, ModelError
from hillmt_mj.model.native import NativeMuscle, compiled, mapping_table, read_muscle, select_actuators
from hillmt_mj.params import Muscle
from hillmt_mj.physics import unit_law

#: OpenSim's DeGrooteFregly2016Muscle default (De Groote et al. 2016): the tendon's strain at F_max.
DEFAULT_TENDON_STRAIN_AT_F_MAX = 0.049
#: Each unit's attach prefix, from its native actuator's name.
DEFAULT_PREFIX = "{actuator}/"
#: What `make_compliant` does with a selected muscle it cannot convert: refuse the call, or leave it native.
UNCONVERTIBLE = ("raise", "skip")
#: A unit's passive fibre curve: the native muscle's own (MuJoCo's, its lmax and fpmax), or De Groote's.
PASSIVE = ("native", "degroote2016")
#: The `Muscle` fields that `passive=` sets, which `muscle_fields` may not.
_PASSIVE_FIELDS = ("passive_curve", "passive_lmax", "passive_fpmax")


def make_compliant(
    spec: mujoco.MjSpec,
    *,
    muscles: str | Iterable[str],
    law: str = "degroote2016",
    tendon_strain_at_f_max: float | Mapping[str, float] = DEFAULT_TENDON_STRAIN_AT_F_MAX,
    activation_dynamics: str = "mujoco",
    passive: str = "native",
    prefix: str = DEFAULT_PREFIX,
    model: mujoco.MjModel | None = None,
    unconvertible: str = "raise",
    **muscle_fields,
):
    """Replace native MuJoCo muscles by muscle-tendon units with elastic tendons, on their own tendons.

    For each selected muscle (model/native.py gives the mapping):
    F_max = `force` (or scale/acc0 where force < 0), L_opt = (lengthrange1 -
    lengthrange0)/(range1 - range0), tendon slack length = lengthrange0 -
    range0 L_opt, V_max = vmax L_opt; its activation time constants are its
    dynprm's (tau_act, tau_deact, tausmooth). The native actuator becomes the unit's one actuator, on the
    same tendon, under ``prefix``'s numerics and clock; the unit starts in
    force equilibrium at qpos0.

    Drive a unit as the native muscle was driven: it keeps the native
    actuator's name, index and ctrlrange (its ctrl is the excitation, 0 to
    1), so a policy that wrote ``data.ctrl`` for the native model drives the
    same muscles; its actuator_force is the MT force (N, negative: tension),
    as a native muscle's is, and its act holds activation, fibre length
    change and CE work. nu is the native model's. Units move only under a
    `Controller` (hillmt_mj.installed).

    The default activation law is MuJoCo's own muscle's (`mujoco_activation`,
    the native dynprm), so a unit activates as its native muscle did;
    ``activation_dynamics="degroote2016"`` is De Groote's (it too tends to the
    excitation, with other rise and fall times: docs/reuse.md), and
    ``"paper"`` (Eq. 7) settles at u/b = 1.6 u: that is warned about, in one line.

    The default passive fibre curve is the native muscle's own (MuJoCo's
    `mju_muscleBias`, with its lmax and fpmax, `physics/passive.py`), so the
    converted model keeps the native resting tone; ``passive="degroote2016"``
    is De Groote's (OpenSim's DeGrooteFregly2016Muscle's), which on myoLeg
    nearly doubles the passive tension (docs/reuse.md, "Passive curve").

    Args:
        spec: the host, changed in place (nothing is changed if a muscle is refused).
        muscles: an actuator's name, an fnmatch pattern (``"*"``: every one),
            or a list of them (model/native.py, `select_actuators`).
        law: the units' law, "degroote2016" (the paper's linear tendon,
            "paper", gets the stiffness F_max / (strain x slack length)).
        tendon_strain_at_f_max: the tendon's strain at F_max (1), one for
            all, or a dict muscle name -> strain (others keep the default 0.049).
        activation_dynamics: "mujoco" (default: MuJoCo's muscle activation,
            with the native dynprm), "degroote2016" or "paper" (Eq. 7).
        passive: the units' passive fibre curve (De Groote law only): "native"
            (default: MuJoCo's muscle's, the native lmax and fpmax, in the
            fibre's normalised length) or "degroote2016" (De Groote's, its
            strain at F_max ``passive_strain_at_f_max``, 0.6 unless given).
        prefix: each unit's attach prefix, ``{actuator}`` standing for the
            native actuator's name.
        model: the spec compiled as it is now, to spare compiling it again
            (about 3.6 s for myoLeg); default: compiled here.
        unconvertible: what a selected muscle that cannot be converted (a
            refusal below that is a ModelError) does: "raise" (default)
            refuses the call, changing nothing; "skip" leaves it native,
            converts the others, and names the skipped ones, each with its
            reason, in one warning line.
        muscle_fields: further `Muscle` fields for every unit (e.g.
            fiber_damping, passive_strain_at_f_max).

    Returns:
        The mapping (a pandas DataFrame, one row per selected muscle in the
        model's order, units in the column names; model/native.py's
        `mapping_table`), with the unit's prefix, excitation actuator, law,
        activation law, passive curve and tendon strain at F_max, and `converted` (bool)
        and `reason` (why not, "" where converted). A skipped muscle's unit
        columns are None or NaN (and its mapping's too where it could not be
        read: not a muscle, say).

    Raises:
        ModelError: (under unconvertible="raise") a selected actuator is not
            a muscle on a tendon with gear 1 and a length range; its mapping gives a tendon slack
            length <= 0 or no force equilibrium at qpos0 (the MT length
            shorter than the slack length plus the shortest fibre); a strain
            is given for a muscle not selected; or `model` is not the spec
            compiled (its actuators differ); those two under "skip" too.
        ValueError: a unit's parameters are out of range (naming the muscle),
            under "skip" too (the call's own fields are the usual cause).
    """
    if not isinstance(spec, mujoco.MjSpec):
        raise ValueError(
            f"spec must be the host's mujoco.MjSpec (make_compliant edits it before it is compiled), got"
            f" {type(spec).__name__}"
            + (
                ": pass the MjSpec it was compiled from, and the MjModel as model="
                if isinstance(spec, mujoco.MjModel)
                else ""
            )
        )
    if unconvertible not in UNCONVERTIBLE:
        raise ValueError(f"unconvertible must be one of {', '.join(UNCONVERTIBLE)}, got {unconvertible!r}")
    _check_passive(passive, muscle_fields)
    if model is not None:
        _check_is_compiled(spec, model)
    model = model if model is not None else compiled(spec)
    names = select_actuators(model, muscles)
    reasons: dict[str, str] = {}  # muscle name -> why it stays native ("skip")
    read: dict[str, NativeMuscle] = {}
    for name in names:
        try:
            read[name] = read_muscle(model, name)
        except ModelError as err:
            if unconvertible == "raise":
                raise
            reasons[name] = str(err)
    strains = _strains(tendon_strain_at_f_max, names)
    units = []
    for m in read.values():
        try:
            muscle = _muscle(m, law, strains[m.actuator], activation_dynamics, passive, muscle_fields)
        except ModelError as err:
            if unconvertible == "raise":
                raise
            reasons[m.actuator] = str(err)
            continue
        units.append((m, prefix.format(actuator=m.actuator), muscle))
    if "{actuator}" not in prefix and len(units) > 1:
        raise ValueError(f"prefix {prefix!r} must hold {{actuator}} when several muscles are converted")
    if reasons:
        warnings.warn(
            f"make_compliant: {len(reasons)} of {len(names)} selected muscles cannot be converted and stay"
            " native: " + "; ".join(f"{name}: {why}" for name, why in reasons.items()),
            stacklevel=2,
        )
    if activation_dynamics == "paper":
        b = units[0][2].act_b if units else 0.625
        warnings.warn(
            f"make_compliant: the paper's activation (Eq. 7) settles at u/b = {1 / b:.3g} u, not at u as a"
            " native muscle's does: at the same excitation the units pull up to that much harder",
            stacklevel=2,
        )
    for _, unit_prefix, _ in units:
        if spec.numeric(unit_prefix + PREFIX + "f_max") is not None:
            raise ModelError(
                f"the prefix {unit_prefix!r} is already taken by a muscle-tendon unit of this spec"
            )
    for m, unit_prefix, muscle in units:
        attach_in_place(spec, prefix=unit_prefix, params=muscle, actuator=m.actuator)
    converted = {m.actuator: unit_prefix for m, unit_prefix, _ in units}
    return _table(names, read, converted, reasons, strains, law, activation_dynamics, passive)


def _table(names, read, units, reasons, strains, law, activation_dynamics, passive):
    """The mapping table: a row per selected muscle, in the model's order, converted or not."""
    strain = {n: strains[n] for n in units}
    nan = float("nan")
    return mapping_table(
        [read.get(n, n) for n in names],
        prefix=[units.get(n) for n in names],
        excitation_actuator=[n if n in units else None for n in names],
        law=[law if n in units else None for n in names],
        activation_dynamics=[activation_dynamics if n in units else None for n in names],
        passive=[passive if n in units and law == "degroote2016" else None for n in names],
        tendon_strain_at_f_max_1=[strain.get(n, nan) for n in names],
        tendon_length_at_f_max_m=[
            read[n].tendon_slack_length_m * (1 + strain[n]) if n in units else nan for n in names
        ],
        converted=[n in units for n in names],
        reason=[reasons.get(n, "") for n in names],
    )


def _check_is_compiled(spec: mujoco.MjSpec, model: mujoco.MjModel) -> None:
    """Refuse a `model=` that is not this spec compiled (another model's numbers would be mapped)."""
    if not isinstance(model, mujoco.MjModel):
        raise ValueError(f"model must be the spec's compiled mujoco.MjModel, got {type(model).__name__}")
    names = [a.name for a in spec.actuators]
    if names != [model.actuator(i).name for i in range(model.nu)]:
        raise ModelError(
            "model= is not this spec compiled (their actuators differ): leave it out to compile the spec here"
        )


def _strains(strain: float | Mapping[str, float], names: list[str]) -> dict[str, float]:
    """Muscle name -> its tendon strain at F_max."""
    if isinstance(strain, Mapping):
        unknown = sorted(set(strain) - set(names))
        if unknown:
            raise ModelError(
                f"tendon_strain_at_f_max names muscles that are not converted: {', '.join(unknown)}"
            )
        return {n: float(strain.get(n, DEFAULT_TENDON_STRAIN_AT_F_MAX)) for n in names}
    return dict.fromkeys(names, strain)


def _check_passive(passive: str, fields: dict) -> None:
    """Refuse an unknown `passive`, a curve field given beside it, and De Groote's strain off its curve."""
    if passive not in PASSIVE:
        raise ValueError(f"passive must be one of {', '.join(PASSIVE)}, got {passive!r}")
    if given := [f for f in _PASSIVE_FIELDS if f in fields]:
        raise ValueError(f"{', '.join(given)}: set by passive= ('native': the native lmax and fpmax)")
    if passive == "native" and "passive_strain_at_f_max" in fields:
        raise ValueError(
            "passive_strain_at_f_max is De Groote's passive curve's: pass passive='degroote2016'"
        )


def _muscle(
    m: NativeMuscle, law: str, strain, activation_dynamics: str, passive: str, fields: dict
) -> Muscle:
    """The unit's `Muscle` for one native muscle; a refusal names it."""
    if not m.tendon_slack_length_m > 0:
        lo = m.lengthrange_m[0]
        raise ModelError(
            f"muscle {m.actuator!r} maps to a tendon slack length of {m.tendon_slack_length_m * 1e3:.2f} mm"
            f" (lengthrange0 {lo * 1e3:.2f} mm - range0 {m.range_1[0]:.4g} x L_opt"
            f" {m.optimal_fiber_length_m * 1e3:.2f} mm): no unit has a tendon that short; leave it native"
        )
    if not (isinstance(strain, (int, float)) and math.isfinite(strain) and strain > 0):
        raise ValueError(
            f"muscle {m.actuator!r}: tendon_strain_at_f_max must be a number > 0, got {strain!r}"
        )
    values = {
        "f_max_N": m.f_max_N,
        "v_max_m_per_s": m.v_max_m_per_s,
        "optimal_fiber_length_m": m.optimal_fiber_length_m,
        "tendon_slack_length_m": m.tendon_slack_length_m,
        "law": law,
        "tendon_strain_at_f_max": float(strain),
        "activation_dynamics": activation_dynamics,
        "activation_time_constant_s": m.activation_time_constant_s,
        "deactivation_time_constant_s": m.deactivation_time_constant_s,
        "activation_smoothing_width": m.activation_smoothing_width,
        # The native muscle's passive curve (MuJoCo's, in the fibre's normalised length), where chosen.
        "passive_curve": "mujoco" if passive == "native" else "degroote2016",
        "passive_lmax": m.lmax_1,
        "passive_fpmax": m.fpmax_1,
        # The paper's linear tendon, where chosen: F_max at the given strain.
        "stiffness_N_per_m": m.f_max_N / (float(strain) * m.tendon_slack_length_m),
    }
    values.update(fields)
    try:
        muscle = Muscle(**values)
    except (TypeError, ValueError) as err:
        raise ValueError(f"muscle {m.actuator!r}: {err}") from None
    try:
        # attach checks this too, but only as it reaches the muscle: checked here, a refusal changes nothing.
        unit_law.rest_fiber_length(muscle, m.mt_length_qpos0_m)
    except unit_law.NoEquilibriumError as err:
        raise ModelError(f"muscle {m.actuator!r}: {err}") from None
    return muscle
