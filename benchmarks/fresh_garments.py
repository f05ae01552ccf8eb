"""The shipped model on fresh procedural garments that no data set holds and nothing was chosen on.

    .venv/bin/python benchmarks/fresh_garments.py [--per-family 24] [--seed 900000]
        [--checkpoint C] [--threads 2] [--json out.json]

Garment i is family i mod 8 (``FAMILIES``' order) with seed ``--seed`` + i, made by
``generate_garment``; its clean front sketch (``render_sketch``, azimuth 0) goes through
``Pipeline.generate`` (no fit), and the mesh is scored against the garment with
``evaluate_pair`` (one sampling, seed 0): chamfer x1e-3 (Sketch2Mesh protocol), EMD x1e-2,
F@0.01, boundary loops against the generator's count, one component. Printed per family and
over all; no baseline, since retrieval needs a data set (``sketch2cloth evaluate`` has it).
Seeds far from the data sets' (``dataset build`` uses 0 upward), so that a choice made on the
test split can be checked on garments it never saw. About 5 minutes for 192 garments on 2
threads.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
from pathlib import Path

import numpy as np
import torch

from sketch2cloth.evaluation.metrics import evaluate_pair
from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import GENERATOR_VERSIONS, generate_garment
from sketch2cloth.pipeline import Pipeline
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--per-family", type=int, default=24, help="garments of each family (24)")
    ap.add_argument("--seed", type=int, default=900000, help="seed of the first garment")
    ap.add_argument("--generator", type=int, default=GENERATOR_VERSIONS[-1],
                    help=f"garment generator version, one of {GENERATOR_VERSIONS} (the shipped "
                         "model learned from 3's; figures before session 28 are 3's)")
    ap.add_argument("--checkpoint", help="model file (default: the shipped model)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", type=Path, help="also write every garment's row here")
    args = ap.parse_args()
    if args.per_family < 1:
        ap.error("--per-family must be at least 1")
    torch.set_num_threads(args.threads)
    pipe = Pipeline.load(args.checkpoint)
    families = list(FAMILIES)
    front = azimuth_camera(0)
    rows = []
    for i in range(args.per_family * len(families)):
        family, seed = families[i % len(families)], args.seed + i
        garment = generate_garment(family, seed, version=args.generator)
        out = pipe.generate(render_sketch(garment.vertices, garment.faces, front))
        row = evaluate_pair((out.vertices, out.faces), (garment.vertices, garment.faces),
                            np.random.default_rng(0), expected_loops=int(garment.expected_loops))
        rows.append({"family": family, "seed": seed, **row})
        print(f"[{i + 1:3d}/{args.per_family * len(families)}] {family:10s} seed {seed}  "
              f"chamfer {row['chamfer'] * 1e3:6.3f}  loops {row['boundary_loops']}"
              f"/{row['expected_loops']}", flush=True)
    groups = collections.defaultdict(list)
    for row in rows:
        groups[row["family"]].append(row)
    print(f"\nmodel {args.checkpoint or 'shipped'}: {len(rows)} fresh garments, seeds "
          f"{args.seed}-{args.seed + len(rows) - 1}")
    for name, group in [("all", rows), *sorted(groups.items())]:
        print(f"  {name:10s} n {len(group):3d}  chamfer x1e-3 "
              f"{statistics.fmean(r['chamfer'] for r in group) * 1e3:.3f} (median "
              f"{statistics.median(r['chamfer'] for r in group) * 1e3:.3f})  EMD x1e-2 "
              f"{statistics.fmean(r['emd'] for r in group) * 1e2:.2f}  F@0.01 "
              f"{statistics.fmean(r['fscore@0.01'] for r in group):.3f}  loops right "
              f"{sum(r['loops_match'] for r in group)}/{len(group)}  one component "
              f"{sum(r['one_component'] for r in group)}/{len(group)}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
