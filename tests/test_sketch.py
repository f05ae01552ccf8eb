"""Tests of sketch loading, thresholding, normalisation, augmentation and doodle loading."""

from __future__ import annotations

import io
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from sketch2cloth.sketch.augment import AugmentConfig, augment_sketch
from sketch2cloth.sketch.doodles import (
    Doodle,
    DoodleError,
    load_quickdraw,
    placed_strokes,
    rasterize_strokes,
)
from sketch2cloth.sketch.preprocess import (
    MAX_SIDE,
    BlankSketchError,
    SketchError,
    ink_mask,
    load_image,
    normalize_sketch,
    prepare_sketch,
)
from sketch2cloth.sketch.silhouette import row_runs, true_runs

DOODLES = Path(__file__).resolve().parents[2] / "shared" / "data" / "doodles-dev"

# A front-view t-shirt silhouette on a 256 x 256 canvas (x, y pixels).
TSHIRT = np.array([[100, 40], [118, 52], [138, 52], [156, 40], [200, 58], [232, 112],
                   [200, 128], [186, 104], [186, 224], [70, 224], [70, 104], [56, 128],
                   [24, 112], [56, 58]], dtype=np.float64)
NECKLINE = np.array([[100, 40], [110, 62], [128, 70], [146, 62], [156, 40]], dtype=np.float64)


def draw_tshirt(shape: tuple[int, int] = (256, 256), scale: float = 1.0,
                offset: tuple[float, float] = (0.0, 0.0), width: int = 2,
                ink: int = 0, paper: int = 255) -> np.ndarray:
    """The t-shirt outline and neckline as (H, W) uint8, placed at offset + scale * TSHIRT."""
    image = np.full(shape, paper, dtype=np.uint8)
    lines = [np.round((points * scale + offset) * 16).astype(np.int32)
             for points in (TSHIRT, NECKLINE)]
    cv2.polylines(image, lines[:1], True, ink, width, cv2.LINE_AA, 4)
    cv2.polylines(image, lines[1:], False, ink, width, cv2.LINE_AA, 4)
    return image


TROUSERS = np.array([[84, 22], [172, 22], [178, 70], [192, 150], [206, 232], [152, 236],
                     [130, 104], [126, 104], [104, 236], [50, 232], [64, 150], [78, 70]],
                    dtype=np.float64)


