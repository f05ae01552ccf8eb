"""Reconstruction metrics between a predicted and a true garment mesh.

A mesh is a pair ``(vertices, faces)``: (V, 3) float vertices in garment space and (F, 3) int
vertex indices. Every metric compares points sampled uniformly by area on the two surfaces, so
meshes of any resolution compare fairly.

Conventions (the numbers in reports use these scales):

- **Chamfer distance**, the Sketch2Mesh protocol: 10,000 points per mesh, squared Euclidean
  distance of each point to its nearest neighbour in the other set, averaged per direction, the
  two directions summed. Reported x1e-3. Two independent samplings of the same surface of area
  ``A`` do not give 0 but about ``2 A / (pi n)`` (the mean squared nearest-neighbour distance of
  a uniform point process of density n / A, twice): about 0.18e-3 for a normalised t-shirt
  (A ~ 2.7), the floor of the metric.
- **Earth mover's distance**: 2,048 points per mesh, the exact one-to-one assignment minimising
  the summed Euclidean distance (``scipy.optimize.linear_sum_assignment``), then the **mean
  Euclidean (not squared) distance** of the matched pairs. Reported x1e-2. Its floor on the same
  surface is about ``1.0 .. 1.2 sqrt(A / n)``: 3.7e-2 for a normalised t-shirt of area 2.7
  (3.8e-2 in the measured reference numbers; the root of the mean squared matched distance
  would give 4.3e-2, so the reference is the plain mean).
- **F-score** at a threshold ``tau`` (Euclidean, garment units): precision = share of predicted
  points within ``tau`` of the true points, recall = share of true points within ``tau`` of the
  predicted points, F = 2 P R / (P + R) (0 when both are 0). Sampling has a floor here too:
  two samplings of 10,000 points of one garment give about 0.6 at 0.01 and 0.96 at 0.02.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from sketch2cloth.geometry.topology import (
    as_faces,
    as_vertices,
    boundary_loops,
    face_areas,
    mesh_stats,
)

Mesh = tuple[np.ndarray, np.ndarray]
"""A triangle mesh: (V, 3) float vertices and (F, 3) int faces."""

CHAMFER_POINTS = 10_000
EMD_POINTS = 2_048
FSCORE_THRESHOLDS = (0.01, 0.02)
#: Largest EMD point count: the assignment's cost matrix is n x n float64.
MAX_EMD_POINTS = 10_000


class MetricError(ValueError):
    """Inputs a metric cannot use: a bad mesh, point set, count or threshold."""


def _check_mesh(mesh: Mesh, name: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        vertices, faces = mesh
    except (TypeError, ValueError):
        raise MetricError(f"{name} must be a (vertices, faces) pair") from None
    try:
        vertices = as_vertices(vertices, f"{name} vertices")
        faces = as_faces(faces, len(vertices))
    except ValueError as exc:
        raise MetricError(f"{name}: {exc}") from exc
    if len(faces) == 0:
        raise MetricError(f"{name} has no faces")
    return vertices, faces


def _check_points(points: np.ndarray, name: str) -> np.ndarray:
    try:
        points = as_vertices(points, name)
    except ValueError as exc:
        raise MetricError(str(exc)) from exc
    if len(points) == 0:
        raise MetricError(f"{name} is empty")
    return points


def _check_count(n: int, name: str = "n") -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise MetricError(f"{name} must be a positive integer, got {n!r}")
    return int(n)


def sample_points(
    vertices: np.ndarray, faces: np.ndarray, n: int, rng: np.random.Generator
) -> np.ndarray:
    """Points distributed uniformly by area over a triangle mesh.

    Args:
        vertices: (V, 3) float array.
        faces: (F, 3) int array.
        n: number of points.
        rng: the random generator (faces are drawn by area, then a uniform point in each).

    Returns:
        (n, 3) float64 points on the surface.

    Raises:
        MetricError: a bad mesh, no faces, zero total area, or a bad ``n``.
    """
    vertices, faces = _check_mesh((vertices, faces), "mesh")
    n = _check_count(n)
    areas = face_areas(vertices, faces)
    total = float(areas.sum())
    if not total > 0.0:
        raise MetricError("cannot sample a mesh of zero area")
    chosen = rng.choice(len(faces), size=n, p=areas / total)
    u = rng.random((n, 2))
    flip = u.sum(axis=1) > 1.0
    u[flip] = 1.0 - u[flip]
    tri = vertices[faces[chosen]]
    return tri[:, 0] + u[:, :1] * (tri[:, 1] - tri[:, 0]) + u[:, 1:] * (tri[:, 2] - tri[:, 0])


def nearest_distances(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Euclidean distance of each point to its nearest neighbour in the other set.

    Args:
        a: (N, 3) float points.
        b: (M, 3) float points.

    Returns:
        a_to_b: (N,) float64; b_to_a: (M,) float64.
    """
    a, b = _check_points(a, "a"), _check_points(b, "b")
    a_to_b, _ = cKDTree(b).query(a, workers=1)
    b_to_a, _ = cKDTree(a).query(b, workers=1)
    return a_to_b, b_to_a


