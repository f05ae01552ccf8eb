"""A top's neckline as its front sketch draws it: the opening the mesh's front is cut to.

A front view of a t-shirt, a tank top or a dress draws its neck opening as a closed region at
the top of the torso's middle: the back neckline above it (the top of the silhouette there)
and the front neckline below it, meeting at the neck's sides. The decoder draws necklines
round and shallow whatever the sketch draws (a deep V of 0.36 garment units comes out 0.11
deep, even from a training garment's own code; model card, session 19), so the garment keeps
cloth where the drawing shows the inside of its back. ``read_neckline`` finds that region and
returns it as a closed ``FrontOpening`` (the strip between the front neckline's two sides,
height by height, ending at its lowest point); ``cut_front_opening`` then removes the mesh's
front faces inside it, as for an open jacket's front, but keeps the cut only when the neck
opening grows and no loop or piece is added.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.sketch.opening import FrontOpening
from sketch2cloth.sketch.silhouette import fill_outer_contour, largest_part

MAX_DEPTH = 0.6
"""The front neckline's lowest point lies at most this far (garment units) below the top of
the silhouette at the torso's middle (the procedural necklines are at most 0.45 deep, a deep V
of 20 cm; a line lower down is a fold or a print, not the neckline)."""

MIN_DEPTH = 0.04
"""...and at least this far below it (about 2 cm): a crew neck the decoder draws as drawn."""

MAX_AREA_SHARE = 0.2
"""The neck opening covers at most this share of the silhouette (a deep V on a cropped t-shirt
up to 0.11): a larger region means the front neckline does not close it off from the torso (a
rough drawing's gap: the torso's inside is most of the silhouette), and it is no neckline."""

MAX_HALF_WIDTH = 0.4
"""...and reaches at most this far (garment units) either side of the torso's middle..."""

MAX_WIDTH_SHARE = 0.7
"""...and on no row spans more than this share of the silhouette's width there: a neck opening
lies between the shoulders (the procedural tops' at most 0.5), where a skirt's or a pair of
trousers' waist, drawn as a closed region too, spans the garment."""

TIP_REACH_PX = 3
"""The region's lowest row lies at most this many pixels below the front neckline's line at the
middle (a neckline's lowest point is at the middle, as drawn)."""

LINE_HALF_WIDTH_PX = 1.0
"""The drawn neckline is the middle of its 2-pixel line: the region is widened by this much."""


def read_neckline(prepared: np.ndarray) -> FrontOpening | None:
    """The neck opening a top's front sketch draws, as a closed ``FrontOpening``, or None.

    ``prepared`` is ``prepare_sketch``'s (256, 256) array (1 = ink) of a front view. At the
    column of the strokes' middle, below the silhouette's top line, there must be a gap and
    then the front neckline's line between ``MIN_DEPTH`` and ``MAX_DEPTH`` below the top; the
    gap's connected region of blank pixels inside the silhouette is the neck opening, which
    must be closed off by the lines (``MAX_AREA_SHARE``, ``MAX_HALF_WIDTH``), lie between the
    shoulders (``MAX_WIDTH_SHARE``) and be lowest at the middle (``TIP_REACH_PX``). Returns
    its extent at each of its heights in garment units (the front camera's x and y), from its
    top down to the middle of the front neckline's line at the middle.
    """
    ink = np.asarray(prepared) > 0.5
    if not ink.any():
        return None
    region = largest_part(fill_outer_contour(ink))
    cols = np.flatnonzero(ink.any(axis=0))
    mid = int(round((cols.min() + cols.max()) / 2.0))
    inside = np.flatnonzero(region[:, mid])
    if len(inside) == 0:
        return None
    front = azimuth_camera(0.0)  # its pixels are garment space's x and y
    scale = front.pixel_scale()
    top, row = int(inside.min()), int(inside.min())
    height = ink.shape[0]
    while row < height and ink[row, mid]:  # the top line
        row += 1
    gap = row
    while row < height and region[row, mid] and not ink[row, mid]:
        row += 1
    if row >= height or not ink[row, mid] or row == gap:
        return None  # no line below the gap inside the silhouette: no closed neck opening
    tip = row
    while row < height and ink[row, mid]:
        row += 1
    # The neckline's lowest point is the middle of its line there: a V's two lines meet in a
    # run of ink as far below the point as its blank inside ends above it.
    lowest = (tip + row - 1) / 2.0
    depth = (lowest - top) / scale
    if not MIN_DEPTH <= depth <= MAX_DEPTH:
        return None
    labels, _ = ndimage.label(region & ~ink)
    hole = labels == labels[gap, mid]
    rows = np.flatnonzero(hole.any(axis=1))
    hole_cols = np.flatnonzero(hole.any(axis=0))
    if (hole.sum() > MAX_AREA_SHARE * region.sum() or rows.max() > tip + TIP_REACH_PX
            or max(mid - hole_cols.min(), hole_cols.max() - mid) / scale > MAX_HALF_WIDTH):
        return None
    widths = hole.sum(axis=1)[rows]
    spans = np.array([np.ptp(np.flatnonzero(region[r])) + 1 for r in rows])
    if (widths > MAX_WIDTH_SHARE * spans).any():
        return None
    rows = rows[rows < tip]
    left = np.array([np.flatnonzero(hole[r]).min() for r in rows], dtype=np.float64)
    right = np.array([np.flatnonzero(hole[r]).max() for r in rows], dtype=np.float64)
    # The line's middle: half a line outward, and down to the lowest point.
    left, right = left - LINE_HALF_WIDTH_PX, right + LINE_HALF_WIDTH_PX
    middle = (left[-1] + right[-1]) / 2.0
    rows = np.append(rows.astype(np.float64), lowest)
    left, right = np.append(left, middle), np.append(right, middle)
    x_left, y = front.pixels_to_camera(left, rows)
    x_right, _ = front.pixels_to_camera(right, rows)
    return FrontOpening(y, x_left, x_right, closed=True)
