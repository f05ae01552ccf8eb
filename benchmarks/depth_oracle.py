"""How much of the chamfer is depth a front sketch does not show: meshes given the truth's depth.

    .venv/bin/python benchmarks/depth_oracle.py [--data DATA] [--limit 116]
        [--real ../shared/data/real-dev] [--retrieval] [--knn 20] [--checkpoint C]
        [--threads 2] [--json rows.json]

A front view (orthographic, elevation 0, as ``conventions.md`` sets it) shows a garment's width
and height, not its depth: the procedural generator draws every garment's cross-section
aspect (``torso_aspect``, ``depth_aspect``, ``sleeve_aspect``, ``leg_aspect``, ``hem_round`` in
``garments/families.py``) uniformly and apart from everything its front view draws. Each mesh
is scored three ways with one sampling seed (chamfer x1e-3, the Sketch2Mesh protocol of
``evaluate_pair``):

- ``as made``: the mesh as the method made it;
- ``truth's depth``: its depth (z) scaled, about each height band's middle, by one factor that
  makes its median band depth the truth's (``BANDS`` bands of equal height, a band's depth
  the 2nd to 98th percentile of its vertices' z);
- ``best factor``: of ``FACTORS`` (0.6 to 1.6), the depth factor whose mesh lies nearest the
  truth, chosen on another sampling (seed 1) than the one it is scored on;
- ``depth per band``: each band's depth and middle set to the truth's, interpolated between
  band centres (a band's extent can mislead: a dress's long sleeves widen its bands' depth);
- ``band depths only``, ``band middles only``: the two halves of that apart, each band's
  depth scaled to the truth's about its own middle, or its middle moved to the truth's with
  its depth kept. A cross-section that lies off its middle (a worn top's front sloping back
  over the shoulders while its back hangs straight) shows in the second (session 34).

What the last two take off is error no reading of the front sketch can remove: it is an
upper bound on what predicting depth better could gain. Methods: ``ours`` (the shipped
pipeline, as ``sketch2cloth generate`` makes it) and, with ``--retrieval``, the nearest
training garment by the HOG descriptor of its front sketch (``sketch2cloth evaluate``'s
baseline, over the data set's training split).

``--knn K`` also asks whether the code carries depth the decoder does not draw: each band's
depth over width is predicted as the median of the K training garments whose stored codes lie
nearest the encoder's code of the sketch (their true meshes' bands; needs ``--data``), and its
mean absolute log error against the truth is printed beside that of the pipeline's own mesh.
Session 28's figures are in the model card ("Session 28: the depth a front view does not show").
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from silhouette_warp import Case, by_family, real_cases, test_cases  # noqa: E402

import sketch2cloth.pipeline as pipeline  # noqa: E402
from sketch2cloth.dataset.build import load_stored_mesh  # noqa: E402
from sketch2cloth.evaluation.baselines import RetrievalBaseline  # noqa: E402
from sketch2cloth.evaluation.metrics import (  # noqa: E402
    CHAMFER_POINTS,
    chamfer_points,
    sample_points,
)

BANDS = 8
WAYS = ("as made", "truth's depth", "best factor", "depth per band", "band depths only",
        "band middles only")
FACTORS = np.geomspace(0.6, 1.6, 21)
"""The depth factors ``best factor`` tries."""


def band_profile(vertices: np.ndarray, low: float, high: float) -> tuple[np.ndarray, ...]:
    """(BANDS,) depth, depth middle and width of the vertices in each height band of
    [low, high] (2nd-98th percentiles); a band with fewer than 20 vertices takes its
    neighbours' values, interpolated."""
    edges = np.linspace(low, high, BANDS + 1)
    out = np.full((3, BANDS), np.nan)
    for k in range(BANDS):
        inside = (vertices[:, 1] >= edges[k]) & (vertices[:, 1] <= edges[k + 1])
        if inside.sum() < 20:
            continue
        z0, z1 = np.percentile(vertices[inside, 2], [2, 98])
        x0, x1 = np.percentile(vertices[inside, 0], [2, 98])
        out[:, k] = (z1 - z0, (z0 + z1) / 2, x1 - x0)
    index = np.arange(BANDS)
    for row in out:
        known = ~np.isnan(row)
        row[~known] = np.interp(index[~known], index[known], row[known]) if known.any() else 0.0
    return out[0], out[1], out[2]


