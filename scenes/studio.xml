<!-- A hand-written studio flat (6 m x 4.5 m, one room) that shows the labelling convention:
     every object is a body named obj:<category>:<instance>; all geoms inside it belong to the object.
     Walls, floor and the kitchen niche's back panel are unlabelled scenery.
     x runs east along the long wall, y north; the floor is z = 0; lengths in metres. -->
<mujoco model="studio">
  <compiler angle="degree"/>
  <visual>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0 0 0"/>
  </visual>

  <asset>
    <texture name="parquet" type="2d" builtin="checker" rgb1="0.62 0.46 0.30" rgb2="0.55 0.40 0.26" width="64" height="64"/>
    <material name="floor" texture="parquet" texrepeat="6 6" reflectance="0"/>
    <material name="wall" rgba="0.90 0.88 0.82 1"/>
    <material name="wood" rgba="0.55 0.36 0.20 1"/>
    <material name="fabric_blue" rgba="0.20 0.32 0.55 1"/>
    <material name="linen" rgba="0.92 0.90 0.85 1"/>
    <material name="steel" rgba="0.75 0.76 0.78 1"/>
    <material name="black" rgba="0.05 0.05 0.06 1"/>
    <material name="leaf" rgba="0.18 0.50 0.20 1"/>
    <material name="terracotta" rgba="0.72 0.38 0.22 1"/>
  </asset>

  <default>
    <geom material="wood" condim="3" friction="0.8 0.02 0.001"/>
    <default class="wall">
      <geom type="box" material="wall"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" directional="true" pos="3 2 4" dir="-0.3 -0.2 -1" diffuse="0.5 0.5 0.5" castshadow="false"/>
    <light name="ceiling" pos="3 2.25 2.4" dir="0 0 -1" diffuse="0.4 0.4 0.38" attenuation="1 0.1 0" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor"/>

    <!-- Walls: 0.1 m thick, 2.5 m high, inner faces at x = 0, x = 6, y = 0, y = 4.5. -->
    <geom name="wall_south" class="wall" size="3.1 0.05 1.25" pos="3 -0.05 1.25"/>
    <geom name="wall_north" class="wall" size="3.1 0.05 1.25" pos="3 4.55 1.25"/>
    <geom name="wall_west" class="wall" size="0.05 2.25 1.25" pos="-0.05 2.25 1.25"/>
    <geom name="wall_east" class="wall" size="0.05 2.25 1.25" pos="6.05 2.25 1.25"/>

    <!-- Sleeping corner (north-west). -->
    <body name="obj:bed:0" pos="1.0 3.45 0">
      <geom type="box" size="0.8 1.0 0.2" pos="0 0 0.2"/>
      <geom type="box" size="0.78 0.98 0.1" pos="0 0 0.5" material="linen"/>
      <geom type="box" size="0.8 0.05 0.45" pos="0 0.99 0.45"/>
    </body>
    <body name="obj:pillow:0" pos="1.0 4.1 0.68">
      <geom type="ellipsoid" size="0.32 0.16 0.08" material="linen"/>
    </body>
    <body name="obj:nightstand:0" pos="2.05 4.25 0">
      <geom type="box" size="0.22 0.2 0.27" pos="0 0 0.27"/>
    </body>
    <body name="obj:lamp:0" pos="2.05 4.25 0.54">
      <geom type="cylinder" size="0.06 0.08" pos="0 0 0.08" material="steel"/>
      <geom type="cylinder" size="0.14 0.1" pos="0 0 0.26" material="linen"/>
    </body>

    <!-- Living area (south-west): a sofa facing a TV on a low cabinet. -->
    <body name="obj:sofa:0" pos="1.2 0.5 0">
      <geom type="box" size="1.0 0.45 0.22" pos="0 0 0.22" material="fabric_blue"/>
      <geom type="box" size="1.0 0.12 0.42" pos="0 -0.33 0.42" material="fabric_blue"/>
      <geom type="box" size="0.1 0.45 0.32" pos="-0.9 0 0.32" material="fabric_blue"/>
      <geom type="box" size="0.1 0.45 0.32" pos="0.9 0 0.32" material="fabric_blue"/>
    </body>
    <body name="obj:cabinet:tv_stand" pos="3.4 0.25 0">
      <geom type="box" size="0.6 0.22 0.25" pos="0 0 0.25"/>
    </body>
    <body name="obj:tv:0" pos="3.4 0.2 0.5">
      <geom type="box" size="0.5 0.04 0.3" pos="0 0 0.34" material="black"/>
      <geom type="box" size="0.12 0.08 0.02" pos="0 0 0.02" material="black"/>
    </body>
    <body name="obj:plant:0" pos="0.3 1.6 0">
      <geom type="cylinder" size="0.16 0.18" pos="0 0 0.18" material="terracotta"/>
      <geom type="sphere" size="0.28" pos="0 0 0.62" material="leaf"/>
    </body>

    <!-- Dining table with two chairs in the middle of the room. -->
    <body name="obj:table:0" pos="3.3 2.5 0">
      <geom type="box" size="0.6 0.4 0.02" pos="0 0 0.74"/>
      <geom type="box" size="0.025 0.025 0.36" pos="-0.55 -0.35 0.36"/>
      <geom type="box" size="0.025 0.025 0.36" pos="0.55 -0.35 0.36"/>
      <geom type="box" size="0.025 0.025 0.36" pos="-0.55 0.35 0.36"/>
      <geom type="box" size="0.025 0.025 0.36" pos="0.55 0.35 0.36"/>
    </body>
    <body name="obj:chair:0" pos="3.3 1.7 0">
      <geom type="box" size="0.22 0.22 0.025" pos="0 0 0.45"/>
      <geom type="box" size="0.22 0.025 0.22" pos="0 -0.2 0.7"/>
      <geom type="box" size="0.02 0.02 0.21" pos="-0.19 -0.19 0.21"/>
      <geom type="box" size="0.02 0.02 0.21" pos="0.19 -0.19 0.21"/>
      <geom type="box" size="0.02 0.02 0.21" pos="-0.19 0.19 0.21"/>
      <geom type="box" size="0.02 0.02 0.21" pos="0.19 0.19 0.21"/>
    </body>
    <body name="obj:chair:1" pos="3.3 3.3 0" euler="0 0 180">
      <geom type="box" size="0.22 0.22 0.025" pos="0 0 0.45"/>
      <geom type="box" size="0.22 0.025 0.22" pos="0 -0.2 0.7"/>
      <geom type="box" size="0.02 0.02 0.21" pos="-0.19 -0.19 0.21"/>
      <geom type="box" size="0.02 0.02 0.21" pos="0.19 -0.19 0.21"/>
      <geom type="box" size="0.02 0.02 0.21" pos="-0.19 0.19 0.21"/>
      <geom type="box" size="0.02 0.02 0.21" pos="0.19 0.19 0.21"/>
    </body>

    <!-- Kitchen along the east wall. -->
    <body name="obj:kitchen_counter:0" pos="5.7 2.6 0">
      <geom type="box" size="0.3 0.9 0.44" pos="0 0 0.44" material="linen"/>
      <geom type="box" size="0.3 0.91 0.02" pos="0 0 0.9" material="black"/>
    </body>
    <body name="obj:refrigerator:0" pos="5.65 4.1 0">
      <geom type="box" size="0.33 0.32 0.9" pos="0 0 0.9" material="steel"/>
    </body>
    <body name="obj:trash_can:0" pos="5.75 1.4 0">
      <geom type="cylinder" size="0.17 0.3" pos="0 0 0.3" material="steel"/>
    </body>
  </worldbody>
</mujoco>
