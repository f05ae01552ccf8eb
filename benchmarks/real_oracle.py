"""How far the decoder can draw real garments: the best code for each against the encoder's.

    .venv/bin/python benchmarks/real_oracle.py [--real ../shared/data/real-dev]
        [--checkpoint C] [--steps 400] [--threads 2] [--candidates 256]
    .venv/bin/python benchmarks/real_oracle.py --data DATA [--limit 116] [--family skirt]

For every real garment mesh of the folder, the garment is generated from its front sketch
(rendered by the project's renderer, as ``evaluate --real`` does; ``Pipeline.generate``, the
plain path), and a code is fitted to the garment itself: the decoder frozen, the code starts
at the encoder's and takes ``--steps`` Adam steps (lr 3e-3) on the paper's clamped L1
(delta 0.1) between the decoder's distances and the garment's exact UDF at 8,192 of its
120,000 UDF samples a step, plus 1e-4 times the code's squared norm. Both meshes are
extracted at 128 the same way and scored in the Sketch2Mesh protocol (chamfer x1e-3, one
sampling, seed 0).

The fitted code sees the garment, so it is not a method: it bounds what a better reading of
the sketch could give with this decoder. If it is far below the encoder's figure, the gap to
the real garments is the encoder's (what the sketch is read as), not the decoder's capacity.

A free code can leave the garments the decoder learned: it may draw a torn or crumpled sheet
that lies near the garment's surface and scores well. So each best code's mesh is also
checked for being a garment of the garment's family (``whole``: one piece, and boundary loops
its family can have, ``family_loops``; the family is the data set's or the file name's), and
the best *training* code is found too: of the ``--candidates`` training codes nearest the
encoder's code and as many nearest the fitted one, the one whose field fits the garment's UDF
samples best (the same clamped L1 on 4,096 fixed samples). That one is a garment the model
knows, so its chamfer bounds what a perfect choice among them would give (retrieval by the
field, not by the sketch). ``--candidates 0`` skips it. About 2 minutes for the 8 dev garments
on 2 threads without the training codes; ranking them decodes up to twice ``--candidates``
codes a garment, about 25 ms each.

With ``--data`` the garments are a data set's test split instead (the first ``--limit``, or
those of one ``--family``): the sketch is the stored front view and the samples the stored
120,000, as ``evaluate`` and training read them. Session 16, the shipped model on the first
37 test garments of version 3: the encoder's garments 1.28 x1e-3 on average, the best codes
0.47; its worst, a dress, a skirt and shorts, 5.20 / 4.10 / 3.18 against 0.73 / 0.31 / 0.58.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import numpy as np
import torch

from sketch2cloth.dataset.build import guess_family, load_stored_mesh, stored_sketch
from sketch2cloth.dataset.ingest import MESH_SUFFIXES, load_garment_mesh
from sketch2cloth.dataset.samples import sample_udf
from sketch2cloth.evaluation.metrics import chamfer
from sketch2cloth.garments.families import FAMILIES, family_loops
from sketch2cloth.geometry.topology import boundary_loops
from sketch2cloth.model.losses import clamped_l1
from sketch2cloth.pipeline import Garment3D, Pipeline, pieces
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch

REPO = Path(__file__).resolve().parents[1]
BATCH = 8192
DELTA = 0.1
LATENT_WEIGHT = 1e-4
SCORE_POINTS = 4096
"""UDF samples the training codes are ranked on (the same ones for every code)."""
SCORE_BATCH = 32
"""Training codes decoded at once while ranking them."""


def best_code(pipe: Pipeline, start: np.ndarray, points: np.ndarray, distances: np.ndarray,
              steps: int, seed: int = 0) -> tuple[np.ndarray, float]:
    """The code the frozen decoder fits a garment's UDF samples best with, and its last loss."""
    decoder = pipe.model.decoder
    for p in decoder.parameters():
        p.requires_grad_(False)
    pts = torch.from_numpy(points.astype(np.float32))
    dist = torch.from_numpy(distances.astype(np.float32))
    z = torch.from_numpy(start.astype(np.float32))[None].clone().requires_grad_(True)
    opt = torch.optim.Adam([z], lr=3e-3)
    gen = torch.Generator().manual_seed(seed)
    loss = torch.tensor(0.0)
    for _ in range(steps):
        idx = torch.randint(0, len(pts), (BATCH,), generator=gen)
        pred = decoder.query(decoder.prepare(z), pts[idx][None])[0]
        loss = clamped_l1(pred, dist[idx], DELTA) + LATENT_WEIGHT * z.square().sum()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return z.detach()[0].numpy(), float(loss.detach())


def best_training_code(pipe: Pipeline, codes: np.ndarray, near: list[np.ndarray],
                       points: np.ndarray, distances: np.ndarray,
                       candidates: int) -> tuple[int, float]:
    """The training code whose field fits a garment's UDF samples best: the index into
    ``codes`` (the model's (K, L) float32 training codes) and its clamped L1, among the
    ``candidates`` nearest each code of ``near`` (the encoder's, the fitted one), on
    SCORE_POINTS fixed samples."""
    pool = np.unique(np.concatenate([
        np.argsort(((codes - np.asarray(z, np.float32)) ** 2).sum(axis=1))[:candidates]
        for z in near]))
    pick = np.random.default_rng(1).choice(len(points), min(SCORE_POINTS, len(points)),
                                           replace=False)
    pts = torch.from_numpy(points[pick].astype(np.float32))
    dist = torch.from_numpy(distances[pick].astype(np.float32))
    decoder = pipe.model.decoder
    scores = []
    with torch.no_grad():
        for i in range(0, len(pool), SCORE_BATCH):
            z = torch.from_numpy(codes[pool[i:i + SCORE_BATCH]])
            pred = decoder.query(decoder.prepare(z), pts.expand(len(z), -1, -1).contiguous())
            scores += [float(clamped_l1(row[None], dist[None], DELTA)) for row in pred]
    best = int(np.argmin(scores))
    return int(pool[best]), float(scores[best])


