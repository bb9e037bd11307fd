<!--
  MIT Humanoid for MuJoCo, written for this project (tools/write_mjcf.py) from the figures of FLD's
  humanoid_R_sf.urdf (mit-biomimetics/fld, resources/robots/mit_humanoid/urdf/):
  link frames (joint origins), joint axes and ranges, inertials, effort limits and the
  collision primitives of the "R_sf" variant (one box per foot, a cylinder per hand, a
  box on the torso). Visual geoms are primitive capsules along the links (group 1, no
  contact). Names are the URDF's: joints left_hip_yaw ... right_elbow, bodies base,
  left_foot, right_foot, ...

  Choices:
  - Free base on "base" (the dataset's base pose is this body's frame); 24.25 kg in all.
  - Foot inertia. The URDF gives the foot iyy = 0.08 kg m^2, ~100x its other axes
    (ixx 9.2e-5, izz 7.7e-4). MuJoCo rejects it (A + B >= C fails). We keep iyy = 0.08,
    the pitch inertia that Isaac Gym simulated for the paper and that the ankle, knee
    and hip-pitch actuators work against, and raise ixx and izz to 0.04, the smallest
    equal values that make the tensor physical. (MuJoCo's balanceinertia would give
    0.027 on every axis, lowering the pitch inertia by 3x.)
  - Actuators: position servos, torque = kp (target - q) - kv qdot, with the paper's
    gains, (30, 5) on the legs and (40, 5) on the arms; the URDF's effort limits are the
    joints' actuator force limits (hip yaw/abad 34, hip pitch 72, knee 144, ankle 68,
    shoulders 34, elbow 55 N m). Joint ranges are the URDF's.
  - dt 0.005 s with the implicitfast integrator (the env applies 4 physics steps per
    50 Hz policy step); flat ground.
  - Sensors: IMU at the base origin (orientation, gyro, velocimeter, accelerometer), touch
    on each foot's sole box and on the torso box (the base-contact termination), the
    world positions of the feet and hands (the tracking terminations), and the force of
    every actuator (the applied, clamped joint torque) in actuator order.
