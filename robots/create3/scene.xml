<!--
  The Create 3 on a flat floor with a light: the robot's reference scene (view it with
  `python -m mujoco.viewer --mjcf robots/create3/scene.xml`). The robot is attached with the
  same "create3/" name prefix that ovnav.sim.world.World uses for any scene.
  World(None) takes this file's floor and light (everything but the attached robot).
-->
<mujoco model="create3 scene">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.3 0.3 0.3" specular="0 0 0"/>
  </visual>

  <asset>
    <model name="create3" file="create3.xml"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.62 0.60 0.56" rgb2="0.52 0.50 0.47" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="10 10" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" size="10 10 0.05" material="floor" condim="3" friction="1 0.005 0.0001"/>
    <attach model="create3" body="base" prefix="create3/"/>
  </worldbody>
</mujoco>
