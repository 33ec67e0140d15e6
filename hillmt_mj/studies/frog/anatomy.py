"""The frog's muscles, water and strokes: every number with its source, or marked an assumption.

The skeleton (lengths, masses, joint ranges) is `mjcf/frog.xml`'s; this
module holds what `frog.build_spec` attaches to it. docs/frog/SOURCES.md
gives each number's status and reasoning at length.

Every muscle is a Hill unit of `hillmt_mj.attach` on the joints it crosses,
with force-length on (Thelen's f_L, gamma 0.45). Moment arms are positive
for extensors: every joint of mjcf/frog.xml extends in its positive sense.
"""

from __future__ import annotations

import dataclasses
import math

from hillmt_mj.params import Muscle

#: Each foot's added mass (kg), in its inertial in mjcf/frog.xml (+ 0.525 g of foot = the paper's 3 g).
FOOT_ADDED_MASS_KG = 2.475e-3
#: Snout-vent length (m): ASSUMPTION, the low end of adult males' 60-80 mm
#: (a 30 g frog is a small adult).
BODY_LENGTH_M = 0.065
WATER_DENSITY_KG_PER_M3 = 1000.0
SIDES = ("left", "right")
#: The legs' joints, proximal to distal, each mjcf/frog.xml's "frog_{side}_{joint}".
JOINTS = ("hip", "knee", "ankle", "tmt")


@dataclasses.dataclass(frozen=True, kw_only=True)
class MuscleSpec:
    """One muscle of a leg.

    Attributes:
        name: its name; a unit's prefix is "{side}/{name}/".
        joints: the joints it crosses (`JOINTS`' names).
        moment_arms_m: one moment arm per joint (m), positive for an extensor.
        muscle: its Hill parameters.
        group: "extensor" (fires in the power stroke) or "flexor" (the recovery).
        source: where its numbers come from.
    """

    name: str
    joints: tuple[str, ...]
    moment_arms_m: tuple[float, ...]
    muscle: Muscle
    group: str
    source: str


#: Every frog muscle's activation time constant (s): ASSUMPTION, a fast frog
#: muscle's twitch at room temperature (tens of ms; no Xenopus value was read).
#: Eq. 7 with b = 1 and a = this: activation follows excitation with this time
#: constant both ways and settles at the excitation. NOT the paper's (a 0.0625 s,
#: b 0.625: a 0.1 s time constant that settles at 1.6): with it the extensors,
#: off after their burst, stay above 5% of their peak for about 0.3 s, so at
#: a 0.3 s cycle they would still pull when the next one starts.
ACTIVATION_TIME_S = 0.02


def _assumed(f_max_N: float, optimal_length_m: float) -> Muscle:
    """A muscle of the paper's kind (V_max 9 L_opt/s) at an assumed size, with the frog's activation.

    Its SEE stretches 20% of L_opt at F_max, the paper's nominal tendon
    (Roberts & Marsh 2003, as the paper cites them): k = F_max / (0.2 L_opt).
    """
    return Muscle(
        f_max_N=f_max_N,
        v_max_m_per_s=9.0 * optimal_length_m,
        stiffness_N_per_m=f_max_N / (0.2 * optimal_length_m),
        force_length=True,
        optimal_length_m=optimal_length_m,
        act_a_s=ACTIVATION_TIME_S,
        act_b=1.0,
    )


#: The plantaris longus: the paper's unit and parameters (F_max 10 N, V_max
#: 0.18 m/s, k 1250 N/m, L_opt 2 cm), force-length on, with the frog's
#: activation (`ACTIVATION_TIME_S`), not the paper's.
PLANTARIS = Muscle(force_length=True, act_a_s=ACTIVATION_TIME_S, act_b=1.0)
#: The plantaris with the paper's activation too: the paper's unit exactly (`frog.PAPER_CHECK`).
PAPER_PLANTARIS = Muscle(force_length=True)
#: The plantaris' ankle EMA: inside the 0.050-0.087 of Richards & Clemente
#: (2013, gear ratios 11.5-20); 0.07, near the middle.
PLANTARIS_ANKLE_EMA = 0.07
#: The ankle's out-lever (m): ankle to the foot web's centre of pressure with
#: the foot in line with the tarsus, tarsus 13 mm + 0.6 of the 33 mm foot.
ANKLE_OUT_LEVER_M = 0.013 + 0.6 * 0.033
#: The plantaris' knee moment arm (m): ASSUMPTION, a knee flexor of 1 mm (it
#: arises behind the knee; its knee action in frogs is reported as variable).
PLANTARIS_KNEE_ARM_M = -0.001
#: The plantaris' tarsometatarsal moment arm (m): ASSUMPTION. In frogs its
#: tendon runs on into the plantar aponeurosis of the foot, so it also
#: straightens the foot on the tarsus; 1.5 mm, near its ankle arm.
PLANTARIS_TMT_ARM_M = 0.0015

