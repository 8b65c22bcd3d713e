<mujoco model="mjwalker scene">
  <compiler angle="radian"/>

  <option timestep="0.001" impratio="10" integrator="implicitfast" cone="elliptic"/>

  <size nkey="1"/>

  <statistic extent="1.2" center="0 0 0.4"/>

  <visual>
    <global elevation="-15" offwidth="1280" offheight="720"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.6 0.6 0.6" specular="0 0 0"/>
  </visual>

  <default>
    <default class="walker">
      <joint armature="0.01" damping="0.5"/>
      <geom contype="0" conaffinity="0" group="2" rgba="0.7 0.5 0.3 1"/>
      <general forcerange="-150 150" input="pos" biastype="affine" gainprm="1500" biasprm="0 -1500 -35"/>
      <default class="hip">
        <joint range="-1.5 1.5"/>
        <general ctrlrange="-1.5 1.5"/>
      </default>
      <default class="knee">
        <joint range="-2.4 0.1"/>
        <general ctrlrange="-2.4 0.1"/>
      </default>
      <default class="thigh">
        <geom size="0.03 0 0" type="capsule"/>
      </default>
      <default class="shin">
        <geom size="0.025 0 0" type="capsule"/>
      </default>
      <default class="foot">
        <geom size="0.03 0 0" contype="1" conaffinity="1" solref="0.005"/>
      </default>
      <default class="foot_touch">
        <site size="0.032 0.005 0.005" group="5"/>
      </default>
    </default>
  </default>

  <asset>
    <texture type="skybox" colorspace="auto" name="skybox" builtin="gradient" rgb1="0.4 0.6 0.8" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" mark="edge" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45" markrgb="0.6 0.6 0.6" width="300" height="300"/>
    <material name="grid" texture="grid" texuniform="true" reflectance="0.2"/>
  </asset>

  <worldbody>
    <geom name="floor" size="50 2 0.05" pos="48 0 0" type="plane" solref="0.005" material="grid"/>
    <camera name="overview" quat="0.802293 0.596931 0 0" pos="1.5 -5 1.5"/>
    <light name="sun" pos="0 0 4" diffuse="0.6 0.6 0.6" type="directional"/>
    <body name="torso" childclass="walker" pos="0 0 0.5">
      <joint name="rootx" type="slide" armature="0" damping="0" axis="1 0 0"/>
      <joint name="rootz" type="slide" armature="0" damping="0"/>
      <geom name="torso" size="0.15 0.12 0.05" pos="0 0 0.05" type="box" contype="1" conaffinity="1" rgba="0.3 0.4 0.6 1" mass="4"/>
      <geom name="nose" size="0.03" pos="0.16 0 0.05" rgba="0.9 0.9 0.9 1" mass="0"/>
      <site name="torso" group="5"/>
      <site name="torso_touch" size="0.152 0.122 0.052" pos="0 0 0.05" type="box" group="5"/>
      <camera name="side" quat="0.741453 0.671005 0 0" pos="0 -1.6 0.05" mode="trackcom"/>
      <body name="right_thigh" pos="0 -0.08 0">
        <joint name="right_hip" class="hip" axis="0 -1 0"/>
        <geom name="right_thigh" class="thigh" size="0.03 0.125" pos="0 0 -0.125" rgba="0.85 0.3 0.25 1" mass="0.15"/>
        <body name="right_shin" pos="0 0 -0.25">
          <joint name="right_knee" class="knee" axis="0 -1 0"/>
          <geom name="right_shin" class="shin" size="0.025 0.125" pos="0 0 -0.125" rgba="0.85 0.3 0.25 1" mass="0.1"/>
          <geom name="right_foot" class="foot" pos="0 0 -0.25" rgba="0.5 0.15 0.1 1" mass="0.05"/>
          <site name="right_foot" class="foot_touch" pos="0 0 -0.25"/>
        </body>
      </body>
      <body name="left_thigh" pos="0 0.08 0">
        <joint name="left_hip" class="hip" axis="0 -1 0"/>
        <geom name="left_thigh" class="thigh" size="0.03 0.125" pos="0 0 -0.125" rgba="0.25 0.45 0.85 1" mass="0.15"/>
        <body name="left_shin" pos="0 0 -0.25">
          <joint name="left_knee" class="knee" axis="0 -1 0"/>
          <geom name="left_shin" class="shin" size="0.025 0.125" pos="0 0 -0.125" rgba="0.25 0.45 0.85 1" mass="0.1"/>
          <geom name="left_foot" class="foot" pos="0 0 -0.25" rgba="0.1 0.2 0.5 1" mass="0.05"/>
          <site name="left_foot" class="foot_touch" pos="0 0 -0.25"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="right_hip" class="hip" joint="right_hip"/>
    <general name="right_knee" class="knee" joint="right_knee"/>
    <general name="left_hip" class="hip" joint="left_hip"/>
    <general name="left_knee" class="knee" joint="left_knee"/>
  </actuator>

  <sensor>
    <touch site="right_foot" name="right_foot_touch"/>
    <touch site="left_foot" name="left_foot_touch"/>
    <framepos objtype="site" objname="torso" name="torso_pos"/>
    <framelinvel objtype="site" objname="torso" name="torso_linvel"/>
    <jointpos joint="right_hip" name="right_hip_pos"/>
    <jointpos joint="right_knee" name="right_knee_pos"/>
    <jointpos joint="left_hip" name="left_hip_pos"/>
    <jointpos joint="left_knee" name="left_knee_pos"/>
    <jointvel joint="right_hip" name="right_hip_vel"/>
    <jointvel joint="right_knee" name="right_knee_vel"/>
    <jointvel joint="left_hip" name="left_hip_vel"/>
    <jointvel joint="left_knee" name="left_knee_vel"/>

    <actuatorfrc actuator="right_hip" name="right_hip_frc"/>

    <actuatorfrc actuator="right_knee" name="right_knee_frc"/>

    <actuatorfrc actuator="left_hip" name="left_hip_frc"/>

    <actuatorfrc actuator="left_knee" name="left_knee_frc"/>
    <touch site="torso_touch" name="torso_touch"/>
    <framelinvel objtype="site" objname="right_foot" name="right_foot_linvel"/>
    <frameangvel objtype="site" objname="right_foot" name="right_foot_angvel"/>
    <framelinvel objtype="site" objname="left_foot" name="left_foot_linvel"/>
    <frameangvel objtype="site" objname="left_foot" name="left_foot_angvel"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 -0.0056 0.5 -0.3 -0.2 -0.3" ctrl="0.5 -0.3 -0.2 -0.3"/>
  </keyframe>
</mujoco>
