"""Open-surface extraction from unsigned distance fields (sketch2cloth.extract).

The main assertions run on exact analytic UDFs at resolution 128 and test the failure modes of
published UDF extractors: holes in the sheet, cracks between cells, double layers, flipped
normals, and openings that come out closed.
"""

from __future__ import annotations

from pathlib import Path

import igl
import numpy as np
import pytest

from sketch2cloth.evaluation.metrics import CHAMFER_POINTS, chamfer_points, sample_points
from sketch2cloth.extract import analytic, repair
from sketch2cloth.extract.field import FieldProbe
from sketch2cloth.extract.medial import collapse_thick_slabs
from sketch2cloth.extract.narrow_band import level_resolutions, sample_narrow_band
from sketch2cloth.extract.parity import ParityError, propagate_parity
from sketch2cloth.extract.repair import (
    fill_small_holes,
    orient_faces,
    remove_non_manifold_edges,
    remove_small_components,
    remove_unreferenced_vertices,
    split_non_manifold_vertices,
)
from sketch2cloth.extract.udf_to_mesh import (
    EmptySurfaceError,
    ExtractionError,
    ExtractResult,
    FieldError,
    extract_open_surface,
    pseudo_signs,
)
from sketch2cloth.geometry.topology import (
    boundary_edges,
    boundary_loops,
    connected_components,
    face_areas,
    is_consistently_oriented,
    non_manifold_edges,
    non_manifold_vertices,
)

SURFACES = {
    "disc": analytic.tilted_disc,
    "cylinder": analytic.open_cylinder,
    "hemisphere": analytic.hemisphere,
    "bag": analytic.capped_cylinder,
}
RESOLUTION = 128
SPACING = 2.0 / RESOLUTION


def surface_chamfer(result: ExtractResult, surface: analytic.AnalyticSurface, rng) -> float:
    """Sketch2Mesh chamfer with the nearest point taken on the continuous surfaces.

    Sampled chamfer has a floor of about 2 area / (pi n) from the spacing of the samples alone
    (1.6e-4 for the 2.5-unit cylinder at n = 10,000, above the 1e-4 target); measuring each
    side's samples against the other side's exact surface (the analytic UDF, the mesh through
    libigl) removes that floor and leaves only the extraction error.
    """
    mesh_points = sample_points(result.vertices, result.faces, CHAMFER_POINTS, rng)
    truth_points = surface.sample(CHAMFER_POINTS, rng)
    to_truth = surface.udf(mesh_points.astype(np.float32))[0].astype(np.float64)
    to_mesh, _, _ = igl.point_mesh_squared_distance(truth_points, result.vertices, result.faces)
    return float((to_truth**2).mean() + to_mesh.mean())


def outward(name: str, surface: analytic.AnalyticSurface, points: np.ndarray) -> np.ndarray:
    """Outward reference direction (N, 3) at points near the surface (the disc: its normal)."""
    rim = surface.rims[0]
    if name == "disc":
        return np.broadcast_to(rim.axis, points.shape)
    q = points - rim.center
    radial = q - (q @ rim.axis)[:, None] * rim.axis
    if name == "cylinder":
        return radial
    if name == "hemisphere":
        return q
    top = rim.center + rim.axis * 1.0  # the bag's tube is 1.0 high: its cap's centre
    above = (points - top) @ rim.axis > 0
    return np.where(above[:, None], points - top, radial)


@pytest.fixture(scope="module")
def extracted() -> dict[str, ExtractResult]:
    return {name: extract_open_surface(make().udf, RESOLUTION) for name, make in SURFACES.items()}


@pytest.mark.parametrize("name", list(SURFACES))
def test_topology_is_one_clean_sheet(extracted, name):
    result, surface = extracted[name], SURFACES[name]()
    faces = result.faces
    assert result.vertices.dtype == np.float64 and result.vertices.shape[1] == 3
    assert faces.dtype == np.int64 and faces.shape[1] == 3
    assert connected_components(faces)[0] == 1
    assert len(boundary_loops(faces)) == surface.boundary_loops
    assert non_manifold_edges(faces) == 0
    assert non_manifold_vertices(faces) == 0
    assert is_consistently_oriented(faces)


@pytest.mark.parametrize("name", list(SURFACES))
def test_no_hole_crack_or_double_layer(extracted, name):
    result, surface = extracted[name], SURFACES[name]()
    v, f = result.vertices, result.faces
    # A hole or crack inside the sheet puts boundary far from the true openings.
    rim_gap = surface.rim_distance(v[np.unique(boundary_edges(f))])
    assert rim_gap.max() < 1.5 * SPACING
    # A double layer doubles the area; a closed opening or a big seam adds to it.
    assert face_areas(v, f).sum() == pytest.approx(surface.area, rel=0.03)
    # Every vertex lies on the sheet (within a fraction of a cell).
    assert surface.udf(v.astype(np.float32))[0].max() < 0.5 * SPACING


