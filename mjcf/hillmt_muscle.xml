<!--
  The muscle-tendon unit alone: excitation input, activation, contractile
  element (CE) and series elastic element (SEE) of Richards & Sawicki (2012),
  Eqs. 5-10. It holds no body and no joint: its one actuator acts on the
  fixed tendon hillmt_mt, which whoever attaches the unit supplies.
  hillmt_mj.attach(spec, prefix=..., joint=NAME, moment_arm_m=r) spans the
  host's joint NAME with it (length change -r q, m); mjcf/hillmt.xml, the
  paper's pulley-and-plate unit, includes this file and spans its pulley.

  Units: SI throughout (m, kg, s, N). The Hill law (Eq. 8) and the activation
  law (Eq. 7) come from the Controller (hillmt_mj/control/), which reads the
  hillmt_* numerics below, and so do the optional CE force-length law and
  shortening deactivation (hillmt_mj/physics/muscle.py).

  The unit is one actuator, hillmt_mtu, as a MuJoCo muscle is: its ctrl is
  the excitation, its actuator_force the MT force (N, negative: tension), and
  its three states (actdim="3", dyntype="user") sit in act from its
  actuator_actadr on: the CE activation, the CE length change and the CE
  work of shortening deactivation. Their rates reach MuJoCo only through the
  Controller's mjcb_act_dyn and the MT force only through its mjcb_act_bias,
  both copied from the unit's four words of mjData.userdata (from dynprm[0]
  on: the three rates, then the force), which the Controller's mjcb_control
  writes. With no Controller installed the states hold still and the unit
  applies no force: the saved model loads and steps in plain MuJoCo, and
  the unit is then inert (no force on the host, whatever its pose).
-->
<mujoco model="hillmt_muscle">
  <custom>
    <numeric name="hillmt_f_max" data="10"/>          <!-- CE max isometric force F_max (N) -->
    <numeric name="hillmt_v_max" data="0.18"/>        <!-- CE max shortening velocity V_max (m/s) -->
    <numeric name="hillmt_stiffness" data="1250"/>    <!-- SEE stiffness k (N/m) -->
    <numeric name="hillmt_act_a" data="0.0625"/>      <!-- Eq. 7 coefficient a (s) -->
    <numeric name="hillmt_act_b" data="0.625"/>       <!-- Eq. 7 coefficient b (1) -->
    <!-- Extensions beyond the paper, off by default (docs/model.md, "Extensions").
         Switches are 0 (off) or 1 (on). -->
    <numeric name="hillmt_force_length" data="0"/>    <!-- Thelen (2003) f_L on the CE force (0/1) -->
    <numeric name="hillmt_optimal_length" data="0.02"/>  <!-- CE optimal length L_opt (m) -->
    <numeric name="hillmt_fl_shape" data="0.45"/>     <!-- f_L shape factor gamma (1) -->
    <numeric name="hillmt_start_length_ratio" data="1"/>  <!-- CE rest length over L_opt, lambda0 (1) -->
    <numeric name="hillmt_shortening_deactivation" data="0"/>  <!-- work-dependent deactivation (0/1) -->
    <numeric name="hillmt_deactivation_coefficient" data="1"/>  <!-- c of D = c W / (F_max L_opt) (1) -->
  </custom>

  <!-- The unit's four words of mjData.userdata (hillmt_mj.attach gives each unit its own). -->
  <size nuserdata="4"/>

  <actuator>
    <!-- The muscle-tendon unit. ctrl: the neural excitation u(t) (1), held over
         each step by the driver. act: activation (1), CE length change l_ce (m),
         CE work while shortening W (J). dynprm[0]: the unit's first word in
         mjData.userdata. No gain; the user bias is the MT force (N), tension-only
         through forcerange: the SEE in series, -k * stretch (Eq. 10, k = 1250 N/m
         here, the hillmt_stiffness numeric). The force's lower bound, 1e10 N, is
         never reached; it is finite because MuJoCo saves -inf as 0, and would then
         refuse the saved model. -->
    <general name="hillmt_mtu" tendon="hillmt_mt" dyntype="user" actdim="3" dynprm="0"
             gaintype="fixed" gainprm="0" biastype="user" actlimited="false"
             ctrlrange="0 1" ctrllimited="true" forcelimited="true" forcerange="-1e10 0"/>
  </actuator>

  <sensor>
    <!-- The time at the start of each step (s): MuJoCo computes sensors once per
         step, before the first control call, so an excitation schedule read
         against it is held over the step, as ctrl set before mj_step is. -->
    <clock name="hillmt_clock"/>
  </sensor>
</mujoco>
