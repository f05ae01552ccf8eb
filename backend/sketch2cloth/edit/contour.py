"""A garment's contour as seen by a camera: the 3D surface points that draw it, and its ink.

Editing compares two pictures in one camera's image: the contour the current surface draws
and the strokes of the edited sketch. ``contour_samples`` finds the surface points behind the
first, with the renderer that made the training sketches (so Capture, the loss and the
training data agree on what "the contour" is):

- every stroke pixel of the rendered contour (silhouette and depth discontinuities) that lies
  on the near, covered side of its line is unprojected onto the face seen there;
- the mesh's boundary (hems, cuffs, necklines) is sampled along its edges and kept where it
  is visible and on a stroke: these points also carry the boundary's outward direction in the
  surface, so that an edit can lengthen or shorten the garment, not only widen it.

``sketch_ink`` reads the edited sketch's stroke pixels in the same image coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from sketch2cloth.geometry.topology import boundary_edge_frames
from sketch2cloth.render.camera import Camera, RenderError
from sketch2cloth.render.contours import ContourMaps, contour_maps, render_contours
from sketch2cloth.render.raster import as_mesh_arrays, rasterize
from sketch2cloth.sketch.preprocess import (
    MIN_INK_PIXELS,
    BlankSketchError,
    SketchError,
    ink_mask,
    load_image,
)

ASPECT_TOLERANCE = 0.02
"""A sketch whose aspect ratio differs from the camera's by more than this share is refused."""


class EditInputError(ValueError):
    """An edit that cannot be made from this input (the camera sees nothing, ...)."""


@dataclass(frozen=True)
class ContourSamples:
    """Surface points on a camera's contour.

    points: (N, 3) float64 points on the surface whose projection is a contour stroke.
    normals: (N, 3) float64 unit surface normals at them (either side of the sheet).
    tangents: (N, 3) float64 unit directions in the surface pointing out of the garment across
        its boundary, for the points on the boundary; zero rows for all others.
    """

    points: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray

    def __len__(self) -> int:
        return len(self.points)

    @property
    def on_boundary(self) -> np.ndarray:
        """(N,) bool: which points lie on the mesh's boundary."""
        return np.abs(self.tangents).sum(axis=1) > 0


def inside_lines(maps: ContourMaps) -> np.ndarray:
    """(H, W) bool: the stroke pixels of a contour sketch that lie inside its outline, off it
    by more than a pixel (the interior lines: a sleeve drawn over the body, a fold)."""
    near_outline = cv2.dilate(maps.outline.astype(np.uint8), np.ones((3, 3), np.uint8))
    return maps.interior & ~near_outline.astype(bool)


