"""Two sleeves drawn in a front sketch: read off the ink under its sides (``sketch.arms``)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.arms import DrawnArms, read_arms
from sketch2cloth.sketch.preprocess import prepare_sketch

SEEDS = (616161, 616162, 616163)  # fresh garments: no data set uses these seeds


def _front(family: str, seed: int, params: dict | None = None) -> np.ndarray:
    g = generate_garment(family, seed, params)
    return prepare_sketch(render_sketch(g.vertices, g.faces, azimuth_camera(0)))


@pytest.mark.parametrize("family,params", [("tshirt", None), ("longsleeve", None),
                                           ("jacket", {"open_front": False}),
                                           ("jacket", {"open_front": True}),
                                           ("dress", {"sleeves": True})])
def test_garments_with_sleeves_show_them_at_both_sides(family, params):
    for seed in SEEDS:
        arms = read_arms(_front(family, seed, params))
        assert arms is not None and {arms.left, arms.right} <= {"out", "apart"}


@pytest.mark.parametrize("family,params", [("skirt", None), ("trousers", None), ("shorts", None),
                                           ("tank", None), ("dress", {"sleeves": False})])
def test_garments_without_sleeves_give_none(family, params):
    for seed in SEEDS:
        assert read_arms(_front(family, seed, params)) is None


def _drawing(*lines) -> np.ndarray:
    image = np.full((256, 256), 255, np.uint8)
    for points in lines:
        cv2.polylines(image, [np.array(points, np.int32)], False, 0, 3)
    return image


COAT = Path(__file__).resolve().parents[1] / "examples" / "coat_doodle.png"
"""A coat drawn the way people draw one: a trapezoid with the sleeves hanging beside it
(``benchmarks/make_examples.py``)."""


def test_a_coat_with_its_sleeves_hanging_beside_it_shows_them_apart():
    assert read_arms(prepare_sketch(COAT)) == DrawnArms("apart", "apart")


def test_a_doodled_t_shirt_shows_its_sleeves_standing_out():
    tee = [(96, 50), (40, 80), (24, 120), (64, 132), (72, 110), (72, 220), (184, 220),
           (184, 110), (192, 132), (232, 120), (216, 80), (160, 50), (128, 64), (96, 50)]
    assert read_arms(prepare_sketch(_drawing(tee))) == DrawnArms("out", "out")


def test_skirts_one_sleeve_and_blank_paper_give_none():
    skirt = [(88, 60), (168, 60), (210, 220), (46, 220), (88, 60)]
    assert read_arms(prepare_sketch(_drawing(skirt))) is None
    # The coat without its right sleeve: the body's right side reaches the hem.
    one_sleeve = cv2.imread(str(COAT), cv2.IMREAD_GRAYSCALE)
    one_sleeve[:, 182:] = 255
    cv2.line(one_sleeve, (160, 40), (180, 110), 0, 3)
    assert read_arms(prepare_sketch(one_sleeve)) is None
    assert read_arms(np.zeros((256, 256), np.float32)) is None
