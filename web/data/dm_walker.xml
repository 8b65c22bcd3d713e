<mujoco model="planar walker">
  <compiler angle="radian"/>

  <option timestep="0.001" impratio="10" integrator="implicitfast" cone="elliptic"/>

  <statistic extent="2" center="0 0 1"/>

  <visual>
    <quality shadowsize="2048"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.8 0.8 0.8" specular="0.1 0.1 0.1"/>
  </visual>

  <default>
    <joint solimplimit="0 0.99 0.01" armature="0.01" damping="0.1" limited="true"/>
    <geom conaffinity="0" friction="0.7 0.1 0.1"/>
    <site size="0.01 0.005 0.005"/>
    <general ctrlrange="-1 1" ctrllimited="true"/>
    <default class="walker">
      <joint axis="0 -1 0"/>
      <geom type="capsule" material="self"/>
    </default>
  </default>

  <asset>
    <texture type="skybox" colorspace="auto" name="skybox" builtin="gradient" mark="random" rgb1="0.4 0.6 0.8" rgb2="0 0 0" markrgb="1 1 1" width="800" height="4800"/>
    <texture type="2d" colorspace="auto" name="grid" builtin="checker" mark="edge" rgb1="0.1 0.2 0.3" rgb2="0.2 0.3 0.4" markrgb="0.2 0.3 0.4" width="300" height="300"/>
    <material name="grid" texture="grid" texuniform="true" reflectance="0.2"/>
    <material name="self" rgba="0.7 0.5 0.3 1"/>
    <material name="self_default" rgba="0.7 0.5 0.3 1"/>
    <material name="self_highlight" rgba="0 0.5 0.3 1"/>
    <material name="effector" rgba="0.7 0.4 0.2 1"/>
    <material name="effector_default" rgba="0.7 0.4 0.2 1"/>
    <material name="effector_highlight" rgba="0 0.5 0.3 1"/>
    <material name="decoration" rgba="0.3 0.5 0.7 1"/>
    <material name="eye" rgba="0 0.2 1 1"/>
    <material name="target" rgba="0.6 0.3 0.3 1"/>
    <material name="target_default" rgba="0.6 0.3 0.3 1"/>
    <material name="target_highlight" rgba="0.6 0.3 0.3 0.4"/>
    <material name="site" rgba="0.5 0.5 0.5 0.3"/>
  </asset>

  <worldbody>
    <geom name="floor" size="250 0.8 0.2" pos="248 0 0" type="plane" conaffinity="1" friction="1 0.005 0.0001" solref="0.005" material="grid"/>
    <body name="torso" childclass="walker" pos="0 0 1.3">
      <joint name="rootz" type="slide" armature="0" damping="0" axis="0 0 1" limited="false"/>
      <joint name="rootx" type="slide" armature="0" damping="0" axis="1 0 0" limited="false"/>
      <joint name="rooty" armature="0" damping="0" axis="0 1 0" limited="false"/>
      <geom name="torso" size="0.07 0.3" friction="1 0.005 0.0001" solref="0.005"/>
      <site name="torso_touch" size="0.072 0.3" type="capsule" group="5"/>
      <site name="torso" group="5"/>
      <camera name="side" quat="0.866025 0.5 0 0" pos="0 -2 0.7" mode="trackcom"/>
      <camera name="back" quat="0.573635 0.413453 -0.413453 -0.573635" pos="-2 0 0.5" mode="trackcom"/>
      <light name="light" pos="0 0 2" mode="trackcom"/>
      <body name="right_thigh" pos="0 -0.05 -0.3">
        <joint name="right_hip" range="-0.349066 1.74533" damping="0.5"/>
        <geom name="right_thigh" size="0.05 0.225" pos="0 0 -0.225" contype="0"/>
        <body name="right_leg" pos="0 0 -0.7">
          <joint name="right_knee" range="-2.61799 0" damping="0.5" pos="0 0 0.25"/>
          <geom name="right_leg" size="0.04 0.25" contype="0"/>
          <body name="right_foot" pos="0.06 0 -0.25">
            <joint name="right_ankle" range="-0.785398 0.785398" damping="0.5" pos="-0.06 0 0"/>
            <geom name="right_foot" size="0.05 0.1" quat="0.707107 0 0.707107 0" friction="1 0.005 0.0001" solref="0.005"/>
            <site name="right_foot" size="0.052 0.1" quat="0.707107 0 0.707107 0" type="capsule" group="5"/>
          </body>
        </body>
      </body>
      <body name="left_thigh" pos="0 0.05 -0.3">
        <joint name="left_hip" range="-0.349066 1.74533" damping="0.5"/>
        <geom name="left_thigh" size="0.05 0.225" pos="0 0 -0.225" contype="0"/>
        <body name="left_leg" pos="0 0 -0.7">
          <joint name="left_knee" range="-2.61799 0" damping="0.5" pos="0 0 0.25"/>
          <geom name="left_leg" size="0.04 0.25" contype="0"/>
          <body name="left_foot" pos="0.06 0 -0.25">
            <joint name="left_ankle" range="-0.785398 0.785398" damping="0.5" pos="-0.06 0 0"/>
            <geom name="left_foot" size="0.05 0.1" quat="0.707107 0 0.707107 0" friction="1 0.005 0.0001" solref="0.005"/>
            <site name="left_foot" size="0.052 0.1" quat="0.707107 0 0.707107 0" type="capsule" group="5"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="right_hip" joint="right_hip" forcelimited="true" forcerange="-400 400" input="pos" biastype="affine" gainprm="1500" biasprm="0 -1500 -35"/>
    <general name="right_knee" joint="right_knee" forcelimited="true" forcerange="-400 400" input="pos" biastype="affine" gainprm="1500" biasprm="0 -1500 -35"/>
    <general name="right_ankle" joint="right_ankle" forcelimited="true" forcerange="-200 200" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -70"/>
    <general name="left_hip" joint="left_hip" forcelimited="true" forcerange="-400 400" input="pos" biastype="affine" gainprm="1500" biasprm="0 -1500 -35"/>
    <general name="left_knee" joint="left_knee" forcelimited="true" forcerange="-400 400" input="pos" biastype="affine" gainprm="1500" biasprm="0 -1500 -35"/>
    <general name="left_ankle" joint="left_ankle" forcelimited="true" forcerange="-200 200" input="pos" biastype="affine" gainprm="3000" biasprm="0 -3000 -70"/>
  </actuator>

  <sensor>
    <subtreelinvel body="torso" name="torso_subtreelinvel"/>
    <touch site="right_foot" name="right_foot_touch"/>
    <touch site="left_foot" name="left_foot_touch"/>
    <framepos objtype="site" objname="torso" name="torso_pos"/>
    <framelinvel objtype="site" objname="torso" name="torso_linvel"/>
    <jointpos joint="right_hip" name="right_hip_pos"/>
    <jointpos joint="right_knee" name="right_knee_pos"/>
    <jointpos joint="right_ankle" name="right_ankle_pos"/>
    <jointpos joint="left_hip" name="left_hip_pos"/>
    <jointpos joint="left_knee" name="left_knee_pos"/>
    <jointpos joint="left_ankle" name="left_ankle_pos"/>
    <jointvel joint="right_hip" name="right_hip_vel"/>
    <jointvel joint="right_knee" name="right_knee_vel"/>
    <jointvel joint="right_ankle" name="right_ankle_vel"/>
    <jointvel joint="left_hip" name="left_hip_vel"/>
    <jointvel joint="left_knee" name="left_knee_vel"/>
    <jointvel joint="left_ankle" name="left_ankle_vel"/>

    <actuatorfrc actuator="right_hip" name="right_hip_frc"/>

    <actuatorfrc actuator="right_knee" name="right_knee_frc"/>

    <actuatorfrc actuator="right_ankle" name="right_ankle_frc"/>

    <actuatorfrc actuator="left_hip" name="left_hip_frc"/>

    <actuatorfrc actuator="left_knee" name="left_knee_frc"/>

    <actuatorfrc actuator="left_ankle" name="left_ankle_frc"/>
    <touch site="torso_touch" name="torso_touch"/>
    <framelinvel objtype="site" objname="right_foot" name="right_foot_linvel"/>
    <frameangvel objtype="site" objname="right_foot" name="right_foot_angvel"/>
    <framelinvel objtype="site" objname="left_foot" name="left_foot_linvel"/>
    <frameangvel objtype="site" objname="left_foot" name="left_foot_angvel"/>
  </sensor>
</mujoco>
