"""The garment store: every garment the server made, on disk, safe against crashes.

Layout under the store folder::

    garments/<id>/meta.json          id, creation time, name, current version, the versions'
                                     records
    garments/<id>/v<N>.npz           version N's mesh: vertices (V, 3) float64, faces (F, 3)
                                     int64, latent (L,) float32
    garments/<id>/v<N>-sketch.<ext>  the sketch version N was made from, as uploaded
    garments/<id>/v1-side.<ext>      the side view drawn with the first sketch, if one was
    garments/<id>/v<N>[-r<R>].<obj|glb|ply>
                                     mesh files exported on request (a cache, made once per
                                     revision R of the export; none: revision 1)
    staging/<token>.lock             held (flock) by the writer of staging/<token>/
    staging/<token>/                 a write in progress

Nothing is ever written in place. A new garment is assembled in its own staging folder, every
file fsynced, and renamed into ``garments/`` in one step: a garment is either there complete or
not at all. A change to a garment (its current version, a cached export) is a file written in
staging and renamed over its target, so readers see the old file or the new one, never part of
one. A writer killed half way leaves only its staging folder, whose lock died with it; opening
the store (any process: a restarted server, another worker) removes such leftovers and leaves
the staging folders of live writers alone. Changes to one garment's metadata and its deletion
are serialised across processes by an flock on the garment's folder, so workers on one machine
or on a shared filesystem with working flock (local disks, NFS) can share one store.

Ids are ``secrets.token_urlsafe(16)``: 22 characters, 128 random bits. Every id that reaches
the store is checked against ``ID_PATTERN`` before a path is built from it, and version numbers
and formats are integers and fixed names, so no request can name a path outside the store.
"""

from __future__ import annotations

import errno
import fcntl
import io
import json
import os
import re
import secrets
import shutil
import unicodedata
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

ID_PATTERN = re.compile(r"[A-Za-z0-9_-]{22}")
"""What ``secrets.token_urlsafe(16)`` gives; anything else is not a garment id."""

SKETCH_EXTENSIONS = {"PNG": "png", "JPEG": "jpg", "WEBP": "webp"}
"""Sketch image format (as PIL names it) -> file extension in the store."""

META_FORMAT = "sketch2cloth-garment"
META_FORMAT_VERSION = 1

MAX_NAME_LENGTH = 80
"""The longest name a garment may have, in characters (after its spaces are tidied)."""

_BIDI_CONTROLS = frozenset("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")
"""Characters that reorder the text around them: a name holding one could show (in a list, a
download's file name) as something else than it says."""


class StoreError(Exception):
    """Base class of the store's errors."""


class GarmentNotFoundError(StoreError, LookupError):
    """No garment with this id (or the id is not a valid garment id)."""


class VersionNotFoundError(GarmentNotFoundError):
    """The garment exists but has no such version."""


class StoreValueError(StoreError, ValueError):
    """Arguments the store cannot keep: bad arrays, an unknown sketch format, ..."""


@dataclass(frozen=True)
class VersionRecord:
    """One version of a garment.

    number: 1, 2, ... in order of creation; 1 is the version generated from the first sketch.
    created: ISO 8601 UTC time.
    source: how it was made ("sketch" for version 1).
    sketch: file name of its sketch in the garment's folder, or None.
    info: JSON-able details given by the writer (resolution, mesh stats, timings, ...).
    side: file name of the side view drawn with the sketch, or None (records written before
        side views were kept have none).
    """

    number: int
    created: str
    source: str
    sketch: str | None
    info: dict
    side: str | None = None

    def to_json(self) -> dict:
        out = {"version": self.number, "created": self.created, "source": self.source,
               "sketch": self.sketch, "info": self.info}
        if self.side is not None:
            out["side"] = self.side
        return out

    @classmethod
    def from_json(cls, data: dict) -> VersionRecord:
        return cls(int(data["version"]), data["created"], data["source"], data["sketch"],
                   data["info"], data.get("side"))


