"""Do deep V necklines come out as V necklines? The neck depth of V-neck t-shirts, per model.

    .venv/bin/python benchmarks/necklines.py --data DATA [--checkpoint C ...] [--limit 6]

Takes the t-shirts of the data set with a V neckline (``neck_shape`` below 1.4, a straight V)
at least 12 cm deep, the first ``--limit`` of the training split and of the test split. For
each it prints the neck depth, the height from the garment's top down to the lowest front
point of its neck opening (the boundary loop whose centre is highest), in garment units, of:

- the true garment;
- the model's decoder with the garment's own fitted code (training garments): what the decoder
  can draw;
- the garment the model makes of the stored front sketch (``Pipeline.generate``, plain path).

Every ``--checkpoint`` is measured in the same run (``shipped`` is the default model), so a
change is read against the shipped one. Session 19: with the shipped ens6 the test V necks
came out 0.11 deep against 0.36 in truth (round crew necks), even the training garments' own
codes 0.13 against 0.30: the decoder could not draw them. Its decoder trained 12 more epochs
on the rim band (``dataset build --rim-band 16000``) drew them 0.30 deep. Since session 29 the
sketch path cuts the neck opening the sketch draws into the mesh (``sketch.neckline``), so its
figure is the cut garment's; the own-code figure is still the decoder's alone.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import numpy as np
import torch

from sketch2cloth.dataset.build import load_stored_mesh, stored_sketch
from sketch2cloth.geometry.topology import boundary_loops
from sketch2cloth.pipeline import Pipeline


def neck_depth(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Top of the garment minus the lowest front point of the highest boundary loop."""
    loops = boundary_loops(faces)
    if not loops:
        return float("nan")
    neck = vertices[max(loops, key=lambda loop: vertices[loop, 1].mean())]
    front = neck[neck[:, 2] >= np.median(neck[:, 2])]
    return float(vertices[:, 1].max() - front[:, 1].min())


def v_necks(root: Path, ids: list[str], limit: int) -> list[str]:
    out = []
    for gid in ids:
        if not gid.endswith("_tshirt"):
            continue
        params = json.loads((root / "garments" / gid / "meta.json").read_text())["params"]
        if params["neck_shape"] < 1.4 and params["neck_depth_cm"] > 12:
            out.append(gid)
        if len(out) >= limit:
            break
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, required=True, help="a procedural data set folder")
    ap.add_argument("--checkpoint", action="append",
                    help="model file (again for more; 'shipped' or none: the shipped model)")
    ap.add_argument("--limit", type=int, default=6, help="garments per split (default 6)")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    split = json.loads((args.data / "split.json").read_text())
    garments = {name: v_necks(args.data, split[name], args.limit) for name in ("train", "test")}
    if not any(garments.values()):
        raise SystemExit(f"{args.data} has no V-neck t-shirts")
    truth = {gid: neck_depth(*load_stored_mesh(args.data / "garments" / gid))
             for gids in garments.values() for gid in gids}
    for checkpoint in args.checkpoint or ["shipped"]:
        pipe = Pipeline.load(None if checkpoint == "shipped" else checkpoint)
        ids, codes = pipe.info["train_ids"] or [], pipe.info["train_codes"]
        print(f"\n{checkpoint}")
        for name, gids in garments.items():
            own, made = [], []
            for gid in gids:
                folder = args.data / "garments" / gid
                if gid in ids and codes is not None:
                    g = pipe.mesh_from_latent(codes[ids.index(gid)])
                    own.append(neck_depth(g.vertices, g.faces))
                g = pipe.generate(stored_sketch(folder, 0))
                made.append(neck_depth(g.vertices, g.faces))
                mine = f"  own code {own[-1]:.3f}" if len(own) == len(made) else ""
                print(f"  {name:5s} {gid}  truth {truth[gid]:.3f}{mine}  from the sketch "
                      f"{made[-1]:.3f}", flush=True)
            if gids:
                own_s = f", own codes {statistics.fmean(own):.3f}" if own else ""
                print(f"  {name} mean: truth {statistics.fmean(truth[g] for g in gids):.3f}"
                      f"{own_s}, from the sketches {statistics.fmean(made):.3f}")


if __name__ == "__main__":
    main()
