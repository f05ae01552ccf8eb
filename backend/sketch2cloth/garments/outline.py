"""Panel outlines: closed 2D polygons made of named segments that are either sewn or open.

A sewing panel is described the way a pattern maker draws it: a sequence of curves around the
panel, each either a *seam* (sewn to the matching curve of another panel) or an *opening* (neck,
cuff, hem, waist, ankle). Front and back panels of one garment are built from the very same seam
curves, so after resampling at one spacing their seam vertices coincide exactly and can be
stitched by position.

Coordinates are in centimetres in the garment's frontal plane: x toward the garment's left side
(+x), y up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SEAM = "seam"
OPEN = "open"


@dataclass(frozen=True)
class Segment:
    """One curve of a panel outline.

    Attributes:
        points: (K, 2) float64 polyline, K >= 2, from this segment's start to its end. The end
            point equals the next segment's start point.
        kind: ``SEAM`` or ``OPEN``.
        name: what the curve is ("neck", "side", "cuff", ...), for debugging and figures.
    """

    points: np.ndarray
    kind: str
    name: str

    def mirrored(self) -> Segment:
        """The same curve reflected at x = 0 and traversed backwards (for the other half)."""
        pts = self.points[::-1].copy()
        pts[:, 0] *= -1.0
        return Segment(pts, self.kind, self.name)


def polyline_length(points: np.ndarray) -> float:
    """Total length of a (K, 2) polyline."""
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def resample(points: np.ndarray, spacing: float, min_pieces: int = 1) -> np.ndarray:
    """Resample a (K, 2) polyline at equal arc length.

    Returns (n, 2) float64 points from the start up to, but excluding, the end point, where
    n = max(min_pieces, ceil(length / spacing)), so no piece is longer than ``spacing``.
    """
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(min_pieces, int(np.ceil(cum[-1] / spacing - 1e-9)))
    s = np.linspace(0.0, cum[-1], n + 1)[:-1]
    x = np.interp(s, cum, points[:, 0])
    y = np.interp(s, cum, points[:, 1])
    return np.stack([x, y], axis=1)


def mirror_half(right: list[Segment]) -> list[Segment]:
    """Complete a symmetric outline from its right half (x >= 0).

    ``right`` runs from a point on x = 0 around the x > 0 side back to x = 0; the result appends
    the mirrored left half so that the list closes on itself.
    """
    return right + [s.mirrored() for s in reversed(right)]


def bezier(p0, p1, p2, n: int = 24) -> np.ndarray:
    """Quadratic Bezier curve from p0 to p2 with control point p1, (n, 2) points."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    p0, p1, p2 = (np.asarray(p, dtype=np.float64) for p in (p0, p1, p2))
    return (1 - t) ** 2 * p0 + 2 * (1 - t) * t * p1 + t**2 * p2


def line(p0, p1) -> np.ndarray:
    """A straight (2, 2) polyline."""
    return np.array([p0, p1], dtype=np.float64)


def curve_x_of_y(xs, ys, y_samples: np.ndarray) -> np.ndarray:
    """Smooth monotone interpolation x(y) through control points (PCHIP), for side seams.

    Args:
        xs, ys: control points; ys strictly decreasing or increasing.
        y_samples: (K,) heights to evaluate.
    Returns:
        (K, 2) polyline [x(y), y].
    """
    from scipy.interpolate import PchipInterpolator

    ys = np.asarray(ys, dtype=np.float64)
    xs = np.asarray(xs, dtype=np.float64)
    order = np.argsort(ys)
    f = PchipInterpolator(ys[order], xs[order])
    return np.stack([f(y_samples), y_samples], axis=1)


@dataclass(frozen=True)
class SampledOutline:
    """A closed outline resampled for meshing.

    Attributes:
        points: (B, 2) float64 boundary samples in order (the polygon closes from the last to
            the first point). Counter-clockwise.
        stitched: (B,) bool, True where the sample lies on a seam (including seam end points);
            these vertices are shared with the matching panel.
        names: (B,) object, the segment each sample starts.
    """

    points: np.ndarray
    stitched: np.ndarray
    names: np.ndarray


def sample_outline(segments: list[Segment], spacing: float) -> SampledOutline:
    """Resample a closed list of segments at ``spacing`` (cm).

    Open segments get at least three pieces so an opening never collapses into one edge that
    front and back would share after stitching.
    """
    pts, stitched, names = [], [], []
    n_seg = len(segments)
    for i, seg in enumerate(segments):
        p = resample(seg.points, spacing, min_pieces=3 if seg.kind == OPEN else 1)
        flags = np.full(len(p), seg.kind == SEAM)
        prev_kind = segments[(i - 1) % n_seg].kind
        # The start point is shared with the previous segment's end: sewn if either is a seam.
        flags[0] = seg.kind == SEAM or prev_kind == SEAM
        pts.append(p)
        stitched.append(flags)
        names.extend([seg.name] * len(p))
    points = np.concatenate(pts)
    stitched_arr = np.concatenate(stitched)
    names_arr = np.array(names, dtype=object)
    if signed_area(points) < 0:
        points, stitched_arr, names_arr = points[::-1], stitched_arr[::-1], names_arr[::-1]
    return SampledOutline(points.copy(), stitched_arr.copy(), names_arr.copy())


def signed_area(points: np.ndarray) -> float:
    """Shoelace area of a closed (B, 2) polygon; positive when counter-clockwise."""
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def is_simple(points: np.ndarray) -> bool:
    """True if the closed polygon (B, 2) has no two non-adjacent edges that cross."""
    a = points
    b = np.roll(points, -1, axis=0)
    n = len(a)
    # Orientation tests for all edge pairs, vectorised: (n, n) arrays.
    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (
            r[..., 0] - p[..., 0]
        )

    A, B = a[:, None, :], b[:, None, :]
    C, D = a[None, :, :], b[None, :, :]
    o1, o2 = orient(A, B, C), orient(A, B, D)
    o3, o4 = orient(C, D, A), orient(C, D, B)
    cross = (o1 * o2 < 0) & (o3 * o4 < 0)
    idx = np.arange(n)
    adjacent = (np.abs(idx[:, None] - idx[None, :]) <= 1) | (
        np.abs(idx[:, None] - idx[None, :]) == n - 1
    )
    return not bool(np.any(cross & ~adjacent))
