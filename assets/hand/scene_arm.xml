<mujoco model="dyngrasp_scene">
  <!-- The scene as simulated: hand (hand.xml), the arm added by dyngrasp.sim.arm.add_arm, table, lights and cameras, exported from dyngrasp.sim.scene.build_scene. Generated: do not edit; regenerate with `python -m dyngrasp.sim.scene`. -->
  <compiler angle="radian"/>

  <option impratio="10" integrator="implicitfast" cone="elliptic"/>

  <statistic extent="1" center="0 0 0.1"/>

  <default>
    <default class="hand">
      <joint armature="2e-05" damping="0.005" axis="0 1 0" limited="true"/>
      <geom contype="2" priority="1" density="1100"/>
      <site group="4" rgba="1 0 0 1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" material="shell"/>
      </default>
      <default class="nail_visual">
        <geom contype="0" conaffinity="0" group="2" density="0" material="nail"/>
      </default>
      <default class="collision">
        <geom group="3" friction="0.8" solref="0.004" solimp="0.95 0.99"/>
      </default>
      <default class="phalanx">
        <geom condim="4" group="3" solref="0.004" solimp="0.95 0.99"/>
      </default>
      <default class="pad">
        <geom condim="4" group="3" friction="1.2 0.01" solref="0.004" solimp="0.95 0.99"/>
      </default>
      <default class="nail">
        <geom group="3" friction="0.3" solref="0.004" solimp="0.95 0.99" density="2700"/>
      </default>
      <default class="mcp">
        <joint stiffness="0.0387" range="0 1.7"/>
      </default>
      <default class="pip">
        <joint stiffness="0.0312" range="0 1.9"/>
      </default>
      <default class="dip">
        <joint stiffness="0.0222" range="0 1.6"/>
      </default>
      <default class="thumb_aa">
        <joint range="0 1.9" damping="0.05" axis="-1 0 0"/>
      </default>
      <default class="thumb_cmc">
        <joint stiffness="0.04" range="-0.2 1"/>
      </default>
      <default class="thumb_mcp">
        <joint stiffness="0.04" range="0 1"/>
      </default>
      <default class="thumb_ip">
        <joint stiffness="0.035" range="0 1.2"/>
      </default>
    </default>
    <default class="thumb_pair">
      <pair solref="0.004" solimp="0.95 0.99"/>
    </default>
    <default class="flexor">
      <general ctrlrange="0 0.034" forcerange="-10 40" input="pos" biastype="affine" gainprm="20000" biasprm="0 -20000"/>
    </default>
    <default class="thumb_flexor">
      <general ctrlrange="-0.004 0.02" forcerange="-20 80" input="pos" biastype="affine" gainprm="40000" biasprm="0 -40000"/>
    </default>
    <default class="thumb_abductor">
      <general ctrlrange="0 1.9" forcerange="-1.5 1.5" input="pos" biastype="affine" gainprm="6" biasprm="0 -6"/>
    </default>
  </default>

  <asset>
    <texture type="skybox" colorspace="auto" name="sky" builtin="gradient" rgb1="0.75 0.82 0.9" rgb2="0.3 0.35 0.42" width="32" height="192"/>
    <material name="shell" specular="0.3" rgba="0.82 0.82 0.85 1"/>
    <material name="palm" specular="0.2" rgba="0.3 0.3 0.33 1"/>
    <material name="nail" rgba="0.95 0.75 0.2 1"/>
  </asset>

  <worldbody>
    <geom name="table" size="0.4 0.4 0.02" pos="0 0 -0.02" type="box" conaffinity="3" friction="0.5" solref="0.004" solimp="0.95 0.99" rgba="0.55 0.5 0.45 1"/>
    <camera name="overhead" pos="0 0 0.5" fovy="27"/>
    <camera name="side" quat="0.798636 0.464471 0.19239 0.330806" pos="0.45 -0.45 0.35"/>
    <light name="top" pos="0 -0.3 1.2" dir="0 0.242536 -0.970143" diffuse="0.8 0.8 0.8"/>
    <light name="fill" pos="0.6 0.6 0.8" dir="-0.539164 -0.539164 -0.646997" diffuse="0.3 0.3 0.3"/>
    <body name="hand" childclass="hand" pos="-0.32 0 0.25" gravcomp="1">
      <joint name="arm_x" type="slide" ref="-0.32" armature="1" damping="0" axis="1 0 0" limited="false"/>
      <joint name="arm_y" type="slide" armature="1" damping="0" limited="false"/>
      <joint name="arm_z" type="slide" ref="0.25" armature="1" damping="0" axis="0 0 1" limited="false"/>
      <joint name="arm_yaw" armature="0.005" damping="0" axis="0 0 1" limited="false"/>
      <joint name="arm_pitch" armature="0.005" damping="0" limited="false"/>
      <joint name="arm_roll" armature="0.005" damping="0" axis="1 0 0" limited="false"/>
      <geom class="visual" size="0.048 0.038 0.0125" pos="0 0 0.0125" type="box" material="palm"/>
      <geom name="palm_collision" class="collision" size="0.048 0.038 0.0125" pos="0 0 0.0125" type="box"/>
      <geom class="visual" size="0.026 0.02" pos="-0.068 0 0.0125" quat="0.707105 0 0.707108 0" type="cylinder" material="palm"/>
      <geom name="wrist_collision" class="collision" size="0.026 0.02" pos="-0.068 0 0.0125" quat="0.707105 0 0.707108 0" type="cylinder"/>
      <site name="palm_center" size="0.003"/>
      <site name="grasp_center" size="0.004" pos="0.049 0.019 -0.035" group="3" rgba="0 1 0 1"/>
      <body name="index_base" pos="0.046 0.0285 0.0125" gravcomp="1">
        <body name="index_proximal" gravcomp="1">
          <joint name="index_mcp" class="mcp"/>
          <geom class="visual" size="0.0085 0.02205" pos="0.02205 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <geom name="index_proximal_collision" class="phalanx" size="0.0085 0.02205" pos="0.02205 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <body name="index_middle" pos="0.0441 0 0" gravcomp="1">
            <joint name="index_pip" class="pip"/>
            <geom class="visual" size="0.00799 0.01287" pos="0.01287 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <geom name="index_middle_collision" class="phalanx" size="0.00799 0.01287" pos="0.01287 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <body name="index_distal" pos="0.02574 0 0" gravcomp="1">
              <joint name="index_dip" class="dip"/>
              <geom class="visual" size="0.00748 0.006486" pos="0.006486 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="index_distal_collision" class="pad" size="0.00748 0.006486" pos="0.006486 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="index_nail" class="nail" size="0.0045 0.00561 0.0005" pos="0.021452 0 0.0046376" quat="0.968912 0 0.247404 0" type="box"/>
              <geom class="nail_visual" size="0.0045 0.00561 0.0005" pos="0.021452 0 0.0046376" quat="0.968912 0 0.247404 0" type="box"/>
              <site name="index_tip" size="0.002" pos="0.020452 0 0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="middle_base" pos="0.048 0.0095 0.0125" gravcomp="1">
        <body name="middle_proximal" gravcomp="1">
          <joint name="middle_mcp" class="mcp"/>
          <geom class="visual" size="0.0088 0.02394" pos="0.02394 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <geom name="middle_proximal_collision" class="phalanx" size="0.0088 0.02394" pos="0.02394 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <body name="middle_middle" pos="0.04788 0 0" gravcomp="1">
            <joint name="middle_pip" class="pip"/>
            <geom class="visual" size="0.008272 0.0153" pos="0.0153 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <geom name="middle_middle_collision" class="phalanx" size="0.008272 0.0153" pos="0.0153 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <body name="middle_distal" pos="0.0306 0 0" gravcomp="1">
              <joint name="middle_dip" class="dip"/>
              <geom class="visual" size="0.007744 0.007397" pos="0.007397 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="middle_distal_collision" class="pad" size="0.007744 0.007397" pos="0.007397 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="middle_nail" class="nail" size="0.0045 0.005808 0.0005" pos="0.023538 0 0.0048013" quat="0.968912 0 0.247404 0" type="box"/>
              <geom class="nail_visual" size="0.0045 0.005808 0.0005" pos="0.023538 0 0.0048013" quat="0.968912 0 0.247404 0" type="box"/>
              <site name="middle_tip" size="0.002" pos="0.022538 0 0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="ring_base" pos="0.046 -0.0095 0.0125" gravcomp="1">
        <body name="ring_proximal" gravcomp="1">
          <joint name="ring_mcp" class="mcp"/>
          <geom class="visual" size="0.0082 0.02196" pos="0.02196 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <geom name="ring_proximal_collision" class="phalanx" size="0.0082 0.02196" pos="0.02196 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <body name="ring_middle" pos="0.04392 0 0" gravcomp="1">
            <joint name="ring_pip" class="pip"/>
            <geom class="visual" size="0.007708 0.01485" pos="0.01485 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <geom name="ring_middle_collision" class="phalanx" size="0.007708 0.01485" pos="0.01485 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <body name="ring_distal" pos="0.0297 0 0" gravcomp="1">
              <joint name="ring_dip" class="dip"/>
              <geom class="visual" size="0.007216 0.007465" pos="0.007465 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="ring_distal_collision" class="pad" size="0.007216 0.007465" pos="0.007465 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="ring_nail" class="nail" size="0.0045 0.005412 0.0005" pos="0.023146 0 0.0044739" quat="0.968912 0 0.247404 0" type="box"/>
              <geom class="nail_visual" size="0.0045 0.005412 0.0005" pos="0.023146 0 0.0044739" quat="0.968912 0 0.247404 0" type="box"/>
              <site name="ring_tip" size="0.002" pos="0.022146 0 0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="little_base" pos="0.04 -0.0285 0.0125" gravcomp="1">
        <body name="little_proximal" gravcomp="1">
          <joint name="little_mcp" class="mcp"/>
          <geom class="visual" size="0.0072 0.01836" pos="0.01836 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <geom name="little_proximal_collision" class="phalanx" size="0.0072 0.01836" pos="0.01836 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <body name="little_middle" pos="0.03672 0 0" gravcomp="1">
            <joint name="little_pip" class="pip"/>
            <geom class="visual" size="0.006768 0.01053" pos="0.01053 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <geom name="little_middle_collision" class="phalanx" size="0.006768 0.01053" pos="0.01053 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <body name="little_distal" pos="0.02106 0 0" gravcomp="1">
              <joint name="little_dip" class="dip"/>
              <geom class="visual" size="0.006336 0.006469" pos="0.006469 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="little_distal_collision" class="pad" size="0.006336 0.006469" pos="0.006469 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="little_nail" class="nail" size="0.0045 0.004752 0.0005" pos="0.020274 0 0.0039283" quat="0.968912 0 0.247404 0" type="box"/>
              <geom class="nail_visual" size="0.0045 0.004752 0.0005" pos="0.020274 0 0.0039283" quat="0.968912 0 0.247404 0" type="box"/>
              <site name="little_tip" size="0.002" pos="0.019274 0 0"/>
            </body>
          </body>
        </body>
      </body>
      <body name="thumb_base" pos="-0.04 0.018 -0.002" gravcomp="1">
        <joint name="thumb_aa" class="thumb_aa"/>
        <geom class="visual" size="0.011"/>
        <geom name="thumb_base_collision" class="collision" size="0.011"/>
        <body name="thumb_root" quat="0.707107 -0.707107 0 0">
          <body name="thumb_metacarpal" gravcomp="1">
            <joint name="thumb_cmc_fe" class="thumb_cmc"/>
            <geom class="visual" size="0.0095 0.02259" pos="0.02259 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <geom name="thumb_metacarpal_collision" class="phalanx" size="0.0095 0.02259" pos="0.02259 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
            <body name="thumb_proximal" pos="0.04518 0 0" quat="0.707105 0 -0.707108 0" gravcomp="1">
              <joint name="thumb_mcp" class="thumb_mcp"/>
              <geom class="visual" size="0.00893 0.01764" pos="0.01764 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <geom name="thumb_proximal_collision" class="phalanx" size="0.00893 0.01764" pos="0.01764 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <body name="thumb_distal" pos="0.03528 0 0" gravcomp="1">
                <joint name="thumb_ip" class="thumb_ip"/>
                <geom class="visual" size="0.00836 0.011712" pos="0.011712 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
                <geom name="thumb_distal_collision" class="pad" size="0.00836 0.011712" pos="0.011712 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
                <geom name="thumb_nail" class="nail" size="0.0045 0.00627 0.0005" pos="0.032784 0 0.0051832" quat="0.968912 0 0.247404 0" type="box"/>
                <geom class="nail_visual" size="0.0045 0.00627 0.0005" pos="0.032784 0 0.0051832" quat="0.968912 0 0.247404 0" type="box"/>
                <site name="thumb_tip" size="0.002" pos="0.031784 0 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <pair class="thumb_pair" geom1="index_distal_collision" geom2="thumb_distal_collision" name="thumb_index_distal"/>
    <pair class="thumb_pair" geom1="index_middle_collision" geom2="thumb_distal_collision" name="thumb_index_middle"/>
    <pair class="thumb_pair" geom1="index_nail" geom2="thumb_distal_collision" name="thumb_index_nail"/>
    <pair class="thumb_pair" geom1="index_distal_collision" geom2="thumb_proximal_collision" name="thumb_proximal_index_distal"/>
    <pair class="thumb_pair" geom1="middle_distal_collision" geom2="thumb_distal_collision" name="thumb_middle_distal"/>
    <pair class="thumb_pair" geom1="middle_middle_collision" geom2="thumb_distal_collision" name="thumb_middle_middle"/>
    <pair class="thumb_pair" geom1="middle_nail" geom2="thumb_distal_collision" name="thumb_middle_nail"/>
    <pair class="thumb_pair" geom1="middle_distal_collision" geom2="thumb_proximal_collision" name="thumb_proximal_middle_distal"/>
  </contact>

  <tendon>
    <fixed name="index_flex" springlength="0">
      <joint joint="index_mcp" coef="0.008"/>
      <joint joint="index_pip" coef="0.006"/>
      <joint joint="index_dip" coef="0.004"/>
    </fixed>
    <fixed name="middle_flex" springlength="0">
      <joint joint="middle_mcp" coef="0.008"/>
      <joint joint="middle_pip" coef="0.006"/>
      <joint joint="middle_dip" coef="0.004"/>
    </fixed>
    <fixed name="ring_flex" springlength="0">
      <joint joint="ring_mcp" coef="0.008"/>
      <joint joint="ring_pip" coef="0.006"/>
      <joint joint="ring_dip" coef="0.004"/>
    </fixed>
    <fixed name="little_flex" springlength="0">
      <joint joint="little_mcp" coef="0.007"/>
      <joint joint="little_pip" coef="0.0055"/>
      <joint joint="little_dip" coef="0.0035"/>
    </fixed>
    <fixed name="thumb_flex" springlength="0">
      <joint joint="thumb_cmc_fe" coef="0.009"/>
      <joint joint="thumb_mcp" coef="0.007"/>
      <joint joint="thumb_ip" coef="0.005"/>
    </fixed>
  </tendon>

  <actuator>
    <general name="index" class="flexor" tendon="index_flex"/>
    <general name="middle" class="flexor" tendon="middle_flex"/>
    <general name="ring" class="flexor" tendon="ring_flex"/>
    <general name="little" class="flexor" tendon="little_flex"/>
    <general name="thumb_aa" class="thumb_abductor" joint="thumb_aa"/>
    <general name="thumb_fe" class="thumb_flexor" tendon="thumb_flex"/>
    <general name="arm_x" joint="arm_x" ctrllimited="false" forcelimited="true" forcerange="-39.2 39.2" input="pos" biastype="affine" gainprm="2000" biasprm="0 -2000 -107.319"/>
    <general name="arm_y" joint="arm_y" ctrllimited="false" forcelimited="true" forcerange="-39.2 39.2" input="pos" biastype="affine" gainprm="2000" biasprm="0 -2000 -107.319"/>
    <general name="arm_z" joint="arm_z" ctrllimited="false" forcelimited="true" forcerange="-39.2 39.2" input="pos" biastype="affine" gainprm="2000" biasprm="0 -2000 -107.319"/>
    <general name="arm_yaw" joint="arm_yaw" ctrllimited="false" forcelimited="true" forcerange="-3.9 3.9" input="pos" biastype="affine" gainprm="60" biasprm="0 -60 -1.2"/>
    <general name="arm_pitch" joint="arm_pitch" ctrllimited="false" forcelimited="true" forcerange="-3.9 3.9" input="pos" biastype="affine" gainprm="60" biasprm="0 -60 -1.2"/>
    <general name="arm_roll" joint="arm_roll" ctrllimited="false" forcelimited="true" forcerange="-3.9 3.9" input="pos" biastype="affine" gainprm="60" biasprm="0 -60 -1.2"/>
  </actuator>
</mujoco>