def chamfer_points(a: np.ndarray, b: np.ndarray) -> float:
    """Chamfer distance of two point sets: mean squared nearest distance, both ways, summed.

    Args:
        a: (N, 3) float points.
        b: (M, 3) float points.
    """
    a_to_b, b_to_a = nearest_distances(a, b)
    return float(np.mean(a_to_b**2) + np.mean(b_to_a**2))


def _fscore(a_to_b: np.ndarray, b_to_a: np.ndarray, threshold: float) -> float:
    precision = float(np.mean(a_to_b <= threshold))
    recall = float(np.mean(b_to_a <= threshold))
    if precision + recall == 0.0:
        return 0.0
    return 2.0 * precision * recall / (precision + recall)


def _check_threshold(threshold: float) -> float:
    if isinstance(threshold, bool) or not isinstance(threshold, int | float | np.floating):
        raise MetricError(f"threshold must be a number, got {threshold!r}")
    if not 0.0 < float(threshold) < np.inf:
        raise MetricError(f"threshold must be positive and finite, got {threshold!r}")
    return float(threshold)


def fscore_points(pred: np.ndarray, truth: np.ndarray, threshold: float) -> float:
    """F-score of predicted points against true points at a distance threshold.

    Args:
        pred: (N, 3) float predicted points.
        truth: (M, 3) float true points.
        threshold: Euclidean distance (garment units) within which a point counts as matched.

    Returns:
        2 P R / (P + R) in [0, 1], 0 when precision and recall are both 0.
    """
    threshold = _check_threshold(threshold)
    pred_to_truth, truth_to_pred = nearest_distances(pred, truth)
    return _fscore(pred_to_truth, truth_to_pred, threshold)


def emd_points(a: np.ndarray, b: np.ndarray) -> float:
    """Earth mover's distance of two equal-size point sets: mean Euclidean matched distance.

    The one-to-one matching minimising the summed Euclidean distance is found exactly
    (Jonker-Volgenant via ``linear_sum_assignment``); its cost matrix is N x N float64, so N is
    limited to MAX_EMD_POINTS. About 1 s for N = 2,048 on one core.

    Args:
        a: (N, 3) float points.
        b: (N, 3) float points.

    Raises:
        MetricError: the sets differ in size or are larger than MAX_EMD_POINTS.
    """
    a, b = _check_points(a, "a"), _check_points(b, "b")
    if len(a) != len(b):
        raise MetricError(f"EMD needs point sets of one size, got {len(a)} and {len(b)}")
    if len(a) > MAX_EMD_POINTS:
        raise MetricError(f"EMD of {len(a)} points exceeds MAX_EMD_POINTS = {MAX_EMD_POINTS}")
    cost = cdist(a, b)
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].mean())


def chamfer(
    a_mesh: Mesh, b_mesh: Mesh, n: int = CHAMFER_POINTS, rng: np.random.Generator | None = None
) -> float:
    """Chamfer distance of two meshes in the Sketch2Mesh protocol (report it x1e-3).

    Args:
        a_mesh, b_mesh: (vertices (V, 3) float, faces (F, 3) int) pairs.
        n: points sampled per mesh.
        rng: random generator (default: a fresh ``default_rng(0)``).
    """
    rng = np.random.default_rng(0) if rng is None else rng
    a = sample_points(*_check_mesh(a_mesh, "a_mesh"), n, rng)
    b = sample_points(*_check_mesh(b_mesh, "b_mesh"), n, rng)
    return chamfer_points(a, b)


