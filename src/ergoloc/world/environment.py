"""Environments: finite sets of objects, in the model frame or moved (paper Sec. III, VI).

An :class:`Environment` is the union of its shapes (the set sigma of the
paper).  ``contains`` is the union's membership, ``signed_distance`` the
minimum of the shapes' signed distances (exact outside the union and for
disjoint objects; inside overlapping objects it is the deepest of the
individual penetrations), ``object_index`` the index of the first shape
containing a point (-1 in free space) and ``occupancy`` the membership on a
cell-centred grid in the image convention of :mod:`ergoloc.grids`.

A :class:`MovedEnvironment` is an environment after the rigid motion
``g(theta)`` of Sec. VI, ``s_W = R(phi)(s_P - c_P) + t`` in the plane
(:mod:`ergoloc.world.transform`) or ``s_W = R(r)(s_P - c_P) + t`` in space
(:mod:`ergoloc.world.transform3`).  Queries at points of the search space W
are answered by mapping them back to the model frame with
``g(theta)^{-1}``, so no shape needs a moved form; rigid motions preserve
distances, so signed distances stay exact.

Recommended import::

    from ergoloc.world.environment import Environment, MovedEnvironment
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np

from ergoloc.grids import grid_points
from ergoloc.validation import check_array
from ergoloc.world import transform3
from ergoloc.world.shapes import Shape, as_points
from ergoloc.world.transform import apply, inverse

#: Cells per axis of the sampled bounding box of a moved 3-D shape.
BOUNDS_GRID = 32


class _Queries:
    """Grid queries shared by environments; subclasses define ``dim`` and ``contains``."""

    dim: int

    def contains(self, points) -> np.ndarray:
        raise NotImplementedError

    def occupancy(self, lower, upper, shape) -> np.ndarray:
        """Membership of the cell centres of a grid.

        Parameters
        ----------
        lower, upper : array_like, shape (dim,)
            Grid box in coordinate order.
        shape : sequence of int, length dim
            Array shape in the image convention ``(n_{v-1}, ..., n_0)``.

        Returns
        -------
        ndarray of bool, shape ``shape``
        """
        pts = grid_points(lower, upper, shape)
        if pts.shape[1] != self.dim:
            raise ValueError(f"lower: must have {self.dim} coordinates for a {self.dim}-D "
                             f"environment, got {pts.shape[1]}")
        return self.contains(pts).reshape(tuple(int(s) for s in shape))


class Environment(_Queries):
    """Union of solid objects in the model frame.

    Parameters
    ----------
    shapes : sequence of Shape
        The objects, all of the same dimension.  May be empty only when
        ``dim`` is given (an empty environment: no contact anywhere).
    dim : int, optional
        Dimension; required for an empty environment, checked otherwise.
    """

    def __init__(self, shapes: Sequence[Shape], dim: int | None = None):
        shapes = tuple(shapes)
        for i, s in enumerate(shapes):
            if not isinstance(s, Shape):
                raise ValueError(f"shapes: entry {i} must be a Shape, got {type(s).__name__}")
        dims = {s.dim for s in shapes}
        if len(dims) > 1:
            raise ValueError(f"shapes: must all have the same dimension, got {sorted(dims)}")
        if not shapes and dim is None:
            raise ValueError("dim: must be given for an environment without shapes")
        if dim is not None and dim not in (2, 3):
            raise ValueError(f"dim: must be 2 or 3, got {dim!r}")
        if dim is not None and dims and dims != {dim}:
            raise ValueError(f"dim: the shapes are {dims.pop()}-D, got dim={dim}")
        self.shapes = shapes
        self.dim = int(dim) if dim is not None else dims.pop()

    def __len__(self) -> int:
        return len(self.shapes)

    def __iter__(self) -> Iterator[Shape]:
        return iter(self.shapes)

    def __getitem__(self, index: int) -> Shape:
        return self.shapes[index]

    def __repr__(self) -> str:
        return f"Environment({list(self.shapes)!r})"

    def contains(self, points) -> np.ndarray:
        """Whether points ``(N, dim)`` lie in some object, bool ``(N,)``."""
        return self.object_index(points) >= 0

    def signed_distance(self, points) -> np.ndarray:
        """Minimum signed distance over the objects, ``(N,)`` (``+inf`` if there are none)."""
        return self.object_distances(points).min(axis=0, initial=np.inf)

    def object_distances(self, points) -> np.ndarray:
        """Signed distance of points ``(N, dim)`` to each object, ``(n_objects, N)``."""
        p = as_points(points, self.dim)
        out = np.empty((len(self), len(p)))
        for i, s in enumerate(self.shapes):
            out[i] = s.signed_distance(p)
        return out

    def object_index(self, points) -> np.ndarray:
        """Index of the first object containing each point, -1 in free space, int ``(N,)``."""
        p = as_points(points, self.dim)
        out = np.full(len(p), -1, dtype=int)
        for i in range(len(self.shapes) - 1, -1, -1):
            out[self.shapes[i].contains(p)] = i
        return out

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box ``(lo, hi)`` of all objects, each ``(dim,)``."""
        if not self.shapes:
            raise ValueError("shapes: an empty environment has no bounds")
        boxes = [s.bounds() for s in self.shapes]
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    def outlines(self, n: int = 200) -> list[np.ndarray]:
        """Counter-clockwise outline ``(n, 2)`` of every object (planar environments only)."""
        if self.dim != 2:
            raise ValueError(f"dim: outlines exist for planar environments only, got {self.dim}-D")
        return [s.outline(n) for s in self.shapes]

    def transformed(self, theta, centre) -> Environment:
        """A new environment whose shapes are moved by ``g(theta)`` (planar only)."""
        if self.dim != 2:
            raise ValueError(f"dim: SE(2) motions need a planar environment, got {self.dim}-D")
        return Environment([s.transformed(theta, centre) for s in self.shapes], dim=2)


