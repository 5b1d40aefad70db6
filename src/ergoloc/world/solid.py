"""Where a collision-sensing robot has found the world solid.

A robot that senses collisions reads ``y = 1`` with its centre on the
boundary of an object grown by the robot's radius, and can never bring its
centre further in.  The approach to a contact tells which side is solid: the
robot came from its previous reported (free) position, so the obstacle lies ahead,
along the unit direction ``n_i = (c_i - c_{i-1}) / |c_i - c_{i-1}|`` of
contact ``c_i``.  :func:`solid_mask` marks the disk of radius ``depth / 2``
whose near edge is ``gap`` beyond each contact along ``n_i``: space the robot's
centre cannot reach, by the robot's own readings.  The contact band itself
(within ``gap`` of the contact) stays free, so a target that removes the
solid cells keeps its mass on the band and in free space, where the robot
can be (paper Sec. VIII: the target is a density over the robot's
positions).

Recommended import::

    from ergoloc.world.solid import solid_mask
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ergoloc.validation import check_non_negative, check_positive

MIN_APPROACH = 0.25
"""A contact counts only if the robot came from a free reading at least this fraction of
``depth`` away: shorter steps (jitter at one spot) give no reliable direction."""


def solid_mask(points, sample_positions, readings, depth: float, gap: float) -> np.ndarray:
    """Mask of the points found solid ahead of the contacts.

    Parameters
    ----------
    points : array_like, shape (G, v)
        Query points (a grid's cell centres).
    sample_positions : array_like, shape (k, v)
        Reported sample positions of the robot's centre, in time order.
    readings : array_like of int, shape (k,)
        Their readings; a contact right after a free reading at least
        ``MIN_APPROACH * depth`` away contributes a disk.
    depth : float
        Diameter of each solid disk (domain units, > 0), at most the
        thickness of the thinnest object the robot should not see through.
    gap : float
        Distance (>= 0) between the contact and the disk's near edge: the
        part of the contact band kept free.

    Returns
    -------
    ndarray of bool, shape (G,)
        True where some disk covers the point; all False without a contact.
    """
    pts = np.asarray(points, dtype=float)
    pos = np.asarray(sample_positions, dtype=float).reshape(-1, pts.shape[1])
    y = np.asarray(readings).reshape(-1)
    depth = check_positive("depth", depth)
    gap = check_non_negative("gap", gap)
    hits = np.flatnonzero((y[1:] == 1) & (y[:-1] == 0)) + 1
    step = pos[hits] - pos[hits - 1]
    length = np.linalg.norm(step, axis=1)
    keep = length >= MIN_APPROACH * depth
    if not keep.any():
        return np.zeros(pts.shape[0], dtype=bool)
    ahead = step[keep] / length[keep, None]
    centres = pos[hits[keep]] + (gap + 0.5 * depth) * ahead
    distance, _ = cKDTree(centres).query(pts, distance_upper_bound=0.5 * depth)
    return np.isfinite(distance)
