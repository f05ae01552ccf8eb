"""A top's drawn neckline: read off its front sketch, cut into a mesh whose neck is shallower."""

from __future__ import annotations

import numpy as np
import pytest

from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.geometry.topology import boundary_loops, connected_components
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.neckline import read_neckline
from sketch2cloth.sketch.opening import FrontOpening, cut_front_opening
from sketch2cloth.sketch.preprocess import prepare_sketch

V_NECK = {"neck_shape": 1.15, "neck_depth_cm": 16.0}
CREW_NECK = {"neck_shape": 2.0, "neck_depth_cm": 4.0}


def _front(garment) -> np.ndarray:
    return prepare_sketch(render_sketch(garment.vertices, garment.faces, azimuth_camera(0)))


def neck_bottom(v: np.ndarray, faces: np.ndarray) -> float:
    """Height of the lowest front point of the neck opening (the highest boundary loop)."""
    neck = v[max(boundary_loops(faces), key=lambda loop: v[loop, 1].mean())]
    return float(neck[neck[:, 2] > np.median(neck[:, 2]), 1].min())


@pytest.fixture(scope="module")
def v_necks():
    """Fresh V-neck tops (seeds no data set uses) and their front sketches."""
    out = []
    for family, seed in (("tshirt", 717171), ("tshirt", 717172), ("longsleeve", 717173),
                         ("dress", 717174)):
        g = generate_garment(family, seed, V_NECK)
        out.append((g, _front(g)))
    return out


def test_a_v_neck_s_sketch_gives_its_neck_opening(v_necks):
    for garment, sketch in v_necks:
        neck = read_neckline(sketch)
        assert neck is not None and neck.closed
        # It ends at the V's tip, within four pixels of the truth's (0.0078 a pixel: the
        # renderer draws a V's sharp tip a few pixels short)...
        assert neck.y[-1] == pytest.approx(neck_bottom(garment.vertices, garment.faces),
                                           abs=0.031)
        assert neck.left[-1] == pytest.approx(neck.right[-1])
        assert abs(neck.left[-1]) < 0.02  # at the middle
        # ...and narrows toward it: a V.
        width = neck.right - neck.left
        half = len(neck.y) // 2
        assert width[half] < 0.75 * width.max()
        assert (np.diff(width[half:]) <= 1e-9).all()
        assert neck.y[0] > garment.vertices[:, 1].max() - 0.05


@pytest.mark.parametrize("family", ["trousers", "shorts", "skirt"])
def test_garments_without_a_neck_opening_give_none(family):
    for seed in (717171, 717172):
        assert read_neckline(_front(generate_garment(family, seed))) is None
    assert read_neckline(np.zeros((256, 256), np.float32)) is None


def test_a_crew_neck_drawn_as_the_mesh_has_it_gives_none():
    """A neckline less than MIN_DEPTH below the top is the decoder's own: nothing to read."""
    g = generate_garment("tshirt", 717175, {"neck_shape": 2.0, "neck_depth_cm": 1.0,
                                            "back_neck_depth_cm": 1.0})
    assert read_neckline(_front(g)) is None


def test_a_neckline_line_with_a_gap_gives_none(v_necks):
    """Where the front neckline does not close the opening off from the torso (a rough
    drawing's gap), the blank region is the torso itself: no neckline is read."""
    garment, sketch = v_necks[0]
    neck = read_neckline(sketch)
    front = azimuth_camera(0)
    scale = front.pixel_scale()
    # Erase the V's left line half way down (the strip's left edge, a few pixels round it).
    k = len(neck.y) // 2
    col = int(round(neck.left[k] * scale + front.width / 2))
    row = int(round(front.height / 2 - neck.y[k] * scale))
    broken = sketch.copy()
    broken[row - 3: row + 4, col - 4: col + 3] = 0
    assert read_neckline(broken) is None


