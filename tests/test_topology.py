"""Tests of sketch2cloth.geometry.topology on hand-made meshes with known answers."""

import itertools
import json
import time

import igl
import numpy as np
import pytest

from sketch2cloth.geometry.topology import (
    FaceSubsets,
    InvalidMeshError,
    as_faces,
    as_vertices,
    boundary_edges,
    boundary_loops,
    connected_components,
    face_areas,
    folded_edges,
    is_consistently_oriented,
    mesh_stats,
    non_manifold_edges,
    non_manifold_vertices,
    self_intersections,
    stable_order,
)

TRIANGLE = np.array([[0, 1, 2]])
TETRAHEDRON_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TETRAHEDRON_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def grid(nx: int, ny: int, skip: frozenset = frozenset()) -> tuple[np.ndarray, np.ndarray]:
    """A flat (nx x ny)-quad sheet in z = 0, two triangles a quad; quads in `skip` left out."""
    xs, ys = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="ij")
    vertices = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1).astype(float)
    faces = []
    for i, j in itertools.product(range(nx), range(ny)):
        if (i, j) in skip:
            continue
        a, b = i * (ny + 1) + j, (i + 1) * (ny + 1) + j
        faces += [[a, b, b + 1], [a, b + 1, a + 1]]
    return vertices, np.array(faces)


def open_cylinder(around: int = 16, rings: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """A tube of radius 1 and height 1 with both ends open, consistently oriented."""
    angle = 2 * np.pi * np.arange(around) / around
    heights = np.linspace(0.0, 1.0, rings + 1)
    vertices = np.array([[np.cos(t), h, np.sin(t)] for h in heights for t in angle])
    faces = []
    for r, k in itertools.product(range(rings), range(around)):
        a, b = r * around + k, r * around + (k + 1) % around
        faces += [[a, b + around, b], [a, a + around, b + around]]
    return vertices, np.array(faces)


def open_box() -> tuple[np.ndarray, np.ndarray]:
    """A unit cube without its top face: 10 triangles, the rim is one loop of 4 vertices."""
    vertices = np.array(list(itertools.product([0.0, 1.0], repeat=3)))  # index = 4x + 2y + z
    quads = [[0, 4, 5, 1], [0, 1, 3, 2], [4, 6, 7, 5], [0, 2, 6, 4], [1, 5, 7, 3]]
    faces = [tri for a, b, c, d in quads for tri in ([a, b, c], [a, c, d])]
    return vertices, np.array(faces)


def assert_is_loop_of_boundary(loop: np.ndarray, faces: np.ndarray) -> None:
    edges = {tuple(e) for e in boundary_edges(faces).tolist()}
    for a, b in zip(loop, np.roll(loop, -1), strict=True):
        assert (min(a, b), max(a, b)) in edges


def test_single_triangle_has_one_loop_of_three():
    loops = boundary_loops(TRIANGLE)
    assert len(loops) == 1
    assert sorted(loops[0].tolist()) == [0, 1, 2]


def test_open_box_has_one_loop_around_the_rim():
    vertices, faces = open_box()
    loops = boundary_loops(faces)
    assert len(loops) == 1
    rim = {v for v in range(8) if vertices[v, 1] == 1.0}  # the missing face is y = 1
    assert set(loops[0].tolist()) == rim and len(loops[0]) == 4
    assert_is_loop_of_boundary(loops[0], faces)
    assert is_consistently_oriented(faces)


def test_open_cylinder_has_two_ordered_loops():
    vertices, faces = open_cylinder(around=16, rings=4)
    loops = boundary_loops(faces)
    assert len(loops) == 2
    heights = sorted(float(vertices[loop, 1].mean()) for loop in loops)
    assert heights == [0.0, 1.0]
    for loop in loops:
        assert len(loop) == 16
        assert_is_loop_of_boundary(loop, faces)


def test_closed_tetrahedron_has_no_loop():
    assert boundary_loops(TETRAHEDRON_F) == []
    assert is_consistently_oriented(TETRAHEDRON_F)
    assert non_manifold_vertices(TETRAHEDRON_F) == 0


def test_pinched_holes_are_two_loops():
    # Two missing quads of a 4x4 sheet touch at vertex (2, 2): outer rim + two holes.
    _, faces = grid(4, 4, skip=frozenset({(1, 1), (2, 2)}))
    loops = boundary_loops(faces)
    assert sorted(len(loop) for loop in loops) == [4, 4, 16]
    for loop in loops:
        assert_is_loop_of_boundary(loop, faces)
    assert non_manifold_vertices(faces) == 1
    assert connected_components(faces)[0] == 1


def test_bow_tie_is_two_loops_two_components_one_non_manifold_vertex():
    faces = np.array([[0, 1, 2], [0, 3, 4]])
    assert sorted(len(loop) for loop in boundary_loops(faces)) == [3, 3]
    n, labels = connected_components(faces)
    assert n == 2 and labels[0] != labels[1]
    assert non_manifold_vertices(faces) == 1


def test_boundary_walk_ends_on_non_manifold_input():
    # Three triangles on one edge plus a flipped face: odd boundary degrees everywhere.
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [2, 1, 5], [5, 1, 2], [1, 6, 7]])
    loops = boundary_loops(faces)
    on_boundary = set(boundary_edges(faces).ravel().tolist())
    assert set(np.concatenate(loops).tolist()) == on_boundary


