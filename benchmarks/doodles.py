"""Hand-drawn doodles -> garments: is it the drawn kind, does its silhouette follow the drawing.

    .venv/bin/python benchmarks/doodles.py [--doodles ../shared/data/doodles-dev]
        [--data DATA] [--checkpoint C] [--fit]

Every Quick, Draw! doodle of the folder (``<word>.ndjson``: t-shirt, sweater, jacket, pants,
shorts) is rasterised as a person's front-view sketch and turned into a garment.

- Kind: the family of the training garments whose fitted codes lie nearest the garment's code
  (5 nearest, majority), against the families the word allows (a sweater may come out as a
  long-sleeve top or a closed jacket).
- Silhouette: intersection over union of the drawing's filled outline (the strokes' ends
  joined over gaps, ``joined_silhouette``) and the garment's front silhouette, both cropped to
  their bounding box and scaled into one 128 x 128 frame (the drawing's size and position are
  the person's, so only its shape is compared).
- Pieces and loops: how many connected pieces the plain garment's mesh is in (a garment is
  one), and whether it has the boundary loops of the drawn kind (``WORD_LOOPS``).
- Parts: whether the garment's own front sketch shows the parts of the drawn kind, read as the
  pipeline reads a drawing: sleeves at both sides for a t-shirt, sweater or jacket
  (``read_arms``), two legs for pants and shorts (``read_legs``). The kind above is the code's
  neighbours'; this one is the mesh's (a fit can move a code among a skirt's neighbours while
  its mesh keeps its sleeves).
- Baseline in the same run, with ``--data`` (the training data set): retrieval of the nearest
  training garment by the sketch's HOG descriptor (its family is its kind).
- ``--fit``: the garment is also fitted to the drawing's lines (``generate(fit=True)``, as the
  web app does); its kind and IoU are reported beside the plain garment's.
"""

from __future__ import annotations

import argparse
import statistics
from pathlib import Path

import cv2
import numpy as np
import torch

from sketch2cloth.geometry.topology import boundary_loops
from sketch2cloth.pipeline import Pipeline, draws, pieces
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_contours
from sketch2cloth.sketch.arms import read_arms
from sketch2cloth.sketch.doodles import load_quickdraw, placed_strokes, rasterize_strokes
from sketch2cloth.sketch.legs import read_legs

REPO = Path(__file__).resolve().parents[1]
WORD_FAMILIES = {"t-shirt": {"tshirt"}, "sweater": {"longsleeve", "jacket"},
                 "jacket": {"jacket", "longsleeve"}, "pants": {"trousers"},
                 "shorts": {"shorts"}}
FRAME = 128


def framed(mask: np.ndarray) -> np.ndarray:
    """A silhouette cropped to its bounding box, scaled into a FRAME x FRAME square, centred."""
    rows, cols = np.nonzero(mask)
    crop = mask[rows.min():rows.max() + 1, cols.min():cols.max() + 1].astype(np.uint8)
    h, w = crop.shape
    scale = (FRAME - 8) / max(h, w)
    size = (max(1, round(w * scale)), max(1, round(h * scale)))
    resized = cv2.resize(crop * 255, size, interpolation=cv2.INTER_AREA) > 127
    out = np.zeros((FRAME, FRAME), bool)
    y, x = (FRAME - size[1]) // 2, (FRAME - size[0]) // 2
    out[y:y + size[1], x:x + size[0]] = resized
    return out


def _enclosed(ink: np.ndarray) -> np.ndarray:
    """The (H, W) 0/1 ink and all it encloses: what the background cannot reach from the
    border."""
    flood = np.pad(1 - ink, 1, constant_values=1).astype(np.uint8)
    cv2.floodFill(flood, None, (0, 0), 2)
    return flood[1:-1, 1:-1] != 2


