"""An open jacket's front opening, read off its front sketch, and cut into its mesh.

The front sketch of an open jacket shows its two front edges as two lines running from the
neckline down to the hem near the middle of the torso. The decoder often fills the narrow gap
between them with cloth (the field there is as low as on the rest of the sheet, so extraction
has nothing to cut), which joins the neckline and the hem into separate loops where the garment
has one opening. ``read_front_opening`` finds the two lines (the strip between them, per
height, in garment units) and ``cut_front_opening`` removes the mesh's front faces inside it.

``Pipeline.generate`` reads an opening only from sketches whose code reads as a jacket (its
nearest training codes), so the fold line down a t-shirt's middle is not taken for one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from sketch2cloth.extract.repair import ring_perimeter
from sketch2cloth.geometry.topology import FaceSubsets, connected_components
from sketch2cloth.render.camera import Camera, azimuth_camera
from sketch2cloth.sketch.preprocess import redraw_in_view
from sketch2cloth.sketch.silhouette import fill_outer_contour, largest_part, true_runs

SEARCH_HALF_WIDTH = 0.1
"""How far from the torso's middle (garment units, either side) the front edges are looked for."""

MAX_GAP_ROWS = 3
"""Rows in a row without a front edge (a break in the line) that still count as one line."""

MAX_STEP_PX = 2.0
"""How far (pixels at 256) the lines' middle may move from one row to the next."""

MIN_SPAN = 0.5
"""The lines must cover at least this share of the torso's height at its middle..."""

MIN_HEIGHT_SHARE = 0.35
"""...and of the strokes' height (the lines of the open training jackets cover 0.51 to 1.0
of it, 0.97 in the median: a torso's middle can be short where a rough drawing's silhouette
is not closed)..."""

HEM_REACH_PX = 4
"""...and end at most this many pixels above the hem there (a jacket's front runs to its hem)."""

MIN_CUT_WIDTH = 0.03
"""The strip cut into the mesh is at least this wide (garment units, about two cells at 128)
where the two lines touch: an opening narrower than a cell must still be cut through, by a
band of faces joined through their edges (at 0.02 the band came apart into faces meeting at
corners on some jackets)."""

TOP_MARGIN = 0.04
"""The cut runs this far (garment units) above the lines' top, into the neckline (the first of
``TOP_MARGINS``)."""

SPECK_PERIMETER = 0.1
"""Loops shorter than this that the cut pinches off beside its strip are filled again (about
six cells round at 128, as ``pipeline.TINY_HOLE_PERIMETER``)."""

TWO_LAYERS = 0.04
"""Only where the mesh is at least this deep near a face (garment units) is the face told as
front or back (``opening_faces``).

Chosen on the 434 open training jackets (of 439) whose sketches the reader found an opening
in, decoded from their sketches (85 with their loops right): the cut gave 423 the right loops
with a strip at least 0.02 wide, a top margin of 0.04 and no depth test; 426 at 0.03; 428 with
this test and ``TOP_MARGINS`` up to 0.16, cutting a median of 330 faces rather than 344 (the
test spares single-layer cloth), 430 with the margin of 0.32 as well."""

FILLED_NECKS = True
"""A drawn neckline (a ``closed`` opening) is cut as a new hole where the mesh has no opening
at the neck at all (``cut_front_opening``: no boundary within the neckline's width above its
bottom): the decoder can fill a neck entirely (a test long-sleeve top read as a jacket, its
neck cloth), and a top without a neck has lost an opening. Session 37 (one run, with and
without): the first 116 test garments' loops right 114 -> 115 (that top, chamfer 0.385 ->
0.339 x1e-3; all 0.8891 -> 0.8887), real-dev and 96 fresh garments unchanged. False: a
filled neck stays."""

TOP_MARGINS = (TOP_MARGIN, 0.08, 0.16, 0.32)
"""``cut_front_opening`` runs the cut this far above the lines' top, each in turn until one
joins the loops: a deep V's front edges can start far below the decoder's shallower neckline
(which cannot draw deep V's), and no cloth lies between them in the truth."""

FRONT_VIEW_DEG = 10.0
"""An edit's sketch is read for front edges (``read_front_opening_in_view``) only when its
camera looks at the garment's front, and holds it upright, within this many degrees."""

FRONT_RADIUS = 0.04
"""The front layer at a face is told from the back by the mesh's depth within this radius."""


