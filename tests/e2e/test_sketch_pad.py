"""The Sketch Pad, pixel by pixel, in a real browser: what each tool puts on the page, undo and
redo, keyboard shortcuts, mouse, pen and touch, and that an error loses nothing drawn.

The server's model is not needed here: Save's request is answered by a stand-in route.
"""

from __future__ import annotations

import base64
import io
import json

import numpy as np
import pytest
from app_driver import LINE, PAD, decode, draw, pad_pixels, page_to_screen
from PIL import Image
from playwright.sync_api import Page, Route, expect


def dark(pixels: np.ndarray) -> np.ndarray:
    return pixels < 128


def test_a_mouse_stroke_is_dark_ink_on_a_white_page(page: Page) -> None:
    draw(page, [LINE])
    pixels = pad_pixels(page)
    assert pixels.shape == (512, 512)
    assert dark(pixels[256, 140:372]).all(), "the stroke is not where the mouse went"
    assert 2 <= dark(pixels[:, 256]).sum() <= 6, "a 3 px brush drew a line of another width"
    assert pixels[:200].min() == 255 and pixels[312:].min() == 255, "ink away from the stroke"


def test_stroke_width_follows_the_slider_and_the_bracket_keys(page: Page) -> None:
    page.get_by_label("Width").fill("20")
    draw(page, [LINE])
    assert 18 <= dark(pad_pixels(page)[:, 256]).sum() <= 22
    page.keyboard.press("[")
    expect(page.get_by_label("Width")).to_have_value("19")


def test_eraser_undo_redo_and_clear_from_the_keyboard(page: Page) -> None:
    draw(page, [LINE])
    page.keyboard.press("e")
    expect(page.get_by_role("button", name="Eraser")).to_have_attribute("aria-pressed", "true")
    expect(page.get_by_role("button", name="Brush")).to_have_attribute("aria-pressed", "false")
    draw(page, [[(0.5, 0.4), (0.5, 0.6)]])
    erased = pad_pixels(page)
    assert not dark(erased[250:263, 250:263]).any(), "the eraser left ink"
    assert dark(erased[256, 140:200]).all(), "the eraser removed ink it did not touch"

    page.keyboard.press("Control+z")
    assert dark(pad_pixels(page)[256, 140:372]).all(), "undo did not bring the ink back"
    page.keyboard.press("Control+Shift+z")
    assert not dark(pad_pixels(page)[250:263, 250:263]).any(), "redo did not erase again"

    page.keyboard.press("Delete")
    assert pad_pixels(page).min() == 255, "Clear left ink"
    expect(page.get_by_role("button", name="Save", exact=True)).to_be_disabled()
    page.keyboard.press("Control+z")
    assert dark(pad_pixels(page)[256, 140:200]).all(), "Clear could not be undone"
    page.keyboard.press("b")
    expect(page.get_by_role("button", name="Brush")).to_have_attribute("aria-pressed", "true")


def test_pen_and_touch_draw_too(browser, server: str) -> None:
    context = browser.new_context(viewport={"width": 1280, "height": 800}, has_touch=True)
    page = context.new_page()
    page.goto(server)
    page.locator(PAD).wait_for()
    cdp = context.new_cdp_session(page)
    x0, y = page_to_screen(page, 0.2, 0.3)
    x1, _ = page_to_screen(page, 0.8, 0.3)
    for kind, x in (("mousePressed", x0), ("mouseMoved", (x0 + x1) / 2), ("mouseMoved", x1),
                    ("mouseReleased", x1)):
        cdp.send("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y, "button": "left",
                                              "buttons": 0 if kind == "mouseReleased" else 1,
                                              "clickCount": 1, "pointerType": "pen"})
    _, y2 = page_to_screen(page, 0.5, 0.7)
    for kind, x in (("touchStart", x0), ("touchMove", (x0 + x1) / 2), ("touchMove", x1),
                    ("touchEnd", x1)):
        points = [] if kind == "touchEnd" else [{"x": x, "y": y2}]
        cdp.send("Input.dispatchTouchEvent", {"type": kind, "touchPoints": points})
    pixels = pad_pixels(page)
    context.close()
    assert dark(pixels[154, 120:390]).all(), "the pen did not draw"
    assert dark(pixels[358, 120:390]).all(), "touch did not draw"


def test_a_failed_save_says_why_and_keeps_the_drawing(page: Page,
                                                      console_errors: list[str]) -> None:
    sent: list[str] = []

    def refuse(route: Route) -> None:
        sent.append(route.request.post_data_json["sketch"])
        route.fulfill(status=422, content_type="application/json", body=json.dumps(
            {"error": {"code": "no_surface", "message": "no garment surface could be "
                       "extracted from this sketch; try a clearer drawing"}}))

    page.route("**/api/garments", refuse)
    draw(page, [LINE])
    before = pad_pixels(page)
    page.get_by_role("button", name="Save", exact=True).click()
    expect(page.get_by_role("alert")).to_contain_text(
        "Generating the garment failed. No garment surface could be extracted "
        "from this sketch; try a clearer drawing.")
    np.testing.assert_array_equal(pad_pixels(page), before)
    np.testing.assert_array_equal(np.asarray(decode(sent[0]).convert("L")), before)
    expect(page.get_by_role("button", name="Save", exact=True)).to_be_enabled()
    page.get_by_role("button", name="Dismiss").click()
    expect(page.get_by_role("alert")).to_have_count(0)
    assert all("422" in error for error in console_errors)
    console_errors.clear()


