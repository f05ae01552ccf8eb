"""From a raster sketch to the encoder's input, identically at training and at inference.

``prepare_sketch`` = ``load_image`` (decode, composite onto white, grayscale) + ``ink_mask``
(dark strokes on light paper) + ``normalize_sketch`` (crop to the ink, scale to a fixed size,
centre, redraw the strokes at a fixed width). So where and how big a person draws, and with
which pen, does not reach the encoder; the drawing's aspect ratio does.
"""

from __future__ import annotations

import io
from pathlib import Path

import cv2
import numpy as np
from PIL import Image, ImageOps, UnidentifiedImageError

MAX_SIDE = 4096
"""Largest accepted image side, pixels."""

MIN_INK_PIXELS = 30
"""Fewer ink pixels than this is a blank sketch."""

MIN_INK_EXTENT = 4
"""An ink bounding box whose longer side is shorter than this (pixels) is a blank sketch."""

MAX_INK_FRACTION = 0.6
"""More of the image than this as ink is not a line drawing (a photo, a filled page)."""

FILL_WIDTH = 0.08
"""Ink wider than this fraction of the drawing's size is a filled area, drawn by its outline."""

MIN_CONTRAST = 40
"""Ink must be at least this many gray levels darker than the paper, or there is no ink."""

_SIGNATURES = {"PNG": (b"\x89PNG\r\n\x1a\n",), "JPEG": (b"\xff\xd8\xff",)}
_KNOWN_OTHERS = {
    b"GIF87a": "GIF", b"GIF89a": "GIF", b"BM": "BMP", b"II*\x00": "TIFF", b"MM\x00*": "TIFF",
    b"%PDF": "PDF", b"<svg": "SVG", b"<?xml": "SVG/XML",
}


class SketchError(ValueError):
    """The input cannot be used as a sketch (not an image, unsupported, too large, ...)."""


class BlankSketchError(SketchError):
    """The sketch has (nearly) no ink."""


def _sniff(data: bytes) -> str:
    """The format of encoded image bytes, one of PNG, JPEG, WEBP, or SketchError."""
    for name, signatures in _SIGNATURES.items():
        if data.startswith(signatures):
            return name
    if len(data) >= 12 and data[:4] == b"RIFF" and data[8:12] == b"WEBP":
        return "WEBP"
    for signature, name in _KNOWN_OTHERS.items():
        if data.lstrip()[: len(signature)] == signature:
            raise SketchError(f"unsupported image format {name}; use PNG, JPEG or WebP")
    raise SketchError("not a PNG, JPEG or WebP image")


def _check_size(width: int, height: int) -> None:
    if width <= 0 or height <= 0:
        raise SketchError(f"the image is empty ({width}x{height} pixels)")
    if max(width, height) > MAX_SIDE:
        raise SketchError(f"the image is {width}x{height} pixels; at most {MAX_SIDE} per side")


def _decode(data: bytes) -> Image.Image:
    """Decode PNG/JPEG/WebP bytes (format sniffed from the content) into a loaded PIL image."""
    expected = _sniff(data)
    try:
        image = Image.open(io.BytesIO(data), formats=[expected])
        _check_size(*image.size)
        image.load()
    except SketchError:
        raise
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError,
            Image.DecompressionBombError) as error:
        raise SketchError(f"cannot decode the {expected} image: {error}") from error
    return ImageOps.exif_transpose(image) if expected == "JPEG" else image


def _pil_to_gray(image: Image.Image) -> np.ndarray:
    """A PIL image of any common mode as (H, W) uint8 gray, transparency composited on white."""
    _check_size(*image.size)
    if image.mode in ("I", "I;16", "I;16L", "I;16B", "I;16N"):
        # 16-bit grayscale (a 32-bit "I" image holding only 0-255 is taken as 8-bit).
        values = np.asarray(image, dtype=np.float64)
        scale = 255.0 / 65535.0 if image.mode != "I" or values.max() > 255 else 1.0
        return np.round(values * scale).clip(0, 255).astype(np.uint8)
    if image.mode == "F":
        raise SketchError("floating-point images are not supported; use 8- or 16-bit")
    has_alpha = image.mode in ("RGBA", "LA", "PA", "RGBa", "La") or (
        "transparency" in image.info)
    if has_alpha:
        rgba = image.convert("RGBA")
        white = Image.new("RGBA", rgba.size, (255, 255, 255, 255))
        image = Image.alpha_composite(white, rgba)
    return np.asarray(image.convert("L"), dtype=np.uint8)


