"""The crosscheck's measures, applied alike to both sides' samples.

A side's samples are a dict of `opensim_side.COLUMNS`' arrays (SI units,
lengthening velocities positive when lengthening), on the common 1 ms time
base. From them:

- MT power = F_T (-v_MT), the power delivered to the load;
- fibre power = F_T (-v_f / cos alpha), the CE's along the tendon;
- amplification = peak MT power over the law's CE power limit, F_max V_max
  max_x x f_V(-x) (at the optimal length, f_L = 1);
- class, as the paper's (section 2.2, `hillmt_mj.sim.metrics`): amplifying
  (amplification > 1), attenuating (fibre power below -ATTENUATION_TOL_W after
  the peak force), else between.

Every measure is read over a window [0, end]: OpenSim's run ends where its
tendon goes slack (`opensim_side.END_REASONS`), and both sides are read up
to its last sample.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hillmt_mj.physics import laws
from hillmt_mj.sim.metrics import ATTENUATION_TOL_W
from hillmt_mj.studies.crosscheck.unit import Unit

#: The issue's targets (issue 30, "Done when"): the tendon force within 0.5% of its peak at
#: every sample of a prescribed trajectory; peak MT power and amplification within 0.5%.
FORCE_TOL_OF_PEAK = 5e-3
METRIC_RTOL = 5e-3


def power_limit(unit: Unit) -> tuple[float, float]:
    """The De Groote CE's power limit at full activation and optimal length: (W, v / v_max) (`laws`)."""
    v_max = unit.max_contraction_velocity_L_opt_per_s * unit.optimal_fiber_length_m
    return laws.BY_NAME["degroote2016"].ce_power_limit(f_max_N=unit.f_max_N, v_max_m_per_s=v_max)


def power_limit_W(unit: Unit) -> float:
    """The De Groote CE's power limit at full activation and optimal length (W)."""
    return power_limit(unit)[0]


def window(samples: dict, end_s: float) -> dict:
    """The samples at times <= end_s (with a nanosecond of slack for the time base's rounding)."""
    keep = samples["time_s"] <= end_s + 1e-9
    return {name: values[keep] for name, values in samples.items()}


def mt_power_W(samples: dict) -> np.ndarray:
    return samples["tendon_force_N"] * -samples["mt_velocity_m_per_s"]


def fiber_power_W(samples: dict) -> np.ndarray:
    return samples["tendon_force_N"] * -(samples["fiber_velocity_m_per_s"] / samples["cos_pennation"])


@dataclasses.dataclass(frozen=True, kw_only=True)
class Measures:
    """One side's measures of one run over the window (SI units)."""

    peak_mt_power_W: float
    amplification: float
    classification: str
    peak_force_N: float
    min_fiber_power_after_peak_force_W: float


def measures(samples: dict, unit: Unit) -> Measures:
    """The measures of one side's samples (already windowed)."""
    power = mt_power_W(samples)
    force = samples["tendon_force_N"]
    peak = int(np.argmax(force))
    peak_mt = float(np.max(power))
    amplification = peak_mt / power_limit_W(unit)
    min_recoil = float(np.min(fiber_power_W(samples)[peak:]))
    if amplification > 1.0:
        classification = "amplifying"
    elif min_recoil < -ATTENUATION_TOL_W:
        classification = "attenuating"
    else:
        classification = "between"
    return Measures(
        peak_mt_power_W=peak_mt,
        amplification=amplification,
        classification=classification,
        peak_force_N=float(force[peak]),
        min_fiber_power_after_peak_force_W=min_recoil,
    )


def force_error_of_peak(ours: dict, theirs: dict) -> float:
    """max |F_ours - F_theirs| over the samples, over OpenSim's peak |F| (1)."""
    _same_times(ours, theirs)
    return float(
        np.max(np.abs(ours["tendon_force_N"] - theirs["tendon_force_N"]))
        / np.max(np.abs(theirs["tendon_force_N"]))
    )


def relative_error(ours: float, theirs: float) -> float:
    """(ours - theirs) / |theirs| (1), signed."""
    return (ours - theirs) / abs(theirs)


def _same_times(a: dict, b: dict) -> None:
    if a["time_s"].shape != b["time_s"].shape or np.max(np.abs(a["time_s"] - b["time_s"])) > 1e-9:
        raise ValueError("the two sides' samples are not on one time base")
