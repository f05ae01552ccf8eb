"""The garment store: round trips, ids that cannot escape it, crash safety, concurrency."""

from __future__ import annotations

import fcntl
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from sketch2cloth.server.store import (
    ID_PATTERN,
    MAX_NAME_LENGTH,
    GarmentNotFoundError,
    GarmentStore,
    StoreValueError,
    VersionNotFoundError,
    clean_name,
    is_valid_id,
    new_id,
)

STORE_MODULE = (Path(__file__).resolve().parents[1] / "backend" / "sketch2cloth" / "server"
                / "store.py")


def _mesh(n: int = 4):
    """A small strip of 2 * (n - 1) triangles: vertices (2n, 3) float64, faces int64."""
    x = np.linspace(-0.5, 0.5, n)
    vertices = np.concatenate([np.stack([x, np.zeros(n), np.zeros(n)], 1),
                               np.stack([x, np.ones(n), np.zeros(n)], 1)])
    faces = np.array([[i, i + 1, n + i] for i in range(n - 1)]
                     + [[i + 1, n + i + 1, n + i] for i in range(n - 1)], dtype=np.int64)
    return vertices, faces, np.arange(8, dtype=np.float32)


def _files(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file())


@pytest.fixture
def store(tmp_path):
    return GarmentStore(tmp_path / "store")


def test_ids_are_random_and_only_well_formed_ids_are_looked_up(store):
    ids = {new_id() for _ in range(1000)}
    assert len(ids) == 1000 and all(ID_PATTERN.fullmatch(i) for i in ids)
    for bad in ["", "..", "../../etc/passwd", "a" * 21, "a" * 23, "a" * 21 + "/",
                "a" * 21 + ".", "/" + "a" * 21, "garments", "é" * 22, "a" * 21 + "\n", None, 5]:
        assert not is_valid_id(bad)
        with pytest.raises(GarmentNotFoundError):
            store.get(bad)
        with pytest.raises(GarmentNotFoundError):
            store.delete(bad)
    with pytest.raises(GarmentNotFoundError):  # well formed, but there is no such garment
        store.get(new_id())


def test_a_garment_round_trips_and_survives_reopening(store):
    v, f, z = _mesh()
    record = store.create(v, f, z, sketch=b"\x89PNG fake bytes", sketch_format="PNG",
                          info={"resolution": 64, "stats": {"faces": len(f)}})
    assert is_valid_id(record.id) and record.current == 1
    reopened = GarmentStore(store.root)
    assert reopened.get(record.id) == record
    version, mesh = reopened.mesh(record.id)
    assert version.number == 1 and version.source == "sketch"
    assert version.info == {"resolution": 64, "stats": {"faces": len(f)}}
    np.testing.assert_array_equal(mesh.vertices, v)
    np.testing.assert_array_equal(mesh.faces, f)
    np.testing.assert_array_equal(mesh.latent, z)
    assert (mesh.vertices.dtype, mesh.faces.dtype, mesh.latent.dtype) == (
        np.float64, np.int64, np.float32)
    assert reopened.sketch(record.id) == b"\x89PNG fake bytes"
    assert _files(store.root) == sorted(f"garments/{record.id}/{n}"
                                        for n in ("meta.json", "v1.npz", "v1-sketch.png"))


def test_a_side_view_is_kept_beside_the_sketch_and_old_records_have_none(store):
    record = store.create(*_mesh(), sketch=b"\x89PNG front", sketch_format="PNG",
                          side=b"\xff\xd8 side", side_format="JPEG")
    reopened = GarmentStore(store.root)
    assert reopened.get(record.id).version(1).side == "v1-side.jpg"
    assert reopened.side(record.id) == b"\xff\xd8 side"
    assert reopened.sketch(record.id) == b"\x89PNG front"
    plain = store.create(*_mesh(), sketch=b"\x89PNG front", sketch_format="PNG")
    assert store.side(plain.id) is None
    meta = store.root / "garments" / plain.id / "meta.json"
    assert "side" not in json.loads(meta.read_text())["versions"][0]  # as records always were
    with pytest.raises(StoreValueError, match="side_format"):
        store.create(*_mesh(), side=b"GIF89a", side_format="GIF")
    assert len(list((store.root / "garments").iterdir())) == 2  # nothing of the refused one


