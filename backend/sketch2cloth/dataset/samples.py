"""The paper's UDF samples of a garment: 120,000 points with their exact unsigned distances.

Of the 120,000 points (paper, section "Sampling UDF Data"), 48,000 lie within 0.05 of the
surface, 32,000 within 0.3, 24,000 on the surface (area-weighted) and 16,000 uniformly in the
UDF cube [-1, 1]^3.

Near and mid points are a surface point plus an offset in a uniformly random direction whose
length is ``width * u ** offset_power`` with u uniform in [0, 1): with the default power 2 the
length has density proportional to 1 / sqrt(length), so a quarter of a band lies within 1/16 of
its width of the surface (median length width / 4). The distance of such a point is at most its
offset length, so the band bound holds by construction. Offset points that leave the cube are
drawn again.

Points are rounded to float16 first and the exact distances are measured from the rounded
points, so the stored float16 distances belong to the stored points (float16 rounding of a
distance below 2 errs by at most 4.9e-4).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from sketch2cloth.geometry.distance import unsigned_distance
from sketch2cloth.geometry.topology import (
    InvalidMeshError,
    as_faces,
    as_vertices,
    boundary_edge_frames,
    boundary_edges,
    face_areas,
)

#: Rounds of redrawing offset points that fell outside the cube before giving up.
_MAX_REDRAWS = 64


class SamplingError(ValueError):
    """A mesh or a sample spec that UDF samples cannot be drawn from."""


class Band(IntEnum):
    """How a sample point was drawn; stored as ``UDFSamples.band``."""

    NEAR = 0
    MID = 1
    SURFACE = 2
    UNIFORM = 3


@dataclass(frozen=True)
class SampleSpec:
    """How many points each band gets, and the bands' widths.

    near: points within ``near_width`` of the surface. mid: within ``mid_width``.
    surface: on the surface, area-weighted. uniform: uniform in [-1, 1]^3.
    offset_power: offset length is ``width * u ** offset_power``, u uniform in [0, 1).
    boundary, boundary_width: the boundary band (``boundary_samples``), stored apart from the
    paper's four (``sample_udf`` does not draw it; ``total`` does not count it).
    rim, rim_width: the rim band (``rim_samples``): points past the open rims in the cloth's
    own plane, stored apart too and read as part of the boundary band (0: none).
    """

    near: int = 48_000
    mid: int = 32_000
    surface: int = 24_000
    uniform: int = 16_000
    near_width: float = 0.05
    mid_width: float = 0.3
    offset_power: float = 2.0
    boundary: int = 16_000
    boundary_width: float = 0.06
    rim: int = 0
    rim_width: float = 0.15

    def __post_init__(self) -> None:
        for name in ("near", "mid", "surface", "uniform", "boundary", "rim"):
            value = getattr(self, name)
            if not isinstance(value, int | np.integer) or value < 0:
                raise SamplingError(f"SampleSpec.{name} must be a non-negative int, got {value!r}")
        for name in ("near_width", "mid_width", "offset_power", "boundary_width", "rim_width"):
            if not getattr(self, name) > 0:
                raise SamplingError(f"SampleSpec.{name} must be positive")

    @property
    def total(self) -> int:
        """Number of points over the paper's four bands (points.npy)."""
        return self.near + self.mid + self.surface + self.uniform


@dataclass(frozen=True)
class UDFSamples:
    """UDF samples of one garment, bands in the order near, mid, surface, uniform.

    points: (N, 3) float16 sample positions in [-1, 1]^3.
    distances: (N,) float16 exact unsigned distances of the float16 points to the surface.
    band: (N,) uint8 ``Band`` of each point.
    """

    points: np.ndarray
    distances: np.ndarray
    band: np.ndarray


