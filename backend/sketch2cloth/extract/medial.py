"""One sheet where a learned field is flat near zero over a thick slab.

A decoder unsure of where cloth lies (the flutes of a messy skirt, a hem's depth that a front
sketch does not show) predicts a field that is near zero over a slab several cells thick
instead of a V around one sheet. Its gradients are weak and noisy inside the slab, so the
pseudo-signs flip at random there: marching cubes then gives two sheets, one at each face of
the slab, joined through pits.

``collapse_thick_slabs`` re-distances such slabs. Let S be the band's vertices where the
field is below ``level`` (one cell). Inside S the field is replaced by ``level - e(p)``,
where e(p) is p's distance to the nearest vertex outside S (a Euclidean distance transform),
and its gradient by the unit vector from p toward that vertex. For an exact UDF, S is the
slab of half-width ``level`` around the sheet and ``level - e`` is the field itself; for a
flat slab it is a V whose bottom is the slab's medial surface, so the pseudo-signs flip there
and marching cubes gives one sheet in the middle. Only slabs whose half-width exceeds
``thick`` cells are touched (an exact field's never does), whole, up to their faces and
rims, so sharp parts of the field keep their own values and gradients.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from sketch2cloth.extract.narrow_band import NarrowBand

__all__ = ["THICK_CELLS", "collapse_thick_slabs"]

THICK_CELLS = 2.0
"""Half-width, in cells, above which a slab where the field is below one cell is collapsed."""

_PAD = 12
"""Cells of S kept around the thick part's box for the distance transform."""


def collapse_thick_slabs(band: NarrowBand, thick: float = THICK_CELLS,
                         level: float = 1.0) -> tuple[NarrowBand, int]:
    """The band with its thick flat slabs re-distanced around their medial surfaces.

    Args:
        band: the sampled band. thick: half-width (cells) above which a slab is collapsed;
            0 turns this off. level: the level (cells) that bounds a slab.

    Returns:
        The band (the same object when nothing is thick) and how many of its vertices were
        re-distanced.
    """
    if thick <= 0:
        return band, 0
    h = band.spacing
    inside = band.distances < level * h
    if inside.sum() == 0:
        return band, 0
    shape = tuple(band.box.shape)
    solid = np.zeros(band.box.size, dtype=bool)
    solid[band.keys[inside]] = True
    solid = solid.reshape(shape)
    # A slab thicker than 2 * thick cells survives an erosion by thick cells: cheap to test
    # before the distance transform, and nothing is thick in most garments' fields.
    core = ndimage.binary_erosion(solid, iterations=int(np.ceil(thick)))
    if not core.any():
        return band, 0
    # The distance transform is the cost (about 0.1 s at 128, 1 s at 256 for a whole skirt):
    # only on the box around the core, with _PAD cells more so that every vertex it
    # re-distances finds its nearest vertex outside S in the box (slabs up to _PAD cells deep),
    # and one layer outside S all round (S cut by the box must not look deeper).
    margin = int(np.ceil(thick)) + 2
    found = np.argwhere(core)
    lo = np.maximum(found.min(axis=0) - margin - _PAD, 0)
    hi = np.minimum(found.max(axis=0) + margin + _PAD + 1, shape)
    crop = tuple(slice(a, b) for a, b in zip(lo, hi, strict=True))
    sub = np.pad(solid[crop], 1)
    lo = lo - 1
    nearest = ndimage.distance_transform_edt(sub, return_distances=False, return_indices=True)
    grid = np.indices(sub.shape, dtype=nearest.dtype)
    # Voxel centres to the nearest vertex outside: the level set lies half a cell before it.
    depth = np.sqrt(((nearest - grid).astype(np.float32) ** 2).sum(axis=0)) - 0.5
    thick_part = depth > thick
    if not thick_part.any():
        return band, 0
    # The rest of the slab (``thick`` cells on either face, and the cap at its rim) goes with
    # it; sharp parts of the field further away keep their own values.
    grown = ndimage.maximum_filter(thick_part.view(np.uint8), size=2 * margin + 1,
                                   mode="constant")
    region = np.zeros(shape, dtype=bool)
    region[crop] = ((grown > 0) & sub)[1:-1, 1:-1, 1:-1]
    flat = region.reshape(-1)[band.keys]
    rows = np.flatnonzero(flat)
    local = band.ijk[rows] - band.box.origin
    inner = local - lo
    target = nearest[:, inner[:, 0], inner[:, 1], inner[:, 2]].T
    toward = (target - inner).astype(np.float64)
    toward /= np.maximum(np.linalg.norm(toward, axis=1), 1e-12)[:, None]
    distances = band.distances.copy()
    gradients = band.gradients.copy()
    distances[rows] = np.maximum(level - depth[tuple(inner.T)], 0.0) * h
    gradients[rows] = toward
    return NarrowBand(
        resolution=band.resolution, bounds=band.bounds, spacing=band.spacing, box=band.box,
        keys=band.keys, ijk=band.ijk, distances=distances, gradients=gradients,
        cells=band.cells, lookup=band.lookup,
    ), len(rows)