@pytest.mark.parametrize("name", list(SURFACES))
def test_normals_agree_and_point_outward(extracted, name):
    result, surface = extracted[name], SURFACES[name]()
    tri = result.vertices[result.faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    agree = np.einsum("ij,ij->i", normal, outward(name, surface, tri.mean(axis=1))) > 0
    if name == "disc":  # no inside or outside: one side, whichever
        agree = agree if agree.mean() > 0.5 else ~agree
    assert agree.mean() > 0.995


@pytest.mark.parametrize("name", list(SURFACES))
def test_chamfer_to_truth(extracted, name):
    result, surface = extracted[name], SURFACES[name]()
    rng = np.random.default_rng(7)
    assert surface_chamfer(result, surface, rng) < 1e-4
    # Sketch2Mesh protocol (sampled on both sides): as close as two samplings of the truth.
    mesh_points = sample_points(result.vertices, result.faces, CHAMFER_POINTS, rng)
    floor = chamfer_points(surface.sample(CHAMFER_POINTS, rng), surface.sample(CHAMFER_POINTS, rng))
    assert chamfer_points(mesh_points, surface.sample(CHAMFER_POINTS, rng)) < 1.1 * floor


def test_cost_stays_in_budget(extracted):
    bag = extracted["bag"]
    assert bag.points_evaluated < 300_000
    # One call per level, one at the mesh vertices, one at the feet of the suspect vertices.
    assert bag.field_calls == len(level_resolutions(RESOLUTION, 32)) + 2
    stages = {"band", "medial", "signs", "marching_cubes", "filter", "repair", "field", "total"}
    assert stages <= set(bag.timings)
    assert bag.timings["overhead"] == pytest.approx(bag.timings["total"] - bag.timings["field"])


@pytest.mark.parametrize("name", list(SURFACES))
def test_noisy_gradients_keep_the_topology(name):
    surface = analytic.with_smooth_noise(SURFACES[name]())
    result = extract_open_surface(surface.udf, RESOLUTION)
    assert connected_components(result.faces)[0] == 1
    assert len(boundary_loops(result.faces)) == surface.boundary_loops
    assert non_manifold_edges(result.faces) == 0
    assert is_consistently_oriented(result.faces)
    assert face_areas(result.vertices, result.faces).sum() == pytest.approx(surface.area, rel=0.04)


def test_strongly_biased_field_needs_only_its_offset():
    # Up to 0.008 above zero on the surface: a whole cell at resolution 256.
    surface = analytic.with_smooth_noise(SURFACES["disc"](), amplitude=0.004)
    result = extract_open_surface(surface.udf, 256, field_offset=0.008)
    assert connected_components(result.faces)[0] == 1
    assert len(boundary_loops(result.faces)) == 1
    assert non_manifold_edges(result.faces) == 0
    assert face_areas(result.vertices, result.faces).sum() == pytest.approx(surface.area, rel=0.06)


@pytest.mark.parametrize("name", ["cylinder", "bag"])
def test_field_without_gradients_uses_grid_differences(name):
    surface = SURFACES[name]()
    result = extract_open_surface(lambda p: surface.udf(p)[0], RESOLUTION)
    assert connected_components(result.faces)[0] == 1
    assert len(boundary_loops(result.faces)) == surface.boundary_loops
    assert is_consistently_oriented(result.faces)
    assert surface_chamfer(result, surface, np.random.default_rng(3)) < 1e-4


def test_projection_moves_vertices_onto_the_surface(extracted):
    surface = SURFACES["bag"]()
    projected = extract_open_surface(surface.udf, RESOLUTION, project=True)
    before = surface.udf(extracted["bag"].vertices.astype(np.float32))[0]
    after = surface.udf(projected.vertices.astype(np.float32))[0]
    assert np.sqrt((after**2).mean()) < 0.01 * np.sqrt((before**2).mean())
    assert len(boundary_loops(projected.faces)) == 1
    with pytest.raises(ExtractionError, match="gradients"):
        extract_open_surface(lambda p: surface.udf(p)[0], 32, project=True)


def test_batches_split_calls_but_not_the_result():
    surface = SURFACES["hemisphere"]()
    whole = extract_open_surface(surface.udf, 64)
    batched = extract_open_surface(surface.udf, 64, max_batch=10_000)
    assert batched.field_calls > whole.field_calls
    assert batched.points_evaluated == whole.points_evaluated
    np.testing.assert_array_equal(batched.faces, whole.faces)
    np.testing.assert_allclose(batched.vertices, whole.vertices)


class _CountingField:
    """An analytic field that can give its distances alone, counting the points each way."""

    def __init__(self, udf):
        self.udf, self.with_gradients, self.alone = udf, 0, 0

    def __call__(self, points):
        self.with_gradients += len(points)
        return self.udf(points)

    def distances(self, points):
        self.alone += len(points)
        return self.udf(points)[0]


@pytest.mark.parametrize("name", ["cylinder", "hemisphere"])
def test_a_field_that_gives_distances_alone_is_asked_gradients_only_where_used(name):
    """The coarse levels and the mesh's vertices take the cheap distances; gradients are asked
    only at the finest level (and of the vertices off the surface): the same mesh."""
    surface = SURFACES[name]()
    plain = extract_open_surface(surface.udf, 64)
    field = _CountingField(surface.udf)
    cheap = extract_open_surface(field, 64)
    np.testing.assert_array_equal(cheap.faces, plain.faces)
    np.testing.assert_allclose(cheap.vertices, plain.vertices, rtol=0, atol=1e-12)
    band = sample_narrow_band(FieldProbe(surface.udf), 64, 1.0)
    assert field.alone > 0 and field.with_gradients < 0.5 * plain.points_evaluated
    assert field.with_gradients >= len(band.keys)
    assert field.with_gradients + field.alone == cheap.points_evaluated
    # The band itself: the same values and gradients either way.
    cheap_band = sample_narrow_band(FieldProbe(_CountingField(surface.udf)), 64, 1.0)
    np.testing.assert_array_equal(cheap_band.keys, band.keys)
    np.testing.assert_array_equal(cheap_band.distances, band.distances)
    np.testing.assert_array_equal(cheap_band.gradients, band.gradients)


class _CylinderSigns:
    """An exact open cylinder's band, its pseudo-signs, and its vertices' grid neighbours."""

    OFFSETS = np.vstack([np.eye(3, dtype=int), -np.eye(3, dtype=int)])

    def __init__(self) -> None:
        self.band = sample_narrow_band(FieldProbe(analytic.open_cylinder().udf), 64, 1.0)
        self.clean = pseudo_signs(self.band)
        self.lookup = {tuple(ijk): k for k, ijk in enumerate(self.band.ijk)}

    def at(self, k: int, offset) -> int | None:
        """The band vertex at offset from vertex k, or None outside the band."""
        return self.lookup.get(tuple(self.band.ijk[k] + np.asarray(offset)))

    def neighbours(self, k: int) -> list[int]:
        return [n for n in (self.at(k, d) for d in self.OFFSETS) if n is not None]

    def whole(self, k: int) -> bool:
        """All six neighbours in the band and on k's side: a sheet's side, away from it."""
        found = self.neighbours(k)
        return len(found) == 6 and all(self.clean[n] == self.clean[k] for n in found)

    def near(self, rows) -> set[int | None]:
        """The rows and their neighbours."""
        return {self.at(r, d) for r in rows for d in (np.zeros(3, int), *self.OFFSETS)}


def _corrupt_parity(monkeypatch, wrong: np.ndarray) -> None:
    """Make the parity propagation put the ``wrong`` band vertices on the other side."""
    import sketch2cloth.extract.udf_to_mesh as module

    parity = module.propagate_parity

    def corrupted(*args):
        found = parity(*args)
        return np.where(wrong, ~found, found)

    monkeypatch.setattr(module, "propagate_parity", corrupted)


def test_a_vertex_alone_on_its_side_takes_its_neighbours_side(monkeypatch):
    """Sign specks a learned field's gradients leave (a vertex all of whose neighbours, or all
    but one, lie on the other side) are turned back, so no blister folds back on the sheet; a
    sheet's own signs (across it only the neighbours along its normal differ) are kept."""
    cyl = _CylinderSigns()
    whole = {k for k in range(len(cyl.clean)) if cyl.whole(k)}
    pair = next((k, n) for k in sorted(whole) for n in cyl.neighbours(k) if n in whole)
    alone = next(k for k in sorted(whole) if not cyl.near([k]) & cyl.near(pair))
    wrong = np.zeros(len(cyl.clean), bool)
    wrong[[alone, *pair]] = True  # one speck alone, and a speck of two
    _corrupt_parity(monkeypatch, wrong)
    np.testing.assert_array_equal(pseudo_signs(cyl.band), cyl.clean)


def test_a_lump_of_specks_where_the_field_is_flat_is_turned_back(monkeypatch):
    """A 2 x 2 plate of wrong signs (each vertex with two neighbours on its side, four on the
    other) is a learned field's noise where its gradients are weak, and is turned back; with a
    distance field's unit gradients the same pattern can be a layer a cell thin between two
    sheets, and stays. A line of three wrong signs is turned back either way, in two rounds."""
    import dataclasses

    cyl = _CylinderSigns()

    def made_of(offsets):  # the vertices at offsets from k, if all are whole
        def rows(k):
            found = [cyl.at(k, d) for d in offsets]
            return found if None not in found and all(map(cyl.whole, found)) else None
        return rows

    plate = made_of([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)])  # a 2 x 2 square
    line = made_of([(0, 0, 0), (1, 0, 0), (2, 0, 0)])  # along the first axis
    vertices = range(len(cyl.clean))
    square = next(r for r in map(plate, vertices) if r is not None)
    # A line of three: its ends are turned back first, then its middle, left alone.
    three = next(r for r in map(line, vertices) if r is not None
                 and not cyl.near(r) & cyl.near(square))
    wrong = np.zeros(len(cyl.clean), bool)
    wrong[square] = True
    wrong[three] = True
    kept = np.where(wrong, -cyl.clean, cyl.clean)
    kept[three] = cyl.clean[three]
    _corrupt_parity(monkeypatch, wrong)
    np.testing.assert_array_equal(pseudo_signs(cyl.band), kept)
    gradients = cyl.band.gradients.copy()
    gradients[square] *= 0.1  # the field flattens out there
    flat = dataclasses.replace(cyl.band, gradients=gradients)
    np.testing.assert_array_equal(pseudo_signs(flat), cyl.clean)


