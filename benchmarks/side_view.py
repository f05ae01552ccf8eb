"""What one side-view redraw adds to a front sketch: the depth a front view does not show.

    .venv/bin/python benchmarks/side_view.py [--data DATA] [--per-family 2]
        [--real ../shared/data/real-dev] [--doodle] [--checkpoint C] [--threads 2]
        [--json rows.json]

A front view shows a garment's width and height, not its depth, and the generator draws every
garment's cross-section aspect apart from what its front view draws (``depth_oracle.py``), so
a front sketch leaves the depth to a guess. The web app's answer is the edit: turn the garment
to its side, capture, redraw the side outline, and the code is optimised until the side
contour follows it. This measures that answer. For every garment (the first
``--per-family`` test garments of each family of ``--data``, and every mesh of ``--real``,
normalised as training meshes are):

- ``front``: the garment ``sketch2cloth generate`` makes of its front sketch (the baseline,
  in the same run);
- ``+ side``: the garment ``generate(sketch, side=...)`` makes of the front sketch and the
  truth's side view (``azimuth_camera(90)``, the contour sketch the renderer draws of it: a
  perfect redraw), drawn small on a page of its own as a person would draw it, so the
  pipeline scales and places it (``placed_view``) and fits the side with the front held
  (``SIDE_SETTINGS``, or ``--hold-weight`` and ``--hold-limit``);
- ``nothing held``: the front garment edited (``Pipeline.edit``, default settings, as the REST
  API's edit runs it after a Capture: the garment's box, warp and opening kept, the view in
  the camera's frame) with the same side view, nothing held;
- ``doodled side`` (with ``--doodle``): as ``+ side``, the side view redrawn doodle-style first
  (``augment_sketch``'s doodle regime, as ``silhouette_warp.py --doodle`` redraws front views:
  wobbly, tilted, sheared strokes; seed 7), a stand-in for a person's rougher redraw;
- ``app``: the web app's flow, Side, Capture, redraw, Save: the front garment edited from the
  camera the viewer's Side button frames it with (``app_side_camera``: perspective, the mesh's
  bounding sphere filling a 4:3 view from +x, as ``garment-scene.ts`` frames it and
  ``camera-math.ts`` sends it) with the truth's side contour from that camera, the training
  front view held (``SIDE_SETTINGS``: the weight and limit the REST edit gives a ``hold``, and
  as it does, the lines inside the outline the redraw leaves out kept: ``KEEP_INSIDE``);
- ``app, traced`` (with ``--doodle``): as ``app``, the contour traced by hand over the capture
  (``TRACED``: the doodle regime's wobbly, gapped strokes, upright and in place, proportions off
  by a third of the doodle's warp; seed 8), which is how the app has a person redraw a side.

Chamfer x1e-3 (Sketch2Mesh protocol, sampling seed 0) against the truth; printed per garment
with the edit's wall time, then mean, median and how many the side view made nearer. The
renderer's contour is a perfect redraw: ``+ side`` is the bound of one side view, ``doodled
side`` nearer what a hand gives.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from silhouette_warp import by_family  # noqa: E402

from sketch2cloth import pipeline  # noqa: E402
from sketch2cloth.dataset.build import guess_family, load_stored_mesh, stored_sketch  # noqa: E402
from sketch2cloth.dataset.ingest import load_garment_mesh  # noqa: E402
from sketch2cloth.evaluation.metrics import chamfer  # noqa: E402
from sketch2cloth.pipeline import Pipeline  # noqa: E402
from sketch2cloth.render.camera import Camera, azimuth_camera  # noqa: E402
from sketch2cloth.render.contours import (  # noqa: E402
    render_contours,
    render_sketch,
    sketch_image,
)
from sketch2cloth.sketch.augment import AugmentConfig, augment_sketch  # noqa: E402

SIDE = azimuth_camera(90)
"""The side the redraw is of: the camera on +x, the garment's left side."""

APP_FOV_DEG = 35.0
"""The Model Viewer's vertical field of view (``garment-scene.ts`` FOV_DEG)."""

APP_CAPTURE = (512, 384)
"""A Capture's image size from a 4:3 viewer (``camera-math.ts`` captureSize: long side 512)."""

TRACED = AugmentConfig(aspect=0.0, rotation_deg=0.0, scale=(1.0, 1.0), shift=0.0,
                       proportion_warp=4.0)
"""A contour traced over the captured one: the doodle regime's strokes, upright and in place."""


