"""A MuJoCo `muscle` actuator's parameters, read as a Hill unit's (optimal fibre length, slack length).

MuJoCo's muscle (docs: "Muscles"; source: engine_util_misc.c, `mju_muscleGain`)
has a rigid tendon: its normalised fibre length is L = range0 + (len -
lengthrange0)/L0, with L0 = (lengthrange1 - lengthrange0)/(range1 - range0),
and its velocity is normalised by L0 vmax. Read as a unit with a tendon, that
gives the optimal fibre length L_opt = L0, the tendon length len - L L0 =
lengthrange0 - range0 L0 (the slack length, constant because the tendon is
rigid) and the maximum shortening velocity V_max = vmax L0. Its peak force is
`force`, or, where `force` is negative, scale / acc0, acc0 being the norm of
the joint accelerations a unit actuator force gives at qpos0 (mj_setConst,
engine_setconst.c), as `mju_muscleGain` resolves it at every evaluation.

`native_muscles` reads this from a compiled model (a spec is compiled: the
lengthrange and acc0 are the compiler's), and `mapping_table` lays it out,
one row per muscle, every number's unit in its column's name.
"""

from __future__ import annotations

import dataclasses
import fnmatch
from collections.abc import Iterable

import mujoco

from hillmt_mj.model.files import ModelError

#: Characters that make a `muscles=` entry a pattern (fnmatch) rather than a name.
_PATTERN_CHARS = frozenset("*?[")


@dataclasses.dataclass(frozen=True, kw_only=True)
class NativeMuscle:
    """One native MuJoCo muscle and the unit's parameters derived from it (SI units).

    Attributes:
        actuator: the native actuator's name.
        tendon: the tendon it pulls (its transmission).
        f_max_N: peak isometric force: `force`, or scale/acc0 where force < 0.
        f_max_from: "force" or "scale/acc0", which of the two gave f_max_N.
        acc0: MuJoCo's actuator_acc0 at qpos0, |M^-1 moment| (joint
            acceleration per newton of actuator force).
        scale: the muscle's `scale` (gainprm[3]).
        optimal_fiber_length_m: L_opt = (lengthrange1 - lengthrange0)/(range1 - range0) (m).
        tendon_slack_length_m: lengthrange0 - range0 L_opt (m).
        v_max_m_per_s: maximum shortening velocity vmax L_opt (m/s).
        vmax_per_s: the muscle's vmax, in optimal lengths per second (L_opt/s).
        lengthrange_m: the actuator's length range (m), the compiler's.
        range_1: the operating range of normalised fibre length (1).
        lmin_1, lmax_1: the active force-length curve's ends (normalised length).
        fpmax_1: passive force at lmax, over f_max (1).
        fvmax_1: peak lengthening force, over f_max (1).
        activation_time_constant_s, deactivation_time_constant_s: dynprm[0:2] (s).
        activation_smoothing_width: dynprm[2], MuJoCo's tausmooth (1, in
            excitation less activation; 0: the time constants switch as a step).
        mt_length_qpos0_m: the tendon's length at qpos0 (m).
        fiber_length_qpos0_norm: MuJoCo's normalised fibre length at qpos0
            (rigid tendon), range0 + (L_MT(qpos0) - lengthrange0)/L_opt (1).
        ctrlrange: the native actuator's control range (1), (0, 1) if unlimited.
    """

    actuator: str
    tendon: str
    f_max_N: float
    f_max_from: str
    acc0: float
    scale: float
    optimal_fiber_length_m: float
    tendon_slack_length_m: float
    v_max_m_per_s: float
    vmax_per_s: float
    lengthrange_m: tuple[float, float]
    range_1: tuple[float, float]
    lmin_1: float
    lmax_1: float
    fpmax_1: float
    fvmax_1: float
    activation_time_constant_s: float
    deactivation_time_constant_s: float
    activation_smoothing_width: float
    mt_length_qpos0_m: float
    fiber_length_qpos0_norm: float
    ctrlrange: tuple[float, float]


