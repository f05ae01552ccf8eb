"""Triangulating sewing panels in 2D and stitching them into one 3D sheet.

A panel is a simple polygon (a :class:`~sketch2cloth.garments.outline.SampledOutline`). It is
meshed with a hexagonal grid of interior points plus its boundary samples (Delaunay, then the
triangles outside the polygon are dropped), so every boundary sample is a mesh vertex and front
and back panels share their seam vertices exactly.

The depth of a panel when it is wrapped around the body comes from a Poisson problem: -lap(u) = 1
inside, u = 0 on the seams, free (Neumann) at the openings. For a strip of half-width w the
solution is (w^2 - x^2) / 2, so sqrt(2 u) is exactly a half circle over the strip: the panel
bulges like cloth around a limb or a torso and meets its partner at the seam, whatever the
outline's shape (armpits, crotch, flares).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.spatial import Delaunay, cKDTree
from skimage.measure import points_in_poly

from sketch2cloth.garments.outline import SampledOutline


class PanelError(ValueError):
    """A panel outline that cannot be meshed (self-intersecting, too thin, ...)."""


@dataclass(frozen=True)
class PanelMesh:
    """A triangulated panel.

    Attributes:
        vertices: (V, 2) float64 positions; the first B are the outline samples in order.
        faces: (F, 3) int64, counter-clockwise in the xy plane.
        n_boundary: B.
        stitched: (V,) bool, True for seam vertices (only among the first B).
    """

    vertices: np.ndarray
    faces: np.ndarray
    n_boundary: int
    stitched: np.ndarray


def _hex_grid(lo: np.ndarray, hi: np.ndarray, spacing: float) -> np.ndarray:
    dy = spacing * np.sqrt(3.0) / 2.0
    ys = np.arange(lo[1], hi[1] + dy, dy)
    xs = np.arange(lo[0], hi[0] + spacing, spacing)
    gx, gy = np.meshgrid(xs, ys)
    gx = gx + (np.arange(len(ys))[:, None] % 2) * spacing / 2.0
    return np.stack([gx.ravel(), gy.ravel()], axis=1)


def _dense_boundary(points: np.ndarray, step: float) -> np.ndarray:
    a, b = points, np.roll(points, -1, axis=0)
    n = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / step).astype(int))
    t = np.concatenate([np.arange(k) / k for k in n])
    start = np.repeat(a, n, axis=0)
    end = np.repeat(b, n, axis=0)
    return start + (end - start) * t[:, None]


def triangulate_panel(outline: SampledOutline, spacing: float) -> PanelMesh:
    """Mesh the polygon of ``outline`` with near-equilateral triangles of edge ``spacing``.

    Raises:
        PanelError: if a boundary edge is missing from the triangulation (outline too thin for
            the spacing) or a triangle would join seam vertices only.
    """
    boundary = outline.points
    n_b = len(boundary)
    # Points on both sides of the outline, none within 0.6 spacing of it: every outline edge
    # (at most one spacing long) then has an empty diametral circle, so Delaunay keeps it, and
    # no outline sample lies on the convex hull, where collinear samples give sliver triangles.
    # Outside, a band of two spacings is enough to keep the outline off the hull.
    grid = _hex_grid(boundary.min(0) - 3 * spacing, boundary.max(0) + 3 * spacing, spacing)
    dist, _ = cKDTree(_dense_boundary(boundary, spacing / 8.0)).query(
        grid, distance_upper_bound=2.5 * spacing)
    near = np.isfinite(dist)
    inside = points_in_poly(grid[~near], boundary)
    keep = near & (dist > 0.6 * spacing)
    keep[np.flatnonzero(~near)[inside]] = True
    extra = grid[keep]
    stitched_b = outline.stitched.copy()
    for _attempt in range(4):
        pts = np.concatenate([boundary, extra])
        tri = Delaunay(pts)
        faces = tri.simplices.astype(np.int64)
        centroids = pts[faces].mean(axis=1)
        faces = faces[points_in_poly(centroids, boundary)]
        bad = _chords_between_seams(faces, n_b, stitched_b)
        if len(bad) == 0:
            break
        # Split each chord that joins two seam vertices through the panel: front and back
        # would share it (a non-manifold edge). Its midpoint lies inside the panel.
        extra = np.concatenate([extra, pts[bad].mean(axis=1)])
    else:
        raise PanelError("could not mesh the panel without chords between seam vertices")
    _check_boundary_edges(faces, n_b)
    # Drop the points outside the panel; outline samples keep their indices 0..B-1.
    used = np.zeros(len(pts), dtype=bool)
    used[faces.ravel()] = True
    remap = np.cumsum(used) - 1
    pts, faces = pts[used], remap[faces]
    faces = _ccw(pts, faces)
    stitched = np.zeros(len(pts), dtype=bool)
    stitched[:n_b] = stitched_b
    return PanelMesh(pts, faces, n_b, stitched)


def _edges(faces: np.ndarray) -> np.ndarray:
    """All (3F, 2) directed edges of the faces."""
    return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])


def _boundary_pairs(faces: np.ndarray, n_b: int) -> np.ndarray:
    """Unique undirected edges (E, 2), low index first, whose two ends are outline samples."""
    e = np.sort(_edges(faces), axis=1)
    e = e[e[:, 1] < n_b]
    return np.unique(e[:, 0] * n_b + e[:, 1])


def _chords_between_seams(faces: np.ndarray, n_b: int, stitched: np.ndarray) -> np.ndarray:
    """Edges (E, 2) joining two seam samples that are not neighbours along the outline."""
    keys = _boundary_pairs(faces, n_b)
    e = np.stack([keys // n_b, keys % n_b], axis=1)
    e = e[stitched[e[:, 0]] & stitched[e[:, 1]]]
    gap = e[:, 1] - e[:, 0]
    return e[(gap != 1) & (gap != n_b - 1)]


def _check_boundary_edges(faces: np.ndarray, n_b: int) -> None:
    idx = np.arange(n_b)
    want = np.sort(np.stack([idx, (idx + 1) % n_b], axis=1), axis=1)
    missing = ~np.isin(want[:, 0] * n_b + want[:, 1], _boundary_pairs(faces, n_b))
    if missing.any():
        raise PanelError(f"{int(missing.sum())} outline edges are not in the panel mesh; the "
                         "outline is too thin or self-intersecting for this spacing")
    used = np.zeros(n_b, dtype=bool)
    used[faces[faces < n_b]] = True
    if not used.all():
        raise PanelError("some outline samples are not used by any triangle")


def _ccw(pts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = pts[faces[:, 0]], pts[faces[:, 1]], pts[faces[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    faces = faces.copy()
    flip = cross < 0
    faces[flip] = faces[flip][:, [0, 2, 1]]
    return faces


def cotan_laplacian(vertices: np.ndarray, faces: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
    """Cotangent stiffness matrix (V, V) and lumped vertex areas (V,) of a 2D or 3D mesh."""
    v = vertices
    n = len(v)
    rows, cols, vals = [], [], []
    area = np.zeros(n)
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        a = v[faces[:, j]] - v[faces[:, i]]
        b = v[faces[:, k]] - v[faces[:, i]]
        if v.shape[1] == 2:
            cr = np.abs(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])
        else:
            cr = np.linalg.norm(np.cross(a, b), axis=1)
        cot = (a * b).sum(1) / np.maximum(cr, 1e-12)
        # The angle at vertex i weighs the opposite edge (j, k).
        rows += [faces[:, j], faces[:, k]]
        cols += [faces[:, k], faces[:, j]]
        vals += [0.5 * cot, 0.5 * cot]
        np.add.at(area, faces[:, i], cr / 6.0)
    w = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    ).tocsr()
    lap = sp.diags(np.asarray(w.sum(axis=1)).ravel()) - w
    return lap.tocsr(), area


def panel_depth(panel: PanelMesh) -> np.ndarray:
    """sqrt(2 u) for -lap(u) = 1 with u = 0 on the seams: (V,) float64, 0 at seams.

    Equals the half-circle profile sqrt(w^2 - x^2) across a strip of half-width w.
    """
    lap, area = cotan_laplacian(panel.vertices, panel.faces)
    free = ~panel.stitched
    if not free.any() or free.all():
        raise PanelError("a panel needs both seam vertices and free vertices")
    a = lap[free][:, free]
    u = np.zeros(len(panel.vertices))
    u[free] = spla.spsolve(a.tocsc(), area[free])
    return np.sqrt(2.0 * np.maximum(u, 0.0))


def wrap_panel(panel: PanelMesh, depth: np.ndarray, names: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """Re-space a lifted panel so its triangles keep their size around the wrap.

    Lifting z = sqrt(2 u) stretches the triangles next to a seam, where the surface turns
    vertical. Read locally as a strip of half-width w, a vertex at distance s from the seam with
    depth d sits at t = (d^2 - s^2) / (d^2 + s^2) of the way from the strip's centre line to the
    seam, with w = (d^2 + s^2) / (2 s). Placing it at angle phi = t pi / 2 around the ellipse
    instead, x = w sin(phi) and z = w cos(phi), spaces the vertices evenly along the arc: the
    same cross-section, sampled evenly. Vertices with t <= 0 (where two seams meet, the strip
    reading does not apply) stay put. Outline samples on openings slide along the outline only.

    Args:
        panel: the flat panel.
        depth: (V,) sqrt(2 u) from :func:`panel_depth`.
    Returns:
        shift: (V, 2) displacement of the flat positions (smoothed, 0 on the seams);
        d: (V,) the depth at the displaced positions (before the aspect ratio).
    """
    v = panel.vertices
    n_b = panel.n_boundary
    idx = np.arange(n_b)
    nxt = (idx + 1) % n_b
    seam_edges = idx[panel.stitched[idx] & panel.stitched[nxt]]
    a, b = v[seam_edges], v[nxt[seam_edges]]
    k = 8
    t = (np.arange(k) / k)[None, :, None]
    dense = (a[:, None, :] + (b - a)[:, None, :] * t).reshape(-1, 2)
    s, nearest = cKDTree(dense).query(v)
    s = np.maximum(s, 1e-9)
    d = depth
    tt = (d**2 - s**2) / (d**2 + s**2)
    w = (d**2 + s**2) / (2 * s)
    active = (tt > 0) & ~panel.stitched
    phi = np.where(active, tt, 0.0) * np.pi / 2
    shift = np.where(active, w * np.sin(phi) - w * np.where(active, tt, 0.0), 0.0)
    direction = (dense[nearest] - v) / s[:, None]
    # Openings: move along the outline's tangent only, so the outline keeps its shape.
    tangent = v[nxt] - v[(idx - 1) % n_b]
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    on_b = direction[:n_b]
    direction[:n_b] = tangent * (on_b * tangent).sum(1, keepdims=True)
    new_d = np.where(active, w * np.cos(phi), d)
    return smooth_field(panel, shift[:, None] * direction, panel.stitched), new_d


def smooth_field(panel: PanelMesh, field: np.ndarray, pinned: np.ndarray,
                 iterations: int = 3) -> np.ndarray:
    """Average a per-vertex field (V, k) with its neighbours; ``pinned`` (V,) rows keep 0."""
    n = len(panel.vertices)
    f = panel.faces
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e = np.concatenate([e, e[:, ::-1]])
    adj = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
    adj.data[:] = 1.0
    adj = sp.diags(1.0 / np.asarray(adj.sum(axis=1)).ravel()) @ adj
    out = np.where(pinned[:, None], 0.0, field)
    for _ in range(iterations):
        out = 0.5 * out + 0.5 * (adj @ out)
        out[pinned] = 0.0
    return out


def folded_edges(vertices: np.ndarray, faces: np.ndarray, min_cos: float = -0.3) -> int:
    """Interior edges (count) across which a sheet (V, 3), (F, 3) folds back on itself.

    Two faces sharing an edge whose normals point against each other (cosine below
    ``min_cos``) mean the surface turned over there; a degenerate face counts as a fold too.
    """
    v, f = vertices, faces
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    length = np.linalg.norm(n, axis=1)
    scale = np.median(length) + 1e-30
    n = n / np.maximum(length, 1e-30)[:, None]
    e = np.sort(_edges(f), axis=1)
    keys = e[:, 0] * len(v) + e[:, 1]
    face_of = np.tile(np.arange(len(f)), 3)
    order = np.argsort(keys, kind="stable")
    keys, face_of = keys[order], face_of[order]
    same = keys[1:] == keys[:-1]
    a, b = face_of[:-1][same], face_of[1:][same]
    folds = int(((n[a] * n[b]).sum(axis=1) < min_cos).sum())
    return folds + int((length < 1e-6 * scale).sum())