def with_depth(vertices: np.ndarray, low: float, high: float, scale: np.ndarray,
               middle: np.ndarray, shift: np.ndarray) -> np.ndarray:
    """``vertices`` with z scaled by ``scale`` about ``middle`` and moved by ``shift``, each
    (BANDS,) at the band centres of [low, high] and interpolated in height between them."""
    centres = low + (np.arange(BANDS) + 0.5) * (high - low) / BANDS
    y = vertices[:, 1]
    m = np.interp(y, centres, middle)
    out = np.array(vertices, dtype=np.float64, copy=True)
    out[:, 2] = m + (vertices[:, 2] - m) * np.interp(y, centres, scale) + np.interp(
        y, centres, shift)
    return out


def depth_ways(pred: tuple[np.ndarray, np.ndarray],
               truth: tuple[np.ndarray, np.ndarray]) -> dict[str, float]:
    """Chamfer x1e-3 of ``pred`` against ``truth`` as made and with the truth's depth (WAYS);
    every way samples with the same seed (``evaluate_pair``'s order: prediction, truth).
    Also the two depth factors (``truth's factor``, ``best of the factors``)."""
    v, f = np.asarray(pred[0], dtype=np.float64), np.asarray(pred[1])
    tv, tf = np.asarray(truth[0], dtype=np.float64), np.asarray(truth[1])
    low, high = min(v[:, 1].min(), tv[:, 1].min()), max(v[:, 1].max(), tv[:, 1].max())
    depth, middle, _ = band_profile(v, low, high)
    true_depth, true_middle, _ = band_profile(tv, low, high)
    one = float(np.median(true_depth) / max(float(np.median(depth)), 1e-6))
    def scaled(factor: float) -> np.ndarray:
        return with_depth(v, low, high, np.full(BANDS, factor), middle, np.zeros(BANDS))

    def chamfer_of(vertices: np.ndarray, seed: int) -> float:
        rng = np.random.default_rng(seed)
        pred_points = sample_points(vertices, f, CHAMFER_POINTS, rng)
        truth_points = sample_points(tv, tf, CHAMFER_POINTS, rng)
        return chamfer_points(pred_points, truth_points) * 1e3

    best = min(FACTORS, key=lambda factor: chamfer_of(scaled(factor), 1))
    meshes = {
        "as made": v,
        "truth's depth": scaled(one),
        "best factor": scaled(best),
        "depth per band": with_depth(v, low, high, true_depth / np.maximum(depth, 1e-6),
                                     middle, true_middle - middle),
        "band depths only": with_depth(v, low, high, true_depth / np.maximum(depth, 1e-6),
                                       middle, np.zeros(BANDS)),
        "band middles only": with_depth(v, low, high, np.ones(BANDS), middle,
                                        true_middle - middle),
    }
    out = {way: chamfer_of(vertices, 0) for way, vertices in meshes.items()}
    out.update({"truth's factor": one, "best of the factors": float(best)})
    return out


def log_aspect(vertices: np.ndarray) -> np.ndarray:
    """(BANDS,) log of depth over width per height band of the mesh's own height."""
    depth, _, width = band_profile(vertices, vertices[:, 1].min(), vertices[:, 1].max())
    return np.log(np.maximum(depth, 1e-4) / np.maximum(width, 1e-4))


class DepthFromCodes:
    """Each band's log depth over width as the median of the K training garments whose stored
    codes (the model's ``train_codes``) lie nearest a code."""

    def __init__(self, pipe: pipeline.Pipeline, data: Path, k: int) -> None:
        ids, codes = pipe.info.get("train_ids"), pipe.info.get("train_codes")
        if not ids or codes is None:
            raise SystemExit("--knn needs a model that holds its training codes and ids")
        kept = [i for i, gid in enumerate(ids) if (data / "garments" / gid).is_dir()]
        if len(kept) < k:
            raise SystemExit(f"--knn {k}: only {len(kept)} of the model's training garments "
                             f"are in {data}")
        print(f"--knn: reading the true meshes of {len(kept)} training garments ...",
              flush=True)
        self.codes = np.asarray(codes, dtype=np.float64)[kept]
        self.aspects = np.stack([log_aspect(load_stored_mesh(data / "garments" / ids[i])[0])
                                 for i in kept])
        self.k = k

    def __call__(self, code: np.ndarray) -> np.ndarray:
        distance = ((self.codes - np.asarray(code, dtype=np.float64)) ** 2).sum(axis=1)
        return np.median(self.aspects[np.argsort(distance)[: self.k]], axis=0)


