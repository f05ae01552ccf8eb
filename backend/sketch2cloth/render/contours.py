"""Binarised contour sketches: silhouette plus depth discontinuities, as in the paper.

A contour runs between two 4-neighbouring pixels when one is covered and the other is not (the
silhouette, drawn as the ``outline``) or when both are covered but lie on different surfaces
(a depth discontinuity inside the silhouette, drawn as ``interior``): the neckline in front of the
inside of the back, a sleeve in front of the body, the front rim of a skirt's hem seen from above.

"Different surfaces" means: the depth jumps by more than a world-space threshold, and the jump is
not explained by the slope of the surface. Each pixel knows its face's plane, so the depth that
face would have at the neighbouring pixel is exact. The flatter of the two faces' planes is
extended across the pair: on one continuous surface, however steep (a sphere or a tube near its
rim), it predicts most of the jump, while across an occlusion it misses by about the whole gap.
Interior fragments of a few pixels (the specks small wrinkles leave) are dropped.

Strokes straddle the contour: ``ceil(w / 2)`` pixels on the near (covered, or nearer) side and
``floor(w / 2)`` on the far side, ``w`` = 2 px at 256 px and in proportion for other sizes.
"""

from __future__ import annotations

import hashlib
import math
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Integral, Real

import cv2
import numpy as np

from .camera import Camera, RenderError, azimuth_camera
from .raster import as_mesh_arrays, face_depth_planes, rasterize

DEFAULT_JUMP = 0.02
"""World-space depth jump (garment space spans [-1, 1]) below which no interior line is drawn."""

JUMP_FOOTPRINTS = 2.0
"""The threshold is at least this many pixel footprints at the nearer depth (scale-aware)."""

UNEXPLAINED = 0.5
"""An occlusion's jump is mostly unexplained by the flatter neighbour's plane: at least this
share of it."""


@dataclass
class ContourMaps:
    """The three channels of a training sketch, each (H, W) bool.

    outline: strokes along the silhouette's outer and inner (hole) boundaries.
    interior: strokes along depth discontinuities inside the silhouette, never on ``outline``.
    mask: the filled silhouette (pixels that see the mesh).
    """

    outline: np.ndarray
    interior: np.ndarray
    mask: np.ndarray

    def stack(self) -> np.ndarray:
        """The channels (outline, interior, mask) as one (3, H, W) bool array."""
        return np.stack([self.outline, self.interior, self.mask])


def stroke_width(image_size: tuple[int, int]) -> int:
    """Stroke width in pixels: 2 at 256 x 256, proportional to sqrt(W * H), at least 1."""
    width, height = image_size
    return max(1, round(2 * math.sqrt(width * height) / 256))


