"""A physics world whose objects move during a run (``[[localize.moves]]``).

The objects of a movable scene hang from one mocap body
(:data:`~ergoloc.world.physics.scene.OBJECTS_BODY`); a move sets that
body's pose, the rigid motion ``x -> R(phi) x + t`` of the objects as they
were given, at once.  An object may land on the robot: as a person who
bumps a table pushes what stands in the way, the robot is then put at the
nearest place of the floor where it touches nothing, at rest.

Recommended import::

    from ergoloc.world.physics.moving import ObjectMoves
"""

from __future__ import annotations

import numpy as np

from ergoloc.validation import check_array, check_event_times
from ergoloc.world.transform import inverse

#: Directions tried around the robot when an object lands on it.
DIRECTIONS = 72
#: Free margin kept between the robot put aside and every object, in robot radii.
CLEARANCE = 1.1


class ObjectMoves:
    """The schedule of the objects' rigid motions and the geometry around them.

    Parameters
    ----------
    moves : sequence of (float, array_like)
        ``(at, motion)``: from ``at`` (s since reset; strictly increasing,
        > 0) on, the objects are moved by ``motion = (t_x, t_y, phi)``,
        ``x -> R(phi) x + t`` (domain units, rad) from where they were given.
    scene : Scene
        The scene (its ``polygons`` are the objects as given).
    """

    def __init__(self, moves, scene):
        self.times = check_event_times("moves", [at for at, _ in moves])
        self.motions = [check_array(f"moves[{i}]", motion, (3,))
                        for i, (_, motion) in enumerate(moves)]
        self.scene = scene
        self.reset()

    def __len__(self) -> int:
        return len(self.times)

    def reset(self) -> None:
        """Back to the objects as given, no move made."""
        self._next = 0
        self.pose = np.zeros(3)

    def due(self, t: float, slack: float = 1e-9) -> bool:
        """Whether the next move's time has come at ``t`` (s)."""
        return self._next < len(self.times) and self.times[self._next] <= t + slack

    def advance(self) -> np.ndarray:
        """Make the next move; its motion, shape (3,)."""
        self.pose = self.motions[self._next]
        self._next += 1
        return self.pose

    def clearance(self, points) -> np.ndarray:
        """Distance (domain units) from points ``(N, 2)`` to the objects where they are now,
        negative inside."""
        return self.scene.clearance(inverse(self.pose, np.atleast_2d(points), np.zeros(2)))

    def free_place(self, point, radius: float) -> np.ndarray:
        """The nearest place to ``point`` where a robot of ``radius`` touches no object and
        stays ``radius`` inside the domain, shape (2,).

        Raises
        ------
        ValueError
            ``moves: ...`` when there is none.
        """
        lo, hi = self.scene.lower + radius, self.scene.upper - radius
        angles = np.linspace(0.0, 2.0 * np.pi, DIRECTIONS, endpoint=False)
        ring = np.column_stack([np.cos(angles), np.sin(angles)])
        reach = float(np.linalg.norm(hi - lo))
        for r in np.arange(0.25, reach / radius + 1.0, 0.25) * radius:
            candidates = np.asarray(point, dtype=float) + r * ring
            inside = np.all((candidates >= lo) & (candidates <= hi), axis=1)
            free = inside & (self.clearance(candidates) >= CLEARANCE * radius)
            if np.any(free):
                return candidates[np.flatnonzero(free)[0]]
        raise ValueError("moves: the moved objects leave no free place for the robot")
