"""The paper's whole interaction in a real browser against a real server with the shipped model:
draw -> Save -> a mesh -> turn it -> Capture -> redraw the contour -> Save -> an edited mesh ->
Save Model -> back and on through the versions -> a reload opens the garment again -> Reset.
"""

from __future__ import annotations

import io
import math
import os
import re
from pathlib import Path

import numpy as np
from app_driver import (
    REPO,
    TSHIRT,
    VIEWER,
    drag,
    draw,
    garment_mask,
    pad_pixels,
    viewer_pixels,
    wait_for_version,
)
from PIL import Image
from playwright.sync_api import Page, Request, expect

SCREENSHOTS = REPO / "docs" if os.environ.get("SKETCH2CLOTH_UPDATE_SCREENSHOTS") == "1" else None
EDIT_TIMEOUT_S = 120


def screenshot(page: Page, tmp_path: Path, name: str) -> None:
    """Keeps a screenshot with the test's files, and in docs/ when asked to update those."""
    page.mouse.move(0, 0)  # no hover highlight in the picture
    page.screenshot(path=tmp_path / name)
    if SCREENSHOTS is not None:
        page.screenshot(path=SCREENSHOTS / name)


def dark_box(pixels: np.ndarray) -> tuple[int, int, int, int]:
    """(x0, y0, x1, y1): the bounding box of the dark pixels of a grey image."""
    ys, xs = np.nonzero(pixels < 128)
    assert xs.size > 0, "the image has no dark pixel"
    return int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())


def parse_obj(text: str) -> tuple[int, list[list[int]]]:
    """(vertex count, faces as 1-based vertex indices) of an OBJ file."""
    vertices = 0
    faces = []
    for line in text.splitlines():
        if line.startswith("v "):
            assert len(line.split()) >= 4, f"bad vertex line {line!r}"
            vertices += 1
        elif line.startswith("f "):
            faces.append([int(item.split("/")[0]) for item in line.split()[1:]])
    return vertices, faces