-->
<mujoco model="mit_humanoid">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast"/>

  <default>
    <joint damping="0" armature="0" frictionloss="0"/>
    <geom contype="1" conaffinity="1" friction="1.0 0.005 0.0001" rgba="0.6 0.6 0.65 1"/>
    <default class="visual">
      <geom type="capsule" size="0.025" contype="0" conaffinity="0" group="1" density="0"
            rgba="0.35 0.45 0.6 1"/>
    </default>
    <default class="foot">
      <geom type="box" rgba="0.2 0.2 0.2 1"/>
    </default>
    <default class="hand">
      <geom type="cylinder" rgba="0.2 0.2 0.2 1"/>
    </default>
    <default class="leg">
      <position kp="30" kv="5"/>
    </default>
    <default class="arm">
      <position kp="40" kv="5"/>
    </default>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512"
             rgb1="0.25 0.28 0.32" rgb2="0.32 0.35 0.4"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid"/>
    <body name="base" pos="0 0 0.7">
      <freejoint name="base"/>
      <inertial pos="0.009598 0.000935 0.151714" mass="7.95405" fullinertia="0.168459 0.101358 0.091754 0.000124 0.006493 0.000278"/>
      <geom name="torso" type="box" pos="0.023 0 0.08" size="0.075 0.15 0.175" rgba="0.45 0.5 0.6 1"/>
      <site name="torso" type="box" pos="0.023 0 0.08" size="0.077 0.152 0.177"/>
      <site name="imu" pos="0 0 0"/>
      <body name="left_hip_yaw" pos="0 0.082 0" euler="0 -0.174533 0">
        <joint name="left_hip_yaw" axis="0 0 -1" range="-3 3" actuatorfrcrange="-34 34"/>
        <inertial pos="-0.065362 -0.000128 -0.063947" mass="0.842752" fullinertia="0.001502 0.001361 0.00117 4e-06 0.000533 0"/>
        <geom class="visual" fromto="0 0 0 -0.06435 0 -0.07499"/>
        <body name="left_hip_abad" pos="-0.06435 0 -0.07499" euler="0 0.436332 0">
          <joint name="left_hip_abad" axis="1 0 0" range="-3 3" actuatorfrcrange="-34 34"/>
          <inertial pos="0.067579 -0.013035 0.000132" mass="1.19963" fullinertia="0.001745 0.003338 0.001951 3e-06 -8.2e-05 -1e-05"/>
          <geom class="visual" fromto="0 0 0 0.08837 -0.00284 -0.01385"/>
          <body name="left_upper_leg" pos="0.08837 -0.00284 -0.01385" euler="0 -0.261799 0">
            <joint name="left_hip_pitch" axis="0 1 0" range="-3 3" actuatorfrcrange="-72 72"/>
            <inertial pos="-0.0011 0.026032 -0.078842" mass="2.63479" fullinertia="0.024489 0.026049 0.003812 6.8e-05 0.000512 0.002657"/>
            <geom class="visual" fromto="0 0 0 -0.01306 0 -0.24916"/>
            <body name="left_lower_leg" pos="-0.01306 0 -0.24916">
              <joint name="left_knee" axis="0 1 0" range="0 3" actuatorfrcrange="-144 144"/>
              <inertial pos="0.005232 0.000457 -0.131581" mass="0.346291" fullinertia="0.002952 0.002943 0.000238 0 8.3e-05 3.3e-05"/>
              <geom class="visual" fromto="0 0 0 0 0 -0.2785"/>
              <body name="left_foot" pos="0 0 -0.2785">
                <joint name="left_ankle" axis="0 1 0" range="-1.5 1.5" actuatorfrcrange="-68 68"/>
                <inertial pos="0.022696 0 -0.013879" mass="0.279583" fullinertia="0.04 0.08 0.04 0 -5.4e-05 0"/>
                <geom name="left_foot" class="foot" pos="0.03 0 -0.03" euler="1.57079 0 0" size="0.1 0.01 0.02"/>
                <site name="left_foot" type="box" pos="0.03 0 -0.03" euler="1.57079 0 0" size="0.102 0.012 0.022"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_yaw" pos="0 -0.082 0" euler="0 -0.174533 0">
        <joint name="right_hip_yaw" axis="0 0 1" range="-3 3" actuatorfrcrange="-34 34"/>
        <inertial pos="-0.065362 0.000128 -0.063947" mass="0.842752" fullinertia="0.001502 0.001361 0.00117 -4e-06 -0.000533 0"/>
        <geom class="visual" fromto="0 0 0 -0.06435 0 -0.07499"/>
        <body name="right_hip_abad" pos="-0.06435 0 -0.07499" euler="0 0.436332 0">
          <joint name="right_hip_abad" axis="-1 0 0" range="-3 3" actuatorfrcrange="-34 34"/>
          <inertial pos="0.067579 0.013035 0.000132" mass="1.19963" fullinertia="0.001745 0.003338 0.001951 -3e-06 8.2e-05 -1e-05"/>
          <geom class="visual" fromto="0 0 0 0.08837 0.00284 -0.01385"/>
          <body name="right_upper_leg" pos="0.08837 0.00284 -0.01385" euler="0 -0.261799 0">
            <joint name="right_hip_pitch" axis="0 1 0" range="-3 3" actuatorfrcrange="-72 72"/>
            <inertial pos="-0.0011 -0.026032 -0.078842" mass="2.63479" fullinertia="0.024489 0.026049 0.003812 -6.8e-05 -0.000512 0.002657"/>
            <geom class="visual" fromto="0 0 0 -0.01306 0 -0.24916"/>
            <body name="right_lower_leg" pos="-0.01306 0 -0.24916">
              <joint name="right_knee" axis="0 1 0" range="0 3" actuatorfrcrange="-144 144"/>
              <inertial pos="0.005232 -0.000457 -0.131581" mass="0.346291" fullinertia="0.002952 0.002943 0.000238 0 -8.3e-05 3.3e-05"/>
              <geom class="visual" fromto="0 0 0 0 0 -0.2785"/>
              <body name="right_foot" pos="0 0 -0.2785">
                <joint name="right_ankle" axis="0 1 0" range="-1.5 1.5" actuatorfrcrange="-68 68"/>
                <inertial pos="0.022696 0 -0.013879" mass="0.279583" fullinertia="0.04 0.08 0.04 0 5.4e-05 0"/>
                <geom name="right_foot" class="foot" pos="0.03 0 -0.03" euler="1.57079 0 0" size="0.1 0.01 0.02"/>
                <site name="right_foot" type="box" pos="0.03 0 -0.03" euler="1.57079 0 0" size="0.102 0.012 0.022"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="left_shoulder" pos="0.01911 0.17608 0.30392">
        <joint name="left_shoulder_pitch" axis="0 1 0" range="-3 3" actuatorfrcrange="-34 34"/>
        <inertial pos="0.009518 0.053027 6e-05" mass="0.788506" fullinertia="0.001363 0.000759 0.000866 2.4e-05 -2e-06 1e-06"/>
        <geom class="visual" fromto="0 0 0 0 0.0576 0"/>
        <body name="left_shoulder_2" pos="0 0.0576 0">
          <joint name="left_shoulder_abad" axis="1 0 0" range="-3 3" actuatorfrcrange="-34 34"/>
          <inertial pos="0.000117 0.000122 -0.082758" mass="0.801249" fullinertia="0.001136 0.001175 0.001241 1e-06 1.6e-05 1e-06"/>
          <geom class="visual" fromto="0 0 0 0 0 -0.1025"/>
          <body name="left_upper_arm" pos="0 0 -0.1025">
            <joint name="left_shoulder_yaw" axis="0 0 -1" range="-3 3" actuatorfrcrange="-34 34"/>
            <inertial pos="-7.3e-05 -0.016471 -0.06321" mass="0.905588" fullinertia="0.001353 0.001804 0.000796 2e-06 1e-06 -6.1e-05"/>
            <geom class="visual" fromto="0 0 0 0 0 -0.1575"/>
            <body name="left_lower_arm" pos="0 0 -0.1575">
              <joint name="left_elbow" axis="0 1 0" range="-3 3" actuatorfrcrange="-55 55"/>
              <inertial pos="-0.007103 -7.3e-05 -0.099203" mass="0.34839" fullinertia="0.0034 0.003453 7.8e-05 0 -4.9e-05 -2e-06"/>
              <geom class="visual" fromto="0 0 0 0 0 -0.27"/>
              <body name="left_hand" pos="0 0 -0.27">
                <inertial pos="0 0 0" mass="0.001" diaginertia="1e-9 1e-9 1e-9"/>
                <geom name="left_hand" class="hand" euler="1.57079 0 0" size="0.025 0.0075"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_shoulder" pos="0.01911 -0.17608 0.30392">
        <joint name="right_shoulder_pitch" axis="0 1 0" range="-3 3" actuatorfrcrange="-34 34"/>
        <inertial pos="0.009518 -0.053027 6e-05" mass="0.788506" fullinertia="0.001363 0.000759 0.000866 -2.4e-05 2e-06 1e-06"/>
        <geom class="visual" fromto="0 0 0 0 -0.0576 0"/>
        <body name="right_shoulder_2" pos="0 -0.0576 0">
          <joint name="right_shoulder_abad" axis="-1 0 0" range="-3 3" actuatorfrcrange="-34 34"/>
          <inertial pos="0.000117 -0.000122 -0.082758" mass="0.801249" fullinertia="0.001136 0.001175 0.001241 -1e-06 -1.6e-05 1e-06"/>
          <geom class="visual" fromto="0 0 0 0 0 -0.1025"/>
          <body name="right_upper_arm" pos="0 0 -0.1025">
            <joint name="right_shoulder_yaw" axis="0 0 1" range="-3 3" actuatorfrcrange="-34 34"/>
            <inertial pos="-7.3e-05 0.016471 -0.06321" mass="0.905588" fullinertia="0.001353 0.001804 0.000796 -2e-06 -1e-06 -6.1e-05"/>
            <geom class="visual" fromto="0 0 0 0 0 -0.1575"/>
            <body name="right_lower_arm" pos="0 0 -0.1575">
              <joint name="right_elbow" axis="0 1 0" range="-3 3" actuatorfrcrange="-55 55"/>
              <inertial pos="-0.007103 -7.3e-05 -0.099203" mass="0.34839" fullinertia="0.0034 0.003453 7.8e-05 0 -4.9e-05 -2e-06"/>
              <geom class="visual" fromto="0 0 0 0 0 -0.27"/>
              <body name="right_hand" pos="0 0 -0.27">
                <inertial pos="0 0 0" mass="0.001" diaginertia="1e-9 1e-9 1e-9"/>
                <geom name="right_hand" class="hand" euler="1.57079 0 0" size="0.025 0.0075"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="left_hip_yaw" joint="left_hip_yaw" class="leg"/>
    <position name="left_hip_abad" joint="left_hip_abad" class="leg"/>
    <position name="left_hip_pitch" joint="left_hip_pitch" class="leg"/>
    <position name="left_knee" joint="left_knee" class="leg"/>
    <position name="left_ankle" joint="left_ankle" class="leg"/>
    <position name="right_hip_yaw" joint="right_hip_yaw" class="leg"/>
    <position name="right_hip_abad" joint="right_hip_abad" class="leg"/>
    <position name="right_hip_pitch" joint="right_hip_pitch" class="leg"/>
    <position name="right_knee" joint="right_knee" class="leg"/>
    <position name="right_ankle" joint="right_ankle" class="leg"/>
    <position name="left_shoulder_pitch" joint="left_shoulder_pitch" class="arm"/>
    <position name="left_shoulder_abad" joint="left_shoulder_abad" class="arm"/>
    <position name="left_shoulder_yaw" joint="left_shoulder_yaw" class="arm"/>
    <position name="left_elbow" joint="left_elbow" class="arm"/>
    <position name="right_shoulder_pitch" joint="right_shoulder_pitch" class="arm"/>
    <position name="right_shoulder_abad" joint="right_shoulder_abad" class="arm"/>
    <position name="right_shoulder_yaw" joint="right_shoulder_yaw" class="arm"/>
    <position name="right_elbow" joint="right_elbow" class="arm"/>
  </actuator>

  <sensor>
    <framequat name="base_quat" objtype="site" objname="imu"/>
    <gyro name="base_gyro" site="imu"/>
    <velocimeter name="base_vel" site="imu"/>
    <accelerometer name="base_acc" site="imu"/>
    <touch name="left_foot_touch" site="left_foot"/>
    <touch name="right_foot_touch" site="right_foot"/>
    <touch name="base_touch" site="torso"/>
    <framepos name="left_foot_pos" objtype="xbody" objname="left_foot"/>
    <framepos name="right_foot_pos" objtype="xbody" objname="right_foot"/>
    <framepos name="left_hand_pos" objtype="xbody" objname="left_hand"/>
    <framepos name="right_hand_pos" objtype="xbody" objname="right_hand"/>
    <actuatorfrc name="left_hip_yaw_torque" actuator="left_hip_yaw"/>
    <actuatorfrc name="left_hip_abad_torque" actuator="left_hip_abad"/>
    <actuatorfrc name="left_hip_pitch_torque" actuator="left_hip_pitch"/>
    <actuatorfrc name="left_knee_torque" actuator="left_knee"/>
    <actuatorfrc name="left_ankle_torque" actuator="left_ankle"/>
    <actuatorfrc name="right_hip_yaw_torque" actuator="right_hip_yaw"/>
    <actuatorfrc name="right_hip_abad_torque" actuator="right_hip_abad"/>
    <actuatorfrc name="right_hip_pitch_torque" actuator="right_hip_pitch"/>
    <actuatorfrc name="right_knee_torque" actuator="right_knee"/>
    <actuatorfrc name="right_ankle_torque" actuator="right_ankle"/>
    <actuatorfrc name="left_shoulder_pitch_torque" actuator="left_shoulder_pitch"/>
    <actuatorfrc name="left_shoulder_abad_torque" actuator="left_shoulder_abad"/>
    <actuatorfrc name="left_shoulder_yaw_torque" actuator="left_shoulder_yaw"/>
    <actuatorfrc name="left_elbow_torque" actuator="left_elbow"/>
    <actuatorfrc name="right_shoulder_pitch_torque" actuator="right_shoulder_pitch"/>
    <actuatorfrc name="right_shoulder_abad_torque" actuator="right_shoulder_abad"/>
    <actuatorfrc name="right_shoulder_yaw_torque" actuator="right_shoulder_yaw"/>
    <actuatorfrc name="right_elbow_torque" actuator="right_elbow"/>
  </sensor>
</mujoco>
