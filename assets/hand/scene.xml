<mujoco model="dyngrasp_hand scene">
  <!-- For viewing the hand alone, fixed in space (python -m mujoco.viewer --mjcf assets/hand/scene.xml).
       The pipeline builds its scenes with mujoco.MjSpec (dyngrasp.scene), not from this file. -->
  <include file="hand.xml"/>
  <statistic center="0 0 0.1" extent="0.5"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="160" elevation="-20" offwidth="640" offheight="480"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.75 0.82 0.9" rgb2="0.3 0.35 0.42" width="256" height="256"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.55 0.5 0.45" rgb2="0.5 0.45 0.4"
      markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.1"/>
  </asset>
  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" contype="1" conaffinity="3"/>
    <camera name="overhead" pos="0 0 0.5" fovy="27"/>
  </worldbody>
</mujoco>