def sample_surface(
    vertices: np.ndarray, faces: np.ndarray, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Points uniformly distributed over a mesh's area.

    Args:
        vertices: (V, 3) float array.
        faces: (F, 3) int array with positive total area.
        count: number of points.
        rng: source of randomness; the same generator state gives the same points.

    Returns:
        points: (count, 3) float64.
        face_index: (count,) int64 face each point lies on.

    Raises:
        SamplingError: the mesh has no area.
    """
    vertices = as_vertices(vertices)
    faces = as_faces(faces, len(vertices))
    cumulative = np.cumsum(face_areas(vertices, faces))
    if len(cumulative) == 0 or not cumulative[-1] > 0:
        raise SamplingError("cannot sample the surface of a mesh with zero area")
    face_index = _pick_weighted(cumulative, count, rng)
    uv = rng.random((count, 2))
    flip = uv.sum(axis=1) > 1.0
    uv[flip] = 1.0 - uv[flip]
    tri = vertices[faces[face_index]]
    points = tri[:, 0] + uv[:, :1] * (tri[:, 1] - tri[:, 0]) + uv[:, 1:] * (tri[:, 2] - tri[:, 0])
    return points, face_index


def _pick_weighted(cumulative: np.ndarray, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` indices drawn with probability proportional to each item's weight, given the
    weights' cumulative sum (positive total)."""
    target = rng.random(count) * cumulative[-1]
    return np.minimum(np.searchsorted(cumulative, target, side="right"), len(cumulative) - 1)


def _offsets(widths: np.ndarray, power: float, rng: np.random.Generator) -> np.ndarray:
    """Random offsets (len(widths), 3): uniform direction, length widths * u ** power."""
    direction = rng.standard_normal((len(widths), 3))
    norm = np.linalg.norm(direction, axis=1, keepdims=True)
    direction /= np.where(norm > 0, norm, 1.0)
    return direction * (widths * rng.random(len(widths)) ** power)[:, None]


def sample_udf(
    vertices: np.ndarray,
    faces: np.ndarray,
    rng: np.random.Generator,
    spec: SampleSpec = SampleSpec(),
) -> UDFSamples:
    """Draw the UDF samples of a normalised garment (module docstring gives the scheme).

    Args:
        vertices: (V, 3) float array inside [-1, 1]^3 (garment space).
        faces: (F, 3) int array with positive total area.
        rng: source of randomness; the same generator state gives identical arrays.
        spec: band sizes and widths.

    Returns:
        UDFSamples with ``spec.total`` points.

    Raises:
        SamplingError: the mesh leaves the UDF cube or has no area.
        InvalidMeshError: wrongly shaped or non-finite arrays.
    """
    vertices = as_vertices(vertices)
    faces = as_faces(faces, len(vertices))
    if len(faces) == 0:
        raise InvalidMeshError("cannot sample a mesh without faces")
    if np.abs(vertices[faces]).max() > 1.0:
        raise SamplingError("the mesh leaves the UDF cube [-1, 1]^3; normalise it first")

    n_offset = spec.near + spec.mid
    widths = np.repeat([spec.near_width, spec.mid_width], [spec.near, spec.mid])
    base, _ = sample_surface(vertices, faces, n_offset + spec.surface, rng)
    offset_points = base[:n_offset] + _offsets(widths, spec.offset_power, rng)
    uniform = rng.uniform(-1.0, 1.0, (spec.uniform, 3))
    for _ in range(_MAX_REDRAWS):
        outside = np.flatnonzero(np.abs(offset_points).max(axis=1) > 1.0)
        if len(outside) == 0:
            break
        redrawn, _ = sample_surface(vertices, faces, len(outside), rng)
        offset_points[outside] = redrawn + _offsets(widths[outside], spec.offset_power, rng)
    else:
        raise SamplingError(f"offset points kept leaving the cube after {_MAX_REDRAWS} redraws")

    points = np.concatenate([offset_points, base[n_offset:], uniform]).astype(np.float16)
    distances = unsigned_distance(points.astype(np.float64), vertices, faces)
    band = np.repeat(
        np.array([Band.NEAR, Band.MID, Band.SURFACE, Band.UNIFORM], dtype=np.uint8),
        [spec.near, spec.mid, spec.surface, spec.uniform],
    )
    return UDFSamples(points=points, distances=distances.astype(np.float16), band=band)


def boundary_samples(vertices: np.ndarray, faces: np.ndarray, rng: np.random.Generator,
                     count: int = SampleSpec.boundary, width: float = SampleSpec.boundary_width,
                     power: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Points around the garment's open rims (hems, cuffs, necklines, a jacket's front gap).

    The paper's bands offset surface points in random directions, so the space just past a
    rim, in the cloth's own plane, gets few samples: a jacket's front gap of 1.4-4.5 cm gets
    a handful per step, and a decoder trained on them fills the gap with a flat field (about
    0.01 where the truth rises to 0.05) that extraction reads as closed cloth. This band
    samples points on the boundary edges (length-weighted) and offsets them in a random
    direction by ``width * u ** power`` (power 1: lengths uniform up to ``width``), so the
    rise of the field past an opening is seen at every step.

    Args:
        vertices: (V, 3) float array inside [-1, 1]^3.
        faces: (F, 3) int array.
        rng: source of randomness.
        count: number of points.
        width: offset bound (the default 0.06 is a little over half the widest jacket front
            gap: 4.5 cm is about 0.1 in garment space).
        power: offset length exponent (see above).

    Returns:
        points (count, 3) float16 and their exact distances (count,) float16; a closed mesh
        (no boundary) gives points offset from area-weighted surface points instead.
    """
    vertices = as_vertices(vertices)
    faces = as_faces(faces, len(vertices))
    edges = boundary_edges(faces)
    if len(edges) == 0:
        base, _ = sample_surface(vertices, faces, count, rng)
    else:
        a, b = vertices[edges[:, 0]], vertices[edges[:, 1]]
        pick = _pick_weighted(np.cumsum(np.linalg.norm(b - a, axis=1)), count, rng)
        t = rng.random(count)[:, None]
        base = a[pick] + t * (b[pick] - a[pick])
    points = base + _offsets(np.full(count, float(width)), power, rng)
    points = np.clip(points, -1.0, 1.0).astype(np.float16)
    distances = unsigned_distance(points.astype(np.float64), vertices, faces)
    return points, distances.astype(np.float16)


#: Standard deviation of a rim point's offset along the cloth's normal (garment units).
RIM_JITTER = 0.01


def rim_samples(vertices: np.ndarray, faces: np.ndarray, rng: np.random.Generator,
                count: int = SampleSpec.rim, width: float = SampleSpec.rim_width,
                jitter: float = RIM_JITTER) -> tuple[np.ndarray, np.ndarray]:
    """Points past the garment's open rims, in the cloth's own plane.

    Where a garment is open inside a surface that would otherwise go on (a V neckline, a
    jacket's front gap, a deep scoop), the cloth's continuation across the opening is where
    a decoder fills the hole: the paper's bands sample around the cloth, and the boundary
    band's random directions leave the rim's plane at most angles. Session 19 measured it:
    with d2's decoder even the best code for a V-neck t-shirt (fitted to the garment's own
    samples) came out with a round neck, the field flat across the V. This band takes a
    point on a boundary edge (length-weighted), steps away from the edge's face in that
    face's plane, perpendicular to the edge, by ``width * u`` (u uniform in [0, 1)), and adds
    a normal offset of standard deviation ``jitter``.

    Args:
        vertices: (V, 3) float array inside [-1, 1]^3.
        faces: (F, 3) int array.
        rng: source of randomness.
        count: number of points.
        width: how far past the rim (the default 0.15 spans a deep V's half-width, 7-10 cm,
            about 0.16-0.23 in garment space, to its middle).
        jitter: standard deviation of the offset along the face's normal.

    Returns:
        points (count, 3) float16 and their exact distances (count,) float16; a closed mesh
        (no boundary) gives ``boundary_samples``' fallback, points around the surface.
    """
    vertices = as_vertices(vertices)
    faces = as_faces(faces, len(vertices))
    a, b, normal, out = boundary_edge_frames(vertices, faces)
    if len(a) == 0:
        return boundary_samples(vertices, faces, rng, count, width)
    pick = _pick_weighted(np.cumsum(np.linalg.norm(b - a, axis=1)), count, rng)
    a, b, normal, out = a[pick], b[pick], normal[pick], out[pick]
    base = a + rng.random(count)[:, None] * (b - a)
    steps = width * rng.random(count)
    points = base + out * steps[:, None] + normal * (jitter * rng.standard_normal(count))[:, None]
    points = np.clip(points, -1.0, 1.0).astype(np.float16)
    distances = unsigned_distance(points.astype(np.float64), vertices, faces)
    return points, distances.astype(np.float16)

