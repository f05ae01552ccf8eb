"""Exact unsigned distances from points to triangle meshes.

``unsigned_distance`` is the fast path (libigl's AABB tree, C++); ``point_triangle_distance`` is a
vectorised pure-numpy reference for one triangle per point, which tests use as ground truth.

Measured on a 14,068-face garment with 120,000 points spread like the UDF samples, one core:
``igl.point_mesh_squared_distance`` and a reused ``igl.AABB`` take the same time (building the
tree is about 0.02 s of it), so the simpler call is used; querying the points in Morton (Z-curve)
order, so that consecutive queries walk the same tree nodes, takes about 0.30 s instead of 0.40 s.
"""

from __future__ import annotations

import igl
import numpy as np

from sketch2cloth.geometry.topology import InvalidMeshError, as_faces, as_vertices


def unsigned_distance(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Exact Euclidean distance from each point to the nearest point of a triangle mesh.

    Args:
        points: (N, 3) float array of query points (any float dtype; computed in float64).
        vertices: (V, 3) float array.
        faces: (F, 3) int array, F >= 1.

    Returns:
        (N,) float64 distances.

    Raises:
        InvalidMeshError: wrongly shaped or non-finite input, or a mesh without faces.
    """
    points = np.ascontiguousarray(as_vertices(points, "points"))
    vertices = np.ascontiguousarray(as_vertices(vertices))
    faces = np.ascontiguousarray(as_faces(faces, len(vertices)))
    if len(faces) == 0:
        raise InvalidMeshError("cannot measure distances to a mesh without faces")
    if len(points) == 0:
        return np.zeros(0, dtype=np.float64)
    order = morton_order(points)
    squared_sorted, _, _ = igl.point_mesh_squared_distance(points[order], vertices, faces)
    squared = np.empty(len(points), dtype=np.float64)
    squared[order] = squared_sorted
    return np.sqrt(np.maximum(squared, 0.0))


def _spread_bits(x: np.ndarray) -> np.ndarray:
    """Insert two zero bits after each of the low 10 bits of x (int64 array)."""
    x = x & 0x3FF
    x = (x | (x << 16)) & 0x030000FF
    x = (x | (x << 8)) & 0x0300F00F
    x = (x | (x << 4)) & 0x030C30C3
    return (x | (x << 2)) & 0x09249249


def morton_order(points: np.ndarray) -> np.ndarray:
    """Permutation that sorts points along a Z-order curve over their bounding box.

    Args:
        points: (N, 3) float array.

    Returns:
        (N,) int64 indices; ``points[order]`` runs through space cell by cell (1024^3 cells).
    """
    low = points.min(axis=0)
    span = max(float(np.ptp(points, axis=0).max()), np.finfo(np.float64).tiny)
    cells = np.minimum(((points - low) * (1024.0 / span)).astype(np.int64), 1023)
    key = _spread_bits(cells[:, 0]) | (_spread_bits(cells[:, 1]) << 1)
    key |= _spread_bits(cells[:, 2]) << 2
    return np.argsort(key, kind="stable")


def closest_point_on_triangle(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Closest point of triangle i to point i (Ericson, Real-Time Collision Detection, 5.1.5).

    The Voronoi regions of the vertices, then of the edges, then the face are tested in that
    order. Triangles of zero area (collapsed to a segment or a point) are measured as the
    nearest of their three edges instead.

    Args:
        points: (N, 3) float array.
        triangles: (N, 3, 3) float array, triangles[i, k] the k-th corner of triangle i.

    Returns:
        (N, 3) float64 closest points.
    """
    p = as_vertices(points, "points")
    tri = np.asarray(triangles, dtype=np.float64)
    if tri.shape != (len(p), 3, 3):
        raise InvalidMeshError(f"triangles must have shape ({len(p)}, 3, 3), got {tri.shape}")
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    ab, ac = b - a, c - a

    def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.einsum("ij,ij->i", u, v)

    ap, bp, cp = p - a, p - b, p - c
    d1, d2 = dot(ab, ap), dot(ac, ap)
    d3, d4 = dot(ab, bp), dot(ac, bp)
    d5, d6 = dot(ab, cp), dot(ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2

    with np.errstate(divide="ignore", invalid="ignore"):
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        total = va + vb + vc
        v_in, w_in = vb / total, vc / total
    regions = [
        (d1 <= 0) & (d2 <= 0),
        (d3 >= 0) & (d4 <= d3),
        (vc <= 0) & (d1 >= 0) & (d3 <= 0),
        (d6 >= 0) & (d5 <= d6),
        (vb <= 0) & (d2 >= 0) & (d6 <= 0),
        (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
    ]
    candidates = [
        a,
        b,
        a + t_ab[:, None] * ab,
        c,
        a + t_ac[:, None] * ac,
        b + t_bc[:, None] * (c - b),
    ]
    out = a + v_in[:, None] * ab + w_in[:, None] * ac
    # Apply in reverse so the first region that holds wins.
    for mask, candidate in zip(regions[::-1], candidates[::-1], strict=True):
        out = np.where(mask[:, None], candidate, out)
    flat = np.linalg.norm(np.cross(ab, ac), axis=1) == 0.0
    if flat.any():
        out[flat] = _closest_on_edges(p[flat], tri[flat])
    return out


def _closest_on_edges(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Closest point of the three edges of triangle i to point i; (N, 3), (N, 3, 3) -> (N, 3)."""
    start = triangles
    step = np.roll(triangles, -1, axis=1) - start
    length2 = np.einsum("nki,nki->nk", step, step)
    along = np.einsum("nki,nki->nk", points[:, None] - start, step)
    t = np.clip(np.divide(along, length2, out=np.zeros_like(along), where=length2 > 0), 0, 1)
    nearest = start + t[..., None] * step
    best = np.linalg.norm(nearest - points[:, None], axis=2).argmin(axis=1)
    return nearest[np.arange(len(points)), best]


def point_triangle_distance(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Exact distance from point i to triangle i, in pure numpy.

    Args:
        points: (N, 3) float array.
        triangles: (N, 3, 3) float array.

    Returns:
        (N,) float64 distances.
    """
    p = as_vertices(points, "points")
    return np.linalg.norm(p - closest_point_on_triangle(p, triangles), axis=1)
