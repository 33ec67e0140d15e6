<!--
  Xenopus laevis, a 30 g adult, swimming in the horizontal plane: the skeleton
  alone. hillmt_mj.studies.frog.frog builds the swimmer from it with
  hillmt_mj.attach (fourteen muscle-tendon units, seven a leg; the plantaris
  on its spatial tendon below, the others on their joints) and
  hillmt_mj.add_drag (a blade element on each foot, thigh and shank, two on
  the torso). Open it alone in the viewer: python -m mujoco.viewer, this file.

  Units: SI throughout (m, kg, s, rad). Sources, each number's status and the
  reasoning behind the assumptions: docs/frog/SOURCES.md. In short:
  - Body mass 30 g, foot web 5 cm^2, foot virtual mass 3 g (foot and its
    added mass): Richards & Sawicki (2012), section 2.2.
  - Snout-vent length 65 mm (ASSUMPTION: the low end of adult males, 60-80 mm).
  - Segment lengths (ASSUMPTION): femur 22 mm, tibiofibula 21 mm, tarsus
    13 mm (0.34, 0.33, 0.20 of SVL, Leavey's walker-hopper proportions cited
    second-hand); foot 33 mm, sized so that a 15 mm mean web width gives 5 cm^2.
  - Masses (ASSUMPTION): both hind limbs 25% of body mass, 3.75 g a leg, split
    thigh 50%, shank 28%, tarsus 8%, foot 14%; the torso the rest, 22.5 g.
    Each segment is a uniform rod (the foot a plate) for its inertia.
  - Joint ranges (ASSUMPTION, no published Xenopus angles could be read):
    included angles hip 50-165 deg, knee 25-170, ankle 20-165,
    tarsometatarsal 140-180; the stroke starts at 60, 35, 30 and 150 deg.
    The foot folds laterally at the tarsometatarsal joint (as the hip and
    ankle fold), so that in the extended pose a flexed foot turns away from
    the other leg.

  Angles. Every joint angle is measured from the straight leg (all segments
  in line, pointing straight back): q = included angle - pi, so q = 0 is full
  extension and the flexed range is negative. Positive q extends the joint
  on both sides: the right leg is the mirror image of the left (y negated,
  every hinge axis negated). Each joint's ref is the stroke's start pose, the
  pose this file draws, so the muscle-tendon units are at rest there.

  Limits are soft (solreflimit: a 2 ms time constant, critically damped), with
  a weak passive spring towards the start pose and a little damping
  (ASSUMPTION: 1e-4 N m/rad and 2e-6 N m s/rad, well under the muscles.
  torques at these speeds).

  Gravity is off: the frog is neutrally buoyant, at a fixed depth, and swims
  straight ahead in the horizontal plane. The kick is modelled symmetric: both
  legs get the same excitation, so the water's and the legs' sideways forces
  and yawing moments on the torso cancel, and the torso slides along x alone
  (its sideways slide and yaw were dropped: MuJoCo sums the two legs in
  different orders, and that rounding, about 1e-16 of a force, alone moved
  them; the inactive muscles' stiff modes grew it until left and right were
  0.05 rad apart by 1.5 s, measured). Each foot's web is a
  vertical plate whose normal lies in that plane (local y of the foot), so
  the blade element of each foot meets the water face-on when the foot
  sweeps. Contacts (bits: torso 1, left leg 2, right leg 4, mirror 8): each
  leg's segments touch the torso, and the mirror plane behind the body where
  they would meet the other leg (frictionless soft contacts with a 2 ms time
  constant); a leg never touches itself. With the kick symmetric the other
  leg is this leg's mirror image and meets it exactly on the mirror plane
  y = 0: a leg against that plane is the two legs against each other. Each
  leg has its own half-plane (frog_mirror_left, frog_mirror_right: a plane's
  contact is exact arithmetic, so the two contacts are exact mirrors).
