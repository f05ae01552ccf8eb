"""Vectorised z-buffer rasteriser: triangle mesh + camera -> depth and face-id maps.

Pure numpy. Triangles are clipped against a near plane in camera space, projected, and scan
converted line by line (pixel rows, or columns for triangles taller than wide): every (triangle,
line) pair becomes a span of covered pixel centres, the spans are expanded into samples, and the
nearest sample of each pixel wins through ``np.minimum.at`` over uint64 keys that pack the
float32 depth above the face index. Coverage is sampled at pixel centres with inclusive edges
(widened by 1e-7 px), an edge shared by two triangles is evaluated with the same arithmetic from
both sides, so meshes render without cracks. Depth is interpolated in screen space
as depth (orthographic) or 1/depth (perspective), which is exact for planar triangles.
Work is split into chunks of bounded size, so a triangle of any size (a quad covering a 4096^2
image) is rasterised in bounded memory.
"""

from __future__ import annotations

import numpy as np

from .camera import Camera, RenderError

NEAR = 1e-3
"""Near clipping distance in world units: surfaces closer to the camera plane are cut away."""

_BLOCK = 4096
"""Triangles scan converted at once."""

_CHUNK = 4096
"""Lines or samples processed at once (plus at most one triangle's or one line's worth).

Small working sets keep every temporary array in cache and in the allocator's heap; large
ones make page faults the main cost."""

_EMPTY_KEY = np.uint64(0x7F800000FFFFFFFF)
"""Key of an empty pixel: the bits of float32 +inf above those of int32 -1, so that decoding it
gives the background values; every sample's key is smaller (finite depth)."""


