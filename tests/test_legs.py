"""Two legs drawn in a front sketch: read off the ink (``sketch.legs``)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.legs import read_legs
from sketch2cloth.sketch.preprocess import prepare_sketch

SEEDS = (616161, 616162, 616163)  # fresh garments: no data set uses these seeds


def _front(family: str, seed: int, params: dict | None = None) -> np.ndarray:
    g = generate_garment(family, seed, params)
    return prepare_sketch(render_sketch(g.vertices, g.faces, azimuth_camera(0)))


@pytest.mark.parametrize("family,low,high", [("trousers", 0.55, 0.8), ("shorts", 0.15, 0.6)])
def test_trousers_and_shorts_show_their_crotch(family, low, high):
    for seed in SEEDS:
        rise = read_legs(_front(family, seed))
        assert rise is not None and low < rise < high


@pytest.mark.parametrize("family,params", [("skirt", None), ("dress", None), ("tshirt", None),
                                           ("tank", None), ("longsleeve", None),
                                           ("jacket", {"open_front": False}),
                                           ("jacket", {"open_front": True})])
def test_garments_without_legs_give_none(family, params):
    """A hem closes the middle; an open jacket's front gap runs up the middle too, but it is
    read as a front opening, not as legs."""
    for seed in SEEDS:
        assert read_legs(_front(family, seed, params)) is None


def _polyline_sketch(points, closed=True) -> np.ndarray:
    image = np.full((256, 256), 255, np.uint8)
    cv2.polylines(image, [np.array(points, np.int32)], closed, 0, 3)
    return prepare_sketch(image)


def test_a_wide_doodle_of_pants_has_legs_and_one_closed_at_the_hem_does_not():
    """Drawn twice as wide as tall, as people draw pants; the same outline with its hem drawn
    across is a skirt's."""
    pants = [(28, 80), (228, 80), (236, 180), (150, 180), (128, 120), (106, 180), (20, 180)]
    rise = read_legs(_polyline_sketch(pants))
    assert rise == pytest.approx(0.6, abs=0.12)  # the crotch, 0.6 up, less the strokes
    skirt = [(28, 80), (228, 80), (236, 180), (20, 180)]
    assert read_legs(_polyline_sketch(skirt)) is None
    with_hem = _polyline_sketch(pants) + _polyline_sketch(skirt)
    assert read_legs(np.clip(with_hem, 0, 1)) is None


def test_drawings_open_up_the_middle_or_without_a_second_leg_give_none():
    # A "U" open at the top: no waistband or crotch above the gap.
    assert read_legs(_polyline_sketch([(60, 40), (60, 200), (196, 200), (196, 40)],
                                      closed=False)) is None
    # One leg: the gap has no leg on its right.
    assert read_legs(_polyline_sketch([(60, 40), (128, 40), (128, 120), (128, 210),
                                       (60, 210)])) is None
    assert read_legs(np.zeros((256, 256), np.float32)) is None