def test_two_disjoint_triangles_are_two_components():
    n, labels = connected_components(np.array([[0, 1, 2], [3, 4, 5]]))
    assert n == 2
    assert labels.tolist() == [0, 1]


def test_components_of_sheets_and_a_tetrahedron():
    _, sheet = grid(3, 2)
    faces = np.concatenate([sheet, TETRAHEDRON_F + sheet.max() + 1])
    n, labels = connected_components(faces)
    assert n == 2
    assert len(set(labels[: len(sheet)])) == 1 and len(set(labels[len(sheet) :])) == 1


def test_three_triangles_on_one_edge():
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    assert non_manifold_edges(faces) == 1
    assert non_manifold_vertices(faces) == 2  # the two ends of the shared edge
    assert not is_consistently_oriented(faces)
    assert connected_components(faces)[0] == 1


def test_face_subsets_answer_as_the_functions_do_on_the_kept_faces():
    """A sheet with holes, two flaps on one of its rim's edges (three faces on it) and a lone
    triangle; random parts of it, the whole and none."""
    v, f = grid(8, 6, skip=frozenset({(2, 2), (5, 3), (5, 4)}))
    n = len(v)
    fins = np.array([[0, 1, n], [n, 1, n + 1], [1, 0, n + 5]])  # two flaps on the rim edge 0-1
    lone = np.array([[n + 2, n + 3, n + 4]])
    faces = np.concatenate([f, fins, lone])
    assert non_manifold_edges(faces) == 1
    subsets = FaceSubsets(faces)
    rng = np.random.default_rng(0)
    keeps = [np.ones(len(faces), bool), np.zeros(len(faces), bool)]
    keeps += [rng.random(len(faces)) < share for share in (0.3, 0.7, 0.9, 0.97)]
    for keep in keeps:
        part = faces[keep]
        assert np.array_equal(subsets.boundary_edges(keep), boundary_edges(part))
        loops, expected = subsets.boundary_loops(keep), boundary_loops(part)
        assert len(loops) == len(expected)
        assert all(np.array_equal(a, b) for a, b in zip(loops, expected, strict=True))
        count, labels = subsets.connected_components(keep)
        want_count, want_labels = connected_components(part)
        assert count == want_count and np.array_equal(labels, want_labels)
    assert subsets.connected_components(keeps[0])[0] == 2  # the flaps join the sheet
    with pytest.raises(InvalidMeshError, match="keep must have shape"):
        subsets.boundary_edges(np.ones(3, bool))


