"""Building a training data set: garments, their UDF samples and their 36 contour sketches.

Layout of a data set folder (all arrays are .npy, memory-mappable)::

    DIR/dataset.json             recipe: seed, sample bands, views, image size, format version
    DIR/split.json               {"train": [ids], "test": [ids]}, stable per garment id
    DIR/garments/<id>/mesh.obj   the normalised garment
    DIR/garments/<id>/meta.json  family, design parameters, topology, timings (written last)
    DIR/garments/<id>/points.npy (120000, 3) float16, bands in the order near, mid, surface,
                                 uniform (counts in dataset.json)
    DIR/garments/<id>/udf.npy    (120000,) float16 exact distances of those points
    DIR/garments/<id>/boundary_points.npy, boundary_udf.npy  the boundary band (16000 points
                                 around the open rims, ``boundary_samples``) and distances
    DIR/garments/<id>/rim_points.npy, rim_udf.npy  the rim band (16000 points past the rims in
                                 the cloth's plane, ``rim_samples``); training reads it as part
                                 of the boundary band
    DIR/garments/<id>/sketches.npy (36, 3, 256, 32) uint8: per view the outline, interior and
                                 mask bitmaps, np.packbits along the last axis

A garment is written into a temporary folder and renamed into place, so an interrupted build
leaves no half-written garment and a restarted one skips what is finished. Garment ``i`` of a
build depends only on (seed, i), so shards of an array job (``--shard i/n`` takes the garments
with index = i mod n) together give exactly the single-machine build.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from sketch2cloth.dataset.samples import SampleSpec, boundary_samples, rim_samples, sample_udf
from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import generate_garment, write_obj
from sketch2cloth.garments.versions import GENERATOR_VERSION, GENERATOR_VERSIONS
from sketch2cloth.geometry.topology import mesh_stats

_TOPS = tuple(name for name, family in FAMILIES.items() if family.kind == "top")

FORMAT_VERSION = 1
#: The families each generator version changed (``GENERATOR_VERSION``'s history is in
#: ``sketch2cloth.garments.versions``); the others' garments are bit-identical to the version
#: before's, so ``upgrade_dataset`` looks only at these. Version 4 (the torso holds the body)
#: can change any family, but only the garments that ran inside their body.
GENERATOR_CHANGES: dict[int, tuple[str, ...]] = {
    2: ("tshirt", "dress", "skirt"),
    3: ("tshirt", "longsleeve", "dress"),
    4: tuple(FAMILIES),
    5: _TOPS,
    6: _TOPS,
    7: ("dress", "skirt"),
}
N_VIEWS = 36
IMAGE_SIZE = 256
#: Fraction of garments held out for testing (by a hash of the garment id).
TEST_FRACTION = 0.1


class DatasetError(ValueError):
    """A data set folder or build request that cannot be used."""


@dataclass(frozen=True)
class Recipe:
    """What a data set folder was built with; a resumed build must match it."""

    seed: int
    samples: dict
    views: int = N_VIEWS
    image_size: int = IMAGE_SIZE
    format_version: int = FORMAT_VERSION
    generator: int = GENERATOR_VERSION


BOUNDARY_FILES = ("boundary_points.npy", "boundary_udf.npy")
"""A garment's boundary band: points (N, 3) float16 and their exact distances (N,) float16."""
RIM_FILES = ("rim_points.npy", "rim_udf.npy")
"""A garment's rim band (``rim_samples``), stored as the boundary band is."""
_EXTRA_BANDS = {"boundary": (boundary_samples, BOUNDARY_FILES), "rim": (rim_samples, RIM_FILES)}
"""The bands stored beside points.npy: how each is drawn, and its files."""


def _extra_bands(spec: SampleSpec) -> tuple[tuple[str, int, float], ...]:
    """(band, count, width) of each band stored beside points.npy, in loading order."""
    return (("boundary", spec.boundary, spec.boundary_width), ("rim", spec.rim, spec.rim_width))


def boundary_rng(gid: str, band: str = "boundary") -> np.random.Generator:
    """A band's own random stream (``band``: "boundary" or "rim"), a function of the garment
    id only: a new build and an older set upgraded by ``add_boundary_band`` get the same
    points."""
    return np.random.default_rng(int.from_bytes(hashlib.sha1(f"{band}/{gid}".encode())
                                                .digest()[:8], "big"))


def garment_id(index: int) -> str:
    """Id of procedural garment ``index``: its index and family, e.g. ``000003_skirt``."""
    return f"{index:06d}_{family_of(index)}"


