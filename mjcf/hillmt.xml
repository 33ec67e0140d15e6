<!--
  Muscle-tendon unit pulling a plate through fluid via a pulley pair.

  Model of Richards, C. T. & Sawicki, G. S. (2012). Elastic recoil can either
  amplify or attenuate muscle-tendon power, depending on inertial vs. fluid
  dynamic loading. J. Theor. Biol. 313, 68-78. Section 2.1, Eqs. 1-11, Fig. 1B.

  Units: SI throughout (m, kg, s, N, rad). Defaults: the paper's Xenopus
  condition, m = 3 g, beta = 0.25 kg/m, EMA = r/R = 0.1.

  What MuJoCo integrates (RK4): the pulley angle, the plate position, and two
  actuator activation states, the CE activation and the CE length change.
  The CE is massless, so its length is an integrator state rather than a body.
  The Hill force-velocity law, the activation law (Eq. 7) and the drag
  (Eq. 2, applied through xfrc_applied) come from the Python control callback
  in hillmt_mj/engine.py, which reads the hillmt_* numerics below. Keep the
  native values (masses, radii, gains) consistent with them, or load through
  hillmt_mj.model.build_model, which writes them from the numerics.
  docs/model.md maps each paper element to what is here.
-->
<mujoco model="hillmt">
  <compiler angle="radian" autolimits="true"/>

  <!-- No gravity (paper, Fig. 1). timestep: see docs/model.md. -->
  <option timestep="0.0001" integrator="RK4" gravity="0 0 0"/>

  <custom>
    <numeric name="hillmt_f_max" data="10"/>          <!-- CE max isometric force F_max (N) -->
    <numeric name="hillmt_v_max" data="0.18"/>        <!-- CE max shortening velocity V_max (m/s) -->
    <numeric name="hillmt_stiffness" data="1250"/>    <!-- SEE stiffness k (N/m) -->
    <numeric name="hillmt_act_a" data="0.0625"/>      <!-- Eq. 7 coefficient a (s) -->
    <numeric name="hillmt_act_b" data="0.625"/>       <!-- Eq. 7 coefficient b (1) -->
    <numeric name="hillmt_in_lever" data="0.005"/>    <!-- in-lever radius r (m) -->
    <numeric name="hillmt_out_lever" data="0.05"/>    <!-- out-lever radius R (m); EMA = r/R -->
    <numeric name="hillmt_mass" data="0.003"/>        <!-- plate virtual mass m (kg) -->
    <numeric name="hillmt_beta" data="0.25"/>         <!-- drag multiplier beta (kg/m) -->
  </custom>

  <default>
    <default class="hillmt_">
      <geom contype="0" conaffinity="0" group="2"/>
      <general ctrllimited="false" actlimited="false"/>
      <default class="hillmt_state">
        <!-- An integrator state that applies no force: d(act)/dt = ctrl. -->
        <general dyntype="integrator" gaintype="fixed" gainprm="0" biastype="none"/>
      </default>
      <default class="hillmt_wheel">
        <geom type="cylinder" rgba="0.6 0.6 0.65 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="hillmt_muscle_tendon" childclass="hillmt_">
      <!-- Both wheels are geoms of one body: rigidly coupled by construction. -->
      <body name="hillmt_pulley">
        <joint name="hillmt_pulley_hinge" type="hinge" axis="0 0 1"/>
        <!-- Carries 1/2 of m as inertia (m/2) R^2 (kg m^2); docs/model.md says why. -->
        <inertial pos="0 0 0" mass="0.0015" diaginertia="3.75e-06 3.75e-06 3.75e-06"/>
        <geom name="hillmt_wheel_in" class="hillmt_wheel" size="0.005 0.002" pos="0 0 0.002"/>   <!-- r (m) -->
        <geom name="hillmt_wheel_out" class="hillmt_wheel" size="0.05 0.001" pos="0 0 -0.001"/>  <!-- R (m) -->
      </body>
      <!-- The plate slides tangent to the out-lever wheel: x = R theta. -->
      <body name="hillmt_plate" pos="0 -0.05 0">
        <joint name="hillmt_plate_slide" type="slide" axis="1 0 0"/>
        <!-- Carries the other 1/2 of m (kg). Its area is notional: beta sets the drag. -->
        <geom name="hillmt_plate_geom" type="box" size="0.011 0.001 0.011" mass="0.0015" rgba="0.2 0.5 0.8 1"/>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- Plate position (m) = R (m) * pulley angle (rad). As stiff as MuJoCo
         allows: timeconst 2*timestep (s), impedance 0.9999. -->
    <joint name="hillmt_belt" joint1="hillmt_plate_slide" joint2="hillmt_pulley_hinge"
           polycoef="0 0.05 0 0 0" solref="0.0002 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
  </equality>

  <tendon>
    <!-- MT length change (m) = -r (m) * pulley angle (rad): shortening turns the pulley. -->
    <fixed name="hillmt_mt">
      <joint joint="hillmt_pulley_hinge" coef="-0.005"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- Neural excitation u(t) (1): an input, held over each step by the driver. -->
    <general name="hillmt_excitation" class="hillmt_" tendon="hillmt_mt" gainprm="0" ctrlrange="0 1" ctrllimited="true"/>
    <!-- CE activation act (1); its rate d(act)/dt (1/s) is set by the callback (Eq. 7). -->
    <general name="hillmt_activation" class="hillmt_state" tendon="hillmt_mt"/>
    <!-- CE length change l_ce (m), rate (m/s) set by the callback (Eq. 8).
         The SEE in series: force (N) = k l_ce - k L_mt = -k * stretch, with
         k = 1250 N/m; forcerange makes it tension-only (Eq. 10). -->
    <general name="hillmt_ce" class="hillmt_" tendon="hillmt_mt" dyntype="integrator"
             gaintype="fixed" gainprm="1250" biastype="affine" biasprm="0 -1250 0"
             forcelimited="true" forcerange="-inf 0"/>
  </actuator>
</mujoco>