MUSCLES = (
    MuscleSpec(
        name="plantaris",
        joints=("knee", "ankle", "tmt"),
        moment_arms_m=(PLANTARIS_KNEE_ARM_M, PLANTARIS_ANKLE_EMA * ANKLE_OUT_LEVER_M, PLANTARIS_TMT_ARM_M),
        muscle=PLANTARIS,
        group="extensor",
        source=(
            "Richards & Sawicki 2012 (parameters); Richards & Clemente 2013 (ankle EMA);"
            " knee and tarsometatarsal arms and the activation assumed"
        ),
    ),
    MuscleSpec(
        name="hip_extensor",
        joints=("hip",),
        moment_arms_m=(0.003,),
        muscle=_assumed(10.0, 0.020),
        group="extensor",
        source=(
            "ASSUMPTION: semimembranosus and gluteus lumped;"
            " L_opt from Rana's 21 mm semimembranosus fascicles (Kargo & Rome 2002)"
        ),
    ),
    MuscleSpec(
        name="knee_extensor",
        joints=("knee",),
        moment_arms_m=(0.0012,),
        muscle=_assumed(8.0, 0.012),
        group="extensor",
        source="ASSUMPTION: the cruralis; L_opt from Rana's 11 mm fascicles (Kargo & Rome 2002)",
    ),
    MuscleSpec(
        name="hip_flexor",
        joints=("hip",),
        moment_arms_m=(-0.003,),
        muscle=_assumed(5.0, 0.020),
        group="flexor",
        source=(
            "ASSUMPTION: the iliacus internus and the other hip flexors lumped,"
            " sized to flex the leg back within a cycle"
        ),
    ),
    MuscleSpec(
        name="knee_flexor",
        joints=("knee",),
        moment_arms_m=(-0.002,),
        muscle=_assumed(5.0, 0.020),
        group="flexor",
        source="ASSUMPTION: the iliofibularis and semitendinosus lumped, sized as the hip flexors",
    ),
    MuscleSpec(
        name="ankle_flexor",
        joints=("ankle",),
        moment_arms_m=(-0.002,),
        muscle=_assumed(5.0, 0.020),
        group="flexor",
        source="ASSUMPTION: the tibialis anterior, sized as the other flexors",
    ),
    MuscleSpec(
        name="tmt_flexor",
        joints=("tmt",),
        moment_arms_m=(-0.0015,),
        muscle=_assumed(3.0, 0.010),
        group="flexor",
        source=(
            "ASSUMPTION: the extensor digitorum longus and the short dorsal foot muscles lumped,"
            " which fold the foot on the tarsus; smaller than the leg's flexors"
        ),
    ),
)


def blade_beta(drag_coefficient: float, area_m2: float) -> float:
    """A blade element's beta = Cd rho A / 2 (kg/m)."""
    return 0.5 * drag_coefficient * WATER_DENSITY_KG_PER_M3 * area_m2


@dataclasses.dataclass(frozen=True, kw_only=True)
class Blade:
    """One blade element: drag along a normal (`hillmt_mj.add_drag(normal=...)`).

    Attributes:
        site: mjcf/frog.xml's site, "{side}" filled in for a leg's.
        normal: its normal in the site's frame.
        beta_kg_per_m: Cd rho A / 2 (kg/m).
        source: where Cd and A come from.
    """

    site: str
    normal: tuple[float, float, float]
    beta_kg_per_m: float
    source: str


