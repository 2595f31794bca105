"""Names of the robot's bodies, joints, actuators, cameras and sites, and of generated world parts.

One place for every name that code looks up in a compiled model (dm_control / mujoco_playground
keep a ``*_constants.py`` beside each robot). ``scenes/jackal.xml`` and ``sim/mjcf.py`` must use
these names; ``tests/sim`` checks that every name here exists in every world's model.
"""

from __future__ import annotations

from pathlib import Path

import asktoact.scenes

SCENES_DIR = Path(asktoact.scenes.__file__).resolve().parent
ROBOT_XML = SCENES_DIR / "jackal.xml"

# ---------------------------------------------------------------- robot (scenes/jackal.xml)
BASE_BODY = "base"
JOINT_X = "base_x"
JOINT_Y = "base_y"
JOINT_YAW = "base_yaw"
ACTUATOR_X = "drive_x"
ACTUATOR_Y = "drive_y"
ACTUATOR_YAW = "drive_yaw"
COLLISION_GEOM = "collision"
FRONT_CAMERA_SITE = "front_camera"
WHEEL_GEOMS = ("wheel_front_left", "wheel_front_right", "wheel_rear_left", "wheel_rear_right")

# Robot dimensions (m, kg), from the Clearpath Jackal data sheet; the XML encodes the same.
CHASSIS_SIZE = (0.42, 0.31, 0.18)
FOOTPRINT_HALF = (0.254, 0.215)  # collision box half extents, wheels included
WHEEL_RADIUS = 0.098
WHEELBASE = 0.262
TRACK = 0.376
MASS_KG = 19.0
TOP_SPEED = 2.0  # m/s

# ---------------------------------------------------------------- cameras
FRONT_CAMERA = "front"  # on the robot, 0.22 m forward, 0.24 m up, looking along +x of the base
FOLLOW_CAMERA = "follow"  # on the robot, behind and above
OVERVIEW_CAMERA = "overview"  # in the world, straight down over the whole floor plan, north up
CAMERAS = (FRONT_CAMERA, FOLLOW_CAMERA, OVERVIEW_CAMERA)

# ---------------------------------------------------------------- generated world geoms
# Geom names are "<prefix><spec name>[:<part>]"; the prefix says what kind of thing was hit.
WALL_PREFIX = "wall:"  # wall:<room>:<north|south|east|west>:<k>
OBJECT_PREFIX = "object:"  # object:<object name>
FLOOR_PREFIX = "floor:"  # floor:<room>
CEILING_PREFIX = "ceiling:"  # ceiling:<room>, visual only
GROUND_GEOM = "ground"
LIGHT_NAME = "sun"

# geom groups (MuJoCo renders groups 0-2 by default)
GROUP_WORLD = 0
GROUP_ROBOT = 1
GROUP_CEILING = 2  # hidden when rendering the overview camera
GROUP_COLLISION = 3
