"""Tests of the camera, the rasteriser, contour sketches and shaded renders."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import trimesh

from sketch2cloth.geometry.normalize import normalize
from sketch2cloth.render import raster
from sketch2cloth.render.camera import (
    Camera,
    CameraError,
    RenderError,
    azimuth_camera,
    training_cameras,
)
from sketch2cloth.render.contours import (
    ContourMaps,
    contour_maps,
    front_sketch,
    render_contours,
    render_sketch,
    render_views,
    sketch_image,
    stroke_width,
)
from sketch2cloth.render.raster import NEAR, face_depth_planes, rasterize
from sketch2cloth.render.shade import contact_sheet, shade

REAL_DEV = Path(__file__).resolve().parents[2] / "shared" / "data" / "real-dev"
REAL_FILES = sorted(REAL_DEV.glob("*.obj")) if REAL_DEV.is_dir() else []

CONVENTIONS_JSON = (
    '{"position": [0, 0, 2.5], "target": [0, 0, 0], "up": [0, 1, 0], '
    '"projection": "orthographic", "ortho_height": 2.0, "fov_deg": 45, "image_size": [256, 256]}'
)


# ----------------------------------------------------------------------------- meshes


def quad(center=(0.0, 0.0, 0.0), size=(1.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """An axis-aligned rectangle in the plane z = center[2], two triangles."""
    cx, cy, cz = center
    hx, hy = size[0] / 2, size[1] / 2
    v = np.array(
        [[cx - hx, cy - hy, cz], [cx + hx, cy - hy, cz], [cx + hx, cy + hy, cz],
         [cx - hx, cy + hy, cz]]
    )
    return v, np.array([[0, 1, 2], [0, 2, 3]])


def disc(radius=0.5, segments=256, z=0.0) -> tuple[np.ndarray, np.ndarray]:
    """A triangle fan disc facing +z."""
    t = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    rim = np.stack([radius * np.cos(t), radius * np.sin(t), np.full_like(t, z)], axis=1)
    v = np.vstack([[0.0, 0.0, z], rim])
    i = np.arange(segments)
    return v, np.stack([np.zeros_like(i), 1 + i, 1 + (i + 1) % segments], axis=1)


def open_cylinder(radius=0.5, height=1.0, n_theta=96, n_h=12) -> tuple[np.ndarray, np.ndarray]:
    """A tube around +y without caps: two boundary loops (the rims)."""
    t = np.linspace(0, 2 * np.pi, n_theta, endpoint=False)
    y = np.linspace(-height / 2, height / 2, n_h + 1)
    tt, yy = np.meshgrid(t, y)
    v = np.stack([radius * np.sin(tt), yy, radius * np.cos(tt)], axis=-1).reshape(-1, 3)
    j, i = np.meshgrid(np.arange(n_h), np.arange(n_theta), indexing="ij")
    a = j * n_theta + i
    b = j * n_theta + (i + 1) % n_theta
    c, d = a + n_theta, b + n_theta
    f = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)]).reshape(-1, 3)
    return v, f


def sphere(radius=0.5, subdivisions=4) -> tuple[np.ndarray, np.ndarray]:
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return np.asarray(m.vertices), np.asarray(m.faces)


def load_real(path: Path) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.load(path, force="mesh", process=False)
    return normalize(np.asarray(mesh.vertices))[0], np.asarray(mesh.faces)


def reference_raster(v, f, cam) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Brute-force ray casting at pixel centres (every pixel against every triangle).

    Returns depth (H, W) (inf = miss), face id (H, W) (-1 = miss) and the depth gap to the
    second-nearest hit (H, W), which tells where the nearest face is unambiguous.
    """
    width, height = cam.image_size
    right, up, forward = cam.basis()
    x = np.arange(width) + 0.5 - width / 2
    y = height / 2 - (np.arange(height) + 0.5)
    gx, gy = np.meshgrid(x, y)
    s = cam.pixel_scale()
    offset = (gx[..., None] / s) * right + (gy[..., None] / s) * up
    if cam.is_perspective:  # rays of unit depth from the eye
        origin = np.broadcast_to(np.asarray(cam.position), offset.shape)
        direction = offset + forward
    else:
        origin = np.asarray(cam.position) + offset
        direction = np.broadcast_to(forward, offset.shape)
    o, d = origin.reshape(-1, 1, 3), direction.reshape(-1, 1, 3)
    a, b, c = (v[f[:, k]][None] for k in range(3))
    e1, e2 = b - a, c - a
    p = np.cross(d, e2)
    det = (e1 * p).sum(-1)
    with np.errstate(all="ignore"):
        inv = 1 / det
        tv = o - a
        u = (tv * p).sum(-1) * inv
        qv = np.cross(tv, e1)
        w = (d * qv).sum(-1) * inv
        t = (e2 * qv).sum(-1) * inv  # = depth, since d has unit depth
    hit = (u >= 0) & (w >= 0) & (u + w <= 1) & (t >= NEAR) & (det != 0)
    t = np.where(hit, t, np.inf)
    order = np.argsort(t, axis=1)
    first = np.take_along_axis(t, order[:, :1], 1)[:, 0]
    second = np.take_along_axis(t, order[:, 1:2], 1)[:, 0]
    face = np.where(np.isfinite(first), order[:, 0], -1)
    with np.errstate(invalid="ignore"):
        gap = second - first
    return first.reshape(height, width), face.reshape(height, width), gap.reshape(height, width)


