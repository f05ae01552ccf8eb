"""Editing by sketch: capture, the contour points, the latent optimisation, the CLI.

The optimisation is checked twice: on an analytic field whose two-number code is an open tube's
radius and height (so the right answer is known exactly), and on the shipped model with an edit
pair of the benchmark's kind (garment A's front view replaced by a longer-sleeved garment B's).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from sketch2cloth.edit.contour import (
    EditInputError,
    contour_samples,
    image_chamfer,
    lines_left_out,
    placed_view,
    sketch_ink,
    unproject,
)
from sketch2cloth.edit.optimize import (
    EditSettings,
    EditSettingsError,
    LatentPrior,
    chamfer_2d,
    edit_latent,
    project_points,
    topology_of,
)
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.geometry.distance import unsigned_distance
from sketch2cloth.pipeline import DEFAULT_CHECKPOINT, Pipeline
from sketch2cloth.render.camera import Camera, azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.preprocess import BlankSketchError, SketchError

REPO = Path(__file__).resolve().parents[1]
PERSPECTIVE = Camera(position=(0.9, 0.4, 2.3), projection="perspective", fov_deg=40.0,
                     image_size=(320, 240))
CAMERAS = [azimuth_camera(0.0), azimuth_camera(40.0, image_size=(200, 300)), PERSPECTIVE]


# ------------------------------------------------------------------ an analytic garment


def tube_mesh(radius: float, half_height: float, n_theta: int = 96, n_y: int = 24):
    """An open tube around +y: (vertices (V, 3), faces (F, 3)), two boundary loops."""
    theta = np.linspace(0, 2 * np.pi, n_theta, endpoint=False)
    ys = np.linspace(-half_height, half_height, n_y)
    t, y = np.meshgrid(theta, ys)
    vertices = np.stack([radius * np.cos(t), y, radius * np.sin(t)], axis=-1).reshape(-1, 3)
    faces = []
    for j in range(n_y - 1):
        for i in range(n_theta):
            a, b = j * n_theta + i, j * n_theta + (i + 1) % n_theta
            c, d = a + n_theta, b + n_theta
            faces += [[a, c, b], [b, c, d]]
    return vertices, np.asarray(faces, dtype=np.int64)


def tube_shape(z) -> tuple[float, float]:
    """(radius, half height) of code z: both grow with their own code number."""
    return 0.3 + 0.1 * float(z[0]), 0.4 + 0.1 * float(z[1])


class TubeDecoder:
    """The exact UDF of ``tube_shape(z)``'s open tube, behind the decoder interface."""

    latent_dim = 2

    def prepare(self, z: torch.Tensor):
        return (z,)

    def query(self, state, points: torch.Tensor) -> torch.Tensor:
        z = state[0][:, None]
        radius, half = 0.3 + 0.1 * z[..., 0], 0.4 + 0.1 * z[..., 1]
        rho = torch.sqrt(points[..., 0] ** 2 + points[..., 2] ** 2 + 1e-12)
        radial = rho - radius
        over = (points[..., 1].abs() - half).clamp_min(0)
        return torch.sqrt(radial ** 2 + over ** 2 + 1e-12)


def tube_extract(z, resolution):
    return tube_mesh(*tube_shape(z))


TUBE_PRIOR = LatentPrior(np.zeros(2, np.float32), np.ones(2, np.float32), 3.0)


# ------------------------------------------------------------------ capture and contours


def test_chamfer_2d_matches_the_brute_force_min_in_value_and_gradient():
    gen = torch.Generator().manual_seed(3)
    a0, b = torch.rand(700, 2, generator=gen), torch.rand(300, 2, generator=gen)
    losses, grads = [], []
    for brute in (True, False):
        a = a0.clone().requires_grad_(True)
        if brute:
            d = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
            loss = d.min(dim=1).values.mean() + d.min(dim=0).values.mean()
        else:
            loss = chamfer_2d(a, b)
        (g,) = torch.autograd.grad(loss, a)
        losses.append(float(loss.detach()))
        grads.append(g)
    assert losses[1] == pytest.approx(losses[0], rel=1e-5)
    assert torch.allclose(grads[1], grads[0], atol=1e-7)
    assert chamfer_2d(b, b).item() == 0.0