#: The foot: Cd 1 (a flat plate, Hoerner 1965; Gal & Blake 1988) on the
#: paper's 5 cm^2 web: beta 0.25 kg/m, the paper's.
FOOT = Blade(
    site="frog_{side}_foot_drag",
    normal=(0.0, 1.0, 0.0),
    beta_kg_per_m=blade_beta(1.0, 5e-4),
    source="Richards & Sawicki 2012: Cd 1, A 5 cm^2",
)
LEG_BLADES = (
    FOOT,
    # Cylinders across the flow: Cd 1.2 at Re ~ 1e4 (ASSUMPTION, textbook), diameter x length.
    Blade(
        site="frog_{side}_thigh_drag",
        normal=(0.0, 1.0, 0.0),
        beta_kg_per_m=blade_beta(1.2, 0.007 * 0.022),
        source="ASSUMPTION: a 7 x 22 mm cylinder, Cd 1.2",
    ),
    Blade(
        site="frog_{side}_shank_drag",
        normal=(0.0, 1.0, 0.0),
        beta_kg_per_m=blade_beta(1.2, 0.006 * 0.021),
        source="ASSUMPTION: a 6 x 21 mm cylinder, Cd 1.2",
    ),
)
TORSO_BLADES = (
    # Along the body: Cd 0.2 on the 30 x 20 mm frontal ellipse (ASSUMPTION:
    # a streamlined body at Re ~ 1e4 to 1e5, 0.1-0.3).
    Blade(
        site="frog_torso_drag_x",
        normal=(1.0, 0.0, 0.0),
        beta_kg_per_m=blade_beta(0.2, math.pi * 0.015 * 0.010),
        source="ASSUMPTION: Cd 0.2 on the frontal ellipse, 4.7 cm^2",
    ),
    # Across it: Cd 1 on the 65 x 20 mm side ellipse (ASSUMPTION).
    Blade(
        site="frog_torso_drag_y",
        normal=(0.0, 1.0, 0.0),
        beta_kg_per_m=blade_beta(1.0, math.pi * 0.0325 * 0.010),
        source="ASSUMPTION: Cd 1 on the side ellipse, 10.2 cm^2",
    ),
)

#: Every extensor's resting tone (N): ASSUMPTION, a small force in every
#: muscle between its bursts (its activation then settles at this over its
#: F_max: 1% for the plantaris); the flexors' is `FLEXOR_TONE_RATIO` times
#: this. Why a tone at all: a CE of
#: the paper's kind that is stretched while almost inactive yields at a force
#: that hardly changes with its speed, so its length is a stiff mode whose
#: rate grows as 1 / activation; as activation decays towards 0 after a
#: burst that rate passes any step's stability limit, and RK4 rang there
#: (measured: the ankle flexor at 3% activation, stretched at 0.8 V_max,
#: rang from step to step at dt 1e-4 s, and the rounding it amplified parted
#: left from right by 0.05 rad within a stroke). The tone bounds the rate;
#: `Frog.timestep_s`' 2.5e-5 s resolves it. It does not hold every CE
#: inside RK4's limit at every speed (`tone_floor_N`, lengthening at V_max:
#: 0.079 N for the plantaris and the 5 N flexors, 0.126 N for the knee
#: extensor, 0.158 N for the hip extensor, 0.047 N for the tarsometatarsal
#: flexor): `outputs.stiff_modes` reports where a swim passes it (the default
#: frog: its knee flexor at 1.17 times the limit, at 0.07% of its samples),
#: and halving the step left its stroke displacements the same to 0.1 mm
#: (58.6, 40.8, 37.7 mm; measured).
RESTING_FORCE_N = 0.1
#: The flexors' resting tone over the extensors' (1): ASSUMPTION, a postural
#: tone. In the glide the flexors hold the legs folded: at twice the
#: extensors' tone the net resting moment at every leg joint flexes it in the
#: start pose, onto its passive tissue there, so each cycle starts from that
#: pose (no Xenopus EMG of the glide was found). With equal tones nothing
#: holds the glide's pose, and the gait depended on where it drifted
#: (measured, 3 strokes): with the plantaris on its path the ankle unfolded
#: in the glide (the path's ankle arm is twice its start value near a right
#: angle) and stroke 2 went backwards (-3.1 mm at 0.5 s, -30 mm at 0.7 s);
#: on its joints at EMA 0.05 the tarsi struck the mirror plane at 2.8 times
#: the peak foot thrust. Not tuned: every ratio from 1.5 to 3 (0.15-0.3 N)
#: swam every stroke forward at 0.5 and 0.7 s on the path with no contact
#: (steady strokes 36-37 mm at 0.5 s); `test_frog_tone` holds the flexing moment.
FLEXOR_TONE_RATIO = 2.0
#: RK4's stability limit on the negative real axis, |lambda dt| (1).
RK4_REAL_LIMIT = 2.785