def test_manifold_sheet_has_no_non_manifold_elements():
    _, faces = grid(5, 3)
    assert non_manifold_edges(faces) == 0
    assert non_manifold_vertices(faces) == 0
    assert is_consistently_oriented(faces)


def test_a_flipped_face_breaks_orientation():
    _, faces = open_cylinder()
    assert is_consistently_oriented(faces)
    flipped = faces.copy()
    flipped[7] = flipped[7, ::-1]
    assert not is_consistently_oriented(flipped)
    assert len(boundary_loops(flipped)) == 2  # loops do not depend on orientation


def test_crossing_triangles_intersect_and_adjacent_ones_do_not():
    vertices = np.array(
        [[-1, 0, -1], [1, 0, -1], [0, 0, 1], [0, -1, 0.1], [0.2, 1, 0.0], [-0.1, 1, 0.3]],
        dtype=float,
    )
    assert self_intersections(vertices, np.array([[0, 1, 2], [3, 4, 5]])) == 1
    # A fold along a shared edge touches only there: not an intersection.
    box_vertices, box_faces = open_box()
    assert self_intersections(box_vertices, box_faces) == 0
    assert self_intersections(*open_cylinder()) == 0
    # Separated parallel triangles do not intersect.
    lifted = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1e-3], [1, 0, 1e-3], [0, 1, 1e-3]])
    assert self_intersections(lifted, np.array([[0, 1, 2], [3, 4, 5]])) == 0


def triangle_soup(rng: np.random.Generator, n: int) -> np.ndarray:
    centres = rng.uniform(-1, 1, (n, 1, 3))
    return centres + rng.normal(0, 0.3, (n, 3, 3))


def reference_count(tri: np.ndarray) -> int:
    """Brute force over all pairs with libigl's scalar Devillers-Guigue test."""
    count = 0
    for i, j in itertools.combinations(range(len(tri)), 2):
        corners = [tri[i, k][None] for k in range(3)] + [tri[j, k][None] for k in range(3)]
        count += bool(igl.tri_tri_overlap_test_3d(*corners))
    return count


