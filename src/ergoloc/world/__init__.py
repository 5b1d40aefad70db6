"""The world: objects, environments, SE(2) motions, the contact sensor and robots.

- :mod:`~ergoloc.world.shapes`: planar and solid objects with exact
  membership and signed distance.
- :mod:`~ergoloc.world.environment`: unions of objects, in the model frame
  or moved by ``g(theta)`` into the search space.
- :mod:`~ergoloc.world.transform`: the SE(2) convention ``s_W = R(phi)(s_P - c_P) + t``.
- :mod:`~ergoloc.world.sensor`: the sparse binary contact sensor with noise rates.
- :mod:`~ergoloc.world.robot`: the ``Robot`` protocol, its ``Observation``,
  ``RobotDescription`` and ``RunRecord``, and ``RobotWrapper``.
- :mod:`~ergoloc.world.kinematic`: the kinematic simulated robot.

Recommended import::

    from ergoloc.world import ContactSensor, Environment, KinematicRobot, MovedEnvironment
"""

from ergoloc.world.environment import Environment, MovedEnvironment
from ergoloc.world.kinematic import KinematicRobot
from ergoloc.world.robot import (
    Observation,
    Robot,
    RobotDescription,
    RobotError,
    RobotUsageError,
    RunRecord,
)
from ergoloc.world.sensor import SENSOR_MODES, ContactSensor
from ergoloc.world.shapes import (
    SHAPES,
    Box,
    Circle,
    Ellipse,
    Ellipsoid,
    PlanarShape,
    Polygon,
    Rectangle,
    Shape,
    SolidShape,
    Sphere,
    Torus,
)

__all__ = [
    "SENSOR_MODES",
    "SHAPES",
    "Box",
    "Circle",
    "ContactSensor",
    "Ellipse",
    "Ellipsoid",
    "Environment",
    "KinematicRobot",
    "MovedEnvironment",
    "Observation",
    "PlanarShape",
    "Polygon",
    "Rectangle",
    "Robot",
    "RobotDescription",
    "RobotError",
    "RobotUsageError",
    "RunRecord",
    "Shape",
    "SolidShape",
    "Sphere",
    "Torus",
]
