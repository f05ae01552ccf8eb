"""The retrieval and Teddy-style inflation baselines."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from sketch2cloth.dataset.build import build_dataset
from sketch2cloth.dataset.samples import SampleSpec
from sketch2cloth.evaluation.baselines import (
    BaselineError,
    RetrievalBaseline,
    inflate_sketch,
    read_mesh,
    sketch_descriptor,
    sketch_silhouette,
)
from sketch2cloth.evaluation.metrics import chamfer, topology
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.geometry.topology import boundary_edges
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.preprocess import SketchError, normalize_sketch

REAL_DEV = Path(__file__).resolve().parents[2] / "shared" / "data" / "real-dev"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("dataset")
    # Retrieval reads only sketches and meshes: a few UDF samples keep the build short.
    build_dataset(root, count=8, seed=0, progress=False,
                  spec=SampleSpec(near=100, mid=100, surface=100, uniform=100))
    return root


@pytest.fixture(scope="module")
def retrieval(dataset):
    return RetrievalBaseline.from_dataset(dataset, split="train")


def front_sketch(vertices, faces):
    """The evaluation's query: the front view rendered and normalised."""
    return normalize_sketch(render_sketch(vertices, faces, azimuth_camera(0)))


def blank(size=256):
    return np.full((size, size), 255, np.uint8)


def volume(vertices, faces):
    tri = vertices[faces]
    return np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0


def assert_closed_pillow(mesh):
    stats = topology(*mesh)
    assert stats["boundary_loops"] == 0
    assert stats["components"] == 1
    assert stats["non_manifold_edges"] == 0 and stats["non_manifold_vertices"] == 0
    assert stats["oriented"]
    assert volume(*mesh) > 0  # outward normals
    assert np.abs(mesh[0]).max() == pytest.approx(0.8)


# --------------------------------------------------------------------------------------------
# Retrieval


def test_descriptor_is_unit_and_shift_tolerant():
    image = blank()
    cv2.rectangle(image, (60, 40), (190, 220), 0, 2)
    d = sketch_descriptor(image)
    assert d.dtype == np.float32 and d.ndim == 1
    assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-5)
    other = blank()
    cv2.circle(other, (128, 128), 90, 0, 2)
    # Normalisation removes the placement; a different shape is less similar.
    moved = np.roll(image, (9, -13), axis=(0, 1))
    assert float(d @ sketch_descriptor(moved)) > 0.99
    assert float(d @ sketch_descriptor(other)) < 0.9


def test_retrieval_returns_the_garment_itself(dataset, retrieval):
    assert len(retrieval.ids) >= 5 and set(retrieval.families) <= {
        "tshirt", "longsleeve", "tank", "jacket", "dress", "skirt", "trousers", "shorts"}
    for gid in retrieval.ids:
        vertices, faces = read_mesh(dataset / "garments" / gid / "mesh.obj")
        match = retrieval.nearest(front_sketch(vertices, faces))[0]
        assert match.id == gid and match.similarity > 0.98
    predicted = retrieval.predict(front_sketch(vertices, faces))
    assert np.array_equal(predicted[1], faces) and np.allclose(predicted[0], vertices)


def test_retrieval_finds_the_family_of_a_new_garment(retrieval):
    families = sorted(set(retrieval.families))
    hits = 0
    for family in families:
        garment = generate_garment(family, 100)
        hits += retrieval.nearest(front_sketch(garment.vertices, garment.faces))[0].family == family
    # Chance is one in len(families) (about 1 hit); HOG on these front views gets most.
    assert hits >= 3


def test_retrieval_fit_with_arrays_and_bad_input():
    square = (np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0]], float), np.array([[0, 1, 2]]))
    images = [blank(), blank()]
    cv2.circle(images[0], (128, 128), 90, 0, 2)
    cv2.rectangle(images[1], (40, 90), (220, 160), 0, 2)
    model = RetrievalBaseline().fit(np.stack([sketch_descriptor(i) for i in images]),
                                    [square, (square[0] * 2, square[1])], ids=["disc", "bar"])
    assert [m.id for m in model.nearest(images[1], k=2)] == ["bar", "disc"]
    assert model.predict(images[1])[0].max() == 2.0
    with pytest.raises(BaselineError):
        RetrievalBaseline().nearest(images[0])
    with pytest.raises(BaselineError):
        model.nearest(images[0], k=3)
    with pytest.raises(BaselineError):
        RetrievalBaseline().fit(np.zeros((2, 5)), [square, square])
    with pytest.raises(BaselineError):
        RetrievalBaseline().fit(np.ones((2, 5)), [square])
    with pytest.raises(BaselineError):
        RetrievalBaseline().fit(np.ones((1, 5)), [42])