def _array_to_gray(array: np.ndarray) -> np.ndarray:
    """An in-memory array as (H, W) uint8 gray; see load_image for what is accepted."""
    if array.ndim not in (2, 3) or (array.ndim == 3 and array.shape[2] not in (1, 3, 4)):
        raise SketchError(f"an image array must be (H, W), (H, W, 3) or (H, W, 4); got "
                          f"{array.shape}")
    _check_size(array.shape[1], array.shape[0])
    if array.dtype == np.bool_:
        if array.ndim != 2:
            raise SketchError("a boolean array must be an (H, W) ink mask")
        return np.where(array, 0, 255).astype(np.uint8)
    if array.dtype == np.uint8:
        pixels = array
    elif np.issubdtype(array.dtype, np.floating):
        if not np.isfinite(array).all() or array.min() < 0.0 or array.max() > 1.0:
            raise SketchError("a float image array must hold finite values in [0, 1]")
        pixels = np.round(array * 255.0).astype(np.uint8)
    else:
        raise SketchError(f"unsupported image array dtype {array.dtype}; use uint8, float in "
                          f"[0, 1] or bool")
    if pixels.ndim == 2:
        return np.ascontiguousarray(pixels)
    mode = {1: "L", 3: "RGB", 4: "RGBA"}[pixels.shape[2]]
    return _pil_to_gray(Image.fromarray(np.ascontiguousarray(pixels.squeeze(2) if mode == "L"
                                                             else pixels), mode))


def load_image(source: bytes | str | Path | Image.Image | np.ndarray) -> np.ndarray:
    """Read a sketch as a grayscale image.

    Args:
        source: encoded PNG, JPEG or WebP bytes, or a path to such a file (the format is
            sniffed from the content, not the name); or a PIL image of any common mode; or an
            array: (H, W) or (H, W, 3|4) uint8 (RGB order), the same as float in [0, 1], or an
            (H, W) bool ink mask (True = ink). Data URLs and base64 text are not decoded here.

    Returns:
        (H, W) uint8 gray image, 255 = white. Transparent pixels (RGBA, LA, P or L with a
        transparent colour) are composited onto white; JPEG EXIF orientation is applied.

    Raises:
        SketchError: unreadable file, not an image, a format other than PNG/JPEG/WebP, a
            side longer than MAX_SIDE pixels, or zero size.
    """
    if isinstance(source, bytes | bytearray | memoryview):
        return _pil_to_gray(_decode(bytes(source)))
    if isinstance(source, str | Path):
        try:
            data = Path(source).read_bytes()
        except OSError as error:
            raise SketchError(f"cannot read the sketch file {source}: {error}") from error
        return _pil_to_gray(_decode(data))
    if isinstance(source, Image.Image):
        return _pil_to_gray(source)
    if isinstance(source, np.ndarray):
        return _array_to_gray(source)
    raise SketchError(f"cannot read a sketch from a {type(source).__name__}; pass image bytes, "
                      f"a path, a PIL image or a numpy array")


def _check_gray(gray: np.ndarray) -> None:
    if not isinstance(gray, np.ndarray) or gray.ndim != 2 or gray.dtype != np.uint8:
        raise SketchError(f"expected an (H, W) uint8 gray image, got "
                          f"{getattr(gray, 'shape', None)} {getattr(gray, 'dtype', type(gray))}")
    if gray.size == 0:
        raise SketchError("the image is empty")