def family_of(index: int) -> str:
    """Families take turns, so any 8 consecutive garments cover all of them."""
    names = list(FAMILIES)
    return names[index % len(names)]


def garment_seed(seed: int, index: int) -> int:
    """A 32-bit seed for garment ``index`` of a build with ``seed``."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def is_test(gid: str) -> bool:
    """Stable split: the same garment id is always on the same side, whatever the build size."""
    h = int.from_bytes(hashlib.sha1(gid.encode()).digest()[:4], "big")
    return h % 1000 < TEST_FRACTION * 1000


def parse_shard(text: str) -> tuple[int, int]:
    """``"i/n"`` -> (i, n) with 0 <= i < n."""
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise DatasetError(f"--shard must look like i/n (for example 0/4), got {text!r}") from None
    if n < 1 or not 0 <= i < n:
        raise DatasetError(f"--shard {text}: need 0 <= i < n")
    return i, n


# --------------------------------------------------------------------------------------------
# One garment


def render_garment_views(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(36, 3, 256, 32) uint8: packed outline, interior and mask bitmaps of the 36 views."""
    from sketch2cloth.render.camera import training_cameras
    from sketch2cloth.render.contours import render_views

    views = render_views(vertices, faces, training_cameras(N_VIEWS))
    return np.packbits(views, axis=-1)


def unpack_views(packed: np.ndarray) -> np.ndarray:
    """Inverse of the packing in :func:`render_garment_views`: (..., 256, 256) bool."""
    return np.unpackbits(packed, axis=-1).astype(bool)


def stored_sketch(garment_dir: Path, view: int = 0) -> np.ndarray:
    """A stored garment's training sketch of one view (0 = front), (256, 256) uint8 dark on
    white: its outline and interior strokes as ``sketch_image`` draws them."""
    from sketch2cloth.render.contours import ContourMaps, sketch_image

    maps = unpack_views(np.load(Path(garment_dir) / "sketches.npy", mmap_mode="r")[view])
    return sketch_image(ContourMaps(outline=maps[0], interior=maps[1], mask=maps[2]))


def load_stored_mesh(garment_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """A stored garment's mesh.obj: (V, 3) float64 vertices, (F, 3) int64 faces, as written."""
    import trimesh

    mesh = trimesh.load(Path(garment_dir) / "mesh.obj", force="mesh", process=False)
    return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)


def _write_garment(root: Path, gid: str, vertices: np.ndarray, faces: np.ndarray, meta: dict,
                   rng: np.random.Generator, spec: SampleSpec) -> dict:
    timings = {}
    t = time.perf_counter()
    samples = sample_udf(vertices, faces, rng, spec)
    timings["udf_s"] = time.perf_counter() - t
    t = time.perf_counter()
    sketches = render_garment_views(vertices, faces)
    timings["sketches_s"] = time.perf_counter() - t
    t = time.perf_counter()
    final = root / "garments" / gid
    tmp = root / "garments" / f".tmp-{gid}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    write_obj(tmp / "mesh.obj", vertices, faces)
    np.save(tmp / "points.npy", samples.points)
    np.save(tmp / "udf.npy", samples.distances)
    for band, count, width in _extra_bands(spec):
        if count > 0:  # from the stored mesh, as add_boundary_band does for older sets
            error = _boundary_job((str(tmp), gid, count, width, band))
            if error is not None:
                raise DatasetError(f"{band} band of {error}")
    np.save(tmp / "sketches.npy", sketches)
    timings["save_s"] = time.perf_counter() - t
    meta = {**meta, "id": gid, "stats": mesh_stats(vertices, faces).to_json(),
            "timings": {**meta.get("timings", {}), **{k: round(v, 4) for k, v in timings.items()}}}
    (tmp / "meta.json").write_text(json.dumps(meta, indent=2))
    if final.exists():  # a concurrent worker finished it first
        shutil.rmtree(tmp)
    else:
        os.replace(tmp, final)
    return meta


def build_procedural(root: Path, index: int, seed: int, spec: SampleSpec,
                     generator: int = GENERATOR_VERSION) -> dict:
    """Make, sample, render and store procedural garment ``index`` as generator version
    ``generator`` makes it; returns its metadata."""
    t = time.perf_counter()
    garment = generate_garment(family_of(index), garment_seed(seed, index), version=generator)
    meta = garment.metadata()
    meta["source"] = "procedural"
    meta["timings"] = {"garment_s": round(time.perf_counter() - t, 4)}
    rng = np.random.default_rng([seed, index, 1])
    return _write_garment(root, garment_id(index), garment.vertices, garment.faces, meta, rng,
                          spec)


