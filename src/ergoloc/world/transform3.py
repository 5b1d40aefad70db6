"""Spatial rigid transforms g(theta) in SE(3), the 3-D twin of :mod:`ergoloc.world.transform`.

Convention: ``theta = (t_x, t_y, t_z, r_x, r_y, r_z)``, a translation ``t``
and a rotation vector ``r`` (axis times angle, ``|r| <= pi``), and g(theta)
maps the model frame P to the search space W by

    s_W = R(r) (s_P - c_P) + t,    R(r) = exp([r]_x),

where ``c_P`` is the centre of the model domain and ``[r]_x`` the
cross-product matrix, so theta is the pose of the model domain's centre in
W.  The inverse is ``s_P = R(r)^T (s_W - t) + c_P``.

Rotations are also handled as unit quaternions ``q = (w, x, y, z)``, scalar
first, with ``q`` and ``-q`` the same rotation (helpers below).

**Local parametrization.**  The Jacobian of :func:`inverse_jacobian` is
taken with respect to a perturbation ``(dt, dr)`` of theta applied as
``t -> t + dt`` and ``R -> R exp([dr]_x)`` (a right, body-frame rotation
perturbation).  With ``q_s = R^T (s - t)``, the point in the rotated but
not recentred model frame,

    d s_bar / d t  = -R^T,        d s_bar / d dr = [q_s]_x,

so ``J = [-R^T, [q_s]_x]`` (3 x 6).  This is the Jacobian of paper Lemma 1
in the tangent space of SE(3) at theta; the information matrix built from it
is in the same coordinates.

All functions broadcast over a batch of poses ``(P, 6)`` and points
``(N, 3)``; a single pose ``(6,)`` gives results without the leading ``P``
axis.

Recommended import::

    from ergoloc.world import transform3
"""

from __future__ import annotations

import numpy as np

_SMALL = 1e-8


def _poses(theta) -> np.ndarray:
    th = np.asarray(theta, dtype=float)
    if th.shape[-1] != 6:
        raise ValueError(f"theta: last axis must have length 6 (t, rotation vector), got "
                         f"{th.shape}")
    return th


def quaternion_from_rotvec(rotvec) -> np.ndarray:
    """Unit quaternions ``(w, x, y, z)`` of rotation vectors.

    Parameters
    ----------
    rotvec : array_like, shape (..., 3)
        Axis times angle, rad.

    Returns
    -------
    ndarray, shape (..., 4)
        With ``w >= 0`` for angles up to pi.
    """
    r = np.asarray(rotvec, dtype=float)
    angle = np.sqrt(np.sum(r * r, axis=-1, keepdims=True))
    half = 0.5 * angle
    # sin(a/2)/a, with its series 1/2 - a^2/48 for small angles.
    small = angle <= _SMALL
    scale = np.sin(half) / np.where(small, 1.0, angle)
    if np.any(small):
        scale = np.where(small, 0.5 - angle * angle / 48.0, scale)
    out = np.empty(r.shape[:-1] + (4,))
    out[..., :1] = np.cos(half)
    out[..., 1:] = scale * r
    return out


def rotvec_from_quaternion(quaternion) -> np.ndarray:
    """Rotation vectors (axis times angle in ``[0, pi]``) of quaternions ``(..., 4)``.

    The quaternions need not be normalized; ``q`` and ``-q`` give the same vector.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    q = np.asarray(quaternion, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    scale = np.where(s > _SMALL, angle / np.maximum(s, _SMALL), 2.0 / q[..., :1])
    return scale * v


def quaternion_multiply(a, b) -> np.ndarray:
    """Hamilton products ``a b`` (the rotation ``b`` first, then ``a``), shape (..., 4)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quaternion_conjugate(q) -> np.ndarray:
    """Conjugates (inverse rotations of unit quaternions), shape (..., 4)."""
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])


def geodesic_angle(a, b) -> np.ndarray:
    """Rotation angle of ``R_a^T R_b`` in ``[0, pi]`` for unit quaternions ``(..., 4)``.

    ``2 atan2(|v|, |w|)`` of the relative quaternion, accurate at small and
    large angles alike.
    """
    rel = quaternion_multiply(quaternion_conjugate(a), b)
    return 2.0 * np.arctan2(np.linalg.norm(rel[..., 1:], axis=-1), np.abs(rel[..., 0]))


def rotation_matrix(quaternion) -> np.ndarray:
    """Rotation matrices of quaternions ``(..., 4)`` (normalized here), shape (..., 3, 3)."""
    q = np.asarray(quaternion, dtype=float)
    w, x, y, z = np.moveaxis(q / np.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)