def test_a_name_is_kept_through_edits_resets_and_reopening_and_can_change(store):
    record = store.create(*_mesh(), name="  Summer\tdress \n ")
    assert record.name == "Summer dress"  # as clean_name tidies it
    store.add_version(record.id, *_mesh(6), source="edit")
    assert store.set_current(record.id, 1).name == "Summer dress"
    assert GarmentStore(store.root).get(record.id).name == "Summer dress"
    renamed = store.rename(record.id, "Robe d'été · 夏")
    assert renamed.name == "Robe d'été · 夏" and renamed.current == 1
    assert len(renamed.versions) == 2 and GarmentStore(store.root).get(record.id) == renamed
    with pytest.raises(StoreValueError, match="empty"):
        store.rename(record.id, "   ")
    assert store.get(record.id).name == "Robe d'été · 夏"  # a refused name changes nothing
    assert store.rename(record.id, None).name is None
    meta = json.loads((store.root / "garments" / record.id / "meta.json").read_text())
    assert "name" not in meta  # an unnamed garment's record is as records always were
    with pytest.raises(GarmentNotFoundError):
        store.rename(new_id(), "x")
    with pytest.raises(StoreValueError, match="text"):
        store.create(*_mesh(), name=5)
    assert len(list((store.root / "garments").iterdir())) == 1  # nothing of the refused one


@pytest.mark.parametrize("raw, message", [
    (7, "text"), (["a"], "text"), ("", "empty"), (" \t\n", "empty"),
    ("x" * (MAX_NAME_LENGTH + 1), "at most"), ("a\x00b", "control"), ("a\x1bb", "control"),
    ("evil\u202egpj.exe", "control"), ("\ud800", "control"),
])
def test_names_the_store_refuses(raw, message):
    with pytest.raises(StoreValueError, match=message):
        clean_name(raw)


def test_names_the_store_keeps():
    assert clean_name(None) is None
    assert clean_name("x" * MAX_NAME_LENGTH) == "x" * MAX_NAME_LENGTH
    assert clean_name("  a " + " " * 200 + "b  ") == "a b"  # tidied before it is measured
    assert clean_name("👩\u200d🎨 coat") == "👩\u200d🎨 coat"  # an emoji's joiner is no control


def test_versions_and_reset(store):
    record = store.create(*_mesh())
    assert store.sketch(record.id) is None
    assert store.set_current(record.id, 1).current == 1
    with pytest.raises(VersionNotFoundError):
        store.set_current(record.id, 2)
    with pytest.raises(VersionNotFoundError):
        store.mesh(record.id, 2)
    assert GarmentStore(store.root).get(record.id).current == 1


def test_edits_add_versions_and_reset_keeps_the_history(store):
    record = store.create(*_mesh(), sketch=b"\x89PNG one", sketch_format="PNG")
    v, f, z = _mesh(6)
    edited = store.add_version(record.id, v, f, z + 1, source="edit", sketch=b"\x89PNG two",
                               sketch_format="PNG", info={"parent": 1})
    assert edited.current == 2 and [x.source for x in edited.versions] == ["sketch", "edit"]
    again = store.add_version(record.id, v, f, z + 2, source="edit")
    assert again.current == 3 and again.version(3).sketch is None
    _, mesh = store.mesh(record.id)
    np.testing.assert_array_equal(mesh.latent, z + 2)
    assert store.sketch(record.id, 2) == b"\x89PNG two"
    assert store.get(record.id).version(2).info == {"parent": 1}
    reset = store.set_current(record.id, 1)
    assert reset.current == 1 and len(GarmentStore(store.root).get(record.id).versions) == 3
    _, first = store.mesh(record.id)
    assert len(first.faces) == len(_mesh()[1])
    with pytest.raises(GarmentNotFoundError):
        store.add_version("A" * 22, v, f, z, source="edit")
    with pytest.raises(StoreValueError):
        store.add_version(record.id, v, f, z, source="edit", info={"x": float("nan")})
    with pytest.raises(StoreValueError):
        store.add_version(record.id, v[:, :2], f, z, source="edit")
    assert store.get(record.id).current == 1 and len(store.get(record.id).versions) == 3


def test_an_edit_killed_before_its_commit_leaves_the_garment_as_it_was(store):
    record = store.create(*_mesh())
    folder = store.garments / record.id
    (folder / "v2.npz").write_bytes(b"half of a killed edit")  # unreferenced: no record
    (folder / "v2-sketch.png").write_bytes(b"x")
    assert store.get(record.id).current == 1
    store.add_version(record.id, *_mesh(5), source="edit")
    assert sorted(p.name for p in folder.iterdir()) == ["meta.json", "v1.npz", "v2.npz"]
    _, mesh = store.mesh(record.id, 2)
    assert len(mesh.faces) == len(_mesh(5)[1])