def as_mesh_arrays(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate a triangle mesh and return (vertices (V, 3) float64, faces (F, 3) int64).

    Raises `RenderError` for wrong shapes or dtypes, non-finite vertices or face indices outside
    ``[0, V)``.
    """
    v = np.asarray(vertices)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3:
        raise RenderError(f"vertices must have shape (V, 3), got {v.shape}")
    if not np.issubdtype(v.dtype, np.floating) and not np.issubdtype(v.dtype, np.integer):
        raise RenderError(f"vertices must be real numbers, got dtype {v.dtype}")
    v = v.astype(np.float64, copy=False)
    if not np.isfinite(v).all():
        raise RenderError("vertices must be finite")
    if f.size == 0:
        f = f.reshape(0, 3)
    if f.ndim != 2 or f.shape[1] != 3:
        raise RenderError(f"faces must have shape (F, 3), got {f.shape}")
    if f.size and not np.issubdtype(f.dtype, np.integer):
        raise RenderError(f"faces must be integer vertex indices, got dtype {f.dtype}")
    f = f.astype(np.int64, copy=False)
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise RenderError(f"face indices must lie in [0, {len(v)}), got [{f.min()}, {f.max()}]")
    return v, f


def rasterize(
    vertices: np.ndarray, faces: np.ndarray, camera: Camera
) -> tuple[np.ndarray, np.ndarray]:
    """Render the depth and face-index maps of a triangle mesh (both sides of every face).

    Args:
        vertices: (V, 3) float world coordinates.
        faces: (F, 3) int vertex indices.
        camera: the `Camera`; the maps have its ``image_size`` (W, H).

    Returns:
        depth: (H, W) float32 distance along the viewing direction of the nearest surface at each
            pixel centre, ``np.inf`` where nothing is hit.
        face_id: (H, W) int32 index into ``faces`` of that surface, -1 where nothing is hit.
    """
    verts, tris = as_mesh_arrays(vertices, faces)
    if not isinstance(camera, Camera):
        raise RenderError(f"camera must be a Camera, got {type(camera).__name__}")
    width, height = camera.image_size
    keys = np.full(width * height, _EMPTY_KEY, dtype=np.uint64)
    if len(tris):
        corners = np.take(camera.to_camera_space(verts).T, tris.T, axis=1)
        corners, face_index = clip_near(corners)
        _scan_convert(corners, face_index, camera, keys)
    depth = (keys >> np.uint64(32)).astype(np.uint32).view(np.float32)
    face_id = keys.astype(np.uint32).view(np.int32)
    return depth.reshape(height, width), face_id.reshape(height, width)


def face_depth_planes(vertices: np.ndarray, faces: np.ndarray, camera: Camera) -> np.ndarray:
    """Screen-space depth planes of mesh faces: q(x, y) = a x + b y + c at pixel (x, y).

    q is the depth for orthographic cameras and 1 / depth for perspective ones (both are affine
    in screen space over a planar triangle), so ``a x + b y + c`` evaluated at any pixel gives
    the depth (or inverse depth) at which that pixel's ray meets the face's plane.

    Args:
        vertices: (V, 3) float world coordinates.
        faces: (F, 3) int vertex indices.
        camera: the camera that defines the pixel coordinates.

    Returns:
        (F, 3) float64 coefficients (a, b, c); non-finite for faces whose plane contains the
        viewing direction (seen exactly edge-on).
    """
    verts, tris = as_mesh_arrays(vertices, faces)
    corners = np.take(camera.to_camera_space(verts).T, tris.T, axis=1)
    return np.stack(_planes(corners, camera), axis=1)


def clip_near(corners: np.ndarray, near: float = NEAR) -> tuple[np.ndarray, np.ndarray]:
    """Clip triangles to the half-space depth >= near, in camera coordinates.

    Args:
        corners: (3, 3, F) float64 triangle corners in camera coordinates, indexed
            [component (right, up, depth), corner, triangle].
        near: clipping depth.

    Returns:
        corners: (3, 3, T) float64 corners of the clipped triangles (a triangle with one corner
            in front stays one triangle, one with two corners in front becomes a quad = two).
        face_index: (T,) int64 index of the input triangle each output triangle comes from.
    """
    inside = corners[2] >= near
    n_in = inside.sum(axis=0)
    whole = n_in == 3
    if whole.all():
        return corners, np.arange(corners.shape[2])
    keep = [corners[:, :, whole]]
    index = [np.flatnonzero(whole)]
    for count in (1, 2):
        sel = np.flatnonzero(n_in == count)
        if not len(sel):
            continue
        # Roll each triangle (keeping its orientation) so that corner 0 is the odd one out:
        # the only corner in front (count 1) or the only one behind (count 2).
        odd = np.argmax(inside[:, sel] if count == 1 else ~inside[:, sel], axis=0)
        order = (odd + np.arange(3)[:, None]) % 3
        a, b, c = (corners[:, order[i], sel] for i in range(3))
        if count == 1:
            keep.append(np.stack([a, _cut(a, b, near), _cut(a, c, near)], axis=1))
            index.append(sel)
        else:
            ba, ca = _cut(b, a, near), _cut(c, a, near)
            keep += [np.stack([b, c, ca], axis=1), np.stack([b, ca, ba], axis=1)]
            index += [sel, sel]
    return np.concatenate(keep, axis=2), np.concatenate(index)


def _cut(inner: np.ndarray, outer: np.ndarray, near: float) -> np.ndarray:
    """Points at depth ``near`` on segments inner -> outer, (3, N) each, inner in front.

    Always interpolating from the corner in front makes an edge shared by two triangles clip
    to the same point in both.
    """
    t = (inner[2] - near) / (inner[2] - outer[2])
    out = inner + (outer - inner) * t
    out[2] = near
    return out


def _planes(corners: np.ndarray, camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients (a, b, c), (T,) each, of the screen-space planes of (3, 3, T) corners."""
    (ax, bx, cx), (ay, by, cy), (ad, bd, cd) = corners
    ux, uy, ud = bx - ax, by - ay, bd - ad
    vx, vy, vd = cx - ax, cy - ay, cd - ad
    nx, ny, nd = uy * vd - ud * vy, ud * vx - ux * vd, ux * vy - uy * vx
    k = nx * ax + ny * ay + nd * ad
    s = camera.pixel_scale()
    half_w, half_h = camera.width / 2, camera.height / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        if camera.is_perspective:
            inv = 1.0 / (s * k)
            return nx * inv, -ny * inv, (nd * s - nx * half_w + ny * half_h) * inv
        inv = 1.0 / (s * nd)
        return -nx * inv, ny * inv, (k * s + nx * half_w - ny * half_h) * inv


def _ragged_chunks(counts: np.ndarray) -> list[tuple[int, int]]:
    """Split items with these counts into consecutive ranges [a, b) of total count about _CHUNK.

    A range holds at most _CHUNK plus one item's count.
    """
    ends = np.cumsum(counts)
    total = int(ends[-1]) if len(ends) else 0
    if total == 0:
        return []
    cuts = np.searchsorted(ends, np.arange(_CHUNK, total, _CHUNK), side="right")
    bounds = np.unique(np.concatenate([[0], cuts, [len(counts)]]))
    return [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def _expand(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ragged expansion: (item index, rank within item) for every one of sum(counts) slots."""
    item = np.repeat(np.arange(len(counts)), counts)
    starts = np.cumsum(counts) - counts
    return item, np.arange(len(item)) - starts[item]


def _sort3(us: list[np.ndarray], vs: list[np.ndarray]) -> None:
    """Sort three corners (u, v arrays of (T,) each) by v in place, with a sorting network."""
    for i, j in ((0, 1), (1, 2), (0, 1)):
        swap = vs[i] > vs[j]
        us[i], us[j] = np.where(swap, us[j], us[i]), np.where(swap, us[i], us[j])
        vs[i], vs[j] = np.where(swap, vs[j], vs[i]), np.where(swap, vs[i], vs[j])


def _slope(ua: np.ndarray, va: np.ndarray, ub: np.ndarray, vb: np.ndarray) -> np.ndarray:
    """du/dv of the edges a -> b, 0 where v does not change."""
    dv = vb - va
    return np.divide(ub - ua, dv, out=np.zeros_like(dv), where=dv != 0)


def _scan_convert(corners: np.ndarray, face_index: np.ndarray, camera: Camera, keys: np.ndarray):
    """Rasterise (3, 3, T) camera-space corners into the flat (H * W,) uint64 key buffer.

    Each triangle is scanned along its bounding box's shorter side: a tall, thin triangle
    becomes a few long column spans rather than many one-pixel row spans.
    """
    width, height = camera.image_size
    for start in range(0, corners.shape[2], _BLOCK):
        block = corners[:, :, start : start + _BLOCK]
        index = face_index[start : start + _BLOCK]
        qa, qb, qc = _planes(block, camera)
        depth = block[2]
        q = 1.0 / depth if camera.is_perspective else depth
        scale = camera.pixel_scale() / depth if camera.is_perspective else camera.pixel_scale()
        x = width / 2 + block[0] * scale
        y = height / 2 - block[1] * scale
        area2 = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0])
        with np.errstate(invalid="ignore"):
            drawable = (area2 != 0) & np.isfinite(qa + qb + qc)
        tall = np.ptp(y, axis=0) > np.ptp(x, axis=0)
        attrs = np.stack([qa, qb, qc, q.min(axis=0), q.max(axis=0), index])
        for lines_are_columns in (False, True):
            sel = np.flatnonzero(drawable & (tall == lines_are_columns))
            if not len(sel):
                continue
            if lines_are_columns:  # lines along x, spans down y: swap the roles of x and y
                qa_, qb_ = attrs[1, sel], attrs[0, sel]
                geometry = (y[:, sel], x[:, sel], width, height, 1, width)
            else:
                qa_, qb_ = attrs[0, sel], attrs[1, sel]
                geometry = (x[:, sel], y[:, sel], height, width, width, 1)
            _scan_lines(*geometry, qa_, qb_, *attrs[2:, sel], camera.is_perspective, keys)


_EDGE_EPS = 1e-7
"""Spans reach this far (in pixels) beyond the computed edges, so that a pixel centre lying on
an edge shared by two triangles is covered by at least one of them whatever the rounding."""


def _scan_lines(
    u: np.ndarray,
    v: np.ndarray,
    n_lines: int,
    n_span: int,
    line_stride: int,
    span_stride: int,
    qa: np.ndarray,
    qb: np.ndarray,
    qc: np.ndarray,
    q_lo: np.ndarray,
    q_hi: np.ndarray,
    face_index: np.ndarray,
    perspective: bool,
    keys: np.ndarray,
) -> None:
    """Scan convert triangles line by line into the key buffer.

    Args:
        u, v: (3, T) corner coordinates along the spans and across the lines, in pixels.
        n_lines, n_span: number of lines and the length of a line in the image.
        line_stride, span_stride: buffer index steps between lines and along a span.
        qa, qb, qc: (T,) depth planes q = qa u + qb v + qc (q is depth or 1 / depth).
        q_lo, q_hi: (T,) range of q over each triangle.
        face_index: (T,) float64 face index of each triangle.
        perspective: whether q is 1 / depth.
        keys: (H * W,) uint64 key buffer, updated in place.
    """
    us, vs = list(u), list(v)
    _sort3(us, vs)
    (u0, u1, u2), (v0, v1, v2) = us, vs
    line_lo = np.maximum(np.ceil(v0 - 0.5), 0)
    n_lines_t = np.minimum(np.floor(v2 - 0.5), n_lines - 1) - line_lo + 1
    live = np.flatnonzero(n_lines_t > 0)
    if not len(live):
        return
    n_lines_t = n_lines_t[live].astype(np.int64)
    # Per-triangle attributes, gathered once per line. Edges are (upper u, upper v, slope) with
    # "upper" the corner of smaller v, so a shared edge gives the same u in both triangles.
    attrs = np.stack(
        [
            u0, v0, _slope(u0, v0, u2, v2),  # long edge first -> last corner
            u1, v1, _slope(u0, v0, u1, v1),  # middle corner, edge first -> middle
            _slope(u1, v1, u2, v2),  # edge middle -> last
            qa, qb, qc, q_lo, q_hi, line_lo, face_index,
        ]
    )
    for a, b in _ragged_chunks(n_lines_t):
        tri, rank = _expand(n_lines_t[a:b])
        ut, vt, s_long, um, vm, s_first, s_last, qa_, qb_, qc_, lo, hi, l0, fid = np.take(
            attrs, live[a:b][tri], axis=1
        )
        line = l0 + rank
        vc = line + 0.5
        u_long = ut + (vc - vt) * s_long
        u_short = np.where(vc < vm, ut + (vc - vt) * s_first, um + (vc - vm) * s_last)
        span_lo = np.maximum(np.ceil(np.minimum(u_long, u_short) - 0.5 - _EDGE_EPS), 0)
        span_hi = np.minimum(np.floor(np.maximum(u_long, u_short) - 0.5 + _EDGE_EPS), n_span - 1)
        n_px = np.maximum(span_hi - span_lo + 1, 0).astype(np.int64)
        # The span's first depth value is clamped to the triangle's own range: this guards
        # against the ill-conditioned planes of nearly edge-on triangles, whose spans are
        # a pixel or so long (a long span lies along the sliver, where the plane is flat).
        q_first = np.clip(qa_ * (span_lo + 0.5) + qb_ * vc + qc_, lo, hi)
        base = (line * line_stride + span_lo * span_stride).astype(np.int64)
        fid = fid.astype(np.uint64)
        for c, d in _ragged_chunks(n_px):
            span, offset = _expand(n_px[c:d])
            span += c
            qs = q_first[span] + qa_[span] * offset
            depth = (1.0 / qs if perspective else qs).astype(np.float32)
            key = (depth.view(np.uint32).astype(np.uint64) << np.uint64(32)) | fid[span]
            np.minimum.at(keys, base[span] + offset * span_stride, key)