class MovedEnvironment(_Queries):
    """An environment moved by ``g(theta)``, queried in the search space W.

    Parameters
    ----------
    environment : Environment
        The environment in the model frame P, planar or spatial.
    theta : array_like, shape (3,) or (6,)
        ``(t_x, t_y, phi)`` in the plane, ``(t, r)`` (``r`` a rotation
        vector) in space: pose of the model domain's centre in W.
    centre : array_like, shape (v,)
        Centre ``c_P`` of the model domain.
    """

    def __init__(self, environment: Environment, theta, centre):
        self.dim = environment.dim
        th = check_array("theta", theta, (3 if self.dim == 2 else 6,))
        ctr = check_array("centre", centre, (self.dim,))
        self.environment = environment
        self.theta = th
        self.centre = ctr

    def __repr__(self) -> str:
        return (f"MovedEnvironment({self.environment!r}, theta={self.theta.tolist()}, "
                f"centre={self.centre.tolist()})")

    def __len__(self) -> int:
        return len(self.environment)

    def to_model(self, points) -> np.ndarray:
        """Map search-space points ``(N, v)`` to the model frame: ``g(theta)^{-1} s``."""
        pts = as_points(points, self.dim)
        if self.dim == 3:
            return transform3.inverse(self.theta, pts, self.centre)
        return inverse(self.theta, pts, self.centre)

    def contains(self, points) -> np.ndarray:
        """Membership of W points ``(N, v)`` in the moved objects, bool ``(N,)``."""
        return self.environment.contains(self.to_model(points))

    def signed_distance(self, points) -> np.ndarray:
        """Signed distance of W points ``(N, v)`` to the moved objects, ``(N,)``."""
        return self.environment.signed_distance(self.to_model(points))

    def object_distances(self, points) -> np.ndarray:
        """Signed distance of W points ``(N, v)`` to each moved object, ``(n_objects, N)``
        (a rigid move keeps distances)."""
        return self.environment.object_distances(self.to_model(points))

    def object_index(self, points) -> np.ndarray:
        """Index of the moved object containing each W point, -1 in free space, ``(N,)``."""
        return self.environment.object_index(self.to_model(points))

    def outlines(self, n: int = 200) -> list[np.ndarray]:
        """Outlines ``(n, 2)`` of the moved objects in W (counter-clockwise; planar only)."""
        return [apply(self.theta, o, self.centre) for o in self.environment.outlines(n)]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box ``(lo, hi)`` of the moved objects in W: exact in the plane; in
        space that of the objects' points on a grid of :data:`BOUNDS_GRID` cells per axis
        of each object's box, grown by one cell diagonal (so it holds the objects)."""
        if self.dim == 2:
            return self.as_environment().bounds()
        boxes = [self.shape_bounds(i) for i in range(len(self))]
        return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)

    def shape_bounds(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box ``(lo, hi)`` in W of the moved object ``index`` (3-D: see
        :meth:`bounds`)."""
        if self.dim == 2:
            return self.environment[index].transformed(self.theta, self.centre).bounds()
        shape = self.environment[index]
        lo, hi = shape.bounds()
        pts = grid_points(lo, hi, (BOUNDS_GRID,) * 3)
        inside = pts[shape.contains(pts)]
        pad = float(np.linalg.norm((hi - lo) / BOUNDS_GRID))
        if inside.shape[0] == 0:
            inside = 0.5 * (lo + hi)[None]
            pad = 0.5 * float(np.linalg.norm(hi - lo))
        moved = transform3.apply(self.theta, inside, self.centre)
        return moved.min(axis=0) - pad, moved.max(axis=0) + pad

    def as_environment(self) -> Environment:
        """The equivalent environment with every shape moved into W."""
        return self.environment.transformed(self.theta, self.centre)


def draw_contained_pose(environment: Environment, centre, prior_lower, prior_upper, lower,
                        upper, rng: np.random.Generator, max_draws: int,
                        decimals: int | None = None) -> np.ndarray | None:
    """A pose from a uniform box prior that keeps every object inside a box (rejection).

    Parameters
    ----------
    environment : Environment
        Planar objects in the model frame.
    centre : array_like, shape (2,)
        Centre ``c_P`` of the model domain.
    prior_lower, prior_upper : array_like, shape (3,)
        The uniform prior box over ``(t_x, t_y, phi)``.
    lower, upper : array_like, shape (2,)
        The box (the search space W) that must contain the moved objects.
    rng : numpy.random.Generator
    max_draws : int
        Draws before giving up.
    decimals : int, optional
        Round each draw to this many decimals before testing it (the angle
        kept inside the prior box).

    Returns
    -------
    ndarray, shape (3,), or None when no draw was accepted.
    """
    lo, hi = np.asarray(prior_lower, dtype=float), np.asarray(prior_upper, dtype=float)
    w_lo, w_hi = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    for _ in range(int(max_draws)):
        theta = lo + (hi - lo) * rng.random(3)
        if decimals is not None:
            theta = np.clip(np.round(theta, decimals), lo, hi)
        b_lo, b_hi = MovedEnvironment(environment, theta, centre).bounds()
        if np.all(b_lo >= w_lo) and np.all(b_hi <= w_hi):
            return theta
    return None
