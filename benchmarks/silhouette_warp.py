"""The silhouette warp (``sketch2cloth.warp``) against the same pipeline without it, in one run.

    .venv/bin/python benchmarks/silhouette_warp.py [--data DATA] [--limit 116]
        [--real ../shared/data/real-dev] [--fresh 0] [--fit] [--checkpoint C] [--threads 2]
        [--json rows.json]

Every sketch is turned into a garment twice by one loaded model: with
``pipeline.FOLLOW_SILHOUETTE`` off (the baseline: box fit only) and on (as shipped), and both
meshes are scored against the truth by ``evaluate_pair`` with the same sampling seed: chamfer
x1e-3 (Sketch2Mesh protocol), EMD x1e-2, F@0.01, boundary loops against the garment's count
and one component. Sets:

- ``--data``: the first ``--limit`` test garments of a data set, from their stored front-view
  training sketch (view 0), as ``sketch2cloth evaluate`` does;
- ``--doodle``: the same test garments' front views redrawn doodle-style (``augment_sketch``'s
  doodle regime, seed 7: wobbly strokes, tilted and sheared, gaps), scored against the
  garment drawn: a rough drawing of a garment should still give that garment;
- ``--real``: every mesh of the folder, from the front contour sketch the project's renderer
  draws of it (as ``evaluate --real``);
- ``--fresh N``: N garments of each family that no data set holds (family i mod 8, seed
  900000 + i, as ``benchmarks/fresh_garments.py``), from their clean front sketch.

``--fit`` also scores ``generate(fit=True)`` both ways (about 5 s a sketch more). Printed per
set: the means (chamfer's median in brackets), how many garments the warp made better, per
family, and the garments it changed most. Session 26's figures are in the model card
("Session 26: garments follow the drawn silhouette").
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import torch

import sketch2cloth.pipeline as pipeline
from sketch2cloth.dataset.build import guess_family, load_stored_mesh, stored_sketch, unpack_views
from sketch2cloth.dataset.ingest import load_garment_mesh
from sketch2cloth.evaluation.metrics import evaluate_pair
from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.augment import augment_sketch

Case = tuple[str, str, np.ndarray, tuple[np.ndarray, np.ndarray], int | None]
"""(name, family, front sketch, (true vertices, faces), expected boundary loops or None)."""


def test_cases(data: Path, limit: int) -> Iterator[Case]:
    split = data / "split.json"
    if not split.is_file():
        raise SystemExit(f"{data} is not a data set folder (no split.json)")
    for gid in json.loads(split.read_text())["test"][:limit]:
        folder = data / "garments" / gid
        meta = json.loads((folder / "meta.json").read_text())
        yield (gid, meta.get("family", "unknown"), stored_sketch(folder, 0),
               load_stored_mesh(folder)[:2], meta.get("expected_boundary_loops"))


def doodle_cases(data: Path, limit: int, seed: int = 7) -> Iterator[Case]:
    """The test garments' front views redrawn doodle-style (``augment_sketch``'s doodle regime:
    wobbly, tilted, sheared strokes, as ``benchmarks/family_redraws.py --wide 1`` draws them)."""
    rng = np.random.default_rng(seed)
    for gid, family, _, truth, loops in test_cases(data, limit):
        maps = unpack_views(np.load(data / "garments" / gid / "sketches.npy", mmap_mode="r")[0])
        yield (gid, family, augment_sketch(maps[0], maps[1], maps[2], rng, p_doodle=1.0),
               truth, loops)


def real_cases(folder: Path) -> Iterator[Case]:
    paths = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".obj", ".ply"))
    if not paths:
        raise SystemExit(f"{folder} holds no .obj or .ply meshes")
    for path in paths:
        vertices, faces = load_garment_mesh(path)[:2]
        yield (path.stem, guess_family(path.stem),
               render_sketch(vertices, faces, azimuth_camera(0)), (vertices, faces), None)


def fresh_cases(per_family: int, seed: int = 900000) -> Iterator[Case]:
    families = list(FAMILIES)
    for i in range(per_family * len(families)):
        family = families[i % len(families)]
        garment = generate_garment(family, seed + i)
        yield (f"{family}-{seed + i}", family,
               render_sketch(garment.vertices, garment.faces, azimuth_camera(0)),
               (garment.vertices, garment.faces), int(garment.expected_loops))


def by_family(rows: list[dict]) -> dict[str, list[dict]]:
    """The rows grouped by their ``family``, families in alphabetical order."""
    groups = collections.defaultdict(list)
    for row in rows:
        groups[row["family"]].append(row)
    return dict(sorted(groups.items()))


def case_sets(data: Path | None, limit: int, doodle: bool, real: Path | None,
              fresh: int) -> list[tuple[str, Iterator[Case]]]:
    """(title, cases) of each set asked for: ``data``'s first ``limit`` test garments,
    ``doodle``-style redraws of them, the ``real`` meshes, ``fresh`` garments per family."""
    sets = []
    if data is not None:
        sets.append((f"test split of {data} (first {limit})", test_cases(data, limit)))
        if doodle:
            sets.append(("doodle-style redraws of those (seed 7)", doodle_cases(data, limit)))
    if real is not None:
        sets.append((f"real meshes of {real}", real_cases(real)))
    if fresh >= 1:
        sets.append((f"fresh garments ({fresh} per family, seeds 900000+)",
                     fresh_cases(fresh)))
    return sets


def add_set_arguments(ap: argparse.ArgumentParser) -> None:
    """The options that choose the sets (``case_sets``): --data, --limit, --doodle, --real,
    --fresh."""
    ap.add_argument("--data", type=Path, help="data set whose test garments to use")
    ap.add_argument("--limit", type=int, default=116, help="first test garments (116)")
    ap.add_argument("--doodle", action="store_true",
                    help="also the --data test garments redrawn doodle-style")
    ap.add_argument("--real", type=Path, help="folder of real garment meshes")
    ap.add_argument("--fresh", type=int, default=0, help="fresh garments per family (0)")


def case_sets_of(ap: argparse.ArgumentParser, args: argparse.Namespace
                 ) -> list[tuple[str, Iterator[Case]]]:
    """``case_sets`` of ``add_set_arguments``' options, checked (``ap.error`` if unusable)."""
    if args.data is None and args.real is None and args.fresh < 1:
        ap.error("give at least one of --data, --real, --fresh N")
    if args.doodle and args.data is None:
        ap.error("--doodle redraws the --data test garments: give --data")
    if args.limit < 1:
        ap.error("--limit must be at least 1")
    return case_sets(args.data, args.limit, args.doodle, args.real, args.fresh)


