<mujoco model="dyngrasp_hand">
  <!-- Generated once, then maintained by hand. See README.md in this folder. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <default>
    <default class="hand">
      <joint type="hinge" axis="0 1 0" damping="0.005" armature="0.00002" limited="true"/>
      <geom contype="2" conaffinity="1" density="1100" priority="1"/>
      <default class="visual"><geom group="2" contype="0" conaffinity="0" density="0" material="shell"/></default>
      <default class="nail_visual"><geom group="2" contype="0" conaffinity="0" density="0" material="nail"/></default>
      <default class="collision"><geom group="3" condim="3" friction="0.8 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/></default>
      <default class="phalanx"><geom group="3" condim="4" friction="1.0 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/></default>
      <default class="pad"><geom group="3" condim="4" friction="1.2 0.01 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001"/></default>
      <default class="nail"><geom group="3" condim="3" friction="0.3 0.005 0.0001" density="2700" solref="0.004 1" solimp="0.95 0.99 0.001"/></default>
      <default class="mcp"><joint range="0 1.7" stiffness="0.0387"/></default>
      <default class="pip"><joint range="0 1.9" stiffness="0.0312"/></default>
      <default class="dip"><joint range="0 1.6" stiffness="0.0222"/></default>
      <default class="thumb_aa"><joint axis="-1 0 0" range="0 1.9" damping="0.05" stiffness="0"/></default>
      <default class="thumb_cmc"><joint range="-0.2 1.0" stiffness="0.04"/></default>
      <default class="thumb_mcp"><joint range="0 1.0" stiffness="0.04"/></default>
      <default class="thumb_ip"><joint range="0 1.2" stiffness="0.035"/></default>
      <site group="4" rgba="1 0 0 1"/>
    </default>
    <default class="thumb_pair"><pair condim="3" friction="1.0 1.0 0.005 0.0001 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001 0.5 2"/></default>
    <default class="flexor"><position kp="20000" ctrlrange="0 0.034" forcerange="-10 40"/></default>
    <default class="thumb_flexor"><position kp="40000" ctrlrange="-0.004 0.02" forcerange="-20 80"/></default>
    <default class="thumb_abductor"><position kp="6" ctrlrange="0 1.9" forcerange="-1.5 1.5"/></default>
  </default>
  <asset>
    <material name="shell" rgba="0.82 0.82 0.85 1" specular="0.3"/>
    <material name="palm" rgba="0.3 0.3 0.33 1" specular="0.2"/>
    <material name="nail" rgba="0.95 0.75 0.2 1"/>
  </asset>
  <worldbody>
    <!-- hand frame: origin at the palm surface centre; +x toward the middle finger, +y toward the thumb,
         +z out of the back of the hand. The identity orientation is a palm-down top grasp. -->
    <body name="hand" childclass="hand" gravcomp="1" pos="0 0 0.25">
      <site name="palm_center" pos="0 0 0" size="0.003"/>
      <!-- grasp reference point: where fingertips and thumb meet at mid closure -->
      <site name="grasp_center" pos="0.049 0.019 -0.035" size="0.004" rgba="0 1 0 1" group="3"/>
      <geom class="visual" type="box" size="0.048 0.038 0.0125" pos="0 0 0.0125" material="palm"/>
      <geom name="palm_collision" class="collision" type="box" size="0.048 0.038 0.0125" pos="0 0 0.0125"/>
      <geom class="visual" type="cylinder" size="0.026 0.02" pos="-0.068 0 0.0125" euler="0 1.5708 0" material="palm"/>
      <geom name="wrist_collision" class="collision" type="cylinder" size="0.026 0.02" pos="-0.068 0 0.0125" euler="0 1.5708 0"/>
      <body name="index_base" pos="0.046 0.0285 0.0125" gravcomp="1">
        <body name="index_proximal" pos="0 0 0" gravcomp="1">
          <joint name="index_mcp" class="mcp"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0.0441 0 0" size="0.0085"/>
          <geom name="index_proximal_collision" class="phalanx" type="capsule" fromto="0 0 0 0.0441 0 0" size="0.0085"/>
          <body name="index_middle" pos="0.0441 0 0" gravcomp="1">
            <joint name="index_pip" class="pip"/>
            <geom class="visual" type="capsule" fromto="0 0 0 0.02574 0 0" size="0.00799"/>
            <geom name="index_middle_collision" class="phalanx" type="capsule" fromto="0 0 0 0.02574 0 0" size="0.00799"/>
            <body name="index_distal" pos="0.02574 0 0" gravcomp="1">
              <joint name="index_dip" class="dip"/>
              <geom class="visual" type="capsule" fromto="0 0 0 0.012972 0 0" size="0.00748"/>
              <geom name="index_distal_collision" class="pad" type="capsule" fromto="0 0 0 0.012972 0 0" size="0.00748"/>
              <geom name="index_nail" class="nail" type="box" size="0.0045 0.00561 0.0005" pos="0.021452 0 0.0046376" euler="0 0.5 0"/>
              <geom class="nail_visual" type="box" size="0.0045 0.00561 0.0005" pos="0.021452 0 0.0046376" euler="0 0.5 0"/>
              <site name="index_tip" pos="0.020452 0 0" size="0.002"/>
            </body>
          </body>
        </body>
      </body>
      <body name="middle_base" pos="0.048 0.0095 0.0125" gravcomp="1">
        <body name="middle_proximal" pos="0 0 0" gravcomp="1">
          <joint name="middle_mcp" class="mcp"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0.04788 0 0" size="0.0088"/>
          <geom name="middle_proximal_collision" class="phalanx" type="capsule" fromto="0 0 0 0.04788 0 0" size="0.0088"/>
          <body name="middle_middle" pos="0.04788 0 0" gravcomp="1">
            <joint name="middle_pip" class="pip"/>
            <geom class="visual" type="capsule" fromto="0 0 0 0.0306 0 0" size="0.008272"/>
            <geom name="middle_middle_collision" class="phalanx" type="capsule" fromto="0 0 0 0.0306 0 0" size="0.008272"/>
            <body name="middle_distal" pos="0.0306 0 0" gravcomp="1">
              <joint name="middle_dip" class="dip"/>
              <geom class="visual" type="capsule" fromto="0 0 0 0.014794 0 0" size="0.007744"/>
              <geom name="middle_distal_collision" class="pad" type="capsule" fromto="0 0 0 0.014794 0 0" size="0.007744"/>
              <geom name="middle_nail" class="nail" type="box" size="0.0045 0.005808 0.0005" pos="0.023538 0 0.0048013" euler="0 0.5 0"/>
              <geom class="nail_visual" type="box" size="0.0045 0.005808 0.0005" pos="0.023538 0 0.0048013" euler="0 0.5 0"/>
              <site name="middle_tip" pos="0.022538 0 0" size="0.002"/>
            </body>
          </body>
        </body>
      </body>
      <body name="ring_base" pos="0.046 -0.0095 0.0125" gravcomp="1">
        <body name="ring_proximal" pos="0 0 0" gravcomp="1">
          <joint name="ring_mcp" class="mcp"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0.04392 0 0" size="0.0082"/>
          <geom name="ring_proximal_collision" class="phalanx" type="capsule" fromto="0 0 0 0.04392 0 0" size="0.0082"/>
          <body name="ring_middle" pos="0.04392 0 0" gravcomp="1">
            <joint name="ring_pip" class="pip"/>
            <geom class="visual" type="capsule" fromto="0 0 0 0.0297 0 0" size="0.007708"/>
            <geom name="ring_middle_collision" class="phalanx" type="capsule" fromto="0 0 0 0.0297 0 0" size="0.007708"/>
            <body name="ring_distal" pos="0.0297 0 0" gravcomp="1">
              <joint name="ring_dip" class="dip"/>
              <geom class="visual" type="capsule" fromto="0 0 0 0.01493 0 0" size="0.007216"/>
              <geom name="ring_distal_collision" class="pad" type="capsule" fromto="0 0 0 0.01493 0 0" size="0.007216"/>
              <geom name="ring_nail" class="nail" type="box" size="0.0045 0.005412 0.0005" pos="0.023146 0 0.0044739" euler="0 0.5 0"/>
              <geom class="nail_visual" type="box" size="0.0045 0.005412 0.0005" pos="0.023146 0 0.0044739" euler="0 0.5 0"/>
              <site name="ring_tip" pos="0.022146 0 0" size="0.002"/>
            </body>
          </body>
        </body>
      </body>
      <body name="little_base" pos="0.04 -0.0285 0.0125" gravcomp="1">
        <body name="little_proximal" pos="0 0 0" gravcomp="1">
          <joint name="little_mcp" class="mcp"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0.03672 0 0" size="0.0072"/>
          <geom name="little_proximal_collision" class="phalanx" type="capsule" fromto="0 0 0 0.03672 0 0" size="0.0072"/>
          <body name="little_middle" pos="0.03672 0 0" gravcomp="1">
            <joint name="little_pip" class="pip"/>
            <geom class="visual" type="capsule" fromto="0 0 0 0.02106 0 0" size="0.006768"/>
            <geom name="little_middle_collision" class="phalanx" type="capsule" fromto="0 0 0 0.02106 0 0" size="0.006768"/>
            <body name="little_distal" pos="0.02106 0 0" gravcomp="1">
              <joint name="little_dip" class="dip"/>
              <geom class="visual" type="capsule" fromto="0 0 0 0.012938 0 0" size="0.006336"/>
              <geom name="little_distal_collision" class="pad" type="capsule" fromto="0 0 0 0.012938 0 0" size="0.006336"/>
              <geom name="little_nail" class="nail" type="box" size="0.0045 0.004752 0.0005" pos="0.020274 0 0.0039283" euler="0 0.5 0"/>
              <geom class="nail_visual" type="box" size="0.0045 0.004752 0.0005" pos="0.020274 0 0.0039283" euler="0 0.5 0"/>
              <site name="little_tip" pos="0.019274 0 0" size="0.002"/>
            </body>
          </body>
        </body>
      </body>
      <!-- thumb: the CMC sits under the proximal radial palm; the metacarpal runs forward under the
           palm (the thenar eminence), the phalanges leave it at a fixed right angle. thumb_aa rolls them
           about the metacarpal's axis from the palm plane (aa = 0, thumb out sideways) down to opposition
           (1.4 rad: pointing down beside the index; 1.8 rad: down and under the palm); flexion swings them
           forward, toward the flexed fingers. -->
      <body name="thumb_base" pos="-0.040 0.018 -0.002" gravcomp="1">
        <joint name="thumb_aa" class="thumb_aa"/>
        <geom class="visual" type="sphere" size="0.011"/>
        <geom name="thumb_base_collision" class="collision" type="sphere" size="0.011"/>
        <body name="thumb_root" xyaxes="1 0 0 0 0 -1">
          <body name="thumb_metacarpal" pos="0 0 0" gravcomp="1">
            <joint name="thumb_cmc_fe" class="thumb_cmc"/>
            <geom class="visual" type="capsule" fromto="0 0 0 0.04518 0 0" size="0.0095"/>
            <geom name="thumb_metacarpal_collision" class="phalanx" type="capsule" fromto="0 0 0 0.04518 0 0" size="0.0095"/>
            <body name="thumb_proximal" pos="0.04518 0 0" euler="0 -1.5708 0" gravcomp="1">
              <joint name="thumb_mcp" class="thumb_mcp"/>
              <geom class="visual" type="capsule" fromto="0 0 0 0.03528 0 0" size="0.00893"/>
              <geom name="thumb_proximal_collision" class="phalanx" type="capsule" fromto="0 0 0 0.03528 0 0" size="0.00893"/>
              <body name="thumb_distal" pos="0.03528 0 0" gravcomp="1">
                <joint name="thumb_ip" class="thumb_ip"/>
                <geom class="visual" type="capsule" fromto="0 0 0 0.023424 0 0" size="0.00836"/>
                <geom name="thumb_distal_collision" class="pad" type="capsule" fromto="0 0 0 0.023424 0 0" size="0.00836"/>
                <geom name="thumb_nail" class="nail" type="box" size="0.0045 0.00627 0.0005" pos="0.032784 0 0.0051832" euler="0 0.5 0"/>
                <geom class="nail_visual" type="box" size="0.0045 0.00627 0.0005" pos="0.032784 0 0.0051832" euler="0 0.5 0"/>
                <site name="thumb_tip" pos="0.031784 0 0" size="0.002"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <!-- the opposed digits meet: the thumb's distal and proximal phalanges collide with the index and
       middle fingertips and middle phalanges, so pads stop on each other (README, "Contact settings") -->
  <contact>
    <pair name="thumb_index_distal" class="thumb_pair" geom1="thumb_distal_collision" geom2="index_distal_collision"/>
    <pair name="thumb_index_middle" class="thumb_pair" geom1="thumb_distal_collision" geom2="index_middle_collision"/>
    <pair name="thumb_index_nail" class="thumb_pair" geom1="thumb_distal_collision" geom2="index_nail"/>
    <pair name="thumb_proximal_index_distal" class="thumb_pair" geom1="thumb_proximal_collision" geom2="index_distal_collision"/>
    <pair name="thumb_middle_distal" class="thumb_pair" geom1="thumb_distal_collision" geom2="middle_distal_collision"/>
    <pair name="thumb_middle_middle" class="thumb_pair" geom1="thumb_distal_collision" geom2="middle_middle_collision"/>
    <pair name="thumb_middle_nail" class="thumb_pair" geom1="thumb_distal_collision" geom2="middle_nail"/>
    <pair name="thumb_proximal_middle_distal" class="thumb_pair" geom1="thumb_proximal_collision" geom2="middle_distal_collision"/>
  </contact>
  <tendon>
    <fixed name="index_flex">
      <joint joint="index_mcp" coef="0.008"/>
      <joint joint="index_pip" coef="0.006"/>
      <joint joint="index_dip" coef="0.004"/>
    </fixed>
    <fixed name="middle_flex">
      <joint joint="middle_mcp" coef="0.008"/>
      <joint joint="middle_pip" coef="0.006"/>
      <joint joint="middle_dip" coef="0.004"/>
    </fixed>
    <fixed name="ring_flex">
      <joint joint="ring_mcp" coef="0.008"/>
      <joint joint="ring_pip" coef="0.006"/>
      <joint joint="ring_dip" coef="0.004"/>
    </fixed>
    <fixed name="little_flex">
      <joint joint="little_mcp" coef="0.007"/>
      <joint joint="little_pip" coef="0.0055"/>
      <joint joint="little_dip" coef="0.0035"/>
    </fixed>
    <fixed name="thumb_flex">
      <joint joint="thumb_cmc_fe" coef="0.009"/>
      <joint joint="thumb_mcp" coef="0.007"/>
      <joint joint="thumb_ip" coef="0.005"/>
    </fixed>
  </tendon>
  <actuator>
    <position name="index" class="flexor" tendon="index_flex"/>
    <position name="middle" class="flexor" tendon="middle_flex"/>
    <position name="ring" class="flexor" tendon="ring_flex"/>
    <position name="little" class="flexor" tendon="little_flex"/>
    <position name="thumb_aa" class="thumb_abductor" joint="thumb_aa"/>
    <position name="thumb_fe" class="thumb_flexor" tendon="thumb_flex"/>
  </actuator>
</mujoco>
