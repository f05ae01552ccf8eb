"""Editing by sketch on the edit-pair test set: does it work, and what does an edit cost.

    .venv/bin/python benchmarks/edit_quality.py [--per-kind 4] [--threads 2] [--steps N]
        [--json out.json]

Pairs (``sketch2cloth.edit.pairs``): procedural garment A and garment B, the same design with a
longer sleeve, a longer skirt or a wider hem (t-shirts, dresses, skirts); seeds far from the
training set's. Each edit starts from the shipped model's garment for A's front sketch and
replaces one view (the front, or a perspective view from 30 degrees) by the same view of B.
Printed, all from this one run: the median wall time of an edit (default settings, mesh at
128 included), the 2D chamfer between the edited sketch and the new contour before and after,
the 3D chamfer to B, the change of a view 90 degrees away against that of the edited view,
the share of edits that kept their boundary loops and components, and a baseline measured on
the same pairs: generating anew from the edited view alone.
"""

from __future__ import annotations

import argparse
import json
import statistics

import numpy as np
import torch

from sketch2cloth.edit.optimize import EditSettings
from sketch2cloth.edit.pairs import evaluate_edit, make_edit_pairs
from sketch2cloth.pipeline import Pipeline


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint")
    ap.add_argument("--per-kind", type=int, default=4, help="pairs per edit kind (4)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, help="edit steps (default: the default settings)")
    ap.add_argument("--json", help="write every pair's figures here")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    pipe = Pipeline.load(args.checkpoint)
    settings = EditSettings() if args.steps is None else EditSettings(steps=args.steps)
    pairs = make_edit_pairs(args.per_kind)
    pipe.generate(np.pad(np.full((200, 120), 0, np.uint8), 28, constant_values=255))  # warm-up
    rows = []
    for k, pair in enumerate(pairs):
        r = evaluate_edit(pipe, pair, settings)
        rows.append(r)
        print(f"[{k + 1:2d}/{len(pairs)}] {r['kind']:13s} {r['family']:7s} {r['camera']:12s} "
              f"2D {r['chamfer_2d_before']:6.2f} -> {r['chamfer_2d_after']:6.2f} px  "
              f"3D {r['chamfer_3d_before']:6.2f} -> {r['chamfer_3d_after']:6.2f}  "
              f"change edited/side {r['change_edited_view']:5.2f}/{r['change_side_view']:5.2f}  "
              f"topology {tuple(r['topology_before'])} -> {tuple(r['topology_after'])}  "
              f"{r['timings']['total']:.2f} s", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1, default=float)

    def med(key):
        return statistics.median(r[key] for r in rows)

    fall_2d = [1 - r["chamfer_2d_after"] / r["chamfer_2d_before"] for r in rows]
    print(f"\nmodel {pipe.info['name']} {pipe.info['version']}, {args.threads} threads, "
          f"{len(rows)} edits, {settings.steps} steps in {settings.rounds} rounds")
    print(f"edit time (mesh at 128 included): median "
          f"{statistics.median(r['timings']['total'] for r in rows):.2f} s, "
          f"max {max(r['timings']['total'] for r in rows):.2f} s")
    print(f"2D chamfer to the edited sketch: median {med('chamfer_2d_before'):.2f} -> "
          f"{med('chamfer_2d_after'):.2f} px; median fall {100 * statistics.median(fall_2d):.0f}%"
          f", mean fall {100 * np.mean(fall_2d):.0f}%; "
          f"{sum(f >= 0.5 for f in fall_2d)}/{len(rows)} fell by >= 50%")
    print(f"3D chamfer to B (x1e-3): median {med('chamfer_3d_before'):.2f} -> "
          f"{med('chamfer_3d_after'):.2f}; fell in "
          f"{sum(r['chamfer_3d_after'] < r['chamfer_3d_before'] for r in rows)}/{len(rows)}")
    print(f"view change (px), edited view / view 90 degrees away: median "
          f"{med('change_edited_view'):.2f} / {med('change_side_view'):.2f}; the other view "
          f"changed less in {sum(r['change_side_view'] < r['change_edited_view'] for r in rows)}"
          f"/{len(rows)}")
    kept = sum(tuple(r["topology_before"]) == tuple(r["topology_after"]) for r in rows)
    print(f"boundary loops and components unchanged: {kept}/{len(rows)} "
          f"({100 * kept / len(rows):.0f}%)")
    right = [sum(tuple(r[key]) == (r["expected_loops"], 1) for r in rows)
             for key in ("topology_before", "topology_after")]
    print(f"one component with the garment's own loop count: {right[0]}/{len(rows)} before, "
          f"{right[1]}/{len(rows)} after")
    print(f"baseline, generate anew from the edited view: 2D {med('regenerate_chamfer_2d'):.2f}"
          f" px, 3D {med('regenerate_chamfer_3d'):.2f} (medians)")


if __name__ == "__main__":
    main()
