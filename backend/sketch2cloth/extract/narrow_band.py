"""Coarse-to-fine sampling of a UDF on the grid cells that can hold its surface.

The grid has ``resolution`` cells per axis over [-bounds, bounds]^3, vertices i = 0..resolution
at x_i = -bounds + i h with h = 2 bounds / resolution. It is evaluated densely at a coarse
resolution, then only the cells whose smallest corner distance is within ``band`` cell sizes are
split into eight, level after level. A true UDF is 1-Lipschitz, so a cell that the surface
crosses has a corner within sqrt(3)/2 of its size: ``band`` >= 0.87 never loses a piece of an
exact field's surface. A learned field that stays up to ``offset`` above zero on its surface
needs that much more.

Vertex bookkeeping uses dense lookup tables over the bounding box of each level's vertices
(4 bytes per grid vertex of the box), which is faster than hashing or sorting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sketch2cloth.extract.field import EmptySurfaceError, ExtractionError, FieldProbe

CORNERS = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=np.int64)
"""(8, 3) offsets of a cell's corners from its origin corner."""

_CHILD_VERTICES = np.array(
    [[i, j, k] for i in (0, 1, 2) for j in (0, 1, 2) for k in (0, 1, 2)], dtype=np.int64
)
"""(27, 3) offsets of the vertices of a cell's eight children, in child units, from its origin."""

MAX_RESOLUTION = 512
"""The lookup tables reach 0.5 GB at 512 cells per axis when the surface fills the cube."""


@dataclass(frozen=True)
class Box:
    """An axis-aligned box of grid vertices with a dense linear index.

    origin: (3,) int64 smallest vertex index. shape: (3,) int64 vertices per axis.
    """

    origin: np.ndarray
    shape: np.ndarray

    @classmethod
    def around(cls, ijk: np.ndarray) -> Box:
        """The smallest box holding the (N, 3) vertex indices ijk (N >= 1)."""
        lo, hi = ijk.min(axis=0), ijk.max(axis=0)
        return cls(origin=lo.astype(np.int64), shape=(hi - lo + 1).astype(np.int64))

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def strides(self) -> np.ndarray:
        """(3,) int64 linear-index step of one vertex along each axis."""
        return np.array([self.shape[1] * self.shape[2], self.shape[2], 1], dtype=np.int64)

    def linear(self, ijk: np.ndarray) -> np.ndarray:
        """Linear index (...,) int64 of vertex indices (..., 3) inside the box."""
        local = ijk - self.origin
        return (local[..., 0] * self.shape[1] + local[..., 1]) * self.shape[2] + local[..., 2]

    def unravel(self, keys: np.ndarray) -> np.ndarray:
        """Vertex indices (N, 3) int64 of linear indices (N,)."""
        return np.stack(np.unravel_index(keys, tuple(self.shape)), axis=1) + self.origin


@dataclass(frozen=True)
class NarrowBand:
    """The finest grid level near the surface.

    resolution: cells per axis R. bounds: half-width of the cube. spacing: cell size h.
    box: bounding box of the vertices; keys index it.
    keys: (M,) int64 sorted linear indices of the vertices in ``box``.
    ijk: (M, 3) int64 grid indices of the vertices.
    distances: (M,) float64 field values at the vertices.
    gradients: (M, 3) float64 field gradients (from the field, or one-sided differences on the
        grid where the field gives none).
    cells: (C, 3) int64 origin indices of the cells in the band (each has all 8 corners in keys).
    lookup: (box.size,) int32 row in keys of every vertex of the box, -1 outside the band.
    """

    resolution: int
    bounds: float
    spacing: float
    box: Box
    keys: np.ndarray
    ijk: np.ndarray
    distances: np.ndarray
    gradients: np.ndarray
    cells: np.ndarray
    lookup: np.ndarray

    def positions(self, ijk: np.ndarray) -> np.ndarray:
        """World coordinates (N, 3) float64 of grid (or fractional grid) indices (N, 3)."""
        return -self.bounds + np.asarray(ijk, dtype=np.float64) * self.spacing