@pytest.mark.parametrize("status", [0, 503])
def test_an_unreachable_or_busy_server_is_explained(page: Page, console_errors: list[str],
                                                    status: int) -> None:
    if status == 0:
        page.route("**/api/garments", lambda route: route.abort("connectionrefused"))
        expected = "The server could not be reached"
    else:
        page.route("**/api/garments", lambda route: route.fulfill(
            status=503, content_type="application/json", headers={"Retry-After": "5"},
            body=json.dumps({"error": {"code": "busy", "message": "the server is busy"}})))
        expected = "The server is busy. Please try again in a moment."
    draw(page, [LINE])
    page.get_by_role("button", name="Save", exact=True).click()
    expect(page.get_by_role("alert")).to_contain_text(expected)
    assert dark(pad_pixels(page)[256, 140:372]).all()
    console_errors.clear()


def png_of(pixels: np.ndarray) -> bytes:
    out = io.BytesIO()
    Image.fromarray(pixels).save(out, format="PNG")
    return out.getvalue()


def test_decode_reads_what_the_pad_sends() -> None:
    pixels = np.full((4, 6), 255, np.uint8)
    pixels[1, 2] = 0
    url = "data:image/png;base64," + base64.b64encode(png_of(pixels)).decode()
    np.testing.assert_array_equal(np.asarray(decode(url)), pixels)


def test_a_reload_brings_the_drawing_back_with_its_undo_and_redo(page: Page) -> None:
    """Nothing drawn is lost to a reload: the page comes back as drawn (Save ready), Undo and
    Redo go on from where they were, Follow my lines is as it was set; a cleared page comes
    back clear, and Undo brings back what the Clear took."""
    draw(page, [LINE])
    one = pad_pixels(page)
    draw(page, [[(x, y + 0.2) for x, y in LINE]])
    two = pad_pixels(page)
    page.keyboard.press("Control+z")
    np.testing.assert_array_equal(pad_pixels(page), one)
    page.get_by_label("Follow my lines").check()
    page.reload()
    page.get_by_role("button", name="Brush").wait_for()
    expect(page.get_by_role("button", name="Save", exact=True)).to_be_enabled()
    np.testing.assert_array_equal(pad_pixels(page), one)
    expect(page.get_by_label("Follow my lines")).to_be_checked()
    page.keyboard.press("Control+Shift+z")
    np.testing.assert_array_equal(pad_pixels(page), two)
    page.keyboard.press("Control+z")
    page.keyboard.press("Control+z")
    assert pad_pixels(page).min() == 255, "undo did not go back through the strokes"
    page.keyboard.press("Control+y")
    page.keyboard.press("Control+y")
    np.testing.assert_array_equal(pad_pixels(page), two)

    page.keyboard.press("Delete")
    page.reload()
    page.get_by_role("button", name="Brush").wait_for()
    assert pad_pixels(page).min() == 255, "a cleared page came back with ink"
    expect(page.get_by_role("button", name="Save", exact=True)).to_be_disabled()
    page.keyboard.press("Control+z")
    np.testing.assert_array_equal(pad_pixels(page), two)


def test_mirror_draws_each_stroke_on_both_sides_of_the_page_s_middle(page: Page) -> None:
    """With Mirror on (M), a stroke on one half of the page is drawn on the other too: the
    page is symmetric about its middle, and one Undo takes both lines off."""
    page.keyboard.press("m")
    expect(page.get_by_role("button", name="Mirror")).to_have_attribute("aria-pressed", "true")
    draw(page, [[(0.2, 0.3), (0.35, 0.6), (0.3, 0.8)]])
    ink = pad_pixels(page) < 128
    left, right = ink[:, :ink.shape[1] // 2], ink[:, ink.shape[1] // 2:]
    assert left.sum() > 200 and right.sum() > 200, "the stroke was not mirrored"
    overlap = (left & right[:, ::-1]).sum() / left.sum()
    assert overlap > 0.9, f"the two halves differ: {overlap:.2f} of the ink matches"
    page.keyboard.press("Control+z")
    assert pad_pixels(page).min() == 255, "one Undo did not take both lines off"
    page.get_by_role("button", name="Mirror").click()  # off again: drawn once
    draw(page, [[(0.2, 0.3), (0.35, 0.6), (0.3, 0.8)]])
    ink = pad_pixels(page) < 128
    assert ink[:, :ink.shape[1] // 2].sum() > 200 and not ink[:, ink.shape[1] // 2:].any()