def emd(
    a_mesh: Mesh, b_mesh: Mesh, n: int = EMD_POINTS, rng: np.random.Generator | None = None
) -> float:
    """Earth mover's distance of two meshes on ``n`` points each (report it x1e-2).

    Args:
        a_mesh, b_mesh: (vertices (V, 3) float, faces (F, 3) int) pairs.
        n: points sampled per mesh, at most MAX_EMD_POINTS.
        rng: random generator (default: a fresh ``default_rng(0)``).
    """
    n = _check_count(n)
    if n > MAX_EMD_POINTS:
        raise MetricError(f"EMD of {n} points exceeds MAX_EMD_POINTS = {MAX_EMD_POINTS}")
    rng = np.random.default_rng(0) if rng is None else rng
    a = sample_points(*_check_mesh(a_mesh, "a_mesh"), n, rng)
    b = sample_points(*_check_mesh(b_mesh, "b_mesh"), n, rng)
    return emd_points(a, b)


def fscore(
    pred_mesh: Mesh, truth_mesh: Mesh, threshold: float, n: int = CHAMFER_POINTS,
    rng: np.random.Generator | None = None,
) -> float:
    """F-score of a predicted mesh against the true one at ``threshold`` (e.g. 0.01, 0.02).

    Args:
        pred_mesh, truth_mesh: (vertices (V, 3) float, faces (F, 3) int) pairs.
        threshold: Euclidean distance in garment units.
        n: points sampled per mesh.
        rng: random generator (default: a fresh ``default_rng(0)``).
    """
    threshold = _check_threshold(threshold)
    rng = np.random.default_rng(0) if rng is None else rng
    pred = sample_points(*_check_mesh(pred_mesh, "pred_mesh"), n, rng)
    truth = sample_points(*_check_mesh(truth_mesh, "truth_mesh"), n, rng)
    return fscore_points(pred, truth, threshold)


def topology(vertices: np.ndarray, faces: np.ndarray) -> dict[str, Any]:
    """Topology of a mesh as plain numbers.

    Args:
        vertices: (V, 3) float array.
        faces: (F, 3) int array.

    Returns:
        dict with ``vertices``, ``faces``, ``components`` (face components through shared
        edges), ``boundary_loops``, ``non_manifold_edges``, ``non_manifold_vertices``,
        ``oriented`` (bool) and ``area``; see ``sketch2cloth.geometry.topology.mesh_stats``.
    """
    vertices, faces = _check_mesh((vertices, faces), "mesh")
    return mesh_stats(vertices, faces).to_json()


def evaluate_pair(
    pred: Mesh, truth: Mesh, rng: np.random.Generator, expected_loops: int | None = None
) -> dict[str, Any]:
    """Every metric of a predicted mesh against the true one.

    Chamfer and the F-scores share one sampling of CHAMFER_POINTS points per mesh; EMD draws
    its own EMD_POINTS per mesh.

    Args:
        pred: predicted (vertices (V, 3) float, faces (F, 3) int).
        truth: true (vertices, faces).
        rng: random generator for the samplings.
        expected_loops: boundary loops the garment should have (its family's count); None
            takes the true mesh's own count.

    Returns:
        dict of plain numbers: ``chamfer`` (squared-L2 protocol, raw units), ``emd`` (mean
        Euclidean, raw units), ``fscore@0.01``, ``fscore@0.02``, ``boundary_loops``,
        ``components``, ``non_manifold_edges`` (of the prediction), ``expected_loops``,
        ``loops_match`` and ``one_component`` (bools).
    """
    pred = _check_mesh(pred, "pred")
    truth = _check_mesh(truth, "truth")
    if expected_loops is not None and (
        isinstance(expected_loops, bool) or not isinstance(expected_loops, int | np.integer)
        or expected_loops < 0
    ):
        raise MetricError(f"expected_loops must be a non-negative integer or None, got "
                          f"{expected_loops!r}")
    pred_points = sample_points(*pred, CHAMFER_POINTS, rng)
    truth_points = sample_points(*truth, CHAMFER_POINTS, rng)
    pred_to_truth, truth_to_pred = nearest_distances(pred_points, truth_points)
    row: dict[str, Any] = {
        "chamfer": float(np.mean(pred_to_truth**2) + np.mean(truth_to_pred**2)),
        "emd": emd(pred, truth, EMD_POINTS, rng),
    }
    for threshold in FSCORE_THRESHOLDS:
        row[f"fscore@{threshold:g}"] = _fscore(pred_to_truth, truth_to_pred, threshold)
    stats = topology(*pred)
    if expected_loops is None:
        expected_loops = len(boundary_loops(truth[1]))
    row.update(
        boundary_loops=stats["boundary_loops"],
        components=stats["components"],
        non_manifold_edges=stats["non_manifold_edges"],
        expected_loops=int(expected_loops),
        loops_match=stats["boundary_loops"] == int(expected_loops),
        one_component=stats["components"] == 1,
    )
    return row
