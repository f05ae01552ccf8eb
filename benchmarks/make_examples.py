"""Write the example sketches in examples/: front views of fresh procedural garments (seeds far
from any training build) and doodle-style redraws of them, the kind a person draws;
open_jacket.png, a fresh jacket with its front open (README "Open jackets stay open");
wide_pants.png, the trousers doodle drawn twice as wide, as people draw pants (the encoder
reads it as a skirt; ``Pipeline.generate`` finds its legs, README "Pants drawn wide keep their
legs"); and coat_doodle.png, a coat drawn as people draw one, its sleeves hanging beside the
body (the encoder reads it as a tank top, and since session 32's weights it comes out one: no
sleeved training garment draws it better); and sweater_hanging.png, a fresh long-sleeve top
with its arms hanging 75 degrees low drawn as a trapezoid (``flared`` 1.3x at the hem; the
encoder reads it as a skirt, ``Pipeline.generate`` finds its sleeves: README "Coats drawn with
their sleeves hanging keep them").

    .venv/bin/python benchmarks/make_examples.py
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from family_redraws import flared

from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_contours, sketch_image
from sketch2cloth.sketch.augment import augment_sketch

OUT = Path(__file__).resolve().parents[1] / "examples"

COAT_STROKES = [
    [(96, 40), (66, 52), (44, 120), (28, 196)],  # the left sleeve's outer line, down to the cuff
    [(28, 196), (50, 202), (62, 140), (76, 110)],  # the cuff, the inner line up to the armpit
    [(76, 110), (80, 218), (124, 222)],  # the body's left side and hem
    [(160, 40), (190, 52), (212, 120), (228, 196)],
    [(228, 196), (206, 202), (194, 140), (180, 110)],
    [(180, 110), (176, 218), (132, 222)],
    [(96, 40), (128, 48), (160, 40)],  # the neckline
    [(96, 40), (108, 80), (100, 92), (126, 140)],  # the lapels
    [(160, 40), (148, 80), (156, 92), (130, 140)],
    [(128, 140), (128, 222)],  # the front edge
]
"""coat_doodle.png's strokes, (x, y) on a 256 x 256 page, drawn 3 px wide."""


def coat_doodle() -> np.ndarray:
    """The coat of ``COAT_STROKES``, (256, 256) uint8 dark on white."""
    image = np.full((256, 256), 255, np.uint8)
    for points in COAT_STROKES:
        cv2.polylines(image, [np.array(points, np.int32)], False, 0, 3)
    return image


def main() -> None:
    OUT.mkdir(exist_ok=True)
    for k, family in enumerate(FAMILIES):
        g = generate_garment(family, 777_000 + k)
        maps = render_contours(g.vertices, g.faces, azimuth_camera(0))
        cv2.imwrite(str(OUT / f"{family}.png"), sketch_image(maps))
        doodle = augment_sketch(maps.outline, maps.interior, maps.mask,
                                np.random.default_rng(k), p_doodle=1.0)
        cv2.imwrite(str(OUT / f"{family}_doodle.png"), doodle)
        print(family)
    jacket = generate_garment("jacket", 424242, {"open_front": True})
    cv2.imwrite(str(OUT / "open_jacket.png"),
                sketch_image(render_contours(jacket.vertices, jacket.faces, azimuth_camera(0))))
    print("open_jacket")
    doodle = cv2.imread(str(OUT / "trousers_doodle.png"), cv2.IMREAD_GRAYSCALE)
    wide = cv2.resize(doodle, (2 * doodle.shape[1], doodle.shape[0]), interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(OUT / "wide_pants.png"), wide)
    print("wide_pants")
    cv2.imwrite(str(OUT / "coat_doodle.png"), coat_doodle())
    print("coat_doodle")
    sweater = generate_garment("longsleeve", 961_001, {"arm_angle_deg": 75.0})
    front = sketch_image(render_contours(sweater.vertices, sweater.faces, azimuth_camera(0)))
    cv2.imwrite(str(OUT / "sweater_hanging.png"), flared(front, 1.3))
    print("sweater_hanging")


if __name__ == "__main__":
    main()
