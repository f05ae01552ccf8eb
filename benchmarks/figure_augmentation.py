"""Figure of the sketch augmentation beside real doodles, and its speed.

Writes docs/augmentation.png. The top row is real Quick, Draw! doodles from
shared/data/doodles-dev. Below, for a real t-shirt and real short trousers (GarmentCode meshes
from shared/data/real-dev, normalised as training meshes are), each rendered from the training
front view by sketch2cloth.render: the contour maps (first column), then a row of the
doodle-redraw regime and a row of the clean-render regime of augment_sketch.

Prints the median time of one augmented sketch (the regimes mixed as in training) over 500 on one
core, and of the normalize_sketch call the trainer makes on it.

Usage: .venv/bin/python benchmarks/figure_augmentation.py [--seed N] [--out PATH]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numpy as np
import trimesh

from sketch2cloth.geometry.normalize import normalize
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import ContourMaps, render_contours
from sketch2cloth.sketch.augment import augment_sketch
from sketch2cloth.sketch.doodles import load_quickdraw, rasterize_strokes
from sketch2cloth.sketch.preprocess import normalize_sketch

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
SIZE = 256
HEADER = 22
COLUMNS = 8
GARMENTS = {"t-shirt": "garmentcode_t-shirt.obj", "short trousers": "garmentcode_pants.obj"}


def front_view(name: str) -> ContourMaps:
    """Front-view contour maps of a real-dev mesh, normalised as training meshes are."""
    mesh = trimesh.load(DATA / "real-dev" / name, process=False, force="mesh")
    vertices, _, _ = normalize(np.asarray(mesh.vertices))
    return render_contours(vertices, np.asarray(mesh.faces), azimuth_camera(0.0))


def doodle_row(count: int) -> list[np.ndarray]:
    """The first drawings of the dev doodle files in turn: (256, 256) uint8 images."""
    files = sorted((DATA / "doodles-dev").glob("*.ndjson"))
    if not files:
        raise SystemExit(f"no doodles in {DATA / 'doodles-dev'}")
    per_file = [load_quickdraw(path) for path in files]
    picks = [per_file[i % len(files)][i // len(files)] for i in range(count)]
    return [rasterize_strokes(doodle.strokes) for doodle in picks]


def label(image: np.ndarray, text: str) -> np.ndarray:
    """A (256, 256) uint8 sketch as a BGR figure cell with a caption strip above it."""
    cell = np.full((HEADER + SIZE, SIZE, 3), 255, dtype=np.uint8)
    cell[HEADER:] = image[..., None]
    cv2.putText(cell, text, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (40, 40, 200), 1,
                cv2.LINE_AA)
    cv2.rectangle(cell, (0, 0), (SIZE - 1, HEADER + SIZE - 1), (190, 190, 190), 1)
    return cell


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "augmentation.png")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    rng = np.random.default_rng(args.seed)

    rows = [[label(image, "Quick, Draw! doodle") for image in doodle_row(COLUMNS)]]
    garments = {name: front_view(path) for name, path in GARMENTS.items()}
    for name, maps in garments.items():
        render = np.where(maps.outline | maps.interior, 0, 255).astype(np.uint8)
        for p_doodle, regime in ((1.0, "doodle redraw"), (0.0, "clean render")):
            cells = [label(render, f"{name}: render")] if p_doodle else []
            while len(cells) < COLUMNS:
                image = augment_sketch(maps.outline, maps.interior, maps.mask, rng, p_doodle)
                cells.append(label(image, regime))
            rows.append(cells)
    figure = np.vstack([np.hstack(row) for row in rows])
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), figure)
    print(f"wrote {args.out}")

    timings, normalize_timings = [], []
    for maps in garments.values():
        for _ in range(250):
            start = time.perf_counter()
            image = augment_sketch(maps.outline, maps.interior, maps.mask, rng)
            middle = time.perf_counter()
            normalize_sketch(image)
            timings.append(middle - start)
            normalize_timings.append(time.perf_counter() - middle)
    print(f"augment_sketch: median {1e3 * np.median(timings):.2f} ms per 256x256 sketch over "
          f"{len(timings)} (p_doodle=0.5, one core)")
    print(f"normalize_sketch of the result (the trainer's next step): median "
          f"{1e3 * np.median(normalize_timings):.2f} ms")

if __name__ == "__main__":
    main()
