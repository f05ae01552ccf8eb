"""Driving the web app the way a person does (mouse strokes, buttons) and reading its pixels."""

from __future__ import annotations

import base64
import io
from pathlib import Path

import numpy as np
from PIL import Image
from playwright.sync_api import Page

REPO = Path(__file__).resolve().parents[2]
PAD = "app-sketch-pad canvas"
VIEWER = "app-model-viewer canvas"

# A horizontal line across the middle of the page.
LINE = [(0.25, 0.5), (0.75, 0.5)]

# A front-view t-shirt like examples/tshirt.png, in fractions of the page: neckline, outline.
TSHIRT = [
    [(100, 62), (110, 72), (126, 76), (142, 72), (152, 62)],
    [(152, 62), (228, 76), (234, 116), (180, 112), (182, 186), (128, 190), (76, 186),
     (78, 112), (24, 118), (22, 78), (100, 62)],
]
TSHIRT = [[(x / 256, y / 256) for x, y in stroke] for stroke in TSHIRT]


def page_to_screen(page: Page, x: float, y: float) -> tuple[float, float]:
    """Screen position of the pad's page point (x, y) given in fractions of its width, height.

    The canvas shows its page with ``object-fit: contain``: scaled to fit, centred.
    """
    box = page.locator(PAD).bounding_box()
    assert box is not None, "the Sketch Pad's canvas is not on screen"
    width, height = page.locator(PAD).evaluate("c => [c.width, c.height]")
    scale = min(box["width"] / width, box["height"] / height)
    left = box["x"] + (box["width"] - width * scale) / 2
    top = box["y"] + (box["height"] - height * scale) / 2
    return left + x * width * scale, top + y * height * scale


def draw(page: Page, strokes: list[list[tuple[float, float]]], steps: int = 4) -> None:
    """Draws each stroke (page fractions) with the mouse's left button."""
    for stroke in strokes:
        page.mouse.move(*page_to_screen(page, *stroke[0]))
        page.mouse.down()
        for point in stroke[1:]:
            page.mouse.move(*page_to_screen(page, *point), steps=steps)
        page.mouse.up()


def drag(page: Page, selector: str, dx: float, dy: float, button: str = "left") -> None:
    """Drags across the middle of `selector` by (dx, dy) pixels with `button` held."""
    box = page.locator(selector).bounding_box()
    assert box is not None
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down(button=button)
    page.mouse.move(x + dx, y + dy, steps=12)
    page.mouse.up(button=button)


def decode(data_url: str) -> Image.Image:
    header, _, payload = data_url.partition(",")
    assert header == "data:image/png;base64", f"not a PNG data URL: {header[:40]}"
    return Image.open(io.BytesIO(base64.b64decode(payload)))


def settle(page: Page) -> None:
    """Waits two animation frames: Angular has then run the change detection (and the
    canvas repaints) that the last input scheduled."""
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")


def canvas_image(page: Page, selector: str) -> Image.Image:
    """What `selector`'s canvas holds once the app has settled, read back as PNG."""
    settle(page)
    return decode(page.locator(selector).evaluate("c => c.toDataURL('image/png')"))


def pad_pixels(page: Page) -> np.ndarray:
    """The Sketch Pad's page as (H, W) uint8 grey levels."""
    return np.asarray(canvas_image(page, PAD).convert("L"))


def viewer_pixels(page: Page) -> np.ndarray:
    """The Model Viewer's WebGL canvas as (H, W, 3) uint8 RGB."""
    return np.asarray(canvas_image(page, VIEWER).convert("RGB"))


def garment_mask(rgb: np.ndarray) -> np.ndarray:
    """(H, W) bool: pixels that differ clearly from the viewer's background (its corner)."""
    background = rgb[2, 2].astype(int)
    return np.abs(rgb.astype(int) - background).sum(axis=2) > 40


def wait_for_version(page: Page, version: int, timeout_s: float = 60) -> None:
    """Waits until the viewer draws garment version `version`; fails with the app's message if
    it shows an error instead."""
    shown = page.locator(f'{VIEWER}[data-version="{version}"]')
    alert = page.get_by_role("alert")
    shown.or_(alert).first.wait_for(timeout=timeout_s * 1000)
    assert not alert.is_visible(), f"the app shows an error: {alert.inner_text()!r}"