def test_a_shallow_mesh_is_cut_to_the_drawn_v_and_keeps_its_loops(v_necks):
    """The same t-shirt made with a crew neck, cut with the V its sketch draws: its neck
    opening goes down to the V's tip, its loops and pieces stay as they were."""
    garment, sketch = v_necks[0]
    neck = read_neckline(sketch)
    crew = generate_garment("tshirt", 717171, CREW_NECK)
    # The premise: the crew neck is shallow.
    assert neck_bottom(crew.vertices, crew.faces) > neck.y[-1] + 0.15
    faces = cut_front_opening(crew.vertices, crew.faces, neck)
    assert faces is not None and len(faces) < len(crew.faces)
    assert len(boundary_loops(faces)) == len(boundary_loops(crew.faces)) == 4
    assert connected_components(faces)[0] == 1
    used = np.unique(faces)
    vertices = crew.vertices
    assert neck_bottom(vertices, faces) == pytest.approx(neck.y[-1], abs=0.03)
    # Only front cloth went: the back panel above the V's tip is all there.
    back = vertices[:, 2] < np.median(vertices[:, 2])
    high = vertices[:, 1] > neck.y[-1]
    assert np.isin(np.flatnonzero(back & high), used).mean() > 0.99


def _neck_filled(garment) -> tuple[np.ndarray, np.ndarray]:
    """A garment's (vertices, faces) with its neck opening (its highest loop) closed by a fan
    from the loop's centroid, as the decoder can fill a neck."""
    neck = max(boundary_loops(garment.faces), key=lambda loop: garment.vertices[loop, 1].mean())
    centre = len(garment.vertices)
    vertices = np.vstack([garment.vertices, garment.vertices[neck].mean(axis=0)])
    fan = np.stack([neck, np.roll(neck, -1), np.full(len(neck), centre)], axis=1)
    return vertices, np.vstack([garment.faces, fan])


def test_a_neck_the_mesh_filled_is_cut_as_a_new_opening(v_necks, monkeypatch):
    """Where the mesh has no opening at the neck at all, the drawn neckline is cut as one: a
    loop more, one piece, down to the drawn tip, the back above it kept."""
    import sketch2cloth.sketch.opening as module

    neck = read_neckline(v_necks[0][1])
    vertices, faces = _neck_filled(generate_garment("tshirt", 717171, CREW_NECK))
    assert len(boundary_loops(faces)) == 3  # the premise: hem and sleeves only
    cut = cut_front_opening(vertices, faces, neck)
    assert cut is not None and len(boundary_loops(cut)) == 4
    assert connected_components(cut)[0] == 1
    assert neck_bottom(vertices, cut) == pytest.approx(neck.y[-1], abs=0.03)
    back = vertices[:, 2] < np.median(vertices[:, 2])
    high = vertices[:, 1] > neck.y[-1]
    assert np.isin(np.flatnonzero(back & high), np.unique(cut)).mean() > 0.99
    monkeypatch.setattr(module, "FILLED_NECKS", False)
    after = cut_front_opening(vertices, faces, neck)
    assert after is None or len(boundary_loops(after)) == 3


def test_a_mesh_already_open_to_the_drawn_neckline_loses_nothing(v_necks):
    garment, sketch = v_necks[0]
    neck = read_neckline(sketch)
    faces = cut_front_opening(garment.vertices, garment.faces, neck)
    assert faces is None or len(faces) >= len(garment.faces) - 4


def test_a_closed_opening_round_trips_through_json():
    neck = FrontOpening(np.array([0.5, 0.3]), np.array([-0.1, 0.0]), np.array([0.1, 0.0]),
                        closed=True)
    data = neck.to_json()
    assert data["closed"] is True
    again = FrontOpening.from_json(data)
    assert again.closed and np.allclose(again.y, neck.y)
    # An opening stored before necklines were read (no "closed") is a jacket's front.
    del data["closed"]
    assert FrontOpening.from_json(data).closed is False
    assert "closed" not in FrontOpening.from_json(data).to_json()
    with pytest.raises(ValueError, match="closed"):
        FrontOpening.from_json({**data, "closed": "yes"})
