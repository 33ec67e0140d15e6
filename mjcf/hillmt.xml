<!--
  Muscle-tendon unit pulling a plate through fluid via a pulley pair.

  Model of Richards, C. T. & Sawicki, G. S. (2012). Elastic recoil can either
  amplify or attenuate muscle-tendon power, depending on inertial vs. fluid
  dynamic loading. J. Theor. Biol. 313, 68-78. Section 2.1, Eqs. 1-11, Fig. 1B.

  Units: SI throughout (m, kg, s, N, rad). Defaults: the paper's Xenopus
  condition, m = 3 g, beta = 0.25 kg/m, EMA = r/R = 0.1.

  This file is the paper's load: a pulley pair (EMA = r/R) and a plate of
  virtual mass m in a fluid (drag beta v^2). The muscle-tendon unit itself,
  mjcf/hillmt_muscle.xml, is included and spans the pulley through the fixed
  tendon hillmt_mt.

  What MuJoCo integrates (RK4): the pulley angle, the plate position, and
  the unit actuator's three states (dyntype="user"): the CE activation, the CE length
  change and the CE work of shortening deactivation (0 while that is off).
  The CE is massless, so its length is an actuator state rather than a body.
  The Hill force-velocity law, the activation law (Eq. 7), the SEE's force
  (Eq. 10) and the drag (Eq. 2, applied through xfrc_applied at
  hillmt_plate_site) come from the Controller (hillmt_mj/control/callback.py,
  hillmt_mj.Controller), which reads the hillmt_* numerics; without it the
  unit is inert. Keep the native values (masses, radii, gains) consistent
  with them, or build through hillmt_mj.attach or
  hillmt_mj.model.pulley.build_model, which write them.
  docs/model.md maps each paper element to what is here.
-->
<mujoco model="hillmt">
  <!-- The muscle-tendon unit: numerics, its one actuator hillmt_mtu on hillmt_mt. -->
  <include file="hillmt_muscle.xml"/>

  <compiler angle="radian" autolimits="true"/>

  <!-- No gravity (paper, Fig. 1). timestep: see docs/model.md. -->
  <option timestep="0.0001" integrator="RK4" gravity="0 0 0"/>

  <custom>
    <numeric name="hillmt_in_lever" data="0.005"/>    <!-- in-lever radius r (m) -->
    <numeric name="hillmt_out_lever" data="0.05"/>    <!-- out-lever radius R (m); EMA = r/R -->
    <numeric name="hillmt_mass" data="0.003"/>        <!-- plate (virtual) mass m (kg), without the added mass below -->
    <!-- Quadratic drag F = -beta |v| v (N) on the plate's site, beta in kg/m:
         the form hillmt_mj.add_drag writes, "hillmt_drag:" + site name. -->
    <numeric name="hillmt_drag:hillmt_plate_site" data="0.25"/>
    <!-- Load extensions, off here (docs/model.md, "Extensions of the load").
         Dynamic EMA: 1 turns the in-lever into a crank, a spatial tendon from
         an origin at D on the frame to an insertion at radius r on the pulley;
         then R = h(phi0) / EMA and the tendon's length is absolute. -->
    <numeric name="hillmt_dynamic_ema" data="0"/>               <!-- 0 off, 1 on -->
    <numeric name="hillmt_origin_distance" data="0.015"/>       <!-- MT origin's distance D from the axis (m) -->
    <numeric name="hillmt_insertion_angle" data="2.45"/>        <!-- phi0, origin to insertion at rest (rad) -->
    <numeric name="hillmt_mt_rest_length" data="0"/>            <!-- MT tendon length at rest (m): 0 fixed, L(phi0) crank -->
    <!-- Added mass of the foot: virtual mass = m + C_a rho V_foot (kg). -->
    <numeric name="hillmt_added_mass_coefficient" data="1"/>    <!-- C_a (1) -->
    <numeric name="hillmt_fluid_density" data="1000"/>          <!-- rho (kg/m^3), water -->
    <numeric name="hillmt_foot_volume" data="0"/>               <!-- V_foot (m^3); 0 = no added mass -->
  </custom>

  <default>
    <default class="hillmt_">
      <geom contype="0" conaffinity="0" group="2"/>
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
        <!-- Carries 1/2 of the virtual mass as inertia (m/2) R^2 (kg m^2); docs/model.md says why. -->
        <inertial pos="0 0 0" mass="0.0015" diaginertia="3.75e-06 3.75e-06 3.75e-06"/>
        <geom name="hillmt_wheel_in" class="hillmt_wheel" size="0.005 0.002" pos="0 0 0.002"/>   <!-- r (m) -->
        <geom name="hillmt_wheel_out" class="hillmt_wheel" size="0.05 0.001" pos="0 0 -0.001"/>  <!-- R (m) -->
      </body>
      <!-- The plate slides tangent to the out-lever wheel: x = R theta. -->
      <body name="hillmt_plate" pos="0 -0.05 0">
        <joint name="hillmt_plate_slide" type="slide" axis="1 0 0"/>
        <!-- Carries the other 1/2 of m (kg). Its area is notional: beta sets the drag. -->
        <geom name="hillmt_plate_geom" type="box" size="0.011 0.001 0.011" mass="0.0015" rgba="0.2 0.5 0.8 1"/>
        <!-- Where the fluid acts: the plate's centre. -->
        <site name="hillmt_plate_site" size="0.002"/>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- Plate position (m) = R (m) * pulley angle (rad). As stiff as MuJoCo
         allows: a time constant of 1 ns (s), which MuJoCo's refsafe raises to
         2 timesteps of whatever model this is compiled into; impedance 0.9999. -->
    <joint name="hillmt_belt" joint1="hillmt_plate_slide" joint2="hillmt_pulley_hinge"
           polycoef="0 0.05 0 0 0" solref="1e-9 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
  </equality>

  <tendon>
    <!-- MT length change (m) = -r (m) * pulley angle (rad): shortening turns the pulley. -->
    <fixed name="hillmt_mt">
      <joint joint="hillmt_pulley_hinge" coef="-0.005"/>
    </fixed>
  </tendon>

</mujoco>