@dataclass(frozen=True)
class FrontOpening:
    """The strip between a jacket's drawn front edges, in garment units (front view, x and y).

    ``y`` runs from the top of the lines down (decreasing); ``left`` and ``right`` are the
    lines' x at each height. The opening runs on down past the garment's hem, unless it is
    ``closed``: a top's drawn neckline (``sketch.neckline``), which ends at its last height.
    """

    y: np.ndarray
    left: np.ndarray
    right: np.ndarray
    closed: bool = False

    def at(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The (left, right) edges at heights ``y``, interpolated (held at the ends)."""
        return (np.interp(y, self.y[::-1], self.left[::-1]),
                np.interp(y, self.y[::-1], self.right[::-1]))

    def to_json(self) -> dict:
        data = {"y": [round(float(v), 5) for v in self.y],
                "left": [round(float(v), 5) for v in self.left],
                "right": [round(float(v), 5) for v in self.right]}
        if self.closed:
            data["closed"] = True
        return data

    @classmethod
    def from_json(cls, data) -> FrontOpening:
        """The opening ``to_json`` wrote; ValueError if it is not one."""
        try:
            y, left, right = (np.asarray(data[k], dtype=np.float64) for k in ("y", "left", "right"))
        except (TypeError, KeyError, ValueError):
            raise ValueError("an opening must be {'y': [...], 'left': [...], 'right': [...]}, "
                             "lists of numbers") from None
        if not (y.ndim == 1 and len(y) >= 2 and y.shape == left.shape == right.shape
                and np.isfinite(y).all() and np.isfinite(left).all()
                and np.isfinite(right).all()):
            raise ValueError("an opening's y, left and right must be equal lists of at least "
                             "two finite numbers")
        if (np.diff(y) >= 0).any() or (left > right).any() or np.abs(y).max() > 1.0:
            raise ValueError("an opening's y must fall from top to bottom inside [-1, 1], "
                             "with left <= right at each height")
        closed = data.get("closed", False)
        if not isinstance(closed, bool):
            raise ValueError("an opening's closed must be true or false")
        return cls(y, left, right, closed)


def read_front_opening(prepared: np.ndarray) -> FrontOpening | None:
    """The front opening a front sketch draws, or None when it draws none.

    ``prepared`` is ``prepare_sketch``'s (256, 256) array (1 = ink) of a front view. At each
    row inside the silhouette, the ink within ``SEARCH_HALF_WIDTH`` of the strokes' middle must
    be one line each side of it (or one line across it, edges that touch); the rows that have
    such lines, with breaks of at most ``MAX_GAP_ROWS`` and a middle that moves smoothly, form
    chains, and the longest must cover ``MIN_SPAN`` of the torso's height there (and
    ``MIN_HEIGHT_SHARE`` of the strokes') and end at the hem (``HEM_REACH_PX``).
    """
    ink = np.asarray(prepared) > 0.5
    if not ink.any():
        return None
    region = largest_part(fill_outer_contour(ink))
    cols = np.flatnonzero(ink.any(axis=0))
    centre = (cols.min() + cols.max()) / 2.0
    half = SEARCH_HALF_WIDTH * azimuth_camera(0.0).pixel_scale()
    lo, hi = int(np.floor(centre - half)), int(np.ceil(centre + half)) + 1
    mid = int(round(centre))
    inside = np.flatnonzero(region[:, mid])
    if len(inside) == 0 or lo < 0 or hi > ink.shape[1]:
        return None
    top, bottom = int(inside.min()), int(inside.max())
    found: dict[int, tuple[float, float]] = {}
    for row in range(top, bottom + 1):
        # The window must lie inside the silhouette, or the outline itself is in it.
        if not (region[row, lo] and region[row, hi - 1]):
            continue
        runs = [(a + lo, b + lo) for a, b in true_runs(ink[row, lo:hi])]
        left = [r for r in runs if r[1] - 1 < centre]
        right = [r for r in runs if r[0] > centre]
        across = [r for r in runs if r[0] <= centre <= r[1] - 1]
        if across and len(runs) == 1:
            x = (across[0][0] + across[0][1] - 1) / 2.0
            found[row] = (x, x)
        elif len(left) == 1 and len(right) == 1 and not across:
            found[row] = ((left[0][0] + left[0][1] - 1) / 2.0,
                          (right[0][0] + right[0][1] - 1) / 2.0)
    chains: list[list[int]] = []
    for row in sorted(found):
        if chains:
            last = chains[-1][-1]
            step = abs(sum(found[row]) - sum(found[last])) / 2.0
            if row - last <= MAX_GAP_ROWS + 1 and step <= MAX_STEP_PX * (row - last):
                chains[-1].append(row)
                continue
        chains.append([row])
    if not chains:
        return None
    chain = max(chains, key=lambda c: c[-1] - c[0])
    ink_rows = np.flatnonzero(ink.any(axis=1))
    span = chain[-1] - chain[0]
    if (span < MIN_SPAN * (bottom - top) or span < MIN_HEIGHT_SHARE * np.ptp(ink_rows)
            or bottom - chain[-1] > HEM_REACH_PX):
        return None
    rows = np.array(chain)
    xs = np.array([found[r] for r in chain])
    front = azimuth_camera(0.0)  # its pixels are garment space's x and y
    left, y = front.pixels_to_camera(xs[:, 0], rows)
    right, _ = front.pixels_to_camera(xs[:, 1], rows)
    # Smooth the lines' wobble (a pixel either way) over five rows.
    left = ndimage.uniform_filter1d(left, 5, mode="nearest")
    right = ndimage.uniform_filter1d(right, 5, mode="nearest")
    return FrontOpening(y, left, right)


def read_front_opening_in_view(ink: np.ndarray, camera: Camera,
                               reader: Callable[[np.ndarray], FrontOpening | None]
                               = read_front_opening) -> FrontOpening | None:
    """The front opening an edit's sketch draws, in garment space, or None.

    Args:
        ink: (M, 2) pixel centres (x, y) of the sketch's strokes in ``camera``'s image
            (``edit.contour.sketch_ink``).
        camera: the camera the sketch was drawn in. A perspective camera is read as its
            orthographic twin (``ortho_height`` shows the target's plane at the same size).
        reader: what reads the redrawn front view: ``read_front_opening`` (a jacket's front
            edges) or ``sketch.neckline.read_neckline`` (a top's neck opening).

    Returns:
        what ``reader`` reads of the strokes redrawn in the front camera's view, whose pixels
        are garment space's x and y (so a garment shown stretched is read as shown); None
        when the camera does not face the front (``FRONT_VIEW_DEG``) or the sketch draws no
        opening.
    """
    right, up, forward = camera.basis()
    near = math.cos(math.radians(FRONT_VIEW_DEG))
    if -forward[2] < near or up[1] < near or len(ink) == 0:
        return None
    front = azimuth_camera(0.0)
    # An edit pixel (x, y) lies on the target's plane at target + a right + b up, with
    # a = (x - w/2) / s and b = (h/2 - y) / s; the front camera sees that point at its own
    # pixel (w'/2 + X s', h'/2 - Y s'). Both are affine in (x, y).
    s, s_front = camera.height / camera.ortho_height, front.pixel_scale()
    axes = np.stack([right[:2], up[:2]], axis=1)  # garment (X, Y) per unit (a, b)
    to_plane = np.array([[1.0 / s, 0.0, -camera.width / (2 * s)],
                         [0.0, -1.0 / s, camera.height / (2 * s)]])
    plane = axes @ to_plane
    plane[:, 2] += np.asarray(camera.target, dtype=np.float64)[:2]
    to_front = np.array([[s_front, 0.0], [0.0, -s_front]])
    forward_map = to_front @ plane
    forward_map[:, 2] += [front.width / 2.0, front.height / 2.0]
    strokes = np.zeros((camera.height, camera.width), bool)
    cols = np.clip(np.floor(ink[:, 0]).astype(int), 0, camera.width - 1)
    rows = np.clip(np.floor(ink[:, 1]).astype(int), 0, camera.height - 1)
    strokes[rows, cols] = True
    # The map takes pixel centres (i + 0.5) to pixel centres; the warp indexes pixels by i.
    shift = forward_map[:, :2] @ [0.5, 0.5] + forward_map[:, 2] - 0.5
    forward_map[:, 2] = shift
    return reader(redraw_in_view(strokes, forward_map, front.image_size))


def moved_opening(opening: FrontOpening | None, drawn: FrontOpening,
                  shown: FrontOpening | None) -> FrontOpening:
    """A garment's opening moved as far as a redrawn view moved its front edges.

    Args:
        opening: the garment's opening (None: it has none).
        drawn: the front edges the redrawn view draws (``read_front_opening_in_view``).
        shown: the front edges the same view of the garment as it is shows, or None.

    Returns:
        ``drawn`` itself when the garment has no opening or its view shows none (a closed
        jacket drawn open), or when one is a neckline (``closed``) and the other is not;
        else ``opening`` shifted at each of ``drawn``'s heights by how far the drawn edges lie
        from the shown ones (closed as ``drawn`` is). A cut's rendered edges lie a little
        outside its strip, so reading them back as the opening would widen it with every
        edit; only the person's change is applied.
    """
    if (opening is None or shown is None or opening.closed != drawn.closed
            or shown.closed != drawn.closed):
        return drawn
    (left, right), (shown_left, shown_right) = opening.at(drawn.y), shown.at(drawn.y)
    left = left + drawn.left - shown_left
    right = right + drawn.right - shown_right
    middle = (left + right) / 2.0
    return FrontOpening(drawn.y, np.minimum(left, middle), np.maximum(right, middle),
                        drawn.closed)


def opening_faces(vertices: np.ndarray, faces: np.ndarray, opening: FrontOpening,
                  top_margin: float = TOP_MARGIN) -> np.ndarray:
    """(F,) bool: the faces of a mesh's front layer inside an opening's strip.

    A face is inside when its centroid's height lies between ``top_margin`` above the strip's
    top and anywhere below it (the strip runs on past the hem at its last width; a ``closed``
    one ends at its last height), its x lies between the lines (an open strip's widened to
    ``MIN_CUT_WIDTH``), and its depth is above the middle of the
    mesh's depth range within about ``FRONT_RADIUS`` of it in x and y (the front panel, not the
    back), where that range is at least ``TWO_LAYERS`` deep (both panels there: above a
    neckline the back is the only cloth, and no half of it is the front).
    """
    v = np.asarray(vertices, dtype=np.float64)
    centroids = v[faces].mean(axis=1)
    y = centroids[:, 1]
    # np.interp wants rising x: the strip's heights run top down.
    left = np.interp(y, opening.y[::-1], opening.left[::-1])
    right = np.interp(y, opening.y[::-1], opening.right[::-1])
    pad = 0.0 if opening.closed else np.maximum(0.0, (MIN_CUT_WIDTH - (right - left)) / 2.0)
    bottom = opening.y[-1] if opening.closed else -np.inf
    candidates = np.flatnonzero((y <= opening.y[0] + top_margin) & (y >= bottom)
                                & (centroids[:, 0] >= left - pad)
                                & (centroids[:, 0] <= right + pad))
    inside = np.zeros(len(faces), dtype=bool)
    if len(candidates) == 0:
        return inside
    # The depth range near each point, from a grid of half-radius cells: each cell's lowest
    # and highest vertex, spread over the cells within a radius (5 x 5).
    cell = FRONT_RADIUS / 2.0
    low = v[:, :2].min(axis=0)
    ij = np.floor((v[:, :2] - low) / cell).astype(np.int64) + 2
    shape = tuple(ij.max(axis=0) + 3)
    top = np.full(shape, -np.inf)
    bottom = np.full(shape, np.inf)
    np.maximum.at(top, (ij[:, 0], ij[:, 1]), v[:, 2])
    np.minimum.at(bottom, (ij[:, 0], ij[:, 1]), v[:, 2])
    top = ndimage.maximum_filter(top, size=5, mode="nearest")
    bottom = ndimage.minimum_filter(bottom, size=5, mode="nearest")
    c = np.clip(np.floor((centroids[candidates, :2] - low) / cell).astype(np.int64) + 2, 0,
                np.array(shape) - 1)
    high, deep = top[c[:, 0], c[:, 1]], bottom[c[:, 0], c[:, 1]]
    inside[candidates] = ((centroids[candidates, 2] > (high + deep) / 2.0)
                          & (high - deep >= TWO_LAYERS))
    return inside


def _restore_holes(faces: np.ndarray, rim: np.ndarray, cut: np.ndarray) -> np.ndarray:
    """``cut`` without its pieces that only punch holes in the cloth.

    A piece of the cut (cut faces joined by edges) that has no edge on the mesh's boundary
    (its neckline, its hem) opens nothing: it would leave a hole beside the opening, where the
    strip's edges caught a face or a few, or where a bridge of cloth the front test kept
    splits the strip. Such pieces are put back. ``rim``: the uncut mesh's boundary edges
    (``boundary_edges``: (B, 2), smaller index first).
    """
    index = np.flatnonzero(cut)
    if len(index) == 0:
        return cut
    n = int(faces.max()) + 1
    open_keys = rim[:, 0] * n + rim[:, 1]
    corners = faces[index]
    sides = np.sort(np.stack([corners, np.roll(corners, -1, axis=1)], axis=2), axis=2)
    on_rim = np.isin(sides[..., 0] * n + sides[..., 1], open_keys).any(axis=1)
    count, labels = connected_components(corners)
    opens = np.zeros(count, dtype=bool)
    np.logical_or.at(opens, labels, on_rim)
    kept = cut.copy()
    kept[index[~opens[labels]]] = False
    return kept


def _restore_specks(vertices: np.ndarray, mesh: FaceSubsets, cut: np.ndarray) -> np.ndarray:
    """``cut`` without the faces that punch specks: loops shorter than ``SPECK_PERIMETER``.

    A face cut beside the strip that meets the opening at a corner only leaves a triangle of a
    hole pinched off the opening's loop; cut faces whose corners all lie on such a short loop
    are put back, until none is left.
    """
    cut = cut.copy()
    for _ in range(8):
        specks = [loop for loop in mesh.boundary_loops(~cut)
                  if ring_perimeter(vertices, loop) < SPECK_PERIMETER]
        if not specks:
            break
        on_speck = np.zeros(len(vertices), dtype=bool)
        on_speck[np.concatenate(specks)] = True
        back = cut & on_speck[mesh.faces].all(axis=1)
        if not back.any():
            break
        cut &= ~back
    return cut


def cut_front_opening(vertices: np.ndarray, faces: np.ndarray, opening: FrontOpening
                      ) -> np.ndarray | None:
    """The faces of a mesh with an opening cut into its front, or None if it should not be.

    The cut is kept only when it joins loops (fewer boundary loops than before: the neckline and
    the hem become one opening) and leaves the sheet in as many pieces as it was (bits cut off
    the strip's edges are dropped first, holes beside it filled again: ``_restore_holes``); it
    is tried from each of ``TOP_MARGINS`` above the lines in turn (only front-layer faces where
    the mesh has two layers, so never the back of a neckline). A mesh already open there
    loses nothing. A ``closed`` opening (a drawn neckline) must instead keep the loops as
    many as they were: it deepens the neck opening, it joins it to nothing; where the mesh has
    no neck opening at all (``FILLED_NECKS``: no boundary edge within the neckline's width
    above its bottom), the largest piece of the cut is the neck, one loop more.
    """
    mesh = FaceSubsets(faces)  # the half-edges sorted once for every count below
    whole = np.ones(len(mesh.faces), dtype=bool)
    before = mesh.connected_components(whole)[0]
    loops = len(mesh.boundary_loops(whole))
    rim = mesh.boundary_edges(whole)  # the uncut mesh's, for every try's _restore_holes
    filled = opening.closed and FILLED_NECKS and not _rim_at_neck(vertices, rim, opening)
    # The strip from the highest top once; each try keeps the part below its own top.
    strip = opening_faces(vertices, faces, opening, max(TOP_MARGINS))
    heights = np.asarray(vertices, dtype=np.float64)[faces].mean(axis=1)[:, 1]
    for margin in TOP_MARGINS:
        cut = strip & (heights <= opening.y[0] + margin)
        if not cut.any():
            continue
        cut = _largest_piece(mesh.faces, cut) if filled else _restore_holes(mesh.faces, rim, cut)
        keep = ~_restore_specks(vertices, mesh, cut)
        count, labels = mesh.connected_components(keep)
        if count > 1:  # slivers the strip cut off its edges
            sizes = np.bincount(labels, minlength=count)
            keep[np.flatnonzero(keep)[sizes[labels] < 0.01 * len(labels)]] = False
            count = mesh.connected_components(keep)[0]
        after = len(mesh.boundary_loops(keep))
        wanted = after == loops + int(filled) if opening.closed else after < loops
        if count <= before and wanted:
            return mesh.faces[keep]
    return None


def _rim_at_neck(vertices: np.ndarray, rim: np.ndarray, opening: FrontOpening) -> bool:
    """Whether a boundary edge (``rim``, (B, 2)) has a vertex between a drawn neckline's
    sides (its widest) above its bottom: the mesh has an opening at the neck."""
    v = np.asarray(vertices, dtype=np.float64)[np.unique(rim)]
    return bool(((v[:, 0] >= opening.left.min()) & (v[:, 0] <= opening.right.max())
                 & (v[:, 1] >= opening.y[-1])).any())


def _largest_piece(faces: np.ndarray, cut: np.ndarray) -> np.ndarray:
    """``cut`` (F,) bool with only its largest piece (cut faces joined by edges)."""
    index = np.flatnonzero(cut)
    if len(index) == 0:
        return cut
    count, labels = connected_components(faces[index])
    kept = np.zeros_like(cut)
    kept[index[labels == np.argmax(np.bincount(labels, minlength=count))]] = True
    return kept
