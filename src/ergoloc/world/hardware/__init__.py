"""Real robots behind the :class:`ergoloc.world.robot.Robot` protocol (paper Sec. VIII).

- ``safety``: stale-pose, lost-connection and timeout rules, the clock.
- ``realtime``: :class:`RealtimeRobot`, the paced loop over a transport.
- ``sphero``: :class:`SpheroRobot` through spherov2 (``ergoloc[sphero]``).
- ``ros``: :class:`RosRobot` through rosbridge with roslibpy (``ergoloc[ros]``).

The optional packages are imported only when a robot connects.

Recommended import::

    from ergoloc.world.hardware.sphero import SpheroRobot
    from ergoloc.world.hardware.ros import RosRobot
"""
