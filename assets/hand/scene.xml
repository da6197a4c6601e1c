<!-- The ToolGrasp hand over a floor, with a light and a test cylinder held near the palm. -->
<mujoco model="toolgrasp_hand_scene">
  <include file="hand.xml"/>

  <statistic center="0.05 0 0.25" extent="0.3"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" contype="2" conaffinity="3"/>
    <!-- test object: a 15 mm radius handle under the palm's grasp site (wrist frame z points down) -->
    <body name="test_cylinder" pos="0.052 0.004 0.272" euler="90 0 0">
      <freejoint/>
      <geom type="cylinder" size="0.015 0.06" density="700" contype="2" conaffinity="3" condim="4"
            friction="1 0.01 0.0001" rgba="0.8 0.5 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
