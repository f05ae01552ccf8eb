"""Real garment meshes (Multi-Garment, DeepFashion3D, GarmentCode exports) into garment space.

A file is *usable* when trimesh reads it as a triangle mesh (OBJ or PLY; polygons are
triangulated) with finite coordinates, at most 2,000,000 faces, and, after cleaning, at least 100
faces, a positive total area and a real 3D extent (its thinnest bounding-box side at least 1e-3 of
its longest). Cleaning welds vertices that share a position within 1e-6 of the bounding-box
diagonal (exporters split vertices at UV seams and sewing-panel seams), then drops faces that
collapse to an edge or a point, zero-area faces, repeated faces (the same three vertices in any
order) and unreferenced vertices. Topology is not enforced: real garments can have several
components, non-manifold edges or self-intersections; ``sketch2cloth.geometry.topology`` reports
them. Everything else raises ``MeshRejected`` with the reason.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from sketch2cloth.geometry.normalize import normalize
from sketch2cloth.geometry.topology import face_areas

MAX_FACES = 2_000_000
MIN_FACES = 100
#: Vertices closer than this fraction of the bounding-box diagonal are one vertex.
WELD_TOLERANCE = 1e-6
#: Thinnest bounding-box side over the longest below which a mesh counts as flat.
MIN_THICKNESS = 1e-3
MESH_SUFFIXES = (".obj", ".ply")

Up = Literal["y", "z"]

#: z-up to y-up: (x, y, z) -> (x, z, -y), a rotation of -90 degrees about +x (determinant +1,
#: so face winding is kept). Up +z becomes +y; a z-up tool's front, -y, becomes +z.
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


class MeshRejected(ValueError):
    """A mesh file that is not a usable garment; the message says why."""


def _read(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Raw (V, 3) float64 vertices and (F, 3) int64 faces of a mesh file, or MeshRejected."""
    if path.stat().st_size == 0:
        raise MeshRejected("empty file")
    try:
        loaded = trimesh.load(path, process=False)
        if isinstance(loaded, trimesh.Scene):
            loaded = loaded.to_mesh()  # bakes transforms, drops non-mesh geometry
    except Exception as exc:  # trimesh raises many exception types on malformed files
        raise MeshRejected(f"unreadable: {type(exc).__name__}: {exc}") from exc
    if isinstance(loaded, trimesh.PointCloud):
        raise MeshRejected(f"point cloud: {len(loaded.vertices)} points and no faces")
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshRejected(f"not a triangle mesh: trimesh read a {type(loaded).__name__}")
    vertices = np.asarray(loaded.vertices, dtype=np.float64)
    faces = np.asarray(loaded.faces, dtype=np.int64).reshape(-1, 3)
    if len(faces) == 0:
        if len(vertices):
            raise MeshRejected(f"point cloud: {len(vertices)} vertices and no faces")
        raise MeshRejected("no geometry: nothing in the file parsed as vertices or faces")
    return vertices, faces


def weld_vertices(vertices: np.ndarray, faces: np.ndarray, tolerance: float) -> np.ndarray:
    """Faces re-indexed so that vertices within ``tolerance`` of each other become one.

    Chains of close vertices are merged as one group (connected components of the
    closer-than-tolerance graph); each group is represented by its lowest vertex index.

    Args:
        vertices: (V, 3) float64.
        faces: (F, 3) int64.
        tolerance: absolute distance.

    Returns:
        (F, 3) int64 faces; unreferenced vertices are left for the caller to drop.
    """
    pairs = cKDTree(vertices).query_pairs(tolerance, output_type="ndarray")
    if len(pairs) == 0:
        return faces
    n = len(vertices)
    graph = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), (n, n))
    _, group = connected_components(graph, directed=False)
    representative = np.full(group.max() + 1, n, dtype=np.int64)
    np.minimum.at(representative, group, np.arange(n))
    return representative[group][faces]


