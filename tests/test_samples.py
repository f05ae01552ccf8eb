"""Tests of exact point-to-mesh distances and of the paper's UDF samples."""

import numpy as np
import pytest

from sketch2cloth.dataset.samples import (
    Band,
    SampleSpec,
    SamplingError,
    UDFSamples,
    boundary_samples,
    rim_samples,
    sample_surface,
    sample_udf,
)
from sketch2cloth.geometry.distance import (
    closest_point_on_triangle,
    morton_order,
    point_triangle_distance,
    unsigned_distance,
)
from sketch2cloth.geometry.normalize import normalize
from sketch2cloth.geometry.topology import InvalidMeshError, face_areas

WIDTH = {Band.NEAR: 0.05, Band.MID: 0.3}


def wavy_skirt(around: int = 48, rings: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """An open flared tube with folds, normalised: a small stand-in for a garment (960 faces)."""
    h, angle = np.meshgrid(np.linspace(0, 1, rings + 1), 2 * np.pi * np.arange(around) / around)
    h, angle = h.T.ravel(), angle.T.ravel()  # ring by ring
    radius = 0.4 + 0.4 * h + 0.05 * h * np.sin(8 * angle)
    vertices = np.stack([radius * np.cos(angle), -1.2 * h, radius * np.sin(angle)], axis=1)
    faces = []
    for r in range(rings):
        for k in range(around):
            a, b = r * around + k, r * around + (k + 1) % around
            faces += [[a, b + around, b], [a, a + around, b + around]]
    normalized, _, _ = normalize(vertices)
    return normalized, np.array(faces)


def brute_force_distance(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Distance to every triangle with the pure-numpy reference, minimum per point."""
    tri = vertices[faces]
    best = np.full(len(points), np.inf)
    chunk = max(1, 200_000 // len(faces))
    for start in range(0, len(points), chunk):
        p = points[start : start + chunk]
        d = point_triangle_distance(np.repeat(p, len(faces), axis=0), np.tile(tri, (len(p), 1, 1)))
        best[start : start + chunk] = d.reshape(len(p), len(faces)).min(axis=1)
    return best


@pytest.fixture(scope="module")
def skirt():
    return wavy_skirt()


@pytest.fixture(scope="module")
def samples(skirt):
    return sample_udf(*skirt, np.random.default_rng(12))


def test_point_triangle_distance_in_each_voronoi_region():
    tri = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    cases = {
        (0.5, 0.5, 3.0): 3.0,  # above the face
        (-1.0, -1.0, 0.0): np.sqrt(2.0),  # vertex a
        (3.0, -1.0, 0.0): np.sqrt(2.0),  # vertex b
        (-1.0, 4.0, 0.0): np.sqrt(5.0),  # vertex c
        (1.0, -2.0, 0.0): 2.0,  # edge ab
        (-3.0, 1.0, 4.0): 5.0,  # edge ac
        (2.0, 2.0, 0.0): np.sqrt(2.0),  # edge bc
    }
    points = np.array(list(cases))
    got = point_triangle_distance(points, np.repeat(tri[None], len(points), axis=0))
    np.testing.assert_allclose(got, list(cases.values()), rtol=0, atol=1e-12)


def test_closest_point_is_on_the_triangle_and_nothing_on_it_is_closer():
    rng = np.random.default_rng(0)
    tri = rng.normal(size=(300, 3, 3))
    points = rng.normal(scale=2.0, size=(300, 3))
    closest = closest_point_on_triangle(points, tri)
    # On the triangle: barycentric coordinates in [0, 1] that reproduce the point.
    edges = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]], axis=2)
    uv = np.array(
        [np.linalg.lstsq(e, c - t0)[0] for e, c, t0 in zip(edges, closest, tri[:, 0], strict=True)]
    )
    assert (uv >= -1e-9).all() and (uv.sum(axis=1) <= 1 + 1e-9).all()
    np.testing.assert_allclose(np.einsum("nij,nj->ni", edges, uv) + tri[:, 0], closest, atol=1e-9)
    # Optimal: no point of a dense barycentric sampling of the triangle is closer.
    u, v = np.meshgrid(np.linspace(0, 1, 60), np.linspace(0, 1, 60))
    keep = u + v <= 1
    u, v = u[keep], v[keep]
    dense = tri[:, None, 0] + u[None, :, None] * edges[:, None, :, 0]
    dense = dense + v[None, :, None] * edges[:, None, :, 1]
    sampled = np.linalg.norm(dense - points[:, None], axis=2).min(axis=1)
    assert (point_triangle_distance(points, tri) <= sampled + 1e-12).all()


def test_degenerate_triangles_are_measured_as_segments():
    tri = np.array(
        [
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]],
            [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]],
        ]
    )
    points = np.array([[1.5, 1.0, 0.0], [0.5, 0.0, 2.0], [1.0, 1.0, 4.0]])
    np.testing.assert_allclose(point_triangle_distance(points, tri), [1.0, 2.0, 3.0], atol=1e-12)


def test_unsigned_distance_matches_brute_force(skirt):
    vertices, faces = skirt
    rng = np.random.default_rng(1)
    on_surface, _ = sample_surface(vertices, faces, 300, rng)
    points = np.concatenate(
        [rng.uniform(-1, 1, (400, 3)), on_surface + rng.normal(0, 0.02, (300, 3)), vertices[:50]]
    )
    got = unsigned_distance(points, vertices, faces)
    np.testing.assert_allclose(got, brute_force_distance(points, vertices, faces), atol=1e-9)
    assert np.abs(got[-50:]).max() < 1e-12  # the vertices themselves


def test_unsigned_distance_rejects_bad_input(skirt):
    vertices, faces = skirt
    with pytest.raises(InvalidMeshError, match="points"):
        unsigned_distance(np.zeros((3, 2)), vertices, faces)
    with pytest.raises(InvalidMeshError, match="without faces"):
        unsigned_distance(np.zeros((3, 3)), vertices, faces[:0])
    assert unsigned_distance(np.zeros((0, 3)), vertices, faces).shape == (0,)


def test_morton_order_is_a_permutation_that_groups_nearby_points():
    points = np.random.default_rng(2).uniform(-1, 1, (5000, 3))
    order = morton_order(points)
    assert sorted(order.tolist()) == list(range(5000))
    step = np.linalg.norm(np.diff(points[order], axis=0), axis=1)
    assert np.median(step) < 0.25 * np.median(np.linalg.norm(np.diff(points, axis=0), axis=1))


def test_surface_samples_are_area_weighted(skirt):
    vertices, faces = skirt
    # Two triangles, one with 6x the area of the other: 6/7 of the points on it.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 2, 0], [5, 2, 0], [2, 4, 0]], dtype=float)
    f = np.array([[0, 1, 2], [3, 4, 5]])
    _, on = sample_surface(v, f, 20_000, np.random.default_rng(3))
    assert face_areas(v, f)[1] == 6 * face_areas(v, f)[0]
    assert abs((on == 1).mean() - 6 / 7) < 0.01
    points, face_index = sample_surface(vertices, faces, 2000, np.random.default_rng(4))
    d = point_triangle_distance(points, vertices[faces[face_index]])
    assert d.max() < 1e-12


def test_band_counts_and_dtypes(samples):
    spec = SampleSpec()
    assert spec.total == 120_000
    assert isinstance(samples, UDFSamples)
    assert samples.points.shape == (120_000, 3) and samples.points.dtype == np.float16
    assert samples.distances.shape == (120_000,) and samples.distances.dtype == np.float16
    assert samples.band.dtype == np.uint8
    counts = np.bincount(samples.band, minlength=4).tolist()
    assert counts == [48_000, 32_000, 24_000, 16_000]
    assert (np.diff(samples.band) >= 0).all()  # bands in order


def test_band_bounds_and_cube(samples):
    d = samples.distances.astype(np.float64)
    band = samples.band
    assert (np.abs(samples.points.astype(np.float64)) <= 1.0).all()
    assert d[band == Band.NEAR].max() <= 0.05 + 1e-3
    assert d[band == Band.MID].max() <= 0.3 + 1e-3
    assert d[band == Band.SURFACE].max() < 1e-3
    assert d.min() >= 0.0
    # The offset law puts many points very close: at least half within a quarter of the width.
    for b, width in WIDTH.items():
        assert np.mean(d[band == b] < width / 4) > 0.45
    # Mid points reach well beyond the near band, uniform ones far from the garment.
    assert d[band == Band.MID].max() > 0.2
    assert d[band == Band.UNIFORM].max() > 0.3


def test_stored_distances_are_exact_for_the_stored_points(skirt, samples):
    vertices, faces = skirt
    rng = np.random.default_rng(5)
    for b in Band:
        index = rng.choice(np.flatnonzero(samples.band == b), 2000, replace=False)
        points = samples.points[index].astype(np.float64)
        truth = brute_force_distance(points, vertices, faces)
        np.testing.assert_allclose(samples.distances[index], truth, rtol=0, atol=1e-3)


def test_same_seed_same_samples_other_seed_other_samples(skirt):
    spec = SampleSpec(near=500, mid=400, surface=300, uniform=200)
    first = sample_udf(*skirt, np.random.default_rng(9), spec)
    again = sample_udf(*skirt, np.random.default_rng(9), spec)
    other = sample_udf(*skirt, np.random.default_rng(10), spec)
    for name in ("points", "distances", "band"):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))
    assert not np.array_equal(first.points, other.points)
    assert len(first.points) == spec.total == 1400


def test_offset_points_that_leave_the_cube_are_redrawn(skirt):
    vertices, faces = skirt
    touching = vertices / np.abs(vertices).max()  # the garment touches the cube's faces
    spec = SampleSpec(near=2000, mid=4000, surface=100, uniform=100)
    samples = sample_udf(touching, faces, np.random.default_rng(6), spec)
    assert (np.abs(samples.points.astype(np.float64)) <= 1.0).all()
    assert np.bincount(samples.band).tolist() == [2000, 4000, 100, 100]


def test_bad_meshes_and_specs_are_rejected(skirt):
    vertices, faces = skirt
    rng = np.random.default_rng(0)
    with pytest.raises(SamplingError, match="cube"):
        sample_udf(vertices * 2.0, faces, rng)
    flat = vertices.copy()
    flat[:] = 0.1
    with pytest.raises(SamplingError, match="zero area"):
        sample_udf(flat, faces, rng)
    with pytest.raises(InvalidMeshError, match="without faces"):
        sample_udf(vertices, faces[:0], rng)
    with pytest.raises(SamplingError, match="near"):
        SampleSpec(near=-1)
    with pytest.raises(SamplingError, match="mid_width"):
        SampleSpec(mid_width=0.0)


def test_boundary_band_lies_around_the_rims_and_past_them(skirt):
    """The band's points sit within its width of a rim, half of them past the opening, where
    the paper's bands put few points; their distances are exact."""
    vertices, faces = skirt
    points, udf = boundary_samples(vertices, faces, np.random.default_rng(3), count=4000,
                                   width=0.06)
    assert points.shape == (4000, 3) and points.dtype == np.float16 and udf.dtype == np.float16
    top, bottom = vertices[:, 1].max(), vertices[:, 1].min()
    p = points.astype(np.float64)
    rim = np.minimum(np.abs(p[:, 1] - top), np.abs(p[:, 1] - bottom))
    assert rim.max() <= 0.06 + 1e-3  # every point is near the waist or the hem
    past = (p[:, 1] > top) | (p[:, 1] < bottom)
    assert 0.4 < past.mean() < 0.6
    # The paper's near band, for comparison, rarely leaves the tube's height.
    near = sample_udf(vertices, faces, np.random.default_rng(3)).points[:48_000]
    near_past = (near[:, 1] > top) | (near[:, 1] < bottom)
    assert near_past.mean() < 0.05
    exact = brute_force_distance(p[:300], vertices, faces)
    assert np.abs(udf[:300].astype(np.float64) - exact).max() < 1e-3
    again, _ = boundary_samples(vertices, faces, np.random.default_rng(3), count=4000)
    assert np.array_equal(again, points)


def test_boundary_band_of_a_closed_mesh_falls_back_to_the_surface():
    """A closed surface has no rim: the band is drawn around the surface instead."""
    vertices = np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]], dtype=float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    points, udf = boundary_samples(vertices, faces, np.random.default_rng(0), count=500)
    assert points.shape == (500, 3) and udf.astype(float).max() <= 0.06 + 1e-3


