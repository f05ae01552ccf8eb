"""The front opening of an open jacket: read off its front sketch, cut into its mesh."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_edit import tube_mesh

from sketch2cloth.edit.contour import sketch_ink
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.geometry.topology import boundary_loops, connected_components
from sketch2cloth.render.camera import Camera, azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.opening import (
    FrontOpening,
    cut_front_opening,
    moved_opening,
    opening_faces,
    read_front_opening,
    read_front_opening_in_view,
)
from sketch2cloth.sketch.preprocess import prepare_sketch


def _front(garment) -> np.ndarray:
    return prepare_sketch(render_sketch(garment.vertices, garment.faces, azimuth_camera(0)))


@pytest.fixture(scope="module")
def jackets():
    """Fresh open jackets (seeds no data set uses), their sketches and the truth's front edges."""
    out = []
    for seed in (515151, 515152, 515153):
        g = generate_garment("jacket", seed, {"open_front": True})
        out.append((g, _front(g)))
    return out


def test_an_open_jacket_s_sketch_gives_its_front_edges(jackets):
    for garment, sketch in jackets:
        opening = read_front_opening(sketch)
        assert opening is not None
        v = garment.vertices
        # The truth's opening is its longest loop; its front edges are that loop's vertices in
        # front, near the middle, at the strip's heights.
        rim = v[max(boundary_loops(garment.faces), key=len)]
        front = rim[(rim[:, 2] > np.median(v[:, 2])) & (np.abs(rim[:, 0]) < 0.15)]
        mid = (opening.y[0] + opening.y[-1]) / 2.0
        band = front[np.abs(front[:, 1] - mid) < 0.03]
        k = np.argmin(np.abs(opening.y - mid))
        assert band[:, 0].min() == pytest.approx(opening.left[k], abs=0.015)
        assert band[:, 0].max() == pytest.approx(opening.right[k], abs=0.015)
        # It runs from near the neckline down to the hem.
        assert opening.y[-1] < v[:, 1].min() + 0.04
        assert opening.y[0] - opening.y[-1] > 0.5 * np.ptp(v[:, 1])


@pytest.mark.parametrize("family,params", [("jacket", {"open_front": False}), ("tshirt", None),
                                           ("longsleeve", None), ("dress", None),
                                           ("trousers", None), ("skirt", None)])
def test_garments_without_an_open_front_give_none(family, params):
    for seed in (515151, 515152):
        assert read_front_opening(_front(generate_garment(family, seed, params))) is None
    assert read_front_opening(np.zeros((256, 256), np.float32)) is None


def test_front_lines_that_stop_short_of_the_neckline_give_none(jackets):
    """Lines by the hem alone (a rough drawing's torso sides, a pocket) are no front opening."""
    _, sketch = jackets[0]
    rows = np.flatnonzero(sketch.any(axis=1))
    cols = np.flatnonzero(sketch.any(axis=0))
    middle = (cols.min() + cols.max()) // 2
    short = sketch.copy()
    short[: rows.max() - int(0.25 * np.ptp(rows)), middle - 14: middle + 15] = 0
    assert read_front_opening(short) is None


def _cylinder():
    """An open cylinder about y (a jacket's torso with its front closed): two loops."""
    return tube_mesh(0.3, 0.4, n_y=64)


def _strip(top: float, half: float = 0.03) -> FrontOpening:
    y = np.linspace(top, -0.5, 20)
    return FrontOpening(y, np.full(20, -half), np.full(20, half))


def test_the_cut_opens_the_front_from_the_neckline_to_the_hem_and_spares_the_back():
    v, f = _cylinder()
    assert len(boundary_loops(f)) == 2
    opening = _strip(0.38)
    cut = opening_faces(v, f, opening)
    assert cut.any() and (v[f[cut]][..., 2] > 0).all()  # only the front layer
    kept = cut_front_opening(v, f, opening)
    assert kept is not None
    assert len(boundary_loops(kept)) == 1  # the neckline, both front edges and the hem
    assert connected_components(kept)[0] == 1
    removed = v[f].mean(axis=1)[~np.isin(np.arange(len(f)), _rows(f, kept))]
    assert (np.abs(removed[:, 0]) < 0.03 + 0.02).all()


def _rows(faces: np.ndarray, kept: np.ndarray) -> np.ndarray:
    """Indices into ``faces`` of the rows ``kept`` holds."""
    index = {tuple(face): i for i, face in enumerate(faces.tolist())}
    return np.array([index[tuple(face)] for face in kept.tolist()])


def test_a_cut_that_would_not_join_the_loops_is_refused():
    v, f = _cylinder()
    # A strip that starts well below the neckline only notches the hem: no loop is joined.
    assert cut_front_opening(v, f, _strip(0.0)) is None
    # A strip beside the garment cuts nothing.
    far = FrontOpening(np.array([0.3, -0.3]), np.array([0.5, 0.5]), np.array([0.6, 0.6]))
    assert cut_front_opening(v, f, far) is None


def test_a_deep_v_s_edges_are_cut_on_up_to_the_neckline():
    """A deep V's front edges start far below the shallower neckline the decoder draws: the
    cut is tried from higher above the lines until it reaches the neck opening."""
    v, f = _cylinder()  # its neckline at y = 0.4
    kept = cut_front_opening(v, f, _strip(0.15))
    assert kept is not None and len(boundary_loops(kept)) == 1
    assert connected_components(kept)[0] == 1