def clean_faces(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drop collapsed, zero-area and repeated faces, then unreferenced vertices.

    Args:
        vertices: (V, 3) float64.
        faces: (F, 3) int64.

    Returns:
        vertices: (V', 3) float64, the referenced vertices in their original order.
        faces: (F', 3) int64 re-indexed; the first of repeated faces is kept with its winding.
    """
    distinct = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
    distinct &= faces[:, 2] != faces[:, 0]
    faces = faces[distinct]
    faces = faces[face_areas(vertices, faces) > 0.0]
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    return drop_unreferenced(vertices, faces[np.sort(first)])


def drop_unreferenced(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keep only the vertices some face uses, in their original order.

    Args:
        vertices: (V, 3) array.
        faces: (F, 3) int64 indices into vertices.

    Returns:
        vertices: (V', 3) the referenced vertices. faces: (F, 3) int64 re-indexed.
    """
    used, inverse = np.unique(faces, return_inverse=True)
    return vertices[used], inverse.reshape(-1, 3).astype(np.int64)


def load_garment_mesh(path: str | Path, up: Up = "y") -> tuple[np.ndarray, np.ndarray]:
    """Read, check, clean and normalise a real garment mesh (the module docstring says how).

    Args:
        path: an OBJ or PLY file.
        up: the file's up axis: "y" (garment space already; front +z) or "z" (front -y), which
            is rotated to y-up by ``Z_UP_TO_Y_UP``.

    Returns:
        vertices: (V, 3) float64 in garment space (bounding-box centre at the origin, largest
            absolute coordinate 0.8).
        faces: (F, 3) int64.

    Raises:
        FileNotFoundError: there is no such file.
        MeshRejected: the file is not a usable garment; the message gives the reason.
        ValueError: ``up`` is neither "y" nor "z".
    """
    if up not in ("y", "z"):
        raise ValueError(f'up must be "y" or "z", got {up!r}')
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such mesh file: {path}")
    vertices, faces = _read(path)
    if len(faces) > MAX_FACES:
        raise MeshRejected(f"too large: {len(faces)} faces (at most {MAX_FACES})")
    if faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshRejected("faces index vertices that do not exist")
    vertices, faces = drop_unreferenced(vertices, faces)
    if not np.isfinite(vertices).all():
        raise MeshRejected("non-finite coordinates (NaN or inf)")
    if up == "z":
        vertices = vertices @ Z_UP_TO_Y_UP.T

    diagonal = float(np.linalg.norm(np.ptp(vertices, axis=0)))
    if diagonal == 0.0:
        raise MeshRejected("degenerate extent: all vertices lie at one point")
    faces = weld_vertices(vertices, faces, WELD_TOLERANCE * diagonal)
    if not face_areas(vertices, faces).sum() > 0.0:
        raise MeshRejected("total area is zero")
    vertices, faces = clean_faces(vertices, faces)
    if len(faces) < MIN_FACES:
        raise MeshRejected(f"too small: {len(faces)} faces after cleaning (at least {MIN_FACES})")
    extent = np.ptp(vertices, axis=0)
    if extent.min() < MIN_THICKNESS * extent.max():
        raise MeshRejected(
            f"flat: bounding box {extent.round(6).tolist()} is thinner than "
            f"{MIN_THICKNESS} of its longest side"
        )
    normalized, _, _ = normalize(vertices)
    return normalized, faces


def scan_meshes(
    directory: str | Path, up: Up = "y"
) -> tuple[list[tuple[Path, np.ndarray, np.ndarray]], list[tuple[Path, str]]]:
    """Load every *.obj and *.ply (any letter case) under a folder, recursively.

    Args:
        directory: the folder to search.
        up: the files' up axis, as in ``load_garment_mesh``.

    Returns:
        accepted: (path, vertices (V, 3) float64, faces (F, 3) int64) per usable file.
        rejected: (path, reason) per file that was not usable.
        Both in sorted path order.

    Raises:
        NotADirectoryError: ``directory`` is not a folder.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise NotADirectoryError(f"not a folder: {directory}")
    paths = sorted(
        p for p in directory.rglob("*") if p.is_file() and p.suffix.lower() in MESH_SUFFIXES
    )
    accepted: list[tuple[Path, np.ndarray, np.ndarray]] = []
    rejected: list[tuple[Path, str]] = []
    for path in paths:
        try:
            vertices, faces = load_garment_mesh(path, up)
        except MeshRejected as exc:
            rejected.append((path, str(exc)))
        else:
            accepted.append((path, vertices, faces))
    return accepted, rejected