def notched_sheet(n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """A flat square sheet in z = 0 with a V cut into its top edge, as a neckline is."""
    xs = np.linspace(-0.5, 0.5, n + 1)
    gx, gy = np.meshgrid(xs, xs)
    vertices = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    k = np.arange(n * (n + 1)).reshape(n, n + 1)[:, :n].ravel()
    faces = np.concatenate([np.stack([k, k + 1, k + n + 2], 1),
                            np.stack([k, k + n + 2, k + n + 1], 1)])
    centre = vertices[faces].mean(axis=1)
    in_v = centre[:, 1] > 0.5 - 2.0 * (0.2 - np.abs(centre[:, 0]))  # apex 0.4 below the top
    faces = faces[~in_v]
    used = np.unique(faces)
    remap = np.full(len(vertices), -1)
    remap[used] = np.arange(len(used))
    return vertices[used], remap[faces]


def test_rim_band_lies_past_the_rims_in_the_cloths_plane():
    """The rim band steps out of the cloth across its openings, in the cloth's own plane:
    it fills the inside of a V cut into a sheet, where a decoder would otherwise close the
    V, and its distances are exact."""
    vertices, faces = notched_sheet()
    points, udf = rim_samples(vertices, faces, np.random.default_rng(4), count=3000, width=0.15)
    assert points.shape == (3000, 3) and points.dtype == np.float16 and udf.dtype == np.float16
    p = points.astype(np.float64)
    assert np.abs(p[:, 2]).max() < 0.06 and np.median(np.abs(p[:, 2])) < 0.01  # in the plane
    # The points lie off the cloth (in the V or past the edges), within the band's width.
    flat = unsigned_distance(p * [1, 1, 0], vertices, faces)
    assert flat.max() <= 0.15 + 2e-3 and np.median(flat) > 0.05 and (flat > 1e-3).mean() > 0.9
    in_v = (p[:, 1] > 0.5 - 2.0 * (0.2 - np.abs(p[:, 0]))) & (p[:, 1] < 0.5)
    # The boundary band's random directions put far fewer points in the V's plane.
    b, _ = boundary_samples(vertices, faces, np.random.default_rng(4), count=3000, width=0.15)
    b = b.astype(np.float64)
    b_in_v = (b[:, 1] > 0.5 - 2.0 * (0.2 - np.abs(b[:, 0]))) & (b[:, 1] < 0.5)
    assert (in_v & (np.abs(p[:, 2]) < 0.01)).sum() > 3 * (b_in_v & (np.abs(b[:, 2]) < 0.01)).sum()
    exact = brute_force_distance(p[:300], vertices, faces)
    assert np.abs(udf[:300].astype(np.float64) - exact).max() < 1e-3
    again, _ = rim_samples(vertices, faces, np.random.default_rng(4), count=3000, width=0.15)
    assert np.array_equal(again, points)


def test_rim_band_of_a_closed_mesh_falls_back_to_the_surface():
    vertices = np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]], dtype=float)
    faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    points, udf = rim_samples(vertices, faces, np.random.default_rng(0), count=500, width=0.06)
    assert points.shape == (500, 3) and udf.astype(float).max() <= 0.06 + 1e-3
    with pytest.raises(SamplingError, match="rim_width"):
        SampleSpec(rim_width=0.0)
