"""Garment families: their design parameters and their sewing-panel outlines.

Every family draws its front and back panels around the :class:`~sketch2cloth.garments.body.Body`
proxy, the way a pattern maker would: tops have a neckline, a sloped shoulder seam that continues
into the sleeve's top line, a cuff, an under-arm seam meeting the side seam at the armpit, and a
hem; trousers have a waist, out-seams and in-seams that meet at the crotch; skirts a waist, side
seams and a hem. What is sewn is a *seam*; what is left open (neck, cuffs, hem, waist, ankles,
an open front) becomes a boundary loop of the finished sheet.

Each family lists its continuous design parameters with their ranges (units in the name: ``_cm``,
``_deg``, or a ratio). :func:`sample_params` draws them; :func:`build_panels` turns them into
panel outlines plus the depth profile each panel gets when it is wrapped around the body.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sketch2cloth.garments.body import Body
from sketch2cloth.garments.outline import (
    OPEN,
    SEAM,
    Segment,
    bezier,
    curve_x_of_y,
    line,
    mirror_half,
)

Range = tuple[float, float]


@dataclass(frozen=True)
class Family:
    """A garment family.

    Attributes:
        name: identifier used in file names and metadata.
        kind: "top", "skirt" or "trousers": which pattern builder it uses.
        ranges: continuous design parameters, name -> (low, high).
        choices: discrete style parameters, name -> (options, probabilities).
        loops: expected boundary loops as a function of the sampled parameters.
    """

    name: str
    kind: str
    ranges: dict[str, Range]
    choices: dict[str, tuple[tuple, tuple[float, ...]]]
    loops: Callable[[dict], int]


# Parameters shared by every top; families override ranges.
_TOP = {
    "hem_drop_cm": (-4.0, 16.0),  # hem height below the natural waist
    "chest_ease": (1.08, 1.30),  # chest half-width / body chest half-width
    "waist_shaping": (0.0, 0.6),  # 0 boxy, 1 follows the body's waist
    "hem_flare": (0.95, 1.15),  # hem half-width / hip-level half-width
    "neck_width_cm": (7.0, 10.0),  # half-width of the neck opening
    "neck_depth_cm": (4.0, 11.0),  # front neck depth below the neck point
    "neck_shape": (1.0, 2.6),  # 1 = V neck, 2 = round, 2.6 = square-ish
    "back_neck_depth_cm": (1.0, 3.0),
    "shoulder_slope_deg": (10.0, 22.0),
    "shoulder_extension_cm": (-1.0, 3.0),  # shoulder seam end beyond the body's shoulder
    "sleeve_length_cm": (12.0, 26.0),
    "sleeve_width": (1.35, 1.85),  # sleeve half-width at the shoulder / upper-arm radius
    "cuff_ratio": (0.75, 0.98),  # cuff half-width / sleeve half-width
    "arm_angle_deg": (0.0, 50.0),  # 0 = T-pose, 50 = A-pose
    "hem_curve_cm": (-3.0, 2.0),  # hem centre above (+) or below (-) the side
    "torso_aspect": (0.52, 0.72),  # cross-section depth / width of the torso
    "sleeve_aspect": (0.75, 0.95),
    "fold_amplitude": (0.02, 0.10),  # vertical folds, relative depth change
    "wrinkle_amplitude": (0.0, 0.006),
    "sag_cm": (0.0, 2.5),  # gravity sag of sleeves and hem
}

_BOTTOM = {
    "waist_offset_cm": (-8.0, 3.0),  # waistband above (+) or below (-) the natural waist
    "waist_ease": (1.02, 1.12),
    "hip_ease": (1.04, 1.22),
    "hem_curve_cm": (-2.0, 1.5),
    "back_rise_cm": (0.5, 3.0),  # how much higher the back waist sits
    "depth_aspect": (0.56, 0.72),
    "fold_amplitude": (0.02, 0.10),
    "wrinkle_amplitude": (0.0, 0.006),
    "sag_cm": (0.0, 2.0),
}


def _with(base: dict[str, Range], **over: Range) -> dict[str, Range]:
    out = dict(base)
    out.update(over)
    return out


# A loose sleeve hangs from the arm: its cross-section is taller than deep, down to about half
# as deep as tall (the real draped tees' short sleeves measure 0.4-0.9; version 2's tubes
# were 0.75-0.95 everywhere, which is still what a jacket's sleeve keeps).
_HANGING_SLEEVE = (0.45, 0.95)

_SLEEVELESS = {k: v for k, v in _TOP.items() if not k.startswith(("sleeve_", "cuff_"))}
_SLEEVELESS.update({
    "strap_width_cm": (3.5, 8.0),
    "armhole_drop_cm": (1.0, 7.0),  # armhole bottom below the body's armpit
})

_TROUSERS = _with(
    _BOTTOM,
    depth_aspect=(0.68, 0.85),
    inseam_ratio=(0.82, 1.0),  # leg length from crotch / crotch-to-ankle
    crotch_drop_cm=(0.0, 5.0),
    leg_ease=(1.15, 1.6),  # knee half-width / knee radius
    hem_width=(1.1, 1.9),  # hem half-width / ankle radius (after ease)
    leg_stance_deg=(0.0, 10.0),  # legs together (0) to an A-stance
    leg_aspect=(0.8, 0.98),
)

FAMILIES: dict[str, Family] = {
    f.name: f
    for f in [
        Family("tshirt", "top", _with(_TOP, neck_depth_cm=(3.0, 20.0), hem_round=(0.0, 0.25),
                                      sleeve_aspect=_HANGING_SLEEVE),
               {}, lambda p: 4),
        Family(
            "longsleeve",
            "top",
            _with(_TOP, sleeve_length_cm=(50.0, 62.0), cuff_ratio=(0.55, 0.8),
                  sleeve_width=(1.3, 1.7), hem_drop_cm=(-6.0, 40.0),
                  sleeve_aspect=_HANGING_SLEEVE),
            {},
            lambda p: 4,
        ),
        Family(
            "tank",
            "top",
            _with(_SLEEVELESS, neck_depth_cm=(6.0, 16.0), chest_ease=(1.03, 1.2)),
            {},
            lambda p: 4,
        ),
        Family(
            "jacket",
            "top",
            _with(_TOP, hem_drop_cm=(10.0, 55.0), chest_ease=(1.2, 1.45),
                  sleeve_length_cm=(54.0, 63.0), sleeve_width=(1.6, 2.1), cuff_ratio=(0.6, 0.85),
                  neck_width_cm=(8.0, 11.0), neck_depth_cm=(6.0, 16.0), hem_flare=(1.0, 1.25),
                  shoulder_extension_cm=(0.5, 4.0), front_gap_cm=(1.0, 5.0),
                  lapel_depth_cm=(8.0, 28.0)),
            {"open_front": ((True, False), (0.65, 0.35))},
            lambda p: 3 if p["open_front"] else 4,
        ),
        Family(
            "dress",
            "top",
            _with(_SLEEVELESS, hem_drop_cm=(45.0, 85.0), hem_flare=(1.1, 2.0),
                  waist_shaping=(0.5, 1.0), chest_ease=(1.03, 1.18), fold_amplitude=(0.06, 0.22),
                  sleeve_length_cm=(8.0, 60.0), sleeve_width=(1.3, 1.7), cuff_ratio=(0.6, 0.98),
                  sleeve_aspect=_HANGING_SLEEVE, flute_amplitude=(0.0, 0.12),
                  flute_count=(6.0, 12.0)),
            {"sleeves": ((False, True), (0.5, 0.5))},
            lambda p: 4,
        ),
        Family(
            "skirt",
            "skirt",
            _with(_BOTTOM, length_cm=(40.0, 80.0), hem_flare=(0.9, 1.1), depth_aspect=(0.5, 0.74),
                  fold_amplitude=(0.02, 0.08), flare_bulge=(-0.08, 0.2), hem_round=(0.0, 0.1),
                  flute_amplitude=(0.0, 0.02), flute_count=(6.0, 10.0)),
            {"style": (("pencil", "a-line", "circle"), (0.3, 0.4, 0.3))},
            lambda p: 2,
        ),
        Family("trousers", "trousers", dict(_TROUSERS), {}, lambda p: 3),
        Family(
            "shorts",
            "trousers",
            _with(_TROUSERS, inseam_ratio=(0.06, 0.42), hem_width=(1.0, 1.35),
                  leg_ease=(1.2, 1.6)),
            {},
            lambda p: 3,
        ),
    ]
}

def family_loops(name: str) -> frozenset[int]:
    """Every boundary-loop count a garment of family ``name`` can have: its ``loops`` over
    every combination of its style choices (an open jacket 3, a closed one 4).

    Raises:
        KeyError: ``name`` is not a family of ``FAMILIES``.
    """
    fam = FAMILIES[name]
    base = {k: 0.5 * (lo + hi) for k, (lo, hi) in fam.ranges.items()}
    names = list(fam.choices)
    combos = itertools.product(*(fam.choices[k][0] for k in names))
    return frozenset(fam.loops({**base, **dict(zip(names, combo, strict=True))})
                     for combo in combos)


# Skirt flare per style: hem half-width / hip half-width.
_SKIRT_FLARE = {"pencil": (0.88, 1.02), "a-line": (1.2, 1.6), "circle": (1.8, 2.5)}
# Flared skirts hang in deep flutes, pencil skirts barely fold.
_SKIRT_FOLDS = {"pencil": (0.01, 0.05), "a-line": (0.08, 0.2), "circle": (0.22, 0.4)}
# Flutes: radial waves around the body, relative amplitude and how many around the hem.
SKIRT_FLUTES = {"pencil": ((0.0, 0.02), (6.0, 10.0)), "a-line": ((0.03, 0.1), (6.0, 11.0)),
                 "circle": ((0.08, 0.2), (7.0, 13.0))}
# How much rounder than the waist the hem's cross-section is (depth / width added).
_SKIRT_HEM_ROUND = {"pencil": (0.0, 0.08), "a-line": (0.0, 0.12), "circle": (-0.05, 0.2)}


def sample_params(family: str, rng: np.random.Generator) -> dict:
    """Draw one garment's design parameters (uniform in each range)."""
    fam = FAMILIES[family]
    params: dict = {}
    for name, (options, probs) in fam.choices.items():
        params[name] = options[int(rng.choice(len(options), p=probs))]
    for name, (lo, hi) in fam.ranges.items():
        params[name] = float(rng.uniform(lo, hi))
    if fam.name == "skirt":
        lo, hi = _SKIRT_FLARE[params["style"]]
        params["hem_flare"] = float(rng.uniform(lo, hi))
        lo, hi = _SKIRT_FOLDS[params["style"]]
        params["fold_amplitude"] = float(rng.uniform(lo, hi))
        (a_lo, a_hi), (n_lo, n_hi) = SKIRT_FLUTES[params["style"]]
        params["flute_amplitude"] = float(rng.uniform(a_lo, a_hi))
        params["flute_count"] = float(rng.uniform(n_lo, n_hi))
        lo, hi = _SKIRT_HEM_ROUND[params["style"]]
        params["hem_round"] = float(rng.uniform(lo, hi))
    return params