-->
<mujoco model="frog">
  <compiler angle="radian" autolimits="true"/>

  <!-- RK4 at 2.5e-5 s: the muscles' resting tone bounds their stiffest mode (an almost
       inactive CE stretched fast), and this step resolves it (hillmt_mj.studies.frog.anatomy,
       RESTING_FORCE_N); at 1e-4 s it rang. -->
  <!-- The CG solver: its steps treat the two legs' constraints alike (Newton's dense
       factorisation eliminates one leg before the other, and that rounding parted them). -->
  <option timestep="2.5e-5" integrator="RK4" gravity="0 0 0" solver="CG"/>

  <default>
    <default class="frog_">
      <geom contype="0" conaffinity="0" group="2" mass="0" solref="0.002 1" condim="1"/>
      <site group="3" size="0.0015"/>
      <joint type="hinge" limited="true" solreflimit="0.002 1" stiffness="1e-4" damping="2e-6"/>
      <default class="frog_skin">
        <geom type="capsule" rgba="0.45 0.55 0.3 1"/>
      </default>
      <default class="frog_web">
        <geom type="box" rgba="0.35 0.45 0.25 0.85"/>
      </default>

      <!-- Where a muscle is drawn from and to (rendering only: the units on joints are fixed tendons). -->
      <default class="frog_path">
        <site group="4" size="0.001"/>
      </default>
      <!-- The plantaris' spatial tendon's via points (frog_{side}_plantaris_path, below). -->
      <default class="frog_plantaris_via">
        <site group="4" size="0.0005"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- The mirror plane y = 0 (m), invisible, seen from each side by one leg only: where a leg
         would touch the other, its mirror image. Two legs in contact would be one contact, which
         MuJoCo computes from one leg's side, and the swim would lose its symmetry. -->
    <geom name="frog_mirror_left" type="plane" size="0.2 0.2 0.01" zaxis="0 1 0" contype="0" conaffinity="2"
          solref="0.002 1" condim="1" group="5" rgba="1 1 1 0"/>
    <geom name="frog_mirror_right" type="plane" size="0.2 0.2 0.01" zaxis="0 -1 0" contype="0" conaffinity="4"
          solref="0.002 1" condim="1" group="5" rgba="1 1 1 0"/>
    <body name="frog_torso" childclass="frog_">
      <!-- The forward slide (m). Armature: the torso's added mass along x (kg), 0.15 of the
           20.4 g it displaces, a prolate body's (ASSUMPTION: textbook coefficient). -->
      <joint name="frog_x" type="slide" axis="1 0 0" limited="false" stiffness="0" damping="0" armature="0.00306"/>
      <!-- Torso: 22.5 g (kg), a uniform 65 x 30 x 20 mm ellipsoid (kg m^2). -->
      <inertial pos="0 0 0" mass="0.0225" diaginertia="1.4625e-6 5.2031e-6 5.7656e-6"/>
      <geom name="frog_torso_geom" type="ellipsoid" contype="1" conaffinity="6" size="0.0325 0.015 0.010" rgba="0.45 0.55 0.3 1"/>
      <!-- Where the water acts on the torso (two blade elements: along and across it). -->
      <site name="frog_torso_drag_x" pos="0 0 0"/>
      <site name="frog_torso_drag_y" pos="0 0 0"/>
      <site name="frog_left_hip_extensor_origin" class="frog_path" pos="-0.020 0.004 0.004"/>
      <site name="frog_left_hip_flexor_origin" class="frog_path" pos="-0.016 0.008 -0.003"/>
      <site name="frog_right_hip_extensor_origin" class="frog_path" pos="-0.020 -0.004 0.004"/>
      <site name="frog_right_hip_flexor_origin" class="frog_path" pos="-0.016 -0.008 -0.003"/>

      <!-- Left leg. The thigh is turned pi + q0 from the torso's x: its +x points along the femur. -->
      <body name="frog_left_thigh" pos="-0.028 0.008 0" euler="0 0 1.0472">
        <joint name="frog_left_hip" axis="0 0 1" ref="-2.0944" springref="-2.0944" range="-2.2689 -0.2618"/>
        <!-- 1.875 g (kg), a 22 mm rod of radius 3.5 mm (kg m^2). -->
        <inertial pos="0.011 0 0" mass="0.001875" diaginertia="1.1484e-8 7.5625e-8 7.5625e-8"/>
        <geom name="frog_left_thigh_geom" class="frog_skin" contype="2" conaffinity="9" size="0.0035" fromto="0 0 0 0.022 0 0"/>
        <site name="frog_left_thigh_drag" pos="0.011 0 0"/>
        <site name="frog_left_hip_extensor_insertion" class="frog_path" pos="0.006 -0.003 0.003"/>
        <site name="frog_left_hip_flexor_insertion" class="frog_path" pos="0.006 0.003 -0.003"/>
        <site name="frog_left_knee_extensor_origin" class="frog_path" pos="0.003 0.003 0.003"/>
        <site name="frog_left_knee_flexor_origin" class="frog_path" pos="0.003 -0.003 -0.003"/>
        <site name="frog_left_plantaris_origin" class="frog_path" pos="0.019 -0.003 0.003"/>
        <site name="frog_left_plantaris_knee_proximal" class="frog_plantaris_via" pos="0.021 0.0001 0"/>

        <!-- Knee: the shank folds the other way, so its axis is -z. -->
        <body name="frog_left_shank" pos="0.022 0 0" euler="0 0 2.5307">
          <joint name="frog_left_knee" axis="0 0 -1" ref="-2.5307" springref="-2.5307" range="-2.7053 -0.1745"/>
          <!-- 1.05 g (kg), a 21 mm rod of radius 3 mm (kg m^2). -->
          <inertial pos="0.0105 0 0" mass="0.00105" diaginertia="4.725e-9 3.8588e-8 3.8588e-8"/>
          <geom name="frog_left_shank_geom" class="frog_skin" contype="2" conaffinity="9" size="0.003" fromto="0 0 0 0.021 0 0"/>
          <site name="frog_left_shank_drag" pos="0.0105 0 0"/>
          <site name="frog_left_knee_extensor_insertion" class="frog_path" pos="0.004 0.003 0.003"/>
          <site name="frog_left_knee_flexor_insertion" class="frog_path" pos="0.004 -0.003 -0.003"/>
          <site name="frog_left_ankle_flexor_origin" class="frog_path" pos="0.005 -0.003 -0.003"/>
          <site name="frog_left_plantaris_knee_distal" class="frog_plantaris_via" pos="0.001 0.0001 0"/>
          <site name="frog_left_plantaris_shank" class="frog_plantaris_via" pos="0.006 0.002 0"/>

          <body name="frog_left_tarsus" pos="0.021 0 0" euler="0 0 -2.618">
            <joint name="frog_left_ankle" axis="0 0 1" ref="-2.618" springref="-2.618" range="-2.7925 -0.2618"/>
            <!-- 0.3 g (kg), a 13 mm rod of radius 2 mm (kg m^2). -->
            <inertial pos="0.0065 0 0" mass="0.0003" diaginertia="6e-10 4.225e-9 4.225e-9"/>
            <geom name="frog_left_tarsus_geom" class="frog_skin" contype="2" conaffinity="9" size="0.002" fromto="0 0 0 0.013 0 0"/>
            <site name="frog_left_plantaris_insertion" class="frog_path" pos="0.003 -0.003 0.003"/>
            <site name="frog_left_ankle_flexor_insertion" class="frog_path" pos="0.004 0.003 -0.003"/>
            <site name="frog_left_tmt_flexor_origin" class="frog_path" pos="0.007 -0.002 -0.002"/>
            <site name="frog_left_plantaris_heel" class="frog_plantaris_via" pos="-0.00476 0 0"/>
            <site name="frog_left_plantaris_tmt_proximal" class="frog_plantaris_via" pos="0.012 0.00182 0"/>

            <body name="frog_left_foot" pos="0.013 0 0" euler="0 0 -0.5236">
              <joint name="frog_left_tmt" axis="0 0 1" ref="-0.5236" springref="-0.5236" range="-0.6981 0"/>
              <!-- 3 g (kg): 0.525 g of foot, a uniform 33 x 15 mm plate, and its 2.475 g of
                   added mass at the web's centre of pressure (0.6 of the foot's length), making
                   the paper's 3 g virtual mass; kg m^2 about the centre of both. -->
              <inertial pos="0.0192225 0 0" mass="0.003" diaginertia="1.0e-8 6.2204e-8 5.2360e-8"/>
              <geom name="frog_left_web" class="frog_web" contype="2" conaffinity="9" size="0.0165 0.0006 0.0075" pos="0.0165 0 0"/>
              <!-- The web's centre of pressure, its blade element's normal along local y. -->
              <site name="frog_left_foot_drag" pos="0.0198 0 0"/>
              <site name="frog_left_tmt_flexor_insertion" class="frog_path" pos="0.006 -0.002 -0.002"/>
              <site name="frog_left_plantaris_tmt_distal" class="frog_plantaris_via" pos="0.001 0.00182 0"/>
            </body>
          </body>
        </body>
      </body>

      <!-- Right leg: the left's mirror image (y negated, axes and turns negated). -->
      <body name="frog_right_thigh" pos="-0.028 -0.008 0" euler="0 0 -1.0472">
        <joint name="frog_right_hip" axis="0 0 -1" ref="-2.0944" springref="-2.0944" range="-2.2689 -0.2618"/>
        <inertial pos="0.011 0 0" mass="0.001875" diaginertia="1.1484e-8 7.5625e-8 7.5625e-8"/>
        <geom name="frog_right_thigh_geom" class="frog_skin" contype="4" conaffinity="9" size="0.0035" fromto="0 0 0 0.022 0 0"/>
        <site name="frog_right_thigh_drag" pos="0.011 0 0"/>
        <site name="frog_right_hip_extensor_insertion" class="frog_path" pos="0.006 0.003 0.003"/>
        <site name="frog_right_hip_flexor_insertion" class="frog_path" pos="0.006 -0.003 -0.003"/>
        <site name="frog_right_knee_extensor_origin" class="frog_path" pos="0.003 -0.003 0.003"/>
        <site name="frog_right_knee_flexor_origin" class="frog_path" pos="0.003 0.003 -0.003"/>
        <site name="frog_right_plantaris_origin" class="frog_path" pos="0.019 0.003 0.003"/>
        <site name="frog_right_plantaris_knee_proximal" class="frog_plantaris_via" pos="0.021 -0.0001 0"/>

        <body name="frog_right_shank" pos="0.022 0 0" euler="0 0 -2.5307">
          <joint name="frog_right_knee" axis="0 0 1" ref="-2.5307" springref="-2.5307" range="-2.7053 -0.1745"/>
          <inertial pos="0.0105 0 0" mass="0.00105" diaginertia="4.725e-9 3.8588e-8 3.8588e-8"/>
          <geom name="frog_right_shank_geom" class="frog_skin" contype="4" conaffinity="9" size="0.003" fromto="0 0 0 0.021 0 0"/>
          <site name="frog_right_shank_drag" pos="0.0105 0 0"/>
          <site name="frog_right_knee_extensor_insertion" class="frog_path" pos="0.004 -0.003 0.003"/>
          <site name="frog_right_knee_flexor_insertion" class="frog_path" pos="0.004 0.003 -0.003"/>
          <site name="frog_right_ankle_flexor_origin" class="frog_path" pos="0.005 0.003 -0.003"/>
          <site name="frog_right_plantaris_knee_distal" class="frog_plantaris_via" pos="0.001 -0.0001 0"/>
          <site name="frog_right_plantaris_shank" class="frog_plantaris_via" pos="0.006 -0.002 0"/>

          <body name="frog_right_tarsus" pos="0.021 0 0" euler="0 0 2.618">
            <joint name="frog_right_ankle" axis="0 0 -1" ref="-2.618" springref="-2.618" range="-2.7925 -0.2618"/>
            <inertial pos="0.0065 0 0" mass="0.0003" diaginertia="6e-10 4.225e-9 4.225e-9"/>
            <geom name="frog_right_tarsus_geom" class="frog_skin" contype="4" conaffinity="9" size="0.002" fromto="0 0 0 0.013 0 0"/>
            <site name="frog_right_plantaris_insertion" class="frog_path" pos="0.003 0.003 0.003"/>
            <site name="frog_right_ankle_flexor_insertion" class="frog_path" pos="0.004 -0.003 -0.003"/>
            <site name="frog_right_tmt_flexor_origin" class="frog_path" pos="0.007 0.002 -0.002"/>
            <site name="frog_right_plantaris_heel" class="frog_plantaris_via" pos="-0.00476 0 0"/>
            <site name="frog_right_plantaris_tmt_proximal" class="frog_plantaris_via" pos="0.012 -0.00182 0"/>

            <body name="frog_right_foot" pos="0.013 0 0" euler="0 0 0.5236">
              <joint name="frog_right_tmt" axis="0 0 -1" ref="-0.5236" springref="-0.5236" range="-0.6981 0"/>
              <inertial pos="0.0192225 0 0" mass="0.003" diaginertia="1.0e-8 6.2204e-8 5.2360e-8"/>
              <geom name="frog_right_web" class="frog_web" contype="4" conaffinity="9" size="0.0165 0.0006 0.0075" pos="0.0165 0 0"/>
              <site name="frog_right_foot_drag" pos="0.0198 0 0"/>
              <site name="frog_right_tmt_flexor_insertion" class="frog_path" pos="0.006 0.002 -0.002"/>
              <site name="frog_right_plantaris_tmt_distal" class="frog_plantaris_via" pos="0.001 -0.00182 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- The plantaris' path, each leg's along its segments' +y side (the side the knee folds
       towards, the ankle's and the tarsometatarsal joint's convex side): from its origin just
       behind the knee, down the shank, over the heel, across the tarsometatarsal joint into the
       plantar aponeurosis. Each straight piece crosses one joint, so each joint's moment arm
       depends on that joint's angle alone. Sites only, no wrapping geoms: a straight piece
       between two sites cannot change sides as a wrap can, and these stay on their side over
       every joint's whole range (hillmt_mj.studies.frog.path gives the measured arms).
       The heel's offset is frog.build_spec's: it sets the ankle's arm in the start pose from
       Frog.ankle_ema; the 4.76 mm here is that of EMA 0.07. The frog's default puts the
       plantaris here; Frog(plantaris_path=False) puts it on its joints and deletes the paths. -->
  <tendon>
    <spatial name="frog_left_plantaris_path" width="0.0004" rgba="0.9 0.85 0.7 1">
      <site site="frog_left_plantaris_knee_proximal"/>
      <site site="frog_left_plantaris_knee_distal"/>
      <site site="frog_left_plantaris_shank"/>
      <site site="frog_left_plantaris_heel"/>
      <site site="frog_left_plantaris_tmt_proximal"/>
      <site site="frog_left_plantaris_tmt_distal"/>
    </spatial>
    <spatial name="frog_right_plantaris_path" width="0.0004" rgba="0.9 0.85 0.7 1">
      <site site="frog_right_plantaris_knee_proximal"/>
      <site site="frog_right_plantaris_knee_distal"/>
      <site site="frog_right_plantaris_shank"/>
      <site site="frog_right_plantaris_heel"/>
      <site site="frog_right_plantaris_tmt_proximal"/>
      <site site="frog_right_plantaris_tmt_distal"/>
    </spatial>
  </tendon>

  <!-- The thighs are jointed to the torso at its surface: the hip is not a contact (MuJoCo
       leaves a child's contact with its parent out only while the parent moves; with the body
       held, the torso is the world's, and the thigh pressed on it at 270 N, measured). -->
  <contact>
    <exclude body1="frog_torso" body2="frog_left_thigh"/>
    <exclude body1="frog_torso" body2="frog_right_thigh"/>
  </contact>
</mujoco>