def contour_maps(silhouette: np.ndarray = TSHIRT) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Synthetic ContourMaps: (outline, interior, mask), three (256, 256) bool arrays."""
    mask = np.zeros((256, 256), dtype=np.uint8)
    cv2.fillPoly(mask, [silhouette.astype(np.int32)], 1)
    outline = cv2.morphologyEx(mask, cv2.MORPH_GRADIENT, np.ones((3, 3), np.uint8)) > 0
    interior = np.zeros_like(mask)
    cv2.polylines(interior, [NECKLINE.astype(np.int32),
                             np.array([[128, 80], [128, 200]], dtype=np.int32)], False, 1, 2)
    return outline, (interior > 0) & (mask > 0) & ~outline, mask > 0


def encode(image: Image.Image, fmt: str, **options) -> bytes:
    buffer = io.BytesIO()
    image.save(buffer, format=fmt, **options)
    return buffer.getvalue()


def chamfer(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Mean and max distance (pixels) from each ink pixel (> 0.5) of one image to the other's."""
    distances = []
    for source, target in ((a, b), (b, a)):
        field = cv2.distanceTransform(np.uint8(target <= 0.5), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        distances.append(field[source > 0.5])
    both = np.concatenate(distances)
    return float(both.mean()), float(both.max())


def iou(a: np.ndarray, b: np.ndarray) -> float:
    a, b = a > 0.5, b > 0.5
    return float((a & b).sum() / (a | b).sum())


# --- load_image ---------------------------------------------------------------------------

@pytest.mark.parametrize("fmt, options", [("PNG", {}), ("JPEG", {"quality": 90}),
                                          ("WEBP", {"lossless": True})])
def test_load_image_decodes_png_jpeg_webp_bytes(fmt, options):
    drawing = draw_tshirt(shape=(200, 300), scale=0.7)
    gray = load_image(encode(Image.fromarray(drawing), fmt, **options))
    assert gray.shape == (200, 300) and gray.dtype == np.uint8
    assert np.abs(gray.astype(int) - drawing).mean() < 3.0


def test_load_image_composites_transparency_onto_white():
    rgba = np.zeros((64, 64, 4), dtype=np.uint8)  # transparent black everywhere...
    rgba[20:40, 30:34] = (0, 0, 0, 255)  # ...but one opaque black stroke
    gray = load_image(encode(Image.fromarray(rgba, "RGBA"), "PNG"))
    assert gray[0, 0] == 255 and gray[30, 31] == 0
    assert (gray == 255).sum() == 64 * 64 - 20 * 4

    la = Image.fromarray(rgba[..., [0, 3]], "LA")
    assert load_image(encode(la, "PNG"))[0, 0] == 255
    palette = Image.fromarray(np.where(rgba[..., 3] > 0, 1, 0).astype(np.uint8), "P")
    palette.putpalette([0, 0, 0, 0, 0, 0])  # both entries black, index 0 transparent
    palette.info["transparency"] = 0
    gray = load_image(encode(palette, "PNG", transparency=0))
    assert gray[0, 0] == 255 and gray[30, 31] == 0


def test_load_image_sniffs_content_not_name(tmp_path):
    path = tmp_path / "sketch.gif"  # a PNG with a misleading name
    path.write_bytes(encode(Image.fromarray(draw_tshirt()), "PNG"))
    assert load_image(path).shape == (256, 256)
    assert load_image(str(path)).shape == (256, 256)
    gif = tmp_path / "sketch.png"  # a GIF with a misleading name
    gif.write_bytes(encode(Image.fromarray(draw_tshirt()), "GIF"))
    with pytest.raises(SketchError, match="GIF"):
        load_image(gif)


@pytest.mark.parametrize("fmt, name", [("GIF", "GIF"), ("BMP", "BMP"), ("TIFF", "TIFF")])
def test_load_image_rejects_other_formats(fmt, name):
    with pytest.raises(SketchError, match=f"unsupported image format {name}"):
        load_image(encode(Image.fromarray(draw_tshirt()), fmt))


@pytest.mark.parametrize("data", [b"", b"hello, world", b"\x89PNG\r\n\x1a\n" + b"\x00" * 64,
                                  b"\xff\xd8\xff\xe0 truncated"])
def test_load_image_rejects_garbage(data):
    with pytest.raises(SketchError):
        load_image(data)


def test_load_image_rejects_oversized_and_empty():
    big = Image.new("L", (MAX_SIDE + 1, 8), 255)
    with pytest.raises(SketchError, match="at most 4096"):
        load_image(encode(big, "PNG"))
    with pytest.raises(SketchError, match="at most 4096"):
        load_image(np.full((8, MAX_SIDE + 1), 255, dtype=np.uint8))
    with pytest.raises(SketchError, match="empty"):
        load_image(np.zeros((0, 10), dtype=np.uint8))
    with pytest.raises(SketchError):
        load_image(12345)
    with pytest.raises(SketchError, match="cannot read"):
        load_image(Path("/nonexistent/sketch.png"))


def test_load_image_accepts_arrays():
    drawing = draw_tshirt()
    rgb = np.repeat(drawing[..., None], 3, axis=2)
    assert np.array_equal(load_image(rgb), drawing)
    assert np.array_equal(load_image(drawing / 255.0), drawing)
    mask = drawing < 128
    assert np.array_equal(load_image(mask) == 0, mask)
    with pytest.raises(SketchError, match="dtype"):
        load_image(drawing.astype(np.int64))


# --- ink_mask -----------------------------------------------------------------------------

def test_ink_mask_on_noisy_jpeg_of_grey_paper():
    rng = np.random.default_rng(0)
    clean = draw_tshirt(shape=(300, 300), width=3, ink=60, paper=190)
    truth = draw_tshirt(shape=(300, 300), width=3) < 128
    noisy = np.clip(clean + rng.normal(0, 12, clean.shape), 0, 255).astype(np.uint8)
    gray = load_image(encode(Image.fromarray(noisy), "JPEG", quality=35))
    mask = ink_mask(gray)
    assert iou(mask, truth) > 0.75
    near = cv2.dilate(truth.view(np.uint8), np.ones((5, 5), np.uint8)) > 0
    assert (mask & ~near).sum() == 0  # no speckle away from the strokes


def test_ink_mask_handles_shading_and_inversion():
    truth = draw_tshirt(width=3) < 128
    drawing = draw_tshirt(width=3).astype(np.float64)
    shade = np.linspace(1.0, 0.55, 256)[None, :]  # the page darkens to the right
    shaded = np.round(drawing * shade).astype(np.uint8)
    assert iou(ink_mask(shaded), truth) > 0.8
    assert iou(ink_mask(255 - draw_tshirt(width=3)), truth) > 0.95  # light on dark


def test_ink_mask_without_contrast_is_empty():
    rng = np.random.default_rng(1)
    flat = np.clip(200 + rng.normal(0, 5, (128, 128)), 0, 255).astype(np.uint8)
    assert not ink_mask(flat).any()
    faint = draw_tshirt(ink=235, paper=250)
    assert not ink_mask(faint).any()
    with pytest.raises(SketchError):
        ink_mask(np.zeros((4, 4), dtype=np.float32))


def test_ink_mask_keeps_filled_areas():
    image = np.full((256, 256), 255, dtype=np.uint8)
    cv2.fillPoly(image, [TSHIRT.astype(np.int32)], 0)
    mask = ink_mask(image)
    assert mask[150, 128] and mask.sum() > 0.95 * (image == 0).sum()


# --- normalize_sketch ---------------------------------------------------------------------

@pytest.mark.parametrize("shape, scale, offset, width", [
    ((400, 300), 0.5, (20.0, 150.0), 2),
    ((600, 800), 2.0, (200.0, 60.0), 3),
    ((600, 800), 2.0, (200.0, 60.0), 12),
    ((1000, 1000), 3.5, (50.0, 50.0), 5),
    ((256, 256), 0.3, (150.0, 20.0), 1),
])
def test_normalize_is_translation_scale_and_pen_invariant(shape, scale, offset, width):
    reference = normalize_sketch(draw_tshirt())
    moved = normalize_sketch(draw_tshirt(shape, scale, offset, width))
    assert moved.shape == (256, 256) and moved.dtype == np.float32
    assert 0.0 <= moved.min() and moved.max() <= 1.0
    # 2 px lines: pixel IoU is dominated by sub-pixel offsets, so compare ink positions.
    mean, worst = chamfer(reference, moved)
    assert mean < 1.0 and worst < 4.0


@pytest.mark.parametrize("shape, scale, offset", [((400, 300), 0.5, (20.0, 150.0)),
                                                   ((900, 700), 3.0, (0.0, 100.0))])
def test_normalize_filled_shapes_overlap(shape, scale, offset):
    def filled(shape, scale, offset):
        image = np.full(shape, 255, dtype=np.uint8)
        cv2.fillPoly(image, [np.round((TSHIRT * scale + offset) * 16).astype(np.int32)], 0,
                     cv2.LINE_AA, 4)
        return image
    reference = normalize_sketch(filled((256, 256), 1.0, (0.0, 0.0)), stroke_px=None)
    moved = normalize_sketch(filled(shape, scale, offset), stroke_px=None)
    assert iou(reference, moved) > 0.95


@pytest.mark.parametrize("width, height", [(200, 50), (40, 180), (120, 120)])
def test_normalize_keeps_aspect_and_margin(width, height):
    image = np.full((300, 300), 255, dtype=np.uint8)
    cv2.rectangle(image, (37, 61), (37 + width, 61 + height), 0, 2)
    out = normalize_sketch(image, size=256, margin=0.1)
    ys, xs = np.nonzero(out > 0.5)
    span_x, span_y = xs.max() - xs.min(), ys.max() - ys.min()
    assert max(span_x, span_y) == pytest.approx(0.8 * 256, abs=3)
    assert span_x / span_y == pytest.approx(width / height, rel=0.05)
    assert abs((xs.max() + xs.min()) / 2 - 127.5) <= 1.0
    assert abs((ys.max() + ys.min()) / 2 - 127.5) <= 1.0


def test_normalize_redraws_at_fixed_width():
    thin = normalize_sketch(draw_tshirt(width=1), stroke_px=3.0)
    fat = normalize_sketch(draw_tshirt(width=9), stroke_px=3.0)
    assert abs(thin.sum() - fat.sum()) < 0.08 * thin.sum()
    raw_thin = normalize_sketch(draw_tshirt(width=1), stroke_px=None)
    raw_fat = normalize_sketch(draw_tshirt(width=9), stroke_px=None)
    assert raw_fat.sum() > 3 * raw_thin.sum()


def test_normalize_draws_filled_areas_as_outlines():
    filled = np.full((300, 300), 255, dtype=np.uint8)
    cv2.fillPoly(filled, [(TSHIRT + 20).astype(np.int32)], 0)
    outline = np.full((256, 256), 255, dtype=np.uint8)
    cv2.polylines(outline, [TSHIRT.astype(np.int32)], True, 0, 2)
    mean, _ = chamfer(normalize_sketch(filled), normalize_sketch(outline))
    assert mean < 2.5


def test_normalize_rejects_blank_and_all_ink():
    with pytest.raises(BlankSketchError):
        normalize_sketch(np.full((256, 256), 255, dtype=np.uint8))
    dot = np.full((256, 256), 255, dtype=np.uint8)
    dot[100:103, 100:103] = 0
    with pytest.raises(BlankSketchError):
        normalize_sketch(dot)
    speck = np.zeros((256, 256), dtype=bool)
    speck[10:60:10, 10:60:10] = True  # 25 pixels
    with pytest.raises(BlankSketchError):
        normalize_sketch(speck)
    with pytest.raises(SketchError, match="ink") as info:
        normalize_sketch(np.ones((256, 256), dtype=bool))
    assert not isinstance(info.value, BlankSketchError)
    photo_like = np.full((256, 256), 255, dtype=np.uint8)
    photo_like[20:236, 20:236] = 30  # a dark filled page with a light border
    with pytest.raises(SketchError, match="ink"):
        normalize_sketch(photo_like)
    with pytest.raises(SketchError):
        normalize_sketch(np.zeros((256, 256), dtype=np.float64))


def test_prepare_sketch_from_png_bytes():
    data = encode(Image.fromarray(draw_tshirt((480, 640), 1.5, (100.0, 40.0), 4)), "PNG")
    out = prepare_sketch(data)
    assert out.shape == (256, 256) and out.dtype == np.float32
    assert chamfer(out, normalize_sketch(draw_tshirt()))[0] < 1.0
    with pytest.raises(BlankSketchError):
        prepare_sketch(encode(Image.new("RGB", (300, 200), "white"), "JPEG"))


# --- augment_sketch -----------------------------------------------------------------------

@pytest.mark.parametrize("p_doodle", [0.0, 1.0])
def test_augment_output_and_determinism(p_doodle):
    outline, interior, mask = contour_maps()
    images = [augment_sketch(outline, interior, mask, np.random.default_rng(seed), p_doodle)
              for seed in (7, 7, 8)]
    for image in images:
        assert image.shape == (256, 256) and image.dtype == np.uint8
        assert (image < 128).sum() > 200  # ink present
        normalize_sketch(image)  # and usable by the trainer's next step
    assert np.array_equal(images[0], images[1])
    assert not np.array_equal(images[0], images[2])


def test_augment_is_varied_and_keeps_the_garment():
    rng = np.random.default_rng(3)
    targets = [normalize_sketch(outline | interior)
               for outline, interior, _ in (contour_maps(TSHIRT), contour_maps(TROUSERS))]
    for index, silhouette in enumerate((TSHIRT, TROUSERS)):
        outline, interior, mask = contour_maps(silhouette)
        images = [augment_sketch(outline, interior, mask, rng) for _ in range(30)]
        normalised = [normalize_sketch(image) for image in images]
        # Each augmented sketch is nearer its own garment than the other one...
        nearer = [chamfer(image, targets[index])[0] < chamfer(image, targets[1 - index])[0]
                  for image in normalised]
        assert np.mean(nearer) > 0.9
        # ...but they differ from each other, in shape and in stroke width.
        pairs = [chamfer(normalised[i], normalised[i + 1])[0] for i in range(29)]
        assert np.mean(pairs) > 1.5
        widths = [float(np.mean(cv2.distanceTransform(np.uint8(image < 128), cv2.DIST_L2, 3)[
            image < 128])) for image in images]
        assert max(widths) > 2.0 * min(widths)


def test_fold_lines_rise_from_the_hem_inside_the_silhouette():
    from sketch2cloth.sketch.augment import fold_lines

    _, _, mask = contour_maps(TROUSERS)
    config = AugmentConfig(folds=(4, 4), fold_length=(0.2, 0.3), fold_kinds=(1, 0, 0, 0))
    folds = fold_lines(mask, np.random.default_rng(5), config)
    assert folds.any() and not (folds & ~mask).any()  # ink only inside the silhouette
    assert np.array_equal(folds, fold_lines(mask, np.random.default_rng(5), config))
    rows = np.flatnonzero(mask.any(axis=1))
    height = rows[-1] - rows[0]
    # Each fold starts at a lower edge of the silhouette (the hem, or the crotch of trousers):
    # just below its lowest pixel is paper...
    count, label_map, stats, _ = cv2.connectedComponentsWithStats(folds.view(np.uint8))
    for k in range(1, count):
        ys, xs = np.nonzero(label_map == k)
        y, x = ys.max(), xs[ys.argmax()]
        assert not mask[y + 1:y + 6, x].all()
    # ...and no fold is longer than its longest allowed length.
    assert (stats[1:, cv2.CC_STAT_HEIGHT] <= 0.3 * height + 3).all()
    # The clean regime adds them when asked, and they survive into the sketch.
    outline, interior, mask = contour_maps(TROUSERS)
    pen = dict(stroke_width=(2, 2), p_antialias=0.0, p_interior_clean=0.0, folds=(6, 6))
    plain, folded = ([(augment_sketch(outline, interior, mask, np.random.default_rng(s), 0.0,
                                      AugmentConfig(p_folds=p, **pen)) < 128).sum()
                      for s in range(8)] for p in (0.0, 1.0))
    assert np.mean(folded) > 1.1 * np.mean(plain)
    with pytest.raises(SketchError):
        AugmentConfig(p_folds=1.5)
    with pytest.raises(SketchError):
        AugmentConfig(fold_kinds=(0, 0, 0, 0))


def test_fold_kinds_hang_float_and_wrinkle_where_real_drapes_do():
    from sketch2cloth.sketch.augment import fold_lines

    _, _, mask = contour_maps(TROUSERS)
    rows = np.flatnonzero(mask.any(axis=1))
    cols = np.flatnonzero(mask.any(axis=0))
    top, height = rows[0], rows[-1] - rows[0]

    def folds(kinds, length=(0.2, 0.3), count=6, seed=3):
        config = AugmentConfig(folds=(count, count), fold_length=length, fold_kinds=kinds)
        return fold_lines(mask, np.random.default_rng(seed), config)

    hanging = folds((0, 1, 0, 0))
    assert hanging.any() and np.median(np.flatnonzero(hanging.any(axis=1))) < top + height / 2
    # Floating folds touch neither the lower edge nor, being short, the upper one.
    floating = folds((0, 0, 1, 0))
    lowest = np.array([np.flatnonzero(mask[:, x])[-1] for x in np.flatnonzero(floating.any(0))])
    ends = np.array([np.flatnonzero(floating[:, x])[-1] for x in np.flatnonzero(floating.any(0))])
    assert (lowest - ends > 0.03 * height).mean() > 0.9
    # Wrinkles are short strokes that start at the silhouette's sides.
    wrinkles = folds((0, 0, 0, 1), length=(0.5, 0.5))
    count, label_map, stats, _ = cv2.connectedComponentsWithStats(wrinkles.view(np.uint8))
    assert count > 1 and (stats[1:, cv2.CC_STAT_HEIGHT] < 0.1 * height).all()
    # Every wrinkle has ink within 4 px of the background beside it.
    edge = cv2.dilate((~mask).view(np.uint8), np.ones((9, 9), np.uint8)).astype(bool)
    assert all((edge & (label_map == k)).any() for k in range(1, count))
    assert cols[0] < np.flatnonzero(wrinkles.any(axis=0)).mean() < cols[-1]


def test_the_doodle_regime_draws_folds_only_with_the_interior():
    outline, interior, mask = contour_maps(TROUSERS)
    pen = dict(stroke_width=(2, 2), p_antialias=0.0, folds=(9, 9), fold_length=(0.5, 0.8))
    off = AugmentConfig(p_folds=1.0, p_interior_doodle=0.0, **pen)
    with_folds = AugmentConfig(p_folds=1.0, p_interior_doodle=1.0, **pen)
    without = AugmentConfig(p_folds=0.0, p_interior_doodle=1.0, **pen)
    ink = {name: [(augment_sketch(outline, interior, mask, np.random.default_rng(s), 1.0,
                                  config=c) < 128).sum() for s in range(12)]
           for name, c in (("off", off), ("folds", with_folds), ("plain", without))}
    assert np.mean(ink["folds"]) > np.mean(ink["plain"]) > 0
    assert np.mean(ink["off"]) < np.mean(ink["folds"])


def test_doodle_regime_simplifies_the_interior():
    outline, interior, mask = contour_maps()
    inside = cv2.erode(mask.view(np.uint8), np.ones((15, 15), np.uint8)) > 0
    # No geometric change, so that the garment's inside stays where it is.
    still = {"aspect": 0.0, "rotation_deg": 0.0, "scale": (1.0, 1.0), "shift": 0.0,
             "clean_wobble": 0.0, "proportion_warp": 0.0}

    def inside_ink(p_doodle: float, config: AugmentConfig) -> float:
        rng = np.random.default_rng(11)
        images = [augment_sketch(outline, interior, mask, rng, p_doodle, config)
                  for _ in range(30)]
        return float(np.mean([((image < 128) & inside).sum() / max(1, (image < 128).sum())
                              for image in images]))

    doodle = inside_ink(1.0, AugmentConfig(**still))
    clean = inside_ink(0.0, AugmentConfig(p_interior_clean=1.0, **still))
    assert doodle < 0.5 * clean


def test_doodle_regime_uses_few_straight_strokes():
    outline, interior, mask = contour_maps()
    config = AugmentConfig(rdp_tolerance=(6.0, 6.0), stroke_width=(1, 1), p_antialias=0.0,
                           vertex_jitter=0.0, doodle_wobble=0.0, proportion_warp=0.0,
                           p_interior_doodle=0.0, end_offset=(0.0, 0.0), p_drop_stroke=0.0)
    image = augment_sketch(outline, interior, mask, np.random.default_rng(0), 1.0, config)
    ink = image < 128
    contours, _ = cv2.findContours(ink.view(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    vertices = sum(len(cv2.approxPolyDP(c, 2.0, True)) for c in contours)
    assert 8 <= vertices <= 60  # a simplified polygon, not the 700-pixel contour


def test_augment_rejects_bad_maps():
    outline, interior, mask = contour_maps()
    rng = np.random.default_rng(0)
    with pytest.raises(SketchError, match="shape"):
        augment_sketch(outline, interior[:100], mask, rng)
    with pytest.raises(BlankSketchError):
        augment_sketch(np.zeros_like(outline), interior, np.zeros_like(mask), rng)
    with pytest.raises(SketchError, match="p_doodle"):
        augment_sketch(outline, interior, mask, rng, p_doodle=1.5)
    with pytest.raises(SketchError, match="stroke_width"):
        AugmentConfig(stroke_width=(4, 2))
    with pytest.raises(SketchError, match="p_antialias"):
        AugmentConfig(p_antialias=2.0)


# --- doodles ------------------------------------------------------------------------------

@pytest.mark.skipif(not DOODLES.is_dir(), reason="shared/data/doodles-dev not present")
def test_dev_doodles_load_and_rasterise():
    files = sorted(DOODLES.glob("*.ndjson"))
    assert len(files) == 5
    for path in files:
        doodles = load_quickdraw(path)
        assert len(doodles) == 5
        for doodle in doodles:
            assert doodle.word.replace(" ", "-") in path.stem or path.stem in doodle.word
            assert all(s.ndim == 2 and s.shape[1] == 2 for s in doodle.strokes)
            image = rasterize_strokes(doodle.strokes)
            assert image.shape == (256, 256) and image.dtype == np.uint8
            ys, xs = np.nonzero(image < 128)
            assert len(xs) > 300
            assert max(xs.max() - xs.min(), ys.max() - ys.min()) == pytest.approx(205 + 3, abs=3)
            prepare_sketch(image)


def test_rasterize_fits_and_keeps_aspect():
    strokes = [np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]]), np.array([[10.0, 40.0]])]
    image = rasterize_strokes(strokes, size=128, width=1, margin=0.0)
    ys, xs = np.nonzero(image < 128)
    assert xs.min() <= 1 and xs.max() >= 126  # the long side spans the canvas
    scale = 128 / 100
    assert (ys.max() - ys.min()) == pytest.approx(50 * scale, abs=1.5)
    assert image[round(63.5 + (40 - 25) * scale), round(-0.5 + 10 * scale)] < 128  # the dot
    with pytest.raises(DoodleError):
        rasterize_strokes([])
    with pytest.raises(DoodleError):
        rasterize_strokes([np.zeros((3, 3))])


