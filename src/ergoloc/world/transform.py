"""Planar rigid transforms g(theta) in SE(2) (paper Sec. VI).

Convention (fixed across ergoloc): ``theta = (t_x, t_y, phi)`` and g(theta)
maps the model frame P to the search space W by

    s_W = R(phi) (s_P - c_P) + t,

where ``c_P`` is the centre of the model domain, so theta is the pose of the
model domain's centre in W.  The inverse is ``s_P = R(phi)^T (s_W - t) + c_P``.
Angles are wrapped to ``[-pi, pi)``.

All functions broadcast over a batch of transforms ``theta`` of shape
``(P, 3)`` and points of shape ``(N, 2)``; a single ``theta`` of shape ``(3,)``
gives results without the leading ``P`` axis.

Recommended import::

    from ergoloc.world.transform import apply, inverse, inverse_jacobian, wrap_angle
"""

from __future__ import annotations

import numpy as np


def wrap_angle(angle):
    """Wrap angles to ``[-pi, pi)``; any shape."""
    return (np.asarray(angle, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


def _split(theta):
    th = np.asarray(theta, dtype=float)
    if th.shape[-1] != 3:
        raise ValueError(f"theta: last axis must have length 3 (t_x, t_y, phi), got {th.shape}")
    return th[..., 0:1], th[..., 1:2], th[..., 2:3]


def apply(theta, points, centre) -> np.ndarray:
    """Map model-frame points to the search space: ``g(theta) s_P``.

    Parameters
    ----------
    theta : array_like, shape (3,) or (P, 3)
    points : array_like, shape (N, 2)
        Points in the model frame P.
    centre : array_like, shape (2,)
        Centre ``c_P`` of the model domain.

    Returns
    -------
    ndarray, shape (N, 2) or (P, N, 2)
    """
    tx, ty, phi = _split(theta)
    d = np.asarray(points, dtype=float) - np.asarray(centre, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    if np.ndim(theta) == 2:
        c, s, tx, ty = c[:, None], s[:, None], tx[:, None], ty[:, None]
    x = c[..., 0] * d[..., 0] - s[..., 0] * d[..., 1] + tx[..., 0]
    y = s[..., 0] * d[..., 0] + c[..., 0] * d[..., 1] + ty[..., 0]
    return np.stack([x, y], axis=-1)


def relative_motion(theta_from, theta_to) -> np.ndarray:
    """The rigid motion ``x -> R(phi) x + t`` of W, as ``(t_x, t_y, phi)`` about the origin,
    that takes an environment at pose ``theta_from`` to pose ``theta_to``.

    ``g(theta_to) g(theta_from)^{-1}``: ``phi = phi_to - phi_from`` and
    ``t = t_to - R(phi) t_from``, whatever the centre ``c_P``.

    Parameters
    ----------
    theta_from, theta_to : array_like, shape (3,)

    Returns
    -------
    ndarray, shape (3,)
    """
    a, b = np.asarray(theta_from, dtype=float), np.asarray(theta_to, dtype=float)
    phi = float(wrap_angle(b[2] - a[2]))
    c, s = np.cos(phi), np.sin(phi)
    return np.array([b[0] - (c * a[0] - s * a[1]), b[1] - (s * a[0] + c * a[1]), phi])


def inverse(theta, points, centre) -> np.ndarray:
    """Map search-space points to the model frame: ``s_bar = g(theta)^{-1} s_W``.

    Shapes as in :func:`apply`.
    """
    tx, ty, phi = _split(theta)
    p = np.asarray(points, dtype=float)
    ctr = np.asarray(centre, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    if np.ndim(theta) == 2:
        c, s, tx, ty = c[:, None], s[:, None], tx[:, None], ty[:, None]
    dx = p[..., 0] - tx[..., 0]
    dy = p[..., 1] - ty[..., 0]
    x = c[..., 0] * dx + s[..., 0] * dy + ctr[0]
    y = -s[..., 0] * dx + c[..., 0] * dy + ctr[1]
    return np.stack([x, y], axis=-1)


def inverse_jacobian(theta, points, centre) -> np.ndarray:
    """Jacobian ``J = d(g(theta)^{-1} s) / d theta`` (paper Lemma 1).

    With ``d = s - t`` and ``R = R(phi)``, ``s_bar = R^T d + c_P`` gives
    ``ds_bar/dt = -R^T`` and ``ds_bar/dphi = dR^T/dphi d``.

    Returns
    -------
    ndarray, shape (N, 2, 3) or (P, N, 2, 3)
    """
    tx, ty, phi = _split(theta)
    p = np.asarray(points, dtype=float)
    c, s = np.cos(phi), np.sin(phi)
    if np.ndim(theta) == 2:
        c, s, tx, ty = c[:, None], s[:, None], tx[:, None], ty[:, None]
    c, s, tx, ty = c[..., 0], s[..., 0], tx[..., 0], ty[..., 0]
    dx = p[..., 0] - tx
    dy = p[..., 1] - ty
    shape = np.broadcast_shapes(np.shape(dx), np.shape(c))
    jac = np.empty(shape + (2, 3))
    jac[..., 0, 0] = -c
    jac[..., 0, 1] = -s
    jac[..., 1, 0] = s
    jac[..., 1, 1] = -c
    jac[..., 0, 2] = -s * dx + c * dy
    jac[..., 1, 2] = -c * dx - s * dy
    return jac
