"""Tests of garment-space normalisation and of real-mesh ingestion."""

from pathlib import Path

import numpy as np
import pytest
import trimesh

from sketch2cloth.dataset import ingest
from sketch2cloth.dataset.ingest import (
    Z_UP_TO_Y_UP,
    MeshRejected,
    clean_faces,
    load_garment_mesh,
    scan_meshes,
)
from sketch2cloth.geometry.normalize import normalize
from sketch2cloth.geometry.topology import InvalidMeshError, mesh_stats

REAL_DEV = Path(__file__).resolve().parents[2] / "shared" / "data" / "real-dev"
REAL_FILES = sorted(REAL_DEV.glob("*.obj")) if REAL_DEV.is_dir() else []
# Openings of each garment kind (conventions.md): tops and dresses 4, trousers 3, skirts 2.
LOOPS_BY_KIND = {"tee": 4, "t-shirt": 4, "dress": 4, "pants": 3, "skirt": 2}


def tube(around: int = 24, rings: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """An open, slightly elliptic tube along y (y-up, front toward +z): 2 loops, 288 faces."""
    h, angle = np.meshgrid(np.linspace(0, 1, rings + 1), 2 * np.pi * np.arange(around) / around)
    h, angle = h.T.ravel(), angle.T.ravel()
    vertices = np.stack([0.5 * np.cos(angle), h, 0.3 * np.sin(angle)], axis=1)
    faces = []
    for r in range(rings):
        for k in range(around):
            a, b = r * around + k, r * around + (k + 1) % around
            faces += [[a, b + around, b], [a, a + around, b + around]]
    return vertices, np.array(faces)


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces.tolist()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_normalize_bounds_centre_and_inverse():
    rng = np.random.default_rng(0)
    raw = rng.normal(size=(500, 3)) * [30.0, 80.0, 12.0] + [5.0, 100.0, -3.0]
    normalized, center, scale = normalize(raw)
    assert normalized.dtype == np.float64 and center.shape == (3,)
    assert np.abs(normalized).max() == 0.8  # exactly
    bbox_centre = 0.5 * (normalized.min(axis=0) + normalized.max(axis=0))
    np.testing.assert_allclose(bbox_centre, 0.0, atol=1e-14)
    np.testing.assert_allclose(normalized / scale + center, raw, rtol=1e-12)
    np.testing.assert_allclose(center, 0.5 * (raw.min(axis=0) + raw.max(axis=0)))


def test_normalize_rejects_what_it_cannot_scale():
    with pytest.raises(InvalidMeshError, match="empty"):
        normalize(np.zeros((0, 3)))
    with pytest.raises(InvalidMeshError, match="one point"):
        normalize(np.ones((5, 3)))
    with pytest.raises(InvalidMeshError, match="non-finite"):
        normalize(np.array([[0.0, 1.0, np.inf], [1.0, 2.0, 3.0]]))


@pytest.mark.skipif(not REAL_FILES, reason="shared/data/real-dev not present")
@pytest.mark.parametrize("path", REAL_FILES, ids=lambda p: p.stem)
def test_real_dev_garments_load_into_garment_space(path):
    vertices, faces = load_garment_mesh(path)
    assert vertices.dtype == np.float64 and faces.dtype == np.int64
    assert np.abs(vertices).max() == 0.8
    np.testing.assert_allclose(vertices.min(axis=0) + vertices.max(axis=0), 0.0, atol=1e-12)
    # Welding the exporters' seam duplicates turns the panels into one sheet with the
    # garment's real openings.
    raw = trimesh.load(path, force="mesh", process=False)
    assert len(vertices) < len(raw.vertices) and len(faces) == len(raw.faces)
    stats = mesh_stats(vertices, faces)
    kind = next(k for k in LOOPS_BY_KIND if k in path.stem.split("_"))
    assert stats.components == 1
    assert stats.boundary_loops == LOOPS_BY_KIND[kind]
    assert stats.non_manifold_edges == 0 and stats.oriented


def test_uv_seam_vertices_weld_back(tmp_path):
    vertices, faces = tube(around=24, rings=6)
    around = 24
    # One texture column more than vertex columns: u = 1 on the seam where u = 0 starts.
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices.tolist()]
    lines += [f"vt {k / around} {r / 6}" for r in range(7) for k in range(around + 1)]
    for face in faces.tolist():
        corners = []
        for v in face:
            r, k = divmod(v, around)
            wraps = k == 0 and any(w % around == around - 1 for w in face)
            corners.append(f"{v + 1}/{r * (around + 1) + (around if wraps else k) + 1}")
        lines.append("f " + " ".join(corners))
    path = tmp_path / "seam.obj"
    path.write_text("\n".join(lines) + "\n")
    split = trimesh.load(path, force="mesh", process=False)
    assert len(split.vertices) == len(vertices) + 7  # the reader splits the seam column
    welded_v, welded_f = load_garment_mesh(path)
    assert len(welded_v) == len(vertices) and len(welded_f) == len(faces)
    stats = mesh_stats(welded_v, welded_f)
    assert stats.components == 1 and stats.boundary_loops == 2 and stats.oriented
    np.testing.assert_allclose(welded_v, normalize(vertices)[0], atol=1e-12)


