"""Stop on a stale pose, resume when it is back (hardware and the physics simulation).

A robot that has lost its pose must not keep driving blind, but a short
tracker outage (the camera loses the marker for a second) need not end a
run.  :class:`PoseHold` turns the age of the last new pose into one of the
actions a robot loop takes at each poll:

- ``"go"``: the pose is fresh, carry on;
- ``"stop"``: the pose has just gone stale (older than ``pose_timeout``):
  command a stop and hold;
- ``"hold"``: still stale, stay stopped; the loop takes no sensor sample
  (there is no position to place it at);
- ``"resume"``: a new pose arrived while holding: command the robot again;
- ``"abort"``: stale for longer than ``pose_timeout + resume_timeout``: the
  pose is lost, the run ends (the hardware loop raises after the stop).

The same rule drives the real robots of :mod:`ergoloc.world.hardware` and the
tracker outages of the MuJoCo robot (``[faults] tracker_outages``), so a
simulated outage is handled exactly as a real one.

Recommended import::

    from ergoloc.world.pose_hold import PoseHold
"""

from __future__ import annotations

import math

from ergoloc.validation import check_positive

#: The actions of :meth:`PoseHold.check`.
ACTIONS = ("go", "stop", "hold", "resume", "abort")


class PoseHold:
    """Hold-and-resume rule on the age of the last new pose.

    Parameters
    ----------
    pose_timeout : float
        Age (s) beyond which the pose is stale and the robot is stopped, > 0.
    resume_timeout : float
        How long (s) after going stale the robot may wait for the pose to come
        back before the run is aborted, > 0 (``inf``: wait for ever).
    """

    def __init__(self, pose_timeout: float, resume_timeout: float = math.inf):
        self.pose_timeout = check_positive("pose_timeout", pose_timeout)
        self.resume_timeout = check_positive("resume_timeout", resume_timeout, allow_inf=True)
        self.holding = False
        self.holds = 0

    def reset(self) -> None:
        """Forget a hold (a new run); the count of holds starts again."""
        self.holding = False
        self.holds = 0

    def check(self, age: float) -> str:
        """The action for a pose of this age (s); see the module docstring."""
        stale = age > self.pose_timeout
        if not stale:
            if self.holding:
                self.holding = False
                return "resume"
            return "go"
        if age > self.pose_timeout + self.resume_timeout:
            return "abort"
        if self.holding:
            return "hold"
        self.holding = True
        self.holds += 1
        return "stop"