def test_band_keeps_every_cell_the_surface_crosses():
    surface = SURFACES["bag"]()
    probe = FieldProbe(surface.udf)
    band = sample_narrow_band(probe, 64, 1.0, coarse_resolution=16)
    crossed = np.unique(
        np.floor((surface.sample(200_000, np.random.default_rng(0)) + 1.0) / band.spacing), axis=0
    ).astype(np.int64)
    kept = {tuple(c) for c in band.cells.tolist()}
    assert all(tuple(c) in kept for c in crossed.tolist())
    # Values are the field's own at the band's vertices, and far fewer than a dense grid.
    np.testing.assert_allclose(
        band.distances, surface.udf(band.positions(band.ijk).astype(np.float32))[0], atol=1e-6
    )
    assert probe.points_evaluated < 0.5 * 65**3



@pytest.mark.parametrize("half_width", [0.03, 0.05, 0.08])
def test_a_field_flat_across_a_thick_slab_gives_one_sheet_in_its_middle(half_width):
    # A decoder unsure of where the cloth lies (a messy skirt's flutes) is near zero over a slab
    # 4 to 10 cells thick; its noisy gradients there used to give a layer at either face of
    # the slab, joined through pits.
    slab, tube = analytic.thick_tube(half_width), analytic.open_cylinder()
    double = extract_open_surface(slab.udf, RESOLUTION, thick_slabs=0)
    assert face_areas(double.vertices, double.faces).sum() > 1.7 * tube.area
    assert double.collapsed_vertices == 0
    result = extract_open_surface(slab.udf, RESOLUTION)
    assert result.collapsed_vertices > 0
    v, f = result.vertices, result.faces
    assert connected_components(f)[0] == 1
    assert len(boundary_loops(f)) == tube.boundary_loops
    assert non_manifold_edges(f) == 0
    assert is_consistently_oriented(f)
    assert face_areas(v, f).sum() == pytest.approx(tube.area, rel=0.12)
    assert np.median(tube.udf(v.astype(np.float32))[0]) < 0.3 * SPACING