def mesh_garment_id(path: Path) -> str:
    """Id of an ingested mesh file: ``mesh_`` + its sanitised stem."""
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in path.stem)
    return f"mesh_{stem}"


def build_from_mesh(root: Path, path: Path, up: str, seed: int, spec: SampleSpec) -> dict:
    """Load, check, normalise, sample, render and store one real garment mesh."""
    from sketch2cloth.dataset.ingest import load_garment_mesh

    t = time.perf_counter()
    vertices, faces = load_garment_mesh(path, up=up)
    gid = mesh_garment_id(path)
    meta = {"source": str(path), "family": guess_family(path.stem), "up": up,
            "timings": {"load_s": round(time.perf_counter() - t, 4)}}
    index = int.from_bytes(hashlib.sha1(gid.encode()).digest()[:4], "big")
    rng = np.random.default_rng([seed, index, 2])
    return _write_garment(root, gid, vertices, faces, meta, rng, spec)


# Words in file names of the public garment data sets (Multi-Garment: TShirtNoCoat, ShirtNoCoat,
# LongCoat, Pants, ShortPants; DeepFashion3D and GarmentCode: plain names), checked in order.
_FAMILY_WORDS = (
    ("dress", ("dress",)), ("skirt", ("skirt",)), ("shorts", ("shorts", "shortpants")),
    ("tshirt", ("tshirt", "t-shirt", "tee", "shortsleeve")),
    ("tank", ("tank", "vest", "sleeveless")), ("jacket", ("jacket", "coat")),
    ("longsleeve", ("longsleeve", "sweater", "shirt")),
    ("trousers", ("trousers", "pants", "jeans")),
)


def guess_family(name: str) -> str:
    """Family from a file name (``TShirtNoCoat`` -> tshirt), ``unknown`` when nothing matches."""
    low = name.lower().replace(" ", "").replace("nocoat", "")
    for family, words in _FAMILY_WORDS:
        if any(w in low for w in words):
            return family
    return "unknown"


# --------------------------------------------------------------------------------------------
# The whole build


def _worker_init() -> None:
    # One core per worker: libigl would otherwise start a thread per core in every worker.
    os.environ["IGL_NUM_THREADS"] = "1"


def _run_job(job: tuple) -> tuple[str, dict | None, str | None]:
    kind, root, arg, seed, spec_dict, up, generator = job
    spec = SampleSpec(**spec_dict)
    try:
        if kind == "procedural":
            meta = build_procedural(Path(root), arg, seed, spec, generator)
        else:
            meta = build_from_mesh(Path(root), Path(arg), up, seed, spec)
        return meta["id"], meta, None
    except Exception as exc:  # reported and skipped: one bad garment must not end a long build
        name = garment_id(arg) if kind == "procedural" else str(arg)
        return name, None, f"{type(exc).__name__}: {exc}"


def _check_recipe(root: Path, recipe: Recipe) -> None:
    path = root / "dataset.json"
    if path.exists():
        old = json.loads(path.read_text())
        for key, value in asdict(recipe).items():
            before = old.get(key)
            for band in _EXTRA_BANDS:
                if key == "samples" and not (before or {}).get(band):
                    # A set built before the band, or without it: build_dataset adds it at
                    # the end (when this build asks for it).
                    value = {k: v for k, v in value.items() if not k.startswith(band)}
                    before = {k: v for k, v in (before or {}).items() if not k.startswith(band)}
            if key == "generator" and old.get(key, 1) != value:
                hint = (f"pass --generator {old.get(key, 1)} to go on with it, "
                        if old.get(key, 1) in GENERATOR_VERSIONS else "")
                raise DatasetError(
                    f"{root} holds garments of generator version {old.get(key, 1)}; this "
                    f"build makes version {value}, so resuming would mix the two; {hint}"
                    "run `sketch2cloth dataset upgrade` on it, or build into another --out "
                    "folder")
            if key != "generator" and before != value:
                raise DatasetError(
                    f"{root} was built with {key}={old.get(key)!r}, this build asks for "
                    f"{value!r}; use another --out folder or the same settings")
    else:
        root.mkdir(parents=True, exist_ok=True)
        _write_json(path, asdict(recipe))


