"""Training-time augmentation: rendered contour maps -> sketches that look drawn by people.

The renderer's contours are exact: a clean 2 px silhouette plus interior depth-discontinuity
lines. People's quick doodles (Quick, Draw!) are outlines only, with a few straight strokes,
open ends, overshoot at corners, wobble and proportions that are off. Every training sample is
drawn from one of two regimes:

- *clean render*: the renderer's lines (interior lines sometimes dropped), cut by a few gaps,
  warped by a small random affine map and a smooth elastic field, and redrawn at a random width;
  all in raster, through the lines' signed distance field.
- *doodle redraw*: the silhouette (and sometimes the interior lines) vectorised, warped, simplified
  with Ramer-Douglas-Peucker at a random tolerance, split into a few strokes with jittered
  vertices, gently bent, overshot or cut short at their ends, some dropped, and drawn with
  cv2.polylines.

The trainer passes the result through ``preprocess.normalize_sketch`` like any sketch.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from sketch2cloth.sketch.preprocess import BlankSketchError, SketchError

_SHIFT = 4  # cv2.polylines sub-pixel bits
_FACTOR = float(1 << _SHIFT)


@dataclass(frozen=True)
class AugmentConfig:
    """Parameters of ``augment_sketch``. Lengths are pixels of a 256 x 256 canvas.

    Attributes:
        stroke_width: smallest and largest stroke width, drawn uniformly (integers).
        p_antialias: probability that strokes are anti-aliased rather than hard-edged.
        aspect: the drawing's width / height changes by a factor in [1/(1+a), 1+a] (log-uniform).
        rotation_deg: rotation, uniform in [-r, r] degrees.
        scale: uniform scale factor range (the result is then kept on the canvas).
        shift: shift, uniform in [-s, s] pixels in x and y (then kept on the canvas).
        keep_margin: the drawing is moved and if need be shrunk to stay this far from the edge.
        p_interior_clean: probability that the clean regime keeps the interior lines.
        clean_wobble: amplitude (standard deviation) of the clean regime's elastic field.
        clean_gaps: largest number of gaps cut into the clean regime's lines.
        gap_length: smallest and largest gap length.
        p_interior_doodle: probability that the doodle regime redraws the interior lines.
        rdp_tolerance: Ramer-Douglas-Peucker tolerance range (log-uniform); Quick, Draw! data is
            simplified at 2 px, and people's own strokes are cruder still.
        strokes_per_loop: smallest and largest number of strokes a closed outline is split into.
        p_drop_stroke: probability that one random stroke of a split outline is left out...
        max_drop_fraction: ...if it is at most this fraction of the outline's length.
        vertex_jitter: largest standard deviation of the Gaussian jitter of stroke vertices.
        proportion_warp: amplitude of the large-scale smooth warp (proportions off).
        doodle_wobble: amplitude of the smooth bend along strokes.
        end_offset: range of the extension of each stroke end along its direction; negative
            values cut the stroke short (an open corner), positive ones overshoot it.
        min_part_area: silhouette parts and holes with a smaller area are usually not drawn (the
            threshold is drawn uniformly up to this value).
        min_interior_length: interior lines shorter than this are not redrawn.
        p_folds: probability that a sketch gets drape folds, strokes a real draped garment's
            render shows and the procedural garments' do not (``fold_lines``). The clean
            regime draws them; the doodle regime adds them to the interior lines, which it
            redraws only now and then (``p_interior_doodle``).
        folds: smallest and largest number of fold strokes.
        fold_length: shortest and longest fold, as fractions of the silhouette's height (side
            wrinkles: of its width, a quarter as long).
        fold_kinds: relative frequencies of the four kinds of fold: rising from the lower edge,
            hanging from the upper edge, floating inside, and short wrinkles running in from
            the sides.
    """

    stroke_width: tuple[int, int] = (1, 6)
    p_antialias: float = 0.5
    aspect: float = 0.2
    rotation_deg: float = 8.0
    scale: tuple[float, float] = (0.75, 1.05)
    shift: float = 20.0
    keep_margin: float = 4.0
    p_interior_clean: float = 0.5
    clean_wobble: float = 1.5
    clean_gaps: int = 4
    gap_length: tuple[float, float] = (3.0, 14.0)
    p_interior_doodle: float = 0.3
    rdp_tolerance: tuple[float, float] = (1.5, 9.0)
    strokes_per_loop: tuple[int, int] = (1, 5)
    p_drop_stroke: float = 0.3
    max_drop_fraction: float = 0.3
    vertex_jitter: float = 2.0
    proportion_warp: float = 12.0
    doodle_wobble: float = 1.2
    end_offset: tuple[float, float] = (-14.0, 8.0)
    min_part_area: float = 400.0
    min_interior_length: float = 12.0
    p_folds: float = 0.5
    folds: tuple[int, int] = (1, 9)
    fold_length: tuple[float, float] = (0.08, 0.8)
    fold_kinds: tuple[float, float, float, float] = (0.55, 0.15, 0.15, 0.15)

    def __post_init__(self) -> None:
        ranges = {"stroke_width": self.stroke_width, "scale": self.scale,
                  "gap_length": self.gap_length, "rdp_tolerance": self.rdp_tolerance,
                  "strokes_per_loop": self.strokes_per_loop, "end_offset": self.end_offset,
                  "folds": self.folds, "fold_length": self.fold_length}
        for name, (low, high) in ranges.items():
            if not low <= high:
                raise SketchError(f"AugmentConfig.{name} must be (low, high) with low <= high, "
                                  f"got {(low, high)}")
        for name in ("p_antialias", "p_interior_clean", "p_interior_doodle", "p_drop_stroke",
                     "max_drop_fraction", "p_folds"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise SketchError(f"AugmentConfig.{name} must be in [0, 1]")
        if len(self.fold_kinds) != 4 or min(self.fold_kinds) < 0 or sum(self.fold_kinds) <= 0:
            raise SketchError("AugmentConfig.fold_kinds must be four frequencies >= 0, not all 0")
        if (self.stroke_width[0] < 1 or self.scale[0] <= 0.0 or self.rdp_tolerance[0] <= 0.0
                or self.strokes_per_loop[0] < 1 or self.aspect < 0.0 or self.clean_gaps < 0):
            raise SketchError("AugmentConfig: stroke_width, strokes_per_loop >= 1; scale, "
                              "rdp_tolerance > 0; aspect, clean_gaps >= 0")


class _SmoothField:
    """A random smooth 2D displacement field: a sum of separable cosine modes.

    d(x, y) = sum_k c_k cos(2 pi fx_k x / n + px_k) cos(2 pi fy_k y / n + py_k), c_k in R^2, with
    frequencies fx_k, fy_k drawn from ``frequency`` (cycles per n pixels); its standard
    deviation per axis is about ``amplitude`` pixels.
    """

    def __init__(self, rng: np.random.Generator, n: int, frequency: tuple[float, float],
                 amplitude: float, modes: int = 6) -> None:
        self.fx = rng.uniform(*frequency, modes) * (2.0 * np.pi / n)
        self.fy = rng.uniform(*frequency, modes) * (2.0 * np.pi / n)
        self.px = rng.uniform(0.0, 2.0 * np.pi, modes)
        self.py = rng.uniform(0.0, 2.0 * np.pi, modes)
        self.coef = rng.normal(0.0, 2.0 * amplitude / np.sqrt(modes), (modes, 2))

    def at(self, points: np.ndarray) -> np.ndarray:
        """(N, 2) float64 displacement at (N, 2) x, y points."""
        u = np.cos(points[:, :1] * self.fx + self.px)
        v = np.cos(points[:, 1:] * self.fy + self.py)
        return (u * v) @ self.coef


def _random_affine(rng: np.random.Generator, config: AugmentConfig, box: np.ndarray,
                   shape: tuple[int, int]) -> np.ndarray:
    """A random (2, 3) forward affine map (aspect, rotation, scale, shift) about the box centre.

    ``box`` is (2, 2) [[x0, y0], [x1, y1]] of the content; the map keeps it on the canvas of
    ``shape`` (H, W), ``config.keep_margin`` from the edge, shrinking it if need be.
    """
    height, width = shape
    log_aspect = rng.uniform(-1.0, 1.0) * np.log1p(config.aspect)
    angle = np.deg2rad(rng.uniform(-config.rotation_deg, config.rotation_deg))
    scale = rng.uniform(*config.scale)
    cos, sin = np.cos(angle), np.sin(angle)
    linear = scale * np.array([[cos, -sin], [sin, cos]]) @ np.diag(
        [np.exp(log_aspect / 2.0), np.exp(-log_aspect / 2.0)])
    centre = box.mean(0)
    corners = np.array([[box[0, 0], box[0, 1]], [box[1, 0], box[0, 1]],
                        [box[0, 0], box[1, 1]], [box[1, 0], box[1, 1]]]) - centre
    half = np.abs(corners @ linear.T).max(0)
    room = np.array([width, height]) / 2.0 - config.keep_margin
    linear *= min(1.0, float((room / np.maximum(half, 1e-6)).min()))
    half = np.abs(corners @ linear.T).max(0)
    target = np.array([width, height]) / 2.0 - 0.5 + rng.uniform(-config.shift, config.shift, 2)
    low = half + config.keep_margin - 0.5
    high = np.array([width, height]) - 0.5 - config.keep_margin - half
    target = np.clip(target, low, np.maximum(low, high))
    return np.hstack([linear, (target - linear @ centre)[:, None]])


def _stroke_width(rng: np.random.Generator, config: AugmentConfig) -> int:
    return int(rng.integers(config.stroke_width[0], config.stroke_width[1] + 1))


def _warp_maps(inverse: np.ndarray, field: _SmoothField, height: int, width: int,
               step: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """cv2.remap maps of ``p -> inverse @ p + field(p)``: (H, W) float32 source x and y.

    The maps are evaluated exactly on a grid every ``step`` pixels and bilinearly upsampled by
    cv2.resize (exact for the affine part; the field is smooth at that scale). Grid point j sits
    at step * j - 0.5, so that cv2.resize's pixel-centre convention puts output pixel x + step/2
    of the upsampled map at x.
    """
    rows, cols = int(np.ceil((height - 0.5) / step)) + 1, int(np.ceil((width - 0.5) / step)) + 1
    gx, gy = np.meshgrid(step * np.arange(cols) - 0.5, step * np.arange(rows) - 0.5)
    points = np.stack([gx.ravel(), gy.ravel()], 1)
    source = (points @ inverse[:, :2].T + inverse[:, 2] + field.at(points)).astype(np.float32)
    offset = step // 2
    return tuple(
        cv2.resize(source[:, axis].reshape(rows, cols), (cols * step, rows * step),
                   interpolation=cv2.INTER_LINEAR)[offset:offset + height, offset:offset + width]
        for axis in (0, 1))


def _clean_render(outline: np.ndarray, interior: np.ndarray, rng: np.random.Generator,
                  config: AugmentConfig) -> np.ndarray:
    """The renderer's lines, gapped, warped and redrawn: (H, W) uint8 dark on white.

    The lines are redrawn from their signed distance field (outside distance minus inside
    distance), which is warped by cv2.remap and cut at the level that gives the drawn width:
    on the renderer's 2 px lines the field is -1 on the line and rises 2 per pixel to the first
    pixel outside, then 1 per pixel, so widths from 1 px up come out without thinning.
    """
    height, width = outline.shape
    lines = outline | interior if rng.random() < config.p_interior_clean else outline
    x0, y0, box_w, box_h = cv2.boundingRect(lines.view(np.uint8))
    on = np.flatnonzero(lines[y0:y0 + box_h, x0:x0 + box_w])
    lines8 = lines.view(np.uint8)
    gapped = lines8.copy()
    for index in rng.choice(on, size=min(len(on), int(rng.integers(0, config.clean_gaps + 1))),
                            replace=False):
        radius = int(round(rng.uniform(*config.gap_length) / 2.0))
        cv2.circle(gapped, (x0 + int(index % box_w), y0 + int(index // box_w)), radius, 0, -1)
    if gapped.any():  # gaps may swallow a tiny silhouette's outline whole
        lines8 = gapped
    signed = cv2.distanceTransform(1 - lines8, cv2.DIST_L2, 3)
    signed -= cv2.distanceTransform(lines8, cv2.DIST_L2, 3)

    box = np.array([[x0, y0], [x0 + box_w - 1, y0 + box_h - 1]], dtype=np.float64)
    forward = np.vstack([_random_affine(rng, config, box, (height, width)), [0.0, 0.0, 1.0]])
    field = _SmoothField(rng, max(height, width), (0.7, 2.5), config.clean_wobble)
    map_x, map_y = _warp_maps(np.linalg.inv(forward)[:2], field, height, width)
    warped = cv2.remap(signed, map_x, map_y, cv2.INTER_LINEAR,
                       borderMode=cv2.BORDER_CONSTANT, borderValue=float(max(height, width)))
    # Widths in source pixels (the affine map scales lengths by about sqrt(det)).
    stretch = float(np.sqrt(abs(np.linalg.det(forward[:2, :2]))))
    source_width = _stroke_width(rng, config) / stretch
    level, slope = (source_width - 2.0, 2.0) if source_width <= 3.0 else (
        (source_width - 1.0) / 2.0, 1.0)
    if rng.random() < config.p_antialias:
        # Paper 255 * clip(0.5 - (level - signed) / slope * stretch, 0, 1), in place; a 1 px
        # anti-aliased line is the 2 px line at half ink, which is what a 1 px pen gives.
        gain = 255.0 * stretch / slope
        warped *= gain
        warped += 255.0 * 0.5 - gain * level
        return np.clip(warped, 0.0, 255.0, out=warped).astype(np.uint8)
    # A hard-edged line cannot be 1 px wide on a 2 px line's field (flat across the line): the
    # thinnest unbroken one, also along staircase diagonals, is about the line itself.
    return np.where(warped < max(level, -0.25), np.uint8(0), np.uint8(255))


def _open_polylines(lines: np.ndarray, min_length: float) -> list[np.ndarray]:
    """Centre-ish polylines of thin open strokes in an (H, W) bool image.

    Each stroke's outer boundary runs along one side of it and back along the other; the half
    between its two far ends (the point farthest from the centroid, and the point farthest from
    that) follows the stroke. Returns (K, 2) float64 x, y arrays.
    """
    contours, _ = cv2.findContours(lines.view(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_NONE)
    polylines = []
    for contour in contours:
        points = contour[:, 0, :].astype(np.float64)
        if len(points) < 2.0 * min_length:
            continue
        start = int(np.argmax(((points - points.mean(0)) ** 2).sum(1)))
        end = int(np.argmax(((points - points[start]) ** 2).sum(1)))
        polylines.append(np.roll(points, -start, axis=0)[: (end - start) % len(points) + 1])
    return polylines


def _length(points: np.ndarray) -> float:
    """Arc length of a (K, 2) polyline."""
    return float(np.sqrt((np.diff(points, axis=0) ** 2).sum(1)).sum())


def _resample(points: np.ndarray, spacing: float) -> np.ndarray:
    """A (K, 2) polyline resampled at about ``spacing`` by arc length, ends kept."""
    lengths = np.sqrt((np.diff(points, axis=0) ** 2).sum(1))
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    count = max(2, int(np.ceil(arc[-1] / spacing)) + 1)
    samples = np.linspace(0.0, arc[-1], count)
    return np.stack([np.interp(samples, arc, points[:, 0]),
                     np.interp(samples, arc, points[:, 1])], 1)


def _offset_ends(points: np.ndarray, start: float, end: float) -> np.ndarray | None:
    """Extend (> 0) or cut (< 0) a (K, 2) polyline at each end by the given lengths.

    Extension continues the end segment in a straight line (an overshoot); a cut trims by arc
    length. Returns None when the cuts leave less than a quarter of the stroke.
    """
    lengths = np.sqrt((np.diff(points, axis=0) ** 2).sum(1))
    arc = np.concatenate([[0.0], np.cumsum(lengths)])
    total = arc[-1]
    cut_start, cut_end = max(0.0, -start), max(0.0, -end)
    if total <= 0.0 or total - cut_start - cut_end < 0.25 * total:
        return None
    if cut_start or cut_end:
        keep = (arc > cut_start) & (arc < total - cut_end)
        samples = np.concatenate([[cut_start], arc[keep], [total - cut_end]])
        points = np.stack([np.interp(samples, arc, points[:, 0]),
                           np.interp(samples, arc, points[:, 1])], 1)
    if start > 0.0 or end > 0.0:
        points = points.copy()
        for index, neighbour, length in ((0, 1, start), (-1, -2, end)):
            direction = points[index] - points[neighbour]
            norm = float(np.hypot(*direction))
            if length > 0.0 and norm > 1e-9:
                points[index] += direction * (length / norm)
    return points


def _split_loop(vertices: np.ndarray, count: int, rng: np.random.Generator) -> list[np.ndarray]:
    """Cut a closed (M, 2) polygon at ``count`` random vertices into open polylines."""
    size = len(vertices)
    count = max(1, min(count, size // 2))
    cuts = np.sort(rng.choice(size, size=count, replace=False))
    ring = np.concatenate([vertices, vertices])
    return [ring[cut: (cuts[(i + 1) % count] - cut) % size + cut + (size if count == 1 else 0) + 1]
            for i, cut in enumerate(cuts)]


def _fit_inside(lines: list[np.ndarray], shape: tuple[int, int], margin: float
                ) -> list[np.ndarray]:
    """Shrink (K, 2) polylines about their box centre, if need be, to keep them on the canvas."""
    points = np.concatenate(lines)
    low, high = points.min(0), points.max(0)
    limit = np.array([shape[1], shape[0]], dtype=np.float64) - 1.0 - margin
    centre = np.clip((low + high) / 2.0, margin, limit)
    room = np.minimum(centre - margin, limit - centre)
    half = np.maximum((high - low) / 2.0, 1e-6)
    scale = min(1.0, float((room / half).min()))
    return [(line - (low + high) / 2.0) * scale + centre for line in lines]


def _doodle_redraw(interior: np.ndarray, mask: np.ndarray, rng: np.random.Generator,
                   config: AugmentConfig) -> np.ndarray:
    """The silhouette redrawn as a quick doodle: (H, W) uint8 dark on white."""
    height, width = mask.shape
    contours, _ = cv2.findContours(mask.view(np.uint8), cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    areas = np.array([abs(cv2.contourArea(contour)) for contour in contours])
    min_area = rng.uniform(0.0, config.min_part_area)
    loops = [contours[i][:, 0, :].astype(np.float64) for i in range(len(contours))
             if areas[i] >= min_area or i == int(np.argmax(areas))]
    opens = []
    if rng.random() < config.p_interior_doodle:
        opens = _open_polylines(interior, config.min_interior_length)

    proportions = _SmoothField(rng, max(height, width), (0.2, 0.8), config.proportion_warp)
    loops = [loop + proportions.at(loop) for loop in loops]
    opens = [line + proportions.at(line) for line in opens]
    points = np.concatenate(loops)
    affine = _random_affine(rng, config, np.stack([points.min(0), points.max(0)]),
                            (height, width))
    wobble = _SmoothField(rng, max(height, width), (1.0, 3.0), config.doodle_wobble)
    tolerance = float(np.exp(rng.uniform(*np.log(config.rdp_tolerance))))
    jitter = rng.uniform(0.0, config.vertex_jitter)

    def simplify(line: np.ndarray, closed: bool) -> np.ndarray:
        transformed = line @ affine[:, :2].T + affine[:, 2]
        simple = cv2.approxPolyDP(transformed.astype(np.float32)[:, None], tolerance, closed)
        return simple[:, 0, :].astype(np.float64)

    strokes = []
    for loop in loops:
        vertices = simplify(loop, closed=True)
        count = int(rng.integers(config.strokes_per_loop[0], config.strokes_per_loop[1] + 1))
        pieces = _split_loop(vertices, count, rng)
        if len(pieces) > 1 and rng.random() < config.p_drop_stroke:
            lengths = np.array([_length(piece) for piece in pieces])
            drop = int(rng.integers(len(pieces)))
            if lengths[drop] <= config.max_drop_fraction * lengths.sum():
                pieces.pop(drop)
        strokes += pieces
    strokes += [simplify(line, closed=False) for line in opens]

    drawn = []
    for stroke in strokes:
        stroke = stroke + rng.normal(0.0, jitter, stroke.shape)
        offset = _offset_ends(stroke, *rng.uniform(*config.end_offset, 2))
        dense = _resample(stroke if offset is None else offset, 4.0)
        drawn.append(dense + wobble.at(dense))
    drawn = _fit_inside(drawn, (height, width), config.keep_margin)
    image = np.full((height, width), 255, dtype=np.uint8)
    line_type = cv2.LINE_AA if rng.random() < config.p_antialias else cv2.LINE_8
    cv2.polylines(image, [np.round(line * _FACTOR).astype(np.int32) for line in drawn], False, 0,
                  _stroke_width(rng, config), line_type, _SHIFT)
    return image


def fold_lines(mask: np.ndarray, rng: np.random.Generator, config: AugmentConfig) -> np.ndarray:
    """Drape folds inside a silhouette: (H, W) bool strokes 2 px wide, like the renderer's.

    The renders of real draped garments (``shared/data/real-dev``, front view) show long,
    nearly vertical fold lines rising from the hem, some up to four fifths of the garment's
    height, some hanging from the shoulders or the waist, some floating free of both edges,
    and short wrinkles running in from the sides. Each fold is one of these kinds
    (``config.fold_kinds``), in a random column away from the outer tenths (wrinkles: a random
    row), slanted and bent a little; what leaves the silhouette is cut off.
    """
    out = np.zeros(mask.shape, np.uint8)
    _, _, box_w, box_h = cv2.boundingRect(mask.view(np.uint8))
    columns = np.flatnonzero(mask.any(axis=0))
    columns = columns[len(columns) // 10: len(columns) - len(columns) // 10]  # not on the sides
    rows_with_ink = np.flatnonzero(mask.any(axis=1))
    if len(columns) == 0 or box_h < 8:
        return out.astype(bool)
    kinds = np.asarray(config.fold_kinds, dtype=np.float64)
    t = np.linspace(0.0, 1.0, 12)
    for _ in range(int(rng.integers(config.folds[0], config.folds[1] + 1))):
        kind = int(rng.choice(4, p=kinds / kinds.sum()))
        fraction = rng.uniform(*config.fold_length)
        if kind == 3:  # a wrinkle from the left or right edge, inwards
            y = int(rng.choice(rows_with_ink))
            cols = np.flatnonzero(mask[y])
            left = rng.random() < 0.5
            start = np.array([cols[0] + 2.0 if left else cols[-1] - 2.0, float(y)])
            length = 0.25 * fraction * box_w
            along = np.array([1.0 if left else -1.0, rng.normal(0.0, 0.5)])
        else:
            x = int(rng.choice(columns))
            rows = np.flatnonzero(mask[:, x])
            length = fraction * box_h
            if kind == 1:  # hanging from the upper edge
                start, along = np.array([x, rows[0] + 2.0]), np.array([0.0, 1.0])
            elif kind == 0:  # rising from the lower edge
                start, along = np.array([x, rows[-1] - 2.0]), np.array([0.0, -1.0])
            else:  # floating: its lower end a little above the lower edge
                lift = rng.uniform(0.05, 0.3) * box_h
                start, along = np.array([x, rows[-1] - lift]), np.array([0.0, -1.0])
            along = along + np.array([rng.normal(0.0, 0.12), 0.0])
        along = along / np.hypot(*along)
        across = np.array([-along[1], along[0]])
        bend = rng.normal(0.0, 0.04) * length * np.sin(np.pi * t)
        points = start + (length * t)[:, None] * along + bend[:, None] * across
        cv2.polylines(out, [np.round(points * _FACTOR).astype(np.int32)], False, 1, 2,
                      cv2.LINE_8, _SHIFT)
    return (out > 0) & mask


def augment_sketch(
    outline: np.ndarray, interior: np.ndarray, mask: np.ndarray, rng: np.random.Generator,
    p_doodle: float = 0.5, config: AugmentConfig | None = None,
) -> np.ndarray:
    """One random training sketch from a view's contour maps.

    Args:
        outline: (H, W) bool silhouette boundary strokes (about 2 px wide).
        interior: (H, W) bool interior depth-discontinuity strokes.
        mask: (H, W) bool filled silhouette.
        rng: the only source of randomness; the same state gives the same sketch.
        p_doodle: probability of the doodle-redraw regime (else the clean-render regime).
        config: the augmentation's parameters; ``AugmentConfig()`` if None.

    Returns:
        (H, W) uint8 sketch, 0 = ink, 255 = paper; (256, 256) for the renderer's maps.

    Raises:
        SketchError: the maps are not three (H, W) arrays of one shape, or p_doodle is not a
            probability.
        BlankSketchError: the mask or the outline is empty.
    """
    arrays = [np.asarray(a) for a in (outline, interior, mask)]
    if any(a.ndim != 2 or a.shape != arrays[0].shape for a in arrays):
        raise SketchError(f"outline, interior and mask must be (H, W) arrays of one shape, got "
                          f"{[a.shape for a in arrays]}")
    if not 0.0 <= p_doodle <= 1.0:
        raise SketchError(f"p_doodle must be in [0, 1], got {p_doodle}")
    outline, interior, mask = (np.ascontiguousarray(a if a.dtype == np.bool_ else a != 0)
                               for a in arrays)
    if not mask.any() or not outline.any():
        raise BlankSketchError("the contour maps are empty (no silhouette)")
    config = config or AugmentConfig()
    doodle = rng.random() < p_doodle
    if config.p_folds > 0 and rng.random() < config.p_folds:
        folds = fold_lines(mask, rng, config)
        if doodle:
            interior = interior | folds
        else:
            outline = outline | folds
    if doodle:
        return _doodle_redraw(interior, mask, rng, config)
    return _clean_render(outline, interior, rng, config)