def _local_paper(gray: np.ndarray) -> np.ndarray:
    """The paper's brightness around each pixel, ignoring strokes: (H, W) uint8.

    Estimated on a copy about 64 pixels across: a 7 x 7 max filter removes strokes narrower
    than about a tenth of the image, a blur smooths the result.

    Args:
        gray: (H, W) uint8, dark ink on light paper.
    """
    height, width = gray.shape
    factor = 64.0 / max(height, width)
    small = gray
    if factor < 1.0:
        small = cv2.resize(gray, (max(1, round(width * factor)), max(1, round(height * factor))),
                           interpolation=cv2.INTER_AREA)
    paper = cv2.dilate(small, cv2.getStructuringElement(cv2.MORPH_RECT, (7, 7)))
    paper = cv2.blur(paper, (7, 7), borderType=cv2.BORDER_REPLICATE)
    if paper.shape != gray.shape:
        paper = cv2.resize(paper, (width, height), interpolation=cv2.INTER_LINEAR)
    return paper


def _order_statistics(gray: np.ndarray, ranks: list[int]) -> list[int]:
    """The gray levels of an (H, W) uint8 image at the given 0-based ranks (ascending)."""
    cumulative = np.cumsum(np.bincount(gray.ravel(), minlength=256))
    return [int(np.searchsorted(cumulative, rank, side="right")) for rank in ranks]