@dataclass(frozen=True)
class PanelSpec:
    """One panel to mesh.

    Attributes:
        segments: closed outline.
        side: +1 for a front panel (z >= 0), -1 for a back panel.
        aspect: maps (N, 2) panel points to the depth/width ratio of the cross-section there.
    """

    segments: list[Segment]
    side: int
    aspect: Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Pattern:
    """All panels of a garment plus what the cloth simulation-free detail needs.

    Attributes:
        panels: the panels.
        hang_top_y: height where fabric hangs from (folds and sag grow below it), cm.
        hang_length: length over which folds and sag grow to full strength, cm.
        sleeve_start_x: |x| beyond which points are on a sleeve (np.inf for none), cm.
        arm_dir: unit (2,) direction of the right arm from the shoulder (for the sleeve droop).
        loose_width: half-width of the garment at its widest hanging part, cm.
        flute_amplitude: relative depth of the radial flutes a flared hem hangs in (0: none).
        flute_count: how many flutes go round the garment.
        flute_top_y, flute_length: the flutes grow from 0 at ``flute_top_y`` to full depth
            ``flute_length`` below it, cm.
        flute_cone: the flutes grow in a straight line down a cone of cloth, not along a
            smoothstep (``cloth.flute``'s ``cone``; generator version 7).
    """

    panels: list[PanelSpec]
    hang_top_y: float
    hang_length: float
    sleeve_start_x: float
    arm_dir: np.ndarray
    loose_width: float
    flute_amplitude: float = 0.0
    flute_count: float = 0.0
    flute_top_y: float = 0.0
    flute_length: float = 1.0
    flute_cone: bool = False


