"""Training data in memory: UDF samples as float16 tensors, sketches drawn and augmented per step.

A data set folder (see ``sketch2cloth.dataset.build``) is read once: every garment's points
(120,000 x 3, 16,000 more with the boundary band, and N more with a rim band, ``dataset build
--rim-band N``) and distances go into two float16 tensors (about 1.1 MB a garment without a
rim band, so 1,000 garments are 1.1 GB), and its packed contour maps are memory-mapped (the
page cache shares them between processes). Each step then draws what it needs with seeded
generators:

- ``PointSampler``: a few thousand of a garment's 120,000 points, by band (default 50% near,
  20% mid, 20% surface, 10% uniform), as float32; sets with a boundary band (points around
  the open rims, ``dataset.samples.boundary_samples``) give it a share of its own, and its
  points are marked so the objective can weigh them; a set's rim band (points past the rims
  in the cloth's plane, ``dataset.samples.rim_samples``) is read as part of that band;
- ``training_sketch``: one of the 36 views (``sample_view``: mostly the front and the views next
  to it, because people draw front views), augmented by ``augment_sketch`` and normalised by
  ``normalize_sketch``, exactly what ``prepare_sketch`` gives at inference;
- ``SketchSamples``: those sketches as a torch ``Dataset`` for a ``DataLoader`` with workers.

Every random draw is a function of (seed, stage, epoch, position), never of the process that
makes it, so results do not depend on the number of workers and a resumed run repeats exactly.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from sketch2cloth.dataset.build import BOUNDARY_FILES, N_VIEWS, RIM_FILES, unpack_views
from sketch2cloth.sketch.augment import augment_sketch
from sketch2cloth.sketch.preprocess import SketchError, normalize_sketch

BANDS = ("near", "mid", "surface", "uniform")
"""The paper's sample bands, in the order they are stored in points.npy."""

BOUNDARY_BAND = "boundary"
"""The band around the open rims, stored beside points.npy and loaded after the others."""
RIM_BAND = "rim"
"""The optional band past the open rims in the cloth's plane: read as the boundary band's end."""

DEFAULT_MIX = (0.5, 0.2, 0.2, 0.1)
"""Share of each band (near, mid, surface, uniform) among the points drawn per garment."""

BOUNDARY_SHARE = 0.15
"""Default share of the boundary band among the points drawn, where a set has it; the paper's
bands share the rest in ``DEFAULT_MIX`` proportions."""


def band_mix(n_bands: int, boundary_share: float = BOUNDARY_SHARE) -> tuple[float, ...]:
    """The sampler's mix for a set of ``n_bands`` bands (4: the paper's; 5: with the
    boundary band, which gets ``boundary_share``)."""
    if n_bands == len(BANDS):
        return DEFAULT_MIX
    if n_bands != len(BANDS) + 1 or not 0 <= boundary_share < 1:
        raise TrainDataError(f"no mix for {n_bands} bands with boundary share {boundary_share}")
    return tuple(m * (1.0 - boundary_share) for m in DEFAULT_MIX) + (boundary_share,)

FRONT_VIEWS = (34, 35, 0, 1, 2)
"""Azimuth indices within 20 degrees of the front view (index 0)."""

FRONT_WEIGHTS = (0.1, 0.2, 0.4, 0.2, 0.1)
"""How often each of ``FRONT_VIEWS`` is drawn when a near-front view is drawn."""

P_FRONT = 0.85
"""Probability that a training sketch shows a near-front view (else any of the 36)."""

_AUGMENT_TRIES = 4


class TrainDataError(ValueError):
    """A data set folder, split or sampling request that training cannot use."""


@dataclass
class GarmentSet:
    """The garments of one split, in memory.

    ids: garment ids, in the split's order; garment k of the set is ``ids[k]``.
    points: (G, S, 3) float16 sample points, bands in ``BANDS`` order, then the boundary band
        if the set has one.
    udf: (G, S) float16 exact distances of those points.
    band_bounds: (start, stop) of each band along the S axis (4 bands, or 5 with the boundary
        band last).
    sketches: per garment a (36, 3, 256, 32) uint8 memory-mapped array of packed outline,
        interior and mask bitmaps per view.
    """

    ids: list[str]
    points: torch.Tensor
    udf: torch.Tensor
    band_bounds: tuple[tuple[int, int], ...]
    sketches: list[np.ndarray]

    def __len__(self) -> int:
        return len(self.ids)


def read_split(root: str | Path) -> dict[str, list[str]]:
    """The data set's split.json: {"train": [ids], "test": [ids]}."""
    path = Path(root) / "split.json"
    if not path.is_file():
        raise TrainDataError(f"{root} is not a data set folder (no split.json); build one with "
                             f"`sketch2cloth dataset build`")
    return json.loads(path.read_text())