def lines_left_out(vertices: np.ndarray, faces: np.ndarray, camera: Camera, ink: np.ndarray,
                   reach_px: float) -> np.ndarray:
    """(H, W) bool: the lines a mesh draws inside its outline from ``camera`` that a redraw
    (``ink``, its (H, W) bool strokes) leaves out: those further than ``reach_px`` from every
    stroke. A person who redraws a captured view's outline leaves the sleeve drawn over the
    body out; the edit then keeps it where it was (``EditSettings.keep_inside``)."""
    inside = inside_lines(render_contours(vertices, faces, camera))
    if not ink.any():
        return inside
    away = cv2.distanceTransform((~ink).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return inside & (away > reach_px)


def unproject(camera: Camera, pixels: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """World points seen at pixel coordinates and depths (the inverse of ``Camera.project``).

    Args:
        camera: the camera.
        pixels: (N, 2) float pixel coordinates (x right, y down, centres at i + 0.5).
        depth: (N,) float distances along the viewing direction.

    Returns:
        (N, 3) float64 world points.
    """
    s = camera.pixel_scale()
    x = (pixels[:, 0] - camera.width / 2) / s
    y = (camera.height / 2 - pixels[:, 1]) / s
    if camera.is_perspective:
        x, y = x * depth, y * depth
    cam = np.stack([x, y, depth], axis=1)
    return np.asarray(camera.position) + cam @ camera.basis()


def _face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.maximum(length, 1e-20)


def _boundary_samples(vertices: np.ndarray, faces: np.ndarray, per_edge: int = 2
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Points along the boundary edges, their face's normal and the outward tangent.

    Returns:
        points (M, 3), normals (M, 3), tangents (M, 3), all float64.
    """
    a, b, normals, out = boundary_edge_frames(vertices, faces)
    if not len(a):
        return a, a, a
    t = (np.arange(per_edge) + 0.5) / per_edge
    points = a[:, None] + t[None, :, None] * (b - a)[:, None]
    rep = np.repeat
    return (points.reshape(-1, 3), rep(normals, per_edge, axis=0), rep(out, per_edge, axis=0))


def contour_samples(vertices: np.ndarray, faces: np.ndarray, camera: Camera, *,
                    max_points: int = 3000, seed: int = 0) -> ContourSamples:
    """The surface points that draw a mesh's contour sketch from ``camera``.

    Args:
        vertices: (V, 3) float mesh vertices; faces: (F, 3) int.
        camera: the camera of the sketch.
        max_points: at most this many points (a random subset beyond it, fixed by ``seed``).

    Returns:
        `ContourSamples`.

    Raises:
        EditInputError: the camera sees none of the mesh.
    """
    vertices, faces = as_mesh_arrays(vertices, faces)
    depth, face_id = rasterize(vertices, faces, camera)
    maps = contour_maps(depth, face_id, vertices, faces, camera)
    strokes = (maps.outline | maps.interior) & maps.mask
    if not strokes.any():
        raise EditInputError("the camera sees none of the garment: point it at the garment "
                             "(garment space is about [-0.8, 0.8]^3)")
    rows, cols = np.nonzero(strokes)
    fid = face_id[rows, cols]
    pixels = np.stack([cols + 0.5, rows + 0.5], axis=1)
    points = [unproject(camera, pixels, depth[rows, cols].astype(np.float64))]
    normals = [_face_normals(vertices, faces[fid])]
    tangents = [np.zeros_like(points[0])]

    b_points, b_normals, b_out = _boundary_samples(vertices, faces)
    if len(b_points):
        px, d = camera.project(b_points)
        ok = np.isfinite(px).all(axis=1)
        col = np.floor(np.where(ok, px[:, 0], -1)).astype(np.int64)
        row = np.floor(np.where(ok, px[:, 1], -1)).astype(np.int64)
        ok &= (col >= 0) & (col < camera.width) & (row >= 0) & (row < camera.height)
        near_ink = cv2.dilate(strokes.astype(np.uint8),
                              np.ones((3, 3), np.uint8)).astype(bool)
        tol = np.maximum(0.01, 3 * np.broadcast_to(camera.pixel_footprint(d), d.shape))
        idx = np.nonzero(ok)[0]
        seen = depth[row[idx], col[idx]]
        keep = idx[(d[idx] <= seen + tol[idx]) & near_ink[row[idx], col[idx]]]
        points.append(b_points[keep])
        normals.append(b_normals[keep])
        tangents.append(b_out[keep])

    samples = ContourSamples(np.concatenate(points), np.concatenate(normals),
                             np.concatenate(tangents))
    if len(samples) > max_points:
        pick = np.sort(np.random.default_rng(seed).choice(len(samples), max_points,
                                                          replace=False))
        samples = ContourSamples(samples.points[pick], samples.normals[pick],
                                 samples.tangents[pick])
    return samples


def sketch_ink(sketch, camera: Camera) -> np.ndarray:
    """The stroke pixels of an edited sketch, in the camera's pixel coordinates.

    Args:
        sketch: the sketch as ``load_image`` takes it (bytes, path, PIL image, array): dark
            strokes on a light background, of the camera's image size or any size of the same
            aspect (it is resized to the camera's).
        camera: the camera the sketch was drawn in.

    Returns:
        (M, 2) float64 pixel centres (x, y) of the ink.

    Raises:
        SketchError: not an image, or an aspect that does not match the camera's.
        BlankSketchError: no strokes.
    """
    gray = load_image(sketch)
    ink = ink_mask(gray)
    if int(ink.sum()) < MIN_INK_PIXELS:
        raise BlankSketchError(f"the edited sketch has {int(ink.sum())} ink pixels, fewer than "
                               f"{MIN_INK_PIXELS}: draw the garment's contour")
    h, w = gray.shape
    if abs((w / h) / (camera.width / camera.height) - 1) > ASPECT_TOLERANCE:
        raise SketchError(f"the sketch is {w}x{h} but the camera's image is {camera.width}x"
                          f"{camera.height}: an edited sketch must have the camera's aspect")
    if (w, h) != camera.image_size:
        ink = ink_mask(cv2.resize(gray, camera.image_size, interpolation=cv2.INTER_AREA))
    rows, cols = np.nonzero(ink)
    return np.stack([cols + 0.5, rows + 0.5], axis=1).astype(np.float64)


def placed_view(sketch, camera: Camera, height_px: float, middle_px: tuple[float, float]
                ) -> np.ndarray:
    """A view drawn at any size and place, put where a garment lies in the camera's image.

    A person who draws a second view of a garment on a fresh page (a side view beside the
    front) draws it at their own size and place; the edit needs it in the camera's frame.
    The drawing's ink is scaled, aspect kept, so its box is ``height_px`` tall, and moved so
    the box's middle lands on ``middle_px``: the height a second view shares with the first
    (a front and a side view show the same height) fixes its scale.

    Args:
        sketch: the drawing as ``load_image`` takes it, of any size.
        camera: the camera of the view; the result has its image size.
        height_px: the height the ink's box should have, in the camera's pixels (> 0).
        middle_px: (x, y) pixel where the ink box's middle should land.

    Returns:
        (H, W) uint8 image of the camera's size: the placed ink dark on white (ink the camera's
        frame cuts off is dropped).

    Raises:
        SketchError: not an image, or a height that is not a positive number.
        BlankSketchError: no strokes.
    """
    if not np.isfinite(height_px) or height_px <= 0:
        raise SketchError(f"the view's height must be a positive number of pixels, "
                          f"got {height_px!r}")
    ink = ink_mask(load_image(sketch))
    if int(ink.sum()) < MIN_INK_PIXELS:
        raise BlankSketchError(f"the view has {int(ink.sum())} ink pixels, fewer than "
                               f"{MIN_INK_PIXELS}: draw the garment's outline")
    rows, cols = np.nonzero(ink)
    crop = ink[rows.min():rows.max() + 1, cols.min():cols.max() + 1].astype(np.float32)
    scale = float(height_px) / crop.shape[0]
    size = (max(1, round(crop.shape[1] * scale)), max(1, round(crop.shape[0] * scale)))
    resized = cv2.resize(crop, size, interpolation=cv2.INTER_AREA if scale < 1
                         else cv2.INTER_LINEAR) > 0.25
    width, height = camera.image_size
    x0 = round(middle_px[0] - size[0] / 2)
    y0 = round(middle_px[1] - size[1] / 2)
    out = np.full((height, width), 255, np.uint8)
    ys, xs = max(0, y0), max(0, x0)
    ye, xe = min(height, y0 + size[1]), min(width, x0 + size[0])
    if ye > ys and xe > xs:
        window = resized[ys - y0:ye - y0, xs - x0:xe - x0]
        out[ys:ye, xs:xe][window] = 0
    return out


def image_chamfer(a: np.ndarray, b: np.ndarray) -> float:
    """2D chamfer between two sketches of one size: mean distance in pixels, both ways, summed.

    For each ink pixel of ``a`` the distance to the nearest ink pixel of ``b`` (an exact
    Euclidean distance transform), averaged, plus the same from ``b`` to ``a``.

    Args:
        a, b: (H, W) uint8 sketches (dark strokes on white) or (H, W) bool ink masks.

    Returns:
        the chamfer distance in pixels (0 for identical ink).

    Raises:
        RenderError: the images differ in size or one has no ink.
    """
    ink_a, ink_b = (x if x.dtype == bool else x < 128 for x in (np.asarray(a), np.asarray(b)))
    if ink_a.shape != ink_b.shape or ink_a.ndim != 2:
        raise RenderError(f"sketches must be two (H, W) images of one size, got "
                          f"{ink_a.shape} and {ink_b.shape}")
    if not ink_a.any() or not ink_b.any():
        raise RenderError("both sketches need ink for a chamfer distance")

    def mean_to(src: np.ndarray, dst: np.ndarray) -> float:
        field = cv2.distanceTransform((~dst).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        return float(field[src].mean())

    return mean_to(ink_a, ink_b) + mean_to(ink_b, ink_a)

