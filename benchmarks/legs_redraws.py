"""Pants drawn wide: doodle-style redraws of test garments, widened, with and without the legs
reading (``Pipeline._read_legs``), in one run.

    .venv/bin/python benchmarks/legs_redraws.py --data DATA [--families trousers,shorts]
        [--offset 0] [--limit 80] [--wide 2.0] [--seed 7]

For the test garments of the given families (``--offset`` and ``--limit`` pick a slice of
them, in split order), the front view's contour maps are redrawn doodle-style
(``augment_sketch``, the doodle regime) and widened by a random factor, log-uniform in
[1, ``--wide``], as people draw pants wider than trousers are. Each sketch is generated twice:
with ``LEG_KINDS = ()`` (the baseline) and as shipped. Printed: how many come out of their
own family (``Pipeline.kind``), the mean silhouette IoU against the drawing (as
``benchmarks/doodles.py`` frames it), the median time, and which garments the legs reading
changed. Session 23: the first 80 test trousers and shorts 64 -> 70 of their family, the
next 80 (``--offset 80``) 64 -> 68; 120 of the six other families, legs never tried.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import Counter
from pathlib import Path

import cv2
import numpy as np
import torch
from doodles import drawing_silhouette, framed, front_silhouette, iou

import sketch2cloth.pipeline as pipeline
from sketch2cloth.dataset.build import unpack_views
from sketch2cloth.sketch.augment import augment_sketch
from sketch2cloth.sketch.preprocess import prepare_sketch


def widened(image: np.ndarray, factor: float) -> np.ndarray:
    """A (S, S) sketch stretched ``factor`` times in width, on a square page."""
    if factor <= 1.0:
        return image
    h, w = image.shape
    side = int(w * factor)
    page = np.full((side, side), 255, np.uint8)
    top = (side - h) // 2
    page[top:top + h] = cv2.resize(image, (side, h), interpolation=cv2.INTER_AREA)
    return page


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="a data set with a test split")
    ap.add_argument("--families", default="trousers,shorts")
    ap.add_argument("--offset", type=int, default=0)
    ap.add_argument("--limit", type=int, default=80)
    ap.add_argument("--wide", type=float, default=2.0, help="largest widening factor (2.0)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    families = args.families.split(",")
    ids = [g for g in json.loads((args.data / "split.json").read_text())["test"]
           if g.split("_", 1)[1] in families][args.offset:args.offset + args.limit]
    pipe = pipeline.Pipeline.load()
    shipped = pipeline.LEG_KINDS
    rng = np.random.default_rng(args.seed)
    rows = []
    for gid in ids:
        family = gid.split("_", 1)[1]
        maps = unpack_views(np.load(args.data / "garments" / gid / "sketches.npy",
                                    mmap_mode="r")[0])
        image = augment_sketch(maps[0], maps[1], maps[2], rng, p_doodle=1.0)
        factor = float(np.exp(rng.uniform(0, np.log(args.wide)))) if args.wide > 1 else 1.0
        image = widened(image, factor)
        prepared = prepare_sketch(image)
        drawn = framed(drawing_silhouette(((1 - prepared) * 255).astype(np.uint8)))
        row = {"id": gid, "family": family, "factor": factor}
        for mode, kinds in (("base", ()), ("legs", shipped)):
            pipeline.LEG_KINDS = kinds
            try:
                t = time.perf_counter()
                g = pipe.generate(image)
                row[mode] = {"kind": pipe.kind(g.latent), "seconds": time.perf_counter() - t,
                             "iou": iou(drawn, framed(front_silhouette(g.vertices, g.faces))),
                             "reading": g.reading}
            finally:
                pipeline.LEG_KINDS = shipped
        rows.append(row)
        if row["base"]["kind"] != row["legs"]["kind"]:
            print(f"{gid} widened {factor:.2f}: {row['base']['kind']} -> {row['legs']['kind']}, "
                  f"IoU {row['base']['iou']:.2f} -> {row['legs']['iou']:.2f}, "
                  f"{row['legs']['seconds'] - row['base']['seconds']:+.2f} s", flush=True)
    print(f"\n{len(rows)} doodle-style redraws of test {args.families} (from #{args.offset}), "
          f"widened 1-{args.wide}x, seed {args.seed}")
    for mode, what in (("base", "without the legs reading"), ("legs", "with it (shipped)")):
        right = sum(r[mode]["kind"] == r["family"] for r in rows)
        print(f"  {what:25s} own family {right}/{len(rows)}, silhouette IoU mean "
              f"{statistics.mean(r[mode]['iou'] for r in rows):.3f}, time median "
              f"{statistics.median(r[mode]['seconds'] for r in rows):.2f} s")
    read = [r for r in rows if r["legs"]["reading"] == "legs"]
    print(f"  read as legs: {len(read)}",
          dict(Counter(f"{r['family']}: {r['base']['kind']} -> {r['legs']['kind']}"
                       for r in read)))


if __name__ == "__main__":
    main()