def app_side_camera(vertices: np.ndarray, size: tuple[int, int] = APP_CAPTURE) -> Camera:
    """The camera the web app captures a garment's side with: the viewer's Side button puts it
    on +x, level with the centre of the mesh's bounding sphere (three.js: the box's centre, the
    farthest vertex from it), at the distance that fills the view with the sphere (8% margin,
    ``frameDistance``), and Capture sends it as a perspective camera (``cameraJson``)."""
    center = (vertices.min(0) + vertices.max(0)) / 2
    radius = float(np.linalg.norm(vertices - center, axis=1).max())
    half_v = np.radians(APP_FOV_DEG) / 2
    half_h = np.arctan(np.tan(half_v) * min(size[0] / size[1], 1.0))
    distance = 1.08 * radius / np.sin(min(half_v, half_h))
    return Camera(position=(float(center[0] + distance), float(center[1]), float(center[2])),
                  target=tuple(float(c) for c in center), projection="perspective",
                  fov_deg=APP_FOV_DEG, ortho_height=float(2 * distance * np.tan(half_v)),
                  image_size=size)


def chamfer_e3(vertices: np.ndarray, faces: np.ndarray, truth) -> float:
    """Chamfer x1e-3 against the truth with the fixed sampling seed."""
    return 1e3 * chamfer((vertices, faces), truth, rng=np.random.default_rng(0))


def test_garments(data: Path, per_family: int):
    """(id, family, front sketch, truth) of the first ``per_family`` test garments a family."""
    counts: dict[str, int] = {}
    for gid in json.loads((data / "split.json").read_text())["test"]:
        folder = data / "garments" / gid
        family = json.loads((folder / "meta.json").read_text()).get("family", "unknown")
        if counts.get(family, 0) < per_family:
            counts[family] = counts.get(family, 0) + 1
            yield gid, family, stored_sketch(folder, 0), load_stored_mesh(folder)


def real_garments(folder: Path):
    """(name, family, front sketch, truth) of every .obj / .ply mesh of ``folder``."""
    for path in sorted(p for p in folder.iterdir() if p.suffix.lower() in (".obj", ".ply")):
        truth = load_garment_mesh(path)[:2]
        yield path.stem, guess_family(path.stem), render_sketch(*truth, azimuth_camera(0)), truth


def on_a_page(view: np.ndarray) -> np.ndarray:
    """A view as a person draws it on a page of its own: smaller, off centre, another aspect."""
    page = np.full((300, 420), 255, np.uint8)
    page[20:20 + 192, 60:60 + 192] = cv2.resize(view, (192, 192), interpolation=cv2.INTER_AREA)
    return page


def measure(pipe: Pipeline, name: str, family: str, sketch: np.ndarray, truth,
            doodle: np.random.Generator | None = None,
            traced: np.random.Generator | None = None) -> dict:
    """One garment's row: its chamfers from the front sketch, with the side view through
    ``generate``, through a plain edit and through the web app's edit; the side fits' times.
    With ``doodle`` and ``traced`` (the redraws' random streams) also with the side view
    redrawn doodle-style and traced over the app's capture."""
    garment = pipe.generate(sketch)
    side_maps = render_contours(*truth, SIDE)
    side = sketch_image(side_maps)
    row = {"id": name, "family": family,
           "front": chamfer_e3(garment.vertices, garment.faces, truth)}
    both = pipe.generate(sketch, side=on_a_page(side))
    row["side_s"] = both.timings["side"]
    row["side"] = chamfer_e3(both.vertices, both.faces, truth)
    if doodle is not None:
        drawn = augment_sketch(side_maps.outline, side_maps.interior, side_maps.mask, doodle,
                               p_doodle=1.0)
        rough = pipe.generate(sketch, side=on_a_page(drawn))
        row["doodle_s"] = rough.timings["side"]
        row["doodle"] = chamfer_e3(rough.vertices, rough.faces, truth)
    box = (garment.box_scale, garment.box_offset) if garment.box_scale is not None else None

    def edit(key: str, redraw: np.ndarray, camera, **options) -> None:
        """Edit the front garment from ``camera`` toward ``redraw``; its chamfer and time."""
        t = time.perf_counter()
        edited = pipe.edit(garment.latent, redraw, camera,
                           mesh=(garment.vertices, garment.faces), box=box, warp=garment.warp,
                           opening=garment.opening, **options)
        row[key + "_s"] = time.perf_counter() - t
        row[key] = chamfer_e3(edited.vertices, edited.faces, truth)

    edit("plain", side, SIDE)
    camera = app_side_camera(garment.vertices)
    maps = render_contours(*truth, camera)
    redraws = {"app": sketch_image(maps)}
    if traced is not None:
        redraws["traced"] = augment_sketch(maps.outline, maps.interior, maps.mask, traced,
                                           p_doodle=1.0, config=TRACED)
    app = dataclasses.replace(pipeline.SIDE_SETTINGS, keep_inside=pipeline.KEEP_INSIDE)
    for key, redraw in redraws.items():
        edit(key, redraw, camera, settings=app, hold=(Camera(),))
    return row