@pytest.mark.parametrize("name", list(SURFACES))
def test_sharp_fields_have_no_thick_slab_to_collapse(name):
    for surface in (SURFACES[name](), analytic.with_smooth_noise(SURFACES[name]())):
        band = sample_narrow_band(FieldProbe(surface.udf), RESOLUTION, 1.0)
        assert collapse_thick_slabs(band) == (band, 0)
    assert extract_open_surface(SURFACES[name]().udf, RESOLUTION).collapsed_vertices == 0
    slab = sample_narrow_band(FieldProbe(analytic.thick_tube(0.05).udf), RESOLUTION, 1.0)
    collapsed, count = collapse_thick_slabs(slab)
    assert count > 0 and collapsed is not slab
    assert collapse_thick_slabs(slab, thick=0) == (slab, 0)

@pytest.mark.parametrize(
    ("resolution", "coarse", "levels"),
    [(128, 32, [32, 64, 128]), (256, 32, [32, 64, 128, 256]), (96, 32, [24, 48, 96]),
     (33, 32, [33]), (16, 32, [16])],
)
def test_level_resolutions(resolution, coarse, levels):
    assert level_resolutions(resolution, coarse) == levels


def test_empty_and_malformed_fields_raise_clear_errors():
    def far(points):
        return np.full(len(points), 5.0, np.float32), np.zeros((len(points), 3), np.float32)

    with pytest.raises(EmptySurfaceError):
        extract_open_surface(far, 32)
    with pytest.raises(FieldError, match="shape"):
        extract_open_surface(lambda p: np.zeros(len(p) + 1, np.float32), 16)
    with pytest.raises(FieldError, match="NaN"):
        extract_open_surface(lambda p: np.full(len(p), np.nan, np.float32), 16)
    with pytest.raises(FieldError, match="negative"):
        extract_open_surface(lambda p: np.full(len(p), -1.0, np.float32), 16)
    with pytest.raises(FieldError, match="values"):
        extract_open_surface(lambda p: (p[:, 0], p, p), 16)
    # A field's distances-alone method is checked as its distances are.
    bad_alone = _CountingField(SURFACES["disc"]().udf)
    bad_alone.distances = lambda p: np.full(len(p), -1.0, np.float32)
    with pytest.raises(FieldError, match="negative"):
        extract_open_surface(bad_alone, 64)
    bad_alone.distances = lambda p: np.zeros((len(p), 2), np.float32)
    with pytest.raises(FieldError, match="shape"):
        extract_open_surface(bad_alone, 64)
    for kwargs, message in [
        ({"resolution": 1}, "resolution"),
        ({"resolution": 1024}, "resolution"),
        ({"resolution": 64.0}, "resolution"),
        ({"bounds": -1.0}, "bounds"),
        ({"band": 0.0}, "band"),
        ({"field_offset": -0.01}, "offset"),
        ({"max_distance": -0.1}, "max_distance"),
        ({"max_batch": 0}, "max_batch"),
    ]:
        with pytest.raises(ExtractionError, match=message):
            extract_open_surface(SURFACES["disc"]().udf, **kwargs)
    with pytest.raises(ExtractionError, match="callable"):
        extract_open_surface("not a field")
    assert issubclass(ExtractionError, ValueError)


# --- parity -------------------------------------------------------------------------------


def test_parity_follows_consistent_relations():
    edges = np.array([[0, 1], [1, 2], [2, 3], [4, 5]])
    flip = np.array([True, False, True, True])
    parity = propagate_parity(6, edges, flip, np.ones(4))
    assert ((parity[edges[:, 0]] != parity[edges[:, 1]]) == flip).all()


def test_parity_breaks_the_least_trusted_relation_of_a_frustrated_cycle():
    # A triangle with an odd number of "opposite" relations cannot satisfy all three.
    edges = np.array([[0, 1], [1, 2], [2, 0]])
    flip = np.array([True, False, False])
    for weakest in range(3):
        confidence = np.ones(3)
        confidence[weakest] = 0.1
        parity = propagate_parity(3, edges, flip, confidence)
        holds = (parity[edges[:, 0]] != parity[edges[:, 1]]) == flip
        assert holds.tolist() == [i != weakest for i in range(3)]


def test_parity_keeps_the_most_trusted_copy_of_a_repeated_edge():
    edges = np.array([[0, 1], [1, 0], [0, 1]])
    parity = propagate_parity(2, edges, np.array([False, True, False]), np.array([0.2, 0.9, 0.5]))
    assert parity[0] != parity[1]


