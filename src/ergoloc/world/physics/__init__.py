"""Physics simulation of the paper's Sphero experiment (Sec. VIII), MuJoCo backend.

Modules, one job each:

- ``polygons``: convex decomposition and signed distance of 2-D polygons.
- ``scene``: the MJCF scene (floor, object prisms, walls, sphere robot).
- ``drive``: double-integrator command -> heading/speed -> Sphero-like drive.
- ``collision``: IMU threshold collision detector and its scoring.
- ``tracker``: simulated overhead camera and alpha-beta state estimate.
- ``mujoco_robot``: :class:`MujocoRobot`, the ``Robot`` backend.
- ``render``: headless GIF animation of a run.

Only ``mujoco_robot`` and ``render`` need the optional ``mujoco`` package
(``pip install 'ergoloc[physics]'``); importing this package does not.

Recommended import::

    from ergoloc.world.physics.mujoco_robot import MujocoRobot
"""
