"""Compiled (numba) kernels of stage 2; imported only through
:func:`ergoloc.localization.backends.compiled`, when the extra ``fast`` is installed.

Each kernel is the loop form of a numpy reference implementation:

- :func:`node_bounds` of :func:`ergoloc.localization.bound_kernel.node_bounds_numpy`;
- :func:`log_likelihood` and :func:`log_prob` of
  :class:`ergoloc.localization.likelihood.ContactLikelihood` on a
  :class:`~ergoloc.models.grid.GridModel`;
- :func:`information_matrix` of
  :func:`ergoloc.localization.eid.expected_information_matrix` on a
  :class:`~ergoloc.models.grid.GridModel`;
- :func:`inside_mass` of
  :meth:`ergoloc.localization.prior.ContainedPrior.inside_mass`;
- :func:`log_likelihood3`, :func:`log_likelihood_serial3`, :func:`log_prob3`,
  :func:`information_matrix3` and :func:`inside_mass3` (of
  :meth:`ergoloc.localization.prior3.SE3Prior.inside_mass`), the same in SE(3) on a 3-D
  :class:`~ergoloc.models.grid.GridModel` (trilinear lookups, the poses'
  rotation matrices computed in the kernel).

The model lookups repeat the arithmetic of :func:`ergoloc.models.interp.interpolate`
(2-D, bilinear between cell centres, clamped in the outer half cell, 0
outside the closed box) operation for operation, and the pose's ``cos`` and
``sin`` are computed by numpy and passed in, so the two paths differ only in
the order of sums.
"""

from __future__ import annotations

import math

import numba
import numpy as np

_jit = numba.njit(cache=True, nogil=True)
#: Kernels whose outer loop runs on all cores (each output entry is summed by one thread in
#: a fixed order, so the results do not depend on the number of threads).
_parallel = numba.njit(cache=True, nogil=True, parallel=True)


@_jit
def _axis(x, lower, extent, n):
    """Lower corner index, its offset to the next centre and the fraction along one axis;
    index -1 outside the closed interval."""
    t = x - lower
    if t < 0.0 or t > extent:
        return -1, 0, 0.0
    t *= n / extent
    t -= 0.5
    t = min(max(t, 0.0), n - 1.0)
    i0 = min(int(t), max(n - 2, 0))
    return i0, (1 if n > 1 else 0), t - i0


@_jit
def _lerp2(v00, v10, v01, v11, fx, fy):
    """Bilinear blend of the corners ``v[y][x]``, in the order of ``interpolate``."""
    low = (v10 - v00) * fx + v00
    high = (v11 - v01) * fx + v01
    return (high - low) * fy + low


@_jit
def _probability(values, box, mx, my):
    """p at a model-frame point (0 outside the closed box ``(lx, ex, ly, ey)``).

    Scalars, not the bound arrays, are passed: array arguments of an inner call
    cost reference counting in every iteration."""
    ny, nx = values.shape
    ix, ox, fx = _axis(mx, box[0], box[1], nx)
    iy, oy, fy = _axis(my, box[2], box[3], ny)
    if ix < 0 or iy < 0:
        return 0.0
    return _lerp2(values[iy, ix], values[iy, ix + ox], values[iy + oy, ix],
                  values[iy + oy, ix + ox], fx, fy)


@_jit
def _noisy(p, fp, gain):
    """P(y = 1) of a noisy reading, the loop form of
    :func:`ergoloc.noise.reading_probability` (``gain = 1 - fp - fn``)."""
    return fp + gain * p


@_jit
def _reading_log(p, reading, fp, gain, eps):
    p1 = _noisy(p, fp, gain)
    q = p1 if reading else 1.0 - p1
    return math.log(min(max(q, eps), 1.0 - eps))


@_jit
def _box(lower, upper):
    return (lower[0], upper[0] - lower[0], lower[1], upper[1] - lower[1])


