"""How near a model's decoded field is to the truth, before any mesh is made of it.

    .venv/bin/python benchmarks/field_error.py --data DATA [--checkpoint C ...]
        [--split test] [--limit 64]

For the first ``--limit`` garments of a split (``test`` or ``train``), each model reads the
stored front sketch (``Pipeline.encode``, the code the pipeline starts from) and its decoder's
field is scored against the garment's stored UDF samples, with one fixed draw for every model:

- ``l1``: the paper's clamped L1 (delta 0.1) on 4,096 of the garment's points (all bands);
- ``chamfer``: ``surface_chamfer``, the squared chamfer between the decoded surface (read off
  the field) and 2,048 true surface points, both directions summed (x1e-3; the true points'
  spacing adds up to about 0.4 to it), the term ``train --surface-weight`` trains on.

No mesh is extracted, so the figures say what training through the decoder changed in the
field, apart from what extraction, the box fit and the warp make of it: compare them with
``benchmarks/compare_models.py``'s mesh chamfer of the same models. Session 43 (DATA6K-v7, the
first 64 test garments): the shipped model 0.0104 and 1.19; its encoders fine-tuned with the
surface term weighed 50, 0.0089 and 0.94, though their meshes were much worse (1.67 against
1.06 on the first 116): fields nearer the truth on average, of codes the decoder did not
learn garments at.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import numpy as np
import torch

from sketch2cloth.dataset.build import stored_sketch
from sketch2cloth.model.losses import clamped_l1, surface_chamfer
from sketch2cloth.pipeline import Pipeline
from sketch2cloth.train.data import BANDS, band_bounds

UDF_POINTS = 4096
TRUTH_POINTS = 2048
EXTRA_UNIFORM = 1024


def garment_draw(folder: Path, bounds, rng: np.random.Generator) -> tuple[torch.Tensor, ...]:
    """One garment's fixed draw: (1, P, 3) points, (1, P) distances, (1, T, 3) true surface
    points and (1, U, 3) uniform points (more candidates for a far sheet)."""
    points = np.load(folder / "points.npy", mmap_mode="r")
    udf = np.load(folder / "udf.npy", mmap_mode="r")
    n = bounds[len(BANDS) - 1][1]
    at = np.sort(rng.choice(n, UDF_POINTS, replace=False))

    def band(name: str, count: int) -> np.ndarray:
        start, stop = bounds[BANDS.index(name)]
        return np.asarray(points[start + rng.choice(stop - start, count)], dtype=np.float32)

    return tuple(torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))[None] for a in (
        points[at], udf[at], band("surface", TRUTH_POINTS), band("uniform", EXTRA_UNIFORM)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="a data set folder")
    ap.add_argument("--checkpoint", action="append",
                    help="model file, repeatable ('shipped': models/; default: shipped)")
    ap.add_argument("--split", choices=("test", "train"), default="test")
    ap.add_argument("--limit", type=int, default=64, help="garments of the split")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    if args.limit < 1:
        ap.error("--limit must be at least 1")
    split_file = args.data / "split.json"
    if not split_file.is_file():
        ap.error(f"{args.data} is not a data set folder (no split.json)")
    ids = json.loads(split_file.read_text())[args.split][:args.limit]
    if not ids:
        ap.error(f"{args.data} has no {args.split} garments")
    torch.set_num_threads(args.threads)
    bounds = band_bounds(args.data)
    rng = np.random.default_rng(0)
    draws = [(stored_sketch(args.data / "garments" / gid),
              garment_draw(args.data / "garments" / gid, bounds, rng)) for gid in ids]
    print(f"first {len(ids)} {args.split} garments of {args.data}; the field of the code read "
          f"from the front sketch, mean (median)")
    for label in args.checkpoint or ["shipped"]:
        pipe = Pipeline.load(None if label == "shipped" else label, threads=args.threads)
        decoder = pipe.model.decoder
        l1, cham = [], []
        for sketch, (points, target, truth, uniform) in draws:
            z = torch.from_numpy(pipe.encode(sketch))[None]
            with torch.no_grad():
                l1.append(float(clamped_l1(decoder(z, points), target)))
            cham.append(1e3 * float(surface_chamfer(decoder, z, torch.cat([points, uniform], 1),
                                                    truth).detach()))
        print(f"{label:28s} l1 {statistics.fmean(l1):.5f} ({statistics.median(l1):.5f})  "
              f"chamfer x1e-3 {statistics.fmean(cham):.3f} ({statistics.median(cham):.3f})",
              flush=True)


if __name__ == "__main__":
    main()
