"""Open-surface extraction from an unsigned distance field (MeshUDF-style).

Plain marching cubes on a UDF finds no zero crossing (the field is never negative) and at a small
positive level gives a double layer around the sheet. Instead, following Guillard et al. 2022,
"MeshUDF: Fast and Differentiable Meshing of Unsigned Distance Field Networks":

1. Sample the field coarse to fine, only on the cells near its surface (``narrow_band``).
   Where a learned field is flat near zero over a slab several cells thick, re-distance the
   slab around its medial surface (``medial``), so that it gives one sheet, not two.
2. Pseudo-signs: two neighbouring grid vertices whose gradients point against each other
   (negative dot product) lie on opposite sides of the sheet. The relations are propagated
   over the band along a maximum-confidence spanning forest (``parity``), so neighbouring cells
   agree everywhere and the only place the relations are broken is a thin seam at each opening.
3. Marching cubes on the pseudo-signed distance, on the band's cells only. One scalar field for
   the whole band means no cracks between cells and consistently oriented faces.
4. Evaluate the field at the mesh vertices and drop the faces with a vertex where it is clearly
   above its value on the surface: that removes the seam's faces and opens the holes
   (necklines, cuffs, hems) that a signed field would close.
5. Repair (``repair``): non-manifold edges, bow-tie vertices, floaters, orientation,
   pinholes of up to a few edges. Optionally project the vertices onto the surface,
   q = p - D(p) grad D(p).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from skimage.measure import marching_cubes

from sketch2cloth.extract import repair
from sketch2cloth.extract.field import EmptySurfaceError, ExtractionError, FieldError, FieldProbe
from sketch2cloth.extract.medial import THICK_CELLS, collapse_thick_slabs
from sketch2cloth.extract.narrow_band import NarrowBand, sample_narrow_band
from sketch2cloth.extract.parity import propagate_parity

__all__ = [
    "EmptySurfaceError",
    "ExtractResult",
    "ExtractionError",
    "FieldError",
    "extract_open_surface",
    "pseudo_signs",
]

_ALONG = 0.5
"""Component of a unit gradient along an edge that counts as clearly along it."""

_SPECK_AGREEING = 1
"""A band vertex with at least five grid neighbours in the band, of which at most this many share
its pseudo-sign, takes theirs (``pseudo_signs``)."""

_SPECK_DIFFERING = 4
"""A band vertex with at least five grid neighbours in the band, at least this many of them on
its other side, and a gradient shorter than ``_SPECK_WEAK`` takes their side (``pseudo_signs``)."""

_SPECK_WEAK = 0.5
"""Gradient length below which a band vertex's pseudo-sign counts as the field's guess: a learned
field flattens out at its floor, where its gradient's direction is noise (the vertices the
four-neighbour rule turns on decoded garments have median length 0.03-0.05; a distance field's
is 1 everywhere)."""

_SPECK_ROUNDS = 3
"""Times the speck rules are applied (each round turns back what the last one left alone: the
rest of a line or a lump of specks)."""

_FLOOR = 1e-3
"""Smallest |pseudo-signed value| in cell sizes: no grid vertex is exactly on the level set,
which would give marching cubes coincident vertices that are not shared."""


@dataclass(frozen=True)
class ExtractResult:
    """An extracted open mesh and what it cost.

    vertices: (V, 3) float64 positions. faces: (F, 3) int64 vertex indices, consistently oriented.
    points_evaluated: points passed to the field. field_calls: calls made to it.
    timings: seconds per stage: ``band`` (sampling bookkeeping), ``medial`` (thick slabs
    collapsed), ``signs``, ``marching_cubes``, ``filter`` (vertex test and face removal),
    ``repair``, ``field`` (inside the field, all stages), ``total``, and ``overhead`` = total -
    field. collapsed_vertices: band vertices re-distanced around a thick slab's medial surface
    (0 for a sharp field; many mean the field was unsure where the cloth lies).
    """

    vertices: np.ndarray
    faces: np.ndarray
    points_evaluated: int
    field_calls: int
    timings: dict[str, float]
    collapsed_vertices: int = 0


class _Clock:
    """Wall time of consecutive stages, less the time spent inside the field during each."""

    def __init__(self, probe: FieldProbe) -> None:
        self.timings: dict[str, float] = {}
        self._probe = probe
        self._start = self._last = time.perf_counter()
        self._field = probe.seconds

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.timings[name] = now - self._last - (self._probe.seconds - self._field)
        self._last, self._field = now, self._probe.seconds

    def finish(self) -> dict[str, float]:
        total = time.perf_counter() - self._start
        field = self._probe.seconds
        return {**self.timings, "field": field, "total": total, "overhead": total - field}


def pseudo_signs(band: NarrowBand) -> np.ndarray:
    """Side of the surface of every band vertex, from the agreement of the field's gradients.

    Grid neighbours (u, v) along axis e lie on opposite sides when their unit gradients point
    apart, g_u . g_v < 0, unless the field is ridge- rather than valley-shaped along the edge
    (g_u . e > 0 > g_v . e: the medial surface between two close sheets, not a sheet). Each
    relation is trusted by |g_u . g_v|, by how clearly the gradients' components along e tell
    valley from ridge, and by min(1, |g|) at both ends (weak gradients count little). The
    relations are then propagated with ``propagate_parity``.

    A learned field's gradients leave specks, and marching cubes wraps a cell-sized blister or
    pleat round each that folds back on the sheet (dark specks in the viewer). Two kinds are
    turned back, in ``_SPECK_ROUNDS`` rounds so the rest of a line or a lump follows:

    - a vertex alone on its side, all its (five or six) neighbours but at most
      ``_SPECK_AGREEING`` on the other: no sheet puts a vertex there (across a sheet only the
      neighbours along its normal differ; inside a strap, a sleeve or a hem the neighbours
      along it agree). Session 45: on 48 decoded test garments 11,923 neighbouring face pairs
      facing opposite ways became 6,668.
    - a vertex with at least ``_SPECK_DIFFERING`` neighbours on the other side (the tip of a
      one-vertex bump, a line of specks) whose gradient is shorter than ``_SPECK_WEAK``: where a
      learned field flattens out at its floor, the direction of its gradient, and so the
      pseudo-sign, is noise. A distance field's gradient has length 1, and there four
      differing neighbours can be a layer a cell thin between two sheets (an exact t-shirt's
      underarm), which must stay. Session 46: 6,668 pairs became 469.

    Args:
        band: the sampled band.

    Returns:
        (M,) float64 +1 or -1 per band vertex (one vertex of each connected piece gets +1).
    """
    grad = band.gradients
    length = np.linalg.norm(grad, axis=1)
    unit = grad / np.maximum(length, 1e-12)[:, None]
    trust = np.minimum(length, 1.0)
    last = band.box.origin + band.box.shape - 1
    edges, flip, confidence = [], [], []
    for axis, stride in enumerate(band.box.strides):
        u = np.flatnonzero(band.ijk[:, axis] < last[axis])
        v = band.lookup[band.keys[u] + stride].astype(np.int64)
        u, v = u[v >= 0], v[v >= 0]
        cos = np.einsum("ij,ij->i", unit[u], unit[v])
        # A sheet between u and v makes the field V-shaped along the edge (it falls leaving
        # either end); the ridge between two close sheets makes it fall toward both ends. Only
        # gradients with a clear component along the edge tell the two apart.
        along_u, along_v = unit[u, axis], unit[v, axis]
        valley = np.clip(np.minimum(-along_u, along_v) / _ALONG, 0.0, 1.0)
        ridge = np.clip(np.minimum(along_u, -along_v) / _ALONG, 0.0, 1.0)
        opposite = cos < 0.0
        edges.append(np.stack([u, v], axis=1))
        flip.append(opposite & (valley >= ridge))
        shape = np.where(opposite, np.abs(valley - ridge), 1.0)
        confidence.append(np.abs(cos) * shape * trust[u] * trust[v])
    edges = np.concatenate(edges)
    parity = propagate_parity(len(band.keys), edges, np.concatenate(flip),
                              np.concatenate(confidence))
    signs = np.where(parity, -1.0, 1.0)
    neighbours = np.bincount(edges.ravel(), minlength=len(signs))
    weak = length < _SPECK_WEAK
    for _ in range(_SPECK_ROUNDS):
        differ = signs[edges[:, 0]] != signs[edges[:, 1]]
        differing = np.bincount(edges[differ].ravel(), minlength=len(signs))
        speck = (neighbours >= 5) & ((neighbours - differing <= _SPECK_AGREEING) | (
            (differing >= _SPECK_DIFFERING) & weak))
        if not speck.any():
            break
        signs = np.where(speck, -signs, signs)
    return signs


def _band_marching_cubes(band: NarrowBand, signed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Marching cubes of a pseudo-signed field on the band's cells.

    Returns:
        vertices: (V, 3) float64 world positions. faces: (F, 3) int64.

    Raises:
        EmptySurfaceError: no cell changes sign.
    """
    box = band.box
    volume = np.ones(box.size, dtype=np.float32)
    volume[band.keys] = signed
    volume = volume.reshape(tuple(box.shape))
    # scikit-image's mask entry at (i, j, k) enables the cell whose far corner is (i, j, k).
    mask = np.zeros(tuple(box.shape), dtype=bool)
    mask[tuple((band.cells + 1 - box.origin).T)] = True
    if not (np.any(signed > 0) and np.any(signed < 0)):
        raise EmptySurfaceError("the pseudo-signs never change: the band holds no sheet")
    try:
        verts, faces, _, _ = marching_cubes(volume, level=0.0, mask=mask)
    except RuntimeError as exc:  # scikit-image's "No surface found at the given iso value."
        raise EmptySurfaceError(f"marching cubes found no surface in the band: {exc}") from exc
    return band.positions(verts + box.origin), faces.astype(np.int64)