# ----------------------------------------------------------------------------- camera


def test_default_camera_is_the_conventions_front_view():
    conventions = json.loads(CONVENTIONS_JSON)
    assert Camera().to_json() == conventions
    assert Camera.from_json(conventions) == Camera() == azimuth_camera(0)
    assert Camera.from_json({}) == Camera()


@pytest.mark.parametrize(
    "cam",
    [
        Camera(),
        Camera(position=(1.5, -0.25, 2.0), target=(0.1, 0.2, -0.3), up=(0.1, 1.0, 0.0),
               projection="perspective", fov_deg=37.5, image_size=(640, 480)),
        azimuth_camera(130, ortho_height=2.4, image_size=(300, 200)),
    ],
)
def test_json_round_trip(cam):
    text = json.dumps(cam.to_json())
    assert Camera.from_json(json.loads(text)) == cam
    assert Camera.from_json({"projection": "perspective"}).position == Camera().position


NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize(
    ("fields", "name"),
    [
        ({"colour": "red"}, "colour"),
        ({"position": [0, 0]}, "position"),
        ({"position": [0, 0, 1, 1]}, "position"),
        ({"position": "0,0,2.5"}, "position"),
        ({"position": 2.5}, "position"),
        ({"position": [0, "a", 2.5]}, "position"),
        ({"position": [0, NAN, 2.5]}, "position"),
        ({"target": [0, INF, 0]}, "target"),
        ({"target": [0, 0, 2.5]}, "position"),
        ({"up": [0, 0, 0]}, "up"),
        ({"up": [0, 0, 3]}, "up"),
        ({"up": [True, 1, 0]}, "up"),
        ({"projection": "fisheye"}, "projection"),
        ({"projection": 1}, "projection"),
        ({"ortho_height": 0}, "ortho_height"),
        ({"ortho_height": -2.0}, "ortho_height"),
        ({"ortho_height": "2"}, "ortho_height"),
        ({"ortho_height": NAN}, "ortho_height"),
        ({"fov_deg": 0}, "fov_deg"),
        ({"fov_deg": 179}, "fov_deg"),
        ({"fov_deg": -10}, "fov_deg"),
        ({"fov_deg": INF}, "fov_deg"),
        ({"image_size": [256]}, "image_size"),
        ({"image_size": [256, 256, 3]}, "image_size"),
        ({"image_size": [256, 256.0]}, "image_size"),
        ({"image_size": [15, 256]}, "image_size"),
        ({"image_size": [256, 4097]}, "image_size"),
        ({"image_size": [True, 256]}, "image_size"),
        ({"image_size": "256x256"}, "image_size"),
        ({"image_size": [256, NAN]}, "image_size"),
    ],
)
def test_camera_errors_name_the_field(fields, name):
    with pytest.raises(CameraError, match=name) as info:
        Camera.from_json(fields)
    assert isinstance(info.value, ValueError)


def test_camera_from_json_needs_a_mapping():
    with pytest.raises(CameraError):
        Camera.from_json([0, 0, 2.5])


def test_orthographic_projection_of_known_points():
    pixels, depth = Camera().project(
        np.array([[0, 0, 0], [0, 1, 0], [0, -1, 0], [1, 0, 0], [-1, 0, 0], [0.25, 0.5, 1.0]])
    )
    np.testing.assert_allclose(
        pixels, [[128, 128], [128, 0], [128, 256], [256, 128], [0, 128], [160, 64]], atol=1e-9
    )
    np.testing.assert_allclose(depth, [2.5, 2.5, 2.5, 2.5, 2.5, 1.5])
    # A wide image spans ortho_height vertically and ortho_height * W / H horizontally.
    wide = Camera(image_size=(512, 256))
    np.testing.assert_allclose(wide.project(np.array([[2.0, 1.0, 0.0]]))[0], [[512, 0]])