def band_bounds(root: str | Path) -> tuple[tuple[int, int], ...]:
    """(start, stop) of the near, mid, surface and uniform bands, and of the boundary band if
    the set has one, from dataset.json."""
    recipe = json.loads((Path(root) / "dataset.json").read_text())
    counts = [int(recipe["samples"][name]) for name in BANDS]
    # The rim band (points past the rims in the cloth's plane) is read as part of the boundary
    # band: both sample the space just past the openings.
    extra = int(recipe["samples"].get(BOUNDARY_BAND, 0)) + int(recipe["samples"].get(RIM_BAND, 0))
    if extra > 0:
        counts.append(extra)
    stops = np.cumsum(counts)
    return tuple((int(s - c), int(s)) for s, c in zip(stops, counts, strict=True))


def load_garments(root: str | Path, ids: list[str] | None = None, split: str = "train",
                  limit: int | None = None) -> GarmentSet:
    """Read garments into memory.

    Args:
        root: the data set folder.
        ids: garment ids to read; None for the whole ``split``.
        split: "train" or "test" (when ``ids`` is None).
        limit: read at most this many (the first ones).

    Returns:
        the ``GarmentSet``.

    Raises:
        TrainDataError: no such folder, split or garment, or an empty selection.
    """
    root = Path(root)
    if ids is None:
        splits = read_split(root)
        if split not in splits:
            raise TrainDataError(f"split must be one of {sorted(splits)}, got {split!r}")
        ids = splits[split]
    ids = list(ids)[:limit]
    if not ids:
        raise TrainDataError(f"no garments to load from {root} ({split} split)")
    bounds = band_bounds(root)
    total = bounds[-1][1]
    has_boundary = len(bounds) > len(BANDS)
    samples = json.loads((root / "dataset.json").read_text())["samples"]
    parts = [(band, files) for band, files in ((BOUNDARY_BAND, BOUNDARY_FILES),
                                               (RIM_BAND, RIM_FILES))
             if int(samples.get(band, 0)) > 0]
    paper_total = bounds[len(BANDS) - 1][1]
    points = torch.empty((len(ids), total, 3), dtype=torch.float16)
    udf = torch.empty((len(ids), total), dtype=torch.float16)
    sketches = []
    for k, gid in enumerate(ids):
        folder = root / "garments" / gid
        if not (folder / "meta.json").is_file():
            raise TrainDataError(f"garment {gid} is missing or unfinished in {root}")
        p = np.load(folder / "points.npy")
        d = np.load(folder / "udf.npy")
        if has_boundary:
            if p.shape != (paper_total, 3):
                raise TrainDataError(f"garment {gid}: expected {paper_total} samples as "
                                     f"dataset.json says, got points {p.shape}")
            for band, files in parts:
                if not all((folder / name).is_file() for name in files):
                    raise TrainDataError(
                        f"garment {gid} has no {band} band, which {root}/dataset.json "
                        f"promises; run `sketch2cloth dataset build` on the folder again to "
                        f"add it")
                p = np.concatenate([p, np.load(folder / files[0])])
                d = np.concatenate([d, np.load(folder / files[1])])
        if p.shape != (total, 3) or d.shape != (total,):
            raise TrainDataError(f"garment {gid}: expected {total} samples as dataset.json says, "
                                 f"got points {p.shape} and udf {d.shape}")
        points[k] = torch.from_numpy(p)
        udf[k] = torch.from_numpy(d)
        sketches.append(np.load(folder / "sketches.npy", mmap_mode="r"))
    return GarmentSet(ids, points, udf, bounds, sketches)


