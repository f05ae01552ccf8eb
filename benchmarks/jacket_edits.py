"""Front-view edits of open jackets: does the opening follow front edges the person redraws?

    .venv/bin/python benchmarks/jacket_edits.py --data DATA [--limit 20] [--steps 6]

For the open jackets among the first ``--limit`` test jackets of a data set, the shipped
model's garment from the stored front sketch is edited from a front camera framed unlike the
training view (orthographic, ``ortho_height`` 2.2), with two redraws made from the garment's
own uncut mesh, stretched as shown:

- ``longer``: the garment 10% longer, its opening cut down to the new hem;
- ``apart``: the front edges 0.03 further apart on either side.

Each edit runs twice in the same process: as shipped (the opening moves as far as the drawn
edges lie from those the view of the garment shows, ``Pipeline.edit``) and with the stored
opening kept (the behaviour before session 23). Printed per redraw: boundary loops right (3),
the 2D chamfer between the redraw and the edited garment's view (pixels), and how far the
edited garment's front edges lie from the drawn ones (the mean distance of the edges both
readings find, in pixels at the training framing, 128 pixels per garment unit).
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import numpy as np
import torch

import sketch2cloth.pipeline as pipeline
from sketch2cloth.dataset.build import stored_sketch
from sketch2cloth.edit.contour import image_chamfer, sketch_ink
from sketch2cloth.edit.optimize import EditSettings
from sketch2cloth.geometry.topology import boundary_loops
from sketch2cloth.render.camera import Camera, azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.opening import FrontOpening, read_front_opening_in_view

PIXELS_PER_UNIT = azimuth_camera(0.0).pixel_scale()


def edge_px(drawn: FrontOpening | None, got: FrontOpening | None) -> float | None:
    """Mean distance (pixels at the training framing) between two readings' front edges, over
    the heights both cover; None if either found none."""
    if drawn is None or got is None:
        return None
    y = drawn.y[(drawn.y < got.y[0]) & (drawn.y > got.y[-1])]
    if len(y) == 0:
        return None
    gaps = np.abs(np.subtract(got.at(y), drawn.at(y)))  # (2, heights): left and right
    return float(gaps.mean()) * PIXELS_PER_UNIT


def _summary(mode: str, row: dict) -> str:
    edges = "none" if row["edge_px"] is None else f"{row['edge_px']:.2f}"
    return (f"{mode}: loops {'ok' if row['loops_right'] else 'NO'} fit {row['fit_px']:.2f} "
            f"edges {edges}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="a data set with a test split")
    ap.add_argument("--limit", type=int, default=20, help="test jackets to look at (20)")
    ap.add_argument("--steps", type=int, default=6, help="edit steps (6)")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    pipe = pipeline.Pipeline.load()
    ids = [g for g in json.loads((args.data / "split.json").read_text())["test"]
           if g.endswith("_jacket")][:args.limit]
    camera = Camera(ortho_height=2.2)
    settings = EditSettings.for_steps(args.steps)
    shipped = pipeline.read_front_opening_in_view
    rows = []
    for gid in ids:
        folder = args.data / "garments" / gid
        if json.loads((folder / "meta.json").read_text())["expected_boundary_loops"] != 3:
            continue  # a closed jacket
        g = pipe.generate(stored_sketch(folder, 0))
        if g.opening is None:
            continue
        own = pipe.mesh_from_latent(g.latent)
        shown = own.vertices * g.box_scale + g.box_offset
        o = g.opening
        redraws = {
            "longer": pipeline.open_front(shown * [1.0, 1.1, 1.0], own.faces,
                                          FrontOpening(o.y * 1.1, o.left, o.right)),
            "apart": pipeline.open_front(shown, own.faces,
                                         FrontOpening(o.y, o.left - 0.03, o.right + 0.03)),
        }
        for name, mesh in redraws.items():
            drawn = render_sketch(*mesh, camera)
            want = shipped(sketch_ink(drawn, camera), camera)
            row = {"id": gid, "redraw": name}
            for mode in ("moved", "kept"):
                pipeline.read_front_opening_in_view = (
                    shipped if mode == "moved" else (lambda ink, cam, reader=None: None))
                try:
                    e = pipe.edit(g.latent, drawn, camera, mesh=(g.vertices, g.faces),
                                  settings=settings, box=(g.box_scale, g.box_offset),
                                  opening=o)
                finally:
                    pipeline.read_front_opening_in_view = shipped
                view = render_sketch(e.vertices, e.faces, camera)
                row[mode] = {"loops_right": len(boundary_loops(e.faces)) == 3,
                             "fit_px": image_chamfer(drawn < 128, view < 128),
                             "edge_px": edge_px(want, read_front_opening_in_view(
                                 sketch_ink(view, camera), camera))}
            rows.append(row)
            print(f"{gid} {name:6s} " + "  ".join(_summary(m, row[m]) for m in ("moved", "kept")),
                  flush=True)
    print(f"\n{len({r['id'] for r in rows})} open test jackets of {args.data}, "
          f"{args.steps} edit steps, camera ortho_height 2.2")
    for name in ("longer", "apart"):
        sel = [r for r in rows if r["redraw"] == name]
        if not sel:
            continue
        for mode, what in (("moved", "opening moved (shipped)"), ("kept", "opening kept")):
            edges = [r[mode]["edge_px"] for r in sel if r[mode]["edge_px"] is not None]
            fit = statistics.median(r[mode]["fit_px"] for r in sel)
            edge = statistics.median(edges) if edges else float("nan")
            print(f"  {name:6s} {what:24s} loops right {sum(r[mode]['loops_right'] for r in sel)}"
                  f"/{len(sel)}  fit px median {fit:.3f}  front edges px median {edge:.2f} "
                  f"({len(edges)} read)")


if __name__ == "__main__":
    main()
