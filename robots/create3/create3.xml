<!--
  iRobot Create 3 with a sensor mast (camera + Livox MID-360), mujoco_menagerie style.
  Every number is listed with its source in README.md; Python reads names from ovnav/sim/robot.py.
  Frame: origin on the floor below the wheel axle midpoint, +x forward, +y left, +z up.
  The camera height and field of view are set per camera profile by ovnav.sim.world.World.
-->
<mujoco model="create3">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast"/>

  <default>
    <default class="create3">
      <geom contype="1" conaffinity="1" condim="3" friction="1 0.005 0.0001"/>
      <default class="wheel">
        <geom type="cylinder" size="0.03575 0.0075" zaxis="0 1 0" mass="0.2" material="tyre"/>
        <joint type="hinge" axis="0 1 0" damping="0.0005" armature="0.005"/>
        <velocity kv="2" ctrlrange="-13 13" forcerange="-0.5 0.5"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="1" mass="0"/>
      </default>
      <!-- Hull: contacts up to 12 mm away (the bumper travel plus the stopping distance of the bump reflex)
           are reported as inactive contacts (gap, MuJoCo >= 4 semantics) and exert no force. -->
      <default class="hull">
        <geom mass="0" margin="0" gap="0.012" condim="1" priority="1"/>
      </default>
      <default class="sensor_site">
        <site type="sphere" size="0.004" group="4" rgba="1 0.3 0 1"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="shell" rgba="0.85 0.85 0.83 1"/>
    <material name="bumper" rgba="0.12 0.12 0.13 1"/>
    <material name="tyre" rgba="0.05 0.05 0.05 1"/>
    <material name="metal" rgba="0.55 0.56 0.58 1"/>
    <material name="lidar" rgba="0.15 0.15 0.16 1"/>
    <material name="camera" rgba="0.1 0.1 0.12 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="create3">
      <freejoint name="root"/>
      <!-- Create 3 body: 2.3 kg; centre of mass slightly ahead of the axle so the caster carries load. -->
      <inertial pos="0.02 0 0.05" mass="2.3" diaginertia="0.0177 0.0177 0.0332"/>
      <geom name="chassis" class="hull" type="cylinder" size="0.17 0.035" pos="0 0 0.055" material="shell"/>
      <geom name="bumper_band" class="visual" type="cylinder" size="0.1715 0.012" pos="0 0 0.035" material="bumper"/>
      <geom name="caster" type="sphere" size="0.01" pos="0.125 0 0.01" mass="0" condim="1" priority="1"
            friction="0 0 0" material="metal"/>
      <!-- Sensor mast on the turning axis (it never sweeps into obstacles when turning in place);
           massless (the payload mount of the real robot is not documented). -->
      <geom name="mast" class="hull" type="cylinder" fromto="0 0 0.09 0 0 1.29" size="0.0125" material="metal"/>
      <geom name="lidar_housing" class="hull" type="cylinder" size="0.0325 0.03" pos="0 0 0.45" material="lidar"/>
      <geom name="camera_housing" class="visual" type="box" size="0.015 0.045 0.02" pos="0 0 1.31" material="camera"/>
      <camera name="camera" pos="0.016 0 1.31" xyaxes="0 -1 0 0 0 1" fovy="68.6"/>
      <site name="lidar" class="sensor_site" pos="0 0 0.46"/>
      <site name="imu" class="sensor_site" pos="0 0 0.05"/>
      <site name="cliff_front_left" class="sensor_site" pos="0.16 0.045 0.02" zaxis="0 0 -1"/>
      <site name="cliff_front_right" class="sensor_site" pos="0.16 -0.045 0.02" zaxis="0 0 -1"/>
      <site name="cliff_side_left" class="sensor_site" pos="0.06 0.145 0.02" zaxis="0 0 -1"/>
      <site name="cliff_side_right" class="sensor_site" pos="0.06 -0.145 0.02" zaxis="0 0 -1"/>
      <site name="ir_side_left" class="sensor_site" pos="0.0399 0.1488 0.057" zaxis="0.2588 0.9659 0"/>
      <site name="ir_left" class="sensor_site" pos="0.099 0.118 0.057" zaxis="0.6428 0.7660 0"/>
      <site name="ir_front_left" class="sensor_site" pos="0.1396 0.0651 0.057" zaxis="0.9063 0.4226 0"/>
      <site name="ir_front_center" class="sensor_site" pos="0.154 0 0.057" zaxis="1 0 0"/>
      <site name="ir_front_right" class="sensor_site" pos="0.1396 -0.0651 0.057" zaxis="0.9063 -0.4226 0"/>
      <site name="ir_right" class="sensor_site" pos="0.099 -0.118 0.057" zaxis="0.6428 -0.7660 0"/>
      <site name="ir_side_right" class="sensor_site" pos="0.0399 -0.1488 0.057" zaxis="0.2588 -0.9659 0"/>
      <body name="left_wheel" pos="0 0.1165 0.03575">
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_wheel" class="wheel"/>
      </body>
      <body name="right_wheel" pos="0 -0.1165 0.03575">
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_wheel" class="wheel"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel" class="wheel" joint="left_wheel"/>
    <velocity name="right_wheel" class="wheel" joint="right_wheel"/>
  </actuator>

  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <jointpos name="left_wheel_pos" joint="left_wheel"/>
    <jointpos name="right_wheel_pos" joint="right_wheel"/>
    <jointvel name="left_wheel_vel" joint="left_wheel"/>
    <jointvel name="right_wheel_vel" joint="right_wheel"/>
  </sensor>
</mujoco>
