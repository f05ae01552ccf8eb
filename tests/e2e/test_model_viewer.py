"""The Model Viewer, pixel by pixel, in a real browser (WebGL through SwiftShader): framing,
double-sided lighting of open surfaces, turning and zooming, and the camera that Capture sends.

A stand-in API answers with small meshes made here, so these tests need no model.
"""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest
import trimesh
from app_driver import LINE, VIEWER, draw, garment_mask, pad_pixels, viewer_pixels, wait_for_version
from PIL import Image
from playwright.sync_api import Page, Route

# An open square (one sheet, one boundary loop) in the plane z = 0, facing +z.
SQUARE = np.array([[-0.5, -0.5, 0], [0.5, -0.5, 0], [0.5, 0.5, 0], [-0.5, 0.5, 0]])
SQUARE_FACES = np.array([[0, 1, 2], [0, 2, 3]])


def glb_of(vertices: np.ndarray) -> bytes:
    return trimesh.Trimesh(vertices, SQUARE_FACES, process=False).export(file_type="glb")


def version_json(number: int) -> dict:
    files = {fmt: f"/api/garments/stand-in/mesh.{fmt}?version={number}"
             for fmt in ("obj", "glb", "ply")}
    stats = {"vertices": 4, "faces": 2, "boundary_loops": 1, "components": 1, "area": 1.0}
    return {"id": "stand-in", "version": number, "created": "2026-01-01T00:00:00+00:00",
            "source": "sketch", "resolution": 128, "stats": stats, "timings": {},
            "files": files}


def contour_png(width: int, height: int) -> bytes:
    pixels = np.full((height, width), 255, np.uint8)
    pixels[height // 4: 3 * height // 4, width // 3] = 0
    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format="PNG")
    return out.getvalue()


def serve_stand_in(page: Page, vertices: np.ndarray) -> list[dict]:
    """Answers create, mesh and capture like the real API; returns the captures' bodies."""
    captures: list[dict] = []

    def capture(route: Route) -> None:
        body = route.request.post_data_json
        captures.append(body)
        route.fulfill(content_type="image/png", body=contour_png(*body["camera"]["image_size"]))

    page.route("**/api/garments", lambda route: route.fulfill(
        status=201, content_type="application/json", body=json.dumps(version_json(1))))
    page.route("**/api/garments/stand-in/mesh.glb*", lambda route: route.fulfill(
        content_type="model/gltf-binary", body=glb_of(vertices)))
    page.route("**/api/garments/stand-in/capture", capture)
    return captures


def generate(page: Page, vertices: np.ndarray) -> list[dict]:
    captures = serve_stand_in(page, vertices)
    draw(page, [LINE])
    page.get_by_role("button", name="Save", exact=True).click()
    wait_for_version(page, 1)
    return captures


def press(page: Page, key: str, times: int) -> None:
    page.locator(VIEWER).focus()
    for _ in range(times):
        page.keyboard.press(key)


@pytest.mark.parametrize("scale, offset", [(1.4, (0, 0, 0)), (0.2, (0.5, -0.3, 0.2))])
def test_a_new_garment_is_framed_in_front_view(page: Page, scale: float, offset) -> None:
    generate(page, SQUARE * scale + offset)
    mask = garment_mask(viewer_pixels(page))
    ys, xs = np.nonzero(mask)
    height, width = mask.shape
    assert abs(xs.mean() / width - 0.5) < 0.03 and abs(ys.mean() / height - 0.5) < 0.03
    assert 0.35 < (ys.max() - ys.min()) / height < 0.9, "the garment does not fill the view"
    # Seen from the front, the square's rows are as wide as its columns are tall.
    assert abs((xs.max() - xs.min()) - (ys.max() - ys.min())) < 0.03 * height