def finished_ids(root: Path) -> set[str]:
    """Ids of the garments whose folder is complete (meta.json present)."""
    gdir = root / "garments"
    if not gdir.is_dir():
        return set()
    return {p.parent.name for p in gdir.glob("*/meta.json") if not p.parent.name.startswith(".")}


def write_split(root: Path) -> dict[str, list[str]]:
    """(Re)write split.json over every finished garment; returns it."""
    ids = sorted(finished_ids(root))
    split = {"train": [i for i in ids if not is_test(i)], "test": [i for i in ids if is_test(i)]}
    tmp = root / "split.json.tmp"
    tmp.write_text(json.dumps(split, indent=1))
    os.replace(tmp, root / "split.json")
    return split


def list_mesh_files(directory: Path) -> list[Path]:
    """*.obj and *.ply files under ``directory`` (recursively, any letter case), sorted."""
    if not directory.is_dir():
        raise DatasetError(f"--meshes: not a folder: {directory}")
    return sorted(p for p in directory.rglob("*") if p.suffix.lower() in (".obj", ".ply")
                  and p.is_file())


@dataclass
class BuildReport:
    """What a build did."""

    made: int
    skipped: int
    failed: list[tuple[str, str]]
    seconds: float
    split: dict[str, list[str]]


def build_dataset(
    out: str | Path, count: int = 0, seed: int = 0, workers: int = 1,
    shard: tuple[int, int] = (0, 1), meshes: str | Path | None = None, up: str = "y",
    spec: SampleSpec | None = None, progress: bool = True,
    generator: int = GENERATOR_VERSION,
) -> BuildReport:
    """Build (or resume) a data set folder.

    Args:
        out: the data set folder.
        count: procedural garments 0..count-1 (those of this shard).
        seed: the build's seed; garment i depends only on (seed, i).
        workers: processes; 1 runs in this process.
        shard: (i, n): take the garments whose index is i mod n (and every n-th mesh file).
        meshes: a folder of real garment meshes to ingest as well.
        up: the mesh files' up axis ("y" or "z").
        spec: UDF sample band sizes.
        progress: show a tqdm bar.
        generator: the garment generator's version (``GENERATOR_VERSIONS``; an older one
            rebuilds the sets earlier models were trained on).
    """
    root = Path(out)
    spec = spec or SampleSpec()
    if isinstance(generator, bool) or generator not in GENERATOR_VERSIONS:
        raise DatasetError(f"--generator must be one of {', '.join(map(str, GENERATOR_VERSIONS))}"
                           f", got {generator!r}")
    if count < 0:
        raise DatasetError("--count must be >= 0")
    if workers < 1:
        raise DatasetError("--workers must be >= 1")
    if up not in ("y", "z"):
        raise DatasetError("--up must be y or z")
    if count == 0 and meshes is None:
        raise DatasetError("nothing to build: give --count N and/or --meshes DIR")
    i_shard, n_shard = shard
    spec_dict = asdict(spec)
    _check_recipe(root, Recipe(seed=seed, samples=spec_dict, generator=generator))
    done = finished_ids(root)
    jobs: list[tuple] = []
    skipped = 0
    for index in range(i_shard, count, n_shard):
        if garment_id(index) in done:
            skipped += 1
        else:
            jobs.append(("procedural", str(root), index, seed, spec_dict, up, generator))
    if meshes is not None:
        for k, path in enumerate(list_mesh_files(Path(meshes))):
            if k % n_shard != i_shard:
                continue
            if mesh_garment_id(path) in done:
                skipped += 1
            else:
                jobs.append(("mesh", str(root), str(path), seed, spec_dict, up, generator))

    t0 = time.perf_counter()
    made, failed = _run_jobs(jobs, workers, progress)
    add_boundary_band(root, spec, workers=workers, progress=progress)
    split = write_split(root)
    return BuildReport(made, skipped, failed, time.perf_counter() - t0, split)


def _run_jobs(jobs: list[tuple], workers: int, progress: bool
              ) -> tuple[int, list[tuple[str, str]]]:
    """Build ``jobs`` (``_run_job``'s tuples) with a progress bar; (made, [(id, error)])."""
    from tqdm import tqdm

    failed: list[tuple[str, str]] = []
    made = 0
    with (_results(_run_job, jobs, workers) as results,
          tqdm(total=len(jobs), unit="garment", disable=not progress, desc="building",
               dynamic_ncols=True) as bar):
        for gid, _meta, error in results:
            if error is None:
                made += 1
            else:
                failed.append((gid, error))
                bar.write(f"skipped {gid}: {error}")
            bar.update(1)
    return made, failed


