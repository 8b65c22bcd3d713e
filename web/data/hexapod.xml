<mujoco model="mjwalker hexapod scene">
  <!--
  mjwalker hexapod: COMPOSED by mjwalker.bodies.hexapod from models/scene.xml and
  models/walker.xml (python scripts/make_hexapod.py writes this file; do not edit).

  A torso on a free joint and six copies of the biped's leg, hips at x = 0.6, 0,
  -0.6 m and y = +-0.1 (front), +-0.3 (middle, on a cross bar), +-0.2
  m (rear), each leg's plane splayed 0.15 rad outward (mjwalker.bodies.hexapod says why).
  The legs move in two tripods, A (front_left, middle_right, rear_left) and B (front_right, middle_left, rear_right): each is one leg of the lab's
  table. Contact, servos and timestep are the biped's (models/walker.xml says why).
-->
  <compiler angle="radian"/>

  <option timestep="0.001" impratio="10" integrator="implicitfast" cone="elliptic"/>

  <size nkey="1"/>

  <statistic extent="2" center="0 0 0.4"/>

  <visual>
    <global azimuth="120" elevation="-20" offwidth="1280" offheight="720"/>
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
    <geom name="floor" size="50 3 0.05" pos="48 0 0" type="plane" solref="0.005" material="grid"/>
    <camera name="overview" quat="0.828067 0.560629 0 0" pos="1.5 -6 2.5"/>
    <light name="sun" pos="0 0 4" diffuse="0.6 0.6 0.6" type="directional"/>
    <body name="torso" childclass="walker" pos="0 0 0.4892">
      <joint name="root" class="main" type="free"/>
      <geom name="torso" size="0.67 0.15 0.05" pos="0.04 0 0.05" type="box" contype="1" conaffinity="1" rgba="0.3 0.4 0.6 1" mass="12"/>
      <geom name="middle_bar" size="0.025 0.3" quat="0.707107 0.707107 0 0" type="capsule" rgba="0.3 0.4 0.6 1" mass="0"/>
      <geom name="nose" size="0.04" pos="0.72 0 0.05" rgba="0.9 0.9 0.9 1" mass="0"/>
      <site name="torso" group="5"/>
      <site name="torso_touch" size="0.672 0.152 0.052" pos="0.04 0 0.05" type="box" group="5"/>
      <camera name="side" quat="0.741453 0.671005 0 0" pos="0 -3.2 0.05" mode="trackcom"/>
      <camera name="perspective" quat="0.812742 0.480481 -0.167698 -0.283665" pos="-1.5 -1.9 1.2" mode="trackcom"/>
      <body name="front_left_thigh" pos="0.6 0.1 0" quat="0.997189 0.0749297 0 0">
        <joint name="front_left_hip" class="hip" axis="0 -1 0"/>
        <geom name="front_left_thigh" class="thigh" size="0.03 0.125" pos="0 0 -0.125" rgba="0.85 0.3 0.25 1" mass="0.15"/>
        <body name="front_left_shin" pos="0 0 -0.25">
          <joint name="front_left_knee" class="knee" axis="0 -1 0"/>
          <geom name="front_left_shin" class="shin" size="0.025 0.125" pos="0 0 -0.125" rgba="0.85 0.3 0.25 1" mass="0.1"/>
          <geom name="front_left_foot" class="foot" pos="0 0 -0.25" rgba="0.5 0.15 0.1 1" mass="0.05"/>
          <site name="front_left_foot" class="foot_touch" pos="0 0 -0.25"/>
        </body>
      </body>
      <body name="middle_right_thigh" pos="0 -0.3 0" quat="0.997189 -0.0749297 0 0">
        <joint name="middle_right_hip" class="hip" axis="0 -1 0"/>
        <geom name="middle_right_thigh" class="thigh" size="0.03 0.125" pos="0 0 -0.125" rgba="0.85 0.3 0.25 1" mass="0.15"/>
        <body name="middle_right_shin" pos="0 0 -0.25">
          <joint name="middle_right_knee" class="knee" axis="0 -1 0"/>
          <geom name="middle_right_shin" class="shin" size="0.025 0.125" pos="0 0 -0.125" rgba="0.85 0.3 0.25 1" mass="0.1"/>
          <geom name="middle_right_foot" class="foot" pos="0 0 -0.25" rgba="0.5 0.15 0.1 1" mass="0.05"/>
          <site name="middle_right_foot" class="foot_touch" pos="0 0 -0.25"/>
        </body>
      </body>
      <body name="rear_left_thigh" pos="-0.6 0.2 0" quat="0.997189 0.0749297 0 0">
        <joint name="rear_left_hip" class="hip" axis="0 -1 0"/>
        <geom name="rear_left_thigh" class="thigh" size="0.03 0.125" pos="0 0 -0.125" rgba="0.85 0.3 0.25 1" mass="0.15"/>
        <body name="rear_left_shin" pos="0 0 -0.25">
          <joint name="rear_left_knee" class="knee" axis="0 -1 0"/>
          <geom name="rear_left_shin" class="shin" size="0.025 0.125" pos="0 0 -0.125" rgba="0.85 0.3 0.25 1" mass="0.1"/>
          <geom name="rear_left_foot" class="foot" pos="0 0 -0.25" rgba="0.5 0.15 0.1 1" mass="0.05"/>
          <site name="rear_left_foot" class="foot_touch" pos="0 0 -0.25"/>
        </body>
      </body>
      <body name="front_right_thigh" pos="0.6 -0.1 0" quat="0.997189 -0.0749297 0 0">
        <joint name="front_right_hip" class="hip" axis="0 -1 0"/>
        <geom name="front_right_thigh" class="thigh" size="0.03 0.125" pos="0 0 -0.125" rgba="0.25 0.45 0.85 1" mass="0.15"/>
        <body name="front_right_shin" pos="0 0 -0.25">
          <joint name="front_right_knee" class="knee" axis="0 -1 0"/>
          <geom name="front_right_shin" class="shin" size="0.025 0.125" pos="0 0 -0.125" rgba="0.25 0.45 0.85 1" mass="0.1"/>
          <geom name="front_right_foot" class="foot" pos="0 0 -0.25" rgba="0.1 0.2 0.5 1" mass="0.05"/>
          <site name="front_right_foot" class="foot_touch" pos="0 0 -0.25"/>
        </body>
      </body>
      <body name="middle_left_thigh" pos="0 0.3 0" quat="0.997189 0.0749297 0 0">
        <joint name="middle_left_hip" class="hip" axis="0 -1 0"/>
        <geom name="middle_left_thigh" class="thigh" size="0.03 0.125" pos="0 0 -0.125" rgba="0.25 0.45 0.85 1" mass="0.15"/>
        <body name="middle_left_shin" pos="0 0 -0.25">
          <joint name="middle_left_knee" class="knee" axis="0 -1 0"/>
          <geom name="middle_left_shin" class="shin" size="0.025 0.125" pos="0 0 -0.125" rgba="0.25 0.45 0.85 1" mass="0.1"/>
          <geom name="middle_left_foot" class="foot" pos="0 0 -0.25" rgba="0.1 0.2 0.5 1" mass="0.05"/>
          <site name="middle_left_foot" class="foot_touch" pos="0 0 -0.25"/>
        </body>
      </body>
      <body name="rear_right_thigh" pos="-0.6 -0.2 0" quat="0.997189 -0.0749297 0 0">
        <joint name="rear_right_hip" class="hip" axis="0 -1 0"/>
        <geom name="rear_right_thigh" class="thigh" size="0.03 0.125" pos="0 0 -0.125" rgba="0.25 0.45 0.85 1" mass="0.15"/>
        <body name="rear_right_shin" pos="0 0 -0.25">
          <joint name="rear_right_knee" class="knee" axis="0 -1 0"/>
          <geom name="rear_right_shin" class="shin" size="0.025 0.125" pos="0 0 -0.125" rgba="0.25 0.45 0.85 1" mass="0.1"/>
          <geom name="rear_right_foot" class="foot" pos="0 0 -0.25" rgba="0.1 0.2 0.5 1" mass="0.05"/>
          <site name="rear_right_foot" class="foot_touch" pos="0 0 -0.25"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="front_left_hip" class="hip" joint="front_left_hip"/>
    <general name="front_left_knee" class="knee" joint="front_left_knee"/>
    <general name="middle_right_hip" class="hip" joint="middle_right_hip"/>
    <general name="middle_right_knee" class="knee" joint="middle_right_knee"/>
    <general name="rear_left_hip" class="hip" joint="rear_left_hip"/>
    <general name="rear_left_knee" class="knee" joint="rear_left_knee"/>
    <general name="front_right_hip" class="hip" joint="front_right_hip"/>
    <general name="front_right_knee" class="knee" joint="front_right_knee"/>
    <general name="middle_left_hip" class="hip" joint="middle_left_hip"/>
    <general name="middle_left_knee" class="knee" joint="middle_left_knee"/>
    <general name="rear_right_hip" class="hip" joint="rear_right_hip"/>
    <general name="rear_right_knee" class="knee" joint="rear_right_knee"/>
  </actuator>

  <sensor>
    <touch site="front_left_foot" name="front_left_foot_touch"/>
    <touch site="middle_right_foot" name="middle_right_foot_touch"/>
    <touch site="rear_left_foot" name="rear_left_foot_touch"/>
    <touch site="front_right_foot" name="front_right_foot_touch"/>
    <touch site="middle_left_foot" name="middle_left_foot_touch"/>
    <touch site="rear_right_foot" name="rear_right_foot_touch"/>
    <framepos objtype="site" objname="torso" name="torso_pos"/>
    <framelinvel objtype="site" objname="torso" name="torso_linvel"/>
    <jointpos joint="front_left_hip" name="front_left_hip_pos"/>
    <jointpos joint="front_left_knee" name="front_left_knee_pos"/>
    <jointpos joint="middle_right_hip" name="middle_right_hip_pos"/>
    <jointpos joint="middle_right_knee" name="middle_right_knee_pos"/>
    <jointpos joint="rear_left_hip" name="rear_left_hip_pos"/>
    <jointpos joint="rear_left_knee" name="rear_left_knee_pos"/>
    <jointpos joint="front_right_hip" name="front_right_hip_pos"/>
    <jointpos joint="front_right_knee" name="front_right_knee_pos"/>
    <jointpos joint="middle_left_hip" name="middle_left_hip_pos"/>
    <jointpos joint="middle_left_knee" name="middle_left_knee_pos"/>
    <jointpos joint="rear_right_hip" name="rear_right_hip_pos"/>
    <jointpos joint="rear_right_knee" name="rear_right_knee_pos"/>
    <jointvel joint="front_left_hip" name="front_left_hip_vel"/>
    <jointvel joint="front_left_knee" name="front_left_knee_vel"/>
    <jointvel joint="middle_right_hip" name="middle_right_hip_vel"/>
    <jointvel joint="middle_right_knee" name="middle_right_knee_vel"/>
    <jointvel joint="rear_left_hip" name="rear_left_hip_vel"/>
    <jointvel joint="rear_left_knee" name="rear_left_knee_vel"/>
    <jointvel joint="front_right_hip" name="front_right_hip_vel"/>
    <jointvel joint="front_right_knee" name="front_right_knee_vel"/>
    <jointvel joint="middle_left_hip" name="middle_left_hip_vel"/>
    <jointvel joint="middle_left_knee" name="middle_left_knee_vel"/>
    <jointvel joint="rear_right_hip" name="rear_right_hip_vel"/>
    <jointvel joint="rear_right_knee" name="rear_right_knee_vel"/>

    <actuatorfrc actuator="front_left_hip" name="front_left_hip_frc"/>

    <actuatorfrc actuator="front_left_knee" name="front_left_knee_frc"/>

    <actuatorfrc actuator="middle_right_hip" name="middle_right_hip_frc"/>

    <actuatorfrc actuator="middle_right_knee" name="middle_right_knee_frc"/>

    <actuatorfrc actuator="rear_left_hip" name="rear_left_hip_frc"/>

    <actuatorfrc actuator="rear_left_knee" name="rear_left_knee_frc"/>

    <actuatorfrc actuator="front_right_hip" name="front_right_hip_frc"/>

    <actuatorfrc actuator="front_right_knee" name="front_right_knee_frc"/>

    <actuatorfrc actuator="middle_left_hip" name="middle_left_hip_frc"/>

    <actuatorfrc actuator="middle_left_knee" name="middle_left_knee_frc"/>

    <actuatorfrc actuator="rear_right_hip" name="rear_right_hip_frc"/>

    <actuatorfrc actuator="rear_right_knee" name="rear_right_knee_frc"/>
    <touch site="torso_touch" name="torso_touch"/>
    <framelinvel objtype="site" objname="front_left_foot" name="front_left_foot_linvel"/>
    <frameangvel objtype="site" objname="front_left_foot" name="front_left_foot_angvel"/>
    <framelinvel objtype="site" objname="middle_right_foot" name="middle_right_foot_linvel"/>
    <frameangvel objtype="site" objname="middle_right_foot" name="middle_right_foot_angvel"/>
    <framelinvel objtype="site" objname="rear_left_foot" name="rear_left_foot_linvel"/>
    <frameangvel objtype="site" objname="rear_left_foot" name="rear_left_foot_angvel"/>
    <framelinvel objtype="site" objname="front_right_foot" name="front_right_foot_linvel"/>
    <frameangvel objtype="site" objname="front_right_foot" name="front_right_foot_angvel"/>
    <framelinvel objtype="site" objname="middle_left_foot" name="middle_left_foot_linvel"/>
    <frameangvel objtype="site" objname="middle_left_foot" name="middle_left_foot_angvel"/>
    <framelinvel objtype="site" objname="rear_right_foot" name="rear_right_foot_linvel"/>
    <frameangvel objtype="site" objname="rear_right_foot" name="rear_right_foot_angvel"/>
    <framequat objtype="site" objname="torso" name="torso_quat"/>
    <frameangvel objtype="site" objname="torso" name="torso_angvel"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0.4892 1 0 0 0 0.5 -0.3 0.5 -0.3 0.5 -0.3 -0.2 -0.3 -0.2 -0.3 -0.2 -0.3" ctrl="0.5 -0.3 0.5 -0.3 0.5 -0.3 -0.2 -0.3 -0.2 -0.3 -0.2 -0.3"/>
  </keyframe>
</mujoco>