def compiled(source: mujoco.MjSpec | mujoco.MjModel) -> mujoco.MjModel:
    """The compiled model of a spec (compiled here), or the model itself.

    Raises:
        ModelError: the spec does not compile.
    """
    if isinstance(source, mujoco.MjModel):
        return source
    if not isinstance(source, mujoco.MjSpec):
        raise ModelError(f"expected a mujoco.MjSpec or mujoco.MjModel, got {type(source).__name__}")
    try:
        return source.compile()
    except ValueError as err:
        raise ModelError(f"the spec does not compile: {err}") from None


def select_actuators(model: mujoco.MjModel, muscles: str | Iterable[str]) -> list[str]:
    """The actuator names that `muscles` selects, in the model's actuator order.

    Args:
        model: the compiled model.
        muscles: an actuator's name, a pattern (fnmatch: ``"*_r"``,
            ``"gas*"``; ``"*"`` selects every actuator), or a list of these.

    Raises:
        ModelError: a name the model lacks (naming its muscles), or a pattern
            that matches no actuator.
        ValueError: `muscles` is empty or not strings.
    """
    entries = [muscles] if isinstance(muscles, str) else list(muscles) if muscles is not None else []
    if not entries or not all(isinstance(e, str) and e for e in entries):
        raise ValueError(f"muscles must be an actuator's name, a pattern, or a list of them, got {muscles!r}")
    names = [model.actuator(i).name for i in range(model.nu)]
    chosen = set()
    for entry in entries:
        if _PATTERN_CHARS & set(entry):
            hits = fnmatch.filter(names, entry)
            if not hits:
                raise ModelError(f"the pattern {entry!r} matches no actuator of the model")
            chosen.update(hits)
        elif entry in names:
            chosen.add(entry)
        else:
            known = ", ".join(_muscle_names(model)) or "none"
            raise ModelError(f"the model has no actuator {entry!r}; its muscles: {known}")
    return [n for n in names if n in chosen]


def native_muscles(
    source: mujoco.MjSpec | mujoco.MjModel,
    *,
    muscles: str | Iterable[str],
) -> list[NativeMuscle]:
    """The native MuJoCo muscles that `muscles` selects, each read as a unit's parameters.

    A pure function: nothing is changed. A spec is compiled first (about 3.6
    s for MyoSuite's myoLeg): pass its compiled model to read it again.

    Args:
        source: the model, or a spec of it.
        muscles: see `select_actuators`.

    Raises:
        ModelError: a selected actuator is not a MuJoCo muscle (gaintype
            muscle), does not pull a tendon, has
            gear != 1, or has no length range; each names the actuator.
    """
    model = compiled(source)
    return [read_muscle(model, name) for name in select_actuators(model, muscles)]


def read_muscle(model: mujoco.MjModel, name: str) -> NativeMuscle:
    """One actuator of a compiled model read as a unit's parameters (`native_muscles` for one name).

    Raises:
        ModelError: as `native_muscles`, for this actuator.
    """
    return _read(model, model.actuator(name).id)


def _muscle_names(model: mujoco.MjModel) -> list[str]:
    return [model.actuator(i).name for i in range(model.nu) if _is_muscle(model, i)]


def _is_muscle(model: mujoco.MjModel, i: int) -> bool:
    # The gain is what makes a muscle (`<muscle>` also sets its bias and dynamics).
    return model.actuator_gaintype[i] == mujoco.mjtGain.mjGAIN_MUSCLE


