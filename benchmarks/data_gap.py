"""How near the procedural garments come to real ones: two generator versions, side by side.

    .venv/bin/python benchmarks/data_gap.py [--versions 6 7] [--pool 100]
        [--real ../shared/data/real-dev] [--only skirt dress] [--workers 2]

The model can only draw what its training garments look like, so a generator change is worth
a data build and a training run only when its garments come nearer the real ones. This measures
it without training: for every real mesh of the folder (normalised as training meshes are), a
pool of ``--pool`` procedural garments of its family (``guess_family`` of its file name; the
same seeds for every version, so the versions are paired) is fitted to the real garment's front
sketch the way the pipeline fits a decoded mesh (``box_fit`` to the sketch's box, then
``silhouette_warp`` onto its silhouette; always, where the pipeline keeps a warp only when it
loses no drawn sleeve or leg), and each is scored against the real mesh (chamfer x1e-3,
Sketch2Mesh protocol). What is left after the fit is what the front view cannot show
and a model trained on these garments would have to guess: depth, the hem's waves, the cloth's
folds. Raw chamfer without the fit is not useful: the silhouette, which the sketch gives the
pipeline anyway, swamps it.

Prints, per garment and version, the best of the pool, the mean of its best five and its
median, then the means over the garments, all measured in this run.
"""

from __future__ import annotations

import argparse
import statistics
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path

import numpy as np

from sketch2cloth.dataset.build import guess_family
from sketch2cloth.dataset.ingest import load_garment_mesh
from sketch2cloth.evaluation.metrics import chamfer
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.garments.versions import GENERATOR_VERSION, GENERATOR_VERSIONS
from sketch2cloth.pipeline import box_fit
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.preprocess import prepare_sketch
from sketch2cloth.warp import silhouette_warp

REPO = Path(__file__).resolve().parents[1]
FIRST_SEED = 100_000
"""The pool's seeds start here, past the seeds a default data build trains on."""


def fitted_chamfer(seed: int, family: str, version: int, prepared: np.ndarray,
                   real: tuple[np.ndarray, np.ndarray]) -> float:
    """Chamfer x1e-3 of one procedural garment, fitted to the real one's front sketch."""
    g = generate_garment(family, seed, version=version)
    v, _scale = box_fit(g.vertices, prepared)
    v = silhouette_warp(v, g.faces, prepared).apply(v)
    return chamfer((v, g.faces), real, rng=np.random.default_rng(0)) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--versions", type=int, nargs="+",
                    default=[GENERATOR_VERSION - 1, GENERATOR_VERSION])
    ap.add_argument("--pool", type=int, default=100, help="procedural garments per real one")
    ap.add_argument("--real", type=Path, default=REPO.parent / "shared/data/real-dev")
    ap.add_argument("--only", nargs="+", help="measure only the real garments of these families")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    unknown = [v for v in args.versions if v not in GENERATOR_VERSIONS]
    if unknown:
        raise SystemExit(f"unknown generator version(s) {unknown}; this sketch2cloth makes "
                         f"{', '.join(map(str, GENERATOR_VERSIONS))}")
    if args.pool < 1:
        raise SystemExit("--pool must be at least 1")
    paths = sorted(p for p in args.real.iterdir() if p.suffix.lower() in (".obj", ".ply"))
    if not paths:
        raise SystemExit(f"no OBJ/PLY meshes in {args.real}")
    seeds = range(FIRST_SEED, FIRST_SEED + args.pool)
    best: dict[int, list[float]] = {v: [] for v in args.versions}
    print(f"pool of {args.pool} per garment; chamfer x1e-3 after box_fit + silhouette_warp "
          f"(best / mean of best 5 / median)")
    print(f"{'garment':36s} {'family':9s} " + " ".join(f"{'version ' + str(v):>22s}"
                                                     for v in args.versions))
    with ProcessPoolExecutor(args.workers) as pool:
        for path in paths:
            family = guess_family(path.stem)
            if family == "unknown" or (args.only and family not in args.only):
                continue
            real = load_garment_mesh(path)
            prepared = prepare_sketch(render_sketch(*real, azimuth_camera(0)))
            cells = []
            for version in args.versions:
                score = partial(fitted_chamfer, family=family, version=version,
                                prepared=prepared, real=real)
                values = sorted(pool.map(score, seeds, chunksize=4))
                best[version].append(values[0])
                cells.append(f"{values[0]:6.2f} {statistics.mean(values[:5]):6.2f} "
                             f"{statistics.median(values):7.2f}")
            print(f"{path.stem:36s} {family:9s} " + " ".join(f"{c:>22s}" for c in cells),
                  flush=True)
    if not best[args.versions[0]]:
        raise SystemExit("no real garment of a known family to measure")
    print(f"{'mean of the best':46s} " + " ".join(f"{statistics.mean(best[v]):22.2f}"
                                                 for v in args.versions))


if __name__ == "__main__":
    main()