def level_resolutions(resolution: int, coarse_resolution: int) -> list[int]:
    """Cells per axis of every level, coarsest first, each level doubling the previous one.

    The coarsest is ``resolution`` halved while it stays even and above ``coarse_resolution``.
    """
    levels = [resolution]
    while levels[-1] % 2 == 0 and levels[-1] > coarse_resolution:
        levels.append(levels[-1] // 2)
    return levels[::-1]


def _unique_keys(keys: np.ndarray, size: int) -> np.ndarray:
    """Sorted unique values of keys in [0, size), through a dense mark (faster than sorting)."""
    mark = np.zeros(size, dtype=bool)
    mark[keys] = True
    return np.flatnonzero(mark)


def _table(keys: np.ndarray, size: int) -> np.ndarray:
    """Dense (size,) int32 table: row of every key in keys, -1 elsewhere."""
    table = np.full(size, -1, dtype=np.int32)
    table[keys] = np.arange(len(keys), dtype=np.int32)
    return table


def _cell_min(cells: np.ndarray, box: Box, table: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Smallest corner value (C,) of cells (C, 3) whose corners all have rows in table."""
    origin = box.linear(cells)
    out = np.full(len(cells), np.inf)
    for offset in CORNERS @ box.strides:
        np.minimum(out, dist[table[origin + offset]], out=out)
    return out


def sample_narrow_band(
    probe: FieldProbe,
    resolution: int,
    bounds: float,
    coarse_resolution: int = 32,
    band: float = 1.0,
    offset: float = 0.0,
) -> NarrowBand:
    """Evaluate the field on the cells near its surface, coarse to fine.

    Args:
        probe: the field, wrapped.
        resolution: cells per axis of the finest level, 2..MAX_RESOLUTION.
        bounds: the grid spans [-bounds, bounds]^3.
        coarse_resolution: the dense first level has at most this many cells per axis (fewer
            when ``resolution`` is not a multiple of a power of two that brings it there, and all
            of ``resolution`` when that is odd).
        band: a cell is kept (and refined) when its smallest corner distance is at most
            ``band`` times its size plus ``offset``.
        offset: how far above zero the field may sit on its surface (a learned field's bias,
            in field units); 0 for an exact field.

    Returns:
        The finest level's band.

    Raises:
        ExtractionError: bad arguments.
        EmptySurfaceError: no cell of the grid comes near the surface.
    """
    if not isinstance(resolution, int | np.integer) or not 2 <= resolution <= MAX_RESOLUTION:
        raise ExtractionError(
            f"resolution must be an integer in [2, {MAX_RESOLUTION}], got {resolution!r}"
        )
    if not isinstance(bounds, int | float | np.number) or not (np.isfinite(bounds) and bounds > 0):
        raise ExtractionError(f"bounds must be a positive number, got {bounds!r}")
    if not isinstance(coarse_resolution, int | np.integer) or coarse_resolution < 1:
        raise ExtractionError(
            f"coarse_resolution must be a positive integer, got {coarse_resolution!r}"
        )
    if not isinstance(band, int | float | np.number) or not (np.isfinite(band) and band > 0):
        raise ExtractionError(f"band must be a positive number of cell sizes, got {band!r}")
    if not isinstance(offset, int | float | np.number) or not (np.isfinite(offset) and offset >= 0):
        raise ExtractionError(f"offset must be a non-negative distance, got {offset!r}")

    levels = level_resolutions(int(resolution), int(coarse_resolution))
    # A field that can give distances alone gives only those on the coarse levels: only the
    # finest level's band needs gradients (its vertices from coarse levels get theirs last).
    coarse_alone = probe.cheap_distances
    r = levels[0]
    ijk = np.indices((r + 1,) * 3).reshape(3, -1).T.astype(np.int64)
    box = Box.around(ijk)
    dist, grad = probe(-bounds + ijk * (2.0 * bounds / r),
                       gradients=not coarse_alone or len(levels) == 1)
    table = np.arange(box.size, dtype=np.int32)
    cells = np.indices((r,) * 3).reshape(3, -1).T.astype(np.int64)
    cells = cells[_cell_min(cells, box, table, dist) <= band * 2.0 * bounds / r + offset]

    for level, r in enumerate(levels[1:], start=2):
        if len(cells) == 0:
            break
        coarse_box, coarse_table = box, table
        box = Box(origin=2 * cells.min(axis=0), shape=2 * np.ptp(cells, axis=0) + 3)
        origins = box.linear(2 * cells)
        keys = _unique_keys((origins[:, None] + _CHILD_VERTICES @ box.strides).ravel(), box.size)
        fine_ijk = box.unravel(keys)
        # A vertex with even indices is a corner of the coarse cell it refines: already known.
        known = ((fine_ijk[:, 0] | fine_ijk[:, 1] | fine_ijk[:, 2]) & 1) == 0
        coarse_row = coarse_table[coarse_box.linear(fine_ijk[known] >> 1)]
        new_dist, new_grad = probe(-bounds + fine_ijk[~known] * (2.0 * bounds / r),
                                   gradients=not coarse_alone or level == len(levels))
        level_dist = np.empty(len(keys), dtype=np.float64)
        level_dist[known] = dist[coarse_row]
        level_dist[~known] = new_dist
        if new_grad is not None:
            # NaN where the coarse level gave none (filled in for the band's vertices below).
            level_grad = np.full((len(keys), 3), np.nan)
            if grad is not None:
                level_grad[known] = grad[coarse_row]
            level_grad[~known] = new_grad
            grad = level_grad
        else:
            grad = None
        ijk, dist = fine_ijk, level_dist
        table = _table(keys, box.size)
        children = (2 * cells[:, None, :] + CORNERS[None]).reshape(-1, 3)
        near = _cell_min(children, box, table, dist) <= band * 2.0 * bounds / r + offset
        cells = children[near]

    if len(cells) == 0:
        raise EmptySurfaceError(
            f"the field comes no closer than {float(dist.min()):.4g} to any grid vertex: no "
            f"surface inside [-{bounds}, {bounds}]^3 at resolution {r}"
        )
    spacing = 2.0 * bounds / r
    if grad is None:
        grad = _grid_gradients(ijk, dist, box, table, spacing)
    band_box = Box.around(np.r_[cells, cells + 1])
    corner_keys = band_box.linear(cells)[:, None] + CORNERS @ band_box.strides
    band_keys = _unique_keys(corner_keys.ravel(), band_box.size)
    band_ijk = band_box.unravel(band_keys)
    rows = table[box.linear(band_ijk)]
    missing = rows[np.isnan(grad[rows, 0])]
    if len(missing):
        _, grad[missing] = probe(-bounds + ijk[missing] * spacing)
    return NarrowBand(
        resolution=r,
        bounds=float(bounds),
        spacing=spacing,
        box=band_box,
        keys=band_keys,
        ijk=band_ijk,
        distances=dist[rows],
        gradients=grad[rows],
        cells=cells,
        lookup=_table(band_keys, band_box.size),
    )


def _grid_gradients(
    ijk: np.ndarray, dist: np.ndarray, box: Box, table: np.ndarray, spacing: float
) -> np.ndarray:
    """Gradients of dist from one-sided differences on the grid, the steeper side per axis.

    A central difference across the sheet averages the two slopes of the V-shaped field and
    comes out small and skewed; the steeper one-sided difference is the one that does not
    straddle the kink (upwinding, as for the eikonal equation), so it keeps the slope of the
    vertex's own side.

    Args:
        ijk: (M, 3) int64 vertex indices. dist: (M,) their values. box, table: the vertices'
            box and dense row lookup (-1 where absent). spacing: cell size.

    Returns:
        (M, 3) float64 gradients (zero along an axis where neither neighbour is known).
    """
    grad = np.zeros((len(ijk), 3), dtype=np.float64)
    lo, hi = box.origin, box.origin + box.shape - 1
    for axis in range(3):
        step = np.zeros(3, dtype=np.int64)
        step[axis] = 1
        slopes = []
        for sign in (1, -1):
            nb = ijk + sign * step
            inside = (nb[:, axis] >= lo[axis]) & (nb[:, axis] <= hi[axis])
            row = np.full(len(ijk), -1, dtype=np.int64)
            row[inside] = table[box.linear(nb[inside])]
            slope = sign * (dist[np.maximum(row, 0)] - dist) / spacing
            slopes.append(np.where(row >= 0, slope, 0.0))
        forward, backward = slopes
        grad[:, axis] = np.where(np.abs(forward) >= np.abs(backward), forward, backward)
    return grad