def test_parity_rejects_bad_input():
    with pytest.raises(ParityError, match="shape"):
        propagate_parity(3, np.array([[0, 1]]), np.array([True, False]), np.ones(1))
    with pytest.raises(ParityError, match="must lie in"):
        propagate_parity(2, np.array([[0, 2]]), np.array([True]), np.ones(1))
    with pytest.raises(ParityError, match="self-loop"):
        propagate_parity(2, np.array([[1, 1]]), np.array([True]), np.ones(1))
    with pytest.raises(ParityError, match="integer"):
        propagate_parity(2, np.array([[0.0, 1.0]]), np.array([True]), np.ones(1))


# --- repair -------------------------------------------------------------------------------


def grid_mesh(n: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """A flat n x n vertex grid in the z = 0 plane, triangulated consistently."""
    x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float), indexing="ij")
    vertices = np.stack([x.ravel(), y.ravel(), np.zeros(n * n)], axis=1)
    idx = np.arange(n * n).reshape(n, n)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return vertices, faces.astype(np.int64)


def test_orient_faces_repairs_flipped_faces_and_turns_pieces_outward():
    vertices, faces = grid_mesh()
    scrambled = faces.copy()
    scrambled[::3] = scrambled[::3, ::-1]
    assert not is_consistently_oriented(scrambled)
    fixed = orient_faces(vertices, scrambled)
    assert is_consistently_oriented(fixed)
    # A dome with its normals turned inward comes back pointing away from its centre.
    dome = extract_open_surface(SURFACES["hemisphere"]().udf, 32)
    again = orient_faces(dome.vertices, dome.faces[:, ::-1])
    np.testing.assert_array_equal(again, dome.faces)


def test_split_non_manifold_vertices_separates_a_bow_tie():
    faces = np.array([[0, 1, 2], [0, 3, 4]])  # two triangles touching at vertex 0
    assert non_manifold_vertices(faces) == 1
    split, source = split_non_manifold_vertices(faces)
    assert non_manifold_vertices(split) == 0
    assert len(source) == 6 and sorted(source.tolist()) == [0, 0, 1, 2, 3, 4]
    np.testing.assert_array_equal(source[split], faces)
    # A manifold mesh keeps its indices.
    _, grid = grid_mesh()
    same, identity = split_non_manifold_vertices(grid)
    np.testing.assert_array_equal(same, grid)
    np.testing.assert_array_equal(identity, np.arange(grid.max() + 1))


def test_remove_non_manifold_edges_drops_the_fin():
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [2, 1, 5]])
    assert non_manifold_edges(faces) == 1
    kept = remove_non_manifold_edges(faces)
    assert kept.tolist() == [[2, 1, 5]]


def test_fill_small_holes_closes_one_triangle_holes_only():
    vertices, faces = grid_mesh()
    holed = np.delete(faces, [7, 43], axis=0)  # two one-triangle holes away from the border
    assert len(boundary_loops(holed)) == 3
    filled = fill_small_holes(holed, max_edges=3)
    assert len(filled) == len(faces)
    assert len(boundary_loops(filled)) == 1  # only the outer border is left
    assert is_consistently_oriented(filled)
    assert fill_small_holes(holed, max_edges=2).shape == holed.shape
    lone = np.array([[0, 1, 2]])
    np.testing.assert_array_equal(fill_small_holes(lone), lone)


def test_remove_small_components_drops_floaters():
    vertices, faces = grid_mesh()
    speck = np.array([[0, 0, 5.0], [0.1, 0, 5], [0, 0.1, 5]])
    all_vertices = np.concatenate([vertices, speck])
    n = len(vertices)
    all_faces = np.concatenate([faces, np.array([[n, n + 1, n + 2]])])
    kept = remove_small_components(all_vertices, all_faces, 0.01)
    np.testing.assert_array_equal(kept, faces)


# --- real garments (skipped when the shared data is absent) --------------------------------

REAL = Path(__file__).resolve().parents[2] / "shared" / "data" / "real-dev"