def test_pixel_centres_are_sampled():
    # One world unit per pixel: a quad over x in [0.2, 2.7] px covers the centres 0.5, 1.5, 2.5.
    cam = Camera(ortho_height=16.0, image_size=(16, 16))
    v, f = quad(center=(-8 + 1.45, 8 - 1.45, 0), size=(2.5, 2.5))
    _, face_id = rasterize(v, f, cam)
    expected = np.zeros((16, 16), bool)
    expected[:3, :3] = True
    np.testing.assert_array_equal(face_id >= 0, expected)


def test_pixels_map_back_to_the_points_they_show():
    cam = azimuth_camera(0.0)
    points = np.array([[0.3, -0.2, 0.1], [-0.75, 0.6, -0.4]])
    pixels, _ = cam.project(points)
    x, y = cam.pixels_to_camera(pixels[:, 0] - 0.5, pixels[:, 1] - 0.5)  # indices of centres
    np.testing.assert_allclose(np.stack([x, y], axis=1), points[:, :2], atol=1e-12)
    with pytest.raises(CameraError, match="orthographic"):
        Camera(projection="perspective").pixels_to_camera(np.zeros(1), np.zeros(1))


def test_azimuth_90_sees_the_front_on_the_left():
    cam = azimuth_camera(90)
    np.testing.assert_allclose(cam.position, [2.5, 0, 0], atol=1e-12)
    # Physics: a viewer at +x looking toward -x with +y up has forward x up on the right.
    forward = np.array([-1.0, 0.0, 0.0])
    right = np.cross(forward, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(right, [0, 0, -1])
    pixels, depth = cam.project(np.array([[0, 0, 0.5], [0, 0, -0.5], [0.5, 0, 0]]))
    assert pixels[0, 0] < 128 < pixels[1, 0]  # the garment's front (+z) appears on the left
    np.testing.assert_allclose(pixels[:, 0], 128 + 128 * np.array([[0, 0, 0.5], [0, 0, -0.5],
                                                                     [0.5, 0, 0]]) @ right)
    np.testing.assert_allclose(depth, [2.5, 2.5, 2.0])
    # At azimuth 0 the garment's left side (+x) appears on the right.
    assert azimuth_camera(0).project(np.array([[0.5, 0, 0]]))[0][0, 0] > 128


def test_training_cameras_are_36_azimuths_about_y():
    cams = training_cameras()
    assert len(cams) == 36
    for k, cam in enumerate(cams):
        a = math.radians(10 * k)
        np.testing.assert_allclose(cam.position, [2.5 * math.sin(a), 0, 2.5 * math.cos(a)],
                                   atol=1e-12)
        assert cam.target == (0, 0, 0) and cam.up == (0, 1, 0) and cam.image_size == (256, 256)


def test_perspective_projection_of_known_points():
    cam = Camera(projection="perspective")
    top = 2.5 * math.tan(math.radians(22.5))
    pixels, depth = cam.project(np.array([[0, 0, 0], [0, top, 0], [0, 0, 1.0], [top, 0, -2.5]]))
    np.testing.assert_allclose(pixels[:3], [[128, 128], [128, 0], [128, 128]], atol=1e-9)
    np.testing.assert_allclose(pixels[3], [128 + 64, 128], atol=1e-9)  # twice as far: half
    np.testing.assert_allclose(depth, [2.5, 2.5, 1.5, 5.0])
    assert np.isnan(cam.project(np.array([[0, 0, 3.0]]))[0]).all()  # behind the eye


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_matrices_reproduce_the_projection(projection):
    cam = Camera(position=(1.0, 0.7, 2.2), target=(0.1, -0.1, 0.0), projection=projection,
                 image_size=(320, 200))
    points = np.random.default_rng(0).uniform(-0.8, 0.8, (50, 3))
    clip = cam.projection_matrix() @ cam.view_matrix() @ np.c_[points, np.ones(50)].T
    ndc = clip[:3] / clip[3]
    pixels = np.stack([(ndc[0] + 1) / 2 * 320, (1 - ndc[1]) / 2 * 200], axis=1)
    expected, depth = cam.project(points)
    np.testing.assert_allclose(pixels, expected, atol=1e-9)
    np.testing.assert_allclose(-(cam.view_matrix() @ np.c_[points, np.ones(50)].T)[2], depth)


# ----------------------------------------------------------------------------- raster


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_matches_brute_force_ray_casting(projection):
    rng = np.random.default_rng(7 if projection == "perspective" else 3)
    clipped = 0
    for _ in range(4):
        cam = Camera(position=tuple(rng.normal(size=3) * 1.5), projection=projection,
                     fov_deg=float(rng.uniform(30, 110)), image_size=(40, 32))
        v = rng.normal(size=(90, 3)) * 1.2
        f = np.arange(90).reshape(30, 3)
        depth = cam.to_camera_space(v)[:, 2][f]
        clipped += int(((depth < NEAR).any(1) & (depth >= NEAR).any(1)).sum())
        got_depth, got_face = rasterize(v, f, cam)
        ref_depth, ref_face, gap = reference_raster(v, f, cam)
        np.testing.assert_array_equal(got_face >= 0, ref_face >= 0)
        sure = (ref_face >= 0) & (gap > 1e-5)
        np.testing.assert_array_equal(got_face[sure], ref_face[sure])
        hit = ref_face >= 0
        np.testing.assert_allclose(got_depth[hit], ref_depth[hit], rtol=1e-6)
    assert clipped > 0  # the near plane was exercised


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_sphere_silhouette_area(projection):
    radius = 0.6
    cam = Camera(projection=projection)
    _, face_id = rasterize(*sphere(radius), cam)
    if projection == "orthographic":
        r_px = radius * 128
    else:  # the silhouette cone's half angle is asin(r / d)
        r_px = math.tan(math.asin(radius / 2.5)) * 128 / math.tan(math.radians(22.5))
    assert (face_id >= 0).sum() == pytest.approx(math.pi * r_px**2, rel=0.02)


def test_disc_area_and_depth():
    _, face_id = rasterize(*disc(0.5, z=0.5), Camera())
    assert (face_id >= 0).sum() == pytest.approx(math.pi * 64**2, rel=0.01)
    depth, _ = rasterize(*disc(0.5, z=0.5), Camera())
    np.testing.assert_allclose(depth[face_id >= 0], 2.0, rtol=1e-6)


def test_perspective_shrinks_with_distance_orthographic_does_not():
    near_v, near_f = quad(center=(-0.5, 0, 0.5), size=(0.4, 0.4))  # depth 2
    far_v, far_f = quad(center=(0.5, 0, -0.5), size=(0.4, 0.4))  # depth 3
    v, f = np.vstack([near_v, far_v]), np.vstack([near_f, far_f + 4])
    for projection in ("orthographic", "perspective"):
        depth, face_id = rasterize(v, f, Camera(projection=projection))
        left, right = (face_id >= 0)[:, :128], (face_id >= 0)[:, 128:]
        n_near, n_far = left.sum(), right.sum()
        np.testing.assert_allclose(depth[:, :128][left], 2.0, rtol=1e-6)
        np.testing.assert_allclose(depth[:, 128:][right], 3.0, rtol=1e-6)
        if projection == "orthographic":
            assert n_near == pytest.approx(n_far, rel=0.02)
            assert n_near == pytest.approx((0.4 * 128) ** 2, rel=0.05)
        else:
            assert n_near / n_far == pytest.approx((3 / 2) ** 2, rel=0.03)


def test_perspective_depth_is_perspective_correct():
    # A strongly tilted plane: z = 0.8 y (any screen-linear depth would be off in the middle).
    v = np.array([[-1, -1, -0.8], [1, -1, -0.8], [1, 1, 0.8], [-1, 1, 0.8]], float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    cam = Camera(projection="perspective", fov_deg=60)
    depth, face_id = rasterize(v, f, cam)
    rows, cols = np.nonzero(face_id >= 0)
    s = cam.pixel_scale()
    ray_y = (128 - (rows + 0.5)) / s  # ray = (x, y, -1) * depth from the eye at z = 2.5
    analytic = 2.5 / (1 + 0.8 * ray_y)  # solves 2.5 - d = 0.8 * d * ray_y
    np.testing.assert_allclose(depth[rows, cols], analytic, rtol=1e-6)
    assert len(rows) > 20000


@pytest.mark.parametrize("near_first", [True, False])
def test_nearest_surface_wins(near_first):
    front = quad(center=(-0.2, 0, 0.3), size=(1.0, 1.0))
    back = quad(center=(0.2, 0, -0.3), size=(1.0, 1.0))
    meshes = [front, back] if near_first else [back, front]
    v = np.vstack([m[0] for m in meshes])
    f = np.vstack([meshes[0][1], meshes[1][1] + 4])
    depth, face_id = rasterize(v, f, Camera())
    front_ids = {0, 1} if near_first else {2, 3}
    overlap = (slice(80, 176), slice(90, 166))  # x in [-0.3, 0.3] world
    assert set(np.unique(face_id[overlap])) <= front_ids
    np.testing.assert_allclose(depth[overlap], 2.2, rtol=1e-6)
    assert set(np.unique(face_id[100, 180:215])) == ({0, 1, 2, 3} - front_ids)


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_mesh_behind_the_camera_renders_nothing(projection):
    depth, face_id = rasterize(*quad(center=(0, 0, 3.5), size=(4, 4)), Camera(
        projection=projection))
    assert (face_id == -1).all() and np.isinf(depth).all()
    assert depth.dtype == np.float32 and face_id.dtype == np.int32


def test_faces_through_the_camera_plane_are_clipped():
    # A floor y = -0.3 reaching from far in front to far behind the eye.
    v = np.array([[-5, -0.3, -5], [5, -0.3, -5], [5, -0.3, 8], [-5, -0.3, 8]], float)
    f = np.array([[0, 1, 2], [0, 2, 3]])
    cam = Camera(projection="perspective", fov_deg=90)
    depth, face_id = rasterize(v, f, cam)
    rows, cols = np.nonzero(face_id >= 0)
    assert rows.min() > 128 and len(rows) > 100 * 256  # only below the horizon, all of it
    analytic = 0.3 / ((rows + 0.5 - 128) / cam.pixel_scale())  # depth where the ray meets y=-0.3
    np.testing.assert_allclose(depth[rows, cols], analytic, rtol=1e-5)
    assert depth[rows, cols].min() >= NEAR


def test_big_triangles_render_fully(monkeypatch):
    cam = Camera(image_size=(300, 200))
    # A 2-triangle quad exactly the size of the view (corners on the image's corners).
    depth, face_id = rasterize(*quad(size=(3.0, 2.0)), cam)
    assert (face_id >= 0).all() and np.allclose(depth, 2.5)
    # Its diagonal passes through pixel centres of a square image: no cracks there either.
    _, face_id = rasterize(*quad(size=(2.0, 2.0)), Camera())
    assert (face_id >= 0).all() and set(np.unique(face_id)) == {0, 1}
    # One triangle far larger than the view.
    tri = np.array([[-50, -50, 0], [50, -50, 0], [0, 80, 0]], float), np.array([[0, 1, 2]])
    assert (rasterize(*tri, cam)[1] == 0).all()
    # Chunked work gives the same maps as one chunk.
    big = Camera(image_size=(1024, 768), projection="perspective")
    v, f = sphere(0.9, 3)
    expected = rasterize(v, f, big)
    monkeypatch.setattr(raster, "_CHUNK", 1000)
    monkeypatch.setattr(raster, "_BLOCK", 100)
    chunked = rasterize(v, f, big)
    np.testing.assert_array_equal(chunked[0], expected[0])
    np.testing.assert_array_equal(chunked[1], expected[1])


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_jittered_sheets_render_without_cracks(projection):
    # Triangles of every shape and orientation (scanned along rows or columns) share edges.
    rng = np.random.default_rng(5)
    n = 41
    gx, gy = np.meshgrid(np.linspace(-1.5, 1.5, n), np.linspace(-1.5, 1.5, n))
    jitter = rng.uniform(-0.35, 0.35, (2, n, n)) * 3 / (n - 1)
    jitter[:, [0, -1], :] = 0
    jitter[:, :, [0, -1]] = 0
    v = np.stack([gx + jitter[0], gy + jitter[1], np.zeros_like(gx)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n - 1), np.arange(n - 1))
    a, b = (j * n + i).ravel(), (j * n + i + 1).ravel()
    c, d = a + n, b + n
    flip = rng.random(a.size) < 0.5
    f = np.concatenate([np.where(flip[:, None], np.stack([a, b, d], 1), np.stack([a, b, c], 1)),
                        np.where(flip[:, None], np.stack([a, d, c], 1), np.stack([b, d, c], 1))])
    cam = Camera(position=(0.4, -0.3, 2.0), projection=projection, image_size=(200, 150))
    _, face_id = rasterize(v, f, cam)
    assert (face_id >= 0).all()


def test_face_depth_planes_give_the_rendered_depth():
    v, f = sphere(0.5, 2)
    for projection in ("orthographic", "perspective"):
        cam = Camera(position=(0.5, 0.4, 2.0), projection=projection)
        depth, face_id = rasterize(v, f, cam)
        rows, cols = np.nonzero(face_id >= 0)
        a, b, c = face_depth_planes(v, f, cam)[face_id[rows, cols]].T
        q = a * (cols + 0.5) + b * (rows + 0.5) + c
        np.testing.assert_allclose(1 / q if projection == "perspective" else q,
                                   depth[rows, cols], rtol=1e-6)


@pytest.mark.parametrize(
    ("vertices", "faces"),
    [
        (np.zeros((3, 2)), np.array([[0, 1, 2]])),
        (np.array([[0, 0, 0], [1, 0, 0], [0, np.nan, 0]]), np.array([[0, 1, 2]])),
        (np.eye(3), np.array([[0, 1, 3]])),
        (np.eye(3), np.array([[0, -1, 2]])),
        (np.eye(3), np.array([[0.0, 1.0, 2.0]])),
        (np.eye(3), np.array([0, 1, 2])),
        (np.array([["a", "b", "c"]]), np.array([[0, 0, 0]])),
    ],
)
def test_bad_meshes_raise_render_error(vertices, faces):
    with pytest.raises(RenderError):
        rasterize(vertices, faces, Camera())


def test_empty_mesh_renders_background():
    depth, face_id = rasterize(np.zeros((0, 3)), np.zeros((0, 3), int), Camera())
    assert np.isinf(depth).all() and (face_id == -1).all()


# ----------------------------------------------------------------------------- contours


def test_outline_is_a_closed_thin_boundary_of_the_mask():
    maps = render_contours(*disc(0.6), Camera())
    mask, outline = maps.mask, maps.outline
    assert not maps.interior.any()
    n_parts, _ = cv2.connectedComponents(outline.astype(np.uint8), connectivity=8)
    assert n_parts - 1 == 1  # one closed stroke ...
    n_regions, _ = cv2.connectedComponents((~outline).astype(np.uint8), connectivity=4)
    assert n_regions - 1 == 2  # ... that separates inside from outside
    cross = cv2.getStructuringElement(cv2.MORPH_CROSS, (3, 3))
    boundary = mask & ~cv2.erode(mask.astype(np.uint8), cross).astype(bool)
    assert outline[boundary].all()  # every pixel with a 4-neighbour outside
    near_edge = cv2.dilate(boundary.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert not (outline & ~near_edge).any()
    perimeter = 2 * math.pi * 0.6 * 128
    assert outline.sum() == pytest.approx(2 * perimeter, rel=0.15)  # about 2 px wide
    big = render_contours(*disc(0.6), Camera(image_size=(512, 512)))
    assert stroke_width((512, 512)) == 4 and stroke_width((256, 256)) == 2
    assert big.outline.sum() == pytest.approx(4 * 2 * perimeter, rel=0.15)


@pytest.mark.parametrize("projection", ["orthographic", "perspective"])
def test_smooth_convex_shapes_have_no_interior_lines(projection):
    cam = Camera(position=(0.3, 0.2, 2.5), projection=projection)
    assert not render_contours(*sphere(0.7), cam).interior.any()
    assert not render_contours(*open_cylinder(0.5, 1.4), azimuth_camera(20)).interior.any()


def test_open_cylinder_from_above_shows_the_inner_rim():
    elevation = math.radians(20)
    cam = Camera(position=(0, 2.5 * math.sin(elevation), 2.5 * math.cos(elevation)))
    v, f = open_cylinder(0.5, 1.0)
    maps = render_contours(v, f, cam)
    assert maps.interior.any() and not (maps.interior & maps.outline).any()
    t = np.linspace(-np.pi / 2, np.pi / 2, 2001)  # the front half of the top rim
    rim = np.stack([0.5 * np.sin(t), np.full_like(t, 0.5), 0.5 * np.cos(t)], axis=1)
    rim_px = cam.project(rim)[0]
    rows, cols = np.nonzero(maps.interior)
    centres = np.stack([cols + 0.5, rows + 0.5], axis=1)
    dist = np.linalg.norm(centres[:, None] - rim_px[None], axis=2)
    assert dist.min(axis=1).max() < 2.5  # every interior stroke pixel lies on the front rim
    middle = np.abs(np.sin(t)) < 0.85
    ink = maps.interior | maps.outline
    r, c = np.nonzero(ink)
    ink_px = np.stack([c + 0.5, r + 0.5], axis=1)
    to_ink = np.linalg.norm(rim_px[middle][:, None] - ink_px[None], axis=2).min(axis=1)
    assert to_ink.max() < 1.5  # and the front rim is drawn all along


def test_nearer_side_carries_the_stroke_and_thresholds_apply():
    # A small quad 0.3 in front of a big one: its border is an interior line on its own side.
    front_v, front_f = quad(center=(0, 0, 0.3), size=(0.5, 0.5))
    back_v, back_f = quad(center=(0, 0, 0), size=(1.6, 1.6))
    v, f = np.vstack([front_v, back_v]), np.vstack([front_f, back_f + 4])
    maps = render_contours(v, f, Camera())
    front = np.zeros((256, 256), bool)
    front[96:160, 96:160] = True
    inner_ring = front & ~cv2.erode(front.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(
        bool)
    assert maps.interior[inner_ring].all()
    assert maps.interior.sum() == pytest.approx(2 * 4 * 64, rel=0.05)
    assert not render_contours(v, f, Camera(), jump=0.5).interior.any()


@pytest.mark.parametrize("width", [1, 2, 3, 4])
def test_stroke_width_is_honoured(width):
    maps = render_contours(*disc(0.6), Camera(), width=width)
    assert maps.outline.sum() == pytest.approx(width * 2 * math.pi * 0.6 * 128, rel=0.15)
    inside = maps.outline & maps.mask
    assert inside.sum() == pytest.approx(maps.outline.sum() * math.ceil(width / 2) / width,
                                         rel=0.15)  # the near side takes the odd pixel


def test_specks_of_interior_strokes_are_dropped():
    front_v, front_f = quad(center=(0, 0, 0.3), size=(0.016, 0.016))  # 2 x 2 pixels
    back_v, back_f = quad(center=(0, 0, 0), size=(1.6, 1.6))
    v, f = np.vstack([front_v, back_v]), np.vstack([front_f, back_f + 4])
    assert not render_contours(v, f, Camera()).interior.any()
    kept = render_contours(v, f, Camera(), min_fragment=0).interior
    assert kept[126:130, 126:130].sum() == 12 and kept.sum() == 12


def test_contour_maps_validate_inputs():
    cam = Camera(image_size=(64, 64))
    v, f = quad()
    depth, face_id = rasterize(v, f, cam)
    with pytest.raises(RenderError):
        contour_maps(depth[:-1], face_id, v, f, cam)
    with pytest.raises(RenderError):
        contour_maps(depth, face_id, v, f, cam, jump=-1.0)
    with pytest.raises(RenderError):
        contour_maps(depth, face_id, v, f, cam, width=0)
    with pytest.raises(RenderError):
        contour_maps(depth, face_id + 5, v, f, cam)
    with pytest.raises(RenderError):
        contour_maps(depth, face_id, v, f, cam, jump=float("nan"))


def test_sketch_image_is_dark_strokes_on_white():
    elevation = math.radians(20)
    cam = Camera(position=(0, 2.5 * math.sin(elevation), 2.5 * math.cos(elevation)))
    v, f = open_cylinder()
    maps = render_contours(v, f, cam)
    img = render_sketch(v, f, cam)
    assert img.dtype == np.uint8 and img.shape == (256, 256)
    np.testing.assert_array_equal(img == 0, maps.outline | maps.interior)
    assert set(np.unique(img)) == {0, 255}
    np.testing.assert_array_equal(sketch_image(maps, interior=False) == 0, maps.outline)
    np.testing.assert_array_equal(
        sketch_image(ContourMaps(*maps.stack())), img
    )


def test_all_training_views_of_a_garment_sized_mesh():
    v, f = open_cylinder(0.45, 1.6, 120, 30)
    views = render_views(v, f, training_cameras())
    assert views.shape == (36, 3, 256, 256) and views.dtype == bool
    assert views[:, 2].any(axis=(1, 2)).all() and views[:, 0].any(axis=(1, 2)).all()
    with pytest.raises(RenderError):
        render_views(v, f, [Camera(), Camera(image_size=(128, 128))])


def test_normalised_shapes_fit_every_training_view():
    v, f = open_cylinder(0.8, 1.6, 96, 16)  # touches [-0.8, 0.8]^3 on all three axes
    _check_fits(v, f)


@pytest.mark.skipif(not REAL_FILES, reason="shared/data/real-dev not present")
@pytest.mark.parametrize("path", REAL_FILES, ids=lambda p: p.stem)
def test_normalised_real_garments_fit_every_training_view(path):
    _check_fits(*load_real(path))


def _check_fits(v, f):
    for cam in training_cameras():
        mask = rasterize(v, f, cam)[1] >= 0
        assert mask.any()
        # a 2 px margin leaves room for the outline stroke's outer half
        assert not (mask[:2].any() or mask[-2:].any() or mask[:, :2].any() or mask[:, -2:].any())


@pytest.mark.skipif(not REAL_FILES, reason="shared/data/real-dev not present")
def test_real_t_shirt_front_view_shows_the_neckline():
    path = REAL_DEV / "garmentcode_t-shirt.obj"
    if not path.exists():
        pytest.skip("garmentcode_t-shirt.obj not present")
    v, f = load_real(path)
    maps = render_contours(v, f, azimuth_camera(0))
    top = np.nonzero(maps.mask.any(axis=1))[0][0]
    neck = maps.interior[top : top + 40, 96:160]  # the front neckline below the collar
    assert neck.sum() > 40
    assert maps.mask.sum() > 0.2 * 256 * 256


# ----------------------------------------------------------------------------- shade


def test_shade_is_two_sided_on_white():
    v, f = sphere(0.6, 3)
    img = shade(v, f, Camera())
    assert img.shape == (256, 256, 3) and img.dtype == np.uint8
    mask = rasterize(v, f, Camera())[1] >= 0
    assert (img[~mask] == 255).all() and (img[mask] < 255).any()
    np.testing.assert_array_equal(shade(v, f[:, ::-1], Camera()), img)  # winding does not matter
    # The light comes from the upper left: the upper left of the sphere is the brighter.
    assert img[80, 80].mean() > img[176, 176].mean()
    red = shade(v, f, Camera(), color=(1.0, 0.0, 0.0))
    assert (red[mask][:, 1:] == 0).all() and (red[mask][:, 0] > 0).all()
    with pytest.raises(RenderError):
        shade(v, f, Camera(), color=(2.0, 0.0, 0.0))


def test_contact_sheet_tiles_and_labels():
    gray = np.full((20, 30), 100, np.uint8)
    rgb = np.zeros((25, 20, 3), np.uint8)
    sheet = contact_sheet([gray, rgb, gray > 50], cols=2, labels=["a", "b", "c"])
    gap, label = 4, 16
    cell_h, cell_w = 25 + label, 30
    assert sheet.shape == (2 * (cell_h + gap) + gap, 2 * (cell_w + gap) + gap, 3)
    assert (sheet[gap : gap + 20, gap : gap + 30] == 100).all()
    assert (sheet[gap : gap + 25, 2 * gap + 30 : 2 * gap + 50] == 0).all()
    strip = sheet[gap + cell_h - label : gap + cell_h, gap : gap + cell_w]
    assert (strip < 128).any()  # the label's text
    assert contact_sheet([gray], cols=3).shape == (20 + 2 * gap, 3 * (30 + gap) + gap, 3)
    with pytest.raises(RenderError):
        contact_sheet([gray], cols=1, labels=["a", "b"])
    with pytest.raises(RenderError):
        contact_sheet([np.zeros((4, 4), np.float32)], cols=1)


def test_front_sketch_is_the_front_render_remembered_by_content():
    """``front_sketch`` draws what ``render_sketch`` draws from the front; the same mesh again
    (another array of the same numbers) gets the same read-only image without a render, and a
    moved mesh, or other faces, gets its own."""
    from sketch2cloth.render import contours

    v, f = sphere(0.4, 3)
    first = front_sketch(v, f)
    np.testing.assert_array_equal(first, render_sketch(v, f, azimuth_camera(0.0)))
    assert not first.flags.writeable
    assert front_sketch(v.copy(), f.copy()) is first
    moved = v + np.array([0.2, 0.0, 0.0])
    shifted = front_sketch(moved, f)
    np.testing.assert_array_equal(shifted, render_sketch(moved, f, azimuth_camera(0.0)))
    assert not np.array_equal(shifted, first)
    fewer = front_sketch(v, f[: len(f) // 2])
    assert (fewer < 128).sum() != (first < 128).sum()
    # Only the last few meshes are kept: after as many others, the first is drawn again.
    for k in range(contours.FRONT_SKETCHES_KEPT):
        front_sketch(v * (0.9 - 0.1 * k), f)
    again = front_sketch(v, f)
    assert again is not first
    np.testing.assert_array_equal(again, first)