def test_a_mesh_already_open_there_is_left_as_it_is():
    v, f = _cylinder()
    opened = cut_front_opening(v, f, _strip(0.38))
    assert cut_front_opening(v, opened, _strip(0.38)) is None


def test_openings_round_trip_and_bad_ones_are_refused():
    opening = _strip(0.38)
    again = FrontOpening.from_json(opening.to_json())
    np.testing.assert_allclose(again.y, opening.y, atol=1e-5)
    np.testing.assert_allclose(again.right, opening.right, atol=1e-5)
    for bad in (None, {}, {"y": [0.1], "left": [0], "right": [0]},
                {"y": [0.1, 0.2], "left": [0, 0], "right": [0, 0]},  # rising
                {"y": [0.2, 0.1], "left": [0.1, 0], "right": [0, 0]},  # left of right
                {"y": [0.2, 0.1], "left": [0, 0], "right": [0, float("nan")]},
                {"y": [0.2, 0.1], "left": [0, 0], "right": [0]},
                {"y": ["a", "b"], "left": [0, 0], "right": [0, 0]}):
        with pytest.raises(ValueError, match="opening"):
            FrontOpening.from_json(bad)


@pytest.mark.parametrize("camera", [
    Camera(), Camera(ortho_height=3.0), Camera(ortho_height=1.6, image_size=(400, 400)),
    Camera(position=(0.1, 0.2, 2.5), target=(0.1, 0.2, 0.0)),
    Camera(projection="perspective", fov_deg=40.0, position=(0.0, 0.0, 3.0),
           ortho_height=2 * 3.0 * math.tan(math.radians(20.0))),
], ids=["front", "zoomed out", "zoomed in, 400 px", "shifted", "perspective"])
def test_an_edit_s_front_view_gives_the_front_edges_in_garment_space(jackets, camera):
    """However the person framed the front view, the front edges it shows are read where
    they lie on the garment: within two pixels of the training framing's reading, and down to
    its hem (a perspective view, read as its orthographic twin, sees the back hem through the
    gap a little higher; the strip runs on past the hem either way)."""
    garment, sketch = jackets[0]
    expected = read_front_opening(sketch)
    view = render_sketch(garment.vertices, garment.faces, camera)
    opening = read_front_opening_in_view(sketch_ink(view, camera), camera)
    assert opening is not None
    middle = (opening.y < 0.3) & (opening.y > -0.3)
    for side in ("left", "right"):
        at = np.interp(opening.y[middle], expected.y[::-1], getattr(expected, side)[::-1])
        np.testing.assert_allclose(getattr(opening, side)[middle], at, atol=0.016)
    hem = 0.05 if camera.is_perspective else 0.015
    assert opening.y[-1] == pytest.approx(expected.y[-1], abs=hem)


def test_views_that_do_not_face_the_front_give_no_opening(jackets):
    garment, _ = jackets[0]
    for camera in (azimuth_camera(30.0), Camera(up=(0.5, 0.866, 0.0)), azimuth_camera(180.0)):
        view = render_sketch(garment.vertices, garment.faces, camera)
        assert read_front_opening_in_view(sketch_ink(view, camera), camera) is None
    assert read_front_opening_in_view(np.zeros((0, 2)), Camera()) is None


def test_an_opening_moves_as_far_as_its_drawn_edges_moved():
    y = np.array([0.4, 0.0, -0.4])
    opening = FrontOpening(y, np.full(3, -0.03), np.full(3, 0.03))
    shown = FrontOpening(y, np.full(3, -0.04), np.full(3, 0.04))  # the cut's edges, as drawn
    drawn = FrontOpening(np.array([0.3, -0.5]), np.array([-0.06, -0.04]), np.array([0.05, 0.04]))
    moved = moved_opening(opening, drawn, shown)
    np.testing.assert_allclose(moved.y, drawn.y)
    np.testing.assert_allclose(moved.left, [-0.05, -0.03])
    np.testing.assert_allclose(moved.right, [0.04, 0.03])
    # Nothing shown (a closed jacket drawn open), or no opening yet: the drawn edges.
    assert moved_opening(None, drawn, shown) is drawn
    assert moved_opening(opening, drawn, None) is drawn
    # Edges drawn across each other close the strip to its middle, never past it.
    crossed = moved_opening(opening, FrontOpening(y, np.full(3, 0.02), np.full(3, -0.02)), shown)
    assert (crossed.left <= crossed.right).all()
    # A neckline (closed) moves alike and stays closed; a neckline and a jacket's front edges
    # are not moved by each other: the drawn one is taken as it is.
    close = {"closed": True}
    neck, neck_shown, neck_drawn = (FrontOpening(o.y, o.left, o.right, **close)
                                    for o in (opening, shown, drawn))
    moved_neck = moved_opening(neck, neck_drawn, neck_shown)
    assert moved_neck.closed
    np.testing.assert_allclose(moved_neck.left, moved.left)
    assert moved_opening(opening, neck_drawn, shown) is neck_drawn
    assert moved_opening(neck, drawn, shown) is drawn