def summary(title: str, rows: list[dict]) -> None:
    front = [r["front"] for r in rows]
    print(f"{title}: {len(rows)} garments; chamfer x1e-3 front {statistics.fmean(front):.3f} "
          f"(median {statistics.median(front):.3f})")
    keys = [("side", "+ side (generate)"), ("plain", "+ side, nothing held"),
            ("app", "+ side, web app")]
    if all("doodle" in r for r in rows):
        keys += [("doodle", "+ doodled side"), ("traced", "+ traced side, web app")]
    for key, label in keys:
        after = [r[key] for r in rows]
        nearer = sum(a < f for f, a in zip(front, after, strict=True))
        print(f"  {label:20s} {statistics.fmean(after):.3f} "
              f"(median {statistics.median(after):.3f}),"
              f" {statistics.fmean(after) / statistics.fmean(front):.2f}x the front's mean; nearer"
              f" on {nearer} of {len(rows)}; edit median "
              f"{statistics.median(r[key + '_s'] for r in rows):.1f} s")
    for family, group in by_family(rows).items():
        cells = "  ".join(f"{k} {statistics.fmean(r[k] for r in group):6.3f}"
                          for k in ("front", *(key for key, _ in keys)))
        print(f"  {family:10s} n {len(group):2d}  {cells}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, help="data set whose test garments to use")
    ap.add_argument("--per-family", type=int, default=2, help="test garments per family (2)")
    ap.add_argument("--real", type=Path, help="folder of real garment meshes")
    ap.add_argument("--checkpoint", help="model file (default: the shipped model)")
    ap.add_argument("--hold-weight", type=float, default=pipeline.SIDE_SETTINGS.hold_weight,
                    help="weight of the front view held while the side is fitted (the "
                         "pipeline's SIDE_SETTINGS)")
    ap.add_argument("--hold-limit", type=float, default=pipeline.SIDE_SETTINGS.hold_limit,
                    help="the most the held front view may move, pixels (the pipeline's "
                         "HELD_VIEW_LIMIT); 0 for no limit")
    ap.add_argument("--doodle", action="store_true",
                    help="also the side view redrawn doodle-style (a rougher redraw)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", type=Path, help="also write every garment's row here")
    args = ap.parse_args()
    if args.data is None and args.real is None:
        ap.error("give --data, --real or both")
    if args.per_family < 1:
        ap.error("--per-family must be at least 1")
    if args.data is not None and not (args.data / "split.json").is_file():
        ap.error(f"{args.data} is not a data set folder (no split.json)")
    if args.real is not None and not args.real.is_dir():
        ap.error(f"no folder {args.real}")
    torch.set_num_threads(args.threads)
    pipe = Pipeline.load(args.checkpoint, threads=args.threads)
    try:
        pipeline.SIDE_SETTINGS = dataclasses.replace(
            pipeline.SIDE_SETTINGS, hold_weight=args.hold_weight,
            hold_limit=args.hold_limit if args.hold_limit else None)
    except ValueError as error:
        ap.error(str(error))
    sets = []
    if args.data is not None:
        sets.append((f"test split of {args.data}", test_garments(args.data, args.per_family)))
    if args.real is not None:
        sets.append((f"real meshes of {args.real}", real_garments(args.real)))
    results = {}
    doodle = np.random.default_rng(7) if args.doodle else None
    traced = np.random.default_rng(8) if args.doodle else None
    for title, garments in sets:
        rows = []
        for name, family, sketch, truth in garments:
            rows.append(measure(pipe, name, family, sketch, truth, doodle, traced))
            r = rows[-1]
            rough = (f"  doodled {r['doodle']:6.3f} ({r['doodle_s']:.1f} s)  traced "
                     f"{r['traced']:6.3f} ({r['traced_s']:.1f} s)") if doodle else ""
            print(f"[{len(rows):3d}] {name:32s} front {r['front']:6.3f}  + side {r['side']:6.3f}"
                  f" ({r['side_s']:.1f} s)  nothing held {r['plain']:6.3f} ({r['plain_s']:.1f} s)"
                  f"  app {r['app']:6.3f} ({r['app_s']:.1f} s){rough}", flush=True)
        results[title] = rows
    for title, rows in results.items():
        summary(title, rows)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
