"""The silhouette warp: a garment's front silhouette bent onto the sketch's, depth kept."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.preprocess import prepare_sketch
from sketch2cloth.sketch.silhouette import filled_silhouette
from sketch2cloth.warp import (
    GRID,
    MAX_RATIO,
    SilhouetteWarp,
    WarpError,
    _front_silhouette,
    silhouette_warp,
)

FRONT = azimuth_camera(0)


def tube(top: float, bottom: float, around: int = 96, rings: int = 48,
         sleeve: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """An open tube from y = 0.8 (radius ``top``) to y = -0.8 (``bottom``), like a skirt; a
    ``sleeve`` > 0 pushes its sides out by that much over y in [0.3, 0.5]."""
    t = np.linspace(0, 2 * np.pi, around, endpoint=False)
    y = np.linspace(0.8, -0.8, rings + 1)
    tt, yy = np.meshgrid(t, y)
    radius = top + (bottom - top) * (0.8 - yy) / 1.6
    x = radius * np.sin(tt)
    x = x + np.sign(x) * sleeve * ((yy > 0.3) & (yy < 0.5))
    v = np.stack([x, yy, radius * np.cos(tt)], axis=-1).reshape(-1, 3)
    j, i = np.meshgrid(np.arange(rings), np.arange(around), indexing="ij")
    a = j * around + i
    b = j * around + (i + 1) % around
    f = np.concatenate([np.stack([a, b, b + around], -1),
                        np.stack([a, b + around, a + around], -1)]).reshape(-1, 3)
    return v, f


def sketch_of(mesh) -> np.ndarray:
    return prepare_sketch(render_sketch(*mesh, FRONT))


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / (a | b).sum())


def test_a_mesh_that_draws_the_sketch_stays_where_it_is():
    mesh = tube(0.33, 0.48)
    warp = silhouette_warp(*mesh, sketch_of(mesh))
    moved = warp.apply(mesh[0])
    assert np.abs(moved - mesh[0]).max() < 1.5 / FRONT.pixel_scale()  # within 1.5 pixels


def test_a_tube_is_bent_onto_a_drawn_flare_and_keeps_its_depth():
    """A straight skirt drawn flared: the rows' widths follow the drawing, top narrower and
    hem wider, so the front silhouette nearly is the drawing's; depth and faces stay."""
    v, f = tube(0.4, 0.4)
    drawn = sketch_of(tube(0.33, 0.48))
    target = filled_silhouette(drawn > 0.5)
    warp = silhouette_warp(v, f, drawn)
    moved = warp.apply(v)
    assert iou(_front_silhouette(moved, f), target) > 0.97
    assert iou(_front_silhouette(v, f), target) < 0.93
    np.testing.assert_array_equal(moved[:, 2], v[:, 2])
    # The rims' widths, within 4 pixels (the maps are smoothed across rows, which at a
    # garment's ends averages in the rows inside it).
    top, hem = v[:, 1] > 0.75, v[:, 1] < -0.75
    assert np.ptp(moved[top, 0]) == pytest.approx(0.66, abs=0.03)
    assert np.ptp(moved[hem, 0]) == pytest.approx(0.96, abs=0.03)


def test_the_warp_never_folds_a_row_over_itself():
    """Along any row the warped x rises with x (and along any column y falls with y)."""
    v, f = tube(0.4, 0.4)
    warp = silhouette_warp(v, f, sketch_of(tube(0.3, 0.5)))
    xs = np.linspace(-1, 1, 401)
    for y in np.linspace(-0.95, 0.95, 39):
        points = np.stack([xs, np.full_like(xs, y), np.zeros_like(xs)], axis=1)
        assert np.all(np.diff(warp.apply(points)[:, 0]) > 0)
        column = np.stack([np.full_like(xs, y), xs, np.zeros_like(xs)], axis=1)
        assert np.all(np.diff(warp.apply(column)[:, 1]) > 0)


def test_a_row_drawn_unlike_the_mesh_is_not_matched():
    """Sleeves drawn straight out where the tube has none: those rows are far wider than the
    mesh's (beyond ``MAX_RATIO``), so the tube is not stretched out into them."""
    import cv2

    v, f = tube(0.4, 0.4)
    image = render_sketch(v, f, FRONT).copy()
    (left, top), (right, bottom) = FRONT.project(np.array([[-0.65, 0.5, 0], [0.65, 0.3, 0]]))[0]
    cv2.rectangle(image, (int(left), int(top)), (int(right), int(bottom)), 0, 2)
    assert 1.3 / 0.8 > MAX_RATIO
    moved = silhouette_warp(v, f, prepare_sketch(image)).apply(v)
    assert np.abs(moved - v).max() < 2 / FRONT.pixel_scale()


