"""The paper's condition that a held plantaris (`frog.PAPER_CHECK`) is, read from its model."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hillmt_mj.params import Params
from hillmt_mj.studies.frog import anatomy
from hillmt_mj.studies.frog.frog import Swim, joint_name, muscle_specs


def paper_equivalent(swim: Swim, *, side: str = "left") -> Params:
    """The paper's condition that a held plantaris (`PAPER_CHECK`) is, read from its model.

    With only the ankle free, the tarsus and foot turn about it as the
    paper's pulley: virtual mass m = I / R^2 (I the ankle's inertia, R the
    ankle to the web's centre of pressure), EMA = r / R. The web's normal
    makes an angle phi with the arc it sweeps, so its blade feels the speed
    v cos(phi) and pushes with the arm R cos(phi): beta |cos(phi)|^3.

    Raises:
        ValueError: the swim is not of the PAPER_CHECK kind.
    """
    m = swim.model
    if m.nv != 2:
        raise ValueError(f"paper_equivalent needs the ankles alone free (Frog(**PAPER_CHECK)), got nv={m.nv}")
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    ankle = m.joint(joint_name(side, "ankle"))
    site = m.site(anatomy.FOOT.site.format(side=side)).id
    arm = d.site_xpos[site] - d.xanchor[ankle.id]
    big_r = float(np.linalg.norm(arm))
    tangent = np.cross(d.xaxis[ankle.id], arm) / big_r
    normal = d.site_xmat[site].reshape(3, 3) @ np.array(anatomy.FOOT.normal)
    cos_phi = abs(float(tangent @ normal))
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    inertia = float(full[ankle.dofadr[0], ankle.dofadr[0]])
    r = swim.frog.ankle_ema * anatomy.ANKLE_OUT_LEVER_M
    return Params(
        **dataclasses.asdict(next(s.muscle for s in muscle_specs(swim.frog) if s.name == "plantaris")),
        mass_kg=inertia / big_r**2,
        beta_kg_per_m=anatomy.FOOT.beta_kg_per_m * cos_phi**3,
        ema=r / big_r,
        in_lever_m=r,
        onset_s=anatomy.EXTENSOR_ONSET_S,
        duration_s=swim.frog.extensor_burst_s,
        t_end_s=swim.frog.t_end_s,
    )