def test_an_open_surface_is_lit_from_both_sides_and_turns_and_zooms(page: Page) -> None:
    generate(page, SQUARE)
    front = viewer_pixels(page)
    front_area = garment_mask(front).mean()
    press(page, "ArrowRight", 9)  # 90 degrees: edge-on
    assert garment_mask(viewer_pixels(page)).mean() < 0.1 * front_area
    press(page, "ArrowRight", 9)  # 180 degrees: from behind
    back = viewer_pixels(page)
    back_mask = garment_mask(back)
    assert back_mask.mean() > 0.9 * front_area, "the back of an open surface is not drawn"
    assert back[back_mask].mean() > 80, "the back of the surface is unlit"
    assert front[garment_mask(front)].mean() > 80, "the front of the surface is unlit"

    page.mouse.move(*center(page))
    page.mouse.wheel(0, -400)
    assert garment_mask(viewer_pixels(page)).mean() > 1.2 * back_mask.mean(), "scroll did not zoom"
    press(page, "Home", 1)
    np.testing.assert_allclose(garment_mask(viewer_pixels(page)).mean(), front_area, rtol=0.02)


def test_front_and_side_views_by_button_and_key_face_the_garment_square_on(page: Page) -> None:
    captures = generate(page, SQUARE)
    front_area = garment_mask(viewer_pixels(page)).mean()
    press(page, "ArrowLeft", 3)
    page.get_by_role("button", name="Side").click()
    assert garment_mask(viewer_pixels(page)).mean() < 0.1 * front_area, "the side is not edge-on"
    page.get_by_role("button", name="Capture").click()
    page.get_by_text("Save edits the garment").wait_for()
    x, y, z = np.subtract(captures[-1]["camera"]["position"], captures[-1]["camera"]["target"])
    assert x > 0 and abs(y) < 1e-6 and abs(z) < 1e-6 * x, "the side view is not azimuth 90"
    page.get_by_role("button", name="Front").click()
    np.testing.assert_allclose(garment_mask(viewer_pixels(page)).mean(), front_area, rtol=0.02)
    press(page, "End", 1)
    assert garment_mask(viewer_pixels(page)).mean() < 0.1 * front_area
    press(page, "Home", 1)
    np.testing.assert_allclose(garment_mask(viewer_pixels(page)).mean(), front_area, rtol=0.02)


def center(page: Page) -> tuple[float, float]:
    box = page.locator(VIEWER).bounding_box()
    return box["x"] + box["width"] / 2, box["y"] + box["height"] / 2


def test_capture_sends_the_camera_on_screen_and_the_pad_shows_the_contour(page: Page) -> None:
    captures = generate(page, SQUARE)
    press(page, "ArrowRight", 9)
    page.get_by_role("button", name="Capture").click()
    page.get_by_text("Save edits the garment").wait_for()
    camera = captures[-1]["camera"]
    assert set(camera) == {"position", "target", "up", "projection", "ortho_height", "fov_deg",
                           "image_size"}
    assert camera["projection"] == "perspective" and camera["up"] == [0, 1, 0]
    x, y, z = np.subtract(camera["position"], camera["target"])
    assert x > 0 and abs(y) < 1e-6 and abs(z) < 1e-6 * x, f"not turned 90 degrees: {camera}"
    np.testing.assert_allclose(camera["target"], [0, 0, 0], atol=1e-6)
    distance = float(np.hypot(x, z))
    assert camera["ortho_height"] == pytest.approx(
        2 * distance * math.tan(math.radians(camera["fov_deg"]) / 2))
    box = page.locator(VIEWER).bounding_box()
    width, height = camera["image_size"]
    assert max(width, height) == 512
    assert width / height == pytest.approx(box["width"] / box["height"], rel=0.01)

    expected = np.asarray(Image.open(io.BytesIO(contour_png(width, height))))
    np.testing.assert_array_equal(pad_pixels(page), expected)

    press(page, "+", 1)
    with page.expect_request("**/capture") as zoomed_capture:
        page.get_by_role("button", name="Capture").click()
    zoomed = zoomed_capture.value.post_data_json["camera"]
    assert np.linalg.norm(np.subtract(zoomed["position"], zoomed["target"])) == pytest.approx(
        distance / 1.15)
