<!--
  The muscle-tendon unit alone: excitation input, activation, contractile
  element (CE) and series elastic element (SEE) of Richards & Sawicki (2012),
  Eqs. 5-10. It holds no body and no joint: its three actuators act on the
  fixed tendon hillmt_mt, which whoever attaches the unit supplies.
  hillmt_mj.attach(spec, prefix=..., joint=NAME, moment_arm_m=r) spans the
  host's joint NAME with it (length change -r q, m); mjcf/hillmt.xml, the
  paper's pulley-and-plate unit, includes this file and spans its pulley.

  Units: SI throughout (m, kg, s, N). The Hill law (Eq. 8) and the activation
  law (Eq. 7) come from the Controller (hillmt_mj/control/), which reads the
  hillmt_* numerics below, and so do the optional CE force-length law and
  shortening deactivation (hillmt_mj/physics/muscle.py).

  The three states are dyntype="user": their rates reach MuJoCo only through
  the Controller's mjcb_act_dyn (d(act)/dt = ctrl, exactly what "integrator"
  would do), and the SEE's force only through its mjcb_act_bias. With no
  Controller installed the states hold still, so a rate left in ctrl by an
  earlier Controller is never integrated, and the SEE applies no force: the
  saved model loads and steps in plain MuJoCo, and the unit is then inert
  (no force on the host, whatever its pose).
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

  <default>
    <default class="hillmt_muscle">
      <general ctrllimited="false" actlimited="false"/>
      <default class="hillmt_state">
        <!-- A state that applies no force: d(act)/dt = ctrl, under the Controller only. -->
        <general dyntype="user" gaintype="fixed" gainprm="0" biastype="none"/>
      </default>
    </default>
  </default>

  <actuator>
    <!-- Neural excitation u(t) (1): an input, held over each step by the driver. -->
    <general name="hillmt_excitation" class="hillmt_muscle" tendon="hillmt_mt" gainprm="0" ctrlrange="0 1" ctrllimited="true"/>
    <!-- CE activation act (1); its rate d(act)/dt (1/s) is set by the callback (Eq. 7). -->
    <general name="hillmt_activation" class="hillmt_state" tendon="hillmt_mt"/>
    <!-- CE length change l_ce (m), rate (m/s) set by the callback (Eq. 8).
         The SEE in series: force (N) = k l_ce + k rest - k L_mt = -k * stretch,
         with k = 1250 N/m; forcerange makes it tension-only (Eq. 10). Its lower
         bound, 1e10 N, is never reached; it is finite because MuJoCo saves
         -inf as 0, and would then refuse the saved model.
         The force is a user bias, biasprm = [k rest, -k, 0, k], that the
         Controller's mjcb_act_bias computes (hillmt_mj/control/see.py), with
         no gain: with no Controller installed MuJoCo's user bias is 0, so the
         SEE does not pull and the unit is inert. -->
    <general name="hillmt_ce" class="hillmt_muscle" tendon="hillmt_mt" dyntype="user"
             gaintype="fixed" gainprm="0" biastype="user" biasprm="0 -1250 0 1250"
             forcelimited="true" forcerange="-1e10 0"/>
    <!-- CE work done while shortening W (J), the state of shortening deactivation;
         its rate F max(v_CE, 0) (W) is set by the callback, 0 while that is off. -->
    <general name="hillmt_ce_work" class="hillmt_state" tendon="hillmt_mt"/>
  </actuator>

  <sensor>
    <!-- The time at the start of each step (s): MuJoCo computes sensors once per
         step, before the first control call, so an excitation schedule read
         against it is held over the step, as ctrl set before mj_step is. -->
    <clock name="hillmt_clock"/>
  </sensor>
</mujoco>
