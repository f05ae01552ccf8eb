"""Where a model's error lies, per family: what its decoder draws against what it reads.

    .venv/bin/python benchmarks/reading_gap.py --data DATA [--checkpoint C ...]
        [--families skirt dress tank] [--limit 12]

On the first ``--limit`` training garments of each family (garments the model learned, so
the figures are an upper bound of what it can do), two meshes per model, each scored against
the stored mesh (chamfer x1e-3, Sketch2Mesh protocol, sampling seed 0; mean and median):

- ``own code``: the decoder with the garment's own training code (``Pipeline.mesh_from_latent``
  of the model's code for it): what the decoder can draw;
- ``reading``: the garment the model makes of the stored front sketch (``Pipeline.generate``,
  plain path, the web app's first garment): what the encoder reads of it, stretched and warped
  to the sketch.

A large gap between them says the encoder, not the decoder, holds a family back; retraining
the decoder cannot close it. Every ``--checkpoint`` is measured in the same run (``shipped``,
the default, is the model in ``models/``); the models must know the data set's training
garments (their codes' ids). Session 41, DATA6K-v7, 12 training skirts: the shipped model
draws them 0.87 from their codes and reads them 3.98 from their sketches; v7dec12's decoder
(12 epochs on version 7, codes kept) 0.61 and 3.36.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import numpy as np

from sketch2cloth.dataset.build import load_stored_mesh, stored_sketch
from sketch2cloth.evaluation.metrics import chamfer
from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.pipeline import Pipeline


def chamfer_e3(garment, truth) -> float:
    """Chamfer x1e-3 of a made garment against the truth, with the fixed sampling seed."""
    return 1e3 * chamfer((garment.vertices, garment.faces), truth, rng=np.random.default_rng(0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="the data set the models learned")
    ap.add_argument("--checkpoint", action="append",
                    help="model file, repeatable ('shipped': models/; default: shipped)")
    ap.add_argument("--families", nargs="+", default=["skirt", "dress", "tank"],
                    choices=sorted(FAMILIES))
    ap.add_argument("--limit", type=int, default=12, help="training garments per family")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    if args.limit < 1:
        ap.error("--limit must be at least 1")
    labels = args.checkpoint or ["shipped"]
    pipes = {label: Pipeline.load(None if label == "shipped" else label, threads=args.threads)
             for label in labels}
    for label, pipe in pipes.items():
        if pipe.info.get("train_codes") is None or not pipe.info.get("train_ids"):
            raise SystemExit(f"{label} holds no training codes with their garment ids")
    print(f"first {args.limit} training garments per family of {args.data}; chamfer x1e-3, "
          f"mean (median)")
    for family in args.families:
        for label, pipe in pipes.items():
            ids, codes = pipe.info["train_ids"], pipe.info["train_codes"]
            rows = [k for k, name in enumerate(ids)
                    if name.endswith("_" + family) and (args.data / "garments" / name).is_dir()]
            rows = rows[:args.limit]
            if not rows:
                print(f"{family:10s} {label:28s} no training garment of {args.data}")
                continue
            own, read = [], []
            for k in rows:
                folder = args.data / "garments" / ids[k]
                truth = load_stored_mesh(folder)
                own.append(chamfer_e3(pipe.mesh_from_latent(codes[k]), truth))
                read.append(chamfer_e3(pipe.generate(stored_sketch(folder)), truth))
            print(f"{family:10s} {label:28s} n {len(rows):3d}  own code "
                  f"{statistics.fmean(own):6.3f} ({statistics.median(own):6.3f})  reading "
                  f"{statistics.fmean(read):6.3f} ({statistics.median(read):6.3f})", flush=True)


if __name__ == "__main__":
    main()
