"""How nearly a planar layout maps onto itself under a rigid motion.

A layout that maps onto itself under some ``g(theta)`` other than the
identity cannot be localized: every such theta explains every reading
equally well.  Near-symmetric layouts are the hard cases of stage 2, so the
layout generator makes some on purpose, but it must never make an exact one.
:func:`self_overlap` measures the distance from exact symmetry as the best
overlap of the layout with a moved copy of itself, over every motion away
from the identity.

The overlap of two occupancy fields ``a`` and ``b`` is the soft Jaccard
(Tanimoto) index ``sum(a b) / (sum(a^2) + sum(b^2) - sum(a b))``, which is
the intersection over union for binary fields.  The layout is rasterized
with anti-aliasing (sub-sampled coverage per cell), rotated about its
bounding box's centre by bilinear interpolation for each of ``n_angles``
angles, and for each angle every translation is scored at once by an FFT
cross-correlation.  Motions within ``min_angle`` of no rotation that move the
bounding box's centre less than ``min_shift`` count as the identity.  A
layout with ``self_overlap <= 1 - margin`` differs from every moved copy of
itself by at least a share ``margin`` of their union.

Recommended import::

    from ergoloc.world.symmetry import self_overlap
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.fft import irfft2, next_fast_len, rfft2

from ergoloc.world.environment import Environment

#: Sub-samples per axis of each raster cell (anti-aliasing).
SUBSAMPLES = 3
#: Angles whose coarse score is within this of the best are scored again on the fine raster.
COARSE_SLACK = 0.1
#: At most this many coarse angles are refined.
REFINED = 6


def _raster(env: Environment, resolution: float) -> np.ndarray:
    """Coverage raster (share of each cell inside an object), square, centred on the layout.

    Its half-width is half the bounding box's diagonal plus a margin, so the
    layout rotated about the raster's centre stays inside it.
    """
    lo, hi = env.bounds()
    centre = 0.5 * (lo + hi)
    half = 0.5 * float(np.linalg.norm(hi - lo)) + 2.0 * resolution
    n = int(np.ceil(2.0 * half / resolution))
    sub = (np.arange(n * SUBSAMPLES) + 0.5) * (resolution / SUBSAMPLES) - 0.5 * n * resolution
    xs, ys = np.meshgrid(centre[0] + sub, centre[1] + sub)
    inside = env.contains(np.column_stack([xs.ravel(), ys.ravel()])).reshape(xs.shape)
    return inside.reshape(n, SUBSAMPLES, n, SUBSAMPLES).mean(axis=(1, 3))


def _rotated(field: np.ndarray, angle: float) -> np.ndarray:
    """``field`` rotated by ``angle`` (rad, counter-clockwise) about its centre."""
    n = field.shape[0]
    c = (n - 1) / 2.0
    iy, ix = np.indices(field.shape, dtype=float)
    cos, sin = np.cos(angle), np.sin(angle)
    # Inverse map: the value at x comes from R(-angle)(x - c) + c.
    sx = cos * (ix - c) + sin * (iy - c) + c
    sy = -sin * (ix - c) + cos * (iy - c) + c
    return ndimage.map_coordinates(field, [sy, sx], order=1, mode="constant")


def _best_per_angle(field: np.ndarray, angles: np.ndarray, resolution: float,
                    min_angle: float, min_shift: float) -> np.ndarray:
    """Best soft Jaccard index over every translation, for each angle, shape ``(A,)``."""
    n = field.shape[0]
    size = next_fast_len(2 * n, real=True)
    spectrum = rfft2(field, s=(size, size))
    energy = float((field * field).sum())
    lag = np.fft.fftfreq(size, d=1.0 / size)
    shift = np.hypot(lag[:, None], lag[None, :]) * resolution
    best = np.zeros(len(angles))
    for k, angle in enumerate(angles):
        moved = _rotated(field, angle)
        corr = irfft2(spectrum * np.conj(rfft2(moved, s=(size, size))), s=(size, size))
        jaccard = corr / (energy + float((moved * moved).sum()) - corr)
        if abs((angle + np.pi) % (2.0 * np.pi) - np.pi) < min_angle:
            jaccard = np.where(shift < min_shift, 0.0, jaccard)
        best[k] = jaccard.max()
    return best


def self_overlap(env: Environment, *, resolution: float = 0.01, n_angles: int = 180,
                 min_angle: float = 0.2, min_shift: float = 0.05) -> float:
    """Best overlap of a planar layout with itself moved away from the identity.

    Every angle is scored on a raster twice as coarse; the best
    :data:`REFINED` angles within :data:`COARSE_SLACK` of the coarse optimum,
    and their neighbours, are scored again at ``resolution``.

    Parameters
    ----------
    env : Environment
        A planar layout with at least one object.
    resolution : float
        Raster cell width, length units.
    n_angles : int
        Angles ``2 pi k / n_angles`` tried (rotations about the centre of
        the bounding box).
    min_angle, min_shift : float
        Motions with ``|angle| < min_angle`` that move the bounding box's
        centre less than ``min_shift`` count as the identity and are skipped.

    Returns
    -------
    float in [0, 1]
        The largest soft Jaccard index between the layout and a moved copy;
        1 for an exactly symmetric layout (up to raster error).
    """
    if env.dim != 2:
        raise ValueError(f"env: must be a planar layout, got {env.dim}-D")
    angles = 2.0 * np.pi * np.arange(n_angles) / n_angles
    coarse = _best_per_angle(_raster(env, 2.0 * resolution), angles, 2.0 * resolution,
                             min_angle, min_shift)
    near = np.argsort(coarse)[::-1][:REFINED]
    near = near[coarse[near] >= coarse.max() - COARSE_SLACK]
    picked = np.unique(np.concatenate([near - 1, near, near + 1]) % n_angles)
    fine = _best_per_angle(_raster(env, resolution), angles[picked], resolution, min_angle,
                           min_shift)
    return float(min(fine.max(), 1.0))
