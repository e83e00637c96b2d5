<!-- Unitree H1 (19 DoF) MuJoCo scene for libhdc.
     Written for this project from the public descriptions of docs/robot.md "H1 facts" (joint
     table, the H2H / Menagerie inertials, MEN-style primitive collision geometry). Body names = URDF link names,
     joint names = URDF joint names, actuators named like their joints, in URDF joint order.
     Actuators are plain motors (ctrl = joint torque, ctrlrange = ± effort limit): the PD law
     tau = kp (a - q) - kd qd runs in the adapter, not in MuJoCo. -->
<mujoco model="unitree_h1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" gravity="0 0 -9.81"/>
  <size njmax="500" nconmax="200"/>

  <default>
    <joint damping="1" armature="0.1" frictionloss="0"/>
    <geom type="capsule" contype="1" conaffinity="1" condim="3" friction="1 0.005 0.0001" rgba="0.7 0.7 0.75 1"/>
    <motor ctrllimited="true"/>
    <site size="0.01" rgba="1 0.3 0.3 1" group="4"/>
    <default class="foot">
      <geom type="capsule" size="0.014" rgba="0.2 0.2 0.2 1" priority="1"/>
    </default>
  </default>

  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.25 0.3 0.35" rgb2="0.35 0.4 0.45"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid"/>
    <body name="pelvis" pos="0 0 0.98">
      <freejoint name="floating_base"/>
      <inertial pos="-0.0002 4e-05 -0.04522" mass="5.39" fullinertia="0.044582 0.0082464 0.049021 8.7034e-05 -1.9893e-05 4.021e-06"/>
      <site name="pelvis" pos="0 0 0"/>
      <body name="left_hip_yaw_link" pos="0 0.0875 -0.1742">
        <inertial pos="-0.04923 0.0001 0.0072" mass="2.244" fullinertia="0.0025731 0.0030444 0.0022883 9.159e-06 -0.00051948 1.949e-06"/>
        <joint name="left_hip_yaw_joint" axis="0 0 1" range="-0.43 0.43"/>
        <geom name="left_hip_yaw" type="cylinder" size="0.06 0.035" pos="-0.067 0 0" quat="0.707107 0 0.707107 0"/>
        <body name="left_hip_roll_link" pos="0.039468 0 0">
          <inertial pos="-0.0058 -0.00319 -9e-05" mass="2.232" fullinertia="0.0020603 0.0022482 0.0024323 3.2115e-05 2.878e-06 -7.813e-06"/>
          <joint name="left_hip_roll_joint" axis="1 0 0" range="-0.43 0.43"/>
          <geom name="left_hip_roll" type="cylinder" size="0.05 0.03" pos="0 -0.02 0" quat="0.707107 0.707107 0 0"/>
          <body name="left_hip_pitch_link" pos="0 0.11536 0">
            <inertial pos="0.00746 -0.02346 -0.08193" mass="4.152" fullinertia="0.082618 0.081579 0.0060081 -0.00066654 0.0040725 0.0072024"/>
            <joint name="left_hip_pitch_joint" axis="0 1 0" range="-1.57 1.57"/>
            <geom name="left_thigh_front" type="capsule" size="0.03" fromto="0.02 0 -0.4 -0.02 0 0.02"/>
            <geom name="left_thigh_back" type="capsule" size="0.03" fromto="0.02 0 -0.4 0.02 0 0.02"/>
            <geom name="left_hip_pitch" type="cylinder" size="0.05 0.02" pos="0 -0.07 0" quat="0.707107 0.707107 0 0"/>
            <body name="left_knee_link" pos="0 0 -0.4">
              <inertial pos="-0.00136 -0.00512 -0.1384" mass="1.721" fullinertia="0.012205 0.012509 0.0020629 -6.8431e-05 0.0010862 0.00022549"/>
              <joint name="left_knee_joint" axis="0 1 0" range="-0.26 2.05"/>
              <geom name="left_shin" type="capsule" size="0.025" fromto="0.02 0 -0.4 0.02 0 0"/>
              <geom name="left_knee" type="sphere" size="0.05" pos="0 0 -0.115"/>
              <body name="left_ankle_link" pos="0 0 -0.4">
                <inertial pos="0.06722 0.00015 -0.04497" mass="0.446" fullinertia="0.00025669 0.0022082 0.0021474 4.197e-06 0.00028656 -2.869e-06"/>
                <joint name="left_ankle_joint" axis="0 1 0" range="-0.87 0.52"/>
                <!-- sole: lowest points of the heel and toe bars lie 0.07 m below the ankle frame -->
                <geom name="left_foot_heel" class="foot" fromto="-0.04 -0.025 -0.056 -0.04 0.025 -0.056"/>
                <geom name="left_foot_arch" class="foot" fromto="-0.035 0 -0.05 0.13 0 -0.05"/>
                <geom name="left_foot_toe" class="foot" fromto="0.14 -0.03 -0.056 0.14 0.03 -0.056"/>
                <site name="left_sole" pos="0.05 0 -0.07"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="right_hip_yaw_link" pos="0 -0.0875 -0.1742">
        <inertial pos="-0.04923 -0.0001 0.0072" mass="2.244" fullinertia="0.0025731 0.0030444 0.0022883 -9.159e-06 -0.00051948 -1.949e-06"/>
        <joint name="right_hip_yaw_joint" axis="0 0 1" range="-0.43 0.43"/>
        <geom name="right_hip_yaw" type="cylinder" size="0.06 0.035" pos="-0.067 0 0" quat="0.707107 0 0.707107 0"/>
        <body name="right_hip_roll_link" pos="0.039468 0 0">
          <inertial pos="-0.0058 0.00319 -9e-05" mass="2.232" fullinertia="0.0020603 0.0022482 0.0024323 -3.2115e-05 2.878e-06 7.813e-06"/>
          <joint name="right_hip_roll_joint" axis="1 0 0" range="-0.43 0.43"/>
          <geom name="right_hip_roll" type="cylinder" size="0.05 0.03" pos="0 0.02 0" quat="0.707107 0.707107 0 0"/>
          <body name="right_hip_pitch_link" pos="0 -0.11536 0">
            <inertial pos="0.00746 0.02346 -0.08193" mass="4.152" fullinertia="0.082618 0.081579 0.0060081 0.00066654 0.0040725 -0.0072024"/>
            <joint name="right_hip_pitch_joint" axis="0 1 0" range="-1.57 1.57"/>
            <geom name="right_thigh_front" type="capsule" size="0.03" fromto="0.02 0 -0.4 -0.02 0 0.02"/>
            <geom name="right_thigh_back" type="capsule" size="0.03" fromto="0.02 0 -0.4 0.02 0 0.02"/>
            <geom name="right_hip_pitch" type="cylinder" size="0.05 0.02" pos="0 0.07 0" quat="0.707107 0.707107 0 0"/>
            <body name="right_knee_link" pos="0 0 -0.4">
              <inertial pos="-0.00136 0.00512 -0.1384" mass="1.721" fullinertia="0.012205 0.012509 0.0020629 6.8431e-05 0.0010862 -0.00022549"/>
              <joint name="right_knee_joint" axis="0 1 0" range="-0.26 2.05"/>
              <geom name="right_shin" type="capsule" size="0.025" fromto="0.02 0 -0.4 0.02 0 0"/>
              <geom name="right_knee" type="sphere" size="0.05" pos="0 0 -0.115"/>
              <body name="right_ankle_link" pos="0 0 -0.4">
                <inertial pos="0.06722 -0.00015 -0.04497" mass="0.446" fullinertia="0.00025669 0.0022082 0.0021474 -4.197e-06 0.00028656 2.869e-06"/>
                <joint name="right_ankle_joint" axis="0 1 0" range="-0.87 0.52"/>
                <!-- sole: lowest points of the heel and toe bars lie 0.07 m below the ankle frame -->
                <geom name="right_foot_heel" class="foot" fromto="-0.04 -0.025 -0.056 -0.04 0.025 -0.056"/>
                <geom name="right_foot_arch" class="foot" fromto="-0.035 0 -0.05 0.13 0 -0.05"/>
                <geom name="right_foot_toe" class="foot" fromto="0.14 -0.03 -0.056 0.14 0.03 -0.056"/>
                <site name="right_sole" pos="0.05 0 -0.07"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <body name="torso_link" pos="0 0 0">
        <inertial pos="0.000489 0.002797 0.20484" mass="17.789" fullinertia="0.4873 0.40963 0.12785 -0.00053763 0.0020276 -0.00074582"/>
        <joint name="torso_joint" axis="0 0 1" range="-2.35 2.35"/>
        <geom name="head" type="capsule" size="0.06" fromto="0.05 0 0.68 0.05 0 0.6"/>
        <geom name="helmet" type="sphere" size="0.073" pos="0.045 0 0.68"/>
        <geom name="torso" type="box" size="0.07 0.1 0.22" pos="0 0 0.25"/>
        <geom name="hip" type="capsule" size="0.05" fromto="0 -0.1 -0.05 0 0.1 -0.05"/>
        <site name="imu" pos="-0.04452 -0.01891 0.27756"/>
        <body name="left_shoulder_pitch_link" pos="0.0055 0.15535 0.42999" quat="0.976296 0.216438 0 0">
          <inertial pos="0.005045 0.053657 -0.015715" mass="1.033" fullinertia="0.0012985 0.00087279 0.00097338 -1.7333e-05 8.683e-06 3.9656e-05"/>
          <joint name="left_shoulder_pitch_joint" axis="0 1 0" range="-2.87 2.87"/>
          <body name="left_shoulder_roll_link" pos="-0.0055 0.0565 -0.0165" quat="0.976296 -0.216438 0 0">
            <inertial pos="0.000679 0.00115 -0.094076" mass="0.793" fullinertia="0.0015742 0.0016973 0.0010183 2.298e-06 -7.2265e-05 -6.3691e-05"/>
            <joint name="left_shoulder_roll_joint" axis="1 0 0" range="-0.34 3.11"/>
            <geom name="left_shoulder" type="capsule" size="0.04" fromto="0 0.01 0.008 0 -0.07 -0.02"/>
            <body name="left_shoulder_yaw_link" pos="0 0 -0.1343">
              <inertial pos="0.01365 0.002767 -0.16266" mass="0.839" fullinertia="0.003664 0.0040789 0.00066383 -1.0671e-05 0.00034733 7.0213e-05"/>
              <joint name="left_shoulder_yaw_joint" axis="0 0 1" range="-1.3 4.45"/>
              <geom name="left_upper_arm" type="capsule" size="0.03" fromto="0 0 0.15 0 0 -0.2"/>
              <body name="left_elbow_link" pos="0.0185 0 -0.198">
                <inertial pos="0.15908 -0.000144 -0.015776" mass="0.669" fullinertia="0.00042388 0.0060062 0.0060023 -3.6086e-05 0.00029293 4.664e-06"/>
                <joint name="left_elbow_joint" axis="0 1 0" range="-1.25 2.61"/>
                <geom name="left_forearm" type="capsule" size="0.025" fromto="0 0 0 0.28 0 -0.015"/>
                <geom name="left_hand" type="sphere" size="0.033" pos="0.28 0 -0.015"/>
                <site name="left_hand" pos="0.3 0 0"/>
              </body>
            </body>
          </body>
        </body>
        <body name="right_shoulder_pitch_link" pos="0.0055 -0.15535 0.42999" quat="0.976296 -0.216438 0 0">
          <inertial pos="0.005045 -0.053657 -0.015715" mass="1.033" fullinertia="0.0012985 0.00087279 0.00097338 1.7333e-05 8.683e-06 -3.9656e-05"/>
          <joint name="right_shoulder_pitch_joint" axis="0 1 0" range="-2.87 2.87"/>
          <body name="right_shoulder_roll_link" pos="-0.0055 -0.0565 -0.0165" quat="0.976296 0.216438 0 0">
            <inertial pos="0.000679 -0.00115 -0.094076" mass="0.793" fullinertia="0.0015742 0.0016973 0.0010183 -2.298e-06 -7.2265e-05 6.3691e-05"/>
            <joint name="right_shoulder_roll_joint" axis="1 0 0" range="-3.11 0.34"/>
            <geom name="right_shoulder" type="capsule" size="0.04" fromto="0 -0.01 0.008 0 0.07 -0.02"/>
            <body name="right_shoulder_yaw_link" pos="0 0 -0.1343">
              <inertial pos="0.01365 -0.002767 -0.16266" mass="0.839" fullinertia="0.003664 0.0040789 0.00066383 1.0671e-05 0.00034733 -7.0213e-05"/>
              <joint name="right_shoulder_yaw_joint" axis="0 0 1" range="-4.45 1.3"/>
              <geom name="right_upper_arm" type="capsule" size="0.03" fromto="0 0 0.15 0 0 -0.2"/>
              <body name="right_elbow_link" pos="0.0185 0 -0.198">
                <inertial pos="0.15908 0.000144 -0.015776" mass="0.669" fullinertia="0.00042388 0.0060062 0.0060023 3.6086e-05 0.00029293 -4.664e-06"/>
                <joint name="right_elbow_joint" axis="0 1 0" range="-1.25 2.61"/>
                <geom name="right_forearm" type="capsule" size="0.025" fromto="0 0 0 0.28 0 -0.015"/>
                <geom name="right_hand" type="sphere" size="0.033" pos="0.28 0 -0.015"/>
                <site name="right_hand" pos="0.3 0 0"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- the shoulder capsules overlap the torso box by construction -->
    <exclude body1="torso_link" body2="left_shoulder_roll_link"/>
    <exclude body1="torso_link" body2="right_shoulder_roll_link"/>
  </contact>

  <actuator>
    <motor name="left_hip_yaw_joint" joint="left_hip_yaw_joint" ctrlrange="-200 200"/>
    <motor name="left_hip_roll_joint" joint="left_hip_roll_joint" ctrlrange="-200 200"/>
    <motor name="left_hip_pitch_joint" joint="left_hip_pitch_joint" ctrlrange="-200 200"/>
    <motor name="left_knee_joint" joint="left_knee_joint" ctrlrange="-300 300"/>
    <motor name="left_ankle_joint" joint="left_ankle_joint" ctrlrange="-40 40"/>
    <motor name="right_hip_yaw_joint" joint="right_hip_yaw_joint" ctrlrange="-200 200"/>
    <motor name="right_hip_roll_joint" joint="right_hip_roll_joint" ctrlrange="-200 200"/>
    <motor name="right_hip_pitch_joint" joint="right_hip_pitch_joint" ctrlrange="-200 200"/>
    <motor name="right_knee_joint" joint="right_knee_joint" ctrlrange="-300 300"/>
    <motor name="right_ankle_joint" joint="right_ankle_joint" ctrlrange="-40 40"/>
    <motor name="torso_joint" joint="torso_joint" ctrlrange="-200 200"/>
    <motor name="left_shoulder_pitch_joint" joint="left_shoulder_pitch_joint" ctrlrange="-40 40"/>
    <motor name="left_shoulder_roll_joint" joint="left_shoulder_roll_joint" ctrlrange="-40 40"/>
    <motor name="left_shoulder_yaw_joint" joint="left_shoulder_yaw_joint" ctrlrange="-18 18"/>
    <motor name="left_elbow_joint" joint="left_elbow_joint" ctrlrange="-18 18"/>
    <motor name="right_shoulder_pitch_joint" joint="right_shoulder_pitch_joint" ctrlrange="-40 40"/>
    <motor name="right_shoulder_roll_joint" joint="right_shoulder_roll_joint" ctrlrange="-40 40"/>
    <motor name="right_shoulder_yaw_joint" joint="right_shoulder_yaw_joint" ctrlrange="-18 18"/>
    <motor name="right_elbow_joint" joint="right_elbow_joint" ctrlrange="-18 18"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
  </sensor>

  <keyframe>
    <!-- home: pelvis at 0.98 m, soles flat on the floor; legs (0, 0, -0.4, 0.8, -0.4) -->
    <key name="home" qpos="0 0 0.98 1 0 0 0  0 0 -0.4 0.8 -0.4  0 0 -0.4 0.8 -0.4  0  0 0 0 0  0 0 0 0"/>
  </keyframe>
</mujoco>
