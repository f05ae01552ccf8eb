"""Figure: the real garments of shared/data/real-dev beside procedural ones of the same family.

    .venv/bin/python benchmarks/figure_synthetic_vs_real.py [--out docs/synthetic_vs_real.png]

Same renderer, same views for both: shaded front (azimuth 0), shaded side (azimuth 90, seen
from +x), and the training sketch of the front view. Each real garment is normalised exactly as
training meshes are; the procedural garment beside it is of the matching family.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from sketch2cloth.dataset.build import guess_family
from sketch2cloth.dataset.ingest import load_garment_mesh
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.render.shade import contact_sheet, shade

REAL_DEV = Path(__file__).resolve().parents[2] / "shared" / "data" / "real-dev"
# The nearest procedural design to each real garment: its family and the style parameters a
# designer would pick (the rest are sampled). GarmentCode's "pants" are short trousers.
MATCH = {
    "garmentcode_pants": ("shorts", {}),
    "garmentcode_skirt_circle": ("skirt", {"style": "circle", "hem_flare": 2.2}),
    "garmentcode_dress_fitted_circle": ("dress", {"sleeves": True, "hem_flare": 1.9}),
    "gpg_skirt_sim": ("skirt", {"style": "a-line", "hem_flare": 1.3}),
    "garmentcnn_tee_0ADQ2LDQJA_sim": ("tshirt", {"neck_shape": 1.0, "neck_depth_cm": 14.0}),
    "garmentcnn_tee_0AZKWACRSY_sim": ("dress", {"sleeves": True, "neck_shape": 1.0,
                                                "neck_depth_cm": 14.0, "hem_flare": 1.1}),
    "gpg_tee_sim": ("tshirt", {"neck_shape": 1.0, "neck_depth_cm": 12.0}),
}


def views(vertices: np.ndarray, faces: np.ndarray) -> list[np.ndarray]:
    front, side = azimuth_camera(0), azimuth_camera(90)
    sketch = render_sketch(vertices, faces, front)
    return [shade(vertices, faces, front), shade(vertices, faces, side),
            np.repeat(sketch[:, :, None], 3, axis=2)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/synthetic_vs_real.png")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    tiles, labels = [], []
    for k, path in enumerate(sorted(REAL_DEV.glob("*.obj"))):
        family, params = MATCH.get(path.stem, (guess_family(path.stem), {}))
        v, f = load_garment_mesh(path)
        tiles += views(v, f)
        labels += [f"real: {path.stem[:24]}", "real, side", "real, sketch"]
        g = generate_garment(family, args.seed + k, params=params)
        tiles += views(g.vertices, g.faces)
        labels += [f"procedural: {family}", "procedural, side", "procedural, sketch"]
    sheet = contact_sheet(tiles, cols=6, labels=labels)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    print(out)


if __name__ == "__main__":
    main()
