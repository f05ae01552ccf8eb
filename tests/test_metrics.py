"""Reconstruction metrics (chamfer floor and growth, EMD, F-score, topology) and their reports."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sketch2cloth.evaluation.metrics import (
    CHAMFER_POINTS,
    MetricError,
    chamfer,
    chamfer_points,
    emd,
    emd_points,
    evaluate_pair,
    fscore,
    fscore_points,
    sample_points,
    topology,
)
from sketch2cloth.evaluation.report import (
    ReportError,
    garment_table,
    markdown_table,
    summarise,
    write_report,
)
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.geometry.topology import face_areas

# A unit square in the z = 0 plane, two triangles, normal +z.
SQUARE = (np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float),
          np.array([[0, 1, 2], [0, 2, 3]]))


@pytest.fixture(scope="module")
def tshirt():
    garment = generate_garment("tshirt", 0)
    return garment.vertices, garment.faces


def shifted(mesh, offset):
    vertices, faces = mesh
    return vertices + np.asarray(offset, dtype=float), faces


def test_sample_points_lie_on_the_surface_by_area():
    # Triangle 0 (area 0.5) at z = 0, triangle 1 (area 4.5) at z = 2.
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 2], [3, 0, 2], [0, 3, 2]],
                        dtype=float)
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    points = sample_points(vertices, faces, 40_000, np.random.default_rng(0))
    assert points.shape == (40_000, 3) and points.dtype == np.float64
    on_big = points[:, 2] == 2.0
    assert np.all(on_big | (points[:, 2] == 0.0))
    assert np.mean(on_big) == pytest.approx(9 / 10, abs=0.01)
    small = points[~on_big]
    assert np.all(small[:, :2] >= 0) and np.all(small[:, 0] + small[:, 1] <= 1 + 1e-12)
    # Uniform inside a triangle: the mean is the centroid.
    assert small[:, :2].mean(axis=0) == pytest.approx([1 / 3, 1 / 3], abs=0.01)


def test_chamfer_of_two_samplings_is_the_floor(tshirt):
    area = float(face_areas(*tshirt).sum())
    floor = chamfer(tshirt, tshirt, rng=np.random.default_rng(1))
    # Two independent uniform samplings: each direction about A / (pi n).
    assert floor == pytest.approx(2 * area / (np.pi * CHAMFER_POINTS), rel=0.1)
    assert 0.1e-3 < floor < 0.3e-3  # measured-facts: about 0.18e-3 for a garment
    far = chamfer(tshirt, shifted(tshirt, [0, 0, 0.05]), rng=np.random.default_rng(1))
    assert far > 10 * floor


def test_chamfer_of_a_plate_shifted_along_its_normal_adds_two_t_squared():
    floor = chamfer(SQUARE, SQUARE, rng=np.random.default_rng(2))
    for t in (0.01, 0.03):
        value = chamfer(SQUARE, shifted(SQUARE, [0, 0, t]), rng=np.random.default_rng(2))
        assert value - floor == pytest.approx(2 * t * t, rel=0.1)


def test_chamfer_grows_quadratically_with_the_shift(tshirt):
    # To first order a point moved by t is |t . n| from the surface, so the excess is
    # 2 t^2 times the area-weighted mean of (n . t_hat)^2 (1 for a plate along its normal).
    vertices, faces = tshirt
    tri = vertices[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    areas = np.linalg.norm(normals, axis=1)
    nz2 = float(np.sum(normals[:, 2] ** 2 / areas) / areas.sum())
    floor = chamfer(tshirt, tshirt, rng=np.random.default_rng(3))
    excess = [chamfer(tshirt, shifted(tshirt, [0, 0, t]), rng=np.random.default_rng(3)) - floor
              for t in (0.01, 0.02, 0.04)]
    assert excess[0] == pytest.approx(2 * 0.01**2 * nz2, rel=0.15)
    assert excess[1] / excess[0] == pytest.approx(4, rel=0.1)
    assert excess[2] / excess[1] == pytest.approx(4, rel=0.1)


def test_chamfer_points_is_symmetric_and_zero_on_itself():
    rng = np.random.default_rng(4)
    a, b = rng.random((500, 3)), rng.random((300, 3))
    assert chamfer_points(a, a) == 0.0
    assert chamfer_points(a, b) == pytest.approx(chamfer_points(b, a))


def test_emd_of_point_sets():
    rng = np.random.default_rng(5)
    points = rng.normal(size=(300, 3))
    assert emd_points(points, points) == 0.0
    assert emd_points(points, rng.permutation(points)) == pytest.approx(0.0, abs=1e-12)
    t = np.array([0.3, -0.4, 1.2])
    assert emd_points(points, points + t) == pytest.approx(np.linalg.norm(t), rel=1e-9)


def test_emd_floor_of_a_garment(tshirt):
    floor = emd(tshirt, tshirt, rng=np.random.default_rng(6))
    # The matched distance of two uniform samplings scales like sqrt(A / n).
    area = float(face_areas(*tshirt).sum())
    assert 0.9 < floor / np.sqrt(area / 2048) < 1.3
    assert 3.0e-2 < floor < 6.0e-2  # measured-facts: about 3.8e-2 (mean Euclidean)
    moved = emd(tshirt, shifted(tshirt, [0.2, 0, 0]), n=512, rng=np.random.default_rng(6))
    assert 0.15 < moved <= 0.2 + 2 * floor


def test_fscore(tshirt):
    points = sample_points(*tshirt, 2000, np.random.default_rng(7))
    assert fscore_points(points, points, 0.01) == 1.0
    assert fscore(tshirt, tshirt, 0.02, rng=np.random.default_rng(7)) > 0.9
    far = shifted(tshirt, [2.0, 0, 0])
    assert fscore(far, tshirt, 0.02, rng=np.random.default_rng(7)) == 0.0
    half = fscore_points(points[:1000], points, 1e-9)  # precision 1, recall 1/2
    assert half == pytest.approx(2 * 1 * 0.5 / 1.5)


def test_topology_and_evaluate_pair(tshirt):
    stats = topology(*tshirt)
    assert stats["boundary_loops"] == 4 and stats["components"] == 1
    assert stats["non_manifold_edges"] == 0
    row = evaluate_pair(tshirt, tshirt, np.random.default_rng(8), expected_loops=4)
    assert set(row) >= {"chamfer", "emd", "fscore@0.01", "fscore@0.02", "boundary_loops",
                        "components", "non_manifold_edges", "loops_match", "one_component"}
    assert row["loops_match"] is True and row["one_component"] is True
    assert row["chamfer"] < 0.3e-3 and row["fscore@0.02"] > 0.9
    # The t-shirt plus a small loose patch: two components, one more boundary loop.
    vertices, faces = tshirt
    patch = SQUARE[0] * 0.05 + vertices.mean(axis=0)
    two = (np.vstack([vertices, patch]), np.vstack([faces, SQUARE[1] + len(vertices)]))
    row = evaluate_pair(two, tshirt, np.random.default_rng(8))  # expected: the truth's 4
    assert row["expected_loops"] == 4 and row["boundary_loops"] == 5
    assert row["loops_match"] is False and row["one_component"] is False


@pytest.mark.parametrize("call", [
    lambda: chamfer((np.zeros((3, 2)), np.array([[0, 1, 2]])), SQUARE),
    lambda: chamfer(SQUARE, (SQUARE[0], np.array([[0, 1, 9]]))),
    lambda: chamfer(SQUARE, "not a mesh"),
    lambda: sample_points(np.zeros((3, 3)), np.array([[0, 1, 2]]), 10, np.random.default_rng()),
    lambda: sample_points(*SQUARE, 0, np.random.default_rng()),
    lambda: emd_points(np.zeros((4, 3)), np.zeros((5, 3))),
    lambda: emd(SQUARE, SQUARE, n=20_000),
    lambda: fscore(SQUARE, SQUARE, -0.01),
    lambda: evaluate_pair(SQUARE, SQUARE, np.random.default_rng(), expected_loops=-1),
])
def test_bad_input_raises_metric_error(call):
    with pytest.raises(MetricError):
        call()


# --------------------------------------------------------------------------------------------
# Report tables


def result(method, family, gid, chamfer_value, loops_ok=True, **extra):
    return {"method": method, "family": family, "id": gid, "chamfer": chamfer_value,
            "emd": 10 * chamfer_value, "fscore@0.01": 0.5, "fscore@0.02": 0.8,
            "loops_match": loops_ok, "one_component": True, **extra}


ROWS = [
    result("ours", "skirt", "a", 0.002), result("ours", "skirt", "b", 0.004, loops_ok=False),
    result("ours", "tshirt", "c", 0.003),
    result("inflation", "skirt", "a", 0.010, loops_ok=False),
    result("inflation", "skirt", "b", 0.020, loops_ok=False),
    {"method": "inflation", "family": "tshirt", "id": "c", "error": "BaselineError: blank"},
]


def test_summarise_means_per_method_and_family():
    summary = summarise(ROWS)
    assert list(summary["methods"]) == ["ours", "inflation"]
    ours = summary["methods"]["ours"]
    assert ours["all"]["count"] == 3 and ours["all"]["failed"] == 0
    assert ours["all"]["chamfer"] == pytest.approx(0.003)
    assert ours["groups"]["skirt"]["loops_match"] == pytest.approx(0.5)
    assert ours["groups"]["tshirt"]["emd"] == pytest.approx(0.03)
    inflation = summary["methods"]["inflation"]
    assert inflation["all"]["failed"] == 1 and inflation["all"]["chamfer"] == pytest.approx(0.015)
    assert inflation["groups"]["tshirt"]["chamfer"] is None
    with pytest.raises(ReportError):
        summarise([{"family": "skirt", "chamfer": 1.0}])
    with pytest.raises(ReportError):
        summarise([])


def test_markdown_table_columns_and_rows():
    table = markdown_table(summarise(ROWS), ["ours", "inflation"])
    lines = table.strip().splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    assert header == ["family", "method", "n", "chamfer x1e-3", "EMD x1e-2", "F@0.01", "F@0.02",
                      "loops match", "one component"]
    cells = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    assert [c[:2] for c in cells] == [["all", "ours"], ["all", "inflation"], ["skirt", "ours"],
                                      ["skirt", "inflation"], ["tshirt", "ours"],
                                      ["tshirt", "inflation"]]
    assert cells[0][3:5] == ["3.00", "3.00"] and cells[0][7] == "67%"
    assert cells[1][2] == "3 (1 failed)" and cells[1][3] == "15.00"
    assert cells[5][3] == "-"
    with pytest.raises(ReportError):
        markdown_table(summarise(ROWS), ["ours", "retrieval"])


def test_write_report(tmp_path):
    summary = summarise(ROWS)
    json_path, md_path = write_report(tmp_path / "out", summary, ["inflation", "ours"],
                                      rows=ROWS, notes="procedural test split")
    saved = json.loads(json_path.read_text())
    assert saved["summary"] == summary and len(saved["rows"]) == len(ROWS)
    text = md_path.read_text()
    assert "procedural test split" in text and "| all | inflation |" in text
    assert "| garment | inflation chamfer x1e-3 | ours chamfer x1e-3 |" in text
    assert "| c | failed | 3.00 |" in text
    assert garment_table(ROWS, ["ours"], metric="emd").splitlines()[2] == "| a | 2.00 |"


def test_retrieval_pool_says_when_the_baseline_knows_fewer_garments_than_the_model():
    from sketch2cloth.evaluation.run import retrieval_pool

    model = [f"{i:06d}_skirt" for i in range(10)]
    same = retrieval_pool(model + ["000099_tank"], model)
    assert same["like_for_like"] and same["shared"] == 10 and same["retrieval_pool"] == 11
    assert "like-for-like baseline" in same["note"] and "fewer" not in same["note"]
    smaller = retrieval_pool(model[:4], model)
    assert not smaller["like_for_like"]
    assert (smaller["retrieval_pool"], smaller["model_training_garments"], smaller["shared"]) == (
        4, 10, 4)
    assert "knows fewer garments than the model" in smaller["note"]
    assert not retrieval_pool(model, [])["like_for_like"]  # a model file without its ids
