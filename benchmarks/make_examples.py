"""Write the example sketches in examples/: front views of fresh procedural garments (seeds far
from any training build) and doodle-style redraws of them, the kind a person draws; and
wide_pants.png, the trousers doodle drawn twice as wide, as people draw pants (the encoder
reads it as a skirt; ``Pipeline.generate`` finds its legs, README "Pants drawn wide keep their
legs").

    .venv/bin/python benchmarks/make_examples.py
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_contours, sketch_image
from sketch2cloth.sketch.augment import augment_sketch

OUT = Path(__file__).resolve().parents[1] / "examples"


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
    doodle = cv2.imread(str(OUT / "trousers_doodle.png"), cv2.IMREAD_GRAYSCALE)
    wide = cv2.resize(doodle, (2 * doodle.shape[1], doodle.shape[0]), interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(OUT / "wide_pants.png"), wide)
    print("wide_pants")


if __name__ == "__main__":
    main()
