"""Clean-up of an extracted open mesh: the steps after marching cubes.

Plain functions over (V, 3) float vertex and (F, 3) int64 face arrays, each fixing one defect that
UDF extraction leaves: faces on non-manifold edges, vertices where two fans touch (bow-ties),
one-triangle holes, small floating pieces, and inconsistent or inward face orientation.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components as _graph_components

from sketch2cloth.extract.parity import propagate_parity
from sketch2cloth.geometry.topology import corner_fans, face_areas, stable_order


def _edge_groups(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Half-edges grouped by undirected edge.

    Half-edge 3f + k of face f runs from faces[f, k] to faces[f, (k + 1) % 3].

    Returns:
        half: (3F, 2) int64 start and end vertex of every half-edge.
        order: (3F,) int64 half-edges sorted so that those of one edge are adjacent.
        count: (3F,) int64 number of half-edges of the edge at each position of ``order``.
        first: (3F,) bool, True at the first position of every edge in ``order``.
    """
    half = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    n = int(faces.max()) + 1
    keys = np.minimum(half[:, 0], half[:, 1]) * n + np.maximum(half[:, 0], half[:, 1])
    order = stable_order(keys)
    sorted_keys = keys[order]
    first = np.r_[True, sorted_keys[1:] != sorted_keys[:-1]]
    group = np.cumsum(first) - 1
    return half, order, np.bincount(group)[group], first