def drawing_silhouette(image: np.ndarray) -> np.ndarray:
    """The filled outline of a drawing: everything the background cannot reach from the border,
    once the ink is closed over gaps. Doodles leave gaps; the closing grows until the outline
    holds (the filled area is at least twice the ink's), else the ink's convex hull is used."""
    ink = (image < 128).astype(np.uint8)
    for size in (7, 15, 25, 41):
        closed = cv2.morphologyEx(ink, cv2.MORPH_CLOSE, np.ones((size, size), np.uint8))
        filled = _enclosed(closed)
        if filled.sum() >= 2 * closed.sum():
            return filled
    hull = cv2.convexHull(np.argwhere(ink > 0)[:, ::-1].astype(np.int32))
    mask = np.zeros_like(ink)
    cv2.fillConvexPoly(mask, hull, 1)
    return mask.astype(bool)


JOIN_GAPS = (0.1, 0.2, 0.3, 0.45)
"""The longest gap a stroke's end is joined over, as shares of the drawing's longer side, in
the order ``joined_silhouette`` tries them."""


def _dense(points: np.ndarray) -> np.ndarray:
    """A polyline resampled every pixel or less (its vertices kept)."""
    out = [points[:1]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a))))
        out.append(a + (b - a) * np.linspace(0.0, 1.0, n + 1)[1:, None])
    return np.concatenate(out)


def joined_silhouette(strokes: list[np.ndarray], size: int = 256,
                      margin: float = 0.1) -> np.ndarray:
    """The filled outline of a doodle whose strokes leave gaps: each stroke's ends are joined
    to the nearest ink of another stroke (or of its own, further along it than twice the gap)
    no further than a gap, by a line, and what the background cannot reach from the border is
    the silhouette. The gap grows (``JOIN_GAPS``) until the outline holds (the filled area is
    at least twice the ink's), else ``drawing_silhouette`` closes the raster. Joining ends
    keeps the drawn shape where closing the raster also fills its armpits and crotches, and
    the convex hull of a doodle open at one side covers its whole box (session 25). The
    strokes are placed as ``rasterize_strokes(strokes, size, 3, margin)`` places them."""
    image = rasterize_strokes(strokes, size=size, width=3, margin=margin)
    span = size * (1.0 - 2.0 * margin)
    placed = [_dense(s) for s in placed_strokes(strokes, size, margin)]
    arcs = [np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
            for p in placed]
    ink = (image < 128).astype(np.uint8)
    for share in JOIN_GAPS:
        gap = share * span
        lines = ink.copy()
        for i, (stroke, arc) in enumerate(zip(placed, arcs, strict=True)):
            for end, at in ((stroke[0], 0.0), (stroke[-1], arc[-1])):
                best, best_d = None, gap
                for j, other in enumerate(placed):
                    if j == i:
                        other = other[np.abs(arc - at) > 2.0 * gap]
                    if len(other):
                        d = np.linalg.norm(other - end, axis=1)
                        k = int(np.argmin(d))
                        if d[k] < best_d:
                            best, best_d = other[k], d[k]
                if best is not None:
                    cv2.line(lines, tuple(int(v) for v in np.round(end)),
                             tuple(int(v) for v in np.round(best)), 1, 3)
        filled = _enclosed(lines)
        if filled.sum() >= 2 * lines.sum():
            return filled
    return drawing_silhouette(image)


WORD_LOOPS = {"t-shirt": {4}, "sweater": {3, 4}, "jacket": {3, 4}, "pants": {3},
              "shorts": {3}}
"""The boundary loops a garment of each word has: neck, hem and two cuffs or armholes for a
top (3 for an open front, whose neck, front edges and hem are one loop), waist and two hems
for pants and shorts."""

WORD_PARTS = {"t-shirt": read_arms, "sweater": read_arms, "jacket": read_arms,
              "pants": read_legs, "shorts": read_legs}