@pytest.mark.parametrize(
    ("garment", "openings"),
    [("garmentcode_t-shirt.obj", 4), ("gpg_tee_sim.obj", 4), ("gpg_skirt_sim.obj", 2)],
)
def test_real_garment_udf_gives_one_sheet_with_its_openings(garment, openings):
    path = REAL / garment
    if not path.exists():
        pytest.skip(f"{path} not available")
    import trimesh

    from sketch2cloth.geometry.normalize import normalize

    mesh = trimesh.load(path, process=False, force="mesh")
    vertices, _, _ = normalize(mesh.vertices)
    faces = np.asarray(mesh.faces, dtype=np.int64)

    def udf(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = points.astype(np.float64)
        squared, _, closest = igl.point_mesh_squared_distance(p, vertices, faces)
        dist = np.sqrt(squared)
        return dist.astype(np.float32), ((p - closest) / np.maximum(dist, 1e-12)[:, None]).astype(
            np.float32
        )

    result = extract_open_surface(udf, RESOLUTION)
    assert connected_components(result.faces)[0] == 1
    assert len(boundary_loops(result.faces)) == openings
    assert non_manifold_edges(result.faces) == 0
    assert is_consistently_oriented(result.faces)


def _sheet_with_holes(radii: tuple[float, ...], n: int = 60) -> tuple[np.ndarray, np.ndarray]:
    """A flat 1 x 1 grid sheet in z = 0 with round holes of the given radii punched in it."""
    from sketch2cloth.extract.repair import remove_unreferenced_vertices

    xs = np.linspace(-0.5, 0.5, n)
    x, y = np.meshgrid(xs, xs)
    vertices = np.stack([x.ravel(), y.ravel(), np.zeros(n * n)], axis=1)
    quads = [(j * n + i, j * n + i + 1, (j + 1) * n + i, (j + 1) * n + i + 1)
             for j in range(n - 1) for i in range(n - 1)]
    faces = np.array([f for a, b, c, d in quads for f in ((a, b, d), (a, d, c))], np.int64)
    centres = np.array([[-0.25 + 0.5 * k, 0.0] for k in range(len(radii))])
    mid = vertices[faces].mean(axis=1)[:, :2]
    keep = np.ones(len(faces), bool)
    for c, r in zip(centres, radii, strict=True):
        keep &= np.linalg.norm(mid - c, axis=1) > r
    vertices, faces, _ = remove_unreferenced_vertices(vertices, faces[keep])
    return vertices, faces


def _open_tube(radius: float, height: float, n: int):
    """An open tube along +y from y = 0 (one band of 2n faces) and its exact UDF."""
    theta = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([radius * np.cos(theta), np.zeros_like(theta), radius * np.sin(theta)], axis=1)
    vertices = np.concatenate([ring, ring + [0, height, 0]])
    faces = np.array([f for i in range(n) for f in
                      ((i, n + i, (i + 1) % n), ((i + 1) % n, n + i, n + (i + 1) % n))])

    def udf(points):
        rho = np.linalg.norm(points[:, [0, 2]], axis=1)
        over = np.maximum(np.abs(points[:, 1] - height / 2) - height / 2, 0)
        return np.hypot(rho - radius, over)

    return vertices, faces, udf


def test_holes_shorter_than_the_limit_are_closed_and_the_sheet_stays_clean():
    from sketch2cloth.extract.udf_to_mesh import close_holes

    vertices, faces = _sheet_with_holes((0.03, 0.12))
    loops = boundary_loops(faces)
    assert len(loops) == 3  # the rim and two holes
    def unused(points):  # holes are closed by their length only: the field is never asked
        raise AssertionError("the field was evaluated")

    closed_v, closed_f = close_holes(unused, vertices, faces, 0.4)
    assert len(boundary_loops(closed_f)) == 2  # the small hole (perimeter ~0.2) only
    assert len(closed_v) == len(vertices) + 1
    assert non_manifold_edges(closed_f) == 0 and is_consistently_oriented(closed_f)
    np.testing.assert_array_equal(closed_f[:len(faces)], faces)
    same_v, same_f = close_holes(unused, vertices, faces, 0.0)
    assert same_f is faces and same_v is vertices


def test_tears_the_field_has_cloth_across_are_closed_and_real_openings_stay():
    from sketch2cloth.extract.udf_to_mesh import close_holes

    vertices, faces = _sheet_with_holes((0.03, 0.12))

    def plane(points):  # the exact field of the whole plane z = 0: cloth across both holes
        d = np.abs(points[:, 2])
        g = np.zeros_like(points)
        g[:, 2] = np.where(points[:, 2] >= 0, 1.0, -1.0)
        return d, g

    closed_v, closed_f = close_holes(FieldProbe(plane), vertices, faces, 0.0, 0.5, 1.5)
    assert len(boundary_loops(closed_f)) == 1  # the outer rim (perimeter 4) stays
    assert len(closed_v) == len(vertices) + 2
    assert non_manifold_edges(closed_f) == 0 and is_consistently_oriented(closed_f)

    # An open tube's rims: across them the nearest surface is the rim itself, a radius away.
    tube, tube_faces, cylinder = _open_tube(0.2, 0.5, 48)
    kept_v, kept_f = close_holes(FieldProbe(cylinder), tube, tube_faces, 0.0, 0.5, 2.0)
    assert len(boundary_loops(kept_f)) == 2 and len(kept_v) == len(tube)


def test_long_tears_with_cloth_across_their_whole_fan_are_closed_and_long_openings_stay():
    from sketch2cloth.extract.udf_to_mesh import close_holes, fill_ratio

    # An open tube (radius 0.2, rims of perimeter 1.26) with a long slit cut down its side;
    # its exact field is the whole tube's: cloth across the slit.
    vertices, faces, tube, _ = _band(0.2, 0.8, 96, 40)
    mid = vertices[faces].mean(axis=1)
    slit = (np.abs(np.arctan2(mid[:, 2], mid[:, 0])) < 0.1) & (np.abs(mid[:, 1] - 0.4) < 0.3)
    vertices, faces, _ = remove_unreferenced_vertices(vertices, faces[~slit])
    assert len(boundary_loops(faces)) == 3  # two rims and the slit

    probe = FieldProbe(tube)
    rings = repair.boundary_rings(faces)
    fills = sorted(fill_ratio(probe, vertices, r, vertices[r].mean(axis=0)) for r in rings)
    assert fills[0] < 0.5 and fills[1] > 0.9  # the slit, then the rims

    # The centroid test alone, limited to short loops, leaves the slit (perimeter ~1.3) open.
    same_v, same_f = close_holes(probe, vertices, faces, 0.0, 0.5, 1.0)
    assert len(boundary_loops(same_f)) == 3
    closed_v, closed_f = close_holes(probe, vertices, faces, 0.0, 0.5, 1.0, 0.55, 0.9)
    assert len(boundary_loops(closed_f)) == 2 and len(closed_v) == len(vertices) + 1
    assert non_manifold_edges(closed_f) == 0 and is_consistently_oriented(closed_f)
    # The slit runs down the tube (along y): closed when y is up, left as a level rim when
    # the tube lies on its side (x up, the slit's plane horizontal).
    hung = close_holes(probe, vertices, faces, 0.0, 0.5, 1.0, 0.55, 0.9, tear_up=(0, 1, 0))
    assert len(boundary_loops(hung[1])) == 2
    # A slit is a hole in one sheet: it lies near a plane, so a flatness limit keeps closing it.
    flat = close_holes(probe, vertices, faces, 0.0, 0.5, 1.0, 0.55, 0.9, tear_up=(0, 1, 0),
                       tear_flatness=0.15)
    assert len(boundary_loops(flat[1])) == 2
    lying = close_holes(probe, vertices, faces, 0.0, 0.5, 1.0, 0.55, 0.9, tear_up=(1, 0, 0))
    assert len(boundary_loops(lying[1])) == 3


def test_a_jackets_opening_winds_round_the_body_and_is_not_taken_for_a_tear():
    from sketch2cloth.extract.udf_to_mesh import close_holes, plane_spread
    from sketch2cloth.garments.generate import generate_garment
    from sketch2cloth.geometry.distance import unsigned_distance
    from sketch2cloth.pipeline import TEAR_FIELD_RATIO, TEAR_FILL_RATIO, TEAR_FLATNESS

    jacket = generate_garment("jacket", 2)
    vertices, faces = jacket.vertices, jacket.faces
    rings = repair.boundary_rings(faces)
    assert len(rings) == 3  # the neckline, front edges and hem in one loop; two cuffs
    opening = max(rings, key=lambda r: repair.ring_perimeter(vertices, r))
    assert plane_spread(vertices[opening]) > 1.5 * TEAR_FLATNESS
    assert all(plane_spread(vertices[r]) < 0.2 * TEAR_FLATNESS for r in rings
               if r is not opening)  # cuffs are planar

    def soft(points):  # the jacket's field read short across its openings, as a decoder's is
        return 0.8 * unsigned_distance(points, vertices, faces)

    tests = (0.0, 0.5, 1.0, TEAR_FIELD_RATIO, TEAR_FILL_RATIO)
    closed = close_holes(FieldProbe(soft), vertices, faces, *tests, tear_up=(0, 1, 0))
    assert len(boundary_loops(closed[1])) == 2  # without the limit: closed through the torso
    kept_v, kept_f = close_holes(FieldProbe(soft), vertices, faces, *tests, tear_up=(0, 1, 0),
                                 tear_flatness=TEAR_FLATNESS)
    assert len(boundary_loops(kept_f)) == 3 and len(kept_v) == len(vertices)


def test_short_loops_on_the_mirror_plane_are_closed_and_cuffs_beside_it_kept():
    from sketch2cloth.extract.udf_to_mesh import close_holes

    # Two rims of perimeter 0.19 the field sees open: on x = 0 a pinhole where a decoder's
    # halves meet, at x = 0.5 a narrow cuff.
    tube, faces, udf = _open_tube(0.03, 0.2, 24)
    for shift, loops in ((0.0, 0), (0.5, 2)):
        moved = tube + [shift, 0.0, 0.0]
        probe = FieldProbe(lambda p, s=shift: udf(p - [s, 0.0, 0.0]))
        v, f = close_holes(probe, moved, faces, 0.25, opening_ratio=0.8, min_perimeter=0.1,
                           mirror_perimeter=0.3)
        assert len(boundary_loops(f)) == loops
        assert len(v) == len(moved) + (2 - loops)
        if shift == 0.0:  # without the mirror test both stay open, as openings
            kept = close_holes(probe, moved, faces, 0.25, opening_ratio=0.8, min_perimeter=0.1)
            assert len(boundary_loops(kept[1])) == 2


def test_short_loops_the_field_sees_open_stay_open_unless_tiny():
    from sketch2cloth.extract.udf_to_mesh import close_holes

    # An open tube of radius 0.03: rims of perimeter 0.19, a narrow cuff.
    tube, faces, cuff = _open_tube(0.03, 0.2, 24)

    probe = FieldProbe(cuff)
    by_length = close_holes(probe, tube, faces, 0.25)
    assert len(boundary_loops(by_length[1])) == 0
    kept = close_holes(probe, tube, faces, 0.25, opening_ratio=0.8, min_perimeter=0.1)
    assert len(boundary_loops(kept[1])) == 2 and len(kept[0]) == len(tube)
    tiny = close_holes(probe, tube, faces, 0.25, opening_ratio=0.8, min_perimeter=0.2)
    assert len(boundary_loops(tiny[1])) == 0


def _band(radius: float = 0.2, height: float = 0.3, n_around: int = 96, n_up: int = 16):
    """A grid tube along +y from y = 0 (a strap's band: two rims) and its exact UDF, with the
    arc between its vertex columns."""
    theta = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    ys = np.linspace(0.0, height, n_up)
    grid = np.stack(np.meshgrid(theta, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    vertices = np.stack([radius * np.cos(grid[:, 0]), grid[:, 1], radius * np.sin(grid[:, 0])],
                        axis=1)
    faces = []
    for i in range(n_around):
        for j in range(n_up - 1):
            a, b = i * n_up + j, ((i + 1) % n_around) * n_up + j
            faces += [(a, a + 1, b), (b, a + 1, b + 1)]

    def udf(points):
        rho = np.linalg.norm(points[:, [0, 2]], axis=1)
        over = np.maximum(np.abs(points[:, 1] - height / 2) - height / 2, 0)
        return np.hypot(rho - radius, over)

    return vertices, np.array(faces, np.int64), udf, 2 * np.pi * radius / n_around


def _cut(vertices, faces, top: float, columns: int = 1):
    """The band with ``columns`` columns of faces from angle 0 removed from its bottom rim up
    to ``top`` (a slit: right through the band when ``top`` is above it)."""
    mid = vertices[faces].mean(axis=1)
    angle = np.arctan2(mid[:, 2], mid[:, 0])
    slit = (angle > 0) & (angle < columns * 2 * np.pi / 96) & (mid[:, 1] < top)
    return faces[~slit]


def test_a_slit_the_field_has_cloth_across_is_zipped_and_its_loops_come_back():
    from sketch2cloth.extract.udf_to_mesh import close_holes, zip_slits

    vertices, faces, udf, step = _band()
    # Cut right through, as a tank's strap was: the two rims become one loop.
    through = _cut(vertices, faces, 1.0)
    assert len(boundary_loops(through)) == 1
    zipped, count = zip_slits(FieldProbe(udf), vertices, through, 2 * step, 0.5 * step)
    assert count == 1 and len(zipped) > len(through)
    np.testing.assert_array_equal(zipped[:len(through)], through)
    assert len(boundary_loops(zipped)) == 2
    assert non_manifold_edges(zipped) == 0 and non_manifold_vertices(zipped) == 0
    assert is_consistently_oriented(zipped) and connected_components(zipped)[0] == 1
    # The strip lies in the slit: each new face is a sliver of the band, not a fan across it.
    new = vertices[zipped[len(through):]]
    assert np.linalg.norm(new - new.mean(axis=1, keepdims=True), axis=2).max() < 2 * step
    # A notch halfway up: zipped too; what is left at its tip is a small hole for close_holes.
    notch = _cut(vertices, faces, 0.15)
    assert len(boundary_loops(notch)) == 2
    zipped, count = zip_slits(FieldProbe(udf), vertices, notch, 2 * step, 0.5 * step)
    assert count == 1 and non_manifold_edges(zipped) == 0 and is_consistently_oriented(zipped)
    rims = sorted(repair.ring_perimeter(vertices, r) for r in repair.boundary_rings(zipped))
    assert len(rims) == 3 and rims[0] < 12 * step  # the tip's hole, then the two rims
    assert rims[1] > 2 * np.pi * 0.2 * 0.98
    closed_v, closed_f = close_holes(FieldProbe(udf), vertices, zipped, 12 * step)
    assert len(boundary_loops(closed_f)) == 2
    # Asked to zip only slits between two openings, it leaves the notch and zips the cut.
    assert zip_slits(udf, vertices, notch, 2 * step, 0.5 * step, min_opening=0.18)[1] == 0
    assert zip_slits(udf, vertices, through, 2 * step, 0.5 * step, min_opening=0.18)[1] == 1
    # Either limit 0 zips nothing.
    assert zip_slits(udf, vertices, through, 0.0, 0.5 * step) == (through, 0)
    assert zip_slits(udf, vertices, through, 2 * step, 0.0) == (through, 0)


def test_a_narrow_real_opening_and_a_folded_hem_are_not_zipped():
    from sketch2cloth.extract.udf_to_mesh import zip_slits
    from sketch2cloth.geometry.distance import unsigned_distance

    vertices, faces, _, step = _band()
    # A slot two columns wide that is really there: across it the nearest cloth is its rim,
    # half a slot (a column) away. (One a column wide is as near its rim as the limit: no
    # field tells a real opening that narrow from a slit.)
    slot = _cut(vertices, faces, 1.0, columns=2)

    def slotted(points):
        return unsigned_distance(points, vertices, slot)

    kept, count = zip_slits(FieldProbe(slotted), vertices, slot, 2 * step, 0.5 * step)
    assert count == 0 and kept is slot
    # Read at twice the cloth limit, the same slot is zipped: the field decides.
    assert zip_slits(FieldProbe(slotted), vertices, slot, 2 * step, 1.2 * step)[1] == 1

    # A strip folded back on itself (a hairpin, its two layers 1.5 steps apart): its rims
    # come back within the gap far along the loop, with cloth halfway between under a loose
    # limit, but both sides point the same way (down, or out at the open end): not a slit.
    n, h = 40, 0.02
    xs, ys, gap = np.linspace(0.0, 1.0, n), np.linspace(0.0, 0.2, 11), 1.5 * h
    def column(x, z):
        return np.stack([np.full(11, x), ys, np.full(11, z)], axis=1)

    bend = np.linspace(0, np.pi, 7)[1:-1]
    fold = np.concatenate([column(x, 0.0) for x in xs]
                          + [column(1.0 + gap / 2 * np.sin(t), gap / 2 * (1 - np.cos(t)))
                             for t in bend]
                          + [column(x, gap) for x in xs[::-1]])
    strip = []
    for c in range(len(fold) // 11 - 1):
        a, b = c * 11, (c + 1) * 11
        for j in range(10):
            strip += [(a + j, b + j, a + j + 1), (b + j, b + j + 1, a + j + 1)]
    strip = orient_faces(fold, np.array(strip, np.int64))
    assert len(boundary_loops(strip)) == 1 and non_manifold_edges(strip) == 0

    def folded(points):
        return unsigned_distance(points, fold, strip)

    probe = FieldProbe(folded)
    assert zip_slits(probe, fold, strip, 2 * h, h)[1] == 0
    # Without the rule on the sides' directions the hem would be zipped to itself.
    assert zip_slits(probe, fold, strip, 2 * h, h, facing=-1.5)[1] >= 1
