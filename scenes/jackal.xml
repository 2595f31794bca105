<!--
  A Clearpath-Jackal-like mobile base (proportions from the Jackal's public data sheet:
  chassis 0.42 x 0.31 x 0.18 m, ~17 kg, four 0.098 m wheels, wheelbase 0.262 m, track 0.376 m,
  top speed 2 m/s). Loadable on its own for inspection; asktoact.sim.mjcf merges this body,
  its defaults and its actuators into every generated world.

  Drive: a planar base (slide x, slide y, hinge yaw) moved by velocity actuators, with the
  commanded body velocity rotated into the heading by the controller, so the base never moves
  sideways (skid-steer-like kinematics without wheel-ground friction; docs/sim.md says why).
  The wheels are visual only. The one collision box covers the whole footprint, wheels included.
  Names used by code live in asktoact/sim/constants.py.
-->
<mujoco model="jackal">
  <default>
    <default class="jackal_visual">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
    </default>
    <default class="jackal_wheel">
      <geom type="cylinder" size="0.098 0.02" euler="90 0 0" rgba="0.08 0.08 0.08 1"
            contype="0" conaffinity="0" group="1" mass="0.5"/>
    </default>
  </default>

  <worldbody>
    <body name="base" pos="0 0 0">
      <joint name="base_x" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <joint name="base_y" type="slide" axis="0 1 0" damping="0" armature="0"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1" damping="0" armature="0"/>
      <!-- chassis: 0.42 x 0.31 x 0.18 m, bottom 0.04 m above the floor, 17 kg -->
      <geom name="chassis" class="jackal_visual" type="box" size="0.21 0.155 0.09"
            pos="0 0 0.13" rgba="0.12 0.12 0.12 1" mass="17"/>
      <!-- the yellow top plate and bumpers that make a Jackal recognisable -->
      <geom name="top_plate" class="jackal_visual" type="box" size="0.19 0.14 0.006"
            pos="0 0 0.226" rgba="0.95 0.75 0.05 1"/>
      <geom name="bumper_front" class="jackal_visual" type="box" size="0.02 0.16 0.03"
            pos="0.23 0 0.09" rgba="0.95 0.75 0.05 1"/>
      <geom name="bumper_rear" class="jackal_visual" type="box" size="0.02 0.16 0.03"
            pos="-0.23 0 0.09" rgba="0.95 0.75 0.05 1"/>
      <!-- wheels: radius 0.098 m, wheelbase 0.262 m (x = +-0.131), track 0.376 m (y = +-0.188) -->
      <geom name="wheel_front_left" class="jackal_wheel" pos="0.131 0.188 0.098"/>
      <geom name="wheel_front_right" class="jackal_wheel" pos="0.131 -0.188 0.098"/>
      <geom name="wheel_rear_left" class="jackal_wheel" pos="-0.131 0.188 0.098"/>
      <geom name="wheel_rear_right" class="jackal_wheel" pos="-0.131 -0.188 0.098"/>
      <!-- camera mast and the front RGB camera, 0.22 m forward and 0.24 m up -->
      <geom name="camera_mount" class="jackal_visual" type="box" size="0.02 0.03 0.015"
            pos="0.2 0 0.235" rgba="0.3 0.3 0.3 1"/>
      <site name="front_camera" pos="0.22 0 0.24" size="0.01" rgba="0 0.6 1 1" group="4"/>
      <camera name="front" pos="0.22 0 0.24" xyaxes="0 -1 0 0 0 1" fovy="60"/>
      <!-- a chase camera behind and above the base, looking 30 degrees down -->
      <camera name="follow" pos="-1.4 0 1.1" xyaxes="0 -1 0 0.5 0 0.866" fovy="60"/>
      <!-- collision: the whole 0.508 x 0.430 m footprint, wheels included -->
      <geom name="collision" type="box" size="0.254 0.215 0.09" pos="0 0 0.12"
            contype="1" conaffinity="0" group="3" rgba="1 0 0 0.2" mass="0"/>
    </body>
  </worldbody>

  <actuator>
    <!-- velocity servos; forcerange bounds the push against a wall (blocked, not tunnelled) -->
    <velocity name="drive_x" joint="base_x" kv="2000" forcelimited="true" forcerange="-400 400"/>
    <velocity name="drive_y" joint="base_y" kv="2000" forcelimited="true" forcerange="-400 400"/>
    <velocity name="drive_yaw" joint="base_yaw" kv="80" forcelimited="true" forcerange="-60 60"/>
  </actuator>
</mujoco>
