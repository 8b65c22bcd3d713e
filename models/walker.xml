<!--
  mjwalker biped: a torso on a planar root (slide x, slide z, no pitch) and two legs, each a hip
  pitch hinge and a knee hinge driven by position actuators. Lengths in metres, masses in kg,
  angles in radians. Hinge axes point along -y, so a positive hip angle swings the leg forward
  (+x, the way the robot faces) and a negative knee angle folds the shin back, as a human knee does.

  The leg poses of mjwalker.table are set as "leg angle + knee bend": with thigh and shin of equal
  length L, hip = th + a and knee = -2a put the foot on the line at angle th from the vertical, at
  distance 2 L cos(a) from the hip (mjwalker/poses.py has the numbers).
-->
<mujoco model="mjwalker biped">
  <compiler angle="radian" autolimits="true"/>

  <!-- Contact, chosen by measurement (mjwalker fidelity, docs/physics.md "Contact and timing, chosen by measurement"):
       - friction 1 on the feet and on the floor (scene.xml), since MuJoCo takes the larger of the two;
       - an elliptic cone with impratio 10 makes the friction constraint stiffer than the normal one.
         Where friction is tight (0.6, walking 5 degrees uphill) a stance foot creeps 1.8 mm net
         per push, against 2.8 mm at impratio 1 and 6.3 mm with the pyramidal cone, with which the
         body also flies 1.2% of the walk;
       - solref 5 ms (on feet and floor; MuJoCo mixes the two) against the default 20 ms keeps feet
         within 0.6 mm of the floor surface instead of 2.5 mm, and a stance foot slides 4 mm per
         push instead of 16 mm.
       A 1 ms step converges: halving it twice moves the walk's speed by under 0.1%. At 2 ms a
       stance foot chatters 8 mm per push. -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="walker">
      <geom contype="0" conaffinity="0" group="2" rgba="0.7 0.5 0.3 1"/>
      <joint damping="0.5" armature="0.01"/>
      <!-- Stiff enough that a stance leg sags under the body by under 0.01 rad, damped enough
           that the servo does not overshoot when a push starts. -->
      <position kp="1500" kv="35" forcerange="-150 150"/>
      <default class="hip">
        <joint range="-1.5 1.5"/>
        <position ctrlrange="-1.5 1.5"/>
      </default>
      <default class="knee">
        <joint range="-2.4 0.1"/>
        <position ctrlrange="-2.4 0.1"/>
      </default>
      <default class="thigh">
        <geom type="capsule" size="0.03" fromto="0 0 0 0 0 -0.25" mass="0.15"/>
      </default>
      <default class="shin">
        <geom type="capsule" size="0.025" fromto="0 0 0 0 0 -0.25" mass="0.1"/>
      </default>
      <default class="foot">
        <!-- Only feet (and the torso) touch the floor. Light legs under a heavy torso keep the
             reaction of a swinging leg small. -->
        <geom type="sphere" size="0.03" pos="0 0 -0.25" mass="0.05" contype="1" conaffinity="1"
              condim="3" friction="1 0.005 0.0001" solref="0.005 1" group="2"/>
      </default>
      <default class="foot_touch">
        <!-- A touch sensor's zone: the foot sphere and a 2 mm shell round it. Group 5 is hidden
             in MuJoCo's renderer and viewer by default, so pictures stay as they were. -->
        <site type="sphere" size="0.032" pos="0 0 -0.25" group="5"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="torso" pos="0 0 0.5" childclass="walker">
      <joint name="rootx" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <joint name="rootz" type="slide" axis="0 0 1" damping="0" armature="0"/>
      <site name="torso" group="5"/>
      <geom name="torso" type="box" size="0.15 0.12 0.05" pos="0 0 0.05" mass="4"
            contype="1" conaffinity="1" rgba="0.3 0.4 0.6 1"/>
      <!-- The torso's touch zone: its box and a 2 mm shell round it. -->
      <site name="torso_touch" type="box" size="0.152 0.122 0.052" pos="0 0 0.05" group="5"/>
      <geom name="nose" type="sphere" size="0.03" pos="0.16 0 0.05" mass="0" rgba="0.9 0.9 0.9 1"/>
      <!-- The tracking camera lives in the torso: MJCF cameras track the body they are in. -->
      <camera name="side" pos="0 -1.6 0.05" xyaxes="1 0 0 0 0.1 1" mode="trackcom"/>
      <body name="right_thigh" pos="0 -0.08 0">
        <joint name="right_hip" class="hip" axis="0 -1 0"/>
        <geom name="right_thigh" class="thigh" rgba="0.85 0.3 0.25 1"/>
        <body name="right_shin" pos="0 0 -0.25">
          <joint name="right_knee" class="knee" axis="0 -1 0"/>
          <geom name="right_shin" class="shin" rgba="0.85 0.3 0.25 1"/>
          <geom name="right_foot" class="foot" rgba="0.5 0.15 0.1 1"/>
          <site name="right_foot" class="foot_touch"/>
        </body>
      </body>
      <body name="left_thigh" pos="0 0.08 0">
        <joint name="left_hip" class="hip" axis="0 -1 0"/>
        <geom name="left_thigh" class="thigh" rgba="0.25 0.45 0.85 1"/>
        <body name="left_shin" pos="0 0 -0.25">
          <joint name="left_knee" class="knee" axis="0 -1 0"/>
          <geom name="left_shin" class="shin" rgba="0.25 0.45 0.85 1"/>
          <geom name="left_foot" class="foot" rgba="0.1 0.2 0.5 1"/>
          <site name="left_foot" class="foot_touch"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="right_hip" class="hip" joint="right_hip"/>
    <position name="right_knee" class="knee" joint="right_knee"/>
    <position name="left_hip" class="hip" joint="left_hip"/>
    <position name="left_knee" class="knee" joint="left_knee"/>
  </actuator>

  <!-- Measurements, each named after what it measures. Sensors are computed in mj_step's forward
       pass, before integration: after a step they describe the state the step started from, one
       step behind qpos/qvel (mjwalker.body.Body reads the torso and the joint angles from qpos for
       that reason). They do not change the dynamics: the physics is bit-identical with or
       without them. No accelerometer: it makes every step compute the bodies' accelerations and
       forces (mj_rnePostConstraint), 5% of the step's time. -->
  <sensor>
    <touch name="right_foot_touch" site="right_foot"/>
    <touch name="left_foot_touch" site="left_foot"/>
    <framepos name="torso_pos" objtype="site" objname="torso"/>
    <framelinvel name="torso_linvel" objtype="site" objname="torso"/>
    <jointpos name="right_hip_pos" joint="right_hip"/>
    <jointpos name="right_knee_pos" joint="right_knee"/>
    <jointpos name="left_hip_pos" joint="left_hip"/>
    <jointpos name="left_knee_pos" joint="left_knee"/>
    <jointvel name="right_hip_vel" joint="right_hip"/>
    <jointvel name="right_knee_vel" joint="right_knee"/>
    <jointvel name="left_hip_vel" joint="left_hip"/>
    <jointvel name="left_knee_vel" joint="left_knee"/>
    <actuatorfrc name="right_hip_frc" actuator="right_hip"/>
    <actuatorfrc name="right_knee_frc" actuator="right_knee"/>
    <actuatorfrc name="left_hip_frc" actuator="left_hip"/>
    <actuatorfrc name="left_knee_frc" actuator="left_knee"/>
    <!-- For the per-action physics figures (mjwalker.body.ActionPhysics): whether the torso
         touches the floor, and each foot's velocity, from which its contact point's slip. -->
    <touch name="torso_touch" site="torso_touch"/>
    <framelinvel name="right_foot_linvel" objtype="site" objname="right_foot"/>
    <frameangvel name="right_foot_angvel" objtype="site" objname="right_foot"/>
    <framelinvel name="left_foot_linvel" objtype="site" objname="left_foot"/>
    <frameangvel name="left_foot_angvel" objtype="site" objname="left_foot"/>
  </sensor>

  <keyframe>
    <!-- state 3 of mjwalker.table: right leg down & forward, left leg down & back, on the floor -->
    <key name="home" qpos="0 -0.0056 0.5 -0.3 -0.2 -0.3" ctrl="0.5 -0.3 -0.2 -0.3"/>
  </keyframe>
</mujoco>