def test_placed_strokes_are_where_rasterize_inks_them():
    strokes = [np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]]), np.array([[10.0, 40.0]])]
    for size, margin in ((128, 0.05), (256, 0.1)):
        image = rasterize_strokes(strokes, size=size, width=3, margin=margin)
        placed = placed_strokes(strokes, size=size, margin=margin)
        assert [p.shape for p in placed] == [(3, 2), (1, 2)]
        for x, y in np.round(np.concatenate(placed)).astype(int):
            assert image[y, x] < 128
        ys, xs = np.nonzero(image < 128)
        assert np.concatenate(placed)[:, 0].min() == pytest.approx(xs.min() + 1.5, abs=1)
        assert np.concatenate(placed)[:, 0].max() == pytest.approx(xs.max() - 1.5, abs=1)


def test_load_quickdraw_names_the_malformed_line(tmp_path):
    good = {"word": "t-shirt", "drawing": [[[0, 10, 20], [5, 5, 30]]]}
    path = tmp_path / "bad.ndjson"
    path.write_text(json.dumps(good) + "\n\n" + json.dumps(good) + "\n{not json\n")
    with pytest.raises(DoodleError, match=r"bad\.ndjson:4"):
        load_quickdraw(path)
    bad_stroke = {"word": "pants", "drawing": [[[0, 10, 20], [5, 5]]]}
    path.write_text(json.dumps(good) + "\n" + json.dumps(bad_stroke) + "\n")
    with pytest.raises(DoodleError, match=":2: .*x and 2 y"):
        load_quickdraw(path)
    path.write_text(json.dumps(good) + "\n")
    doodles = load_quickdraw(path)
    assert doodles == [Doodle("t-shirt", doodles[0].strokes)]
    assert np.array_equal(doodles[0].strokes[0], [[0, 5], [10, 5], [20, 30]])