def _off_surface(
    probe: FieldProbe,
    vertices: np.ndarray,
    dist: np.ndarray,
    grad: np.ndarray | None,
    tolerance: float,
) -> np.ndarray:
    """Which mesh vertices sit where the field is clearly above its value on the surface.

    A learned field is rarely exactly zero on its surface, and its error varies from place to
    place. A vertex is suspect when its value exceeds the median over all vertices (the typical
    value on the surface) by more than the tolerance; a suspect is off the surface when its value
    also exceeds, by the tolerance, the field's value at the foot of its gradient step,
    p - D(p) grad D(p), where the field has its local floor. Seam vertices beyond an opening
    step onto the opening's rim and stay off; sheet vertices where the field's error is merely
    larger than typical step along the sheet's normal and are kept. Without gradients the
    median test alone decides.

    Args:
        probe: the field. vertices: (V, 3) float64. dist: (V,) field values at them.
        grad: (V, 3) field gradients there, or None (then the suspects' are asked of the
            field, if it gives any). tolerance: allowed excess (world units).

    Returns:
        (V,) bool, True for vertices off the surface.
    """
    far = dist > float(np.median(dist)) + tolerance
    if far.any() and (grad is not None or probe.has_gradients):
        suspect = np.flatnonzero(far)
        step = grad[suspect] if grad is not None else probe(vertices[suspect])[1]
        foot = vertices[suspect] - dist[suspect, None] * step
        floor, _ = probe(foot, gradients=False)
        far[suspect] = dist[suspect] > floor + tolerance
    return far