def test_a_warp_inverts_and_reads_back_exactly():
    v, f = tube(0.4, 0.4)
    warp = silhouette_warp(v, f, sketch_of(tube(0.3, 0.5)))
    assert warp.largest_shift() > 0.05
    points = torch.from_numpy(np.random.default_rng(0).uniform(-0.9, 0.9, (2000, 3)))
    np.testing.assert_allclose(warp.invert_points(warp.apply_points(points)), points,
                               atol=1e-6)
    back = SilhouetteWarp.from_json(json.loads(json.dumps(warp.to_json())))
    np.testing.assert_array_equal(back.apply(v), warp.apply(v))
    # The inverse carries gradients (edits differentiate through it).
    p = points[:5].clone().requires_grad_(True)
    warp.invert_points(p).sum().backward()
    assert p.grad is not None and torch.isfinite(p.grad).all()


def test_an_edit_s_stretched_decoder_maps_each_query_s_points_as_they_are_now():
    """The decoder an edit queries sees the field through the stretch and the warp; it keeps
    the last points' map for the steps that query the same probes with each new code, and
    must never hand that map to other points: new points, the same ones changed in place,
    or points that carry gradients."""
    from sketch2cloth.pipeline import _StretchedDecoder

    class Identity:
        def prepare(self, z):
            return z

        def query(self, state, points):
            return points

    v, f = tube(0.4, 0.4)
    warp = silhouette_warp(v, f, sketch_of(tube(0.3, 0.5)))
    scale, offset = np.array([1.1, 0.9, 1.0]), np.array([0.01, -0.02, 0.0])
    decoder = _StretchedDecoder(Identity(), scale, offset, warp)

    def truth(points):
        return ((warp.invert_points(points.double()) - torch.from_numpy(offset))
                / torch.from_numpy(scale)).float()

    probes = torch.from_numpy(np.random.default_rng(1).uniform(-0.8, 0.8, (300, 3))).float()
    first = decoder.query(None, probes[None])
    assert decoder.query(None, probes[None]) is first  # the same probes: the map is kept
    np.testing.assert_allclose(first[0], truth(probes), atol=1e-5)
    probes.add_(0.03)  # the same tensor, changed in place
    np.testing.assert_allclose(decoder.query(None, probes[None])[0], truth(probes), atol=1e-5)
    other = probes + 0.05
    np.testing.assert_allclose(decoder.query(None, other[None])[0], truth(other), atol=1e-5)
    moving = probes.clone().requires_grad_(True)
    decoder.query(None, moving[None]).sum().backward()
    assert moving.grad is not None and torch.isfinite(moving.grad).all()


@pytest.mark.parametrize("bad", [None, 3, {"grid": 32, "dx": "", "dy": ""},
                                 {"grid": GRID, "dx": "not base64!", "dy": ""},
                                 {"grid": GRID, "dx": "AAAA", "dy": "AAAA"}])
def test_a_broken_stored_warp_is_refused_clearly(bad):
    with pytest.raises(WarpError, match="warp"):
        SilhouetteWarp.from_json(bad)


def test_a_warp_must_be_finite_and_the_grid_s_size():
    with pytest.raises(WarpError):
        SilhouetteWarp(np.zeros((GRID, GRID)), np.full((GRID, GRID), np.nan))
    with pytest.raises(WarpError):
        SilhouetteWarp(np.zeros((GRID, GRID)), np.zeros((GRID, GRID + 1)))
    identity = SilhouetteWarp.identity()
    v, _ = tube(0.4, 0.4)
    np.testing.assert_allclose(identity.apply(v), v, atol=1e-12)


def sheared(mesh, k: float) -> tuple[np.ndarray, np.ndarray]:
    """The mesh leaning over: x moved by k * y (a drawing tilted to the right at the top)."""
    v, f = mesh
    return v + np.stack([k * v[:, 1], 0 * v[:, 1], 0 * v[:, 1]], axis=1), f


def test_a_tilted_drawing_bends_the_widths_but_does_not_tilt_the_garment():
    """A flared skirt drawn leaning over, as doodles are: the warp takes the drawing's widths
    (top narrower, hem wider) but stays mirror-symmetric, so the rows keep their middle;
    unmirrored (``symmetric=False``) it leans the garment over with the drawing."""
    v, f = tube(0.4, 0.4)
    drawn = sketch_of(sheared(tube(0.33, 0.48), 0.1))
    top, hem = v[:, 1] > 0.6, v[:, 1] < -0.6
    upright = silhouette_warp(v, f, drawn).apply(v)
    assert np.ptp(upright[hem, 0]) - np.ptp(upright[top, 0]) > 0.2
    for ring in (top, hem):
        assert abs(upright[ring, 0].max() + upright[ring, 0].min()) < 2 / FRONT.pixel_scale()
    leaning = silhouette_warp(v, f, drawn, symmetric=False).apply(v)
    lean = (leaning[top, 0].max() + leaning[top, 0].min()) / 2
    assert lean > 0.04

