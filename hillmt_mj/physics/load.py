"""The load's geometry, written once: the crank in-lever and the foot's added mass.

Two extensions of Richards & Sawicki (2012) that section 2.1 and section 4.4
name, each off by default (docs/model.md, "Extensions of the load"):

- **Time-varying EMA (dynamic gearing).** The in-lever is a crank: the MT runs
  in a straight line from an origin fixed on the frame, at distance D from the
  pulley axis, to an insertion on the pulley at radius r. With phi the angle at
  the axis between the origin's direction and the insertion's radius, the MT
  length is L(phi) = sqrt(D^2 + r^2 - 2 D r cos phi) and its moment arm
  h(phi) = dL/dphi = D r sin(phi) / L(phi), largest (= r) where the MT is
  tangent to the insertion circle, cos phi = r / D. Shortening turns the
  pulley by theta = x / R and phi = phi0 - theta. The EMA is h(phi) / R, and R
  is chosen so that the EMA at rest, h(phi0) / R, is the condition's `ema`.
  MuJoCo computes the same length itself, from a spatial tendon between two
  sites (model.py); the reference and the traces use the functions below.
- **Added mass.** The virtual mass is m + C_a rho V_foot (`Params.virtual_mass_kg`);
  `disc_added_mass_kg` sizes it for the plate whose area beta implies.

Every function takes floats or numpy arrays (broadcast elementwise), in SI units.
"""

from __future__ import annotations

import math

import numpy as np


def crank_length(phi_rad, *, origin_distance_m, insertion_radius_m):
    """MT length L(phi) of the crank, origin to insertion (m).

    Args:
        phi_rad: angle at the pulley axis between the origin's direction and
            the insertion's radius (rad).
        origin_distance_m: D, the origin's distance from the axis (m).
        insertion_radius_m: r, the insertion's radius (m).
    """
    d, r = origin_distance_m, insertion_radius_m
    return np.sqrt(d * d + r * r - 2.0 * d * r * np.cos(phi_rad))


def crank_moment_arm(phi_rad, *, origin_distance_m, insertion_radius_m):
    """Moment arm h(phi) = dL/dphi = D r sin(phi) / L(phi) of the MT about the axis (m).

    Positive for phi in (0, pi): there the MT shortens as phi falls.
    """
    d, r = origin_distance_m, insertion_radius_m
    length = crank_length(phi_rad, origin_distance_m=d, insertion_radius_m=r)
    return d * r * np.sin(phi_rad) / length


def tangent_angle_rad(*, origin_distance_m, insertion_radius_m) -> float:
    """The angle phi = arccos(r / D) where the moment arm peaks at r (rad)."""
    return math.acos(insertion_radius_m / origin_distance_m)


def rest_moment_arm_m(params) -> float:
    """The in-lever's moment arm at rest (m): r, or h(phi0) on the crank."""
    if not params.dynamic_ema:
        return params.in_lever_m
    return float(
        crank_moment_arm(
            params.insertion_angle_rad,
            origin_distance_m=params.origin_distance_m,
            insertion_radius_m=params.in_lever_m,
        )
    )


def mt_rest_length_m(params) -> float:
    """The MT length at rest that MuJoCo's tendon length is measured from (m).

    0 for the paper's fixed tendon (its length is already the change); L(phi0)
    for the crank's spatial tendon, whose length is absolute.
    """
    if not params.dynamic_ema:
        return 0.0
    return float(
        crank_length(
            params.insertion_angle_rad,
            origin_distance_m=params.origin_distance_m,
            insertion_radius_m=params.in_lever_m,
        )
    )


def crank_angle_rad(load_position_m, params):
    """phi = phi0 - x / R at plate position x (m): the crank's angle (rad)."""
    return params.insertion_angle_rad - load_position_m / params.out_lever_m


def mt_length_change(load_position_m, params):
    """MT length change from rest at plate position x (m): -EMA x, or L(phi) - L(phi0)."""
    if not params.dynamic_ema:
        return -params.ema * load_position_m
    d, r = params.origin_distance_m, params.in_lever_m
    phi = crank_angle_rad(load_position_m, params)
    return crank_length(phi, origin_distance_m=d, insertion_radius_m=r) - mt_rest_length_m(params)


def ema_at(load_position_m, params):
    """The EMA at plate position x (1): the constant `ema`, or h(phi) / R on the crank.

    Also the gearing of velocities: dL_MT/dt = -EMA(x) dx/dt.
    """
    if not params.dynamic_ema:
        return params.ema
    d, r = params.origin_distance_m, params.in_lever_m
    phi = crank_angle_rad(load_position_m, params)
    return crank_moment_arm(phi, origin_distance_m=d, insertion_radius_m=r) / params.out_lever_m


#: Broadside added mass of a thin disc of radius a in an ideal fluid: (8/3) rho a^3
#: (Lamb 1932, Hydrodynamics, section 102; Brennen 1982, NCEL report CR 82.010,
#: table 2), i.e. C_a = 2 / pi on the volume (4/3) pi a^3 of the sphere of its radius.
DISC_ADDED_MASS_FACTOR = 8.0 / 3.0
#: C_a of the disc on its sphere volume: (8/3) / (4 pi / 3).
DISC_ADDED_MASS_COEFFICIENT = 2.0 / math.pi


def disc_added_mass_kg(beta_kg_per_m, *, drag_coefficient=1.0, fluid_density_kg_per_m3=1000.0):
    """Added mass of the disc whose drag gives beta, for comparison with the virtual mass (kg).

    Eq. 3 gives the plate's area, A = 2 beta / (C_d rho); a disc of that area
    has radius a = sqrt(A / pi) and a broadside added mass (8/3) rho a^3.

    Args:
        beta_kg_per_m: drag multiplier beta (kg/m).
        drag_coefficient: C_d (1); ~1 for a plate (section 2.1).
        fluid_density_kg_per_m3: rho (kg/m^3); water by default.
    """
    area = 2.0 * np.asarray(beta_kg_per_m, dtype=float) / (drag_coefficient * fluid_density_kg_per_m3)
    radius = np.sqrt(area / math.pi)
    out = DISC_ADDED_MASS_FACTOR * fluid_density_kg_per_m3 * radius**3
    return float(out) if out.ndim == 0 else out


def disc_volume_m3(beta_kg_per_m, *, drag_coefficient=1.0, fluid_density_kg_per_m3=1000.0):
    """V_foot that, with C_a = 2/pi, gives the disc's added mass: the sphere of its radius (m^3)."""
    area = 2.0 * np.asarray(beta_kg_per_m, dtype=float) / (drag_coefficient * fluid_density_kg_per_m3)
    out = (4.0 / 3.0) * math.pi * np.sqrt(area / math.pi) ** 3
    return float(out) if out.ndim == 0 else out