FILL_STEPS = (0.2, 0.4, 0.6, 0.8)
"""Where the fill test samples a loop: these fractions of the way from its centroid to each of
its vertices."""


def fill_ratio(probe: FieldProbe, vertices: np.ndarray, ring: np.ndarray,
               centre: np.ndarray) -> float:
    """How far the field puts cloth from a loop's fan, relative to the loop's rim.

    The fan from the loop's centroid to its vertices is sampled (``FILL_STEPS``); at each sample
    the field's distance is divided by the distance to the nearest vertex of the loop, and the
    median is returned. Across a real opening the nearest cloth is the rim, so the ratio is
    about 1 or more; across a tear the field has cloth, so it is well below 1.
    """
    from scipy.spatial import cKDTree

    rim = vertices[ring]
    t = np.asarray(FILL_STEPS)[:, None, None]
    fan = (centre[None, None, :] * (1.0 - t) + rim[None, :, :] * t).reshape(-1, 3)
    d, _ = probe(fan.astype(np.float32), gradients=False)
    near, _ = cKDTree(rim).query(fan)
    return float(np.median(d / np.maximum(near, 1e-6)))


def _best_fit_plane(points: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """A loop's points about their centroid, its RMS distance from its best-fit plane, and the
    plane's unit normal (the least singular direction of the centred points)."""
    centred = points - points.mean(axis=0)
    _, singular, directions = np.linalg.svd(centred, full_matrices=False)
    return centred, float(singular[-1] / np.sqrt(len(points))), directions[-1]


def plane_spread(points: np.ndarray) -> float:
    """A loop's RMS distance from its best-fit plane over its mean distance from its centroid.

    0 for a planar loop; a slit in a sheet stays near 0, a loop that winds around a body in
    3D (a jacket's one rim from the neck down the front, round the hem and back) does not.
    """
    centred, off_plane, _ = _best_fit_plane(points)
    radius = float(np.linalg.norm(centred, axis=1).mean())
    return off_plane / max(radius, 1e-12)


def _is_level(points: np.ndarray, up: tuple[float, float, float]) -> bool:
    """Whether a loop's best-fit plane is within 45 degrees of horizontal (normal near up)."""
    normal = _best_fit_plane(points)[2]
    axis = np.asarray(up, dtype=np.float64)
    return abs(float(normal @ axis)) / float(np.linalg.norm(axis)) >= np.sqrt(0.5)


def close_holes(udf: Callable | FieldProbe, vertices: np.ndarray, faces: np.ndarray,
                max_perimeter: float, field_ratio: float = 0.0, max_field_perimeter: float = 1.0,
                tear_ratio: float = 0.0, tear_fill: float = 0.0,
                tear_up: tuple[float, float, float] | None = None,
                opening_ratio: float = 0.0, min_perimeter: float = 0.0,
                tear_flatness: float = 0.0, mirror_perimeter: float = 0.0
                ) -> tuple[np.ndarray, np.ndarray]:
    """Close the boundary loops of a mesh that are holes, not openings.

    Args:
        udf: the field (as ``extract_open_surface`` takes it, or a ``FieldProbe``).
        vertices: (V, 3) float. faces: (F, 3) int64, consistently oriented.
        max_perimeter: loops shorter than this are closed (0: none by length), unless
            ``opening_ratio`` says they are openings.
        field_ratio: a loop of at most ``max_field_perimeter`` is closed when the field at its
            centroid is below this share of the loop's mean radius: the field has a sheet
            across it, so it is a tear, not an opening (across a real opening the nearest
            surface is its rim, a radius away). 0: off.
        max_field_perimeter: longest loop the field test may close.
        tear_ratio, tear_fill: a loop of any length is closed when its centroid ratio (as for
            ``field_ratio``) is below ``tear_ratio`` and its ``fill_ratio`` is below
            ``tear_fill``: the field has cloth across the whole fan, not only at its centre.
            This closes long tears (a flared skirt torn open down its sides) that the
            centroid test alone may not, since long real openings (a flared hem) can have a
            centroid near their cloth too. 0: off.
        tear_up: the up direction of hanging cloth, or None. When given, the tear test leaves
            alone loops whose best-fit plane is within 45 degrees of horizontal: long level
            rims of a hanging garment are its hems and waists, while its long tears run down
            the cloth (an edited flared hem can have a field that dips below it).
        opening_ratio: a loop shorter than ``max_perimeter`` but longer than ``min_perimeter``
            stays open when its centroid ratio (as for ``field_ratio``) is at least this: the
            field sees no cloth across it, the mark of a small opening (a narrow cuff), not of
            a hole. 0: loops shorter than ``max_perimeter`` are all closed.
        min_perimeter: loops shorter than this are closed whatever the field says.
        tear_flatness: the tear test only closes loops whose RMS distance from their best-fit
            plane is at most this share of their mean radius (``plane_spread``): a tear is a
            hole in one sheet, while an opening's rim may wind around the body (a jacket's
            neckline, front edges and hem are one loop, whose fan runs through the torso near
            the cloth). 0: no limit.
        mirror_perimeter: loops that cross the plane x = 0 (a garment's mirror plane) and are
            shorter than this are closed whatever the field says: the openings a garment has
            on its centre line (neck, waist, hem, an open front) are long, while a learned
            field can leave a pinhole where its two halves meet (the crotch of trousers).
            0: off.

    Returns:
        vertices and faces with a fan around a new vertex in each closed loop (the centroid,
        moved onto the field's sheet where the field gives gradients).
    """
    tears = tear_ratio > 0 and tear_fill > 0
    if max_perimeter <= 0 and field_ratio <= 0 and not tears and mirror_perimeter <= 0:
        return vertices, faces
    probe = udf if isinstance(udf, FieldProbe) else FieldProbe(udf)
    rings = repair.boundary_rings(faces)
    if not rings:
        return vertices, faces
    perimeter = np.array([repair.ring_perimeter(vertices, r) for r in rings])
    centres = np.stack([vertices[r].mean(axis=0) for r in rings])
    radius = np.array([np.linalg.norm(vertices[r] - c, axis=1).mean()
                       for r, c in zip(rings, centres, strict=True)])
    mirror = (perimeter <= mirror_perimeter) & np.array(
        [vertices[r, 0].min() < 0.0 < vertices[r, 0].max() for r in rings])
    close = (perimeter <= max_perimeter) | mirror
    if field_ratio > 0 or tears or opening_ratio > 0:
        d, g = probe(centres.astype(np.float32))
        ratio = d / np.maximum(radius, 1e-12)
        if opening_ratio > 0:
            close &= (perimeter <= min_perimeter) | (ratio < opening_ratio) | mirror
        across = np.zeros(len(rings), bool)
        if field_ratio > 0:
            across |= (perimeter <= max_field_perimeter) & (ratio < field_ratio)
        if tears:
            for i in np.flatnonzero(~across & ~close & (ratio < tear_ratio)):
                if tear_up is not None and _is_level(vertices[rings[i]], tear_up):
                    continue
                if tear_flatness > 0 and plane_spread(vertices[rings[i]]) > tear_flatness:
                    continue
                across[i] = fill_ratio(probe, vertices, rings[i], centres[i]) < tear_fill
        close |= across
        if probe.has_gradients:  # put the new vertex on the sheet the field sees there
            centres = np.where(across[:, None], centres - d[:, None] * g, centres)
    picked = np.flatnonzero(close)
    return repair.close_rings(vertices, faces, [rings[i] for i in picked], centres[picked])


def extract_open_surface(
    udf: Callable,
    resolution: int = 128,
    bounds: float = 1.0,
    *,
    coarse_resolution: int = 32,
    band: float = 1.0,
    field_offset: float = 0.0,
    max_distance: float = 0.5,
    min_component_fraction: float = 0.01,
    max_hole_edges: int = 8,
    max_hole_perimeter: float = 0.0,
    hole_field_ratio: float = 0.0,
    max_hole_field_perimeter: float = 1.0,
    project: bool = False,
    max_batch: int | None = None,
    thick_slabs: float = THICK_CELLS,
) -> ExtractResult:
    """Extract the open sheet where an unsigned distance field is zero.

    Args:
        udf: ``udf(points (N, 3) float32) -> (distances (N,), gradients (N, 3))`` or just the
            distances; without gradients, one-sided differences on the grid stand in for them.
        resolution: cells per axis of the finest grid, 2..512 (the band is refined from a
            ``coarse_resolution`` grid by doubling, so a power of two times it is best).
        bounds: the grid spans [-bounds, bounds]^3.
        coarse_resolution: cells per axis of the dense first pass (at most).
        band: cells are refined, and meshed at the finest level, when a corner is within
            ``band`` cell sizes of the surface; >= 0.87 loses nothing of an exact field.
        field_offset: how far above zero the field may sit on its surface (a learned field's
            bias, in field units): widens the band by that much, so no cell is missed where the
            field never comes near zero. 0 for an exact field.
        max_distance: a face is removed when the field at one of its vertices exceeds its value
            on the surface by more than max_distance cell sizes (see ``_off_surface``).
        min_component_fraction: pieces with less than this fraction of the area are removed.
        max_hole_edges: boundary loops with at most this many edges are filled (3: one-triangle
            holes; 8: also the hole left where one vertex's ring of faces was removed).
        max_hole_perimeter: loops shorter than this (garment units) are closed as well, with a
            fan around their centroid: holes a noisy learned field leaves, when they are smaller
            than any opening the sheet really has (0: none).
        hole_field_ratio: a loop (of at most ``max_hole_field_perimeter``) is closed when the
            field at its centroid is below this share of the loop's mean radius: the field has
            a sheet across it, so it is a hole the extraction tore, not an opening (across a
            real opening the nearest surface is its rim, a radius away). 0: off.
        max_hole_field_perimeter: longest loop the field test may close.
        project: move every vertex to p - D(p) grad D(p); needs a field with gradients.
        max_batch: most points per field call (None: no limit).
        thick_slabs: where the field is below one cell over a slab more than this many cells
            thick on either side of its middle, the slab is collapsed to its medial surface
            (``medial.collapse_thick_slabs``); 0: off. An exact field has no such slab.

    Returns:
        The mesh, the number of points evaluated and field calls, and per-stage timings.

    Raises:
        ExtractionError: bad arguments, or ``project`` with a field that has no gradients.
        FieldError: the field returned something malformed.
        EmptySurfaceError: no surface inside the bounds.
    """
    for name, value in (
        ("max_distance", max_distance),
        ("min_component_fraction", min_component_fraction),
        ("max_hole_perimeter", max_hole_perimeter),
        ("hole_field_ratio", hole_field_ratio),
        ("max_hole_field_perimeter", max_hole_field_perimeter),
        ("thick_slabs", thick_slabs),
    ):
        number = isinstance(value, int | float | np.number)
        if not (number and np.isfinite(value) and value >= 0):
            raise ExtractionError(f"{name} must be a non-negative number, got {value!r}")
    probe = FieldProbe(udf, max_batch)
    clock = _Clock(probe)
    nb = sample_narrow_band(probe, resolution, bounds, coarse_resolution, band, field_offset)
    if project and not probe.has_gradients:
        raise ExtractionError("project=True needs a field that returns gradients")
    clock.lap("band")

    nb, collapsed = collapse_thick_slabs(nb, thick_slabs)
    clock.lap("medial")

    signed = pseudo_signs(nb) * np.maximum(nb.distances, _FLOOR * nb.spacing)
    clock.lap("signs")

    vertices, faces = _band_marching_cubes(nb, signed)
    clock.lap("marching_cubes")

    # Gradients at every vertex only to project them; else _off_surface asks for its suspects'.
    vertex_dist, vertex_grad = probe(vertices, gradients=project)
    far = _off_surface(probe, vertices, vertex_dist, vertex_grad, max_distance * nb.spacing)
    faces = faces[~(far[faces[:, 0]] | far[faces[:, 1]] | far[faces[:, 2]])]
    clock.lap("filter")

    faces = repair.remove_non_manifold_edges(faces)
    faces, source = repair.split_non_manifold_vertices(faces)
    vertices = vertices[source]
    faces = repair.remove_small_components(vertices, faces, min_component_fraction)
    if len(faces) == 0:
        raise EmptySurfaceError("every face was removed: the field has no sheet near zero")
    faces = repair.orient_faces(vertices, faces)
    faces = repair.fill_small_holes(faces, max_hole_edges)
    vertices, faces, kept = repair.remove_unreferenced_vertices(vertices, faces)
    if project:
        vertex = source[kept]
        vertices = vertices - vertex_dist[vertex, None] * vertex_grad[vertex]
    vertices, faces = close_holes(probe, vertices, faces, max_hole_perimeter, hole_field_ratio,
                                  max_hole_field_perimeter)
    clock.lap("repair")
    return ExtractResult(
        vertices=vertices,
        faces=faces,
        points_evaluated=probe.points_evaluated,
        field_calls=probe.calls,
        timings=clock.finish(),
        collapsed_vertices=collapsed,
    )


def _ring_outward(vertices: np.ndarray, faces: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """(k, 3) unit directions at a boundary ring's vertices, in the cloth's tangent plane,
    perpendicular to the ring and pointing away from the cloth (past the rim).

    ``ring`` runs in the direction of its half-edges, so the cloth lies to the left of it seen
    from the faces' normal side and the outward direction is tangent x normal.
    """
    around = faces[np.isin(faces, ring).any(axis=1)]  # the faces at the ring
    tri = vertices[around]
    face_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, around[:, k], face_normals)
    p = vertices[ring]
    tangent = np.roll(p, -1, axis=0) - np.roll(p, 1, axis=0)
    out = np.cross(tangent, normals[ring])
    return out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-20)