def test_panels_with_nearly_equal_seam_vertices_weld_and_distinct_ones_do_not(tmp_path):
    vertices, faces = tube()
    # Split the tube into two panels, giving the right panel its own copies of seam vertices.
    right_faces = (vertices[:, 0] > 0)[faces].all(axis=1)
    seam = np.unique(faces[right_faces])
    remap = np.arange(len(vertices))
    remap[seam] = len(vertices) + np.arange(len(seam))
    jitter = 1e-9 * np.random.default_rng(1).standard_normal((len(seam), 3))
    split_v = np.concatenate([vertices, vertices[seam] + jitter])
    split_f = np.where(right_faces[:, None], remap[faces], faces)
    welded_v, welded_f = load_garment_mesh(write_obj(tmp_path / "panels.obj", split_v, split_f))
    assert len(welded_v) == len(vertices)
    assert mesh_stats(welded_v, welded_f).components == 1
    # Copies moved by 1e-3 of the size stay apart: a real gap, not a seam.
    apart_v = np.concatenate([vertices, vertices[seam] + [0.0, 0.0, 1e-3]])
    kept_v, kept_f = load_garment_mesh(write_obj(tmp_path / "gap.obj", apart_v, split_f))
    assert mesh_stats(kept_v, kept_f).components == 2