def test_outline_strokes_keep_the_outer_contour_and_drop_the_lines_inside():
    """A skirt's trapezoid with a waistband and fold lines drawn inside: the outline alone is
    the trapezoid's edge (its box the drawing's); none of the inner lines survive."""
    from sketch2cloth.sketch.silhouette import OUTLINE_WIDTH, filled_silhouette, outline_strokes

    plain = np.zeros((256, 256), np.uint8)
    corners = np.array([[100, 40], [156, 40], [200, 220], [56, 220]], np.int32)
    cv2.polylines(plain, [corners], True, 1, 2)
    folded = plain.copy()
    cv2.line(folded, (100, 60), (156, 60), 1, 2)  # a waistband
    for x in (90, 115, 140, 165):  # fold lines rising from the hem
        cv2.line(folded, (x, 215), (x + 6, 120), 1, 2)
    outline = outline_strokes(folded.astype(bool))
    assert np.array_equal(outline, outline_strokes(plain.astype(bool)))
    region = filled_silhouette(folded.astype(bool))
    inner = cv2.erode(region.astype(np.uint8), np.ones((3, 3), np.uint8),
                      iterations=OUTLINE_WIDTH + 1).astype(bool)
    assert not (outline & inner).any() and (folded.astype(bool) & inner).any()
    rows, cols = np.nonzero(outline)
    ink_rows, ink_cols = np.nonzero(folded)
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (
        ink_rows.min(), ink_rows.max(), ink_cols.min(), ink_cols.max())
    assert outline.sum() > 0.8 * OUTLINE_WIDTH * cv2.arcLength(corners.reshape(-1, 1, 2), True)