def tone_floor_N(muscle: Muscle, *, timestep_s: float, lengthening_share_of_v_max: float = 1.0) -> float:
    """The least resting force (N) at which RK4 at `timestep_s` holds a CE lengthening at that speed.

    The CE's stiff mode (`muscle.ce_relaxation_rate_per_s`) is k V_max |g'(f)| / C,
    C = F_max act the capacity, f the force ratio at which it lengthens at s
    V_max: stable under RK4 while rate x dt <= `RK4_REAL_LIMIT`, so C must be
    at least k V_max |g'(f)| dt / RK4_REAL_LIMIT. |g'| is 39.05 at V_max (Eq. 8b).
    At optimal length (f_L = 1; more where it is below).

    Measured against it: the 5 N ankle flexor rang at 3% activation, lengthening at
    0.8 V_max, at dt 1e-4 s; the floor there is 4.1% (0.205 N).
    """
    from hillmt_mj.physics import muscle as law

    ratio = law.force_velocity(-lengthening_share_of_v_max)
    slope = abs(float(law.inverse_force_velocity_slope(ratio)))
    return muscle.stiffness_N_per_m * muscle.v_max_m_per_s * slope * timestep_s / RK4_REAL_LIMIT


#: The stroke cycle (s): inside the 0.23-0.76 s swimming cycles of Richards & Biewener (2007).
PERIOD_S = 0.5
STROKES = 3
#: Within each cycle (ASSUMPTION: no Xenopus EMG timing could be read beyond
#: the plantaris' being active in the power stroke, Richards & Biewener 2007):
#: the extensors' burst from the cycle's start, 50 ms; the flexors' 50 ms
#: burst as soon as the extensors are off, three activation time constants
#: after their burst ends (0.05 + 3 x 0.02 = 0.11 s: activation down to 5%);
#: then the frog glides, legs folded, to the cycle's end. Both are fixed in
#: seconds at every period (the cycle's length is its glide), so the flexors
#: are off by 0.16 + 0.06 = 0.22 s, inside the shortest published cycle.
#: Flexors that fired later, into a leg at rest fully extended, folded the
#: knee across the mirror plane: the tarsi pushed on it at 0.39 N, 2.6x the
#: peak foot thrust (measured, onset 0.15 s of a 0.5 s cycle).
EXTENSOR_ONSET_S, EXTENSOR_BURST_S = 0.0, 0.05
#: The paper's burst (s), for the paper's unit (`frog.PAPER_CHECK`).
PAPER_BURST_S = 0.1
FLEXOR_BURST_S = 0.05
FLEXOR_ONSET_S = EXTENSOR_ONSET_S + EXTENSOR_BURST_S + 3.0 * ACTIVATION_TIME_S

#: The joints' passive tissue (capsule, ligaments, and the passive force of
#: stretched muscle, which the paper's CE lacks): ASSUMPTION, a linear spring
#: over the last `TISSUE_MARGIN_RAD` of each leg joint's range, zero inside
#: it (a MuJoCo fixed tendon on the joint with a springlength dead band), whose
#: moment at the limit is the leg's strongest muscle's isometric moment
#: (`tissue_stiffness_N_m_per_rad`): tissue that can hold a joint at its limit
#: against any one muscle. Without it the muscles, which extend a joint over
#: its whole range in about 40 ms (V_max over the moment arm), ran every joint
#: into its stops (measured: the knee past its limit for 0.69 s of a 1.5 s run).
TISSUE_MARGIN_RAD = 0.25


def tissue_stiffness_N_m_per_rad() -> float:
    """The passive tissue's stiffness (N m/rad): the strongest F_max x |moment arm| over the margin."""
    strongest = max(s.muscle.f_max_N * abs(a) for s in MUSCLES for a in s.moment_arms_m)
    return strongest / TISSUE_MARGIN_RAD
