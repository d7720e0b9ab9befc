<!--
  Unitree Go1, written for legged_gait from the published physical parameters
  (shared/reference/unitree_go1.md). Primitive geometry only, no meshes.

  Leg order in this file is the paper's: FL, FR, RL, RR (model order = paper order).
  Left-right mirror symmetric (tests/envs/test_mirror.py): every right-leg body is the mirror image of its left twin
  (the reference gives the left legs' COMs, y flipped for the right legs), and the trunk is the reference's trunk
  averaged with its mirror image (its COM 2 mm left of the sagittal plane and its small products of inertia
  dropped; the trunk COM randomization of +-3 cm covers them). See docs/training.md "Left-right symmetry".
  Frames: x forward, y left, z up. Units: SI, radians.
  Actuation: position actuators with the paper's PD gains (kp 20, kv 0.5) and the motor torque limits
  as force ranges, so PD runs inside every physics substep (200 Hz).
  No joint damping: the actuators' kv 0.5 is the paper's Kd (joint damping on top would double it);
  reflected rotor armature (rotor inertia x gear^2); no friction loss (it would add 12 constraint rows
  per world to every solve).
  Collision: robot geoms collide only with the world (contype 1 / conaffinity 0 here; terrain geoms use
  contype 0 / conaffinity 1), so there is no self-collision work.
-->
<mujoco model="go1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" iterations="4" ls_iterations="8" cone="pyramidal" integrator="implicitfast">
    <flag energy="disable"/>
  </option>

  <default>
    <default class="go1">
      <joint armature="0.004026"/>
      <geom contype="1" conaffinity="0" condim="3" friction="0.8 0.02 0.01"/>
      <position kp="20" kv="0.5"/>
      <default class="hip">
        <joint axis="1 0 0" range="-0.863 0.863"/>
        <position ctrlrange="-0.863 0.863" forcerange="-23.7 23.7"/>
      </default>
      <default class="thigh">
        <joint axis="0 1 0" range="-0.686 4.501"/>
        <position ctrlrange="-0.686 4.501" forcerange="-23.7 23.7"/>
      </default>
      <default class="calf">
        <joint axis="0 1 0" range="-2.818 -0.888" armature="0.009059"/>
        <position ctrlrange="-2.818 -0.888" forcerange="-35.55 35.55"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="1" density="0" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="collision_link">
        <geom group="3" density="0" rgba="0.8 0.4 0.1 1"/>
      </default>
      <default class="collision_trunk">
        <geom group="3" density="0" rgba="0.5 0.5 0.55 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.023" group="3" density="0" priority="1" friction="0.8 0.02 0.01" rgba="0.1 0.1 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.33" childclass="go1">
      <freejoint name="root"/>
      <!-- the reference's trunk (COM y 0.002, inertia quat -0.00342088 0.705204 0.000106698 0.708996, diag 0.0716565
           0.0630105 0.0168101) averaged with its mirror image: COM y 0, products of inertia ixy = iyz = 0 -->
      <inertial pos="0.0223 0 -0.0005" mass="5.204"
                fullinertia="0.016812826 0.063009547 0.071654727 0 -0.000294553 0"/>
      <site name="imu" pos="0 0 0" size="0.01"/>
      <geom name="trunk_box" class="collision_trunk" type="box" size="0.125 0.04 0.057"/>
      <geom name="head_box" class="collision_trunk" type="box" size="0.005 0.06 0.05" pos="0.25 0 0"/>
      <geom class="visual" type="cylinder" size="0.058 0.125" pos="0 0.04 0" quat="0.7071068 0 0.7071068 0"/>
      <geom class="visual" type="cylinder" size="0.058 0.125" pos="0 -0.04 0" quat="0.7071068 0 0.7071068 0"/>
      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="-0.0049166 -0.00762615 -8.865e-05" mass="0.680" diaginertia="0.000734064 0.000468438 0.000398719"/>
        <joint name="FL_hip_joint" class="hip"/>
        <geom class="visual" type="cylinder" size="0.046 0.02" quat="0.7071068 0.7071068 0 0"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="-0.00304722 -0.019315 -0.0305004" mass="1.009" diaginertia="0.00478717 0.00460903 0.000709268"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom class="visual" type="capsule" size="0.018" fromto="0 0 0 0 0 -0.213"/>
          <geom name="FL_thigh_geom" class="collision_link" type="capsule" size="0.015" fromto="-0.02 0 0 -0.01 0 -0.18"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.00429862 0.000976676 -0.146197" mass="0.195862" diaginertia="0.00149767 0.00148468 3.58427e-05"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.213"/>
            <geom name="FL_calf_geom" class="collision_link" type="capsule" size="0.01" fromto="0.005 0 -0.02 0.015 0 -0.13"/>
            <geom name="FL_foot" class="foot" pos="0 0 -0.213"/>
            <site name="FL_foot_site" pos="0 0 -0.213" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="-0.0049166 0.00762615 -8.865e-05" mass="0.680" diaginertia="0.000734064 0.000468438 0.000398719"/>
        <joint name="FR_hip_joint" class="hip"/>
        <geom class="visual" type="cylinder" size="0.046 0.02" quat="0.7071068 0.7071068 0 0"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.00304722 0.019315 -0.0305004" mass="1.009" diaginertia="0.00478717 0.00460903 0.000709268"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom class="visual" type="capsule" size="0.018" fromto="0 0 0 0 0 -0.213"/>
          <geom name="FR_thigh_geom" class="collision_link" type="capsule" size="0.015" fromto="-0.02 0 0 -0.01 0 -0.18"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.00429862 -0.000976676 -0.146197" mass="0.195862" diaginertia="0.00149767 0.00148468 3.58427e-05"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.213"/>
            <geom name="FR_calf_geom" class="collision_link" type="capsule" size="0.01" fromto="0.005 0 -0.02 0.015 0 -0.13"/>
            <geom name="FR_foot" class="foot" pos="0 0 -0.213"/>
            <site name="FR_foot_site" pos="0 0 -0.213" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0.0049166 -0.00762615 -8.865e-05" mass="0.680" diaginertia="0.000734064 0.000468438 0.000398719"/>
        <joint name="RL_hip_joint" class="hip"/>
        <geom class="visual" type="cylinder" size="0.046 0.02" quat="0.7071068 0.7071068 0 0"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="-0.00304722 -0.019315 -0.0305004" mass="1.009" diaginertia="0.00478717 0.00460903 0.000709268"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom class="visual" type="capsule" size="0.018" fromto="0 0 0 0 0 -0.213"/>
          <geom name="RL_thigh_geom" class="collision_link" type="capsule" size="0.015" fromto="-0.02 0 0 -0.01 0 -0.18"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.00429862 0.000976676 -0.146197" mass="0.195862" diaginertia="0.00149767 0.00148468 3.58427e-05"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.213"/>
            <geom name="RL_calf_geom" class="collision_link" type="capsule" size="0.01" fromto="0.005 0 -0.02 0.015 0 -0.13"/>
            <geom name="RL_foot" class="foot" pos="0 0 -0.213"/>
            <site name="RL_foot_site" pos="0 0 -0.213" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0.0049166 0.00762615 -8.865e-05" mass="0.680" diaginertia="0.000734064 0.000468438 0.000398719"/>
        <joint name="RR_hip_joint" class="hip"/>
        <geom class="visual" type="cylinder" size="0.046 0.02" quat="0.7071068 0.7071068 0 0"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.00304722 0.019315 -0.0305004" mass="1.009" diaginertia="0.00478717 0.00460903 0.000709268"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom class="visual" type="capsule" size="0.018" fromto="0 0 0 0 0 -0.213"/>
          <geom name="RR_thigh_geom" class="collision_link" type="capsule" size="0.015" fromto="-0.02 0 0 -0.01 0 -0.18"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.00429862 -0.000976676 -0.146197" mass="0.195862" diaginertia="0.00149767 0.00148468 3.58427e-05"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom class="visual" type="capsule" size="0.012" fromto="0 0 0 0 0 -0.213"/>
            <geom name="RR_calf_geom" class="collision_link" type="capsule" size="0.01" fromto="0.005 0 -0.02 0.015 0 -0.13"/>
            <geom name="RR_foot" class="foot" pos="0 0 -0.213"/>
            <site name="RR_foot_site" pos="0 0 -0.213" size="0.01"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position class="hip" name="FL_hip" joint="FL_hip_joint"/>
    <position class="thigh" name="FL_thigh" joint="FL_thigh_joint"/>
    <position class="calf" name="FL_calf" joint="FL_calf_joint"/>
    <position class="hip" name="FR_hip" joint="FR_hip_joint"/>
    <position class="thigh" name="FR_thigh" joint="FR_thigh_joint"/>
    <position class="calf" name="FR_calf" joint="FR_calf_joint"/>
    <position class="hip" name="RL_hip" joint="RL_hip_joint"/>
    <position class="thigh" name="RL_thigh" joint="RL_thigh_joint"/>
    <position class="calf" name="RL_calf" joint="RL_calf_joint"/>
    <position class="hip" name="RR_hip" joint="RR_hip_joint"/>
    <position class="thigh" name="RR_thigh" joint="RR_thigh_joint"/>
    <position class="calf" name="RR_calf" joint="RR_calf_joint"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <velocimeter name="base_linvel" site="imu"/>
    <framequat name="base_quat" objtype="site" objname="imu"/>
    <contact name="FL_foot_force" geom1="FL_foot" data="force" reduce="netforce" num="1"/>
    <contact name="FR_foot_force" geom1="FR_foot" data="force" reduce="netforce" num="1"/>
    <contact name="RL_foot_force" geom1="RL_foot" data="force" reduce="netforce" num="1"/>
    <contact name="RR_foot_force" geom1="RR_foot" data="force" reduce="netforce" num="1"/>
    <framelinvel name="FL_foot_vel" objtype="site" objname="FL_foot_site"/>
    <framelinvel name="FR_foot_vel" objtype="site" objname="FR_foot_site"/>
    <framelinvel name="RL_foot_vel" objtype="site" objname="RL_foot_site"/>
    <framelinvel name="RR_foot_vel" objtype="site" objname="RR_foot_site"/>
    <contact name="FL_thigh_contact" body1="FL_thigh" data="force" reduce="netforce" num="1"/>
    <contact name="FL_calf_contact" geom1="FL_calf_geom" data="force" reduce="netforce" num="1"/>
    <contact name="FR_thigh_contact" body1="FR_thigh" data="force" reduce="netforce" num="1"/>
    <contact name="FR_calf_contact" geom1="FR_calf_geom" data="force" reduce="netforce" num="1"/>
    <contact name="RL_thigh_contact" body1="RL_thigh" data="force" reduce="netforce" num="1"/>
    <contact name="RL_calf_contact" geom1="RL_calf_geom" data="force" reduce="netforce" num="1"/>
    <contact name="RR_thigh_contact" body1="RR_thigh" data="force" reduce="netforce" num="1"/>
    <contact name="RR_calf_contact" geom1="RR_calf_geom" data="force" reduce="netforce" num="1"/>
    <contact name="trunk_contact" body1="trunk" data="force" reduce="netforce" num="1"/>
  </sensor>

  <keyframe>
    <key name="home"
         qpos="0 0 0.33 1 0 0 0  0.1 0.8 -1.5  -0.1 0.8 -1.5  0.1 1.0 -1.5  -0.1 1.0 -1.5"
         ctrl="0.1 0.8 -1.5  -0.1 0.8 -1.5  0.1 1.0 -1.5  -0.1 1.0 -1.5"/>
  </keyframe>
</mujoco>
