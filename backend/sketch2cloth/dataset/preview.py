"""A contact sheet of a data set: each garment shaded from the front and three of its sketches."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from sketch2cloth.dataset.build import finished_ids, load_stored_mesh, stored_sketch


def write_preview(dataset: Path, out: Path, limit: int = 16, views: tuple[int, ...] = (0, 9, 4)
                  ) -> Path:
    """Write a PNG: per garment a shaded front view and its sketches at ``views`` (indices of
    the 36 azimuths); returns the path."""
    import cv2

    from sketch2cloth.render.camera import azimuth_camera
    from sketch2cloth.render.shade import contact_sheet, shade

    ids = sorted(finished_ids(dataset))[:limit]
    if not ids:
        raise ValueError(f"{dataset} has no finished garments")
    tiles, labels = [], []
    for gid in ids:
        gdir = dataset / "garments" / gid
        meta = json.loads((gdir / "meta.json").read_text())
        v, f = load_stored_mesh(gdir)
        tiles.append(shade(v, f, azimuth_camera(0)))
        loops = meta["stats"]["boundary_loops"]
        labels.append(f"{meta.get('family', '?')} ({loops} loops)")
        for k in views:
            img = stored_sketch(gdir, k)
            tiles.append(np.repeat(img[:, :, None], 3, axis=2))
            labels.append(f"{k * 10} deg")
    sheet = contact_sheet(tiles, cols=len(views) + 1, labels=labels)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    return out
