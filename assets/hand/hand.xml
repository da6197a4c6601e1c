<!--
  ToolGrasp right hand: a human-sized (190 mm) anthropomorphic hand on a 6-DoF mocap mount.

  Frames: the wrist body `rh_wrist` is the origin of the wrist frame used throughout ToolGrasp:
    x radial (toward the thumb), y distal (toward the fingertips), z palmar (out of the palm).
  Units: metres, radians inside the compiled model (angles below are in degrees).
  Dimensions: see README.md beside this file.
-->
<mujoco model="toolgrasp_right_hand">
  <compiler angle="degree" autolimits="true"/>

  <!-- implicitfast integrates joint damping implicitly (stiff position servos on light links);
       4 ms is stable for fingertip contacts (the suite's grasps and noisy-control runs raise
       no warning); elliptic cones with impratio 10 limit grasp slip. -->
  <option timestep="0.004" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="rh_hand">
      <geom density="1100" solref="0.004 1" solimp="0.95 0.99 0.001"/>
      <joint damping="0.06" armature="0.001" frictionloss="0.001"/>
      <position kp="3" inheritrange="1"/>
      <site group="4" rgba="0.9 0.2 0.2 1"/>

      <default class="rh_visual">
        <geom group="2" contype="0" conaffinity="0" density="0" rgba="0.86 0.72 0.62 1"/>
      </default>
      <default class="rh_collision">
        <!-- hand geoms (contype 1) touch tools and the world (contype 2), never each other -->
        <geom group="3" contype="1" conaffinity="2" condim="3" friction="0.8 0.01 0.0001"
              rgba="0.4 0.5 0.9 0.5"/>
        <default class="rh_pad">
          <geom condim="4" friction="1.0 0.01 0.0001" rgba="0.2 0.8 0.4 0.5"/>
        </default>
      </default>

      <default class="rh_abd">
        <joint axis="0 0 -1" range="-20 20"/>
        <position kp="2" forcerange="-0.4 0.4"/>
      </default>
      <default class="rh_mcp">
        <joint axis="1 0 0" range="-30 90"/>
        <position kp="4" forcerange="-1.0 1.0"/>
      </default>
      <default class="rh_pip">
        <joint axis="1 0 0" range="0 100"/>
        <position kp="2.5" forcerange="-0.6 0.6"/>
      </default>
      <default class="rh_dip">
        <joint axis="1 0 0" range="0 85"/>
        <position kp="1.2" forcerange="-0.3 0.3"/>
      </default>

      <default class="rh_thumb_cmc_abd">
        <joint axis="-0.1118 -0.6541 -0.7481" range="-40 65"/>
        <position kp="5" forcerange="-1.2 1.2"/>
      </default>
      <default class="rh_thumb_cmc_flex">
        <joint axis="1 0 0" range="-20 30"/>
        <position kp="5" forcerange="-1.2 1.2"/>
      </default>
      <default class="rh_thumb_mcp_abd">
        <joint axis="0 0 -1" range="-15 15"/>
        <position kp="2" forcerange="-0.4 0.4"/>
      </default>
      <default class="rh_thumb_mcp">
        <joint axis="1 0 0" range="-10 55"/>
        <position kp="3" forcerange="-0.8 0.8"/>
      </default>
      <default class="rh_thumb_ip">
        <joint axis="1 0 0" range="-15 80"/>
        <position kp="1.5" forcerange="-0.4 0.4"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- The mount: a mocap body. Setting data.mocap_pos / data.mocap_quat moves the wrist
         kinematically (6 DoF, infinitely stiff); the fingers are its children. -->
    <body name="rh_wrist" mocap="true" childclass="rh_hand" pos="0 0 0.3" xyaxes="0 1 0 1 0 0">
      <!-- palm: metacarpal block, thenar and hypothenar pads; grasp centre on the palmar face -->
      <geom name="rh_palm_visual" class="rh_visual" type="box" size="0.036 0.040 0.011" pos="-0.004 0.045 0"/>
      <geom name="rh_thenar_visual" class="rh_visual" type="capsule" size="0.011"
            fromto="0.010 0.010 0.002 0.022 0.030 0.006"/>
      <geom name="rh_hypothenar_visual" class="rh_visual" type="capsule" size="0.010"
            fromto="-0.030 0.016 0.004 -0.030 0.060 0.005"/>
      <geom name="rh_palm_collision" class="rh_collision" type="box" size="0.036 0.040 0.011"
            pos="-0.004 0.045 0"/>
      <geom name="rh_thenar_collision" class="rh_collision" type="capsule" size="0.011"
            fromto="0.010 0.010 0.002 0.022 0.030 0.006"/>
      <geom name="rh_hypothenar_collision" class="rh_collision" type="capsule" size="0.010"
            fromto="-0.030 0.016 0.004 -0.030 0.060 0.005"/>
      <site name="rh_grasp_site" pos="-0.004 0.060 0.016" size="0.004"/>
      <site name="rh_palm_touch" type="box" size="0.037 0.041 0.006" pos="-0.004 0.045 0.012"
            rgba="0.9 0.2 0.2 0.2"/>

      <!-- thumb: CMC 2 DoF, MCP 2 DoF, IP; frame y along the metacarpal, z toward the pad -->
      <body name="rh_thumb_metacarpal" pos="0.020 0.022 0.010" xyaxes="-0.5233 -0.3148 0.7919 0.5571 0.5769 0.5974" gravcomp="1">
        <joint name="rh_thumb_cmc_abd" class="rh_thumb_cmc_abd"/>
        <joint name="rh_thumb_cmc_flex" class="rh_thumb_cmc_flex"/>
        <geom name="rh_thumb_metacarpal_visual" class="rh_visual" type="capsule" size="0.0105" fromto="0 0.012 0 0 0.048 0"/>
        <geom name="rh_thumb_metacarpal_collision" class="rh_collision" type="capsule" size="0.0105" fromto="0 0.012 0 0 0.048 0"/>
        <body name="rh_thumb_proximal" pos="0 0.048 0">
          <joint name="rh_thumb_mcp_abd" class="rh_thumb_mcp_abd"/>
          <joint name="rh_thumb_mcp" class="rh_thumb_mcp"/>
          <geom name="rh_thumb_proximal_visual" class="rh_visual" type="capsule" size="0.0095" fromto="0 0 0 0 0.037 0"/>
          <geom name="rh_thumb_proximal_collision" class="rh_collision" type="capsule" size="0.0095" fromto="0 0 0 0 0.037 0"/>
          <body name="rh_thumb_distal" pos="0 0.037 0">
            <joint name="rh_thumb_ip" class="rh_thumb_ip"/>
            <geom name="rh_thumb_distal_visual" class="rh_visual" type="capsule" size="0.0088" fromto="0 0 0 0 0.0212 0"/>
            <geom name="rh_thumb_distal_collision" class="rh_pad" type="capsule" size="0.0088" fromto="0 0 0 0 0.0212 0"/>
            <site name="rh_thumb_tip" pos="0 0.0212 0.0044"/>
            <site name="rh_thumb_touch" type="capsule" size="0.0098" fromto="0 0 0 0 0.0212 0" rgba="0.9 0.2 0.2 0.2"/>
          </body>
        </body>
      </body>

      <!-- index -->
      <body name="rh_index_proximal" pos="0.017 0.083 0.006" gravcomp="1">
        <joint name="rh_index_abd" class="rh_abd"/>
        <joint name="rh_index_mcp" class="rh_mcp"/>
        <geom name="rh_index_proximal_visual" class="rh_visual" type="capsule" size="0.0085" fromto="0 0 0 0 0.050 0"/>
        <geom name="rh_index_proximal_collision" class="rh_collision" type="capsule" size="0.0085" fromto="0 0 0 0 0.050 0"/>
        <body name="rh_index_middle" pos="0 0.050 0">
          <joint name="rh_index_pip" class="rh_pip"/>
          <geom name="rh_index_middle_visual" class="rh_visual" type="capsule" size="0.0078" fromto="0 0 0 0 0.027 0"/>
          <geom name="rh_index_middle_collision" class="rh_collision" type="capsule" size="0.0078" fromto="0 0 0 0 0.027 0"/>
          <body name="rh_index_distal" pos="0 0.027 0">
            <joint name="rh_index_dip" class="rh_dip"/>
            <geom name="rh_index_distal_visual" class="rh_visual" type="capsule" size="0.0070" fromto="0 0 0 0 0.0110 0"/>
            <geom name="rh_index_distal_collision" class="rh_pad" type="capsule" size="0.0070" fromto="0 0 0 0 0.0110 0"/>
            <site name="rh_index_tip" pos="0 0.0110 0.0035"/>
            <site name="rh_index_touch" type="capsule" size="0.0080" fromto="0 0 0 0 0.0110 0" rgba="0.9 0.2 0.2 0.2"/>
          </body>
        </body>
      </body>

      <!-- middle -->
      <body name="rh_middle_proximal" pos="0 0.082 0" gravcomp="1">
        <joint name="rh_middle_abd" class="rh_abd"/>
        <joint name="rh_middle_mcp" class="rh_mcp"/>
        <geom name="rh_middle_proximal_visual" class="rh_visual" type="capsule" size="0.0088" fromto="0 0 0 0 0.053 0"/>
        <geom name="rh_middle_proximal_collision" class="rh_collision" type="capsule" size="0.0088" fromto="0 0 0 0 0.053 0"/>
        <body name="rh_middle_middle" pos="0 0.053 0">
          <joint name="rh_middle_pip" class="rh_pip"/>
          <geom name="rh_middle_middle_visual" class="rh_visual" type="capsule" size="0.0080" fromto="0 0 0 0 0.032 0"/>
          <geom name="rh_middle_middle_collision" class="rh_collision" type="capsule" size="0.0080" fromto="0 0 0 0 0.032 0"/>
          <body name="rh_middle_distal" pos="0 0.032 0">
            <joint name="rh_middle_dip" class="rh_dip"/>
            <geom name="rh_middle_distal_visual" class="rh_visual" type="capsule" size="0.0072" fromto="0 0 0 0 0.0138 0"/>
            <geom name="rh_middle_distal_collision" class="rh_pad" type="capsule" size="0.0072" fromto="0 0 0 0 0.0138 0"/>
            <site name="rh_middle_tip" pos="0 0.0138 0.0036"/>
            <site name="rh_middle_touch" type="capsule" size="0.0082" fromto="0 0 0 0 0.0138 0" rgba="0.9 0.2 0.2 0.2"/>
          </body>
        </body>
      </body>

      <!-- ring -->
      <body name="rh_ring_proximal" pos="-0.016 0.079 0.001" gravcomp="1">
        <joint name="rh_ring_abd" class="rh_abd" axis="0 0 1"/>
        <joint name="rh_ring_mcp" class="rh_mcp"/>
        <geom name="rh_ring_proximal_visual" class="rh_visual" type="capsule" size="0.0082" fromto="0 0 0 0 0.049 0"/>
        <geom name="rh_ring_proximal_collision" class="rh_collision" type="capsule" size="0.0082" fromto="0 0 0 0 0.049 0"/>
        <body name="rh_ring_middle" pos="0 0.049 0">
          <joint name="rh_ring_pip" class="rh_pip"/>
          <geom name="rh_ring_middle_visual" class="rh_visual" type="capsule" size="0.0075" fromto="0 0 0 0 0.031 0"/>
          <geom name="rh_ring_middle_collision" class="rh_collision" type="capsule" size="0.0075" fromto="0 0 0 0 0.031 0"/>
          <body name="rh_ring_distal" pos="0 0.031 0">
            <joint name="rh_ring_dip" class="rh_dip"/>
            <geom name="rh_ring_distal_visual" class="rh_visual" type="capsule" size="0.0068" fromto="0 0 0 0 0.0132 0"/>
            <geom name="rh_ring_distal_collision" class="rh_pad" type="capsule" size="0.0068" fromto="0 0 0 0 0.0132 0"/>
            <site name="rh_ring_tip" pos="0 0.0132 0.0034"/>
            <site name="rh_ring_touch" type="capsule" size="0.0078" fromto="0 0 0 0 0.0132 0" rgba="0.9 0.2 0.2 0.2"/>
          </body>
        </body>
      </body>

      <!-- little -->
      <body name="rh_little_proximal" pos="-0.026 0.069 0.006" gravcomp="1">
        <joint name="rh_little_abd" class="rh_abd" axis="0 0 1"/>
        <joint name="rh_little_mcp" class="rh_mcp"/>
        <geom name="rh_little_proximal_visual" class="rh_visual" type="capsule" size="0.0072" fromto="0 0 0 0 0.039 0"/>
        <geom name="rh_little_proximal_collision" class="rh_collision" type="capsule" size="0.0072" fromto="0 0 0 0 0.039 0"/>
        <body name="rh_little_middle" pos="0 0.039 0">
          <joint name="rh_little_pip" class="rh_pip"/>
          <geom name="rh_little_middle_visual" class="rh_visual" type="capsule" size="0.0066" fromto="0 0 0 0 0.022 0"/>
          <geom name="rh_little_middle_collision" class="rh_collision" type="capsule" size="0.0066" fromto="0 0 0 0 0.022 0"/>
          <body name="rh_little_distal" pos="0 0.022 0">
            <joint name="rh_little_dip" class="rh_dip"/>
            <geom name="rh_little_distal_visual" class="rh_visual" type="capsule" size="0.0060" fromto="0 0 0 0 0.0120 0"/>
            <geom name="rh_little_distal_collision" class="rh_pad" type="capsule" size="0.0060" fromto="0 0 0 0 0.0120 0"/>
            <site name="rh_little_tip" pos="0 0.0120 0.0030"/>
            <site name="rh_little_touch" type="capsule" size="0.0070" fromto="0 0 0 0 0.0120 0" rgba="0.9 0.2 0.2 0.2"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="rh_A_thumb_cmc_abd" joint="rh_thumb_cmc_abd" class="rh_thumb_cmc_abd"/>
    <position name="rh_A_thumb_cmc_flex" joint="rh_thumb_cmc_flex" class="rh_thumb_cmc_flex"/>
    <position name="rh_A_thumb_mcp_abd" joint="rh_thumb_mcp_abd" class="rh_thumb_mcp_abd"/>
    <position name="rh_A_thumb_mcp" joint="rh_thumb_mcp" class="rh_thumb_mcp"/>
    <position name="rh_A_thumb_ip" joint="rh_thumb_ip" class="rh_thumb_ip"/>
    <position name="rh_A_index_abd" joint="rh_index_abd" class="rh_abd"/>
    <position name="rh_A_index_mcp" joint="rh_index_mcp" class="rh_mcp"/>
    <position name="rh_A_index_pip" joint="rh_index_pip" class="rh_pip"/>
    <position name="rh_A_index_dip" joint="rh_index_dip" class="rh_dip"/>
    <position name="rh_A_middle_abd" joint="rh_middle_abd" class="rh_abd"/>
    <position name="rh_A_middle_mcp" joint="rh_middle_mcp" class="rh_mcp"/>
    <position name="rh_A_middle_pip" joint="rh_middle_pip" class="rh_pip"/>
    <position name="rh_A_middle_dip" joint="rh_middle_dip" class="rh_dip"/>
    <position name="rh_A_ring_abd" joint="rh_ring_abd" class="rh_abd"/>
    <position name="rh_A_ring_mcp" joint="rh_ring_mcp" class="rh_mcp"/>
    <position name="rh_A_ring_pip" joint="rh_ring_pip" class="rh_pip"/>
    <position name="rh_A_ring_dip" joint="rh_ring_dip" class="rh_dip"/>
    <position name="rh_A_little_abd" joint="rh_little_abd" class="rh_abd"/>
    <position name="rh_A_little_mcp" joint="rh_little_mcp" class="rh_mcp"/>
    <position name="rh_A_little_pip" joint="rh_little_pip" class="rh_pip"/>
    <position name="rh_A_little_dip" joint="rh_little_dip" class="rh_dip"/>
  </actuator>

  <sensor>
    <touch name="rh_touch_thumb" site="rh_thumb_touch"/>
    <touch name="rh_touch_index" site="rh_index_touch"/>
    <touch name="rh_touch_middle" site="rh_middle_touch"/>
    <touch name="rh_touch_ring" site="rh_ring_touch"/>
    <touch name="rh_touch_little" site="rh_little_touch"/>
    <touch name="rh_touch_palm" site="rh_palm_touch"/>
  </sensor>
</mujoco>