@pytest.mark.parametrize("coplanar", [False, True])
def test_self_intersections_match_brute_force_on_triangle_soups(coplanar):
    rng = np.random.default_rng(3 + coplanar)
    for _ in range(3):
        tri = triangle_soup(rng, 60)
        if coplanar:
            tri[..., 2] = 0.0
        faces = np.arange(tri.size // 3).reshape(-1, 3)
        expected = reference_count(tri)
        assert expected > 0
        assert self_intersections(tri.reshape(-1, 3), faces) == expected


def test_coplanar_test_does_not_depend_on_the_plane():
    tri = triangle_soup(np.random.default_rng(7), 80)
    tri[..., 2] = 0.0
    faces = np.arange(tri.size // 3).reshape(-1, 3)
    flat = self_intersections(tri.reshape(-1, 3), faces)
    tilted = tri.copy()
    tilted[..., 2] = 0.5 * tri[..., 0] - 0.3 * tri[..., 1] + 0.1
    assert flat > 0
    assert self_intersections(tilted.reshape(-1, 3), faces) == flat


def test_self_intersections_of_a_30k_face_sheet_are_fast():
    vertices, faces = grid(150, 100)
    vertices[:, 2] = 0.3 * np.sin(vertices[:, 0] / 7.0) * np.cos(vertices[:, 1] / 5.0)
    assert len(faces) == 30_000
    start = time.perf_counter()
    assert self_intersections(vertices, faces) == 0
    # A copy of the sheet pushed through it along a slanted plane must intersect it.
    moved = vertices.copy()
    moved[:, 2] = 0.05 * (moved[:, 0] - 75.0)
    both_v = np.concatenate([vertices, moved])
    both_f = np.concatenate([faces, faces + len(vertices)])
    assert self_intersections(both_v, both_f) > 100
    assert time.perf_counter() - start < 10.0


def test_mesh_stats_of_an_open_cylinder():
    vertices, faces = open_cylinder(around=32, rings=3)
    stats = mesh_stats(vertices, faces)
    assert stats.vertices == 128 and stats.faces == 192
    assert stats.components == 1 and stats.boundary_loops == 2
    assert stats.non_manifold_edges == 0 and stats.non_manifold_vertices == 0
    assert stats.oriented
    polygon_perimeter = 32 * 2 * np.sin(np.pi / 32)
    assert stats.area == pytest.approx(polygon_perimeter * 1.0, rel=1e-12)
    assert json.loads(json.dumps(stats.to_json())) == stats.to_json()
    assert stats.to_json()["boundary_loops"] == 2


def test_face_areas_of_a_unit_right_triangle():
    vertices = np.array([[0, 0, 0], [2, 0, 0], [0, 3, 0]], dtype=float)
    assert face_areas(vertices, TRIANGLE).tolist() == [3.0]


def test_empty_faces_are_allowed():
    empty = np.zeros((0, 3), dtype=np.int64)
    assert boundary_loops(empty) == []
    assert connected_components(empty)[0] == 0
    assert non_manifold_edges(empty) == 0 and non_manifold_vertices(empty) == 0
    assert is_consistently_oriented(empty)


@pytest.mark.parametrize(
    "faces, message",
    [
        (np.array([[0, 1]]), "shape"),
        (np.array([[0.0, 1.0, 2.0]]), "integer"),
        (np.array([[0, -1, 2]]), "negative"),
        (np.array([[0, 1, 5]]), "only 3 vertices"),
    ],
)
def test_bad_faces_raise_a_clear_error(faces, message):
    with pytest.raises(InvalidMeshError, match=message):
        as_faces(faces, n_vertices=3)


def test_bad_vertices_raise_a_clear_error():
    with pytest.raises(InvalidMeshError, match="shape"):
        as_vertices(np.zeros((4, 2)))
    with pytest.raises(InvalidMeshError, match="non-finite"):
        as_vertices(np.array([[0.0, np.nan, 0.0]]))
    with pytest.raises(InvalidMeshError, match="only 3"):
        mesh_stats(TETRAHEDRON_V[:3], TETRAHEDRON_F)


def test_stable_order_is_the_stable_argsort():
    """Ties keep their positions' order (the edge pairing relies on it), for keys small and
    large, and where key * N would overflow (the merge sort then), negative or empty keys."""
    rng = np.random.default_rng(0)
    for high in (2, 40, 10**6, 10**13):
        keys = rng.integers(0, high, 3000)
        np.testing.assert_array_equal(stable_order(keys), np.argsort(keys, kind="stable"))
    for keys in (np.array([2**62, 5, 2**62, 0]), np.array([-3, 1, -3, 0]),
                 np.zeros(0, np.int64), np.array([7, 7, 7, 7])):
        np.testing.assert_array_equal(stable_order(keys), np.argsort(keys, kind="stable"))


def test_folded_edges_count_neighbouring_faces_that_face_opposite_ways():
    # Smooth bends and a right angle are not folds.
    assert folded_edges(*grid(4, 4)) == 0
    assert folded_edges(*open_cylinder()) == 0
    assert folded_edges(*open_box()) == 0
    # The second of two quads folded back over the first: one edge joins faces turned apart.
    vertices, faces = grid(2, 1)
    column = vertices[:, 0] == 2
    vertices[column, 0], vertices[column, 2] = 0.3, 0.05
    assert folded_edges(vertices, faces) == 1
    # A face collapsed to a line has no normal, and no fold.
    vertices, faces = grid(2, 1)
    vertices[faces[0, 0]] = vertices[faces[0, 1]]
    assert folded_edges(vertices, faces) == 0
    assert folded_edges(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)) == 0