@_jit
def _pose_log_likelihood(tx, ty, c, s, points, readings, counts, values, box, cx, cy, fp, gain,
                         eps):
    """``sum_n c_n log P(y_n | theta, x_n)`` of one pose."""
    total = 0.0
    for n in range(points.shape[0]):
        dx = points[n, 0] - tx
        dy = points[n, 1] - ty
        p = _probability(values, box, c * dx + s * dy + cx, -s * dx + c * dy + cy)
        total += counts[n] * _reading_log(p, readings[n], fp, gain, eps)
    return total


@_parallel
def log_likelihood(theta, cos, sin, points, readings, counts, values, lower, upper, centre,
                   fp, gain, eps):
    """``sum_n c_n log P(y_n | theta_i, x_n)`` for every pose, shape (P,)."""
    box = _box(lower, upper)
    out = np.zeros(theta.shape[0])
    for i in numba.prange(theta.shape[0]):
        out[i] = _pose_log_likelihood(theta[i, 0], theta[i, 1], cos[i], sin[i], points,
                                      readings, counts, values, box, centre[0], centre[1],
                                      fp, gain, eps)
    return out


@_jit
def log_likelihood_serial(theta, cos, sin, points, readings, counts, values, lower, upper,
                          centre, fp, gain, eps):
    """:func:`log_likelihood` on one thread, the same numbers: for calls too small to pay
    for waking the other threads (one pose over a few new readings)."""
    box = _box(lower, upper)
    out = np.zeros(theta.shape[0])
    for i in range(theta.shape[0]):
        out[i] = _pose_log_likelihood(theta[i, 0], theta[i, 1], cos[i], sin[i], points,
                                      readings, counts, values, box, centre[0], centre[1],
                                      fp, gain, eps)
    return out


@_jit
def log_prob(theta, cos, sin, points, readings, values, lower, upper, centre, fp, gain, eps):
    """``log P(y_n | theta_i, x_n)``, shape (P, N)."""
    box = _box(lower, upper)
    cx, cy = centre[0], centre[1]
    out = np.empty((theta.shape[0], points.shape[0]))
    for i in range(theta.shape[0]):
        tx, ty, c, s = theta[i, 0], theta[i, 1], cos[i], sin[i]
        for n in range(points.shape[0]):
            dx = points[n, 0] - tx
            dy = points[n, 1] - ty
            p = _probability(values, box, c * dx + s * dy + cx, -s * dx + c * dy + cy)
            out[i, n] = _reading_log(p, readings[n], fp, gain, eps)
    return out


@_parallel
def information_matrix(theta, cos, sin, weights, points, values, gradient, lower, upper,
                       centre, fp, gain, sigma2, floor):
    """``sum_j w_j g g^T / Sigma`` at every point (Lemma 1), shape (N, 3, 3);
    ``sigma2 <= 0`` selects the floored Bernoulli variance."""
    ny, nx = values.shape
    lx, ex, ly, ey = _box(lower, upper)
    cx, cy = centre[0], centre[1]
    out = np.zeros((points.shape[0], 3, 3))
    for n in numba.prange(points.shape[0]):
        m00 = m01 = m02 = m11 = m12 = m22 = 0.0
        for j in range(theta.shape[0]):
            c, s = cos[j], sin[j]
            dx = points[n, 0] - theta[j, 0]
            dy = points[n, 1] - theta[j, 1]
            ix, ox, fx = _axis(c * dx + s * dy + cx, lx, ex, nx)
            iy, oy, fy = _axis(-s * dx + c * dy + cy, ly, ey, ny)
            if ix < 0 or iy < 0:
                continue
            x1, y1 = ix + ox, iy + oy
            p = _lerp2(values[iy, ix], values[iy, x1], values[y1, ix], values[y1, x1], fx, fy)
            gx = _lerp2(gradient[iy, ix, 0], gradient[iy, x1, 0], gradient[y1, ix, 0],
                        gradient[y1, x1, 0], fx, fy)
            gy = _lerp2(gradient[iy, ix, 1], gradient[iy, x1, 1], gradient[y1, ix, 1],
                        gradient[y1, x1, 1], fx, fy)
            gamma = min(max(_noisy(p, fp, gain), 0.0), 1.0)
            var = sigma2 if sigma2 > 0.0 else max(gamma * (1.0 - gamma), floor)
            # J = [[-c, -s, -s dx + c dy], [s, -c, -c dx - s dy]]; g = gain J^T dGamma.
            g0 = gain * (-c * gx + s * gy)
            g1 = gain * (-s * gx - c * gy)
            g2 = gain * ((-s * dx + c * dy) * gx + (-c * dx - s * dy) * gy)
            scale = weights[j] / var
            m00 += scale * g0 * g0
            m01 += scale * g0 * g1
            m02 += scale * g0 * g2
            m11 += scale * g1 * g1
            m12 += scale * g1 * g2
            m22 += scale * g2 * g2
        out[n, 0, 0], out[n, 0, 1], out[n, 0, 2] = m00, m01, m02
        out[n, 1, 0], out[n, 1, 1], out[n, 1, 2] = m01, m11, m12
        out[n, 2, 0], out[n, 2, 1], out[n, 2, 2] = m02, m12, m22
    return out


