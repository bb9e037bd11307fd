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
{BODY}
  </worldbody>

  <actuator>
{ACTUATORS}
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
{TORQUES}
  </sensor>
</mujoco>
