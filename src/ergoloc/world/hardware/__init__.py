"""Real robots behind the :class:`ergoloc.world.robot.Robot` protocol (paper Sec. VIII).

- ``safety``: stale-pose, lost-connection, geofence and timeout rules, the
  step watchdog thread, ``SIGTERM`` handling, the clock.
- ``realtime``: :class:`RealtimeRobot`, the paced loop over a transport.
- ``fakes``: stand-ins of spherov2 and rosbridge on a simulated clock, for
  dry runs (``--dry-run``) and tests.
- ``sphero``: :class:`SpheroRobot` through spherov2 (``ergoloc[sphero]``).
- ``ros``: :class:`RosRobot` through rosbridge with roslibpy (``ergoloc[ros]``).

The optional packages are imported only when a robot connects.

Recommended import::

    from ergoloc.world.hardware.sphero import SpheroRobot
    from ergoloc.world.hardware.ros import RosRobot
"""