@_jit
def inside_mass(theta, cos, sin, support, weights, centre, lower, upper):
    """Share of the support weight each pose keeps inside the box, shape (P,)
    (``ContainedPrior.inside_mass``)."""
    out = np.zeros(theta.shape[0])
    for i in range(theta.shape[0]):
        c, s, tx, ty = cos[i], sin[i], theta[i, 0], theta[i, 1]
        total = 0.0
        for k in range(support.shape[0]):
            dx = support[k, 0] - centre[0]
            dy = support[k, 1] - centre[1]
            x = c * dx - s * dy + tx
            y = s * dx + c * dy + ty
            if lower[0] <= x <= upper[0] and lower[1] <= y <= upper[1]:
                total += weights[k]
        out[i] = total
    return out


@_parallel
def node_bounds(phi, half_angle, uc, half_width, v, radius, contact, counts, maps_contact,
                maps_free, origin, step, window_index, floor, checks, suffix):
    """Upper bounds of ``L_n`` over each node, shape (B,); a node is given up at the first
    check ``i`` (readings summed) where the sum plus ``suffix[i]`` falls below ``floor``."""
    n_nodes, n_read = phi.size, v.shape[0]
    h, w = maps_contact.shape[1], maps_contact.shape[2]
    inv_h = 1.0 / min(step[0], step[1])
    last = window_index.size - 1
    out = np.zeros(n_nodes)
    for b in numba.prange(n_nodes):
        c, s = np.cos(phi[b]), np.sin(phi[b])
        total = 0.0
        check = 0
        for i in range(n_read):
            sx = c * v[i, 0] + s * v[i, 1] + uc[b, 0]
            sy = -s * v[i, 0] + c * v[i, 1] + uc[b, 1]
            need = int(np.ceil((half_width[b] + half_angle[b] * radius[i]) * inv_h + 0.5))
            k = window_index[min(need, last)]
            jx = min(max(int(np.rint((sx - origin[0]) / step[0])), 0), w - 1)
            jy = min(max(int(np.rint((sy - origin[1]) / step[1])), 0), h - 1)
            if contact[i]:
                total += counts[i] * maps_contact[k, jy, jx]
            else:
                total += counts[i] * maps_free[k, jy, jx]
            if check < checks.size and checks[check] == i + 1:
                check += 1
                if total + suffix[i + 1] < floor:
                    total += suffix[i + 1]
                    break
        out[b] = total
    return out


@_jit
def _lerp3(v, iz, iy, ix, oz, oy, ox, fx, fy, fz):
    """Trilinear blend of ``v[z, y, x]`` around a corner, in the order of ``interpolate``
    (x, then y, then z)."""
    x1, y1, z1 = ix + ox, iy + oy, iz + oz
    low = _lerp2(v[iz, iy, ix], v[iz, iy, x1], v[iz, y1, ix], v[iz, y1, x1], fx, fy)
    high = _lerp2(v[z1, iy, ix], v[z1, iy, x1], v[z1, y1, ix], v[z1, y1, x1], fx, fy)
    return (high - low) * fz + low