def test_interior_share_counts_the_lines_inside_the_outline():
    """An outline alone has no ink inside; fold lines drawn inside it raise the share."""
    from sketch2cloth.sketch.silhouette import interior_share, outline_strokes

    plain = np.zeros((256, 256), np.uint8)
    cv2.polylines(plain, [np.array([[100, 40], [156, 40], [200, 220], [56, 220]], np.int32)],
                  True, 1, 2)
    assert interior_share(plain.astype(bool)) == 0.0
    folded = plain.copy()
    for x in (90, 115, 140, 165):
        cv2.line(folded, (x, 210), (x + 6, 120), 1, 2)
    share = interior_share(folded.astype(bool))
    inside = folded.sum() - plain.sum()
    assert 0.8 * inside / folded.sum() < share <= inside / folded.sum()
    # The outline the caller already made gives the same share.
    ink = folded.astype(bool)
    assert interior_share(ink, outline_strokes(ink)) == share


def test_row_runs_are_every_rows_true_runs():
    """The warp's rows read at once give each row's runs of ink, [start, stop), in order:
    runs touching either end, one-pixel runs, empty rows and empty images."""
    assert true_runs(np.array([1, 1, 0, 1, 0, 0, 1], bool)) == [(0, 2), (3, 4), (6, 7)]
    rows = np.array([[1, 1, 0, 1, 0, 0, 1], [0] * 7, [1] * 7, [0, 0, 0, 0, 0, 0, 1]], bool)
    assert row_runs(rows) == [[(0, 2), (3, 4), (6, 7)], [], [(0, 7)], [(6, 7)]]
    rng = np.random.default_rng(0)
    for _ in range(50):
        mask = rng.random((rng.integers(1, 30), rng.integers(1, 30))) < rng.random()
        assert row_runs(mask) == [true_runs(row) for row in mask]
    assert row_runs(np.zeros((2, 0), bool)) == [[], []]
