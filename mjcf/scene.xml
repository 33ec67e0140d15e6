<!-- Scene for the muscle-tendon model of Richards & Sawicki (2012): lights,
     camera and floor around mjcf/hillmt.xml, and the muscle-tendon unit drawn.
     Units: SI (m).

     The unit in mjcf/hillmt.xml is a fixed tendon on the pulley's hinge, which
     MuJoCo does not draw. Here it is drawn as two geoms of the world body: the
     CE (red) and the tendon (ivory) running onto the top of the in-lever wheel
     (radius r = 5 mm), the line along which it pulls. They belong to the
     static world (no mass, contype = conaffinity = 0), so the physics is the
     model file's; the drawing does not follow the unit's shortening. -->
<mujoco model="hillmt scene">
  <include file="hillmt.xml"/>

  <statistic center="0 -0.02 0" extent="0.15"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="90" elevation="-60"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true" diffuse="0.4 0.4 0.4"/>
    <!-- The CE (m): 4.5 cm of muscle, then 4.5 cm of tendon to the tangent point (0, r). -->
    <geom name="hillmt_scene_ce" type="capsule" fromto="-0.09 0.005 0.002 -0.045 0.005 0.002" size="0.003"
          rgba="0.8 0.15 0.15 1" contype="0" conaffinity="0" group="1"/>
    <geom name="hillmt_scene_tendon" type="capsule" fromto="-0.045 0.005 0.002 0 0.005 0.002" size="0.0007"
          rgba="0.95 0.93 0.8 1" contype="0" conaffinity="0" group="1"/>
    <camera name="hillmt_overview" pos="-0.02 -0.17 0.2" xyaxes="1 0 0 0 0.83 0.55"/>
    <geom name="floor" pos="0 0 -0.02" size="0 0 0.05" type="plane" material="groundplane" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