def ink_mask(gray: np.ndarray) -> np.ndarray:
    """Which pixels are ink: dark strokes on light paper.

    1. Polarity: the image border is mostly paper, so if its median is darker than the middle
       of the image's range, the image is light strokes on dark (a dark-mode sketch pad, chalk
       on a board) and is inverted.
    2. Levels: paper = the 90th percentile, ink = a low order statistic (about the 200th darkest
       pixel in 10^6, at least the 15th), so that a thin drawing on a large page has one. If they
       are less than MIN_CONTRAST gray levels apart, there is no ink. The threshold is their
       midpoint; JPEG ringing and anti-aliasing sit well away from it.
    3. Shading: where the paper around a pixel (see ``_local_paper``) is darker than the paper
       level but still lighter than the threshold (a shadow, a vignette, uneven grey paper), it
       is brightened to the paper level first. Regions darker than the threshold over a wide
       area stay dark: they are ink (a filled area, or a photo, which normalize_sketch rejects).

    Args:
        gray: (H, W) uint8 gray image.

    Returns:
        (H, W) bool, True = ink. All False when there is no contrast.

    Raises:
        SketchError: ``gray`` is not an (H, W) uint8 array.
    """
    _check_gray(gray)
    n = gray.size
    rank = max(MIN_INK_PIXELS // 2, n // 5000)
    low, high = _order_statistics(gray, [rank, n - 1 - rank])
    if high - low < MIN_CONTRAST:
        return np.zeros(gray.shape, dtype=bool)
    ring = max(1, min(gray.shape) // 50)
    border = np.concatenate([gray[:ring].ravel(), gray[-ring:].ravel(),
                             gray[:, :ring].ravel(), gray[:, -ring:].ravel()])
    if np.median(border) < (low + high) / 2.0:
        gray = 255 - gray
    ink, paper = _order_statistics(gray, [rank, (9 * n) // 10])
    if paper - ink < MIN_CONTRAST:
        return np.zeros(gray.shape, dtype=bool)
    threshold = (paper + ink) / 2.0
    local = _local_paper(gray)
    shaded = (local < paper) & (local > threshold)
    if not shaded.any():
        return gray < threshold
    gain = np.where(shaded, paper / np.maximum(local, 1).astype(np.float32), np.float32(1.0))
    return gray * gain < threshold


def _as_mask(gray_or_mask: np.ndarray) -> np.ndarray:
    if not isinstance(gray_or_mask, np.ndarray) or gray_or_mask.ndim != 2:
        raise SketchError(f"expected an (H, W) gray image or ink mask, got "
                          f"{getattr(gray_or_mask, 'shape', type(gray_or_mask))}")
    if gray_or_mask.dtype == np.bool_:
        return gray_or_mask
    if gray_or_mask.dtype == np.uint8:
        return ink_mask(gray_or_mask)
    raise SketchError(f"expected a uint8 gray image or a bool ink mask, got {gray_or_mask.dtype}")


def normalize_sketch(
    gray_or_mask: np.ndarray, size: int = 256, margin: float = 0.1,
    stroke_px: float | None = 2.0,
) -> np.ndarray:
    """Crop a sketch to its ink, scale it to a fixed size, centre it, redraw its strokes.

    The ink's bounding box is scaled uniformly (aspect kept) so its longer side spans
    ``size * (1 - 2 * margin)`` pixels, and centred. With ``stroke_px`` the strokes are thinned
    to their centre lines and redrawn anti-aliased at that width, so a thin pen and a fat marker
    give the same input (a filled area becomes its outline); the box is then the centre lines'
    box.

    Args:
        gray_or_mask: (H, W) uint8 gray image (dark ink on light, passed through ``ink_mask``)
            or (H, W) bool ink mask.
        size: side of the square output, pixels (>= 16).
        margin: free border on the longer side, fraction of ``size``, in [0, 0.45].
        stroke_px: stroke width of the output in pixels (> 0), or None to keep the strokes'
            own, scaled width.

    Returns:
        (size, size) float32 in [0, 1], 1 = ink, 0 = paper.

    Raises:
        BlankSketchError: fewer than MIN_INK_PIXELS ink pixels, or an ink box smaller than
            MIN_INK_EXTENT pixels.
        SketchError: more than MAX_INK_FRACTION of the image is ink (a photo or an inverted
            image), a bad input array, or bad ``size``, ``margin`` or ``stroke_px``.
    """
    if size < 16 or not 0.0 <= margin <= 0.45 or (stroke_px is not None and stroke_px <= 0):
        raise SketchError(f"need size >= 16, 0 <= margin <= 0.45, stroke_px > 0 or None; got "
                          f"{size}, {margin}, {stroke_px}")
    mask = _as_mask(gray_or_mask)
    count = int(np.count_nonzero(mask))
    if count < MIN_INK_PIXELS:
        raise BlankSketchError(f"the sketch is blank ({count} ink pixels)")
    if count > MAX_INK_FRACTION * mask.size:
        raise SketchError(f"{100.0 * count / mask.size:.0f}% of the image is ink; expected dark "
                          f"line strokes on light paper, not a photo or a filled image")
    ink8 = mask.view(np.uint8)
    x0, y0, width, height = cv2.boundingRect(ink8)
    if max(width, height) < MIN_INK_EXTENT:
        raise BlankSketchError(f"the sketch is blank (its ink spans {width}x{height} pixels)")
    span = size * (1.0 - 2.0 * margin)
    scale = span / max(width, height)
    crop = ink8[y0:y0 + height, x0:x0 + width]
    if scale < 1.0:
        # Thicken thin strokes so that they keep about one pixel of coverage when shrunk.
        grow = int(np.ceil(1.0 / scale)) | 1
        crop = cv2.dilate(crop, cv2.getStructuringElement(cv2.MORPH_RECT, (grow, grow)))
    target = (max(1, round(width * scale)), max(1, round(height * scale)))
    interpolation = cv2.INTER_AREA if scale < 1.0 else cv2.INTER_LINEAR
    coverage = cv2.resize(crop.astype(np.float32), target, interpolation=interpolation)
    if stroke_px is None:
        return _paste_centred(np.clip(coverage, 0.0, 1.0), size)
    return _redraw(coverage >= 0.5, size, span, stroke_px)


def _paste_centred(image: np.ndarray, size: int) -> np.ndarray:
    """Place an (h, w) float32 image with h, w <= size in the middle of a zero canvas."""
    canvas = np.zeros((size, size), dtype=np.float32)
    height, width = image.shape
    top, left = (size - height) // 2, (size - width) // 2
    canvas[top:top + height, left:left + width] = image
    return canvas


def _redraw(strokes: np.ndarray, size: int, span: float, stroke_px: float) -> np.ndarray:
    """Thin (h, w) bool strokes to centre lines, fit those to the canvas, draw at stroke_px.

    The centre lines' distance field is warped onto the canvas (so the strokes stay connected
    whatever the scale) and turned into anti-aliased ink of the requested width.
    """
    pad = 2
    padded = cv2.copyMakeBorder(strokes.view(np.uint8) * np.uint8(255), pad, pad, pad, pad,
                                cv2.BORDER_CONSTANT, value=0)
    # Filled areas (wider than FILL_WIDTH of the drawing) are hollowed to a band along their
    # outline, whose centre line is then the outline; thinner marker strokes stay strokes.
    side = 2 * round(FILL_WIDTH * span / 2.0) + 1
    core = cv2.erode(padded, cv2.getStructuringElement(cv2.MORPH_RECT, (side, side)))
    if core.any():
        padded[core > 0] = 0
    skeleton = cv2.ximgproc.thinning(padded)
    left, top, box_w, box_h = cv2.boundingRect(skeleton)
    scale = span / max(box_w - 1, box_h - 1, 1)
    centre = np.array([left + (box_w - 1) / 2.0, top + (box_h - 1) / 2.0])
    # Map canvas pixel -> skeleton pixel: p_skel = (p_canvas - size/2 + 0.5) / scale + centre.
    inverse = np.array([[1.0 / scale, 0.0, centre[0] - (size / 2.0 - 0.5) / scale],
                        [0.0, 1.0 / scale, centre[1] - (size / 2.0 - 0.5) / scale]])
    return _draw_centre_lines(skeleton, inverse, scale, (size, size), stroke_px)


def _draw_centre_lines(skeleton: np.ndarray, inverse: np.ndarray, scale: float,
                       size: tuple[int, int], stroke_px: float) -> np.ndarray:
    """Centre lines (uint8, nonzero on the lines) drawn on a (width, height) ``size`` canvas
    at ``stroke_px``, anti-aliased: ``inverse`` (2, 3) maps a canvas pixel to a line pixel,
    ``scale`` canvas pixels per line pixel. The lines' distance field is warped, so they stay
    connected whatever the scale."""
    distance = cv2.distanceTransform(np.uint8(skeleton == 0), cv2.DIST_L2, 5)
    warped = cv2.warpAffine(distance, inverse, size,
                            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                            borderMode=cv2.BORDER_CONSTANT, borderValue=float(max(size)))
    return np.clip(stroke_px / 2.0 + 0.5 - warped * scale, 0.0, 1.0).astype(np.float32)


def redraw_in_view(strokes: np.ndarray, forward: np.ndarray, size: tuple[int, int],
                   stroke_px: float = 2.0) -> np.ndarray:
    """(H, W) bool strokes thinned and drawn in another view, as ``prepare_sketch`` draws.

    Args:
        strokes: (H, W) bool ink.
        forward: (2, 3) affine map from a strokes pixel (x, y) to a pixel of the new view, a
            similarity (a uniform scale, a rotation and a shift).
        size: (width, height) of the new view.
        stroke_px: the width the lines are drawn at.

    Returns:
        (height, width) float32, 1 = ink.
    """
    skeleton = cv2.ximgproc.thinning(strokes.view(np.uint8) * np.uint8(255))
    scale = float(np.sqrt(abs(np.linalg.det(np.asarray(forward, dtype=np.float64)[:, :2]))))
    inverse = cv2.invertAffineTransform(np.asarray(forward, dtype=np.float64))
    return _draw_centre_lines(skeleton, inverse, scale, size, stroke_px)


def prepare_sketch(source: bytes | str | Path | Image.Image | np.ndarray) -> np.ndarray:
    """The encoder's input from any sketch source: load, threshold, normalise.

    Args:
        source: anything ``load_image`` accepts.

    Returns:
        (256, 256) float32 in [0, 1], 1 = ink; see ``normalize_sketch``.

    Raises:
        SketchError: the source is unusable (see ``load_image`` and ``normalize_sketch``).
        BlankSketchError: the sketch has no ink.
    """
    return normalize_sketch(load_image(source))


def strokes_box(prepared: np.ndarray) -> tuple[np.ndarray, int, int, int, int] | None:
    """``prepare_sketch``'s strokes (a bool (256, 256) mask) and their box (top, bottom, left,
    right, inclusive pixel rows and columns), or None when there are none: where the sketch
    readers (``read_legs``, ``read_arms``) measure shares of the box from."""
    strokes = np.asarray(prepared) > 0.5
    rows, cols = np.nonzero(strokes)
    if len(rows) == 0:
        return None
    return strokes, int(rows.min()), int(rows.max()), int(cols.min()), int(cols.max())
