"""`hillmt extensions`: the model's extensions that the paper's discussion names, on its grid.

Each extension (`EXTENSIONS`) is the paper's 45-condition grid (section 2.2)
run again with one extension on; the paper grid itself runs beside them, so
that every number compares a condition with itself. An inertial-only set
(β → 0 over mass and EMA) runs with a static and with a time-varying EMA, to
set both against the ~1.4 the paper cites from Galantis & Woledge (2003).
All of it is one sweep (`execute.run_sweep`: the automatic timestep and its
cache, parts, resume, progress). From the saved table alone,
`hillmt_mj.analysis.extensions` draws a figure per extension and `report`
writes EXTENSIONS.md.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from hillmt_mj.params import PAPER_EMAS, Params
from hillmt_mj.physics import load
from hillmt_mj.sweeps import sweep

REPORT = "EXTENSIONS.md"
#: The `set` of the paper grid's runs, against which every extension is compared.
PAPER_SET = "paper"
#: The inertial-only sets: static EMA, and time-varying EMA.
INERTIAL_SET = "inertial_only"
INERTIAL_DYNAMIC_SET = "inertial_only_dynamic_ema"
#: Masses of the inertial-only sets (kg): log-spaced over the paper's span and a decade
#: beyond it each way, so that the maximum is bracketed.
INERTIAL_MASSES_KG = tuple(float(m) for m in np.geomspace(0.3e-4, 0.3, 13))
#: Their vanishing drag (kg/m), as `hillmt phasemap`'s inertial-only runs.
INERTIAL_ONLY_BETA_KG_PER_M = 1e-9
#: The amplification the paper cites for purely inertial loads (section 4.1).
GALANTIS_WOLEDGE_AMPLIFICATION = 1.4


def _added_mass(params: Params) -> Params:
    """The plate's own added mass on top of m: that of a disc of the area its β implies (`load`)."""
    return params.replace(
        added_mass_coefficient=load.DISC_ADDED_MASS_COEFFICIENT,
        foot_volume_m3=load.disc_volume_m3(
            params.beta_kg_per_m, fluid_density_kg_per_m3=params.fluid_density_kg_per_m3
        ),
    )


@dataclasses.dataclass(frozen=True, kw_only=True)
class Extension:
    """One extension as the study runs it.

    Attributes:
        set: its runs' `set` in the table.
        title: a short name.
        change: the condition with the extension on, from the paper's condition.
        setting: what `change` sets, in words, with units.
        expectation: what the paper expects, quoted, with its section.
    """

    set: str
    title: str
    change: Callable[[Params], Params]
    setting: str
    expectation: str


def _on(**fields) -> Callable[[Params], Params]:
    return lambda p: p.replace(**fields)


DEACTIVATION_EXPECTATION = (
    "Regardless, given that SEE power requires the rapid relaxation of MT force, the"
    " inclusion of history-dependent effects such as shortening deactivation (e.g., Edman, 1975;"
    " Josephson and Stokes, 1999) in addition to dynamic EMA is expected to further enhance MT power"
    " output in future modeling studies. (section 4.4)"
)

EXTENSIONS = (
    Extension(
        set="force_length",
        title="Force-length (Thelen 2003)",
        change=_on(force_length=True),
        setting="force_length on: L_opt = 0.02 m, γ = 0.45, λ0 = 1.0 (the defaults)",
        expectation="As observed in pilot trials, simulations which included force-length properties"
        " followed identical trends, but at lower values of peak force and power as the ones presented"
        " currently. (section 4.4)",
    ),
    Extension(
        set="dynamic_ema",
        title="Time-varying EMA (dynamic gearing)",
        change=_on(dynamic_ema=True),
        setting="dynamic_ema on: the in-lever is a crank whose moment arm rises as the joint extends"
        " (docs/model.md; default geometry), starting at the condition's EMA",
        expectation="When EMA is allowed to vary through time, there is no predicted limit for power"
        " amplification (Galantis and Woledge, 2003) [...] Alternatively, dynamic gearing may improve MT"
        " power for a 'poorly tuned' system which might otherwise undergo power attenuation with a static"
        " EMA. (section 4.4)",
    ),
    Extension(
        set="shortening_deactivation",
        title="Shortening deactivation",
        change=_on(shortening_deactivation=True),
        setting="shortening_deactivation on: force depressed by D = c W / (F_max L_opt), W the CE's work"
        " while shortening, with c = 1 (the default; the form is Josephson & Stokes 1999's work"
        " dependence, the coefficient not a published value: docs/model.md)",
        expectation=DEACTIVATION_EXPECTATION,
    ),
    Extension(
        set="shortening_deactivation_c10",
        title="Shortening deactivation, ten times stronger",
        change=_on(shortening_deactivation=True, deactivation_coefficient=10.0),
        setting="shortening_deactivation on with c = 10 (ten times the default): the coefficient is"
        " not a published value (docs/model.md), so its direction is shown at two strengths",
        expectation=DEACTIVATION_EXPECTATION,
    ),
    Extension(
        set="added_mass",
        title="Added mass of the foot",
        change=_added_mass,
        setting="the plate's own added mass on top of m: a disc of the area A = 2β/(C_d ρ) that its drag"
        " implies (C_d = 1, ρ = 1000 kg/m³), broadside, (8/3) ρ a³ (docs/model.md)",
        expectation="In our case, representing added mass separately would not change the behavior of the"
        " model. Rather, it would only shift the mass values by a small offset (negligible compared to our"
        " values which differ by orders of magnitude). (section 2.1)",
    ),
    *(
        Extension(
            set=f"stiffness_{k:g}",
            title=f"SEE stiffness k = {k:g} N/m",
            change=_on(stiffness_N_per_m=k),
            setting=f"k = {k:g} N/m (the paper's 1250 N/m elsewhere)",
            expectation="Yet we found that, repeating the current simulations at additional stiffness"
            " values of 1667, 2500 and 5000 only caused small (∼1%) decreases in peak power values"
            " observed over the parameter space. (section 4.4)",
        )
        for k in sweep.OTHER_STIFFNESSES_N_PER_M
    ),
)
BY_SET = {e.set: e for e in EXTENSIONS}


def jobs(*, base: Params | None = None) -> list[sweep.Job]:
    """The paper grid, each extension's copy of it, then the two inertial-only sets."""
    grid = sweep.grid_jobs(sweep.paper_grid_values(), base=base)
    out = [sweep.Job(j.run, PAPER_SET, j.run, j.params) for j in grid]
    for ext in EXTENSIONS:
        first = len(out)
        out += [sweep.Job(first + k, ext.set, j.run, ext.change(j.params)) for k, j in enumerate(grid)]
    base = base or Params()
    static = {}
    for name, changes in ((INERTIAL_SET, {}), (INERTIAL_DYNAMIC_SET, {"dynamic_ema": True})):
        for mass in INERTIAL_MASSES_KG:
            for ema in PAPER_EMAS:
                run = len(out)
                # A dynamic-EMA run's base is the static run of the same mass and EMA.
                base_run = static.setdefault((mass, ema), run)
                params = base.replace(
                    mass_kg=mass, beta_kg_per_m=INERTIAL_ONLY_BETA_KG_PER_M, ema=ema, **changes
                )
                out.append(sweep.Job(run, name, base_run, params))
    return out
