"""A sketch's filled outer silhouette and its outline alone.

The outer contour of a front sketch is the garment's silhouette; the lines inside it are
necklines, a jacket's front, the crotch, or (on a real draped garment) fold lines. The
inflation baseline blows up the silhouette; ``Pipeline.generate`` reads a sketch a second time
from its outline alone when the first reading draws it badly (fold lines can mislead the
encoder: it read a fluted circle skirt as a long-sleeve top).
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy import ndimage

GAP_RADII = (1, 2, 4, 8, 16)
"""Gap-bridging radii (pixels at 256) tried in turn until the outer contour encloses an area."""

MIN_FILL_RATIO = 2.0
"""A contour counts as closed when its filled area is at least this multiple of the ink's."""

OUTLINE_WIDTH = 2
"""Width (pixels) of the ring ``outline_strokes`` draws inside the silhouette's edge."""


def true_runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of each run of True in a 1D bool array, in order."""
    return row_runs(np.asarray(flags).reshape(1, -1))[0]


def row_runs(mask: np.ndarray) -> list[list[tuple[int, int]]]:
    """``true_runs`` of every row of an (H, W) bool array, found for all rows at once."""
    flags = np.asarray(mask).astype(np.int8)
    edges = np.diff(np.pad(flags, ((0, 0), (1, 1))), axis=1)
    rows, starts = np.nonzero(edges == 1)
    stops = np.nonzero(edges == -1)[1]
    bounds = np.searchsorted(rows, np.arange(flags.shape[0] + 1)).tolist()
    starts, stops = starts.tolist(), stops.tolist()
    return [list(zip(starts[a:b], stops[a:b], strict=True))
            for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def fill_outer_contour(strokes: np.ndarray) -> np.ndarray:
    """Filled region inside the outer contour of (H, W) bool strokes.

    Gaps are bridged by dilating the strokes by a radius r, the region is everything the
    border's flood fill does not reach, and it is eroded by r again (a closing of the filled
    region, which keeps its size; closing the strokes alone would not bridge a gap in a
    straight line). The smallest r of GAP_RADII whose region is at least MIN_FILL_RATIO
    times the ink's area is used; if none encloses an area, the convex hull of the ink is
    taken.
    """
    ink_area = int(strokes.sum())
    pad = max(GAP_RADII) + 1
    padded = np.pad(strokes, pad).view(np.uint8)
    mask = np.zeros((padded.shape[0] + 2, padded.shape[1] + 2), np.uint8)
    for radius in GAP_RADII:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2)
        flood = cv2.dilate(padded, kernel)
        mask[:] = 0
        cv2.floodFill(flood, mask, (0, 0), 2)
        region = cv2.erode((flood != 2).view(np.uint8), kernel)[pad:-pad, pad:-pad]
        if region.sum() >= MIN_FILL_RATIO * ink_area:
            return region.astype(bool)
    hull = cv2.convexHull(cv2.findNonZero(strokes.view(np.uint8)))
    region = np.zeros(strokes.shape, np.uint8)
    cv2.fillConvexPoly(region, hull, 1)
    return region.astype(bool)


def largest_part(region: np.ndarray) -> np.ndarray:
    """The largest 4-connected part of an (H, W) bool region, its holes filled."""
    labels, count = ndimage.label(region)
    if count > 1:
        sizes = np.bincount(labels.ravel())[1:]
        region = labels == 1 + int(np.argmax(sizes))
    return ndimage.binary_fill_holes(region)


def filled_silhouette(strokes: np.ndarray) -> np.ndarray:
    """The filled outer silhouette of (H, W) bool strokes (at least one ink pixel)."""
    return largest_part(fill_outer_contour(np.ascontiguousarray(strokes, dtype=bool)))


def outline_strokes(strokes: np.ndarray) -> np.ndarray:
    """The sketch's outer contour alone: an OUTLINE_WIDTH ring inside its silhouette's edge.

    Args:
        strokes: (H, W) bool ink (at least one pixel).

    Returns:
        (H, W) bool ink of the outline; every line inside the silhouette is gone. Its box is
        the silhouette's, which is the strokes' outer box.
    """
    region = filled_silhouette(strokes)
    return region & ~ndimage.binary_erosion(region, iterations=OUTLINE_WIDTH)


INTERIOR_NEAR = 3
"""Ink within this many pixels of ``outline_strokes``' ring counts as the outline's."""


def interior_share(strokes: np.ndarray, outline: np.ndarray | None = None) -> float:
    """The share of a sketch's ink that lies inside its outline, away from it.

    Args:
        strokes: (H, W) bool ink (at least one pixel).
        outline: ``outline_strokes(strokes)`` when the caller has it already (None: made
            here).

    Returns:
        a number in [0, 1]: 0 for an outline alone; necklines, a jacket's front or fold lines
        raise it.
    """
    ink = np.ascontiguousarray(strokes, dtype=bool)
    if outline is None:
        outline = outline_strokes(ink)
    near = ndimage.binary_dilation(outline, iterations=INTERIOR_NEAR)
    return float(1.0 - (ink & near).sum() / max(int(ink.sum()), 1))