def _adjacent_half_edges(
    faces: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pairs of half-edges on the same undirected edge (consecutive ones where more than two).

    Returns:
        half: (3F, 2) as in ``_edge_groups``.
        h1, h2: (P,) int64 paired half-edge indices (faces h1 // 3 and h2 // 3 share an edge).
        manifold: (P,) bool, True where the edge has exactly these two half-edges.
    """
    half, order, count, first = _edge_groups(faces)
    pos = np.flatnonzero(~first)
    return half, order[pos - 1], order[pos], count[pos] == 2


def _face_components(n_faces: int, h1: np.ndarray, h2: np.ndarray) -> tuple[int, np.ndarray]:
    """Components of faces joined by the half-edge pairs (h1, h2); labels (F,) int64."""
    graph = coo_matrix(
        (np.ones(len(h1), dtype=np.int8), (h1 // 3, h2 // 3)), shape=(n_faces, n_faces)
    )
    n, labels = _graph_components(graph, directed=False)
    return int(n), labels.astype(np.int64)


def remove_unreferenced_vertices(
    vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Drop vertices that no face uses.

    Args:
        vertices: (V, 3) float array. faces: (F, 3) int64.

    Returns:
        vertices: (V', 3) the used ones, in their old order. faces: (F, 3) int64 reindexed.
        kept: (V',) int64 old index of every kept vertex.
    """
    kept = np.unique(faces)
    remap = np.full(len(vertices), -1, dtype=np.int64)
    remap[kept] = np.arange(len(kept))
    return vertices[kept], remap[faces], kept


def remove_non_manifold_edges(faces: np.ndarray) -> np.ndarray:
    """Drop every face that uses an edge shared by more than two faces.

    Args:
        faces: (F, 3) int64.

    Returns:
        (F', 3) int64 the remaining faces, in order.
    """
    if len(faces) == 0:
        return faces
    _, order, count, _ = _edge_groups(faces)
    bad = np.zeros(len(faces), dtype=bool)
    bad[order[count > 2] // 3] = True
    return faces[~bad]


def split_non_manifold_vertices(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Give every fan of faces around a vertex its own copy of the vertex.

    Where two pieces of surface touch at a single vertex (a bow-tie), the faces around it form
    two fans that share no edge; after the split each vertex has one fan, so boundaries and
    components are well defined. Fans are joined across edges used by exactly two faces.

    Args:
        faces: (F, 3) int64.

    Returns:
        faces: (F, 3) int64 over the new vertices.
        source: (V',) int64 original vertex of every new vertex (index vertices with it).
    """
    if len(faces) == 0:
        return faces, np.zeros(0, dtype=np.int64)
    fan = corner_fans(faces)
    n_corners = 3 * len(faces)
    # Number fans in the order of their vertices so an already manifold mesh keeps its indices.
    corner_vertex = faces.reshape(-1)
    order = np.lexsort((fan, corner_vertex))
    new_fan = np.r_[True, fan[order][1:] != fan[order][:-1]]
    corner_id = np.empty(n_corners, dtype=np.int64)
    corner_id[order] = np.cumsum(new_fan) - 1
    return corner_id.reshape(-1, 3), corner_vertex[order][new_fan]


def remove_small_components(
    vertices: np.ndarray, faces: np.ndarray, min_area_fraction: float
) -> np.ndarray:
    """Drop the pieces of surface whose area is below a fraction of the total.

    Pieces are faces joined through shared edges.

    Args:
        vertices: (V, 3) float array. faces: (F, 3) int64.
        min_area_fraction: pieces with area < min_area_fraction * total area go.

    Returns:
        (F', 3) int64 the faces kept, in order.
    """
    if len(faces) == 0:
        return faces
    _, h1, h2, _ = _adjacent_half_edges(faces)
    n, labels = _face_components(len(faces), h1, h2)
    area = np.bincount(labels, weights=face_areas(vertices, faces), minlength=n)
    return faces[area[labels] >= min_area_fraction * area.sum()]


def orient_faces(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Make neighbouring faces agree, then turn every piece's normals outward.

    Agreement spreads along a spanning forest of the faces joined by manifold edges (skipped
    when they already agree); each connected piece is then flipped if its normals point toward
    its centroid on average (area-weighted), so a garment's normals point away from the body.

    Args:
        vertices: (V, 3) float array. faces: (F, 3) int64.

    Returns:
        (F, 3) int64 the faces, some with their winding reversed.
    """
    if len(faces) == 0:
        return faces
    half, h1, h2, manifold = _adjacent_half_edges(faces)
    same_dir = half[h1, 0] == half[h2, 0]
    if np.any(same_dir & manifold):
        pairs = np.unique(np.sort(np.stack([h1, h2], axis=1)[manifold] // 3, axis=1), axis=0)
        first = faces[pairs[:, 0]]
        second = faces[pairs[:, 1]]
        flip = propagate_parity(
            len(faces), pairs, _same_direction(first, second), np.ones(len(pairs))
        )
        faces = np.where(flip[:, None], faces[:, ::-1], faces)

    n, labels = _face_components(len(faces), h1, h2)
    tri = np.asarray(vertices, dtype=np.float64)[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    center = tri.mean(axis=1)
    weight = np.linalg.norm(cross, axis=1)
    total = np.maximum(np.bincount(labels, weights=weight, minlength=n), 1e-300)
    piece_center = np.stack(
        [np.bincount(labels, weights=weight * center[:, k], minlength=n) for k in range(3)], axis=1
    ) / total[:, None]
    outward = np.einsum("fi,fi->f", cross, center - piece_center[labels])
    inward = np.bincount(labels, weights=outward, minlength=n) < 0
    return np.where(inward[labels][:, None], faces[:, ::-1], faces)


def _same_direction(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """For face pairs (P, 3) sharing an edge: whether both traverse it the same way."""
    fwd_first = np.stack([first, np.roll(first, -1, axis=1)], axis=2)  # (P, 3, 2)
    fwd_second = np.stack([second, np.roll(second, -1, axis=1)], axis=2)
    match = (fwd_first[:, :, None, :] == fwd_second[:, None, :, :]).all(axis=3)
    return match.any(axis=(1, 2))


def fill_small_holes(faces: np.ndarray, max_edges: int = 8) -> np.ndarray:
    """Close boundary loops of at most max_edges edges with a fan of triangles.

    The new faces agree in orientation with the faces around the hole; the fan's diagonals never
    duplicate an edge the mesh already has (a hole where every apex would is left open). Only
    simple loops are filled (every vertex on one incoming and one outgoing boundary edge), which
    is every loop of a consistently oriented mesh without bow-tie vertices, and never the rim of
    a lone triangle (that would glue a second face onto it).

    Args:
        faces: (F, 3) int64.
        max_edges: largest loop filled (3: one-triangle holes only; the default 8 also closes
            the hole left by one removed vertex and its ring of faces).

    Returns:
        (F + added, 3) int64: the old faces, then the new ones.
    """
    if len(faces) == 0 or max_edges < 3:
        return faces
    rings = [r for r in boundary_rings(faces) if len(r) <= max_edges]
    if not rings:
        return faces
    n = int(faces.max()) + 1
    half = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    edge_keys = np.unique(np.minimum(half[:, 0], half[:, 1]) * n + np.maximum(half[:, 0],
                                                                               half[:, 1]))
    added = []
    for ring in rings:
        fan = _fan(ring[::-1].tolist(), edge_keys, n)  # against the boundary's direction
        if fan is not None:
            added.extend(fan)
    return np.concatenate([faces, np.asarray(added, dtype=np.int64).reshape(-1, 3)])


def _fan(ring: list[int], edge_keys: np.ndarray, n: int) -> list[list[int]] | None:
    """Triangles fanning from one vertex of a hole's ring whose diagonals are not yet edges.

    Args:
        ring: the hole's vertices in the order the new faces run. edge_keys: sorted keys
            lo * n + hi of the mesh's edges. n: vertex count.

    Returns:
        The triangles, or None when every apex would duplicate an existing edge.
    """
    for shift in range(len(ring)):
        turned = ring[shift:] + ring[:shift]
        apex, others = turned[0], np.asarray(turned[2:-1], dtype=np.int64)
        keys = np.minimum(apex, others) * n + np.maximum(apex, others)
        pos = np.minimum(np.searchsorted(edge_keys, keys), len(edge_keys) - 1)
        if not np.any(edge_keys[pos] == keys):
            return [[apex, turned[i], turned[i + 1]] for i in range(1, len(turned) - 1)]
    return None


def boundary_rings(faces: np.ndarray) -> list[np.ndarray]:
    """The simple boundary loops of a mesh, each as its vertices in boundary order.

    Simple: every vertex of the loop has one incoming and one outgoing boundary edge (every
    loop of a consistently oriented mesh without bow-tie vertices). The rim of a lone triangle
    is not a hole and is left out.

    Args:
        faces: (F, 3) int64, consistently oriented.

    Returns:
        one (k,) int64 array per loop, k >= 3, in the direction of the loop's half-edges.
    """
    if len(faces) == 0:
        return []
    half, order, count, _ = _edge_groups(faces)
    boundary = half[order[count == 1]]
    if len(boundary) == 0:
        return []
    n = int(faces.max()) + 1
    outgoing = np.bincount(boundary[:, 0], minlength=n)
    incoming = np.bincount(boundary[:, 1], minlength=n)
    graph = coo_matrix(
        (np.ones(len(boundary), dtype=np.int8), (boundary[:, 0], boundary[:, 1])), shape=(n, n)
    )
    _, loop_of = _graph_components(graph, directed=False)
    simple = np.ones(int(loop_of.max()) + 1, dtype=bool)
    on_loop = np.unique(boundary)
    simple[loop_of[on_loop[(outgoing[on_loop] != 1) | (incoming[on_loop] != 1)]]] = False
    successor = dict(zip(boundary[:, 0].tolist(), boundary[:, 1].tolist(), strict=True))
    sorted_faces = np.sort(faces, axis=1)
    rings, seen = [], set()
    for start in boundary[:, 0].tolist():
        label = int(loop_of[start])
        if label in seen or not simple[label]:
            continue
        seen.add(label)
        ring = [start]
        while successor[ring[-1]] != start:
            ring.append(successor[ring[-1]])
        if len(ring) == 3 and (sorted_faces == sorted(ring)).all(axis=1).any():
            continue  # the rim of a lone triangle
        rings.append(np.asarray(ring, dtype=np.int64))
    return rings


def ring_perimeter(vertices: np.ndarray, ring: np.ndarray) -> float:
    """Length of a closed ring of vertices."""
    v = vertices[ring]
    return float(np.linalg.norm(v - np.roll(v, -1, axis=0), axis=1).sum())


def close_rings(vertices: np.ndarray, faces: np.ndarray, rings: list[np.ndarray],
                centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Close boundary rings with a fan of triangles around a new vertex each.

    Args:
        vertices: (V, 3) float. faces: (F, 3) int64, consistently oriented.
        rings: boundary rings as ``boundary_rings`` gives them.
        centres: (len(rings), 3) float, the new vertex of each ring (e.g. its centroid).

    Returns:
        vertices (V + len(rings), 3) and faces (F + added, 3) int64: the old ones first; the new
        faces run against each ring's boundary direction, as the faces around it do.
    """
    if not len(rings):
        return vertices, faces
    n = len(vertices)
    added = []
    for k, ring in enumerate(rings):
        back = ring[::-1]
        added += [[back[i], back[(i + 1) % len(back)], n + k] for i in range(len(back))]
    return (np.concatenate([vertices, np.asarray(centres, dtype=vertices.dtype).reshape(-1, 3)]),
            np.concatenate([faces, np.asarray(added, dtype=np.int64)]))
