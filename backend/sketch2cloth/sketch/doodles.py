"""Quick, Draw! doodles: loading the simplified ndjson format and rasterising strokes.

The simplified format has one drawing per line, a JSON object whose ``drawing`` is a list of
strokes, each ``[[x0, x1, ...], [y0, y1, ...]]`` in 0-255 coordinates with y pointing down.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

# Sub-pixel precision of cv2.polylines: coordinates are passed multiplied by 2**_SHIFT.
_SHIFT = 4


class DoodleError(ValueError):
    """A doodle file or a list of strokes is malformed."""


@dataclass
class Doodle:
    """One hand-drawn doodle.

    Attributes:
        word: the category the person was asked to draw, e.g. ``"t-shirt"``.
        strokes: one (K, 2) float64 array of x, y vertices per pen stroke, 0-255, y down.
    """

    word: str
    strokes: list[np.ndarray]


def _parse_stroke(stroke: object) -> np.ndarray:
    """One ``[[x...], [y...]]`` stroke as a (K, 2) float64 array, or DoodleError."""
    if not isinstance(stroke, list) or len(stroke) < 2:
        raise DoodleError("a stroke must be a list [[x0, x1, ...], [y0, y1, ...]]")
    xs, ys = stroke[0], stroke[1]
    if not isinstance(xs, list) or not isinstance(ys, list):
        raise DoodleError("a stroke's x and y must be lists of numbers")
    if len(xs) != len(ys) or not xs:
        raise DoodleError(f"a stroke has {len(xs)} x and {len(ys)} y values; need as many, >= 1")
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in xs + ys):
        raise DoodleError("a stroke's coordinates must be numbers")
    points = np.stack([np.asarray(xs, dtype=np.float64), np.asarray(ys, dtype=np.float64)], 1)
    if not np.isfinite(points).all():
        raise DoodleError("a stroke's coordinates must be finite")
    return points


def load_quickdraw(path: str | Path) -> list[Doodle]:
    """Load every drawing of a Quick, Draw! simplified ndjson file.

    Args:
        path: the ``.ndjson`` file, one JSON object per line with ``word`` (str) and
            ``drawing`` (list of strokes). Blank lines are skipped.

    Returns:
        The doodles in file order, strokes as (K, 2) float64 arrays of x, y in 0-255.

    Raises:
        DoodleError: a line is not valid JSON or lacks a well-formed ``word`` or ``drawing``;
            the message names the file and the line number.
        OSError: the file cannot be read.
    """
    path = Path(path)
    doodles = []
    with path.open(encoding="utf-8") as lines:
        for number, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
                if not isinstance(record, dict):
                    raise DoodleError("a line must be a JSON object")
                word, drawing = record.get("word"), record.get("drawing")
                if not isinstance(word, str):
                    raise DoodleError("'word' must be a string")
                if not isinstance(drawing, list) or not drawing:
                    raise DoodleError("'drawing' must be a non-empty list of strokes")
                strokes = [_parse_stroke(stroke) for stroke in drawing]
            except (json.JSONDecodeError, DoodleError) as error:
                raise DoodleError(f"{path}:{number}: malformed drawing: {error}") from error
            doodles.append(Doodle(word=word, strokes=strokes))
    return doodles


def placed_strokes(strokes: list[np.ndarray], size: int = 256,
                   margin: float = 0.1) -> list[np.ndarray]:
    """The strokes' vertices in the pixels of ``rasterize_strokes(strokes, size, ..., margin)``
    (float (K, 2) arrays, x right, y down, pixel centres at integers): the joint bounding box
    scaled uniformly so that its longer side spans ``size * (1 - 2 * margin)`` and centred.
    The strokes are taken as valid (``rasterize_strokes`` checks them)."""
    arrays = [np.asarray(stroke, dtype=np.float64) for stroke in strokes]
    points = np.concatenate(arrays)
    low, high = points.min(0), points.max(0)
    extent = max(float((high - low).max()), 1e-9)
    scale = size * (1.0 - 2.0 * margin) / extent if extent > 1e-6 else 1.0
    offset = (size - 1) / 2.0 - scale * (low + high) / 2.0
    return [stroke * scale + offset for stroke in arrays]


def rasterize_strokes(
    strokes: list[np.ndarray], size: int = 256, width: int = 3, margin: float = 0.1
) -> np.ndarray:
    """Draw strokes as dark anti-aliased lines on white, fitted to the canvas.

    The strokes' joint bounding box is scaled uniformly so that its longer side spans
    ``size * (1 - 2 * margin)`` pixels and centred; the aspect ratio is kept.

    Args:
        strokes: (K, 2) arrays of x, y vertices (any float or int dtype, y down); a stroke of
            one vertex is drawn as a dot.
        size: side of the square output, pixels.
        width: line thickness, pixels (>= 1).
        margin: free border on the longer side, as a fraction of ``size``, in [0, 0.5).

    Returns:
        (size, size) uint8 image, 255 background, 0 ink.

    Raises:
        DoodleError: no strokes, a stroke not of shape (K, 2) with K >= 1, non-finite vertices,
            or bad size, width or margin.
    """
    if size < 8 or width < 1 or not 0.0 <= margin < 0.5:
        raise DoodleError(f"need size >= 8, width >= 1, 0 <= margin < 0.5; got {size}, {width}, "
                          f"{margin}")
    if not strokes:
        raise DoodleError("no strokes to rasterise")
    arrays = [np.asarray(stroke, dtype=np.float64) for stroke in strokes]
    for stroke in arrays:
        if stroke.ndim != 2 or stroke.shape[1] != 2 or len(stroke) == 0:
            raise DoodleError(f"each stroke must be a (K, 2) array with K >= 1, got {stroke.shape}")
        if not np.isfinite(stroke).all():
            raise DoodleError("stroke vertices must be finite")
    image = np.full((size, size), 255, dtype=np.uint8)
    factor = 1 << _SHIFT
    lines = [np.round(stroke * factor).astype(np.int32)
             for stroke in placed_strokes(arrays, size, margin)]
    cv2.polylines(image, [line for line in lines if len(line) > 1], False, 0, width,
                  cv2.LINE_AA, _SHIFT)
    for line in lines:
        if len(line) == 1:
            cv2.circle(image, tuple(int(v) for v in line[0]), (width * factor) // 2, 0, -1,
                       cv2.LINE_AA, _SHIFT)
    return image