"""The reader of the parts each word's garment has (sleeves, legs), for ``pipeline.draws``."""


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def front_silhouette(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    return render_contours(vertices, faces, azimuth_camera(0.0)).mask


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--doodles", type=Path, default=REPO.parent / "shared/data/doodles-dev")
    ap.add_argument("--data", type=Path, help="training data set, for the retrieval baseline")
    ap.add_argument("--checkpoint")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--fit", action="store_true", help="also fit the garments to the drawings")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    pipe = Pipeline.load(args.checkpoint)
    if pipe.kind(np.zeros(pipe.model.config.latent_dim, np.float32)) is None:
        raise SystemExit("the checkpoint holds no training codes to tell a garment's kind")
    kind_of = pipe.kind  # the majority family of the 5 training codes nearest a code

    retrieval = None
    if args.data:
        from sketch2cloth.evaluation.baselines import RetrievalBaseline

        retrieval = RetrievalBaseline.from_dataset(args.data, split="train")

    rows = []
    for path in sorted(args.doodles.glob("*.ndjson")):
        for k, doodle in enumerate(load_quickdraw(path)):
            image = rasterize_strokes(doodle.strokes, size=256, width=3)
            drawn = framed(joined_silhouette(doodle.strokes))
            g = pipe.generate(image)
            kind = kind_of(g.latent)
            row = {"word": doodle.word, "k": k, "kind": kind,
                   "iou": iou(drawn, framed(front_silhouette(g.vertices, g.faces))),
                   "parts": draws(WORD_PARTS[doodle.word], g), "pieces": pieces(g),
                   "loops": len(boundary_loops(g.faces))}
            if args.fit:
                fitted = pipe.fit(g, image)
                row["fit_kind"] = kind_of(fitted.latent)
                row["fit_parts"] = draws(WORD_PARTS[doodle.word], fitted)
                row["fit_iou"] = iou(drawn, framed(front_silhouette(fitted.vertices,
                                                                    fitted.faces)))
            if retrieval is not None:
                match = retrieval.nearest(image)[0]
                v, f = retrieval.mesh(match.index)
                row["retrieval_kind"] = match.family
                row["retrieval_iou"] = iou(drawn, framed(front_silhouette(v, f)))
            rows.append(row)
            extra = (f"  retrieval {row['retrieval_kind']:10s} IoU {row['retrieval_iou']:.2f}"
                     if retrieval is not None else "")
            if args.fit:
                extra += (f"  fitted {row['fit_kind']:10s} IoU {row['fit_iou']:.2f} parts "
                          f"{'yes' if row['fit_parts'] else 'no '}")
            print(f"{doodle.word:8s} #{k}  ours {kind:10s} IoU {row['iou']:.2f} parts "
                  f"{'yes' if row['parts'] else 'no '} pieces {row['pieces']} loops "
                  f"{row['loops']}{extra}",
                  flush=True)

    def right(key: str) -> int:
        return sum(r[key] in WORD_FAMILIES.get(r["word"], {r["word"]}) for r in rows)

    print(f"\n{len(rows)} doodles from {args.doodles}")
    print(f"ours: the drawn kind {right('kind')}/{len(rows)}, silhouette IoU median "
          f"{statistics.median(r['iou'] for r in rows):.2f}, the kind's parts shown "
          f"{sum(r['parts'] for r in rows)}/{len(rows)}, in one piece "
          f"{sum(r['pieces'] == 1 for r in rows)}/{len(rows)}, the kind's boundary loops "
          f"{sum(r['loops'] in WORD_LOOPS[r['word']] for r in rows)}/{len(rows)}")
    if args.fit:
        print(f"ours fitted: the drawn kind {right('fit_kind')}/{len(rows)}, silhouette IoU "
              f"median {statistics.median(r['fit_iou'] for r in rows):.2f}, the kind's parts "
              f"shown {sum(r['fit_parts'] for r in rows)}/{len(rows)}")
    if retrieval is not None:
        print(f"retrieval: the drawn kind {right('retrieval_kind')}/{len(rows)}, silhouette IoU "
              f"median {statistics.median(r['retrieval_iou'] for r in rows):.2f}")
    for word in sorted({r["word"] for r in rows}):
        mine = [r for r in rows if r["word"] == word]
        print(f"  {word:8s} ours {sum(r['kind'] in WORD_FAMILIES[word] for r in mine)}/"
              f"{len(mine)} kinds, IoU {statistics.median(r['iou'] for r in mine):.2f}")


if __name__ == "__main__":
    main()
