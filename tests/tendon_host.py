"""A test host of two hinges whose flexor is a spatial tendon over a wrapping cylinder at the elbow.

The tendon runs from a site on the world, around the elbow's cylinder (on
the side of its side site), to a site on the forearm: its length and both
moment arms change with the pose, and the cylinder takes the tendon over the
elbow's range. Used by tests/test_tendon_unit.py and docs/reuse.md's example.
"""

from __future__ import annotations

import mujoco

HOST_XML = """
<mujoco model="wrapped_arm">
  <option timestep="1e-4" integrator="RK4" gravity="0 0 0"/>
  <worldbody>
    <site name="origin" pos="-0.05 0.03 0" size="0.002"/>
    <body name="upper">
      <joint name="shoulder" type="hinge" axis="0 0 1" armature="1e-3"/>
      <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.005" mass="0.02"/>
      <geom name="elbow_wrap" type="cylinder" pos="0.1 0 0" size="0.012 0.01" contype="0" conaffinity="0"
            mass="0"/>
      <site name="elbow_side" pos="0.1 0.03 0" size="0.002"/>
      <body name="forearm" pos="0.1 0 0">
        <joint name="elbow" type="hinge" axis="0 0 1" armature="1e-3"/>
        <geom type="capsule" fromto="0 0 0 0.1 0 0" size="0.004" mass="0.01"/>
        <site name="insertion" pos="0.04 0.008 0" size="0.002"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="flexor" width="0.001">
      <site site="origin"/>
      <geom geom="elbow_wrap" sidesite="elbow_side"/>
      <site site="insertion"/>
    </spatial>
    <fixed name="elbow_fixed">
      <joint joint="elbow" coef="-0.01"/>
    </fixed>
  </tendon>
</mujoco>
"""


def host_spec(*, armature: float | None = None) -> mujoco.MjSpec:
    """The host as a spec; `armature` (kg m^2) on both hinges makes their motion all but prescribed."""
    spec = mujoco.MjSpec.from_string(HOST_XML)
    if armature is not None:
        for joint in ("shoulder", "elbow"):
            spec.joint(joint).armature = armature
    return spec


def flexor_length_m() -> float:
    """The flexor's length at qpos0 (m)."""
    model = host_spec().compile()
    return float(model.tendon_length0[model.tendon("flexor").id])


def degroote_flexor():
    """A De Groote unit for the flexor: its fibre near L_opt at qpos0, the rest between tendon and fibre."""
    from hillmt_mj.params import Muscle

    return Muscle(
        law="degroote2016",
        f_max_N=10.0,
        v_max_m_per_s=0.3,
        optimal_fiber_length_m=0.03,
        tendon_slack_length_m=flexor_length_m() - 0.029,
    )