def test_mesh_files_are_exported_once_and_kept(store):
    record = store.create(*_mesh())
    calls = []

    def export(vertices, faces, fmt):
        calls.append(fmt)
        return f"{fmt}:{len(faces)}".encode()

    for _ in range(3):
        version, data = store.mesh_file(record.id, "ply", None, export)
        assert version.number == 1 and data == b"ply:6"
    assert calls == ["ply"]
    assert (store.garments / record.id / "v1.ply").read_bytes() == b"ply:6"
    with pytest.raises(StoreValueError):
        store.mesh_file(record.id, "../meta.json", None, export)
    # A new revision of the export is made again, once, beside the old file.
    for _ in range(2):
        assert store.mesh_file(record.id, "ply", None, export, revision=2)[1] == b"ply:6"
    assert calls == ["ply", "ply"]
    assert (store.garments / record.id / "v1-r2.ply").read_bytes() == b"ply:6"
    with pytest.raises(StoreValueError, match="revision"):
        store.mesh_file(record.id, "ply", None, export, revision=0)
    with pytest.raises(VersionNotFoundError):
        store.mesh_file(record.id, "obj", 3, export)


def test_delete_removes_everything(store):
    record = store.create(*_mesh(), sketch=b"RIFF....WEBP", sketch_format="WEBP")
    store.delete(record.id)
    with pytest.raises(GarmentNotFoundError):
        store.get(record.id)
    with pytest.raises(GarmentNotFoundError):
        store.mesh(record.id)
    with pytest.raises(GarmentNotFoundError):
        store.delete(record.id)
    assert _files(store.root) == [] and list(store.staging.iterdir()) == []


@pytest.mark.parametrize("change, message", [
    (lambda v, f, z: (np.where(v == v.max(), np.nan, v), f, z), "finite"),
    (lambda v, f, z: (v, f + 100, z), "outside"),
    (lambda v, f, z: (v[:, :2], f, z), r"\(V, 3\)"),
    (lambda v, f, z: (v, f.astype(np.float64), z), r"\(F, 3\) int"),
    (lambda v, f, z: (v, f, z[None]), r"\(L,\)"),
])
def test_bad_arrays_are_refused_and_nothing_is_written(store, change, message):
    with pytest.raises(StoreValueError, match=message):
        store.create(*change(*_mesh()))
    assert _files(store.root) == []


def test_bad_sketch_format_or_info_is_refused(store):
    with pytest.raises(StoreValueError, match="sketch_format"):
        store.create(*_mesh(), sketch=b"GIF89a", sketch_format="GIF")
    with pytest.raises(StoreValueError, match="JSON"):
        store.create(*_mesh(), info={"bad": object()})
    with pytest.raises(StoreValueError, match="JSON"):
        store.create(*_mesh(), info={"bad": float("nan")})
    assert _files(store.root) == []


def test_a_failure_at_the_commit_leaves_no_trace(store, monkeypatch):
    def fail(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "rename", fail)
    with pytest.raises(OSError, match="No space"):
        store.create(*_mesh())
    assert _files(store.root) == [] and list(store.staging.iterdir()) == []


def test_leftovers_of_dead_writers_are_removed_and_live_writes_are_left_alone(store):
    # A dead writer: its staging folder with a half-written file and an unlocked lock file.
    dead = store.staging / "deadbeef"
    (dead / "x").mkdir(parents=True)
    (dead / "x" / "v1.npz").write_bytes(b"half")
    (store.staging / "deadbeef.lock").touch()
    # A folder whose lock was swept already.
    (store.staging / "orphan").mkdir()
    # A live writer: it holds the lock on its own open file description.
    live = store.staging / "cafe"
    live.mkdir()
    fd = os.open(store.staging / "cafe.lock", os.O_CREAT | os.O_RDWR)
    fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        assert store.recover() == 2
        assert sorted(p.name for p in store.staging.iterdir()) == ["cafe", "cafe.lock"]
    finally:
        os.close(fd)
    assert GarmentStore(store.root).recover() == 0  # opening swept the now dead one
    assert list(store.staging.iterdir()) == []


def test_a_writer_killed_before_its_commit_leaves_nothing_after_a_restart(store):
    """A real process is SIGKILLed while its garment is written but not yet renamed in."""
    script = textwrap.dedent(f"""
        import importlib.util, os, sys, time
        import numpy as np
        # store.py needs only numpy; importing the package would load torch (seconds).
        spec = importlib.util.spec_from_file_location("store", {str(STORE_MODULE)!r})
        module = sys.modules["store"] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        store = module.GarmentStore({str(store.root)!r})
        def stall(src, dst):
            print("writing", flush=True)
            time.sleep(60)
        os.rename = stall
        v = np.zeros((3, 3)); v[1, 0] = v[2, 1] = 1
        store.create(v, np.array([[0, 1, 2]]), np.zeros(4, np.float32), sketch=b"png",
                     sketch_format="PNG")
    """)
    kept = store.create(*_mesh())
    child = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "writing"
        assert any(p.is_dir() for p in store.staging.iterdir())
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait(10)
    restarted = GarmentStore(store.root)
    assert list(restarted.staging.iterdir()) == []
    assert sorted(p.name for p in restarted.garments.iterdir()) == [kept.id]
    assert restarted.get(kept.id) == kept