def test_draw_generate_turn_capture_edit_download(page: Page, tmp_path: Path) -> None:
    posts: list[Request] = []
    page.on("request", lambda r: posts.append(r) if r.method == "POST" else None)

    # Draw a t-shirt with mouse strokes and Save: a garment is generated and shown.
    draw(page, TSHIRT)
    page.get_by_role("button", name="Save", exact=True).click()
    wait_for_version(page, 1)
    assert posts[-1].url.endswith("/api/garments")
    assert posts[-1].post_data_json["sketch"].startswith("data:image/png;base64,")
    front = viewer_pixels(page)
    assert garment_mask(front).mean() > 0.05, "the WebGL canvas shows no garment after Save"
    screenshot(page, tmp_path, "webapp.png")

    # Turn it with the right mouse button (the paper's binding): the picture changes.
    drag(page, VIEWER, 70, 0, button="right")
    turned = viewer_pixels(page)
    assert (garment_mask(turned) != garment_mask(front)).mean() > 0.01, "dragging did not turn it"

    # Capture: the viewer's camera goes to the server and its contour lands in the Sketch Pad.
    page.get_by_role("button", name="Capture").click()
    expect(page.get_by_text("Save edits the garment")).to_be_visible()
    capture = posts[-1]
    assert capture.url.endswith("/capture")
    camera = capture.post_data_json["camera"]
    assert camera["projection"] == "perspective"
    assert camera["up"] == [0, 1, 0]
    x, _, z = np.subtract(camera["position"], camera["target"])
    assert math.degrees(abs(math.atan2(x, z))) > 15, f"the camera was not turned: {camera}"
    box = page.locator(VIEWER).bounding_box()
    width, height = camera["image_size"]
    assert max(width, height) == 512
    assert abs(width / height - box["width"] / box["height"]) < 0.01
    contour = pad_pixels(page)
    assert contour.shape == (height, width), "the pad did not take the captured view's size"
    served = page.request.post(capture.url, data={"camera": camera})
    assert served.ok
    expected = np.asarray(Image.open(io.BytesIO(served.body())).convert("L"))
    assert (np.abs(contour.astype(int) - expected) > 64).mean() < 0.002, \
        "the pad does not show the captured contour"

    # Redraw part of it: erase the hem and continue the sides down to a longer one.
    x0, y0, x1, y1 = dark_box(contour)
    cut = y1 - 0.12 * (y1 - y0)
    page.get_by_role("button", name="Eraser").click()
    page.get_by_label("Width").fill("40")
    for y in np.arange(cut + 24, y1 + 24, 16):  # a 40 px eraser reaches 20 px either side
        draw(page, [[((x0 - 24) / width, y / height), ((x1 + 24) / width, y / height)]])
    sides = np.nonzero(pad_pixels(page)[int(cut)] < 128)[0]
    left, right, low = sides.min(), sides.max(), y1 + 0.12 * (y1 - y0)
    page.get_by_role("button", name="Brush").click()
    draw(page, [[(left / width, cut / height), (left / width, low / height),
                 (right / width, low / height), (right / width, cut / height)]])
    redrawn = pad_pixels(page)
    assert dark_box(redrawn)[3] > y1 + 0.1 * (y1 - y0), "the new hem is not on the pad"

    # Save again: this time the garment is edited from the captured view, and the mesh changes.
    page.get_by_role("button", name="Save", exact=True).click()
    progress = page.get_by_role("region", name="Model Viewer").get_by_role("status")
    expect(progress).to_contain_text(re.compile(r"Editing the garment… \d+\.\d s"))
    wait_for_version(page, 2, timeout_s=EDIT_TIMEOUT_S)
    expect(progress).to_have_text("")
    edit = posts[-1]
    assert edit.url.endswith("/edit")
    assert edit.post_data_json["camera"] == camera
    assert edit.post_data_json["sketch"].startswith("data:image/png;base64,")
    edited_version = edit.response().json()
    edited = viewer_pixels(page)
    assert (garment_mask(edited) != garment_mask(turned)).mean() > 0.002, "the mesh did not change"
    before, after = (edited_version["edit"]["chamfer_2d_px"][k] for k in ("before", "after"))
    expect(page.locator(".notice")).to_contain_text(f"within {after:.1f} px")
    expect(page.locator(".notice")).to_contain_text(f"was {before:.1f} px")
    screenshot(page, tmp_path, "webapp-edit.png")

    # Save Model downloads a valid OBJ of the version on show.
    page.get_by_label("Model file format").select_option("obj")
    with page.expect_download() as download:
        page.get_by_role("button", name="Save Model").click()
    assert download.value.suggested_filename.endswith("-v2.obj")
    vertices, faces = parse_obj(Path(download.value.path()).read_text())
    assert vertices == edited_version["stats"]["vertices"]
    assert len(faces) == edited_version["stats"]["faces"]
    indices = np.array(faces)
    assert indices.shape[1] == 3 and indices.min() >= 1 and indices.max() <= vertices

    # The versions: back to the first garment and on to the edit again, each made current.
    listed = page.get_by_label("Version", exact=True)
    expect(listed.locator("option")).to_have_text(["Version 1 of 2 (sketch)",
                                                   "Version 2 of 2 (edit of 1)"])
    expect(listed).to_have_value("2")
    expect(page.get_by_role("button", name="Next version")).to_be_disabled()
    page.get_by_role("button", name="Previous version").click()
    wait_for_version(page, 1)
    expect(listed).to_have_value("1")
    expect(page.get_by_role("button", name="Previous version")).to_be_disabled()
    page.get_by_role("button", name="Next version").click()
    wait_for_version(page, 2)
    assert [p.post_data_json for p in posts[-2:]] == [{"version": 1}, {"version": 2}]
    assert all(p.url.endswith(f"/garments/{edited_version['id']}/reset") for p in posts[-2:])
    page.locator(VIEWER).focus()  # and by Page Up / Page Down on the 3D view
    page.keyboard.press("PageUp")
    wait_for_version(page, 1)
    page.keyboard.press("PageDown")
    wait_for_version(page, 2)
    assert [p.post_data_json for p in posts[-2:]] == [{"version": 1}, {"version": 2}]
    listed.select_option("1")  # and by the list of versions
    wait_for_version(page, 1)
    listed.select_option("2")
    wait_for_version(page, 2)
    assert [p.post_data_json for p in posts[-2:]] == [{"version": 1}, {"version": 2}]

    # A reload of the page opens the same garment at the version on show.
    with page.expect_request(f"**/api/garments/{edited_version['id']}") as opened:
        page.reload()
    assert opened.value.method == "GET"
    wait_for_version(page, 2)
    expect(listed).to_have_value("2")
    assert garment_mask(viewer_pixels(page)).mean() > 0.01, "the reloaded garment is not drawn"
    # ... with the redrawn view on the pad, and Save still editing from the captured camera.
    expect(page.get_by_text("Redraw the captured view")).to_be_visible()
    expect(page.get_by_role("button", name="Save", exact=True)).to_be_enabled()
    np.testing.assert_array_equal(pad_pixels(page), redrawn)

    # Reset returns to the first garment.
    page.get_by_role("button", name="Reset").click()
    wait_for_version(page, 1)
    expect(page.get_by_role("button", name="Reset")).to_be_disabled()