@_jit
def _rotations(theta):
    """Rotation matrices ``exp([r]x)`` of the poses' rotation vectors, shape (P, 3, 3)
    (the arithmetic of :func:`ergoloc.world.transform3.rotation_matrix` of
    :func:`~ergoloc.world.transform3.quaternion_from_rotvec`)."""
    rot = np.empty((theta.shape[0], 3, 3))
    for j in range(theta.shape[0]):
        rx, ry, rz = theta[j, 3], theta[j, 4], theta[j, 5]
        angle = math.sqrt(rx * rx + ry * ry + rz * rz)
        half = 0.5 * angle
        scale = math.sin(half) / angle if angle > 1e-8 else 0.5 - angle * angle / 48.0
        w, x, y, z = math.cos(half), scale * rx, scale * ry, scale * rz
        norm = math.sqrt(w * w + x * x + y * y + z * z)
        w, x, y, z = w / norm, x / norm, y / norm, z / norm
        rot[j, 0, 0] = 1 - 2 * (y * y + z * z)
        rot[j, 0, 1] = 2 * (x * y - w * z)
        rot[j, 0, 2] = 2 * (x * z + w * y)
        rot[j, 1, 0] = 2 * (x * y + w * z)
        rot[j, 1, 1] = 1 - 2 * (x * x + z * z)
        rot[j, 1, 2] = 2 * (y * z - w * x)
        rot[j, 2, 0] = 2 * (x * z - w * y)
        rot[j, 2, 1] = 2 * (y * z + w * x)
        rot[j, 2, 2] = 1 - 2 * (x * x + y * y)
    return rot


@_jit
def _to_model3(rot, j, tx, ty, tz, px, py, pz, cx, cy, cz):
    """``R_j^T (s - t) + c`` of one point, and ``q = R_j^T (s - t)``."""
    dx, dy, dz = px - tx, py - ty, pz - tz
    qx = rot[j, 0, 0] * dx + rot[j, 1, 0] * dy + rot[j, 2, 0] * dz
    qy = rot[j, 0, 1] * dx + rot[j, 1, 1] * dy + rot[j, 2, 1] * dz
    qz = rot[j, 0, 2] * dx + rot[j, 1, 2] * dy + rot[j, 2, 2] * dz
    return qx, qy, qz, qx + cx, qy + cy, qz + cz


@_jit
def _probability3(values, lower, upper, mx, my, mz):
    nz, ny, nx = values.shape
    ix, ox, fx = _axis(mx, lower[0], upper[0] - lower[0], nx)
    iy, oy, fy = _axis(my, lower[1], upper[1] - lower[1], ny)
    iz, oz, fz = _axis(mz, lower[2], upper[2] - lower[2], nz)
    if ix < 0 or iy < 0 or iz < 0:
        return 0.0
    return _lerp3(values, iz, iy, ix, oz, oy, ox, fx, fy, fz)


@_jit
def _pose_log_likelihood3(theta, rot, j, points, readings, counts, values, lower, upper,
                          centre, fp, gain, eps):
    total = 0.0
    for n in range(points.shape[0]):
        _, _, _, mx, my, mz = _to_model3(rot, j, theta[j, 0], theta[j, 1], theta[j, 2],
                                         points[n, 0], points[n, 1], points[n, 2],
                                         centre[0], centre[1], centre[2])
        p = _probability3(values, lower, upper, mx, my, mz)
        total += counts[n] * _reading_log(p, readings[n], fp, gain, eps)
    return total


@_parallel
def log_likelihood3(theta, points, readings, counts, values, lower, upper, centre, fp, gain,
                    eps):
    """:func:`log_likelihood` in SE(3), poses ``(P, 6)``."""
    rot = _rotations(theta)
    out = np.zeros(theta.shape[0])
    for j in numba.prange(theta.shape[0]):
        out[j] = _pose_log_likelihood3(theta, rot, j, points, readings, counts, values, lower,
                                       upper, centre, fp, gain, eps)
    return out


@_jit
def log_likelihood_serial3(theta, points, readings, counts, values, lower, upper, centre, fp,
                           gain, eps):
    """:func:`log_likelihood3` on one thread, the same numbers."""
    rot = _rotations(theta)
    out = np.zeros(theta.shape[0])
    for j in range(theta.shape[0]):
        out[j] = _pose_log_likelihood3(theta, rot, j, points, readings, counts, values, lower,
                                       upper, centre, fp, gain, eps)
    return out