def test_concurrent_writers_and_deleters(store):
    v, f, z = _mesh()
    made: list[str] = []
    errors: list[BaseException] = []

    def create(k: int) -> None:
        try:
            for _ in range(5):
                made.append(store.create(v, f, z, info={"k": k}).id)
        except BaseException as error:  # surfaced by the assertion below
            errors.append(error)

    threads = [threading.Thread(target=create, args=(k,)) for k in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors and len(set(made)) == 30
    assert sorted(p.name for p in store.garments.iterdir()) == sorted(made)

    # Six threads delete the same garment at once: exactly one succeeds.
    target, outcomes = made[0], []
    barrier = threading.Barrier(6)

    def delete() -> None:
        barrier.wait()
        try:
            store.delete(target)
            outcomes.append("deleted")
        except GarmentNotFoundError:
            outcomes.append("not found")

    threads = [threading.Thread(target=delete) for _ in range(6)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(outcomes) == ["deleted"] + ["not found"] * 5
    assert len(list(store.garments.iterdir())) == 29 and list(store.staging.iterdir()) == []


def test_metadata_is_replaced_never_rewritten_in_place(store):
    """A reader polling meta.json while it is replaced always sees a whole document."""
    record = store.create(*_mesh())
    path = store.garments / record.id / "meta.json"
    seen, stop = [], threading.Event()

    def read() -> None:
        while not stop.is_set():
            seen.append(json.loads(path.read_bytes())["current_version"])

    reader = threading.Thread(target=read)
    reader.start()
    deadline = time.monotonic() + 0.5
    while time.monotonic() < deadline:
        store.set_current(record.id, 1)
    stop.set()
    reader.join()
    assert seen and set(seen) == {1}


def test_the_store_s_owner_lists_its_garments_and_exports_one(store, tmp_path, capsys):
    """``sketch2cloth store list`` prints every garment oldest first (the API lists none);
    ``store export`` writes a version's mesh in the format its file's suffix names; a folder
    that is no store, a garment or version it lacks and an unknown format are errors (2)."""
    import trimesh

    from sketch2cloth.cli import main

    first = store.create(*_mesh(), name="Summer tee")
    second = store.create(*_mesh(6))
    store.add_version(second.id, *_mesh(5), source="edit")
    gone = store.create(*_mesh())
    store.delete(gone.id)
    assert [r.id for r in store.records()] == [first.id, second.id]

    assert main(["store", "list", "--store", str(store.root)]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert rows == [
        {"id": first.id, "name": "Summer tee", "created": first.created, "versions": 1,
         "current_version": 1},
        {"id": second.id, "name": None, "created": second.created, "versions": 2,
         "current_version": 2}]

    out = tmp_path / "out" / "second.glb"
    assert main(["store", "export", second.id, "-o", str(out), "--version", "1",
                 "--store", str(store.root)]) == 0
    assert json.loads(capsys.readouterr().out)["version"] == 1
    mesh = trimesh.load(out, force="mesh", process=False)
    assert len(mesh.faces) == len(_mesh(6)[1])
    assert main(["store", "export", second.id, "-o", str(tmp_path / "now.obj"),
                 "--store", str(store.root)]) == 0
    now = trimesh.load(tmp_path / "now.obj", force="mesh", process=False)
    assert len(now.faces) == len(_mesh(5)[1])  # the current version

    for argv, message in [
        (["store", "list", "--store", str(tmp_path / "none")], "no garment store"),
        (["store", "export", gone.id, "-o", str(tmp_path / "g.obj")], "no garment"),
        (["store", "export", first.id, "-o", str(tmp_path / "g.obj"), "--version", "3"],
         "no version 3"),
        (["store", "export", first.id, "-o", str(tmp_path / "g.stl")], "must end in"),
    ]:
        if "--store" not in argv:
            argv += ["--store", str(store.root)]
        assert main(argv) == 2, argv
        assert message in capsys.readouterr().err
    meta = store.garments / first.id / "meta.json"
    meta.write_text(meta.read_text().replace('"format_version": 1', '"format_version": 9'))
    assert main(["store", "list", "--store", str(store.root)]) == 2  # said, not a traceback
    assert "unknown garment metadata format" in capsys.readouterr().err