def test_your_garments_lists_each_garment_made_here_and_opens_it_again(page: Page) -> None:
    """Each new garment joins "Your garments" (edits do not); choosing one shows it again, a
    reload keeps the list and the garment chosen, and Delete (once confirmed) removes it."""
    ids = []
    for shift in (0.0, 0.06):
        page.keyboard.press("Delete")
        draw(page, [[(x + shift, y) for x, y in stroke] for stroke in TSHIRT])
        with page.expect_response("**/api/garments") as created:
            page.get_by_role("button", name="Save", exact=True).click()
        ids.append(created.value.json()["id"])
        wait_for_version(page, 1)
    garments = page.get_by_label("Your garments")
    expect(garments.locator("option")).to_have_count(2)
    expect(garments.locator("option")).to_contain_text(["Garment 1", "Garment 2"])
    expect(garments).to_have_value(ids[1])

    with page.expect_request(f"**/api/garments/{ids[0]}") as opened:
        garments.select_option(ids[0])
    assert opened.value.method == "GET"
    wait_for_version(page, 1)
    expect(garments).to_have_value(ids[0])
    expect(page.get_by_role("button", name="Save", exact=True)).to_be_enabled()

    page.reload()
    wait_for_version(page, 1)
    expect(garments.locator("option")).to_have_count(2)
    expect(garments).to_have_value(ids[0])

    # Delete, once confirmed: off the server, off the list, off the screen.
    questions = []
    page.once("dialog", lambda dialog: (questions.append(dialog.message), dialog.dismiss()))
    page.get_by_role("button", name="Delete this garment").click()
    assert questions == ["Delete garment 1 and its only version from the server? This cannot "
                         "be undone."]
    expect(garments.locator("option")).to_have_count(2)
    page.once("dialog", lambda dialog: dialog.accept())
    with page.expect_response(f"**/api/garments/{ids[0]}") as deleted:
        page.get_by_role("button", name="Delete this garment").click()
    assert deleted.value.request.method == "DELETE" and deleted.value.status == 204
    expect(garments.locator("option")).to_have_count(1)
    expect(page.locator(VIEWER)).not_to_have_attribute("data-version", re.compile("."))
    expect(page.get_by_text("Draw a garment on the Sketch Pad")).to_be_visible()
    assert page.request.get(f"{page.url.rstrip('/')}/api/garments/{ids[0]}").status == 404
    page.reload()
    page.get_by_role("button", name="Brush").wait_for()
    expect(garments.locator("option")).to_have_count(1)
    expect(page.locator(VIEWER)).not_to_have_attribute("data-version", re.compile("."))