@pytest.mark.parametrize("camera", CAMERAS, ids=["front", "azimuth40", "perspective"])
def test_capture_draws_the_silhouette_where_the_camera_projects_the_mesh(camera):
    """The captured sketch's outline lies on the projected silhouette, for either projection."""
    vertices, faces = tube_mesh(0.45, 0.5)
    image = render_sketch(vertices, faces, camera)
    ink = image < 128
    pixels, _ = camera.project(vertices)
    # The projected mesh's footprint, filled, then its boundary: what the outline must trace.
    footprint = np.zeros(ink.shape, np.uint8)
    hull = cv2.convexHull(np.round(pixels * 16).astype(np.int32))
    cv2.fillConvexPoly(footprint, hull, 1, lineType=cv2.LINE_8, shift=4)
    edge = footprint - cv2.erode(footprint, np.ones((3, 3), np.uint8))
    assert image_chamfer(ink & cv2.dilate(footprint, np.ones((5, 5))).astype(bool),
                         edge.astype(bool)) < 3.0
    assert not (ink & ~cv2.dilate(footprint, np.ones((5, 5), np.uint8)).astype(bool)).any()


@pytest.mark.parametrize("camera", CAMERAS, ids=["front", "azimuth40", "perspective"])
def test_contour_points_lie_on_the_surface_and_project_onto_the_strokes(camera):
    g = generate_garment("tshirt", 2)
    samples = contour_samples(g.vertices, g.faces, camera)
    ink = render_sketch(g.vertices, g.faces, camera) < 128
    pixels, _ = camera.project(samples.points)
    cols, rows = np.floor(pixels).astype(int).T
    near = cv2.dilate(ink.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    assert near[rows, cols].mean() > 0.99
    # On the surface (up to the float32 depth buffer).
    assert unsigned_distance(samples.points, g.vertices, g.faces).max() < 1e-4
    np.testing.assert_allclose(np.linalg.norm(samples.normals, axis=1), 1.0, atol=1e-6)
    edge = samples.on_boundary
    assert 0 < edge.sum() < len(samples)
    np.testing.assert_allclose(np.linalg.norm(samples.tangents[edge], axis=1), 1.0, atol=1e-6)
    assert np.abs((samples.tangents * samples.normals).sum(axis=1)).max() < 1e-6


def test_boundary_tangents_point_out_of_the_garment():
    vertices, faces = tube_mesh(0.4, 0.5)
    samples = contour_samples(vertices, faces, azimuth_camera(0.0))
    edge = samples.on_boundary
    # The tube's rims are at y = +-0.5: outward is +y at the top, -y at the bottom.
    np.testing.assert_allclose(samples.tangents[edge, 1], np.sign(samples.points[edge, 1]),
                               atol=0.02)


@pytest.mark.parametrize("camera", CAMERAS, ids=["front", "azimuth40", "perspective"])
def test_unproject_inverts_project_and_torch_projection_matches(camera):
    points = np.random.default_rng(0).uniform(-0.8, 0.8, (50, 3))
    pixels, depth = camera.project(points)
    np.testing.assert_allclose(unproject(camera, pixels, depth), points, atol=1e-9)
    torch_pixels = project_points(torch.as_tensor(points), camera).numpy()
    np.testing.assert_allclose(torch_pixels, pixels, atol=1e-9)


def test_a_camera_that_sees_nothing_is_an_edit_input_error():
    g = generate_garment("skirt", 1)
    away = Camera(position=(0, 0, 2.5), target=(0, 0, 5))
    with pytest.raises(EditInputError, match="sees none"):
        contour_samples(g.vertices, g.faces, away)


def test_sketch_ink_reads_any_size_of_the_cameras_aspect_and_refuses_others():
    camera = azimuth_camera(0.0)
    g = generate_garment("skirt", 1)
    sketch = render_sketch(g.vertices, g.faces, azimuth_camera(0.0, image_size=(512, 512)))
    ink = sketch_ink(cv2.imencode(".png", sketch)[1].tobytes(), camera)
    assert ink.shape[1] == 2 and 0 <= ink.min() and ink.max() <= 256
    at_size = sketch_ink(render_sketch(g.vertices, g.faces, camera), camera)
    assert abs(len(ink) - len(at_size)) < 0.5 * len(at_size)
    with pytest.raises(SketchError, match="aspect"):
        sketch_ink(sketch[:, :300], camera)
    with pytest.raises(BlankSketchError):
        sketch_ink(np.full((256, 256), 255, np.uint8), camera)


def test_placed_view_puts_a_drawing_of_any_size_and_place_where_the_garment_lies():
    camera = azimuth_camera(90.0, image_size=(256, 192))
    page = np.full((300, 500), 255, np.uint8)
    cv2.rectangle(page, (40, 30), (139, 229), 0, 2)  # a 100 x 200 outline near a corner
    placed = placed_view(page, camera, 120.0, (150.0, 90.0))
    assert placed.shape == (192, 256) and placed.dtype == np.uint8
    rows, cols = np.nonzero(placed < 128)
    assert abs((rows.max() - rows.min() + 1) - 120) <= 1
    assert abs((cols.max() - cols.min() + 1) - 60) <= 2  # the aspect kept
    assert abs((rows.min() + rows.max() + 1) / 2 - 90) <= 1
    assert abs((cols.min() + cols.max() + 1) / 2 - 150) <= 1
    assert placed[90, 150] == 255  # an outline stays an outline: its inside is paper
    # Ink the frame cuts off is dropped, not wrapped round or an error.
    edge = placed_view(page, camera, 120.0, (250.0, 90.0))
    assert (edge < 128).any() and not (edge[:, :150] < 128).any()
    with pytest.raises(BlankSketchError):
        placed_view(np.full((64, 64), 255, np.uint8), camera, 120.0, (128.0, 96.0))
    with pytest.raises(SketchError, match="positive"):
        placed_view(page, camera, 0.0, (128.0, 96.0))
    with pytest.raises(SketchError):
        placed_view(b"not an image", camera, 120.0, (128.0, 96.0))


def test_image_chamfer_is_zero_for_equal_sketches_and_grows_with_a_shift():
    image = np.full((100, 100), 255, np.uint8)
    cv2.circle(image, (50, 50), 30, 0, 2)
    assert image_chamfer(image, image) == 0.0
    shifted = np.roll(image, 4, axis=1)
    assert 2.0 < image_chamfer(image, shifted) < 8.0
    assert image_chamfer(image, np.roll(image, 8, axis=1)) > image_chamfer(image, shifted)


# ------------------------------------------------------------------ the optimisation


def _tube_edit(z0, z_target, camera, **settings):
    target = render_sketch(*tube_mesh(*tube_shape(z_target)), camera)
    ink = sketch_ink(target, camera)
    return edit_latent(TubeDecoder(), tube_extract, np.asarray(z0, np.float32), ink, camera,
                       TUBE_PRIOR, EditSettings(anchor=0.0, **settings))


@pytest.mark.parametrize("camera", [azimuth_camera(0.0), PERSPECTIVE], ids=["ortho", "persp"])
def test_a_wider_contour_widens_the_tube(camera):
    result = _tube_edit([0.0, 0.0], [1.0, 0.0], camera)
    radius, half = tube_shape(result.latent)
    assert result.changed and result.fit < 0.5 * result.start_fit
    assert radius == pytest.approx(0.4, abs=0.03)
    assert half == pytest.approx(0.4, abs=0.04)


def test_a_longer_contour_lengthens_the_tube_through_its_boundary():
    """Only the rims can tell a taller tube: the boundary's outward reach moves the code."""
    result = _tube_edit([0.0, 0.0], [0.0, 1.5], azimuth_camera(0.0))
    radius, half = tube_shape(result.latent)
    assert result.fit < 0.5 * result.start_fit
    assert half == pytest.approx(0.55, abs=0.04)
    assert radius == pytest.approx(0.3, abs=0.03)


def test_the_anchor_and_the_prior_hold_the_code_near_its_start():
    camera = azimuth_camera(0.0)
    target = render_sketch(*tube_mesh(*tube_shape([3.0, 0.0])), camera)
    ink = sketch_ink(target, camera)
    free = edit_latent(TubeDecoder(), tube_extract, np.zeros(2, np.float32), ink, camera,
                       TUBE_PRIOR, EditSettings(anchor=0.0, prior=0.0))
    held = edit_latent(TubeDecoder(), tube_extract, np.zeros(2, np.float32), ink, camera,
                       LatentPrior(np.zeros(2, np.float32), np.ones(2, np.float32), 0.5),
                       EditSettings(anchor=0.0, prior=1.0))
    assert TUBE_PRIOR.radius_of(held.latent) < TUBE_PRIOR.radius_of(free.latent)


def test_an_edit_that_fits_nothing_better_keeps_the_garment():
    camera = azimuth_camera(0.0)
    result = _tube_edit([0.0, 0.0], [0.0, 0.0], camera, steps=4, rounds=2)
    assert not result.changed
    np.testing.assert_array_equal(result.latent, [0.0, 0.0])


def test_an_edit_that_would_change_the_openings_backs_off_to_a_code_that_keeps_them():
    """Past a radius code of 0.75 this garment's extraction caps the tube (2 loops -> 1)."""
    from sketch2cloth.extract.repair import boundary_rings, close_rings

    def capped_extract(z, resolution):
        vertices, faces = tube_mesh(*tube_shape(z))
        if float(z[0]) <= 0.75:
            return vertices, faces
        top = max(boundary_rings(faces), key=lambda r: vertices[r, 1].mean())
        return close_rings(vertices, faces, [top], vertices[top].mean(axis=0)[None])

    camera = azimuth_camera(0.0)
    ink = sketch_ink(render_sketch(*tube_mesh(*tube_shape([1.0, 0.0])), camera), camera)
    z0 = np.zeros(2, np.float32)
    reckless = edit_latent(TubeDecoder(), capped_extract, z0, ink, camera, TUBE_PRIOR,
                           EditSettings(anchor=0.0, backoff=()))
    assert reckless.latent[0] > 0.75 and topology_of(reckless.mesh[1]) == (1, 1)
    kept = edit_latent(TubeDecoder(), capped_extract, z0, ink, camera, TUBE_PRIOR,
                       EditSettings(anchor=0.0))
    assert 0.0 < kept.latent[0] <= 0.75 and topology_of(kept.mesh[1]) == (2, 1)
    assert kept.fit < kept.start_fit and kept.fit > reckless.fit


def oval_shape(z) -> tuple[float, float, float]:
    """(x radius, z radius, half height) of an oval tube: code 0 widens it and deepens it
    alike, code 1 deepens it only, so the front view alone cannot tell them apart."""
    return 0.3 + 0.1 * float(z[0]), 0.3 + 0.1 * float(z[0]) + 0.1 * float(z[1]), 0.4


class OvalDecoder(TubeDecoder):
    """The oval tube's field to first order (|f| / |grad f| of its implicit function)."""

    def query(self, state, points: torch.Tensor) -> torch.Tensor:
        z = state[0][:, None]
        rx, rz = 0.3 + 0.1 * z[..., 0], 0.3 + 0.1 * z[..., 0] + 0.1 * z[..., 1]
        x, y, w = points[..., 0], points[..., 1], points[..., 2]
        rho = torch.sqrt((x / rx) ** 2 + (w / rz) ** 2 + 1e-12)
        grad = torch.sqrt((x / rx ** 2) ** 2 + (w / rz ** 2) ** 2 + 1e-12) / rho
        over = (y.abs() - 0.4).clamp_min(0)
        return torch.sqrt(((rho - 1) / grad) ** 2 + over ** 2 + 1e-12)


def oval_extract(z, resolution):
    rx, rz, half = oval_shape(z)
    vertices, faces = tube_mesh(1.0, half)
    return vertices * [rx, 1.0, rz], faces


def test_holding_the_side_view_keeps_the_depth_a_front_view_cannot_see():
    """A wider front contour: alone, the fit widens the tube with the code that also deepens
    it; holding the side view, it undoes the depth with the code the front cannot see."""
    front, side = azimuth_camera(0.0), azimuth_camera(90.0)
    target = render_sketch(*oval_extract([1.0, -1.0], 0), front)  # wider, same depth
    ink = sketch_ink(target, front)
    z0 = np.zeros(2, np.float32)
    settings = EditSettings(anchor=0.0, steps=48)
    free = edit_latent(OvalDecoder(), oval_extract, z0, ink, front, TUBE_PRIOR, settings)
    held = edit_latent(OvalDecoder(), oval_extract, z0, ink, front, TUBE_PRIOR, settings,
                       hold=(side,))
    for result in (free, held):
        assert result.fit < 0.5 * result.start_fit
        assert oval_shape(result.latent)[0] == pytest.approx(0.4, abs=0.03)
    assert oval_shape(free.latent)[1] == pytest.approx(0.4, abs=0.03)
    assert oval_shape(held.latent)[1] == pytest.approx(0.3, abs=0.03)
    start_side = render_sketch(*oval_extract(z0, 0), side)
    assert image_chamfer(start_side, render_sketch(*held.mesh, side)) < \
        0.5 * image_chamfer(start_side, render_sketch(*free.mesh, side))


def test_a_hold_limit_backs_a_fit_off_until_the_held_view_stays_near_the_start():
    """Weighed nothing, the held side view lets the fit deepen the tube as it widens it; with a
    limit the result is a code part of the way back, its side within the limit and its front
    still nearer the sketch than the start's; a limit no share of the way keeps gives up."""
    front, side = azimuth_camera(0.0), azimuth_camera(90.0)
    target = render_sketch(*oval_extract([1.0, -1.0], 0), front)  # wider, same depth
    ink = sketch_ink(target, front)
    z0 = np.zeros(2, np.float32)
    start_side = render_sketch(*oval_extract(z0, 0), side)

    def run(limit):
        settings = EditSettings(anchor=0.0, steps=48, hold_weight=0.0, hold_limit=limit)
        result = edit_latent(OvalDecoder(), oval_extract, z0, ink, front, TUBE_PRIOR, settings,
                             hold=(side,))
        return result, image_chamfer(start_side, render_sketch(*result.mesh, side))

    free, free_moved = run(None)
    assert free.fit < 0.5 * free.start_fit and free_moved > 3.0
    assert free.to_json()["held"] == {"moved_px": round(free_moved, 3), "limited": False}
    limited, moved = run(free_moved / 3)
    assert moved <= free_moved / 3
    assert 0 < oval_shape(limited.latent)[0] - 0.3 < oval_shape(free.latent)[0] - 0.3
    assert limited.fit < limited.start_fit
    assert limited.to_json()["held"] == {"moved_px": round(moved, 3), "limited": True}
    stopped, moved = run(1e-3)
    assert not stopped.changed and moved == 0.0
    np.testing.assert_array_equal(stopped.latent, z0)
    assert stopped.to_json()["held"] == {"moved_px": 0.0, "limited": True}
    assert "held" not in edit_latent(OvalDecoder(), oval_extract, z0, ink, front, TUBE_PRIOR,
                                     EditSettings(steps=8)).to_json()


def sleeve_shape(z) -> tuple[float, float]:
    """(body radius, sleeve radius): an open tube and, in front of it, a thinner, shorter one
    (a sleeve seen over the body), each widened by its own code number."""
    return 0.3 + 0.1 * float(z[0]), 0.1 + 0.1 * float(z[1])


class SleeveDecoder(TubeDecoder):
    """The exact UDF of ``sleeve_shape(z)``'s two tubes."""

    def query(self, state, points: torch.Tensor) -> torch.Tensor:
        z = state[0][:, None]
        x, y, w = points[..., 0], points[..., 1], points[..., 2]

        def tube(radius, centre, half):
            rho = torch.sqrt(x ** 2 + (w - centre) ** 2 + 1e-12)
            over = (y.abs() - half).clamp_min(0)
            return torch.sqrt((rho - radius) ** 2 + over ** 2 + 1e-12)

        return torch.minimum(tube(0.3 + 0.1 * z[..., 0], 0.0, 0.4),
                             tube(0.1 + 0.1 * z[..., 1], 0.55, 0.25))


def sleeve_extract(z, resolution):
    body, sleeve = sleeve_shape(z)
    vertices, faces = tube_mesh(body, 0.4)
    arm, arm_faces = tube_mesh(sleeve, 0.25)
    return (np.concatenate([vertices, arm + [0.0, 0.0, 0.55]]),
            np.concatenate([faces, arm_faces + len(vertices)]))


def test_an_outline_redrawn_alone_keeps_the_lines_inside_it_where_they_were():
    """A person redraws a garment's outline wider and leaves the sleeve drawn over the body
    out: with ``keep_inside`` the body widens and the sleeve, whose lines lie far from every
    stroke, is kept as it was; taken as drawn, it swells toward the outline."""
    front = azimuth_camera(0.0)
    outline = render_sketch(*sleeve_extract([1.0, 0.0], 0), front, interior=False)
    ink = sketch_ink(outline, front)
    z0 = np.zeros(2, np.float32)

    def run(keep):
        return edit_latent(SleeveDecoder(), sleeve_extract, z0, ink, front, TUBE_PRIOR,
                           EditSettings(anchor=0.0, keep_inside=keep))

    kept, pulled = run(0.03), run(None)
    assert sleeve_shape(kept.latent)[0] == pytest.approx(0.4, abs=0.02)
    assert sleeve_shape(kept.latent)[1] == pytest.approx(0.1, abs=0.02)
    assert kept.fit < 0.5 * kept.start_fit
    assert sleeve_shape(pulled.latent)[1] > 0.18


def test_lines_left_out_are_the_inside_lines_no_stroke_lies_near():
    front = azimuth_camera(0.0)
    start = sleeve_extract(np.zeros(2), 0)
    full = render_sketch(*start, front) < 128
    outline = render_sketch(*start, front, interior=False) < 128
    left_out = lines_left_out(*start, front, outline, 8.0)
    # The sleeve's two sides and its rims, inside the body's outline, off it.
    assert left_out.sum() > 100 and not (left_out & outline).any()
    cols = np.nonzero(left_out)[1]
    assert np.abs(cols - 128).max() < 0.3 * 128  # the sleeve's x extent, not the body's
    # Drawn again (here: exactly), nothing is left out; a blank redraw leaves all out.
    assert not lines_left_out(*start, front, full, 8.0).any()
    assert lines_left_out(*start, front, np.zeros_like(full), 8.0).sum() >= left_out.sum()


def test_topology_of_counts_loops_and_components():
    vertices, faces = tube_mesh(0.3, 0.4)
    assert topology_of(faces) == (2, 1)
    two = np.concatenate([faces, faces + len(vertices)])
    assert topology_of(two) == (4, 2)


def test_edit_settings_are_checked():
    for bad in [{"steps": 0}, {"steps": 10_000}, {"lr": 0}, {"probe": 2.0}, {"anchor": -1},
                {"rounds": 0}, {"rounds": 5, "steps": 4}, {"round_resolution": 8},
                {"topology_margin": 0.5}, {"final_candidates": 9}, {"backoff": (1.5,)},
                {"hold_weight": -1.0}, {"hold_limit": 0.0}, {"hold_limit": -2.0},
                {"hold_limit": float("inf")}, {"hold_limit": "1"}, {"keep_inside": 0.0},
                {"keep_inside": True}, {"keep_inside": float("nan")}]:
        with pytest.raises(EditSettingsError):
            EditSettings(**bad)


def test_prior_from_codes_puts_most_training_codes_inside_its_radius():
    codes = np.random.default_rng(0).normal(0.5, 0.2, (400, 16))
    prior = LatentPrior.from_codes(codes)
    radii = np.array([prior.radius_of(c) for c in codes])
    assert (radii <= prior.radius + 1e-9).mean() == pytest.approx(0.95, abs=0.01)
    assert prior.radius_of(codes.mean(axis=0) + 5 * codes.std(axis=0)) > 4


# ------------------------------------------------------------------ the shipped model


@pytest.fixture(scope="module")
def pipeline():
    if not DEFAULT_CHECKPOINT.exists():
        pytest.skip("the shipped model is not in models/")
    return Pipeline.load()


def test_the_shipped_model_follows_a_longer_sleeve(pipeline):
    """An edit pair of the benchmark: the front view of a t-shirt with 12 cm longer sleeves."""
    front = azimuth_camera(0.0)
    a = generate_garment("tshirt", 50_000)
    b = generate_garment("tshirt", 50_000, params={
        **a.params, "sleeve_length_cm": a.params["sleeve_length_cm"] + 12.0})
    start = pipeline.generate(render_sketch(a.vertices, a.faces, front))
    target = render_sketch(b.vertices, b.faces, front)
    edited = pipeline.edit(start.latent, target, front, mesh=(start.vertices, start.faces))
    before = image_chamfer(target, render_sketch(start.vertices, start.faces, front))
    after = image_chamfer(target, render_sketch(edited.vertices, edited.faces, front))
    assert after < 0.5 * before
    assert edited.edit.fit == pytest.approx(after, rel=1e-6)
    assert topology_of(edited.faces)[1] == 1
    assert edited.timings["total"] > 0


def test_bad_edit_input_raises_before_any_work(pipeline):
    g = generate_garment("skirt", 4)
    front = azimuth_camera(0.0)
    z = pipeline.encode(render_sketch(g.vertices, g.faces, front))
    mesh = pipeline.mesh_from_latent(z, 64)
    sketch = render_sketch(mesh.vertices, mesh.faces, front)
    with pytest.raises(BlankSketchError):
        pipeline.edit(z, np.full((256, 256), 255, np.uint8), front)
    with pytest.raises(EditInputError):
        pipeline.edit(z, sketch, Camera(position=(0, 0, 2.5), target=(0, 0, 5)),
                      mesh=(mesh.vertices, mesh.faces))
    with pytest.raises(ValueError, match="latent"):
        pipeline.edit(np.full_like(z, np.nan), sketch, front)


def test_edit_command_writes_the_mesh_and_its_latent(tmp_path, pipeline):
    g = generate_garment("trousers", 2)
    front = azimuth_camera(0.0)
    z = pipeline.encode(render_sketch(g.vertices, g.faces, front))
    np.save(tmp_path / "a.latent.npy", z)
    mesh = pipeline.mesh_from_latent(z, 64)
    sketch = render_sketch(mesh.vertices, mesh.faces, front)
    sketch[200:] = 255  # shorter legs
    cv2.imwrite(str(tmp_path / "view.png"), sketch)
    command = [sys.executable, "-m", "sketch2cloth.cli", "edit", "--latent",
               str(tmp_path / "a.latent.npy"), "--sketch", str(tmp_path / "view.png"),
               "--camera", json.dumps(front.to_json()), "-o", str(tmp_path / "b.obj"),
               "--steps", "4", "--resolution", "64"]
    done = subprocess.run(command, capture_output=True, text=True, cwd=REPO, timeout=300,
                          env={"PYTHONPATH": str(REPO / "backend"), "OMP_NUM_THREADS": "1",
                               "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    line = json.loads(done.stdout.strip().splitlines()[-1])
    assert line["faces"] > 0 and line["edit"]["steps"] == 4
    assert np.load(tmp_path / "b.latent.npy").shape == z.shape
    assert (tmp_path / "b.obj").stat().st_size > 0
    bad = subprocess.run(command[:-4] + ["--steps", "0"], capture_output=True, text=True,
                         cwd=REPO, timeout=300, env={"PYTHONPATH": str(REPO / "backend"),
                                                     "PATH": "/usr/bin:/bin"})
    assert bad.returncode == 2 and "steps" in bad.stderr and "Traceback" not in bad.stderr