def test_from_dataset_rejects_what_is_not_a_data_set(tmp_path, dataset):
    with pytest.raises(BaselineError, match="no split.json"):
        RetrievalBaseline.from_dataset(tmp_path)
    with pytest.raises(BaselineError, match="no split 'val'"):
        RetrievalBaseline.from_dataset(dataset, split="val")


# --------------------------------------------------------------------------------------------
# Inflation


def test_disc_inflates_to_a_closed_ball():
    image = blank()
    cv2.circle(image, (128, 128), 80, 0, 2)
    ball = inflate_sketch(image, profile="round")
    assert_closed_pillow(ball)
    extent = np.ptp(ball[0], axis=0)
    assert extent[0] == pytest.approx(1.6, rel=0.01) and extent[1] == pytest.approx(1.6, rel=0.01)
    assert extent[2] == pytest.approx(1.6, rel=0.03)  # depth = width: a ball
    sphere = 4.0 / 3.0 * np.pi * 0.8**3
    assert volume(*ball) == pytest.approx(sphere, rel=0.04)
    dome = inflate_sketch(image, profile="sqrt")  # z^2 = R (R - r): 4/5 of the ball
    assert_closed_pillow(dome)
    assert volume(*dome) == pytest.approx(0.8 * sphere, rel=0.04)


def test_ellipse_inflates_to_its_minor_axis_depth():
    image = blank()
    cv2.ellipse(image, (128, 128), (100, 50), 0, 0, 360, 0, 2)
    extent = np.ptp(inflate_sketch(image, profile="round")[0], axis=0)
    assert extent[0] == pytest.approx(1.6)
    assert extent[1] == pytest.approx(0.8, rel=0.05)
    assert extent[2] == pytest.approx(extent[1], rel=0.05)


def test_inflation_keeps_the_image_orientation_and_closes_gaps():
    # A "7": a bar along the top and a stem down the right, drawn with a 6 px gap.
    image = blank()
    outline = np.array([[40, 40], [216, 40], [216, 216], [170, 216], [170, 90], [40, 90]])
    cv2.polylines(image, [outline.reshape(-1, 1, 2)], True, 0, 2)
    image[60:66, 36:46] = 255
    silhouette = sketch_silhouette(image)
    assert silhouette[120, 220] and not silhouette[200, 60]  # normalised frame: stem right
    vertices, faces = inflate_sketch(image)
    assert_closed_pillow((vertices, faces))
    low = vertices[vertices[:, 1] < -0.3]  # image bottom -> garment -y; right -> +x
    assert len(low) and low[:, 0].min() > 0.2
    front = vertices[:, 2] > 0.05
    assert np.allclose(np.sort(vertices[front, 2]), np.sort(-vertices[vertices[:, 2] < -0.05, 2]))


def test_normalised_and_raw_sketches_agree():
    image = blank()
    cv2.ellipse(image, (128, 128), (70, 110), 0, 0, 360, 0, 3)
    raw = inflate_sketch(image)
    prepared = inflate_sketch(normalize_sketch(image))
    assert np.array_equal(raw[1], prepared[1]) and np.allclose(raw[0], prepared[0])


def test_inflation_rejects_bad_input():
    image = blank()
    cv2.circle(image, (128, 128), 80, 0, 2)
    with pytest.raises(BaselineError):
        inflate_sketch(image, resolution=8)
    with pytest.raises(BaselineError):
        inflate_sketch(image, profile="cube")
    with pytest.raises(BaselineError):
        inflate_sketch(np.full((256, 256), 2.0, np.float32))
    with pytest.raises(SketchError):
        inflate_sketch(blank())


@pytest.mark.skipif(not REAL_DEV.is_dir(), reason="real-dev garments not present")
def test_inflation_on_real_garments_scores_like_the_reference():
    from sketch2cloth.dataset.ingest import load_garment_mesh

    scores = []
    for path in sorted(REAL_DEV.glob("*.obj")):
        truth = load_garment_mesh(path)
        pillow = inflate_sketch(render_sketch(*truth, azimuth_camera(0)))
        assert len(boundary_edges(pillow[1])) == 0
        scores.append(chamfer(pillow, truth, rng=np.random.default_rng(0)))
    # measured-facts: about 13e-3 on these garments.
    assert len(scores) >= 4 and 8e-3 < np.mean(scores) < 20e-3


def test_an_open_stroke_falls_back_to_its_convex_hull():
    image = blank()
    cv2.polylines(image, [np.array([[40, 40], [128, 216], [216, 40]]).reshape(-1, 1, 2)], False,
                  0, 2)
    silhouette = sketch_silhouette(image)
    # The normalised "V" spans about 205 x 205 px: its hull is half of that square.
    assert silhouette.sum() == pytest.approx(0.5 * 205 * 205, rel=0.1)
    assert silhouette[60, 128] and not silhouette[200, 40]
    assert_closed_pillow(inflate_sketch(image))