def clean_name(raw: object) -> str | None:
    """A garment's name as the store keeps it: the text with its runs of spaces, tabs and line
    breaks made one space and its ends trimmed; None (no name) stays None.

    Raises:
        StoreValueError: not text, empty once trimmed, longer than ``MAX_NAME_LENGTH``, or
            holding control characters.
    """
    if raw is None:
        return None
    if not isinstance(raw, str):
        raise StoreValueError(f"a name must be text, got {type(raw).__name__}")
    name = " ".join(raw.split())
    if not name:
        raise StoreValueError("a name must not be empty (null removes it)")
    if len(name) > MAX_NAME_LENGTH:
        raise StoreValueError(f"a name must be at most {MAX_NAME_LENGTH} characters, got "
                              f"{len(name)}")
    if any(unicodedata.category(c) in ("Cc", "Cs") or c in _BIDI_CONTROLS for c in name):
        raise StoreValueError("a name must not hold control characters")
    return name


@dataclass(frozen=True)
class GarmentRecord:
    """A garment's metadata: its id, creation time, current version and all versions, and
    the name a person gave it (None: none; records written before names were kept have
    none)."""

    id: str
    created: str
    current: int
    versions: tuple[VersionRecord, ...]
    name: str | None = None

    def version(self, number: int | None = None) -> VersionRecord:
        """Version ``number`` (the current one if None); VersionNotFoundError if absent."""
        number = self.current if number is None else number
        for record in self.versions:
            if record.number == number:
                return record
        raise VersionNotFoundError(f"garment {self.id} has no version {number}")

    def to_json(self) -> dict:
        out = {"format": META_FORMAT, "format_version": META_FORMAT_VERSION, "id": self.id,
               "created": self.created, "current_version": self.current,
               "versions": [v.to_json() for v in self.versions]}
        if self.name is not None:
            out["name"] = self.name
        return out

    @classmethod
    def from_json(cls, data: dict) -> GarmentRecord:
        if data.get("format") != META_FORMAT or data.get("format_version") != META_FORMAT_VERSION:
            raise StoreError(f"unknown garment metadata format {data.get('format')!r} "
                             f"{data.get('format_version')!r}")
        return cls(data["id"], data["created"], int(data["current_version"]),
                   tuple(VersionRecord.from_json(v) for v in data["versions"]),
                   data.get("name"))


@dataclass(frozen=True)
class StoredMesh:
    """A version's mesh: vertices (V, 3) float64, faces (F, 3) int64, latent (L,) float32."""

    vertices: np.ndarray
    faces: np.ndarray
    latent: np.ndarray


def new_id() -> str:
    """A fresh random garment id (22 URL-safe characters, 128 bits)."""
    return secrets.token_urlsafe(16)