def score(pipe: pipeline.Pipeline, case: Case, fit: bool) -> dict:
    """The case's row: every metric of each way (``off``, ``on``; ``+fit`` ones with fit)."""
    name, family, sketch, truth, loops = case
    row: dict = {"id": name, "family": family}
    for fitted in (False, True) if fit else (False,):
        for follow in (False, True):
            pipeline.FOLLOW_SILHOUETTE = follow
            t = time.perf_counter()
            garment = pipe.generate(sketch, fit=fitted)
            seconds = time.perf_counter() - t
            way = ("on" if follow else "off") + ("+fit" if fitted else "")
            row[way] = {**evaluate_pair((garment.vertices, garment.faces), truth,
                                        np.random.default_rng(0), expected_loops=loops),
                        "seconds": seconds}
    pipeline.FOLLOW_SILHOUETTE = True
    return row


def _line(group: list[dict], way: str) -> str:
    chamfer = [r[way]["chamfer"] * 1e3 for r in group]
    text = (f"chamfer {statistics.fmean(chamfer):6.3f} ({statistics.median(chamfer):.3f})  "
            f"EMD {statistics.fmean(r[way]['emd'] for r in group) * 1e2:5.2f}  "
            f"F@0.01 {statistics.fmean(r[way]['fscore@0.01'] for r in group):.3f}  "
            f"one piece {sum(r[way]['one_component'] for r in group)}")
    if all(r[way].get("loops_match") is not None for r in group):
        text += f"  loops right {sum(r[way]['loops_match'] for r in group)}"
    return text + f"  time median {statistics.median(r[way]['seconds'] for r in group):.2f} s"


def report(title: str, rows: list[dict], fit: bool) -> None:
    print(f"\n{title}: {len(rows)} garments")
    pairs = [("off", "on")] + ([("off+fit", "on+fit")] if fit else [])
    for off, on in pairs:
        lower = sum(r[on]["chamfer"] < r[off]["chamfer"] for r in rows)
        print(f"  {off:8s} {_line(rows, off)}")
        print(f"  {on:8s} {_line(rows, on)}  (chamfer lower on {lower} of {len(rows)})")
    groups = by_family(rows)
    if len(groups) > 1:
        for family, group in groups.items():
            means = "  ".join(
                f"{way} {statistics.fmean(r[way]['chamfer'] for r in group) * 1e3:.3f}"
                for pair in pairs for way in pair)
            lower = sum(r["on"]["chamfer"] < r["off"]["chamfer"] for r in group)
            print(f"    {family:10s} n {len(group):3d}  {means}  (lower {lower})")
    changes = sorted(rows, key=lambda r: r["on"]["chamfer"] - r["off"]["chamfer"])
    worst = [r for r in changes[::-1][:3] if r["on"]["chamfer"] > r["off"]["chamfer"]]
    best = [r for r in changes[:3] if r["on"]["chamfer"] < r["off"]["chamfer"]]
    for label, picked in (("most improved", best), ("most worsened", worst)):
        print(f"  {label}: " + (", ".join(
            f"{r['id']} {r['off']['chamfer'] * 1e3:.3f} -> {r['on']['chamfer'] * 1e3:.3f}"
            for r in picked) or "none"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    add_set_arguments(ap)
    ap.add_argument("--fit", action="store_true", help="also score generate(fit=True)")
    ap.add_argument("--checkpoint", help="model file (default: the shipped model)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", type=Path, help="also write every garment's rows here")
    args = ap.parse_args()
    sets = case_sets_of(ap, args)
    torch.set_num_threads(args.threads)
    pipe = pipeline.Pipeline.load(args.checkpoint)
    results = {}
    for title, cases in sets:
        rows = []
        for case in cases:
            rows.append(score(pipe, case, args.fit))
            r = rows[-1]
            print(f"[{len(rows):3d}] {r['id']:28s} chamfer off {r['off']['chamfer'] * 1e3:6.3f}"
                  f"  on {r['on']['chamfer'] * 1e3:6.3f}", flush=True)
        results[title] = rows
    for title, rows in results.items():
        report(title, rows, args.fit)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1, default=float))


if __name__ == "__main__":
    main()