def contour_maps(
    depth: np.ndarray,
    face_id: np.ndarray,
    vertices: np.ndarray,
    faces: np.ndarray,
    camera: Camera,
    *,
    jump: float = DEFAULT_JUMP,
    width: int | None = None,
    min_fragment: int | None = None,
) -> ContourMaps:
    """Contour maps from the output of `rasterize`.

    Args:
        depth: (H, W) float depth map, ``inf`` as background.
        face_id: (H, W) int face-index map, -1 as background.
        vertices: (V, 3) float, the mesh that was rasterised.
        faces: (F, 3) int.
        camera: the camera it was rasterised with.
        jump: minimal world-space depth jump of an interior line; the threshold used is
            ``max(jump, 2 * pixel footprint at the nearer depth)``.
        width: stroke width in pixels (default `stroke_width` of the image size).
        min_fragment: interior strokes of fewer pixels than this (8-connected) are dropped:
            the specks that small wrinkles leave (default ``4 * width**2``, a stroke about four
            widths long; 0 keeps everything).

    Returns:
        `ContourMaps` with (H, W) bool channels.
    """
    width_px, height_px = camera.image_size
    depth = np.asarray(depth)
    face_id = np.asarray(face_id)
    if depth.shape != (height_px, width_px) or face_id.shape != depth.shape:
        raise RenderError(
            f"depth {depth.shape} and face_id {face_id.shape} must both be (H, W) = "
            f"{(height_px, width_px)} of the camera"
        )
    if isinstance(jump, bool) or not isinstance(jump, Real) or not 0 < jump < math.inf:
        raise RenderError(f"jump must be a positive number, got {jump!r}")
    w = stroke_width(camera.image_size) if width is None else width
    if isinstance(w, bool) or not isinstance(w, Integral) or w < 1:
        raise RenderError(f"width must be a positive integer, got {w!r}")
    min_px = 4 * w * w if min_fragment is None else min_fragment
    if isinstance(min_px, bool) or not isinstance(min_px, Integral) or min_px < 0:
        raise RenderError(f"min_fragment must be a non-negative integer, got {min_px!r}")
    w, min_px = int(w), int(min_px)
    vertices, faces = as_mesh_arrays(vertices, faces)
    if not np.issubdtype(face_id.dtype, np.integer) or face_id.max() >= len(faces):
        raise RenderError("face_id must hold integer indices into faces (or -1)")

    mask = face_id >= 0
    sil_near = np.zeros_like(mask)
    sil_far = np.zeros_like(mask)
    dep_near = np.zeros_like(mask)
    dep_far = np.zeros_like(mask)
    depth = np.where(mask, depth, 0).astype(np.float32, copy=False)
    for axis in (0, 1):
        p = (slice(None, -1), slice(None)) if axis == 0 else (slice(None), slice(None, -1))
        q = (slice(1, None), slice(None)) if axis == 0 else (slice(None), slice(1, None))
        # Silhouette: one side covered, the other not; the covered pixel is the near side.
        cut = mask[p] != mask[q]
        sil_near[p] |= cut & mask[p]
        sil_near[q] |= cut & mask[q]
        sil_far[p] |= cut & ~mask[p]
        sil_far[q] |= cut & ~mask[q]
        # Depth discontinuities between covered pixels.
        both = mask[p] & mask[q]
        rows, cols = np.nonzero(both & (np.abs(depth[p] - depth[q]) > jump))
        if not len(rows):
            continue
        rq, cq = (rows + 1, cols) if axis == 0 else (rows, cols + 1)
        edge = _occlusions(
            depth, face_id, (rows, cols), (rq, cq), vertices, faces, camera, jump
        )
        p_near = depth[rows, cols] < depth[rq, cq]
        near_r = np.where(p_near, rows, rq)[edge]
        near_c = np.where(p_near, cols, cq)[edge]
        far_r = np.where(p_near, rq, rows)[edge]
        far_c = np.where(p_near, cq, cols)[edge]
        dep_near[near_r, near_c] = True
        dep_far[far_r, far_c] = True

    outline = _strokes(sil_near, sil_far, w)
    interior = _drop_small(_strokes(dep_near, dep_far, w) & mask & ~outline, min_px)
    return ContourMaps(outline=outline, interior=interior, mask=mask)


def _occlusions(
    depth: np.ndarray,
    face_id: np.ndarray,
    p: tuple[np.ndarray, np.ndarray],
    q: tuple[np.ndarray, np.ndarray],
    vertices: np.ndarray,
    faces: np.ndarray,
    camera: Camera,
    jump: float,
) -> np.ndarray:
    """Which candidate pixel pairs (p, q), (N,) row and column arrays each, are occlusions.

    The flatter of the two faces' planes (smaller depth change per pixel) is extended to the
    other pixel. Across an occlusion it misses that pixel's depth by about the whole jump; on one
    continuous surface it explains most of the jump, even where the surface turns away from the
    camera (near a rim, where depth changes by several pixels' worth per pixel).

    Returns:
        (N,) bool: the jump and the miss exceed the threshold, and the miss is more than
        `UNEXPLAINED` of the jump.
    """
    dp, dq = depth[p], depth[q]
    threshold = np.maximum(jump, JUMP_FOOTPRINTS * camera.pixel_footprint(np.minimum(dp, dq)))
    fp, fq = face_id[p], face_id[q]
    used, inverse = np.unique(np.concatenate([fp, fq]), return_inverse=True)
    planes = face_depth_planes(vertices, faces[used], camera)
    plane_p, plane_q = planes[inverse[: len(fp)]], planes[inverse[len(fp) :]]
    p_flatter = _slope(plane_p, dp, camera) <= _slope(plane_q, dq, camera)
    miss = np.where(
        p_flatter, _plane_miss(plane_p, q, dq, camera), _plane_miss(plane_q, p, dp, camera)
    )
    jumps = np.abs(dp - dq)
    return (jumps > threshold) & (miss > np.maximum(threshold, UNEXPLAINED * jumps))


def _slope(planes: np.ndarray, depth: np.ndarray, camera: Camera) -> np.ndarray:
    """Depth change per pixel of the planes (N, 3) at pixels of the given depth, (N,)."""
    gradient = np.hypot(planes[:, 0], planes[:, 1])
    return gradient * depth.astype(np.float64) ** 2 if camera.is_perspective else gradient


