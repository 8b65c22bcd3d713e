<!-- The mjwalker arena: the biped on a long floor, with light and cameras. -->
<mujoco model="mjwalker scene">
  <include file="walker.xml"/>

  <statistic center="0 0 0.4" extent="1.2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="90" elevation="-15" offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.4 0.6 0.8" rgb2="0 0 0"
             width="512" height="512"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45"
             mark="edge" markrgb="0.6 0.6 0.6" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true" diffuse="0.6 0.6 0.6"/>
    <!-- friction and solref as on the feet (walker.xml says why) -->
    <geom name="floor" type="plane" size="50 2 0.05" pos="48 0 0" material="grid"
          contype="1" conaffinity="1" friction="1 0.005 0.0001" solref="0.005 1"/>
    <camera name="overview" pos="1.5 -5 1.5" xyaxes="1 0 0 0 0.3 1"/>
  </worldbody>
</mujoco>
