"""Two legs drawn in a front sketch: the gap between trouser or shorts legs, read off the ink.

A front sketch of trousers or shorts has a notch up its middle from the hem to the crotch; a
skirt, a dress or a top is closed across the middle by its hem. People draw trousers wider and
shorter than the procedural ones (the dev doodles' pants are 0.6 to 2.0 as wide as tall, the
procedural trousers 0.48 to 0.61), and the encoder then reads them as skirts; the notch stays.
``read_legs`` finds it: going up the columns near the middle of the strokes' box, how far the
paper reaches from the hem before it meets ink. ``Pipeline.generate`` uses it to try garments
with legs when a sketch that draws legs was read as a garment without them.
"""

from __future__ import annotations

import cv2
import numpy as np

from sketch2cloth.sketch.opening import read_front_opening
from sketch2cloth.sketch.preprocess import strokes_box

MIDDLE_BAND = 0.1
"""The crotch is looked for in the columns within this share of the box's width either side
of its middle (a doodle is drawn a little askew)."""

BRIDGE_PX = 1
"""The ink is grown by this many pixels (at 256) first, so a column does not slip through the
break between two strokes of a hem."""

MIN_RISE = 0.12
"""The paper must reach at least this share of the box's height above its bottom..."""

MAX_RISE = 0.85
"""...and meet ink below this share (a waistband or a crotch; a drawing open at the top is not
a pair of legs)."""

FOOT = 0.1
"""Both sides of the notch must have ink within this share of the height above the bottom (the
two legs' hems)..."""

FLANK = 0.1
"""...at least this share of the width away from the notch."""


def read_legs(prepared: np.ndarray) -> float | None:
    """How high the gap between two drawn legs reaches, or None if the sketch draws no legs.

    Args:
        prepared: ``prepare_sketch``'s (256, 256) array, 1 = ink (a front view).

    Returns:
        the crotch's height above the strokes' bottom, as a share of their height (shorts
        about 0.2-0.5, trousers about 0.6-0.75), or None: no notch from the hem up the middle
        between ``MIN_RISE`` and ``MAX_RISE`` with a leg either side, or the sketch draws a
        jacket's open front (``read_front_opening``), whose gap also runs up the middle.

    On the front sketches of the first 1,500 training garments this read legs in all 372
    trousers and shorts and in 10 of the 1,128 others (long sleeves hanging below the hem);
    on doodle-style redraws of them (``augment_sketch``) in 271 of 372 and 22 of 1,128.
    """
    found = strokes_box(prepared)
    if found is None:
        return None
    strokes, top, bottom, left, right = found
    height, width = bottom - top + 1, right - left + 1
    ink = cv2.dilate(strokes.view(np.uint8), np.ones((2 * BRIDGE_PX + 1,) * 2, np.uint8)) > 0
    middle = (left + right) / 2.0
    lo = max(left, int(middle - MIDDLE_BAND * width))
    hi = min(right, int(np.ceil(middle + MIDDLE_BAND * width)))
    column = ink[top:bottom + 1, lo:hi + 1]
    inked = column.any(axis=0)
    if not inked.all():
        return None  # a column with no ink at all: the drawing is open up the middle
    # The lowest ink of each column, and how high above the strokes' bottom it lies.
    lowest = height - 1 - np.argmax(column[::-1], axis=0)
    rises = (height - 1 - lowest) / height
    k = int(np.argmax(rises))
    rise, x = float(rises[k]), lo + k
    if not MIN_RISE <= rise <= MAX_RISE:
        return None
    foot = ink[int(bottom - FOOT * height):bottom + 1]
    reach = int(np.ceil(FLANK * width))
    if not (foot[:, left:max(left + 1, x - reach)].any()
            and foot[:, min(right, x + reach):right + 1].any()):
        return None
    if read_front_opening(prepared) is not None:
        return None
    return rise
