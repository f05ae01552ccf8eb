"""The paper's normalisation of a garment into garment space (conventions.md).

The bounding-box centre goes to the origin and the garment is scaled so that its largest absolute
coordinate is 1, then by 0.8: every garment lies in [-0.8, 0.8]^3 and touches that bound on its
longest axis.
"""

from __future__ import annotations

import numpy as np

from sketch2cloth.geometry.topology import InvalidMeshError, as_vertices

#: Half the edge of the cube a normalised garment fills; the UDF cube is [-1, 1]^3.
GARMENT_HALF_EXTENT = 0.8


def normalize(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Move the bounding-box centre to the origin and scale the largest |coordinate| to 0.8.

    Args:
        vertices: (V, 3) float array, V >= 1, finite, not all at one point.

    Returns:
        normalized: (V, 3) float64, ``(vertices - center) * scale``; its largest absolute
            coordinate is exactly 0.8 (computed as ``(vertices - center) / m * 0.8`` with m the
            largest absolute centred coordinate, so no rounding moves the bound).
        center: (3,) float64 bounding-box centre of the input.
        scale: 0.8 / m; the input is ``normalized / scale + center``.

    Raises:
        InvalidMeshError: empty, wrongly shaped, non-finite, or all vertices at one point.
    """
    vertices = as_vertices(vertices)
    if len(vertices) == 0:
        raise InvalidMeshError("cannot normalise an empty vertex array")
    center = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    centred = vertices - center
    extent = float(np.abs(centred).max())
    if extent == 0.0:
        raise InvalidMeshError("cannot normalise: all vertices lie at one point")
    normalized = centred / extent * GARMENT_HALF_EXTENT
    return normalized, center, GARMENT_HALF_EXTENT / extent