def test_a_garment_is_named_and_the_list_a_reload_and_its_download_go_by_the_name(
        page: Page) -> None:
    """The pencil beside "Your garments" names the garment on show (Enter keeps the name,
    Escape does not, an empty name removes it): the list shows it, a reload keeps it (the
    server has it) and Save Model's file is named after it."""
    draw(page, TSHIRT)
    with page.expect_response("**/api/garments") as created:
        page.get_by_role("button", name="Save", exact=True).click()
    gid = created.value.json()["id"]
    wait_for_version(page, 1)
    garments = page.get_by_label("Your garments")
    rename = page.get_by_role("button", name="Rename this garment")

    rename.click()
    name = page.get_by_label("Name", exact=True)
    expect(name).to_be_focused()
    expect(name).to_have_attribute("placeholder", re.compile(r"^Garment 1 · "))
    name.fill("Never kept")
    name.press("Escape")
    expect(garments.locator("option")).to_have_text([re.compile(r"^\s*Garment 1 · ")])

    rename.click()
    drawn = pad_pixels(page)
    name.fill("Summer")
    name.press("Control+z")  # the field's own undo, not the pad's
    np.testing.assert_array_equal(pad_pixels(page), drawn)
    name.fill("  Summer   tee ")
    with page.expect_response(f"**/api/garments/{gid}") as renamed:
        name.press("Enter")
    assert renamed.value.request.method == "PATCH" and renamed.value.status == 200
    expect(garments.locator("option")).to_have_text(["Summer tee"])
    assert page.request.get(f"{page.url.rstrip('/')}/api/garments/{gid}").json()["name"] == (
        "Summer tee")
    with page.expect_download() as download:
        page.get_by_role("button", name="Save Model").click()
    assert download.value.suggested_filename == "Summer tee-v1.obj"
    # ... and a picture of the view on screen, as the viewer draws it.
    page.get_by_label("Model file format").select_option("png")
    screen = viewer_pixels(page)
    with page.expect_download() as picture:
        page.get_by_role("button", name="Save Model").click()
    assert picture.value.suggested_filename == "Summer tee-v1.png"
    with Image.open(picture.value.path()) as image:
        rgba = np.asarray(image.convert("RGBA"))
    shot = rgba[..., :3]
    assert rgba[2, 2, 3] == 0 and rgba[..., 3].max() == 255  # the garment on a clear background
    size = page.evaluate(f"() => {{ const c = document.querySelector('{VIEWER}');"
                         " return [c.clientWidth, c.clientHeight]; }")
    assert max(shot.shape[:2]) == 1600  # a picture to share: 1,600 pixels on its longer side
    assert abs(shot.shape[1] / shot.shape[0] - size[0] / size[1]) < 0.01  # the view's shape
    assert garment_mask(shot).mean() > 0.01, "the picture shows no garment"
    np.testing.assert_array_equal(viewer_pixels(page), screen)  # the screen drawn as it was

    page.reload()
    wait_for_version(page, 1)
    expect(garments.locator("option")).to_have_text(["Summer tee"])
    rename.click()
    expect(name).to_have_value("Summer tee")
    name.fill("")
    with page.expect_response(f"**/api/garments/{gid}"):
        name.press("Enter")
    expect(garments.locator("option")).to_have_text([re.compile(r"^\s*Garment 1 · ")])

    # A long name is cut short on a phone's screen: the page never grows wider than it.
    page.set_viewport_size({"width": 390, "height": 844})
    rename.click()
    name.fill("A rather long name for the summer tee, with a print on the back " * 2)
    with page.expect_response(f"**/api/garments/{gid}"):
        name.press("Enter")
    expect(garments.locator("option")).to_have_text([re.compile(r"^\s*A rather long name")])
    assert page.evaluate("document.documentElement.scrollWidth") <= 390


def test_an_example_goes_on_the_pad_and_saves_as_a_garment_of_its_kind(page: Page) -> None:
    """The empty viewer offers the example sketches: one chosen goes on the Sketch Pad as a
    page of its own (Undo takes it off), Save generates it (a skirt: a waist and a hem), and
    the examples leave the viewer once a garment is on show."""
    skirt = page.get_by_role("button", name="Put the Skirt example on the Sketch Pad")
    expect(skirt.locator("img")).to_have_js_property("naturalWidth", 256)  # served
    with page.expect_response("**/examples/skirt.png") as served:
        skirt.click()
    assert served.value.status == 200
    expect(page.get_by_role("button", name="Save", exact=True)).to_be_enabled()
    inked = pad_pixels(page) < 128
    assert inked.mean() > 0.005, "the example is not on the pad"
    page.keyboard.press("Control+z")
    assert pad_pixels(page).min() == 255, "Undo did not take the example off"
    page.keyboard.press("Control+Shift+z")
    with page.expect_response("**/api/garments") as created:
        page.get_by_role("button", name="Save", exact=True).click()
    wait_for_version(page, 1)
    assert created.value.json()["stats"]["boundary_loops"] == 2
    expect(skirt).to_have_count(0)
