"""The two baselines a learned sketch-to-garment model is compared with.

Both take the sketch a user would give, a front view, and return a mesh in garment space
(conventions.md: normalised into [-0.8, 0.8]^3, +y up, front toward +z):

- `RetrievalBaseline`, the classic sketch-based retrieval: the training garment whose front-view
  sketch has the nearest descriptor (`sketch_descriptor`: a HOG of the normalised, slightly
  blurred sketch, L2-normalised; nearest by cosine similarity). It can only return what it has
  seen, but what it returns is always a clean garment.
- `inflate_sketch`, a Teddy-style inflation (Igarashi et al. 1999): the sketch's filled outer
  silhouette is blown up into a closed pillow of rounded profile, mirrored front (+z) and
  back (-z). It follows the drawn silhouette but is watertight (0 boundary loops), which is what
  a garment model must get right and this baseline cannot.

A sketch argument is either the normalised ink image of ``sketch2cloth.sketch.preprocess``
(a (256, 256) float32 array in [0, 1], 1 = ink, as ``prepare_sketch`` and ``normalize_sketch``
return) or anything ``prepare_sketch`` accepts (a path, encoded bytes, a PIL image, a uint8 or
bool array), which is then prepared first. A float32 (256, 256) array is always taken as
normalised ink; a gray float image (1 = white) must be converted to uint8 by the caller.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import cv2
import numpy as np
from scipy.spatial import cKDTree
from skimage.feature import hog
from skimage.measure import find_contours, marching_cubes

from sketch2cloth.geometry.normalize import normalize
from sketch2cloth.sketch.preprocess import normalize_sketch, prepare_sketch
from sketch2cloth.sketch.silhouette import filled_silhouette, largest_part

Mesh = tuple[np.ndarray, np.ndarray]
"""A triangle mesh: (V, 3) float64 vertices and (F, 3) int64 faces."""
Profile = Literal["sqrt", "round"]
PROFILES = ("sqrt", "round")

SKETCH_SIZE = 256
#: Gaussian blur (pixels at 256) before the HOG: strokes a few pixels apart still match.
DESCRIPTOR_BLUR = 2.0
#: HOG cell side (pixels at 256) and orientation bins: 16 x 16 cells of 16 px, 9 bins.
DESCRIPTOR_CELL = 16
DESCRIPTOR_BINS = 9
#: Grid cells across the inflation's square sketch frame.
INFLATION_RESOLUTION = 128


class BaselineError(ValueError):
    """Input a baseline cannot use: a bad sketch, descriptor array, mesh list or data set."""


def as_ink(sketch: Any) -> np.ndarray:
    """The normalised ink image of a sketch.

    Args:
        sketch: a (256, 256) float32 ink image in [0, 1] (returned as is, after a check), or
            anything ``prepare_sketch`` accepts.

    Returns:
        (256, 256) float32 in [0, 1], 1 = ink.

    Raises:
        BaselineError: a float32 (256, 256) array with values outside [0, 1] or non-finite.
        SketchError: the raw sketch is unusable (blank, not an image, ...).
    """
    if isinstance(sketch, np.ndarray) and sketch.dtype == np.float32 and sketch.shape == (
        SKETCH_SIZE, SKETCH_SIZE
    ):
        if not np.isfinite(sketch).all() or sketch.min() < 0.0 or sketch.max() > 1.0:
            raise BaselineError("a normalised sketch must hold finite values in [0, 1]")
        return sketch
    return prepare_sketch(sketch)


# --------------------------------------------------------------------------------------------
# Retrieval


def sketch_descriptor(sketch: Any) -> np.ndarray:
    """HOG descriptor of a sketch for nearest-neighbour retrieval.

    The normalised ink image is blurred (sigma DESCRIPTOR_BLUR px) so that strokes a few pixels
    apart still overlap, then described by a HOG of DESCRIPTOR_CELL-pixel cells with 2 x 2
    blocks (L2-Hys) and DESCRIPTOR_BINS orientations; the whole vector is L2-normalised, so a
    dot product is the cosine similarity.

    Args:
        sketch: see `as_ink`.

    Returns:
        (D,) float32, unit length (D = 8,100 at the defaults).
    """
    ink = as_ink(sketch)
    blurred = cv2.GaussianBlur(ink, (0, 0), DESCRIPTOR_BLUR)
    vector = hog(blurred, orientations=DESCRIPTOR_BINS,
                 pixels_per_cell=(DESCRIPTOR_CELL, DESCRIPTOR_CELL), cells_per_block=(2, 2),
                 block_norm="L2-Hys", feature_vector=True).astype(np.float32)
    norm = float(np.linalg.norm(vector))
    if norm == 0.0:
        raise BaselineError("the sketch has no strokes to describe")
    return vector / norm


def read_mesh(path: str | Path) -> Mesh:
    """A garment mesh file in garment space (``load_garment_mesh``: cleaned and normalised)."""
    from sketch2cloth.dataset.ingest import load_garment_mesh

    return load_garment_mesh(path)


@dataclass(frozen=True)
class Match:
    """One retrieved training garment: its index, id, family and cosine similarity."""

    index: int
    id: str
    family: str
    similarity: float


@dataclass
class RetrievalBaseline:
    """Nearest training garment by sketch descriptor (cosine similarity).

    Attributes:
        descriptors: (N, D) float32 unit rows, one per training garment.
        meshes: N meshes, each a path to a mesh file or a (vertices, faces) pair.
        ids: N garment ids.
        families: N family names.
    """

    descriptors: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32))
    meshes: list[str | Path | Mesh] = field(default_factory=list)
    ids: list[str] = field(default_factory=list)
    families: list[str] = field(default_factory=list)

    def fit(
        self, descriptors: np.ndarray, meshes: Sequence[str | Path | Mesh],
        ids: Sequence[str] | None = None, families: Sequence[str] | None = None,
    ) -> RetrievalBaseline:
        """Store the training garments.

        Args:
            descriptors: (N, D) float array, e.g. rows of `sketch_descriptor`; rows are
                L2-normalised here.
            meshes: N meshes, paths (loaded when retrieved) or (vertices, faces) pairs.
            ids: N names (default "0", "1", ...).
            families: N family names (default "unknown").

        Returns:
            self.
        """
        array = np.asarray(descriptors, dtype=np.float32)
        if array.ndim != 2 or len(array) == 0 or array.shape[1] == 0:
            raise BaselineError(f"descriptors must be a non-empty (N, D) array, got "
                                f"{array.shape}")
        if not np.isfinite(array).all():
            raise BaselineError("descriptors contain non-finite values")
        norms = np.linalg.norm(array, axis=1, keepdims=True)
        if (norms == 0.0).any():
            raise BaselineError("descriptors contain all-zero rows")
        n = len(array)
        meshes = list(meshes)
        ids = [str(i) for i in range(n)] if ids is None else [str(i) for i in ids]
        families = ["unknown"] * n if families is None else [str(f) for f in families]
        for name, values in (("meshes", meshes), ("ids", ids), ("families", families)):
            if len(values) != n:
                raise BaselineError(f"{n} descriptors but {len(values)} {name}")
        for mesh in meshes:
            if not isinstance(mesh, str | Path) and not (
                isinstance(mesh, tuple) and len(mesh) == 2
            ):
                raise BaselineError(f"a mesh must be a path or a (vertices, faces) pair, got "
                                    f"{type(mesh).__name__}")
        self.descriptors = array / norms
        self.meshes, self.ids, self.families = meshes, ids, families
        return self

    @classmethod
    def from_dataset(cls, root: str | Path, split: str = "train") -> RetrievalBaseline:
        """Fit on the garments of one split of a data set folder (see dataset/build.py).

        The descriptor of each garment is that of its stored front view (view 0: outline and
        interior strokes as `sketch_image` draws them, then ``normalize_sketch``), the same
        way an evaluation's query sketches are made.

        Args:
            root: the data set folder (``split.json``, ``garments/<id>/``).
            split: a key of ``split.json`` ("train" or "test").

        Raises:
            BaselineError: no split.json, an unknown or empty split, or a garment folder
                without its sketches, mesh or metadata.
        """
        from sketch2cloth.dataset.build import stored_sketch

        root = Path(root)
        split_path = root / "split.json"
        if not split_path.is_file():
            raise BaselineError(f"{root} is not a data set folder: no split.json")
        splits = json.loads(split_path.read_text())
        if split not in splits:
            raise BaselineError(f"{split_path} has no split {split!r}; it has {sorted(splits)}")
        ids = list(splits[split])
        if not ids:
            raise BaselineError(f"split {split!r} of {root} is empty")
        descriptors, meshes, families = [], [], []
        for gid in ids:
            folder = root / "garments" / gid
            try:
                front = stored_sketch(folder, 0)
                meta = json.loads((folder / "meta.json").read_text())
            except (OSError, ValueError) as exc:
                raise BaselineError(f"garment {gid} of {root} is unreadable: {exc}") from exc
            if not (folder / "mesh.obj").is_file():
                raise BaselineError(f"garment {gid} of {root} has no mesh.obj")
            descriptors.append(sketch_descriptor(normalize_sketch(front)))
            meshes.append(folder / "mesh.obj")
            families.append(str(meta.get("family", "unknown")))
        return cls().fit(np.stack(descriptors), meshes, ids, families)

    def nearest(self, sketch: Any, k: int = 1) -> list[Match]:
        """The ``k`` training garments most similar to a sketch, best first.

        Args:
            sketch: see `as_ink`.
            k: how many (at most the number of training garments).
        """
        if len(self.descriptors) == 0:
            raise BaselineError("the retrieval baseline is not fitted")
        if isinstance(k, bool) or not isinstance(k, int) or not 1 <= k <= len(self.ids):
            raise BaselineError(f"k must be an integer in [1, {len(self.ids)}], got {k!r}")
        query = sketch_descriptor(sketch)
        if query.shape[0] != self.descriptors.shape[1]:
            raise BaselineError(f"the query descriptor has {query.shape[0]} values, the fitted "
                                f"ones {self.descriptors.shape[1]}")
        similarity = self.descriptors @ query
        order = np.argsort(-similarity, kind="stable")[:k]
        return [Match(int(i), self.ids[i], self.families[i], float(similarity[i]))
                for i in order]

    def mesh(self, index: int) -> Mesh:
        """Training garment ``index`` as (vertices (V, 3) float64, faces (F, 3) int64)."""
        mesh = self.meshes[index]
        if isinstance(mesh, str | Path):
            return read_mesh(mesh)
        vertices, faces = mesh
        return np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64)

    def predict(self, sketch: Any) -> Mesh:
        """The mesh of the training garment whose sketch is nearest to ``sketch``."""
        return self.mesh(self.nearest(sketch)[0].index)


# --------------------------------------------------------------------------------------------
# Teddy-style inflation


def sketch_silhouette(sketch: Any) -> np.ndarray:
    """The filled silhouette of a sketch's outer contour, its largest 4-connected part.

    Args:
        sketch: see `as_ink`.

    Returns:
        (256, 256) bool, True inside the silhouette.
    """
    ink = as_ink(sketch) >= 0.5
    if not ink.any():
        raise BaselineError("the sketch has no ink")
    return filled_silhouette(ink)


def _ball_union_height(dt: np.ndarray, rows_per_chunk: int = 32) -> np.ndarray:
    """Height of the union of balls B((q, 0), dt(q)) over every pixel q: (H, W) float32.

    h(p)^2 = max_q dt(q)^2 - |p - q|^2, separable into a pass along rows and one along
    columns (each an exact brute-force maximum over the line, chunked to bound memory).
    """
    squared = dt.astype(np.float32) ** 2
    squared[dt <= 0] = -np.inf

    def pass_along_last(values: np.ndarray) -> np.ndarray:
        n = values.shape[1]
        offsets = np.arange(n, dtype=np.float32)
        kernel = (offsets[:, None] - offsets[None, :]) ** 2  # (x, q)
        out = np.empty_like(values)
        for begin in range(0, len(values), rows_per_chunk):
            chunk = values[begin:begin + rows_per_chunk]
            out[begin:begin + rows_per_chunk] = (chunk[:, None, :] - kernel[None]).max(axis=2)
        return out

    h2 = pass_along_last(pass_along_last(squared).T).T
    return np.sqrt(np.maximum(h2, 0.0))


def _edge_distance(coverage: np.ndarray, spacing: float = 0.25) -> np.ndarray:
    """Distance of every cell centre to the 0.5 level line of an (H, W) coverage map.

    The level line is traced with sub-cell accuracy (marching squares on the anti-aliased
    coverage) and sampled every ``spacing`` cells; a pixel distance transform would be off by
    up to half a cell along curved edges. The map's border must lie below 0.5.

    Returns:
        (H, W) float64 distances in cells, without sign.
    """
    segments = [np.stack([c[:-1], c[1:]], axis=1) for c in find_contours(coverage, 0.5)]
    ends = np.concatenate(segments)  # (S, 2, 2): start and end (row, column) per segment
    steps = np.maximum(1, np.ceil(np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1) / spacing))
    steps = steps.astype(np.int64)
    owner = np.repeat(np.arange(len(ends)), steps)
    fraction = (np.arange(len(owner)) - np.repeat(np.cumsum(steps) - steps, steps)) / steps[owner]
    points = ends[owner, 0] + fraction[:, None] * (ends[owner, 1] - ends[owner, 0])
    grid = np.stack(np.indices(coverage.shape), axis=-1).reshape(-1, 2)
    distance, _ = cKDTree(points).query(grid, workers=1)
    return distance.reshape(coverage.shape)


def inflation_height(inside: np.ndarray, profile: Profile = "sqrt") -> np.ndarray:
    """Height above the sketch plane of the inflated pillow, in grid cells.

    Args:
        inside: (H, W) float distance of each cell centre to the silhouette's edge, 0 outside.
        profile: ``"round"``: the union of the balls of radius ``inside(q)`` centred on the
            plane at every inside cell q, a round cross-section whose radius is the local
            half-width, as Teddy's circles about the spine (a disc becomes a ball, a ribbon a
            tube). ``"sqrt"``: the classic ``h = sqrt(dt * max(dt))``, one rounded profile of
            the distance for the whole silhouette (a disc becomes a dome of the same height,
            0.8 of the ball's volume; thin parts come out fatter than a tube).

    Returns:
        (H, W) float32 height, >= 0 inside, 0 outside.
    """
    if profile == "round":
        return _ball_union_height(inside)
    if profile == "sqrt":
        return np.sqrt(inside * float(inside.max())).astype(np.float32)
    raise BaselineError(f"profile must be one of {PROFILES}, got {profile!r}")


def inflate_sketch(
    sketch: Any, resolution: int = INFLATION_RESOLUTION, profile: Profile = "sqrt"
) -> Mesh:
    """Teddy-style inflation of a sketch's silhouette into a closed pillow.

    1. The outer contour is closed and filled (`sketch_silhouette`), then resampled to a
       ``resolution`` grid over the sketch frame (its largest part, holes filled).
    2. With dt the distance of each cell centre to the silhouette's edge (traced with
       sub-cell accuracy on the anti-aliased coverage), the pillow's height h(x, y) follows
       `inflation_height` (``profile``).
    3. The closed surface |z| = h(x, y), front at +z and back at -z mirrored, is meshed by
       marching cubes on the field |z| - h (h continued outside by minus the distance to the
       silhouette), so it is watertight and manifold, oriented outward.
    4. Image columns become +x, image rows -y (the front camera's frame), then the mesh is
       normalised into garment space.

    On the eight real-dev garments (their front sketches from the project's renderer) the
    ``"sqrt"`` profile scored 14.2e-3 chamfer on average and ``"round"`` 17.3e-3: round
    cross-sections are deeper than garments, which are flatter than wide.

    Args:
        sketch: see `as_ink`.
        resolution: grid cells across the (square) sketch frame, 32 .. 512.
        profile: ``"sqrt"`` or ``"round"``, see `inflation_height`.

    Returns:
        (vertices (V, 3) float64, faces (F, 3) int64): one closed component, 0 boundary loops.

    Raises:
        BaselineError: a bad resolution or profile, or a silhouette too small to inflate.
    """
    if isinstance(resolution, bool) or not isinstance(resolution, int) or not (
        32 <= resolution <= 512
    ):
        raise BaselineError(f"resolution must be an integer in [32, 512], got {resolution!r}")
    if profile not in PROFILES:
        raise BaselineError(f"profile must be one of {PROFILES}, got {profile!r}")
    silhouette = sketch_silhouette(sketch).astype(np.float32)
    coverage = cv2.resize(silhouette, (resolution, resolution), interpolation=cv2.INTER_AREA)
    mask = largest_part(coverage >= 0.5)
    if mask.sum() < 4:
        raise BaselineError(f"the silhouette is too small to inflate at resolution {resolution}")
    rows, cols = np.nonzero(mask)
    pad = 2
    box = (slice(rows.min(), rows.max() + 1), slice(cols.min(), cols.max() + 1))
    mask = np.pad(mask[box], pad)
    # Coverage consistent with the kept part: its 0.5 level is exactly the mask's edge.
    level = np.pad(coverage[box], pad)
    level = np.where(mask, np.maximum(level, 0.5), np.minimum(level, 0.499))
    distance = _edge_distance(level)
    height = np.where(mask, inflation_height(np.where(mask, distance, 0.0), profile), -distance)
    top = float(np.ceil(height.max())) + pad
    z = np.arange(-top, top + 1.0, dtype=np.float32)
    volume = np.abs(z)[None, None, :] - height[:, :, None].astype(np.float32)
    verts, faces, _, _ = marching_cubes(volume, level=0.0)
    # Volume axes are (row, column, z index); garment axes x = column, y = -row, z = height.
    vertices = np.stack([verts[:, 1], -verts[:, 0], verts[:, 2] - top], axis=1).astype(np.float64)
    faces = faces.astype(np.int64)
    tri = vertices[faces]
    signed_volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()
    if signed_volume < 0:
        faces = faces[:, ::-1].copy()
    vertices, _, _ = normalize(vertices)
    return vertices, faces
