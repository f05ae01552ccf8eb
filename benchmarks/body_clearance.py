"""Do procedural garments hold the body they are made around? Their depth against the body's.

    .venv/bin/python benchmarks/body_clearance.py [--per-family 40] [--seed 960000]
        [--generator 4]

Each garment (``generate_garment``, family i mod 8, seed ``--seed`` + i: garments no data set
holds) is taken back to centimetres around its body proxy (``Garment.center_cm``, ``scale``).
At the body's chest (6 cm below the armpit), waist and hip the garment's front and back are
read on a strip 2 cm high and a fifth of the body's half-width either side of the centre line;
half their distance is the garment's half-depth there, printed over the body's half-depth
(``chest_half_depth`` ...). Below 1, the cloth runs inside the body, which no worn garment
does: the generator draws a cross-section's depth over width (``torso_aspect``,
``depth_aspect``) without looking at the body's depth. Heights a garment does not cover, or
where it has no cloth on both sides of the strip (an open jacket's front), are skipped.
Session 28's figures are in the model card ("Session 28: the depth a front view does not
show").
"""

from __future__ import annotations

import argparse
import collections
import statistics

import numpy as np

from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import (
    GENERATOR_VERSION,
    GENERATOR_VERSIONS,
    generate_garment,
)

STRIP_CM = 2.0
CENTRE_SHARE = 0.2


def half_depths(vertices_cm: np.ndarray, body: dict) -> dict[str, float]:
    """Garment half-depth over the body's at the chest, waist and hip it covers."""
    out = {}
    for name, height, half_depth, half_width in (
            ("chest", body["armpit_y"] - 6.0, body["chest_half_depth"],
             body["chest_half_width"]),
            ("waist", body["waist_y"], body["waist_half_depth"], body["waist_half_width"]),
            ("hip", body["hip_y"], body["hip_half_depth"], body["hip_half_width"])):
        y = vertices_cm[:, 1]
        if y.min() > height - 2 * STRIP_CM or y.max() < height + 2 * STRIP_CM:
            continue
        strip = vertices_cm[(np.abs(y - height) < STRIP_CM)
                            & (np.abs(vertices_cm[:, 0]) < CENTRE_SHARE * half_width)]
        front, back = strip[strip[:, 2] > 0, 2], strip[strip[:, 2] < 0, 2]
        if len(front) < 3 or len(back) < 3:
            continue
        out[name] = float((front.max() - back.min()) / 2.0 / half_depth)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--per-family", type=int, default=40)
    ap.add_argument("--seed", type=int, default=960000)
    ap.add_argument("--generator", type=int, default=GENERATOR_VERSION,
                    help=f"generator version, one of {GENERATOR_VERSIONS}")
    args = ap.parse_args()
    if args.per_family < 1:
        ap.error("--per-family must be at least 1")
    families = list(FAMILIES)
    ratios: dict[tuple[str, str], list[float]] = collections.defaultdict(list)
    for i in range(args.per_family * len(families)):
        family = families[i % len(families)]
        garment = generate_garment(family, args.seed + i, version=args.generator)
        cm = garment.vertices / garment.scale + garment.center_cm
        for height, ratio in half_depths(cm, garment.body).items():
            ratios[(family, height)].append(ratio)
    print(f"garment half-depth over the body's, {args.per_family} garments a family "
          f"(seeds {args.seed}+, generator version {args.generator}); below 1: the cloth runs "
          f"inside the body")
    inside = total = 0
    for family in families:
        for height in ("chest", "waist", "hip"):
            values = ratios.get((family, height))
            if not values:
                continue
            below = sum(v < 1.0 for v in values)
            inside, total = inside + below, total + len(values)
            print(f"  {family:10s} {height:5s} n {len(values):3d}  min {min(values):.2f}  "
                  f"median {statistics.median(values):.2f}  inside the body {below:3d} "
                  f"({below / len(values):.0%})")
    print(f"all: inside the body at {inside} of {total} readings ({inside / max(total, 1):.0%})")


if __name__ == "__main__":
    main()