def is_valid_id(garment_id: object) -> bool:
    """Whether ``garment_id`` has the form of a garment id (it may still not exist)."""
    return isinstance(garment_id, str) and ID_PATTERN.fullmatch(garment_id) is not None


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def _fsync_dir(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY | os.O_DIRECTORY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_durable(path: Path, data: bytes) -> None:
    """Write ``data`` to a new file and fsync it (the caller renames it into place)."""
    with open(path, "xb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def _mesh_bytes(vertices: np.ndarray, faces: np.ndarray, latent: np.ndarray) -> bytes:
    """The .npz bytes of a mesh, after checking the arrays' shapes and values."""
    v = np.asarray(vertices)
    f = np.asarray(faces)
    z = np.asarray(latent)
    if v.ndim != 2 or v.shape[1] != 3 or not np.issubdtype(v.dtype, np.floating):
        raise StoreValueError(f"vertices must be a (V, 3) float array, got {v.shape} {v.dtype}")
    if not np.isfinite(v).all():
        raise StoreValueError("vertices must be finite")
    if f.ndim != 2 or f.shape[1] != 3 or not np.issubdtype(f.dtype, np.integer):
        raise StoreValueError(f"faces must be an (F, 3) int array, got {f.shape} {f.dtype}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise StoreValueError(f"faces index vertices outside [0, {len(v)})")
    if z.ndim != 1 or not np.issubdtype(z.dtype, np.floating):
        raise StoreValueError(f"latent must be an (L,) float array, got {z.shape} {z.dtype}")
    buffer = io.BytesIO()
    np.savez(buffer, vertices=v.astype(np.float64), faces=f.astype(np.int64),
             latent=z.astype(np.float32))
    return buffer.getvalue()


class GarmentStore:
    """Garments on disk under ``root`` (see the module docstring for the layout and guarantees).

    Opening a store creates its folders and removes what dead writers left (``recover``).
    Instances are cheap, hold no state beyond the path, and are safe to use from many threads
    and processes at once.
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root).expanduser().resolve()
        self.garments = self.root / "garments"
        self.staging = self.root / "staging"
        self.garments.mkdir(parents=True, exist_ok=True)
        self.staging.mkdir(parents=True, exist_ok=True)
        self.recover()

    # ------------------------------------------------------------------ paths and locks

    def _folder(self, garment_id: str) -> Path:
        """The garment's folder (which may not exist); GarmentNotFoundError for a bad id."""
        if not is_valid_id(garment_id):
            raise GarmentNotFoundError(f"no garment {garment_id!r}")
        return self.garments / garment_id

    @contextmanager
    def _stage(self) -> Iterator[Path]:
        """A fresh private folder for a write, locked for as long as the write runs."""
        token = secrets.token_hex(12)
        lock = self.staging / f"{token}.lock"
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_RDWR, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            folder = self.staging / token
            folder.mkdir()
            try:
                yield folder
            finally:
                shutil.rmtree(folder, ignore_errors=True)
                lock.unlink(missing_ok=True)
        finally:
            os.close(fd)

    @contextmanager
    def _locked(self, garment_id: str) -> Iterator[Path]:
        """Hold the garment's folder lock; GarmentNotFoundError if it does not exist (any more)."""
        folder = self._folder(garment_id)
        try:
            fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
        except FileNotFoundError:
            raise GarmentNotFoundError(f"no garment {garment_id!r}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            # Deleted (renamed away) while we waited for the lock?
            try:
                same = os.stat(folder).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:
                raise GarmentNotFoundError(f"no garment {garment_id!r}")
            yield folder
        finally:
            os.close(fd)

    def recover(self) -> int:
        """Remove the staging folders of writers that died; returns how many were removed.

        A writer holds the flock on its ``<token>.lock`` for as long as it writes, and the lock
        dies with its process, so a lock that can be taken belongs to a dead writer. A staging
        folder without a lock file is one whose lock was already swept.
        """
        removed = 0
        for lock in self.staging.glob("*.lock"):
            try:
                fd = os.open(lock, os.O_RDWR)
            except FileNotFoundError:
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                continue
            try:
                shutil.rmtree(self.staging / lock.stem, ignore_errors=True)
                lock.unlink(missing_ok=True)
                removed += 1
            finally:
                os.close(fd)
        for entry in self.staging.iterdir():
            if entry.is_dir() and not entry.with_name(f"{entry.name}.lock").exists():
                shutil.rmtree(entry, ignore_errors=True)
                removed += 1
        return removed

    # ------------------------------------------------------------------ writing

    def create(self, vertices: np.ndarray, faces: np.ndarray, latent: np.ndarray, *,
               sketch: bytes | None = None, sketch_format: str | None = None,
               source: str = "sketch", info: dict | None = None,
               side: bytes | None = None, side_format: str | None = None,
               name: str | None = None) -> GarmentRecord:
        """Store a new garment whose version 1 is this mesh; returns its record once durable.

        Args:
            vertices: (V, 3) float array; faces: (F, 3) int array; latent: (L,) float array.
            sketch: the encoded image it was made from, kept as uploaded.
            sketch_format: the sketch's format, "PNG", "JPEG" or "WEBP" (needed with sketch).
            source: how version 1 was made.
            info: JSON-able details kept with version 1.
            side, side_format: the side view drawn with the sketch, as uploaded, and its format.
            name: what the person calls it (``clean_name`` tidies it), or None.

        Raises:
            StoreValueError: bad arrays, a sketch without a known format, info not JSON-able,
                a name ``clean_name`` refuses.
        """
        name = clean_name(name)
        mesh = _mesh_bytes(vertices, faces, latent)
        files = {}
        for kind, data, fmt in (("sketch", sketch, sketch_format), ("side", side, side_format)):
            if data is not None:
                if fmt not in SKETCH_EXTENSIONS:
                    raise StoreValueError(f"{kind}_format must be one of "
                                          f"{sorted(SKETCH_EXTENSIONS)}, got {fmt!r}")
                files[kind] = (f"v1-{kind}.{SKETCH_EXTENSIONS[fmt]}", bytes(data))
        sketch_name, side_name = (files[k][0] if k in files else None for k in ("sketch", "side"))
        garment_id = new_id()
        created = _now()
        record = GarmentRecord(garment_id, created, 1,
                               (VersionRecord(1, created, source, sketch_name, dict(info or {}),
                                              side_name),), name)
        try:
            meta = json.dumps(record.to_json(), allow_nan=False).encode()
        except (TypeError, ValueError) as error:
            raise StoreValueError(f"version info must be JSON-able: {error}") from error
        with self._stage() as stage:
            folder = stage / garment_id
            folder.mkdir()
            _write_durable(folder / "v1.npz", mesh)
            for name, data in files.values():
                _write_durable(folder / name, data)
            _write_durable(folder / "meta.json", meta)
            _fsync_dir(folder)
            os.rename(folder, self.garments / garment_id)
            _fsync_dir(self.garments)
        return record

    def _replace_file(self, folder: Path, name: str, data: bytes) -> None:
        """Atomically put ``data`` at ``folder / name`` (written in staging, then renamed)."""
        with self._stage() as stage:
            tmp = stage / name
            _write_durable(tmp, data)
            os.replace(tmp, folder / name)
            _fsync_dir(folder)

    def add_version(self, garment_id: str, vertices: np.ndarray, faces: np.ndarray,
                    latent: np.ndarray, *, source: str, sketch: bytes | None = None,
                    sketch_format: str | None = None, info: dict | None = None
                    ) -> GarmentRecord:
        """Append a version (an edit) and make it the current one; returns the new record.

        The mesh and sketch files are written first under names no record points to yet, then
        the metadata is replaced atomically: a crash before that leaves the garment as it was,
        with at most the complete but unreferenced files of the version it was adding, which
        the garment's next edit removes.

        Args:
            garment_id: the garment.
            vertices, faces, latent: the new version's mesh and code.
            source: how it was made (e.g. "edit").
            sketch, sketch_format: the sketch it was made from, as uploaded, and its format.
            info: JSON-able details kept with the version.

        Raises:
            GarmentNotFoundError: no such garment. StoreValueError: bad arrays or info.
        """
        mesh = _mesh_bytes(vertices, faces, latent)
        if sketch is not None and sketch_format not in SKETCH_EXTENSIONS:
            raise StoreValueError(f"sketch_format must be one of {sorted(SKETCH_EXTENSIONS)}, "
                                  f"got {sketch_format!r}")
        with self._locked(garment_id) as folder:
            record = self.get(garment_id)
            number = max(v.number for v in record.versions) + 1
            for orphan in folder.glob(f"v{number}[.-]*"):  # left by a writer that died
                orphan.unlink(missing_ok=True)
            sketch_name = (None if sketch is None
                           else f"v{number}-sketch.{SKETCH_EXTENSIONS[sketch_format]}")
            version = VersionRecord(number, _now(), source, sketch_name, dict(info or {}))
            updated = replace(record, current=number, versions=record.versions + (version,))
            try:
                meta = json.dumps(updated.to_json(), allow_nan=False).encode()
            except (TypeError, ValueError) as error:
                raise StoreValueError(f"version info must be JSON-able: {error}") from error
            self._replace_file(folder, f"v{number}.npz", mesh)
            if sketch_name is not None:
                self._replace_file(folder, sketch_name, bytes(sketch))
            self._replace_file(folder, "meta.json", meta)
        return updated

    def set_current(self, garment_id: str, number: int) -> GarmentRecord:
        """Make version ``number`` the current one; returns the updated record."""
        with self._locked(garment_id) as folder:
            record = self.get(garment_id)
            record.version(number)
            updated = replace(record, current=number)
            self._replace_file(folder, "meta.json", json.dumps(updated.to_json()).encode())
        return updated

    def rename(self, garment_id: str, name: str | None) -> GarmentRecord:
        """Give the garment a name (``clean_name`` tidies it; None removes it); returns the
        updated record.

        Raises:
            GarmentNotFoundError: no such garment. StoreValueError: a name ``clean_name``
                refuses (the garment keeps its name).
        """
        name = clean_name(name)
        with self._locked(garment_id) as folder:
            updated = replace(self.get(garment_id), name=name)
            self._replace_file(folder, "meta.json", json.dumps(updated.to_json()).encode())
        return updated

    def delete(self, garment_id: str) -> None:
        """Remove a garment; GarmentNotFoundError if there is none."""
        with self._locked(garment_id) as folder, self._stage() as stage:
            os.rename(folder, stage / "deleted")
            _fsync_dir(self.garments)

    # ------------------------------------------------------------------ reading

    def get(self, garment_id: str) -> GarmentRecord:
        """The garment's record; GarmentNotFoundError if there is none."""
        folder = self._folder(garment_id)
        try:
            data = (folder / "meta.json").read_bytes()
        except (FileNotFoundError, NotADirectoryError):
            raise GarmentNotFoundError(f"no garment {garment_id!r}") from None
        return GarmentRecord.from_json(json.loads(data))

    def records(self) -> list[GarmentRecord]:
        """Every garment's record, oldest first (one deleted while they are read is left out).
        For the store's owner (``sketch2cloth store list``): the REST API lists none, since a
        garment's id is what gives access to it."""
        records = []
        for folder in self.garments.iterdir():
            try:
                records.append(self.get(folder.name))
            except GarmentNotFoundError:
                continue
        return sorted(records, key=lambda record: (record.created, record.id))

    def mesh(self, garment_id: str, number: int | None = None) -> tuple[VersionRecord, StoredMesh]:
        """A version's record and mesh (the current version if ``number`` is None)."""
        version = self.get(garment_id).version(number)
        path = self._folder(garment_id) / f"v{version.number}.npz"
        try:
            with np.load(path, allow_pickle=False) as data:
                mesh = StoredMesh(data["vertices"], data["faces"], data["latent"])
        except FileNotFoundError:  # deleted between reading the record and the mesh
            raise GarmentNotFoundError(f"no garment {garment_id!r}") from None
        return version, mesh

    def mesh_file(self, garment_id: str, file_format: str, number: int | None,
                  export: Callable[[np.ndarray, np.ndarray, str], bytes], revision: int = 1
                  ) -> tuple[VersionRecord, bytes]:
        """A version's mesh file in ``file_format``, exported once and then kept.

        Args:
            garment_id: the garment.
            file_format: "obj", "glb" or "ply".
            number: the version (the current one if None).
            export: ``export(vertices, faces, file_format) -> bytes`` for the first request.
            revision: what ``export`` writes (raised when its files change): files kept
                from another revision are not served, the version is exported again.
        """
        if file_format not in ("obj", "glb", "ply"):
            raise StoreValueError(f"unknown mesh format {file_format!r}")
        if isinstance(revision, bool) or not isinstance(revision, int) or revision < 1:
            raise StoreValueError(f"revision must be a positive integer, got {revision!r}")
        version, mesh = self.mesh(garment_id, number)
        folder = self._folder(garment_id)
        suffix = "" if revision == 1 else f"-r{revision}"
        name = f"v{version.number}{suffix}.{file_format}"
        try:
            return version, (folder / name).read_bytes()
        except FileNotFoundError:
            pass
        data = export(mesh.vertices, mesh.faces, file_format)
        try:
            self._replace_file(folder, name, data)
        except OSError as error:  # the garment was deleted meanwhile: serve what we made
            if error.errno not in (errno.ENOENT, errno.ENOTDIR):
                raise
        return version, data

    def sketch(self, garment_id: str, number: int | None = None) -> bytes | None:
        """The sketch a version was made from, as uploaded (None if it has none)."""
        return self._image(garment_id, self.get(garment_id).version(number).sketch)

    def side(self, garment_id: str, number: int | None = None) -> bytes | None:
        """The side view drawn with a version's sketch, as uploaded (None if it has none)."""
        return self._image(garment_id, self.get(garment_id).version(number).side)

    def _image(self, garment_id: str, name: str | None) -> bytes | None:
        if name is None:
            return None
        try:
            return (self._folder(garment_id) / name).read_bytes()
        except FileNotFoundError:
            raise GarmentNotFoundError(f"no garment {garment_id!r}") from None
