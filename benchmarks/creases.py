"""Creases the extraction leaves in decoded garments: neighbouring faces that face opposite ways.

    .venv/bin/python benchmarks/creases.py [--data DATA] [--limit 116]
        [--real ../shared/data/real-dev] [--fresh N] [--resolution 128] [--checkpoint C]
        [--threads 2] [--json rows.json]

A learned field's gradients leave pseudo-signs that are noise where the field flattens out at
its floor, and marching cubes wraps a cell-sized blister or pleat round each wrong sign; the
viewer shades the back of the folded face, a dark speck (``pseudo_signs``). Every garment is
made by ``sketch2cloth generate``'s path three ways in one process, the speck rules of
``sketch2cloth.extract.udf_to_mesh`` set as:

- ``none``: no speck rule (the extraction before session 45);
- ``alone``: session 45's rule only (a vertex with at most one of its five or six neighbours
  on its side turns), one round;
- ``shipped``: the rules as the module ships them.

Per garment: ``folded_edges`` of the mesh, chamfer x1e-3 against the truth (Sketch2Mesh
protocol, sampling seed 0), boundary loops; then each way's total folds, chamfer mean
(median), loops right, one piece, per-garment chamfer ratio against ``none`` and time, over
the whole set and per family.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from silhouette_warp import add_set_arguments, by_family, case_sets_of  # noqa: E402

from sketch2cloth.evaluation.metrics import chamfer  # noqa: E402
from sketch2cloth.extract import udf_to_mesh  # noqa: E402
from sketch2cloth.geometry.topology import (  # noqa: E402
    boundary_loops,
    connected_components,
    folded_edges,
)
from sketch2cloth.pipeline import Pipeline  # noqa: E402

RULES = {
    "none": {"_SPECK_AGREEING": -1, "_SPECK_DIFFERING": 7, "_SPECK_ROUNDS": 1},
    "alone": {"_SPECK_AGREEING": 1, "_SPECK_DIFFERING": 7, "_SPECK_ROUNDS": 1},
    "shipped": {name: getattr(udf_to_mesh, name)
                for name in ("_SPECK_AGREEING", "_SPECK_DIFFERING", "_SPECK_ROUNDS")},
}
"""The speck rules' constants each way (a vertex never has 7 grid neighbours, nor fewer than
0 agreeing)."""


def score(pipe: Pipeline, case, resolution: int) -> dict:
    """One garment's row: folds, chamfer, loops, pieces and time each way."""
    name, family, sketch, truth, loops = case
    row = {"id": name, "family": family}
    for way, constants in RULES.items():
        for constant, value in constants.items():
            setattr(udf_to_mesh, constant, value)
        start = time.perf_counter()
        garment = pipe.generate(sketch, resolution=resolution)
        seconds = time.perf_counter() - start
        found = len(boundary_loops(garment.faces))
        row[way] = {
            "folds": folded_edges(garment.vertices, garment.faces),
            "chamfer": 1e3 * chamfer((garment.vertices, garment.faces), truth,
                                     rng=np.random.default_rng(0)),
            "loops": found, "loops_right": None if loops is None else found == loops,
            "one_piece": connected_components(garment.faces)[0] == 1, "seconds": seconds,
        }
    for constant, value in RULES["shipped"].items():
        setattr(udf_to_mesh, constant, value)
    return row


def line(group: list[dict], way: str) -> str:
    chamfers = [r[way]["chamfer"] for r in group]
    ratio = statistics.median(r[way]["chamfer"] / r["none"]["chamfer"] for r in group)
    text = (f"folds {sum(r[way]['folds'] for r in group):6d}  chamfer "
            f"{statistics.fmean(chamfers):6.3f} ({statistics.median(chamfers):.3f}), median "
            f"ratio to none {ratio:.3f}  one piece {sum(r[way]['one_piece'] for r in group)}")
    if all(r[way]["loops_right"] is not None for r in group):
        text += f"  loops right {sum(r[way]['loops_right'] for r in group)}"
    return text + f"  time median {statistics.median(r[way]['seconds'] for r in group):.2f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_set_arguments(ap)
    ap.add_argument("--resolution", type=int, default=128, help="grid cells per axis (128)")
    ap.add_argument("--checkpoint", help="model file (default: the shipped model)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", type=Path, help="also write every garment's row here")
    args = ap.parse_args()
    sets = case_sets_of(ap, args)
    torch.set_num_threads(args.threads)
    pipe = Pipeline.load(args.checkpoint, threads=args.threads)
    results = {}
    for title, cases in sets:
        rows = results.setdefault(title, [])
        for case in cases:
            rows.append(score(pipe, case, args.resolution))
            r = rows[-1]
            cells = "  ".join(f"{way} {r[way]['folds']:5d} / {r[way]['chamfer']:6.3f}"
                              for way in RULES)
            print(f"[{len(rows):3d}] {r['id']:32s} folds / chamfer: {cells}", flush=True)
    for title, rows in results.items():
        print(f"\n{title}: {len(rows)} garments")
        for way in RULES:
            print(f"  {way:8s} {line(rows, way)}")
        for family, group in by_family(rows).items():
            print(f"  {family} ({len(group)})")
            for way in RULES:
                print(f"    {way:8s} {line(group, way)}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
