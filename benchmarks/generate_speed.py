"""Sketch -> mesh latency of the shipped model, warm, at resolution 128 and 256.

    .venv/bin/python benchmarks/generate_speed.py [--checkpoint C] [--runs 10] [--threads 2]
        [--fit]

The sketches are front-view training sketches of fresh procedural garments (one per family in
turn). The model is loaded once and warmed up; every figure is a median over the runs in this
one process. The model issue's target is a median of at most 1.0 s at 128 on two cores.
``--fit`` also times ``generate(fit=True)`` at 128 (the garment fitted to its sketch's lines,
what the web app does with Follow my lines ticked), in the same process.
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
    ap.add_argument("--fit", action="store_true", help="also time generate(fit=True) at 128")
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
    if args.fit:
        runs = [pipe.generate(s, resolution=128, fit=True) for s in sketches]
        total = statistics.median(r.timings["total"] for r in runs)
        fit = statistics.median(r.timings["fit"] for r in runs)
        changed = sum(r.edit.changed for r in runs)
        print(f"resolution 128 with fit: median {total:.3f} s (fit {fit:.3f}, max "
              f"{max(r.timings['total'] for r in runs):.3f}); the fit moved {changed}/"
              f"{len(runs)} garments")


if __name__ == "__main__":
    main()