def _read(model: mujoco.MjModel, i: int) -> NativeMuscle:
    """One muscle actuator's parameters; refuses what a unit on its tendon cannot be."""
    name = model.actuator(i).name
    if not _is_muscle(model, i):
        raise ModelError(
            f"actuator {name!r} is not a MuJoCo muscle (its gaintype is not muscle);"
            " only muscles are converted"
        )
    if model.actuator_trntype[i] != mujoco.mjtTrn.mjTRN_TENDON:
        raise ModelError(f"muscle {name!r} does not pull a tendon; a unit goes on a tendon")
    gear = [float(g) for g in model.actuator_gear[i]]
    if gear[0] != 1.0:
        raise ModelError(
            f"muscle {name!r} has gear {gear[0]:g}; only gear 1 is converted (a unit's force is the tendon's)"
        )
    lo, hi = (float(x) for x in model.actuator_lengthrange[i])
    prm = [float(x) for x in model.actuator_gainprm[i, :9]]
    range0, range1 = prm[0], prm[1]
    if not hi > lo:
        raise ModelError(
            f"muscle {name!r} has no length range (lengthrange {lo:g} {hi:g} m): give it one, or compile"
            " with <compiler><lengthrange mode='muscle'/>"
        )
    if not range1 > range0:
        raise ModelError(f"muscle {name!r} has an empty operating range {range0:g} {range1:g}")
    acc0 = float(model.actuator_acc0[i])
    force, scale = prm[2], prm[3]
    if force < 0:
        # As mju_muscleGain resolves it (engine_util_misc.c).
        f_max, source = scale / max(mujoco.mjMINVAL, acc0), "scale/acc0"
    else:
        f_max, source = force, "force"
    l_opt = (hi - lo) / (range1 - range0)
    tendon = int(model.actuator_trnid[i, 0])
    length0 = float(model.tendon_length0[tendon])
    ctrl = (0.0, 1.0)
    if model.actuator_ctrllimited[i]:
        ctrl = tuple(float(c) for c in model.actuator_ctrlrange[i])
    return NativeMuscle(
        actuator=name,
        tendon=model.tendon(tendon).name,
        f_max_N=f_max,
        f_max_from=source,
        acc0=acc0,
        scale=scale,
        optimal_fiber_length_m=l_opt,
        tendon_slack_length_m=lo - range0 * l_opt,
        v_max_m_per_s=prm[6] * l_opt,
        vmax_per_s=prm[6],
        lengthrange_m=(lo, hi),
        range_1=(range0, range1),
        lmin_1=prm[4],
        lmax_1=prm[5],
        fpmax_1=prm[7],
        fvmax_1=prm[8],
        activation_time_constant_s=float(model.actuator_dynprm[i, 0]),
        deactivation_time_constant_s=float(model.actuator_dynprm[i, 1]),
        activation_smoothing_width=float(model.actuator_dynprm[i, 2]),
        mt_length_qpos0_m=length0,
        fiber_length_qpos0_norm=range0 + (length0 - lo) / l_opt,
        ctrlrange=ctrl,
    )


def mapping_table(mapped: Iterable[NativeMuscle | str], **extra_columns):
    """The mapping as a pandas DataFrame: one row per muscle, units in the column names.

    Args:
        mapped: the muscles, e.g. from `native_muscles`; an actuator's name
            stands for one that could not be read (its row has its name, the
            rest NaN).
        extra_columns: column name -> one value per muscle, appended after
            the derived numbers (make_compliant adds the unit's own).
    """
    import pandas as pd

    rows = []
    for m in mapped:
        if isinstance(m, str):
            rows.append({"actuator": m})
            continue
        rows.append(
            {
                "actuator": m.actuator,
                "tendon": m.tendon,
                "f_max_N": m.f_max_N,
                "f_max_from": m.f_max_from,
                "optimal_fiber_length_m": m.optimal_fiber_length_m,
                "tendon_slack_length_m": m.tendon_slack_length_m,
                "v_max_m_per_s": m.v_max_m_per_s,
                "vmax_Lopt_per_s": m.vmax_per_s,
                "scale": m.scale,
                "acc0_per_N": m.acc0,
                "lengthrange_lo_m": m.lengthrange_m[0],
                "lengthrange_hi_m": m.lengthrange_m[1],
                "range_lo_1": m.range_1[0],
                "range_hi_1": m.range_1[1],
                "lmin_1": m.lmin_1,
                "lmax_1": m.lmax_1,
                "fpmax_1": m.fpmax_1,
                "fvmax_1": m.fvmax_1,
                "activation_time_constant_s": m.activation_time_constant_s,
                "deactivation_time_constant_s": m.deactivation_time_constant_s,
                "activation_smoothing_width_1": m.activation_smoothing_width,
                "mt_length_qpos0_m": m.mt_length_qpos0_m,
                "fiber_length_qpos0_norm": m.fiber_length_qpos0_norm,
            }
        )
    table = pd.DataFrame(rows)
    for column, values in extra_columns.items():
        table[column] = list(values)
    return table