def _slit_runs(pairs: np.ndarray, k: int, min_length: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Runs of facing vertex pairs (i, j), i < j, of one ring of ``k`` vertices: chains of
    consecutive i whose partners j step back along the ring (a slit's two sides run against
    each other). Returns (A, B) ring positions per run: A ascending, B descending, disjoint."""
    partner = np.full(k, -1, dtype=np.int64)
    partner[pairs[:, 0]] = pairs[:, 1]
    runs, i = [], 0
    while i < k:
        if partner[i] < 0:
            i += 1
            continue
        start = i
        while i + 1 < k and partner[i + 1] >= 0 and 0 <= partner[i] - partner[i + 1] <= 3:
            i += 1
        a = np.arange(start, i + 1)
        b = np.arange(partner[start], partner[i] - 1, -1)
        if len(a) >= min_length and b[-1] > a[-1] + 1:
            runs.append((a, b))
        i += 1
    return runs


def _ladder(vertices: np.ndarray, a: np.ndarray, b: np.ndarray) -> list[list[int]]:
    """Triangles joining chain ``a`` (vertex ids, its boundary half-edges a[k] -> a[k+1]) to
    chain ``b`` (its half-edges b[m+1] -> b[m]): each step advances the chain whose next
    diagonal is shorter; the faces run against both chains' half-edges."""
    faces, k, m = [], 0, 0
    while k < len(a) - 1 or m < len(b) - 1:
        step_a = k < len(a) - 1 and (
            m == len(b) - 1
            or np.linalg.norm(vertices[a[k + 1]] - vertices[b[m]])
            <= np.linalg.norm(vertices[a[k]] - vertices[b[m + 1]]))
        if step_a:
            faces.append([a[k + 1], a[k], b[m]])
            k += 1
        else:
            faces.append([a[k], b[m], b[m + 1]])
            m += 1
    return faces


def zip_slits(udf: Callable | FieldProbe, vertices: np.ndarray, faces: np.ndarray,
              gap: float, cloth: float, facing: float = 0.0, min_length: int = 3,
              min_opening: float = 0.0) -> tuple[np.ndarray, int]:
    """Zip shut the slits an extraction leaves in a sheet where the field has cloth.

    Where a learned field is unsure which of two close sheets the cloth lies on (a tank top's
    front strap, whose slope a front view does not show), the extraction can switch between
    them and leave a slit of a cell or two across the cloth: a notch into the strap, or a cut
    right through it, which joins the neckline and an armhole into one loop. Its two sides are
    the rims of the two sheets, a cell or two apart and often overlapping a little. A slit is
    where a boundary loop comes back within ``gap`` of itself, far along it (at least four
    times the gap's width and three ``gap``), its two sides' outward directions (in the cloth,
    away from it) pointing against each other (their dot product at most ``-facing``) and the
    field below ``cloth`` halfway between them. A hem that folds onto itself is not a slit (both
    its sides point down), nor is a narrow real opening (the field halfway across it is its
    half-width).
    Runs of at least ``min_length`` such pairs are joined by a strip of triangles (``_ladder``);
    the small hole left at a notch's tip is for ``close_holes``. With ``min_opening``, only
    slits right through the cloth between two openings are zipped: the loop must fall into two
    loops at least that long. (The sheets on either side of a slit overlap a little, so the
    strip is a small step in the cloth: worth it where a strap is cut, not for a notch.)

    Args:
        udf: the field (or a ``FieldProbe``). vertices: (V, 3) float. faces: (F, 3) int64,
            consistently oriented.
        gap: widest slit zipped (garment units). cloth: largest field value halfway across it.
            Either 0: nothing is zipped.
        facing, min_length, min_opening: see above.

    Returns:
        faces with the strips added (the vertices are unchanged), and how many slits were
        zipped.
    """
    from scipy.spatial import cKDTree

    if gap <= 0 or cloth <= 0:
        return faces, 0
    probe = udf if isinstance(udf, FieldProbe) else FieldProbe(udf)
    added, zipped, n, used = [], 0, len(vertices), set()
    known: set[int] | None = None  # the mesh's edge keys lo * n + hi, once a slit is found
    for ring in repair.boundary_rings(faces):
        p = vertices[ring]
        pairs = cKDTree(p).query_pairs(gap, output_type="ndarray")
        if not len(pairs):
            continue
        step = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
        arc = np.concatenate([[0.0], np.cumsum(step)[:-1]])
        along = np.abs(arc[pairs[:, 1]] - arc[pairs[:, 0]])
        along = np.minimum(along, step.sum() - along)
        width = np.linalg.norm(p[pairs[:, 1]] - p[pairs[:, 0]], axis=1)
        far = along >= np.maximum(4.0 * width, 3.0 * gap)
        if not far.any():
            continue
        pairs, width = pairs[far], width[far]
        out = _ring_outward(vertices, faces, ring)
        facing_pairs = (out[pairs[:, 0]] * out[pairs[:, 1]]).sum(axis=1) <= -facing
        if not facing_pairs.any():
            continue
        pairs, width = pairs[facing_pairs], width[facing_pairs]
        d, _ = probe(((p[pairs[:, 0]] + p[pairs[:, 1]]) / 2).astype(np.float32),
                     gradients=False)
        pairs, width = pairs[d < cloth], width[d < cloth]
        if not len(pairs):
            continue
        # The ring is turned to start off every pair, so no run wraps round its end; each i
        # keeps its nearest partner j > i.
        free = np.setdiff1d(np.arange(len(ring)), pairs.ravel())
        if not len(free):
            continue
        shift = int(free[0])
        turned, length = np.roll(ring, -shift), np.roll(step, -shift)
        pairs = np.sort((pairs - shift) % len(ring), axis=1)
        pairs = pairs[np.lexsort((width, pairs[:, 0]))]
        pairs = pairs[np.concatenate([[True], pairs[1:, 0] != pairs[:-1, 0]])]
        for a, b in _slit_runs(pairs, len(ring), min_length):
            inner = length[a[-1]:b[-1]].sum()  # round the far end, a[-1] to b[-1]
            if min(inner, length.sum() - inner) < min_opening:
                continue
            a, b = turned[a], turned[b]
            if used.intersection(a.tolist()) or used.intersection(b.tolist()):
                continue  # a run beside one zipped already (the ring it was found on is split)
            strip = np.asarray(_ladder(vertices, a, b), dtype=np.int64)
            new = np.sort(strip[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
            keys = set((new[:, 0] * n + new[:, 1]).tolist()) - _chain_keys(a, b, n)
            if known is None:
                edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]],
                                                faces[:, [2, 0]]]), axis=1)
                known = set((edges[:, 0] * n + edges[:, 1]).tolist())
            if keys & known:
                continue  # a diagonal the mesh has already: zipping would make it non-manifold
            known |= keys
            used.update(a.tolist() + b.tolist())
            added.append(strip)
            zipped += 1
    if not added:
        return faces, 0
    return np.concatenate([faces, *added]), zipped


def _chain_keys(a: np.ndarray, b: np.ndarray, n: int) -> set[int]:
    """Edge keys lo * n + hi of the two chains' own boundary edges (a strip reuses them)."""
    keys = set()
    for chain in (a, b):
        lo, hi = np.minimum(chain[:-1], chain[1:]), np.maximum(chain[:-1], chain[1:])
        keys.update((lo * n + hi).tolist())
    return keys