class PointSampler:
    """Draws ``per_shape`` sample points per garment, a fixed share from each band."""

    def __init__(self, band_bounds: tuple[tuple[int, int], ...], per_shape: int,
                 mix: tuple[float, ...] | None = None) -> None:
        """Set up the sampler.

        Args:
            band_bounds: (start, stop) per band, as in ``GarmentSet.band_bounds``.
            per_shape: points per garment per draw.
            mix: share of each band; normalised, rounded to counts that add up to per_shape.
                None: ``band_mix`` for the number of bands.
        """
        if mix is None:
            mix = band_mix(len(band_bounds))
        if per_shape < len(BANDS):
            raise TrainDataError(f"points per shape must be at least {len(BANDS)}, "
                                 f"got {per_shape}")
        if len(mix) != len(band_bounds) or min(mix) < 0 or sum(mix) <= 0:
            raise TrainDataError(f"mix needs one non-negative share per band, got {mix}")
        shares = np.asarray(mix, dtype=np.float64) / sum(mix)
        counts = np.floor(shares * per_shape).astype(int)
        counts[int(np.argmax(shares))] += per_shape - counts.sum()
        for (start, stop), count in zip(band_bounds, counts, strict=True):
            if count > 0 and stop <= start:
                raise TrainDataError("the data set has an empty band that the mix asks for")
        self.band_bounds = band_bounds
        self.counts = tuple(int(c) for c in counts)
        self.per_shape = per_shape
        starts = np.concatenate([[0], np.cumsum(self.counts)])
        u = BANDS.index("uniform")
        uniform = torch.zeros(per_shape, dtype=torch.bool)
        uniform[starts[u]:starts[u + 1]] = True
        self._uniform = uniform
        boundary = torch.zeros(per_shape, dtype=torch.bool)
        if len(self.counts) > len(BANDS):
            boundary[starts[len(BANDS)]:] = True
        self._boundary = boundary

    def sample(self, data: GarmentSet, garments: torch.Tensor, generator: torch.Generator
               ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Draw points of some garments of ``data``.

        Args:
            data: the garments.
            garments: (B,) int64 indices into ``data``.
            generator: the draw's only source of randomness.

        Returns:
            points (B, P, 3) float32, their true distances (B, P) float32, and (B, P) bool
            marking the points drawn from the uniform band (P = per_shape). ``boundary_mask``
            marks those of the boundary band.
        """
        b = len(garments)
        idx = torch.cat([torch.randint(start, stop, (b, count), generator=generator)
                         for (start, stop), count in zip(self.band_bounds, self.counts,
                                                         strict=True) if count > 0], dim=1)
        rows = garments[:, None]
        return (data.points[rows, idx].float(), data.udf[rows, idx].float(),
                self._uniform.expand(b, -1))

    def boundary_mask(self, batch: int) -> torch.Tensor:
        """(batch, P) bool: the points of a ``sample`` drawn from the boundary band."""
        return self._boundary.expand(batch, -1)


def sample_view(rng: np.random.Generator, p_front: float = P_FRONT) -> int:
    """An azimuth index: a near-front view with probability p_front, else any of the 36."""
    if rng.random() < p_front:
        return int(rng.choice(FRONT_VIEWS, p=FRONT_WEIGHTS))
    return int(rng.integers(N_VIEWS))


def clean_sketch(packed_views: np.ndarray, view: int = 0) -> np.ndarray:
    """The unaugmented sketch of one view: outline and interior lines, normalised.

    Args:
        packed_views: (36, 3, 256, 32) uint8 packed maps of a garment.
        view: azimuth index.

    Returns:
        (256, 256) float32, 1 = ink (as ``prepare_sketch`` gives for that drawing).
    """
    outline, interior, _ = unpack_views(np.asarray(packed_views[view]))
    return normalize_sketch(outline | interior)


def training_sketch(packed_views: np.ndarray, rng: np.random.Generator,
                    p_front: float = P_FRONT) -> np.ndarray:
    """One augmented training sketch of a random view of a garment.

    A draw that augmentation or normalisation rejects (a blank or overfull drawing) is drawn
    again from the same generator; after a few rejections the view's clean sketch is used.

    Args:
        packed_views: (36, 3, 256, 32) uint8 packed maps of a garment.
        rng: the draw's only source of randomness.
        p_front: probability of a near-front view.

    Returns:
        (256, 256) float32, 1 = ink.
    """
    view = sample_view(rng, p_front)
    outline, interior, mask = unpack_views(np.asarray(packed_views[view]))
    for _ in range(_AUGMENT_TRIES):
        try:
            return normalize_sketch(augment_sketch(outline, interior, mask, rng))
        except SketchError:
            continue
    return normalize_sketch(outline | interior)


def draw_rng(*key: int) -> np.random.Generator:
    """The numpy generator of one draw, keyed by where it is in the run, e.g. (seed, stage,
    epoch, position), and by nothing else."""
    return np.random.default_rng([int(k) for k in key])


def draw_generator(*key: int) -> torch.Generator:
    """The torch generator of one draw (see ``draw_rng``)."""
    state = np.random.SeedSequence([int(k) for k in key]).generate_state(2)
    return torch.Generator().manual_seed(int(state[0]) << 32 | int(state[1]))


class SketchSamples(torch.utils.data.Dataset):
    """Augmented sketches of garments; an item is keyed by (garment, seed, stage, epoch, pos).

    A key names its draw completely, so a ``DataLoader`` with any number of workers yields the
    same sketches as the main process would.
    """

    def __init__(self, data: GarmentSet, p_front: float = P_FRONT) -> None:
        self.sketches = data.sketches
        self.p_front = p_front

    def __len__(self) -> int:
        return len(self.sketches)

    def __getitem__(self, key: tuple[int, int, int, int, int]) -> tuple[torch.Tensor, int]:
        """(garment, seed, stage, epoch, position) -> ((1, 256, 256) float32 sketch, garment)."""
        garment, seed, stage, epoch, position = key
        image = training_sketch(self.sketches[garment], draw_rng(seed, stage, epoch, position),
                                self.p_front)
        return torch.from_numpy(image)[None], garment