@_jit
def log_prob3(theta, points, readings, values, lower, upper, centre, fp, gain, eps):
    """:func:`log_prob` in SE(3), shape (P, N)."""
    rot = _rotations(theta)
    out = np.empty((theta.shape[0], points.shape[0]))
    for j in range(theta.shape[0]):
        for n in range(points.shape[0]):
            _, _, _, mx, my, mz = _to_model3(rot, j, theta[j, 0], theta[j, 1], theta[j, 2],
                                             points[n, 0], points[n, 1], points[n, 2],
                                             centre[0], centre[1], centre[2])
            p = _probability3(values, lower, upper, mx, my, mz)
            out[j, n] = _reading_log(p, readings[n], fp, gain, eps)
    return out


@_parallel
def information_matrix3(theta, weights, points, values, grad_x, grad_y, grad_z, lower, upper,
                        centre, fp, gain, sigma2, floor):
    """:func:`information_matrix` in SE(3), shape (N, 6, 6): ``g = gain J^T dGamma`` with
    ``J^T v = (-R v, v x q)`` (:func:`ergoloc.world.transform3.inverse_jacobian_transpose`);
    the model gradient is passed as its three component grids."""
    nz, ny, nx = values.shape
    rot = _rotations(theta)
    out = np.zeros((points.shape[0], 6, 6))
    for n in numba.prange(points.shape[0]):
        row = np.empty(6)
        m = out[n]
        for j in range(theta.shape[0]):
            qx, qy, qz, mx, my, mz = _to_model3(rot, j, theta[j, 0], theta[j, 1], theta[j, 2],
                                                points[n, 0], points[n, 1], points[n, 2],
                                                centre[0], centre[1], centre[2])
            ix, ox, fx = _axis(mx, lower[0], upper[0] - lower[0], nx)
            iy, oy, fy = _axis(my, lower[1], upper[1] - lower[1], ny)
            iz, oz, fz = _axis(mz, lower[2], upper[2] - lower[2], nz)
            if ix < 0 or iy < 0 or iz < 0:
                continue
            gx = _lerp3(grad_x, iz, iy, ix, oz, oy, ox, fx, fy, fz)
            gy = _lerp3(grad_y, iz, iy, ix, oz, oy, ox, fx, fy, fz)
            gz = _lerp3(grad_z, iz, iy, ix, oz, oy, ox, fx, fy, fz)
            if gx == 0.0 and gy == 0.0 and gz == 0.0:
                continue
            p = _lerp3(values, iz, iy, ix, oz, oy, ox, fx, fy, fz)
            gamma = min(max(_noisy(p, fp, gain), 0.0), 1.0)
            var = sigma2 if sigma2 > 0.0 else max(gamma * (1.0 - gamma), floor)
            for a in range(3):
                row[a] = -gain * (rot[j, a, 0] * gx + rot[j, a, 1] * gy + rot[j, a, 2] * gz)
            row[3] = gain * (gy * qz - gz * qy)
            row[4] = gain * (gz * qx - gx * qz)
            row[5] = gain * (gx * qy - gy * qx)
            scale = weights[j] / var
            for a in range(6):
                for b in range(a, 6):
                    m[a, b] += scale * row[a] * row[b]
        for a in range(6):
            for b in range(a):
                m[a, b] = m[b, a]
    return out


@_jit
def inside_mass3(theta, support, weights, centre, lower, upper):
    """:func:`inside_mass` in SE(3) (``SE3Prior.inside_mass``), shape (P,)."""
    rot = _rotations(theta)
    out = np.zeros(theta.shape[0])
    for j in range(theta.shape[0]):
        total = 0.0
        for k in range(support.shape[0]):
            inside = True
            for a in range(3):
                x = theta[j, a]
                for b in range(3):
                    x += rot[j, a, b] * (support[k, b] - centre[b])
                if x < lower[a] or x > upper[a]:
                    inside = False
                    break
            if inside:
                total += weights[k]
        out[j] = total
    return out
