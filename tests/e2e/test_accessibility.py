"""Accessibility in a real browser: every control has a name, the keyboard reaches and works
them in a sensible order, focus is visible, and text has enough contrast (WCAG 2 AA, 4.5:1)."""

from __future__ import annotations

import re

from app_driver import LINE, draw
from playwright.sync_api import Page, expect

# WCAG 2 contrast of each element's own text against the first opaque background behind it.
CONTRASTS = """() => {
  const rgb = (c) => c.match(/[\\d.]+/g).map(Number);
  const lum = ([r, g, b]) => [r, g, b].map((v) => v / 255)
    .map((v) => (v <= 0.03928 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4))
    .reduce((sum, v, i) => sum + v * [0.2126, 0.7152, 0.0722][i], 0);
  const background = (el) => {
    for (; el; el = el.parentElement) {
      const c = rgb(getComputedStyle(el).backgroundColor);
      if (c.length < 4 || c[3] === 1) return c.slice(0, 3);
    }
    return [255, 255, 255];
  };
  return [...document.querySelectorAll('body *')]
    .filter((el) => el.checkVisibility() && [...el.childNodes]
      .some((n) => n.nodeType === Node.TEXT_NODE && n.textContent.trim()))
    .map((el) => {
      const [a, b] = [lum(rgb(getComputedStyle(el).color)), lum(background(el))];
      return { text: el.textContent.trim().slice(0, 40),
               ratio: (Math.max(a, b) + 0.05) / (Math.min(a, b) + 0.05) };
    });
}"""


def test_every_control_has_a_name_and_the_paper_order(page: Page) -> None:
    for control in page.locator("button, select, input, canvas").all():
        expect(control).to_have_accessible_name(re.compile(r"\w"))
    pad = page.get_by_role("toolbar", name="Sketch tools").get_by_role("button")
    expect(pad).to_have_text(["Brush", "Eraser", "Clear", "Save", "", "", ""])
    expect(pad.nth(6)).to_have_accessible_name("Mirror")
    model = page.get_by_role("toolbar", name="Model tools").get_by_role("button")
    expect(model).to_have_text(["Front", "Side", "Capture", "", "", "Reset", "Save Model"])
    expect(model.nth(3)).to_have_accessible_name("Previous version")
    expect(model.nth(4)).to_have_accessible_name("Next version")


def test_the_keyboard_reaches_every_enabled_control_in_order(page: Page) -> None:
    draw(page, [LINE])
    page.locator("h1").click()  # sequential focus starts at the top again
    expected = ["Brush", "Eraser", "Clear", "Save", "Undo", "Mirror", "", "Follow my lines",
                "Model file format", "3D view of the garment", "Put the T-shirt example on the "
                "Sketch Pad"]
    reached = []
    for _ in expected:
        page.keyboard.press("Tab")
        reached.append(page.evaluate(
            "() => { const e = document.activeElement;"
            " if (e.type === 'checkbox') return e.labels[0].innerText;"
            " return e.getAttribute('aria-label') ?? (e.type === 'range' ? '' : e.innerText) }"))
    assert [r.strip() for r in reached] == expected
    page.keyboard.press("Shift+Tab")
    outline = page.evaluate("() => getComputedStyle(document.activeElement).outlineStyle")
    assert outline == "solid", "the focused control shows no focus ring"

    page.get_by_role("button", name="Eraser").focus()
    page.keyboard.press("Space")
    expect(page.get_by_role("button", name="Eraser")).to_have_attribute("aria-pressed", "true")


def test_text_has_enough_contrast(page: Page) -> None:
    draw(page, [LINE])
    contrasts = page.evaluate(CONTRASTS)
    assert len(contrasts) > 10
    low = [c for c in contrasts if c["ratio"] < 4.5]
    assert not low, f"text below 4.5:1 contrast: {low}"
