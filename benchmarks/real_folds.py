"""How much the drape folds of real garments' sketches cost: real meshes, with and without them.

    .venv/bin/python benchmarks/real_folds.py [--real ../shared/data/real-dev]
        [--checkpoint C] [--threads 2]

Every real mesh of the folder (OBJ/PLY, normalised as training meshes are) is rendered from the
training front view twice by the project's renderer: with its interior lines (as
``sketch2cloth evaluate --real`` does: the depth discontinuities of its folds, necklines and
hems) and with the outline alone. Both sketches go through the model, and the meshes are
scored against the truth (chamfer x1e-3 in the Sketch2Mesh protocol, boundary loops and
components). A model that reads real sketches well loses nothing to their interior lines; one
that learned the procedural garments' clean interiors is thrown by the folds (the first
releases read a long tee with folds as trousers and a circle skirt as a long-sleeve top).

Prints one line per garment and the means of both, measured in the same run.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import numpy as np
import torch

from sketch2cloth.dataset.ingest import load_garment_mesh
from sketch2cloth.evaluation.metrics import evaluate_pair
from sketch2cloth.pipeline import Pipeline
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch

REPO = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--real", type=Path, default=REPO.parent / "shared/data/real-dev")
    ap.add_argument("--checkpoint")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0, help="seed of the metric samplings")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    paths = sorted(p for p in args.real.iterdir() if p.suffix.lower() in (".obj", ".ply"))
    if not paths:
        raise SystemExit(f"no OBJ/PLY meshes in {args.real}")
    pipe = Pipeline.load(args.checkpoint)
    chamfer: dict[bool, list[float]] = {True: [], False: []}
    print(f"{'garment':36s} {'with folds':>18s} {'outline only':>18s}   (chamfer x1e-3, loops, "
          f"components)")
    for path in paths:
        vertices, faces = load_garment_mesh(path)
        cells = []
        for interior in (True, False):
            sketch = render_sketch(vertices, faces, azimuth_camera(0), interior=interior)
            garment = pipe.generate(sketch)
            m = evaluate_pair((garment.vertices, garment.faces), (vertices, faces),
                              np.random.default_rng(args.seed))
            chamfer[interior].append(m["chamfer"] * 1e3)
            cells.append(f"{m['chamfer'] * 1e3:8.2f} {m['boundary_loops']:3d} "
                         f"{m['components']:2d}")
        print(f"{path.stem:36s} {cells[0]:>18s} {cells[1]:>18s}", flush=True)
    for interior, name in ((True, "with folds"), (False, "outline only")):
        values = chamfer[interior]
        print(f"{name:13s} chamfer mean {statistics.mean(values):6.2f} median "
              f"{statistics.median(values):6.2f} x1e-3 ({len(values)} garments)")
    print(f"ratio with folds / outline only: "
          f"{statistics.mean(chamfer[True]) / statistics.mean(chamfer[False]):.2f}")


if __name__ == "__main__":
    main()