def test_multi_material_obj_is_one_mesh(tmp_path):
    vertices, faces = tube()
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices.tolist()]
    for i, (a, b, c) in enumerate(faces.tolist()):
        if i % (len(faces) // 2) == 0:
            lines.append(f"usemtl cloth{i}")
        lines.append(f"f {a + 1} {b + 1} {c + 1}")
    path = tmp_path / "materials.obj"
    path.write_text("\n".join(lines) + "\n")
    assert isinstance(trimesh.load(path, process=False), trimesh.Scene)
    welded_v, welded_f = load_garment_mesh(path)
    assert len(welded_v) == len(vertices) and len(welded_f) == len(faces)
    assert mesh_stats(welded_v, welded_f).components == 1


def test_cleaning_drops_degenerate_and_repeated_faces_and_loose_vertices():
    vertices, faces = tube()
    on_line = 2 * vertices[1] - vertices[0]  # on the line through vertices 0 and 1
    extra_v = np.concatenate([vertices, [[9.0, 9.0, 9.0], on_line]])
    repeated = faces[:3, ::-1]
    collapsed = [[0, 0, 1]]
    zero_area = [[0, 1, len(vertices) + 1]]
    dirty = np.concatenate([faces, repeated, collapsed, zero_area])
    clean_v, clean_f = clean_faces(extra_v, dirty)
    assert len(clean_f) == len(faces)
    np.testing.assert_array_equal(clean_f, faces)  # first copies kept with their winding
    assert len(clean_v) == len(vertices)


def test_z_up_files_are_turned_to_y_up(tmp_path):
    vertices, faces = tube()
    vertices[:, 2] += 0.2 * (vertices[:, 2] > 0) * vertices[:, 1]  # a bulge on the front (+z)
    assert np.linalg.det(Z_UP_TO_Y_UP) == pytest.approx(1.0)
    # The same garment as a z-up tool stores it: up is +z, the front faces -y.
    z_up = np.stack([vertices[:, 0], -vertices[:, 2], vertices[:, 1]], axis=1)
    from_z = load_garment_mesh(write_obj(tmp_path / "z.obj", z_up, faces), up="z")
    from_y = load_garment_mesh(write_obj(tmp_path / "y.obj", vertices, faces), up="y")
    np.testing.assert_allclose(from_z[0], from_y[0], atol=1e-12)
    np.testing.assert_array_equal(from_z[1], from_y[1])
    top = np.argmax(z_up[:, 2])
    front = np.argmin(z_up[:, 1])
    assert from_z[0][top, 1] == from_z[0][:, 1].max()
    assert from_z[0][front, 2] == from_z[0][:, 2].max()
    with pytest.raises(ValueError, match="up must be"):
        load_garment_mesh(tmp_path / "y.obj", up="x")


def point_cloud_ply(path: Path) -> Path:
    header = "ply\nformat ascii 1.0\nelement vertex 4\n"
    header += "property float x\nproperty float y\nproperty float z\nend_header\n"
    path.write_text(header + "0 0 0\n1 0 0\n0 1 0\n0 0 1\n")
    return path


def test_unusable_files_are_rejected_with_the_reason(tmp_path, monkeypatch):
    vertices, faces = tube()
    garbage = tmp_path / "garbage.obj"
    garbage.write_text("this is not\na mesh at all\n")
    binary = tmp_path / "binary.ply"
    binary.write_bytes(bytes(range(256)) * 8)
    empty = tmp_path / "empty.obj"
    empty.write_text("")
    with_nan = vertices.copy()
    with_nan[5, 1] = np.nan
    flat = vertices.copy()
    flat[:, 2] = 0.0
    cases = {
        garbage: "no geometry",
        binary: "unreadable",
        empty: "empty file",
        point_cloud_ply(tmp_path / "cloud.ply"): "point cloud",
        write_obj(tmp_path / "nan.obj", with_nan, faces): "non-finite",
        write_obj(tmp_path / "ten.obj", vertices, faces[:10]): "too small: 10 faces",
        write_obj(tmp_path / "flat.obj", flat, faces): "flat",
        write_obj(tmp_path / "point.obj", np.ones_like(vertices), faces): "one point",
        write_obj(tmp_path / "line.obj", vertices * [1, 0, 0], faces): "total area is zero",
        write_obj(tmp_path / "index.obj", vertices[:50], faces): "unreadable",
    }
    for path, reason in cases.items():
        with pytest.raises(MeshRejected, match=reason):
            load_garment_mesh(path)
    monkeypatch.setattr(ingest, "MAX_FACES", 100)
    with pytest.raises(MeshRejected, match="too large: 288 faces"):
        load_garment_mesh(tmp_path / "flat.obj")
    with pytest.raises(FileNotFoundError):
        load_garment_mesh(tmp_path / "missing.obj")


def test_scan_meshes_sorts_accepts_and_rejects(tmp_path):
    vertices, faces = tube()
    write_obj(tmp_path / "b_garment.OBJ", vertices, faces)
    (tmp_path / "nested").mkdir()
    trimesh.Trimesh(vertices * 3.0, faces, process=False).export(tmp_path / "nested" / "a.ply")
    (tmp_path / "c_bad.obj").write_text("nothing here\n")
    point_cloud_ply(tmp_path / "d_cloud.PLY")
    (tmp_path / "notes.txt").write_text("not a mesh")
    accepted, rejected = scan_meshes(tmp_path)
    assert [p.relative_to(tmp_path).as_posix() for p, _, _ in accepted] == [
        "b_garment.OBJ",
        "nested/a.ply",
    ]
    np.testing.assert_allclose(accepted[0][1], accepted[1][1], atol=1e-12)  # scale is normalised
    assert [(p.name, "point cloud" in r or "no geometry" in r) for p, r in rejected] == [
        ("c_bad.obj", True),
        ("d_cloud.PLY", True),
    ]
    with pytest.raises(NotADirectoryError):
        scan_meshes(tmp_path / "notes.txt")