def _plane_miss(
    planes: np.ndarray, pixel: tuple[np.ndarray, np.ndarray], depth: np.ndarray, camera: Camera
) -> np.ndarray:
    """|depth of the plane at the pixel centre - observed depth|, (N,); inf where undefined."""
    rows, cols = pixel
    value = planes[:, 0] * (cols + 0.5) + planes[:, 1] * (rows + 0.5) + planes[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        predicted = np.where(value > 0, 1.0 / value, np.inf) if camera.is_perspective else value
        miss = np.abs(predicted - depth)
    return np.where(np.isfinite(miss), miss, np.inf)


def _strokes(near: np.ndarray, far: np.ndarray, width: int) -> np.ndarray:
    """Strokes of ``width`` px over contours given by their near and far side pixels (H, W)."""
    strokes = _dilate(near, (width + 1) // 2 - 1)
    if width > 1:
        strokes = strokes | _dilate(far, width // 2 - 1)
    return strokes


def _drop_small(strokes: np.ndarray, min_pixels: int) -> np.ndarray:
    """Remove 8-connected components of fewer than ``min_pixels`` pixels from a (H, W) mask."""
    if min_pixels <= 1 or not strokes.any():
        return strokes
    count, labels, stats, _ = cv2.connectedComponentsWithStats(strokes.view(np.uint8), 8)
    keep = stats[:, cv2.CC_STAT_AREA] >= min_pixels
    keep[0] = False
    return keep[labels]


def _dilate(mask: np.ndarray, radius: int) -> np.ndarray:
    if radius <= 0 or not mask.any():
        return mask
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
    return cv2.dilate(mask.view(np.uint8), kernel).view(bool)


def sketch_image(maps: ContourMaps, interior: bool = True) -> np.ndarray:
    """The sketch as a (H, W) uint8 image: strokes 0 on white 255 (``interior=False``: outline)."""
    ink = maps.outline | maps.interior if interior else maps.outline
    return np.where(ink, 0, 255).astype(np.uint8)


def render_contours(
    vertices: np.ndarray, faces: np.ndarray, camera: Camera, **options
) -> ContourMaps:
    """Rasterise a mesh and extract its `ContourMaps`; ``options`` go to `contour_maps`."""
    depth, face_id = rasterize(vertices, faces, camera)
    return contour_maps(depth, face_id, vertices, faces, camera, **options)


def render_sketch(
    vertices: np.ndarray, faces: np.ndarray, camera: Camera, interior: bool = True, **options
) -> np.ndarray:
    """The (H, W) uint8 contour sketch (dark strokes on white) of a mesh seen by ``camera``."""
    return sketch_image(render_contours(vertices, faces, camera, **options), interior)


FRONT_SKETCHES_KEPT = 4
"""How many meshes' front sketches ``front_sketch`` remembers."""

_front_sketches: OrderedDict[bytes, np.ndarray] = OrderedDict()
_front_lock = threading.Lock()


def front_sketch(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``render_sketch(vertices, faces, azimuth_camera(0.0))``, remembered for the last
    ``FRONT_SKETCHES_KEPT`` meshes by their content (a hash of the arrays' bytes, about 1 ms
    where a render takes 30-40): making a garment draws one mesh's front sketch up to three
    times (the reading's misfit, the silhouette warp, the parts the warp must keep). The
    array is read-only; it is the same one for the same mesh."""
    v, f = as_mesh_arrays(vertices, faces)
    digest = hashlib.blake2b(digest_size=16)
    for array in (v, f):
        digest.update(repr(array.shape).encode())
        digest.update(np.ascontiguousarray(array).data)
    key = digest.digest()
    with _front_lock:
        image = _front_sketches.get(key)
        if image is not None:
            _front_sketches.move_to_end(key)
            return image
    image = render_sketch(v, f, azimuth_camera(0.0))
    image.setflags(write=False)
    with _front_lock:
        _front_sketches[key] = image
        while len(_front_sketches) > FRONT_SKETCHES_KEPT:
            _front_sketches.popitem(last=False)
    return image


def render_views(
    vertices: np.ndarray, faces: np.ndarray, cameras: Sequence[Camera], **options
) -> np.ndarray:
    """Contour maps of one mesh from several cameras of one image size, for the data set.

    Returns:
        (n, 3, H, W) bool: channels outline, interior, mask per camera.
    """
    if not len(cameras):
        raise RenderError("render_views needs at least one camera")
    sizes = {cam.image_size for cam in cameras}
    if len(sizes) != 1:
        raise RenderError(f"all cameras must share one image_size, got {sorted(sizes)}")
    vertices, faces = as_mesh_arrays(vertices, faces)
    width, height = cameras[0].image_size
    out = np.empty((len(cameras), 3, height, width), dtype=bool)
    for i, cam in enumerate(cameras):
        out[i] = render_contours(vertices, faces, cam, **options).stack()
    return out
