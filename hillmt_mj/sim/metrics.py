"""Summary metrics of a run, with the names the tables and the CLI use."""

from __future__ import annotations

import dataclasses

import numpy as np

from hillmt_mj.physics import laws
from hillmt_mj.sim.traces import Trace, sampled

#: CE power below -ATTENUATION_TOL_W during recoil counts as absorption (W):
#: a microwatt, far below any power the model makes and far above round-off.
ATTENUATION_TOL_W = 1e-6

CLASSES = ("amplifying", "between", "attenuating")


@dataclasses.dataclass(frozen=True, kw_only=True)
class Metrics:
    """The summary of one run (SI units).

    Attributes:
        peak_mt_power_W: max of MT force x MT shortening velocity: the power
            delivered to the load.
        peak_ce_power_W: max CE power.
        peak_see_power_W: max SEE power (positive during recoil).
        min_ce_power_W: min CE power; negative when the CE absorbs power.
        peak_force_N: max MT force.
        peak_elastic_energy_J: max of F^2 / 2k.
        ce_work_J: time integral of the positive part of CE power.
        amplification: peak_mt_power_W over the CE power limit of the run's
            own law (`ce_power_limit_W`).
        classification: "amplifying" (amplification > 1), "attenuating" (CE
            power negative during recoil) or "between" (paper, section 2.2).
        recoil_onset_s: time of peak MT force after excitation onset.
        inertial_drag_ratio: peak |m a| over peak beta v^2 at the load.
        ce_shortening_at_peak_ce_power_per_v_max: CE shortening velocity at
            the time of peak CE power, over V_max (1): 0.309 at the power
            limit's velocity (the paper says ~1/3 in amplifying runs).
    """

    peak_mt_power_W: float
    peak_ce_power_W: float
    peak_see_power_W: float
    min_ce_power_W: float
    peak_force_N: float
    peak_elastic_energy_J: float
    ce_work_J: float
    amplification: float
    classification: str
    recoil_onset_s: float
    inertial_drag_ratio: float
    ce_shortening_at_peak_ce_power_per_v_max: float

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


#: Metric names in table order.
NAMES = tuple(f.name for f in dataclasses.fields(Metrics))

#: Engine-vs-reference tolerance: 0.5% relative, or these absolute floors for
#: values near zero (W for powers, N, J).
AGREEMENT_RTOL = 5e-3
AGREEMENT_FLOORS = {
    "peak_mt_power_W": 1e-4,
    "peak_ce_power_W": 1e-4,
    "peak_see_power_W": 1e-4,
    "peak_force_N": 0.0,
    "peak_elastic_energy_J": 1e-6,
}


def power_change_pct(peak_mt_power_W, base_peak_mt_power_W):
    """The sensitivity analysis's effect (section 2.2): 100 (P / P_base - 1) of the peak MT power (%).

    Works on floats and on arrays or Series alike.
    """
    return 100.0 * (peak_mt_power_W / base_peak_mt_power_W - 1.0)


def scaled_error(value: float, truth: float, floor: float, *, rtol: float = AGREEMENT_RTOL) -> float:
    """|value - truth| over its tolerance, max(rtol |truth|, floor): <= 1 agrees."""
    return abs(value - truth) / max(rtol * abs(truth), floor)


def worst_scaled_error(metrics: Metrics, truth: Metrics) -> float:
    """The largest `scaled_error` over the peak metrics of AGREEMENT_FLOORS."""
    return max(
        scaled_error(getattr(metrics, n), getattr(truth, n), floor) for n, floor in AGREEMENT_FLOORS.items()
    )


def ce_power_limit_W(params) -> float:
    """The CE power limit of the condition's own law (W), which the amplification divides by.

    The paper's: F_max V_max max_x x f(x) = 171.9 mW at its defaults (section 2.1); De Groote's:
    F_max v_max max_x x f_V(-x) = 224.6 mW at the same F_max and v_max (`laws`).
    """
    return laws.law_of(params).ce_power_limit(f_max_N=params.f_max_N, v_max_m_per_s=params.v_max_m_per_s)[0]


def summarize(trace: Trace) -> Metrics:
    """The summary metrics of one run's traces.

    With the condition's `sample_interval_s` set, they are read from the
    trace sampled at that interval from t = 0 (`traces.sampled`): peaks and
    their times at the samples, the CE work by the trapezoid rule over them.
    """
    p = trace.params
    if p.sample_interval_s > 0.0:
        trace = sampled(trace, p.sample_interval_s)
    t = trace.time_s
    limit_W = ce_power_limit_W(p)
    peak = int(np.argmax(trace.mt_force_N))
    recoil = slice(peak, None)
    peak_mt = float(np.max(trace.mt_power_W))
    amplification = peak_mt / limit_W
    min_ce_recoil = float(np.min(trace.ce_power_W[recoil]))
    if amplification > 1.0:
        classification = "amplifying"
    elif min_ce_recoil < -ATTENUATION_TOL_W:
        classification = "attenuating"
    else:
        classification = "between"
    peak_drag = float(np.max(trace.drag_force_N))
    return Metrics(
        peak_mt_power_W=peak_mt,
        peak_ce_power_W=float(np.max(trace.ce_power_W)),
        peak_see_power_W=float(np.max(trace.see_power_W)),
        min_ce_power_W=float(np.min(trace.ce_power_W)),
        peak_force_N=float(trace.mt_force_N[peak]),
        peak_elastic_energy_J=float(np.max(trace.elastic_energy_J)),
        ce_work_J=float(np.trapezoid(np.maximum(trace.ce_power_W, 0.0), t)),
        amplification=amplification,
        classification=classification,
        recoil_onset_s=float(t[peak] - p.onset_s),
        inertial_drag_ratio=float(np.max(np.abs(trace.inertial_force_N))) / peak_drag
        if peak_drag > 0.0
        else float("inf"),
        ce_shortening_at_peak_ce_power_per_v_max=float(
            -trace.ce_velocity_m_per_s[int(np.argmax(trace.ce_power_W))] / p.v_max_m_per_s
        ),
    )


def read_at(trace: Trace, interval_s: float, offset_s: float = 0.0) -> Metrics:
    """The run's metrics as a recorder logging every interval_s from offset_s would read them.

    On the aligned grid (offset 0) this is the parameter's own reading, the
    run's params given `sample_interval_s` = interval_s; offset, the metrics of
    `sampled`'s log (the second reading's readings, issue 24).
    """
    if offset_s == 0.0:
        return summarize(
            dataclasses.replace(trace, params=trace.params.replace(sample_interval_s=interval_s))
        )
    return summarize(sampled(trace, interval_s, offset_s=offset_s))
