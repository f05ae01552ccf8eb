"""Two sleeves drawn in a front sketch, read off the ink under the drawing's sides.

Seen from below, a top's sleeves show at both sides of the body: a short sleeve stands out
beyond the body, with paper under it up to the armpit; a long sleeve hanging down beside the
body leaves a gap between the two, open from below up to the armpit. A skirt, a pair of pants
or a tank top is inked down to its hem out to its sides. People draw jackets and coats as a
trapezoid with the sleeves hanging beside it, and the encoder can read that as a skirt (a dev
doodle of an open jacket with lapels); the sleeves stay in the drawing. ``read_arms`` finds
them: for every column of the strokes' box, how high above the bottom its lowest ink lies.
``Pipeline.generate`` uses it to try garments with sleeves when a sketch that draws sleeves
was read as a garment without them.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from sketch2cloth.sketch.preprocess import strokes_box

ARM_RISE = 0.2
"""A column is under a sleeve (or in the gap beside one) when its lowest ink lies at least this
share of the box's height above the bottom; columns inked lower reach down to a hem or a
cuff."""

MIDDLE = 0.15
"""The columns within this share of the box's width either side of its middle are the body's
and are not looked at (a pair of legs' notch lies there)."""

MIN_RUN = 0.02
"""Runs of columns narrower than this share of the width are merged into the run before them
(a wobble of a hand-drawn hem)."""

STANDS_OUT = 0.08
"""A sleeve standing out: the run of columns from the box's side inward that lie under ink
above ``ARM_RISE`` must be at least this share of the width."""

HANGS_APART = 0.02
"""A sleeve hanging beside the body: a run of such columns, at least this share of the width,
with a column inked lower outside it (the cuff)..."""

OPEN_ABOVE = 0.95
"""...whose ink lies below this share of the height (a column with no ink at all is a drawing
open at the top, not an armpit)."""


@dataclass(frozen=True)
class DrawnArms:
    """What each side of a front sketch shows: "out" (a sleeve standing out beyond the body)
    or "apart" (a sleeve hanging beside it, the gap open from below); ``left`` is the
    sketch's left (the garment's right)."""

    left: str
    right: str


def _runs(high: np.ndarray, min_run: int) -> list[list]:
    """[is_high, start, stop] runs of ``high``, runs shorter than ``min_run`` merged into the
    run before them."""
    runs: list[list] = []
    start = 0
    for i in range(1, len(high) + 1):
        if i == len(high) or high[i] != high[start]:
            if runs and (i - start < min_run or runs[-1][0] == bool(high[start])):
                runs[-1][2] = i
            else:
                runs.append([bool(high[start]), start, i])
            start = i
    return runs


def _side(rise: np.ndarray, width: int) -> str | None:
    """"out", "apart" or None for one side's columns' rises, ordered from the box's edge
    inward."""
    runs = _runs(rise >= ARM_RISE, max(1, int(round(MIN_RUN * width))))
    if runs and runs[0][0] and runs[0][2] - runs[0][1] >= STANDS_OUT * width:
        return "out"
    for k in range(1, len(runs)):
        high, start, stop = runs[k]
        if (high and not runs[k - 1][0] and (k == len(runs) - 1 or not runs[k + 1][0])
                and stop - start >= HANGS_APART * width
                and rise[start:stop].max() < OPEN_ABOVE):
            return "apart"
    return None


def read_arms(prepared: np.ndarray) -> DrawnArms | None:
    """The sleeves a front sketch draws at both sides, or None.

    Args:
        prepared: ``prepare_sketch``'s (256, 256) array, 1 = ink (a front view).

    Returns:
        a ``DrawnArms`` when both sides show a sleeve (``STANDS_OUT``, ``HANGS_APART``), else
        None. A pair of legs drawn with tapering legs can show sleeves too (the hips stand out
        over the hems): ``Pipeline.generate`` asks ``read_legs`` first.

    On the front sketches of the first 300 training garments this read sleeves on all 116
    t-shirts, long sleeves and jackets, 9 of 33 dresses (the sleeved ones) and none of the 151
    skirts, trousers, shorts and tanks; on doodle-style redraws (``augment_sketch``) of the
    first 1,000, on 356 of 378 t-shirts, long sleeves and jackets, and on 3 of 119 shorts, 6 of
    130 skirts, 4 of 126 tanks and 22 of 126 trousers (tapering legs).
    """
    found = strokes_box(prepared)
    if found is None:
        return None
    strokes, top, bottom, left, right = found
    height, width = bottom - top + 1, right - left + 1
    ink = cv2.dilate(strokes.view(np.uint8), np.ones((3, 3), np.uint8)) > 0
    box = ink[top:bottom + 1, left:right + 1]
    inked = box.any(axis=0)
    lowest = height - 1 - np.argmax(box[::-1], axis=0)
    rise = np.where(inked, (height - 1 - lowest) / height, 1.0)
    side = int(round(width * (0.5 - MIDDLE)))
    if side < 2:
        return None
    sides = _side(rise[:side], width), _side(rise[width - side:][::-1], width)
    if None in sides:
        return None
    return DrawnArms(*sides)