@dataclass
class UpgradeReport:
    """What ``upgrade_dataset`` did: the versions, the families it built again, how many."""

    from_version: int
    to_version: int
    families: list[str]
    rebuilt: int
    failed: list[tuple[str, str]]
    seconds: float
    split: dict[str, list[str]]
    kept: int = 0  # garments of those families that this version makes as they were


def _changed_job(job: tuple[int, str, int, int]) -> tuple[int, bool]:
    """For job ``(k, folder, index, seed)``: k, and whether this generator makes stored
    procedural garment ``index`` of build seed ``seed`` (in ``folder``) otherwise than it is
    stored (its mesh.obj, written to 6 decimals); a garment it cannot make, or cannot read,
    counts as changed."""
    k, folder, index, seed = job
    try:
        garment = generate_garment(family_of(index), garment_seed(seed, index))
        vertices, faces = load_stored_mesh(Path(folder))
    except Exception:  # rebuilt, and a failure there is reported with its reason
        return k, True
    return k, not (vertices.shape == garment.vertices.shape
                   and faces.shape == garment.faces.shape
                   and np.array_equal(faces, garment.faces)
                   and float(np.abs(vertices - garment.vertices).max()) <= 1e-6)


def _changed_garments(root: Path, candidates: list[str], seed: int, workers: int,
                      progress: bool) -> list[str]:
    """The ``candidates`` (procedural garment ids) whose mesh this generator changes."""
    from tqdm import tqdm

    jobs = [(k, str(root / "garments" / gid), int(gid.split("_", 1)[0]), seed)
            for k, gid in enumerate(candidates)]
    changed = []
    with (_results(_changed_job, jobs, workers, chunksize=4) as results,
          tqdm(total=len(jobs), unit="garment", disable=not progress, desc="checking",
               dynamic_ncols=True) as bar):
        for k, is_changed in results:
            if is_changed:
                changed.append(candidates[k])
            bar.update(1)
    return sorted(changed)


def upgrade_dataset(root: str | Path, workers: int = 1, progress: bool = True) -> UpgradeReport:
    """Bring a data set built by an older generator to this one's version, in place.

    Only the procedural garments of the families changed since the set's version
    (``GENERATOR_CHANGES``) whose mesh this generator makes otherwise (each is made again and
    compared with the stored one) are built again, from the set's own seed and sample bands;
    ingested meshes, the other families' garments and the unchanged ones are kept as they
    are. The set then reads as built by this version, so
    ``dataset build`` can grow it. Resumable: the garments still to build are recorded in
    dataset.json (``upgrading``) before the first is removed, and running it again finishes
    them.

    Raises:
        DatasetError: not a data set folder, or one made by a newer generator.
    """
    root = Path(root)
    if workers < 1:
        raise DatasetError("--workers must be >= 1")
    path = root / "dataset.json"
    if not path.is_file():
        raise DatasetError(f"{root} is not a data set folder (no dataset.json)")
    recipe = json.loads(path.read_text())
    pending = recipe.get("upgrading")
    version = int(recipe.get("generator", 1))
    if version > GENERATOR_VERSION:
        raise DatasetError(f"{root} was made by generator version {version}; this sketch2cloth "
                           f"makes version {GENERATOR_VERSION} and cannot go back")
    t0 = time.perf_counter()
    for stray in (root / "garments").glob(".stale-*"):  # an upgrade killed while removing
        shutil.rmtree(stray, ignore_errors=True)
    if pending is None:
        families = sorted({f for v in range(version + 1, GENERATOR_VERSION + 1)
                           for f in GENERATOR_CHANGES.get(v, ())})
        candidates = []
        for gid in sorted(finished_ids(root)):
            meta = json.loads((root / "garments" / gid / "meta.json").read_text())
            if meta.get("source") == "procedural" and meta.get("family") in families:
                candidates.append(gid)
        stale = _changed_garments(root, candidates, int(recipe["seed"]), workers, progress)
        pending = {"from": version, "families": families, "ids": stale, "removed": False,
                   "kept": len(candidates) - len(stale)}
        recipe = {**recipe, "generator": GENERATOR_VERSION, "upgrading": pending}
        _write_json(path, recipe)
    if not pending["removed"]:  # every old garment goes before any new one is built
        for gid in pending["ids"]:  # out of sight first (finished_ids skips dot folders)
            folder = root / "garments" / gid
            if folder.exists():
                trash = root / "garments" / f".stale-{gid}"
                os.replace(folder, trash)
                shutil.rmtree(trash)
        pending["removed"] = True
        _write_json(path, recipe)
    done = finished_ids(root)
    samples = {k: v for k, v in recipe["samples"].items() if k in SampleSpec.__dataclass_fields__}
    samples.setdefault("boundary", 0)  # a set from before the band: ``dataset build`` adds it
    samples.setdefault("rim", 0)
    spec = SampleSpec(**samples)
    jobs = [("procedural", str(root), int(gid.split("_", 1)[0]), int(recipe["seed"]),
             asdict(spec), "y", GENERATOR_VERSION) for gid in pending["ids"] if gid not in done]
    made, failed = _run_jobs(jobs, workers, progress)
    # Done, also with failures: a garment this generator cannot make is one a fresh build of
    # this version lacks too (and ``dataset build`` tries again).
    _write_json(path, {k: v for k, v in recipe.items() if k != "upgrading"})
    split = write_split(root)
    return UpgradeReport(int(pending["from"]), GENERATOR_VERSION, list(pending["families"]),
                         made, failed, time.perf_counter() - t0, split,
                         int(pending.get("kept", 0)))