def rotation_error(theta_a, theta_b) -> np.ndarray:
    """Geodesic angle of ``R(r_a)^T R(r_b)`` between poses ``(..., 6)``, rad in ``[0, pi]``."""
    qa = quaternion_from_rotvec(_poses(theta_a)[..., 3:])
    qb = quaternion_from_rotvec(_poses(theta_b)[..., 3:])
    return geodesic_angle(qa, qb)


def compose_right(theta, delta) -> np.ndarray:
    """Poses perturbed in the local parametrization: ``(t + dt, log(R(r) exp([dr]_x)))``.

    Parameters
    ----------
    theta : array_like, shape (..., 6)
    delta : array_like, shape (..., 6)
        ``(dt, dr)``; broadcast against ``theta``.

    Returns
    -------
    ndarray, shape (..., 6)
        Rotation vectors with angles in ``[0, pi]``.
    """
    th, d = _poses(theta), _poses(delta)
    q = quaternion_multiply(quaternion_from_rotvec(th[..., 3:]),
                            quaternion_from_rotvec(d[..., 3:]))
    return np.concatenate([th[..., :3] + d[..., :3], rotvec_from_quaternion(q)], axis=-1)


def _frames(theta) -> tuple[np.ndarray, np.ndarray]:
    """Translations ``(..., 1, 3)`` and rotation matrices ``(..., 3, 3)`` for points."""
    th = _poses(theta)
    return th[..., None, :3], rotation_matrix(quaternion_from_rotvec(th[..., 3:]))


def apply(theta, points, centre) -> np.ndarray:
    """Map model-frame points to the search space: ``g(theta) s_P``.

    Parameters
    ----------
    theta : array_like, shape (6,) or (P, 6)
    points : array_like, shape (N, 3)
        Points in the model frame P.
    centre : array_like, shape (3,)
        Centre ``c_P`` of the model domain.

    Returns
    -------
    ndarray, shape (N, 3) or (P, N, 3)
    """
    t, rot = _frames(theta)
    d = np.asarray(points, dtype=float) - np.asarray(centre, dtype=float)
    # Row vectors: (R d)^T = d^T R^T.
    return d @ np.swapaxes(rot, -1, -2) + t


def inverse(theta, points, centre) -> np.ndarray:
    """Map search-space points to the model frame: ``s_bar = g(theta)^{-1} s_W``.

    Shapes as in :func:`apply`.
    """
    t, rot = _frames(theta)
    d = np.asarray(points, dtype=float) - t
    return d @ rot + np.asarray(centre, dtype=float)


def inverse_jacobian(theta, points, centre) -> np.ndarray:
    """Jacobian ``J = d(g(theta)^{-1} s) / d(dt, dr)`` (paper Lemma 1, local parametrization).

    ``J = [-R^T, [q_s]_x]`` with ``q_s = R^T (s - t)`` (module docstring);
    ``centre`` does not enter it and is taken for symmetry with :func:`inverse`.

    Returns
    -------
    ndarray, shape (N, 3, 6) or (P, N, 3, 6)
        In W length units per length unit (first three columns) and per rad.
    """
    t, rot = _frames(theta)
    q = (np.asarray(points, dtype=float) - t) @ rot
    rot = rot[..., None, :, :]
    shape = q.shape[:-1]
    jac = np.zeros(shape + (3, 6))
    jac[..., :, :3] = -np.swapaxes(np.broadcast_to(rot, shape + (3, 3)), -1, -2)
    jac[..., 0, 4], jac[..., 0, 5] = -q[..., 2], q[..., 1]
    jac[..., 1, 3], jac[..., 1, 5] = q[..., 2], -q[..., 0]
    jac[..., 2, 3], jac[..., 2, 4] = -q[..., 1], q[..., 0]
    return jac


def inverse_jacobian_transpose(theta, model_offsets, vectors) -> np.ndarray:
    """``J^T v`` without forming ``J``: ``(-R v, v x q_s)`` (see :func:`inverse_jacobian`).

    Parameters
    ----------
    theta : array_like, shape (P, 6)
    model_offsets : array_like, shape (P, N, 3)
        ``q_s = s_bar - c_P``, the mapped points relative to the model centre.
    vectors : array_like, shape (P, N, 3)
        Model-frame vectors ``v`` (e.g. the model gradient at ``s_bar``).

    Returns
    -------
    ndarray, shape (P, N, 6)
        The pull-back of ``v`` to the pose's tangent space (translation, then rotation).
    """
    rot = rotation_matrix(quaternion_from_rotvec(_poses(theta)[..., 3:]))
    v = np.asarray(vectors, dtype=float)
    return np.concatenate([-(v @ np.swapaxes(rot, -1, -2)),
                           np.cross(v, np.asarray(model_offsets, dtype=float))], axis=-1)