def score_set(cases: list[Case], methods: dict[str, Callable], knn: DepthFromCodes | None,
              pipe: pipeline.Pipeline) -> list[dict]:
    rows = []
    for name, family, sketch, truth, _ in cases:
        row: dict = {"id": name, "family": family}
        for method, predict in methods.items():
            pred = predict(sketch)
            row[method] = depth_ways(pred, truth)
            if method == "ours" and knn is not None:
                true_aspect = log_aspect(np.asarray(truth[0], dtype=np.float64))
                row["aspect error"] = {
                    "ours": float(np.abs(log_aspect(np.asarray(pred[0])) - true_aspect).mean()),
                    "knn": float(np.abs(knn(pipe.encode(sketch)) - true_aspect).mean())}
        rows.append(row)
        print(f"[{len(rows):3d}] {name:30s} " + "  ".join(
            f"{m} {row[m]['as made']:6.3f} -> {row[m]['best factor']:6.3f}"
            for m in methods), flush=True)
    return rows


def report(title: str, rows: list[dict], methods: list[str]) -> None:
    print(f"\n{title}: {len(rows)} garments; chamfer x1e-3, mean (median)")
    for method in methods:
        cells = "  ".join(
            f"{way} {statistics.fmean(r[method][way] for r in rows):6.3f} "
            f"({statistics.median(r[method][way] for r in rows):.3f})" for way in WAYS)
        made = statistics.fmean(r[method]["as made"] for r in rows)
        best = statistics.fmean(r[method]["best factor"] for r in rows)
        print(f"  {method:9s} {cells}  (one depth factor: {1 - best / made:.0%} of the mean)")
        for factor in ("truth's factor", "best of the factors"):
            values = [r[method][factor] for r in rows]
            print(f"    {factor}: median {statistics.median(values):.3f}, above 1 on "
                  f"{sum(v > 1 for v in values)} of {len(values)}")
    if len(methods) == 2:
        for way in WAYS:
            a, b = (statistics.fmean(r[m][way] for r in rows) for m in methods)
            print(f"  {methods[0]} / {methods[1]}, {way}: {a / b:.2f}x")
    if rows and "aspect error" in rows[0]:
        for who in ("ours", "knn"):
            print(f"  depth over width per band, mean |log error|: {who} "
                  f"{statistics.fmean(r['aspect error'][who] for r in rows):.4f}")
    groups = by_family(rows)
    if len(groups) > 1:
        for family, group in groups.items():
            cells = "  ".join(
                f"{m} " + " / ".join(f"{statistics.fmean(r[m][way] for r in group):.3f}"
                                      for way in WAYS) for m in methods)
            print(f"    {family:10s} n {len(group):3d}  {cells}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, help="data set whose test garments to use")
    ap.add_argument("--limit", type=int, default=116, help="first test garments (116)")
    ap.add_argument("--real", type=Path, help="folder of real garment meshes")
    ap.add_argument("--retrieval", action="store_true",
                    help="also the retrieval baseline (needs --data: its training split)")
    ap.add_argument("--knn", type=int, default=0,
                    help="also predict depth from the K nearest training codes (needs --data)")
    ap.add_argument("--checkpoint", help="model file (default: the shipped model)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", type=Path, help="also write every garment's rows here")
    args = ap.parse_args()
    if args.data is None and args.real is None:
        ap.error("give --data, --real or both")
    if (args.retrieval or args.knn) and args.data is None:
        ap.error("--retrieval and --knn read the --data set's training garments")
    if args.limit < 1 or args.knn < 0:
        ap.error("--limit must be at least 1 and --knn not negative")
    torch.set_num_threads(args.threads)
    pipe = pipeline.Pipeline.load(args.checkpoint)

    def ours(sketch):
        garment = pipe.generate(sketch)
        return garment.vertices, garment.faces

    methods: dict[str, Callable] = {"ours": ours}
    if args.retrieval:
        print("retrieval: describing the training garments ...", flush=True)
        methods["retrieval"] = RetrievalBaseline.from_dataset(args.data, "train").predict
    knn = DepthFromCodes(pipe, args.data, args.knn) if args.knn else None
    sets = []
    if args.data is not None:
        sets.append((f"test split of {args.data} (first {args.limit})",
                     list(test_cases(args.data, args.limit))))
    if args.real is not None:
        sets.append((f"real meshes of {args.real}", list(real_cases(args.real))))
    results = {title: score_set(cases, methods, knn, pipe) for title, cases in sets}
    for title, rows in results.items():
        report(title, rows, list(methods))
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