def _write_json(path: Path, data: dict) -> None:
    """Write ``data`` to ``path`` atomically (a killed process leaves the old file)."""
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)


@contextmanager
def _results(fn: Callable, jobs: list, workers: int, chunksize: int = 1) -> Iterator[Iterable]:
    """``fn`` over ``jobs``, results in any order: in a fork pool of ``workers`` processes
    (torn down on leaving, also on an interrupt), or in this process for one worker or job."""
    pool = None
    try:
        if workers > 1 and len(jobs) > 1:
            pool = get_context("fork").Pool(workers, initializer=_worker_init)
            yield pool.imap_unordered(fn, jobs, chunksize=chunksize)
        else:
            yield map(fn, jobs)
    finally:
        if pool is not None:
            pool.terminate()
            pool.join()


def _boundary_job(job: tuple[str, str, int, float, str]) -> str | None:
    """Write the boundary or rim band of garment ``gid`` stored in ``folder``; the error, or
    None."""
    folder, gid, count, width, band = job
    folder_path = Path(folder)
    draw, files = _EXTRA_BANDS[band]
    try:
        vertices, faces = load_stored_mesh(folder_path)
        points, udf = draw(vertices, faces, boundary_rng(gid, band), count, width)
        for name, array in zip(files, (points, udf), strict=True):
            tmp = folder_path / f".{name}.tmp-{os.getpid()}.npy"
            np.save(tmp, array)
            os.replace(tmp, folder_path / name)
    except Exception as exc:  # one bad garment is reported, the others go on
        return f"{gid}: {exc}"
    return None


def add_boundary_band(root: str | Path, spec: SampleSpec | None = None, workers: int = 1,
                      progress: bool = True) -> int:
    """Give every finished garment of a data set its boundary band and its rim band, then
    record the bands in dataset.json; garments that have a band are skipped, so an
    interrupted pass resumes.

    Data sets built before a band existed are upgraded by this (``dataset build`` runs it
    at the end of every build). Returns the number of bands written; 0 and no change for a
    band whose count in ``spec`` is 0.

    Raises:
        DatasetError: a garment's band could not be written (the others are kept).
    """
    from tqdm import tqdm

    root = Path(root)
    spec = spec or SampleSpec()
    written = 0
    for band, count, width in _extra_bands(spec):
        if count == 0:
            continue
        files = _EXTRA_BANDS[band][1]
        todo = [(str(root / "garments" / gid), gid, count, width, band)
                for gid in sorted(finished_ids(root))
                if not all((root / "garments" / gid / name).is_file() for name in files)]
        errors: list[str] = []
        if todo:
            with (_results(_boundary_job, todo, workers, chunksize=8) as results,
                  tqdm(total=len(todo), unit="garment", disable=not progress,
                       desc=f"{band} band", dynamic_ncols=True) as bar):
                for error in results:
                    if error is not None:
                        errors.append(error)
                        bar.write(f"{band} band failed for {error}")
                    bar.update(1)
        if errors:
            raise DatasetError(f"{len(errors)} garments have no {band} band; first: "
                               f"{errors[0]}")
        path = root / "dataset.json"
        recipe = json.loads(path.read_text())
        record = {band: count, f"{band}_width": width}
        if {k: recipe["samples"].get(k) for k in record} != record:
            recipe["samples"].update(record)
            _write_json(path, recipe)
        written += len(todo)
    return written
