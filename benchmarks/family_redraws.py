"""Doodles of the wrong proportions: doodle-style redraws of test garments, widened or flared,
with and without a reading of the drawn legs or sleeves (``Pipeline._read_legs``,
``Pipeline._read_arms``) or of torn garments (``Pipeline._read_whole``), in one run.

    .venv/bin/python benchmarks/family_redraws.py (--data DATA | --arm-angle LO,HI)
        [--reading legs|arms|whole] [--families trousers,shorts] [--offset 0] [--limit 80]
        [--wide 2.0] [--flare 1.0] [--seed 7] [--checkpoint MODEL.pt] [--json ROWS.json]

For the test garments of the given families (``--offset`` and ``--limit`` pick a slice of
them, in split order), the front view's contour maps are redrawn doodle-style
(``augment_sketch``, the doodle regime), widened by a random factor, log-uniform in [1,
``--wide``] (people draw pants wider than trousers are), and flared by one in [1,
``--flare``]: the bottom of the drawing widened that much more than its top, as people draw
a coat as a trapezoid. Each sketch is generated twice: without the reading (``LEG_KINDS`` or
``ARM_KINDS`` emptied: the baseline) and as shipped. Printed: how many come out of their own
family (``Pipeline.kind``), how many garments' own front sketches show the reading's parts
(``pipeline.draws``: legs, or sleeves), the mean silhouette IoU against the drawing (as
``benchmarks/doodles.py`` frames it), the median time, and which garments the reading
changed; for drawings neither widened nor flared (``--wide 1``), also the chamfer against the
garment drawn. With ``--arm-angle``, fresh garments of the families are drawn instead (seeds 960000
upward, none in any data set), their arms lowered to a random angle in [LO, HI] degrees below
horizontal: the generator makes 0-50, and people draw coats and sweaters with their sleeves
hanging. ``--reading whole`` switches off both ways ``generate`` treats a torn garment
(``WHOLE_CANDIDATES``, ``TORN_MISFIT_FACTOR``) and prints how many garments are torn
(``Pipeline.torn``: boundary loops their kind never has) and in one piece.

Session 23 (legs): the first 80 test trousers and shorts 64 -> 70 of their family, the next 80
(``--offset 80``) 64 -> 68; 120 of the six other families, legs never tried. Session 24
(arms): see the README's "Coats drawn as trapezoids keep their sleeves".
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
from sketch2cloth.dataset.build import load_stored_mesh, unpack_views
from sketch2cloth.evaluation.metrics import evaluate_pair
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_contours
from sketch2cloth.sketch.arms import read_arms
from sketch2cloth.sketch.augment import augment_sketch
from sketch2cloth.sketch.legs import read_legs
from sketch2cloth.sketch.preprocess import prepare_sketch

READINGS = {"legs": ((("LEG_KINDS", ()),), read_legs), "arms": ((("ARM_KINDS", ()),), read_arms),
            "whole": ((("WHOLE_CANDIDATES", 0), ("TORN_MISFIT_FACTOR", 1.0)), None)}
"""What each ``--reading`` switches off for the baseline (the pipeline's constants, and their
values then), and the reader of its parts, to tell whether a garment's own front sketch shows
them ("whole", torn garments weighed and replaced by whole ones, has no parts of its own: its
figure is how many garments are torn, ``Pipeline.torn``)."""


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


def flared(image: np.ndarray, factor: float) -> np.ndarray:
    """A (S, S) sketch whose ink's bottom row is widened ``factor`` times about the ink's
    middle, its top row not at all and the rows between in proportion, on a page wide enough."""
    if factor <= 1.0:
        return image
    rows, cols = np.nonzero(image < 128)
    top, bottom = rows.min(), rows.max()
    middle = (cols.min() + cols.max()) / 2.0
    h, w = image.shape
    side = int(np.ceil(w * factor))
    grid_y, grid_x = np.mgrid[0:h, 0:side].astype(np.float32)
    share = np.clip((grid_y - top) / max(bottom - top, 1), 0.0, 1.0)
    scale = 1.0 + (factor - 1.0) * share
    centre = side / 2.0
    map_x = (middle + (grid_x - centre) / scale).astype(np.float32)
    out = cv2.remap(image, map_x, grid_y, cv2.INTER_LINEAR, borderValue=255)
    page = np.full((side, side), 255, np.uint8)
    page[(side - h) // 2:(side - h) // 2 + h] = out
    return page


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, help="a data set with a test split")
    ap.add_argument("--reading", choices=sorted(READINGS), default="legs")
    ap.add_argument("--families", default="trousers,shorts")
    ap.add_argument("--offset", type=int, default=0)
    ap.add_argument("--limit", type=int, default=80)
    ap.add_argument("--wide", type=float, default=2.0, help="largest widening factor (2.0)")
    ap.add_argument("--flare", type=float, default=1.0, help="largest flare factor (1.0)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--arm-angle", help="LO,HI: fresh garments with their arms this low")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--checkpoint", help="a model file (the shipped one by default)")
    ap.add_argument("--json", type=Path, help="also write every sketch's row here")
    args = ap.parse_args()
    if not (args.data or args.arm_angle):
        ap.error("give --data (its test garments) or --arm-angle (fresh garments)")
    torch.set_num_threads(args.threads)
    families = args.families.split(",")
    if args.arm_angle:
        low, high = (float(v) for v in args.arm_angle.split(","))
        ids = [f"{960000 + i:06d}_{families[i % len(families)]}"
               for i in range(args.offset, args.offset + args.limit)]
    else:
        ids = [g for g in json.loads((args.data / "split.json").read_text())["test"]
               if g.split("_", 1)[1] in families][args.offset:args.offset + args.limit]
    pipe = pipeline.Pipeline.load(args.checkpoint)
    switches, reader = READINGS[args.reading]
    shipped = {name: getattr(pipeline, name) for name, _ in switches}
    rng = np.random.default_rng(args.seed)
    rows = []
    for gid in ids:
        family = gid.split("_", 1)[1]
        if args.arm_angle:
            g = generate_garment(family, int(gid.split("_")[0]),
                                 {"arm_angle_deg": float(rng.uniform(low, high))})
            views = render_contours(g.vertices, g.faces, azimuth_camera(0.0))
            maps = (views.outline, views.interior, views.mask)
        else:
            maps = unpack_views(np.load(args.data / "garments" / gid / "sketches.npy",
                                        mmap_mode="r")[0])
        image = augment_sketch(maps[0], maps[1], maps[2], rng, p_doodle=1.0)
        factor = float(np.exp(rng.uniform(0, np.log(args.wide)))) if args.wide > 1 else 1.0
        flare = float(rng.uniform(1.0, args.flare)) if args.flare > 1 else 1.0
        image = flared(widened(image, factor), flare)
        prepared = prepare_sketch(image)
        drawn = framed(drawing_silhouette(((1 - prepared) * 255).astype(np.uint8)))
        row = {"id": gid, "family": family, "factor": factor, "flare": flare,
               "drawn": reader is not None and reader(prepared) is not None}
        truth = (load_stored_mesh(args.data / "garments" / gid)
                 if not args.arm_angle and factor == 1.0 and flare == 1.0 else None)
        for mode, values in (("base", dict(switches)), ("read", shipped)):
            for name, value in values.items():
                setattr(pipeline, name, value)
            try:
                t = time.perf_counter()
                g = pipe.generate(image)
                row[mode] = {"kind": pipe.kind(g.latent), "seconds": time.perf_counter() - t,
                             "iou": iou(drawn, framed(front_silhouette(g.vertices, g.faces))),
                             "reading": g.reading, "torn": pipe.torn(g),
                             "pieces": pipeline.pieces(g),
                             "parts": reader is not None and pipeline.draws(reader, g)}
                if truth is not None:  # the drawing has the garment's own proportions
                    row[mode]["chamfer"] = evaluate_pair((g.vertices, g.faces), truth,
                                                         np.random.default_rng(0))["chamfer"]
            finally:
                for name, value in shipped.items():
                    setattr(pipeline, name, value)
        rows.append(row)
        if row["base"]["kind"] != row["read"]["kind"]:
            print(f"{gid} widened {factor:.2f} flared {flare:.2f}: {row['base']['kind']} -> "
                  f"{row['read']['kind']}, IoU {row['base']['iou']:.2f} -> "
                  f"{row['read']['iou']:.2f}, "
                  f"{row['read']['seconds'] - row['base']['seconds']:+.2f} s", flush=True)
    source = (f"fresh {args.families} with their arms {args.arm_angle} degrees low"
              if args.arm_angle else f"test {args.families}")
    print(f"\n{len(rows)} doodle-style redraws of {source} (from #{args.offset}), "
          f"widened 1-{args.wide}x, flared 1-{args.flare}x, seed {args.seed}")
    for mode, what in (("base", f"without the {args.reading} reading"),
                       ("read", "with it (shipped)")):
        right = sum(r[mode]["kind"] == r["family"] for r in rows)
        parts = sum(r[mode]["parts"] for r in rows)
        drawn = sum(r[mode]["parts"] for r in rows if r["drawn"])
        shown = (f"its front sketch shows {args.reading} {parts}/{len(rows)} ({drawn}/"
                 f"{sum(r['drawn'] for r in rows)} where the drawing shows them), "
                 if reader is not None else "")
        shown += (f"torn {sum(r[mode]['torn'] for r in rows)}, in one piece "
                  f"{sum(r[mode]['pieces'] == 1 for r in rows)}, ")
        chamfers = [r[mode]["chamfer"] for r in rows if "chamfer" in r[mode]]
        if chamfers:
            shown += (f"chamfer x1e-3 {statistics.mean(chamfers) * 1e3:.3f} (median "
                      f"{statistics.median(chamfers) * 1e3:.3f}), ")
        print(f"  {what:25s} own family {right}/{len(rows)}, {shown}silhouette IoU mean "
              f"{statistics.mean(r[mode]['iou'] for r in rows):.3f}, time median "
              f"{statistics.median(r[mode]['seconds'] for r in rows):.2f} s")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    read = [r for r in rows if r["read"]["reading"] != r["base"]["reading"]]
    print(f"  readings changed: {len(read)}",
          dict(Counter(f"{r['family']}: {r['base']['kind']} ({r['base']['reading']}) -> "
                       f"{r['read']['kind']} ({r['read']['reading']})" for r in read)))


if __name__ == "__main__":
    main()