def whole(garment: Garment3D, family: str | None) -> bool | None:
    """Whether a mesh is a garment of ``family``: one piece, with boundary loops the family
    can have; None when the family is not one of the generator's."""
    if family not in FAMILIES:
        return None
    return pieces(garment) == 1 and len(boundary_loops(garment.faces)) in family_loops(family)


def _said(flag: bool | None) -> str:
    return {True: "whole", False: "not whole", None: "family unknown"}[flag]


def _share(flags: list[bool | None]) -> str:
    known = [f for f in flags if f is not None]
    return f"{sum(known)}/{len(known)}" if known else "n/a"


def real_garments(folder: Path):
    """(name, family, truth mesh, front sketch, UDF points, distances) of every mesh file of a
    folder (the family guessed from the file name, as ``evaluate --real`` does)."""
    paths = sorted(p for p in folder.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
    for path in paths:
        vertices, faces = load_garment_mesh(path)
        samples = sample_udf(vertices, faces, np.random.default_rng(0))
        yield (path.stem, guess_family(path.stem), (vertices, faces),
               render_sketch(vertices, faces, azimuth_camera(0)), samples.points,
               samples.distances)


def test_garments(root: Path, limit: int | None, family: str | None):
    """The same for a data set's test split, from what the set stores."""
    ids = json.loads((root / "split.json").read_text())["test"]
    if family:  # from meta.json, as evaluate reads it: an ingested mesh's id names none
        ids = [g for g in ids if json.loads((root / "garments" / g / "meta.json").read_text())
               .get("family") == family]
    for gid in ids[:limit]:
        folder = root / "garments" / gid
        family = json.loads((folder / "meta.json").read_text()).get("family")
        yield (gid, family, load_stored_mesh(folder), stored_sketch(folder, 0),
               np.load(folder / "points.npy").astype(np.float32),
               np.load(folder / "udf.npy").astype(np.float32))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--real", type=Path, default=REPO.parent / "shared/data/real-dev")
    ap.add_argument("--data", type=Path, help="a data set: its test garments instead of --real")
    ap.add_argument("--limit", type=int, help="with --data: the first N test garments")
    ap.add_argument("--family", help="with --data: only this family's test garments")
    ap.add_argument("--checkpoint")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--candidates", type=int, default=256,
                    help="training codes nearest the encoder's and the fitted code ranked by "
                         "their field's fit (0: skip the best training code)")
    args = ap.parse_args()
    if args.steps < 1:
        ap.error("--steps must be at least 1")
    if args.candidates < 0:
        ap.error("--candidates must be at least 0")
    if args.data is not None:
        if not (args.data / "split.json").is_file():
            ap.error(f"{args.data} is not a data set folder (no split.json)")
        garments = test_garments(args.data, args.limit, args.family)
        what = f"test garments of {args.data}"
    else:
        if not any(p.suffix.lower() in MESH_SUFFIXES for p in args.real.iterdir()):
            ap.error(f"no OBJ or PLY garments in {args.real}")
        garments = real_garments(args.real)
        what = "real garments"
    torch.set_num_threads(args.threads)
    pipe = Pipeline.load(args.checkpoint)
    codes = pipe.info.get("train_codes")
    codes = np.asarray(codes, dtype=np.float32) if codes is not None else None
    known = args.candidates > 0 and codes is not None
    if args.candidates > 0 and not known:
        print("the model holds no training codes: no best training code", flush=True)
    ours, best, trained = [], [], []
    whole_best, whole_trained = [], []
    for name, family, truth, sketch, points, distances in garments:
        garment = pipe.generate(sketch)
        start = pipe.encode(sketch)
        z, loss = best_code(pipe, start, points, distances, args.steps)
        fitted = pipe.mesh_from_latent(z)
        a = chamfer((garment.vertices, garment.faces), truth, rng=np.random.default_rng(0)) * 1e3
        b = chamfer((fitted.vertices, fitted.faces), truth, rng=np.random.default_rng(0)) * 1e3
        ours.append(a)
        best.append(b)
        whole_best.append(whole(fitted, family))
        line = (f"{name:34s} encoder {a:6.2f}  best code {b:6.2f} ({_said(whole_best[-1])}, "
                f"L1 {loss:.4f}, moved {np.linalg.norm(z - start):.1f})")
        if known:
            index, fit = best_training_code(pipe, codes, [start, z], points, distances,
                                            args.candidates)
            mesh = pipe.mesh_from_latent(codes[index])
            c = chamfer((mesh.vertices, mesh.faces), truth, rng=np.random.default_rng(0)) * 1e3
            trained.append(c)
            whole_trained.append(whole(mesh, family))
            ids = pipe.info.get("train_ids")
            label = ids[index] if ids is not None and len(ids) > index else f"#{index}"
            line += (f"  best training code {c:6.2f} ({label}, {_said(whole_trained[-1])}, "
                     f"L1 {fit:.4f})")
        print(line, flush=True)
    if not ours:
        ap.error("no garments to measure")
    summary = (f"\nmodel {args.checkpoint or 'shipped'}: {len(ours)} {what}, chamfer x1e-3 "
               f"mean: encoder {statistics.fmean(ours):.2f}, best code "
               f"{statistics.fmean(best):.2f} ({args.steps} steps; whole {_share(whole_best)})")
    if trained:
        summary += (f", best training code {statistics.fmean(trained):.2f} (of "
                    f"{2 * args.candidates} nearest at most; whole {_share(whole_trained)})")
    print(summary)


if __name__ == "__main__":
    main()
