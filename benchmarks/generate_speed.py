"""Sketch -> mesh latency of the shipped model, warm, at resolution 128 and 256.

    .venv/bin/python benchmarks/generate_speed.py [--checkpoint C] [--runs 10] [--threads 2]

The sketches are front-view training sketches of fresh procedural garments (one per family in
turn). The model is loaded once and warmed up; every figure is a median over the runs in this
one process. The model issue's target is a median of at most 1.0 s at 128 on two cores.
"""

from __future__ import annotations

import argparse
import statistics

import torch

from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.pipeline import Pipeline
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint")
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    pipe = Pipeline.load(args.checkpoint)
    families = list(FAMILIES)
    sketches = []
    for k in range(args.runs):
        g = generate_garment(families[k % len(families)], 90_000 + k)
        sketches.append(render_sketch(g.vertices, g.faces, azimuth_camera(0)))
    pipe.generate(sketches[0])  # warm-up
    print(f"model: {pipe.info['name']} {pipe.info['version']} ({pipe.info['architecture']}), "
          f"{args.threads} threads, {args.runs} sketches")
    for resolution in (128, 256):
        runs = [pipe.generate(s, resolution=resolution) for s in sketches]
        total = statistics.median(r.timings["total"] for r in runs)
        parts = {k: statistics.median(r.timings[k] for r in runs)
                 for k in ("prepare", "encode", "extract")}
        points = statistics.median(r.points_evaluated for r in runs)
        print(f"resolution {resolution}: median {total:.3f} s  (prepare {parts['prepare']:.3f}, "
              f"encode {parts['encode']:.3f}, extract {parts['extract']:.3f}; "
              f"{points:.0f} points evaluated)")


if __name__ == "__main__":
    main()
