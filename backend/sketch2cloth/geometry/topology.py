"""Connectivity of triangle meshes: boundary loops, components, manifoldness, orientation.

Plain functions over numpy arrays. ``faces`` is always an (F, 3) integer array of vertex indices,
``vertices`` an (V, 3) float array. Edges are undirected unless said otherwise; a *boundary edge*
is used by exactly one face, an *interior edge* by two, a *non-manifold edge* by more than two.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components as _graph_components
from scipy.spatial import cKDTree


class InvalidMeshError(ValueError):
    """A vertex or face array has the wrong shape, dtype or values."""


def as_vertices(vertices: np.ndarray, name: str = "vertices") -> np.ndarray:
    """Check an (N, 3) array of finite coordinates.

    Args:
        vertices: (N, 3) array-like of numbers.
        name: what the array is called in error messages.

    Returns:
        (N, 3) float64 array (a copy only when a conversion was needed).

    Raises:
        InvalidMeshError: wrong shape, not numeric, or non-finite values.
    """
    try:
        array = np.asarray(vertices, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidMeshError(f"{name} must be numeric: {exc}") from exc
    if array.ndim != 2 or array.shape[1] != 3:
        raise InvalidMeshError(f"{name} must have shape (N, 3), got {array.shape}")
    if not np.isfinite(array).all():
        raise InvalidMeshError(f"{name} contain non-finite values (NaN or inf)")
    return array


def as_faces(faces: np.ndarray, n_vertices: int | None = None) -> np.ndarray:
    """Check an (F, 3) array of vertex indices.

    Args:
        faces: (F, 3) array-like of non-negative integers.
        n_vertices: when given, every index must be below it.

    Returns:
        (F, 3) int64 array.

    Raises:
        InvalidMeshError: wrong shape, non-integer values, or indices out of range.
    """
    array = np.asarray(faces)
    if array.size == 0:
        return np.zeros((0, 3), dtype=np.int64)
    if array.ndim != 2 or array.shape[1] != 3:
        raise InvalidMeshError(f"faces must have shape (F, 3), got {array.shape}")
    if not np.issubdtype(array.dtype, np.integer):
        raise InvalidMeshError(f"faces must be integer indices, got dtype {array.dtype}")
    array = array.astype(np.int64, copy=False)
    if array.min() < 0:
        raise InvalidMeshError("faces contain negative vertex indices")
    if n_vertices is not None and array.max() >= n_vertices:
        raise InvalidMeshError(
            f"faces index vertex {int(array.max())} but there are only {n_vertices} vertices"
        )
    return array


@dataclass(frozen=True)
class _Edges:
    """Half-edges of a face array grouped by undirected edge.

    half (3F, 2) int64: half-edge k of face f is row 3f + k, from faces[f, k] to faces[f, k+1].
    order (3F,) int64: half-edge rows sorted by undirected edge, so equal edges are adjacent.
    unique (E, 2) int64: undirected edges (lo, hi), smaller index first.
    inverse (3F,) int64: undirected edge of each half-edge.
    counts (E,) int64: faces using each undirected edge.
    """

    half: np.ndarray
    order: np.ndarray
    unique: np.ndarray
    inverse: np.ndarray
    counts: np.ndarray


def stable_order(keys: np.ndarray) -> np.ndarray:
    """``np.argsort(keys, kind="stable")`` of non-negative (N,) int64 keys, sooner: each key
    made unique by its position (key * N + position) and sorted by numpy's default quicksort,
    about twice as fast as its merge sort here; the merge sort where that would overflow."""
    keys = np.asarray(keys)
    n = len(keys)
    if n == 0 or keys.dtype.kind not in "iu":
        return np.argsort(keys, kind="stable")
    top, low = int(keys.max()), int(keys.min())
    if low < 0 or (top + 1) * n >= 2 ** 63:
        return np.argsort(keys, kind="stable")
    return np.argsort(keys.astype(np.int64) * n + np.arange(n, dtype=np.int64))


def _edges(faces: np.ndarray) -> _Edges:
    half = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    lo, hi = half.min(axis=1), half.max(axis=1)
    n = int(faces.max()) + 1
    keys = lo * n + hi
    # One sort gives all of np.unique's answers (which would sort the keys again).
    order = stable_order(keys)
    ordered = keys[order]
    first = np.ones(len(ordered), dtype=bool)
    first[1:] = ordered[1:] != ordered[:-1]
    unique_keys = ordered[first]
    inverse = np.empty(len(keys), dtype=np.int64)
    inverse[order] = np.cumsum(first) - 1
    counts = np.diff(np.append(np.flatnonzero(first), len(ordered)))
    unique = np.stack([unique_keys // n, unique_keys % n], axis=1)
    return _Edges(half, order, unique, inverse, counts)


def boundary_edges(faces: np.ndarray) -> np.ndarray:
    """Undirected edges used by exactly one face.

    Args:
        faces: (F, 3) int array.

    Returns:
        (B, 2) int64 array, smaller vertex index first, sorted.
    """
    faces = as_faces(faces)
    if len(faces) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    edges = _edges(faces)
    return edges.unique[edges.counts == 1]


def boundary_edge_frames(vertices: np.ndarray, faces: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each boundary edge with its face's frame: where the cloth stops, and which way is out.

    Returns:
        a (B, 3), b (B, 3): the edge's ends, in its face's winding order; normals (B, 3): the
        unit normal of the one face that uses the edge; out (B, 3): the unit direction in that
        face's plane, perpendicular to the edge, pointing away from the face (past the rim).
        All float64; B = 0 for a closed mesh.
    """
    # Each directed face edge (a, b) with its face and the vertex opposite it; a boundary edge
    # is one whose undirected key occurs once.
    a_idx = faces.ravel()
    b_idx = faces[:, [1, 2, 0]].ravel()
    opposite = faces[:, [2, 0, 1]].ravel()
    keys = np.sort(np.stack([a_idx, b_idx], axis=1), axis=1)
    _, first, counts = np.unique(keys, axis=0, return_index=True, return_counts=True)
    once = first[counts == 1]
    if not len(once):
        empty = np.zeros((0, 3))
        return empty, empty, empty, empty
    a, b = vertices[a_idx[once]], vertices[b_idx[once]]
    c = vertices[opposite[once]]
    tri = vertices[faces[once // 3]]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-20)
    along = b - a
    along /= np.maximum(np.linalg.norm(along, axis=1, keepdims=True), 1e-20)
    out = (a + b) / 2 - c
    out -= (out * along).sum(axis=1, keepdims=True) * along
    out -= (out * normals).sum(axis=1, keepdims=True) * normals
    out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-20)
    return a, b, normals, out


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Ordered vertex loops along the boundary edges.

    The boundary edges are walked one after another; whenever the walk comes back to a vertex
    it has already passed, the cycle since then is cut off as a loop. So openings that touch
    at a vertex (a pinch) come out as separate simple loops, every loop visits each vertex
    once, and the walk ends after at most one step per boundary edge. On non-manifold input,
    where a vertex has an odd number of boundary edges, a "loop" can be an open chain.

    Args:
        faces: (F, 3) int array.

    Returns:
        list of (L_i,) int64 arrays of vertex indices; loop i runs from its first vertex to its
        last and closes back to the first. Loops are sorted by their smallest vertex index.
    """
    return _walk_loops(boundary_edges(faces))


def _walk_loops(edges: np.ndarray) -> list[np.ndarray]:
    """``boundary_loops``' walk of the boundary edges (B, 2)."""
    ends = edges.reshape(-1)
    by_vertex = stable_order(ends)
    incident: dict[int, list[int]] = {}
    for v, e in zip(ends[by_vertex].tolist(), (by_vertex // 2).tolist(), strict=True):
        incident.setdefault(v, []).append(e)
    used = np.zeros(len(edges), dtype=bool)
    loops: list[list[int]] = []
    for first in range(len(edges)):
        if used[first]:
            continue
        vertex = int(edges[first, 0])
        path, position = [vertex], {vertex: 0}
        while True:
            pending = incident[vertex]
            while pending and used[pending[-1]]:
                pending.pop()
            if not pending:
                break
            edge = pending.pop()
            used[edge] = True
            vertex = int(edges[edge, 0] + edges[edge, 1] - vertex)
            if vertex in position:
                cut = position[vertex]
                loops.append(path[cut:])
                for passed in path[cut + 1 :]:
                    del position[passed]
                del path[cut + 1 :]
            else:
                position[vertex] = len(path)
                path.append(vertex)
        if len(path) > 1:
            loops.append(path)
    loops.sort(key=min)
    return [np.asarray(loop, dtype=np.int64) for loop in loops]


def connected_components(faces: np.ndarray) -> tuple[int, np.ndarray]:
    """Components of faces joined through shared edges (non-manifold edges join all their faces).

    Args:
        faces: (F, 3) int array.

    Returns:
        n: number of components.
        labels: (F,) int64 component of each face, 0 .. n-1.
    """
    faces = as_faces(faces)
    if len(faces) == 0:
        return 0, np.zeros(0, dtype=np.int64)
    edges = _edges(faces)
    return _components(edges.order, edges.inverse, np.arange(len(faces)), len(faces))


def _components(order: np.ndarray, inverse: np.ndarray, rank: np.ndarray, n_faces: int
                ) -> tuple[int, np.ndarray]:
    """Components of ``n_faces`` faces from their half-edges sorted by undirected edge
    (``order``: half-edge rows, ``inverse``: each row's edge); ``rank`` (F,) numbers each
    face among them (by the row's face, ``row // 3``)."""
    sorted_edge = inverse[order]
    same = sorted_edge[1:] == sorted_edge[:-1]
    a = rank[order[:-1][same] // 3]
    b = rank[order[1:][same] // 3]
    graph = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n_faces,) * 2)
    n, labels = _graph_components(graph, directed=False)
    return int(n), labels.astype(np.int64)


class FaceSubsets:
    """Boundary and pieces of parts of one mesh, its edges sorted once.

    Each method answers for ``faces[keep]`` exactly as the function of its name does, but
    those sort the half-edges of the faces they are given anew each time; a caller that tries
    many cuts of one mesh (``sketch.opening.cut_front_opening``) has them sorted once.

    Args:
        faces: (F, 3) int array, the whole mesh.
    """

    def __init__(self, faces: np.ndarray) -> None:
        self.faces = as_faces(faces)
        self._edges = _edges(self.faces) if len(self.faces) else None

    def _keep(self, keep: np.ndarray) -> np.ndarray:
        keep = np.asarray(keep, dtype=bool)
        if keep.shape != (len(self.faces),):
            raise InvalidMeshError(f"keep must have shape ({len(self.faces)},), got "
                                   f"{keep.shape}")
        return keep

    def boundary_edges(self, keep: np.ndarray) -> np.ndarray:
        """``boundary_edges(faces[keep])``: (B, 2) int64, smaller index first, sorted."""
        keep = self._keep(keep)
        if self._edges is None or not keep.any():
            return np.zeros((0, 2), dtype=np.int64)
        used = np.bincount(self._edges.inverse[np.repeat(keep, 3)],
                           minlength=len(self._edges.unique))
        return self._edges.unique[used == 1]

    def boundary_loops(self, keep: np.ndarray) -> list[np.ndarray]:
        """``boundary_loops(faces[keep])``."""
        return _walk_loops(self.boundary_edges(keep))

    def connected_components(self, keep: np.ndarray) -> tuple[int, np.ndarray]:
        """``connected_components(faces[keep])``: the count and (K,) labels of the kept
        faces, in their order."""
        keep = self._keep(keep)
        if self._edges is None or not keep.any():
            return 0, np.zeros(0, dtype=np.int64)
        order = self._edges.order[keep[self._edges.order // 3]]
        rank = np.cumsum(keep) - 1
        return _components(order, self._edges.inverse, rank, int(keep.sum()))


def non_manifold_edges(faces: np.ndarray) -> int:
    """Number of undirected edges used by more than two faces.

    Args:
        faces: (F, 3) int array.
    """
    faces = as_faces(faces)
    if len(faces) == 0:
        return 0
    return int((_edges(faces).counts > 2).sum())


def corner_fans(faces: np.ndarray) -> np.ndarray:
    """(3F,) int64 fan label of every face corner (corner 3f + k holds faces[f, k]).

    The corners around a vertex are joined across the edges used by exactly two faces; each
    connected set is one fan. A manifold vertex has one fan; a bow-tie vertex (two pieces of
    surface touching at a point) has two or more.

    Args:
        faces: (F, 3) int array, F >= 1.
    """
    faces = as_faces(faces)
    return _corner_fans(faces, _edges(faces))


def _manifold_pairs(edges: _Edges) -> tuple[np.ndarray, np.ndarray]:
    """(h1, h2): the two half-edge rows (row // 3 is the face) of every edge used by exactly
    two faces."""
    sorted_edge = edges.inverse[edges.order]
    pair = (edges.counts[sorted_edge] == 2) & np.r_[sorted_edge[1:] == sorted_edge[:-1], False]
    return edges.order[pair], edges.order[np.flatnonzero(pair) + 1]


def _corner_fans(faces: np.ndarray, edges: _Edges) -> np.ndarray:
    """``corner_fans`` of checked faces whose half-edges ``_edges`` sorted."""
    h1, h2 = _manifold_pairs(edges)
    # Half-edge 3f + k starts at corner 3f + k and ends at corner 3f + (k + 1) % 3.
    start1, end1 = h1, h1 - h1 % 3 + (h1 + 1) % 3
    start2, end2 = h2, h2 - h2 % 3 + (h2 + 1) % 3
    same_dir = edges.half[h1, 0] == edges.half[h2, 0]
    a = np.r_[start1, end1]
    b = np.r_[np.where(same_dir, start2, end2), np.where(same_dir, end2, start2)]
    n_corners = 3 * len(faces)
    graph = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(n_corners, n_corners))
    _, fan = _graph_components(graph, directed=False)
    return fan.astype(np.int64)


def non_manifold_vertices(faces: np.ndarray) -> int:
    """Number of vertices whose faces do not form one disc or half-disc.

    The face corners at a vertex are joined across the manifold edges at that vertex; a vertex is
    non-manifold when its corners fall into more than one fan (a bow-tie, two sheets touching at a
    point) or when it lies on a non-manifold edge.

    Args:
        faces: (F, 3) int array.
    """
    faces = as_faces(faces)
    if len(faces) == 0:
        return 0
    return _non_manifold_vertices(faces, _edges(faces))


def _non_manifold_vertices(faces: np.ndarray, edges: _Edges) -> int:
    """``non_manifold_vertices`` of checked, non-empty faces whose half-edges ``_edges``
    sorted."""
    fan = _corner_fans(faces, edges)
    # Distinct (vertex, fan) pairs as one integer key each: a 1-D unique is a plain sort, where
    # a row-wise unique (axis=0) sorts the rows as opaque records, ten times slower.
    fans = int(fan.max()) + 1
    pairs = np.unique(faces.reshape(-1).astype(np.int64) * fans + fan)
    fan_count = np.bincount(pairs // fans, minlength=int(faces.max()) + 1)
    bad = fan_count > 1
    bad[edges.unique[edges.counts > 2].reshape(-1)] = True
    return int(bad.sum())


def is_consistently_oriented(faces: np.ndarray) -> bool:
    """Whether every interior edge is used once in each direction by its two faces.

    A mesh with a non-manifold edge is never consistently oriented.

    Args:
        faces: (F, 3) int array.
    """
    faces = as_faces(faces)
    if len(faces) == 0:
        return True
    return _oriented(faces, _edges(faces))


def _oriented(faces: np.ndarray, edges: _Edges) -> bool:
    """``is_consistently_oriented`` of checked, non-empty faces whose half-edges ``_edges``
    sorted: no edge has more than two half-edges (two of three would run the same way) and the
    two of every other edge run opposite ways."""
    if (edges.counts > 2).any():
        return False
    h1, h2 = _manifold_pairs(edges)
    return bool((edges.half[h1, 0] != edges.half[h2, 0]).all())


def folded_edges(vertices: np.ndarray, faces: np.ndarray) -> int:
    """Number of edges shared by two faces that face opposite ways (a dihedral fold beyond 90
    degrees: their normals' dot product is negative).

    Cloth bends smoothly at a mesh's scale; a fold between neighbouring faces is a crease the
    extraction left (a blister or pleat marching cubes wrapped round a wrong pseudo-sign), and
    a viewer shades the back of the folded face: a dark speck. Degenerate faces (no normal)
    count as no fold.

    Args:
        vertices: (V, 3) float array.
        faces: (F, 3) int array, consistently oriented (``is_consistently_oriented``).
    """
    vertices = as_vertices(vertices)
    faces = as_faces(faces, len(vertices))
    if len(faces) == 0:
        return 0
    first, second = (h // 3 for h in _manifold_pairs(_edges(faces)))
    tri = vertices[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    return int((np.einsum("ij,ij->i", normal[first], normal[second]) < 0).sum())


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area of each triangle.

    Args:
        vertices: (V, 3) float array.
        faces: (F, 3) int array.

    Returns:
        (F,) float64 areas.
    """
    vertices = as_vertices(vertices)
    faces = as_faces(faces, len(vertices))
    tri = vertices[faces]
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


# Chunk size of the vectorised triangle-pair tests: bounds memory to a few hundred MB.
_PAIR_CHUNK = 200_000


def _candidate_pairs(tri: np.ndarray) -> np.ndarray:
    """Pairs of triangles whose bounding spheres about their centroids overlap.

    Triangles much larger than typical are queried with their own radius, so a few large
    triangles do not turn every small one into a candidate of every other.

    Returns:
        (P, 2) int64 pairs of face indices, each unordered pair once.
    """
    centroid = tri.mean(axis=1)
    radius = np.linalg.norm(tri - centroid[:, None], axis=2).max(axis=1)
    limit = 2.0 * float(np.median(radius))
    small = np.flatnonzero(radius <= limit)
    large = np.flatnonzero(radius > limit)
    small_tree = cKDTree(centroid[small])
    pairs = [small[small_tree.query_pairs(2.0 * limit, output_type="ndarray")]]
    if len(large):
        hits = small_tree.query_ball_point(centroid[large], radius[large] + limit)
        lengths = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if lengths.sum():
            partners = small[np.concatenate([np.asarray(h, dtype=np.int64) for h in hits])]
            pairs.append(np.stack([np.repeat(large, lengths), partners], axis=1))
        large_tree = cKDTree(centroid[large])
        pairs.append(
            large[large_tree.query_pairs(2.0 * float(radius[large].max()), output_type="ndarray")]
        )
    return np.concatenate([p.reshape(-1, 2) for p in pairs]).astype(np.int64)


def _orient3(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Six times the signed volume of tetrahedra (a, b, c, d); arrays (..., 3)."""
    return np.einsum("...i,...i->...", np.cross(b - a, c - a), d - a)


def _sign(x: np.ndarray, eps: float) -> np.ndarray:
    """Sign of x with |x| <= eps counted as zero; int8 array of -1, 0, 1."""
    return np.where(x > eps, 1, np.where(x < -eps, -1, 0)).astype(np.int8)


def _orient2(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Twice the signed area of triangles (a, b, c); arrays (..., 2)."""
    u, v = b - a, c - a
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def _edges_pierce(t1: np.ndarray, t2: np.ndarray, eps: float) -> np.ndarray:
    """Whether any edge of t1 meets triangle t2 (t1, t2 (M, 3, 3), not coplanar)."""
    p = t1
    q = np.roll(t1, -1, axis=1)
    a, b, c = (t2[:, None, k] for k in range(3))
    sp, sq = _sign(_orient3(a, b, c, p), eps), _sign(_orient3(a, b, c, q), eps)
    crosses = (sp * sq <= 0) & ~((sp == 0) & (sq == 0))
    s = np.stack([_sign(_orient3(p, q, u, v), eps) for u, v in ((a, b), (b, c), (c, a))])
    same = (s >= 0).all(axis=0) | (s <= 0).all(axis=0)
    return (crosses & same).any(axis=1)


def _coplanar_overlap(t1: np.ndarray, t2: np.ndarray, normal: np.ndarray, eps: float) -> np.ndarray:
    """Whether coplanar triangles t1, t2 (M, 3, 3) overlap, tested in their dominant plane."""
    drop = np.abs(normal).argmax(axis=1)
    keep = np.stack([(drop + 1) % 3, (drop + 2) % 3], axis=1)
    p1 = np.take_along_axis(t1, keep[:, None, :], axis=2)
    p2 = np.take_along_axis(t2, keep[:, None, :], axis=2)
    a, b = p1[:, :, None], np.roll(p1, -1, axis=1)[:, :, None]
    c, d = p2[:, None, :], np.roll(p2, -1, axis=1)[:, None, :]
    s1, s2 = _sign(_orient2(a, b, c), eps), _sign(_orient2(a, b, d), eps)
    s3, s4 = _sign(_orient2(c, d, a), eps), _sign(_orient2(c, d, b), eps)
    cross = (s1 * s2 <= 0) & (s3 * s4 <= 0) & ~((s1 == 0) & (s2 == 0))
    segments_meet = cross.reshape(len(t1), -1).any(axis=1)

    def inside(point: np.ndarray, tri: np.ndarray) -> np.ndarray:
        s = np.stack([_orient2(tri[:, k], tri[:, (k + 1) % 3], point) for k in range(3)], axis=1)
        return (s >= -eps).all(axis=1) | (s <= eps).all(axis=1)

    return segments_meet | inside(p1[:, 0], p2) | inside(p2[:, 0], p1)


def _pairs_intersect(t1: np.ndarray, t2: np.ndarray, scale: float) -> np.ndarray:
    """Exact-in-spirit triangle-triangle test for pairs t1[i], t2[i] (M, 3, 3)."""
    eps = 1e-12 * scale**3
    n1 = np.cross(t1[:, 1] - t1[:, 0], t1[:, 2] - t1[:, 0])
    n2 = np.cross(t2[:, 1] - t2[:, 0], t2[:, 2] - t2[:, 0])
    d2 = np.einsum("mki,mi->mk", t2 - t1[:, None, 0], n1)
    d1 = np.einsum("mki,mi->mk", t1 - t2[:, None, 0], n2)
    separated = ((d2 > eps).all(1) | (d2 < -eps).all(1)) | ((d1 > eps).all(1) | (d1 < -eps).all(1))
    result = np.zeros(len(t1), dtype=bool)
    # Coplanar: T2's vertices within 1e-10 of the mesh size of T1's plane.
    plane_tol = 1e-10 * scale * np.linalg.norm(n1, axis=1)
    coplanar = (np.abs(d2) <= plane_tol[:, None]).all(1) & ~separated
    general = ~separated & ~coplanar
    if general.any():
        g1, g2 = t1[general], t2[general]
        result[general] = _edges_pierce(g1, g2, eps) | _edges_pierce(g2, g1, eps)
    if coplanar.any():
        result[coplanar] = _coplanar_overlap(
            t1[coplanar], t2[coplanar], n1[coplanar], eps / max(scale, 1e-300)
        )
    return result


def self_intersections(vertices: np.ndarray, faces: np.ndarray) -> int:
    """Number of pairs of triangles that intersect and share no vertex.

    Candidate pairs come from a k-d tree on the triangle centroids (bounding spheres that
    overlap), are narrowed by axis-aligned box overlap, then tested exactly: the triangles'
    vertices against the other's plane, then every edge of each against the other (signed
    volumes), with a 2D test for coplanar pairs. Touching counts as intersecting, up to a
    tolerance of 1e-12 of the mesh size cubed on the signed volumes.

    Args:
        vertices: (V, 3) float array.
        faces: (F, 3) int array.

    Returns:
        Number of intersecting pairs.
    """
    vertices = as_vertices(vertices)
    faces = as_faces(faces, len(vertices))
    if len(faces) < 2:
        return 0
    tri = vertices[faces]
    scale = float(np.ptp(vertices[np.unique(faces)], axis=0).max())
    if scale == 0.0:
        return 0
    low, high = tri.min(axis=1), tri.max(axis=1)
    pairs = _candidate_pairs(tri)
    count = 0
    for begin in range(0, len(pairs), _PAIR_CHUNK):
        i, j = pairs[begin : begin + _PAIR_CHUNK].T
        keep = np.ones(len(i), dtype=bool)
        for axis in range(3):
            keep &= (low[i, axis] <= high[j, axis]) & (low[j, axis] <= high[i, axis])
        i, j = i[keep], j[keep]
        shared = np.zeros(len(i), dtype=bool)
        for a in range(3):
            for b in range(3):
                shared |= faces[i, a] == faces[j, b]
        i, j = i[~shared], j[~shared]
        count += int(_pairs_intersect(tri[i], tri[j], scale).sum())
    return count


@dataclass(frozen=True)
class MeshStats:
    """Size and topology of a triangle mesh.

    vertices, faces: array lengths. components: face components through shared edges.
    boundary_loops: number of boundary loops. non_manifold_edges, non_manifold_vertices: counts.
    oriented: every interior edge used once in each direction. area: total surface area.
    """

    vertices: int
    faces: int
    components: int
    boundary_loops: int
    non_manifold_edges: int
    non_manifold_vertices: int
    oriented: bool
    area: float

    def to_json(self) -> dict[str, int | float | bool]:
        """The stats as a dict of plain Python numbers, ready for ``json.dumps``."""
        return asdict(self)


def mesh_stats(vertices: np.ndarray, faces: np.ndarray) -> MeshStats:
    """Size and topology of a mesh (without the slower self-intersection count).

    Args:
        vertices: (V, 3) float array.
        faces: (F, 3) int array.
    """
    vertices = as_vertices(vertices)
    faces = as_faces(faces, len(vertices))
    area = float(face_areas(vertices, faces).sum())
    if len(faces) == 0:
        return MeshStats(len(vertices), 0, 0, 0, 0, 0, True, area)
    edges = _edges(faces)  # sorted once for every count below
    return MeshStats(
        vertices=len(vertices),
        faces=len(faces),
        components=_components(edges.order, edges.inverse, np.arange(len(faces)),
                               len(faces))[0],
        boundary_loops=len(_walk_loops(edges.unique[edges.counts == 1])),
        non_manifold_edges=int((edges.counts > 2).sum()),
        non_manifold_vertices=_non_manifold_vertices(faces, edges),
        oriented=_oriented(faces, edges),
        area=area,
    )
