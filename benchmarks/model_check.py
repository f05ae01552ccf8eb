"""A quick check of a model on the procedural test garments: the plain path's chamfer and loops.

    .venv/bin/python benchmarks/model_check.py --data DATA3K [--checkpoint C] [--threads 2]

DATA3K is the 3,000-garment build (``dataset build --count 3000 --seed 0``). Its test
garments 0-999 are the 116 of the model card's test split (the 1,000-garment build it grew
from); the others (the model card's 210 held-out garments) count only boundary loops. Every
garment's stored front sketch goes through ``Pipeline.generate`` (no fit), and the mesh is
scored against the truth: chamfer x1e-3 in the Sketch2Mesh protocol (one sampling, seed 0),
boundary loops against the generator's expected count, components.

About 6 minutes on 2 idle threads. It is the screening figure the model card's tables of
experiments quote; ``sketch2cloth evaluate`` (EMD, F-scores, baselines, real garments) is the
full one.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
from pathlib import Path

import numpy as np
import torch

from sketch2cloth.dataset.build import load_stored_mesh, stored_sketch
from sketch2cloth.evaluation.metrics import evaluate_pair
from sketch2cloth.geometry.topology import boundary_loops
from sketch2cloth.pipeline import Pipeline

FIRST_BUILD = 1000
"""Garments 0-999 of a grown build are the 1,000-garment build's (the 116 test garments)."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="the 3,000-garment build")
    ap.add_argument("--checkpoint", help="model file (default: the shipped model)")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    split = args.data / "split.json"
    if not split.is_file():
        ap.error(f"{args.data} is not a data set folder (no split.json)")
    pipe = Pipeline.load(args.checkpoint)
    test = json.loads(split.read_text())["test"]
    right, count = collections.Counter(), collections.Counter()
    chamfers, one, held, held_right = [], 0, 0, 0
    for gid in test:
        folder = args.data / "garments" / gid
        meta = json.loads((folder / "meta.json").read_text())
        out = pipe.generate(stored_sketch(folder, 0))
        expected = meta["expected_boundary_loops"]
        if int(gid.split("_", 1)[0]) >= FIRST_BUILD:
            held += 1
            held_right += len(boundary_loops(out.faces)) == expected
            continue
        pair = evaluate_pair((out.vertices, out.faces), load_stored_mesh(folder),
                             np.random.default_rng(0), expected_loops=expected)
        chamfers.append(pair["chamfer"] * 1e3)
        count[meta["family"]] += 1
        right[meta["family"]] += pair["loops_match"]
        one += pair["one_component"]
    n = len(chamfers)
    if not n:
        ap.error(f"{args.data} has no test garment below id {FIRST_BUILD}")
    print(f"model {args.checkpoint or 'shipped'}: {n} test garments")
    print(f"  chamfer x1e-3 mean {statistics.fmean(chamfers):.3f}, "
          f"median {statistics.median(chamfers):.3f}")
    print(f"  loops right {sum(right.values())}/{n}, one component {one}/{n}")
    print("  per family loops: " + ", ".join(f"{f} {right[f]}/{count[f]}" for f in sorted(count)))
    print(f"  held-out loops right {held_right}/{held}")


if __name__ == "__main__":
    main()
