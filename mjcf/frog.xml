<!--
  A Xenopus-like swimmer: a torso free to slide along the swimming direction
  and two hind limbs, each one segment on a hip hinge with a foot fin at its
  end. It holds no muscle: hillmt_mj.frog.build attaches one muscle-tendon
  unit per hip (hillmt_mj.attach, joint=) and the drag elements
  (hillmt_mj.add_drag) on the sites frog_left_foot, frog_right_foot and
  frog_torso_drag. Open it alone in the viewer: python -m mujoco.viewer, option mjcf, this file.

  Units: SI throughout (m, kg, s, rad). Sizes and masses from Richards &
  Sawicki (2012), section 2.2: a 30 g frog; limb and foot virtual mass 3 g
  (the paper's "frog and foot mass", added mass included); foot area 5 cm^2
  (beta = Cd rho A / 2 = 0.25 kg/m with Cd = 1, rho = 1000 kg/m^3); in-lever
  r = 5 mm, out-lever (hip to foot fin centre) R = 5 cm, EMA = r/R = 0.1.

  Geometry: the frog swims along +x and the hips' axes are vertical. Each
  limb is built along its hip's local +y (left) or -y (right) and starts
  folded forwards along the torso (the limb frames are turned 90 degrees),
  so the power stroke sweeps each foot from beside the head, through the
  sideways pose, to straight behind: half a turn in which the foot moves
  backwards through the water all along. The paper's CE has no length limit
  and its pulley keeps turning after that (hillmt_mj.frog says what it does to
  the body). The right hip's axis is -z, the mirror image of the left's +z,
  so a positive hip angle sweeps either foot backwards. The limb's 3 g sit at the foot (the plate of the paper), so the
  hip sees m R^2 as the paper's pulley does; its own inertia about its centre
  of mass is a negligible 1e-11 kg m^2 (1e-6 of m R^2).

  Torso mass: 30 g - 2 x 3 g = 24 g, so that the whole frog is 30 g.
  Torso drag is an ASSUMPTION (no source in the paper): frontal area 4 cm^2
  (an ellipse of 3.4 cm x 1.5 cm, about a 30 g Xenopus' width and depth) and
  Cd = 0.25 (a blunt streamlined body at Re ~ 1e4, our choice), giving
  beta_torso = 0.25 x 1000 x 4e-4 / 2 = 0.05 kg/m (hillmt_mj.frog.TORSO_BETA_KG_PER_M).

  Gravity is off: a swimming frog is taken as neutrally buoyant, and it kicks
  in the horizontal plane. No geom collides (contype = conaffinity = 0): the
  legs may pass through each other and the torso, which does not change the
  physics of a frog that only swims.
-->
<mujoco model="frog">
  <compiler angle="radian" autolimits="true"/>

  <!-- RK4 at 1e-4 s: what the muscle-tendon unit was validated for (<= 2.5e-4 s). -->
  <option timestep="0.0001" integrator="RK4" gravity="0 0 0"/>

  <default>
    <default class="frog_">
      <geom contype="0" conaffinity="0" group="2" mass="0"/>
      <site group="3" size="0.002"/>
      <default class="frog_skin">
        <geom rgba="0.45 0.55 0.3 1"/>
      </default>
      <default class="frog_fin">
        <geom type="box" rgba="0.35 0.45 0.25 0.85"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="frog_torso" childclass="frog_">
      <!-- Swimming direction (m). hillmt_mj.frog removes it to hold the body still. -->
      <joint name="frog_swim" type="slide" axis="1 0 0"/>
      <!-- Torso: 24 g (kg); inertia of a 7 x 3.4 x 1.5 cm ellipsoid (kg m^2). -->
      <inertial pos="0 0 0" mass="0.024" diaginertia="1.66e-6 6.15e-6 7.27e-6"/>
      <geom name="frog_torso_geom" class="frog_skin" type="ellipsoid" size="0.035 0.017 0.0075"/>
      <geom name="frog_head_geom" class="frog_skin" type="ellipsoid" size="0.012 0.013 0.006" pos="0.032 0 0"/>
      <!-- Where the water acts on the torso (drag beta_torso, hillmt_mj.frog). -->
      <site name="frog_torso_drag" pos="0 0 0"/>
      <!-- Muscle origins on the back, for drawing only: the MT unit is a fixed tendon on the hip. -->
      <site name="frog_left_origin" pos="0.005 0.007 0.009"/>
      <site name="frog_right_origin" pos="0.005 -0.007 0.009"/>

      <body name="frog_left_limb" pos="-0.03 0.012 0" quat="0.70710678118654757 0 0 -0.70710678118654757">
        <!-- Hip (rad): positive sweeps the foot backwards. -->
        <joint name="frog_left_hip" type="hinge" axis="0 0 1"/>
        <!-- Limb and foot virtual mass 3 g (kg) at the foot, R = 0.05 m out. -->
        <inertial pos="0 0.05 0" mass="0.003" diaginertia="1e-11 1e-11 1e-11"/>
        <geom name="frog_left_shank" class="frog_skin" type="capsule" size="0.003" fromto="0 0 0 0 0.043 0"/>
        <!-- Foot fin: 5 cm^2 (m), its normal along the sweep; drag comes from beta, not from it. -->
        <geom name="frog_left_fin" class="frog_fin" size="0.0011 0.01118 0.01118" pos="0 0.05 0"/>
        <site name="frog_left_foot" pos="0 0.05 0"/>
        <!-- Muscle insertion at the in-lever r = 5 mm, drawn on the back: in the folded pose a
             forward pull turns the hip positive (drawing only). -->
        <site name="frog_left_insertion" pos="0.005 0 0.009"/>
      </body>

      <body name="frog_right_limb" pos="-0.03 -0.012 0" quat="0.70710678118654757 0 0 0.70710678118654757">
        <!-- Mirror image of the left hip: axis -z. -->
        <joint name="frog_right_hip" type="hinge" axis="0 0 -1"/>
        <inertial pos="0 -0.05 0" mass="0.003" diaginertia="1e-11 1e-11 1e-11"/>
        <geom name="frog_right_shank" class="frog_skin" type="capsule" size="0.003" fromto="0 0 0 0 -0.043 0"/>
        <geom name="frog_right_fin" class="frog_fin" size="0.0011 0.01118 0.01118" pos="0 -0.05 0"/>
        <site name="frog_right_foot" pos="0 -0.05 0"/>
        <site name="frog_right_insertion" pos="0.005 0 0.009"/>
      </body>
    </body>
  </worldbody>
</mujoco>