def smoothstep(lo: float, hi: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def _neck_curve(width: float, depth: float, shape: float, top_y: float, x0: float = 0.0):
    """Neckline from the centre (x0 >= 0 for an open front) out to the neck point (width, top_y).

    y(x) = top_y - depth * (1 - (x/width)^q)^(1/q): q = 1 a V, q = 2 an ellipse (round neck).
    """
    s = np.linspace(x0 / width, 1.0, 20)
    y = top_y - depth * np.clip(1.0 - s**shape, 0.0, None) ** (1.0 / shape)
    return np.stack([s * width, y], axis=1)


def _hem_curve(x_side: float, y_side: float, curve: float, x0: float = 0.0, n: int = 16):
    """Hem from the side (x_side, y_side) to the centre (x0 >= 0)."""
    x = np.linspace(x_side, x0, n)
    y = y_side + curve * (1.0 - (x / x_side) ** 2)
    return np.stack([x, y], axis=1)


def _top_pattern(p: dict, body: Body, family: str) -> Pattern:
    sleeves = family in ("tshirt", "longsleeve", "jacket") or bool(p.get("sleeves", False))
    slope = np.radians(p["shoulder_slope_deg"])
    neck_w = p["neck_width_cm"]
    neck_pt = np.array([neck_w, body.neck_y - (neck_w - body.neck_half_width) * np.tan(slope)])
    sx = body.shoulder_half_width + p["shoulder_extension_cm"]
    shoulder = np.array([sx, neck_pt[1] - (sx - neck_w) * np.tan(slope)])
    w_arm = body.chest_half_width * p["chest_ease"]
    w_waist_loose = w_arm * 0.98
    w_waist_fit = max(body.waist_half_width * p["chest_ease"] * 1.02, body.waist_half_width + 1.5)
    w_waist = w_waist_loose + (w_waist_fit - w_waist_loose) * p["waist_shaping"]
    hem_y = body.waist_y - p["hem_drop_cm"]
    long_skirt = family == "dress"
    hip_w = max(body.hip_half_width * max(p["chest_ease"], 1.04), w_waist)
    theta = np.radians(p["arm_angle_deg"])
    a = np.array([np.cos(theta), -np.sin(theta)])
    n = np.array([-np.sin(theta), -np.cos(theta)])

    if sleeves:
        rb = body.upper_arm_radius * p["sleeve_width"]
        rc = rb * p["cuff_ratio"]
        cuff_top = shoulder + p["sleeve_length_cm"] * a
        cuff_bot = cuff_top + 2 * rc * n
        b = shoulder + 2 * rb * n
        t = (w_arm - cuff_bot[0]) / (b[0] - cuff_bot[0])
        armpit = cuff_bot + t * (b - cuff_bot)
        upper = [Segment(np.stack([neck_pt, shoulder, cuff_top]), SEAM, "shoulder"),
                 Segment(line(cuff_top, cuff_bot), OPEN, "cuff"),
                 Segment(line(cuff_bot, armpit), SEAM, "underarm")]
    else:
        strap_end = neck_pt + p["strap_width_cm"] * np.array([np.cos(slope), -np.sin(slope)])
        armpit = np.array([w_arm, body.armpit_y - p["armhole_drop_cm"]])
        ctrl = np.array([strap_end[0] + 0.15 * (armpit[0] - strap_end[0]), armpit[1] + 2.0])
        upper = [Segment(line(neck_pt, strap_end), SEAM, "shoulder"),
                 Segment(bezier(strap_end, ctrl, armpit), OPEN, "armhole")]

    # Side seam: armpit -> waist -> (hip) -> hem, as a smooth x(y).
    if long_skirt:
        hem_w = hip_w * p["hem_flare"]
    else:
        hem_w = max(w_waist, min(hip_w, w_arm * 1.05)) * p["hem_flare"]
    ys = [armpit[1]]
    xs = [w_arm]
    if hem_y < body.waist_y - 3 and armpit[1] > body.waist_y + 3:
        ys.append(body.waist_y)
        xs.append(w_waist)
    if hem_y < body.hip_y - 4:
        ys.append(body.hip_y)
        xs.append(hip_w if long_skirt else max(w_waist, min(hip_w, w_arm * 1.05)))
    ys.append(hem_y)
    xs.append(hem_w)
    side = curve_x_of_y(xs, ys, np.linspace(armpit[1], hem_y, 40))

    def outline(front: bool, x0: float = 0.0) -> list[Segment]:
        depth = p["neck_depth_cm"] if front else p["back_neck_depth_cm"]
        neck = Segment(_neck_curve(neck_w, depth, p["neck_shape"] if front else 2.0,
                                   neck_pt[1], x0), OPEN, "neck")
        hem = Segment(_hem_curve(hem_w, hem_y, p["hem_curve_cm"], x0), OPEN, "hem")
        return [neck, *upper, Segment(side, SEAM, "side"), hem]

    k_torso, k_sleeve = p["torso_aspect"], p.get("sleeve_aspect", p["torso_aspect"])

    def aspect(pts: np.ndarray) -> np.ndarray:
        k = k_torso + (k_sleeve - k_torso) * smoothstep(w_arm - 2.0, w_arm + 6.0,
                                                         np.abs(pts[:, 0]))
        if long_skirt:  # skirts round out toward the hem
            k = k + 0.15 * smoothstep(body.hip_y, hem_y, pts[:, 1])
        elif p.get("hem_round", 0.0):  # a loose hem hangs rounder than the chest
            torso = 1.0 - smoothstep(w_arm - 2.0, w_arm + 6.0, np.abs(pts[:, 0]))
            k = k + p["hem_round"] * torso * smoothstep(armpit[1] - 8.0, hem_y, pts[:, 1])
        return k

    back = PanelSpec(mirror_half(outline(front=False)), -1, aspect)
    if family == "jacket" and p["open_front"]:
        gap = p["front_gap_cm"]
        right = outline(front=True, x0=min(gap + 2.0, neck_w * 0.6))
        # Replace the centre line: lapel V from the neck down to the break point, then straight.
        neck_start = right[0].points[0]
        hem_end = right[-1].points[-1]
        break_y = max(neck_start[1] - p["lapel_depth_cm"], hem_end[1] + 5.0)
        front_edge = np.array([hem_end, [gap, break_y], neck_start])
        right = [*right, Segment(front_edge, OPEN, "front")]
        left = [s.mirrored() for s in reversed(right)]
        fronts = [PanelSpec(right, 1, aspect), PanelSpec(left, 1, aspect)]
    else:
        fronts = [PanelSpec(mirror_half(outline(front=True)), 1, aspect)]
    return Pattern(
        panels=[*fronts, back],
        hang_top_y=min(armpit[1], body.armpit_y),
        hang_length=max(armpit[1] - hem_y, 20.0),
        sleeve_start_x=w_arm if sleeves else np.inf,
        arm_dir=a,
        loose_width=hem_w,
        flute_amplitude=p.get("flute_amplitude", 0.0),
        flute_count=p.get("flute_count", 0.0),
        flute_top_y=body.hip_y,
        flute_length=max(body.hip_y - hem_y, 10.0),
    )


def _skirt_pattern(p: dict, body: Body) -> Pattern:
    waist_y = body.waist_y + p["waist_offset_cm"]
    frac = np.clip((body.waist_y - waist_y) / (body.waist_y - body.hip_y), 0.0, 1.0)
    body_w = body.waist_half_width + frac * (body.hip_half_width - body.waist_half_width)
    w_waist = body_w * p["waist_ease"]
    w_hip = body.hip_half_width * p["hip_ease"]
    hem_y = waist_y - p["length_cm"]
    w_hem = w_hip * p["hem_flare"]
    ys, xs = [waist_y], [w_waist]
    if p["style"] == "pencil" or waist_y - body.hip_y > 6:
        # Pencil skirts follow the hip; flared ones flare from the waist, in a line from the
        # waist to the hem (flare_bulge 0), a bell (> 0) or dropping first (< 0), but never
        # narrower than the hip.
        if waist_y - body.hip_y > 4:
            ys.append(body.hip_y)
            if p["style"] == "pencil":
                xs.append(w_hip)
            else:
                t = (waist_y - body.hip_y) / p["length_cm"]
                straight = w_waist + t * (w_hem - w_waist)
                xs.append(max(w_hip, straight + p["flare_bulge"] * (w_hem - w_waist)))
    ys.append(hem_y)
    xs.append(w_hem)
    side = curve_x_of_y(xs, ys, np.linspace(waist_y, hem_y, 40))

    def outline(front: bool) -> list[Segment]:
        rise = 0.0 if front else p["back_rise_cm"]
        waist = Segment(np.array([[0.0, waist_y + rise], [w_waist * 0.5, waist_y + rise * 0.7],
                                  [w_waist, waist_y]]), OPEN, "waist")
        hem = Segment(_hem_curve(w_hem, hem_y, p["hem_curve_cm"]), OPEN, "hem")
        return [waist, Segment(side, SEAM, "side"), hem]

    k0 = p["depth_aspect"]
    k_hem = min(0.98, k0 + p["hem_round"])

    def aspect(pts: np.ndarray) -> np.ndarray:
        return k0 + (k_hem - k0) * smoothstep(waist_y, hem_y, pts[:, 1])

    return Pattern(
        panels=[PanelSpec(mirror_half(outline(True)), 1, aspect),
                PanelSpec(mirror_half(outline(False)), -1, aspect)],
        hang_top_y=min(waist_y, body.hip_y + 4),
        hang_length=max(p["length_cm"], 20.0),
        sleeve_start_x=np.inf,
        arm_dir=np.array([1.0, 0.0]),
        loose_width=w_hem,
        flute_amplitude=p["flute_amplitude"],
        flute_count=p["flute_count"],
        flute_top_y=min(waist_y, body.hip_y + 6),
        flute_length=max(min(waist_y, body.hip_y + 6) - hem_y, 10.0),
    )


def _trouser_pattern(p: dict, body: Body) -> Pattern:
    waist_y = body.waist_y + p["waist_offset_cm"]
    frac = np.clip((body.waist_y - waist_y) / (body.waist_y - body.hip_y), 0.0, 1.0)
    w_waist = (body.waist_half_width + frac * (body.hip_half_width - body.waist_half_width)) \
        * p["waist_ease"]
    w_hip = body.hip_half_width * p["hip_ease"]
    crotch_y = body.crotch_y - p["crotch_drop_cm"]
    phi = np.radians(p["leg_stance_deg"])
    joint = np.array([w_hip / 2.0, crotch_y])
    down = np.array([np.sin(phi), -np.cos(phi)])
    out = np.array([np.cos(phi), np.sin(phi)])
    leg_len = (crotch_y - body.ankle_y) * p["inseam_ratio"]
    knee_l = crotch_y - body.knee_y
    r_knee = body.knee_radius * p["leg_ease"]
    r_ankle = body.ankle_radius * p["leg_ease"] * p["hem_width"]
    r_top = w_hip / 2.0
    ls = np.linspace(0.0, leg_len, 30)
    r = np.interp(ls, [0.0, knee_l, max(leg_len, knee_l + 1)], [r_top, r_knee, r_ankle])
    if leg_len < knee_l:  # shorts: the hem widens a little with their hem_width
        r = r * np.interp(ls, [0.0, leg_len], [1.0, p["hem_width"]])
    centre = joint + ls[:, None] * down
    outer = centre + r[:, None] * out
    inner = centre - r[:, None] * out
    gap = 1.6  # half the distance kept between the legs
    inner[:, 0] = np.maximum(inner[:, 0], gap)
    keep = ls >= min(5.0, 0.5 * leg_len)  # the crotch curve replaces the top of the in-seam
    apex = np.array([0.0, crotch_y + 1.0])
    crotch = bezier(inner[keep][0], [gap, crotch_y - 1.0], apex, 10)
    inseam = np.concatenate([inner[keep][::-1], crotch[1:]])
    ys = [waist_y]
    xs = [w_waist]
    if waist_y - body.hip_y > 3:
        ys.append(body.hip_y)
        xs.append(w_hip)
    outseam_top = curve_x_of_y(xs + [outer[0, 0]], ys + [crotch_y],
                               np.linspace(waist_y, crotch_y, 16))
    outseam = np.concatenate([outseam_top[:-1], outer])

    def outline(front: bool) -> list[Segment]:
        rise = 0.0 if front else p["back_rise_cm"]
        waist = Segment(np.array([[0.0, waist_y + rise], [w_waist * 0.5, waist_y + rise * 0.7],
                                  [w_waist, waist_y]]), OPEN, "waist")
        hem = Segment(line(outer[-1], inner[-1]), OPEN, "hem")
        return [waist, Segment(outseam, SEAM, "outseam"), hem, Segment(inseam, SEAM, "inseam")]

    k_hip, k_leg = p["depth_aspect"], p["leg_aspect"]

    def aspect(pts: np.ndarray) -> np.ndarray:
        return k_hip + (k_leg - k_hip) * smoothstep(crotch_y + 6.0, crotch_y - 8.0, pts[:, 1])

    # The right half ends at the crotch apex on x = 0; mirror_half completes the left leg.
    return Pattern(
        panels=[PanelSpec(mirror_half(outline(True)), 1, aspect),
                PanelSpec(mirror_half(outline(False)), -1, aspect)],
        hang_top_y=crotch_y,
        hang_length=max(leg_len, 20.0),
        sleeve_start_x=np.inf,
        arm_dir=np.array([1.0, 0.0]),
        loose_width=r_ankle,
    )


def build_pattern(family: str, params: dict, body: Body) -> Pattern:
    """The panels of one garment of ``family`` with ``params`` around ``body``."""
    kind = FAMILIES[family].kind
    if kind == "top":
        return _top_pattern(params, body, family)
    if kind == "skirt":
        return _skirt_pattern(params, body)
    return _trouser_pattern(params, body)
