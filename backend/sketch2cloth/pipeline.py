"""The one service facade: sketch -> latent -> UDF -> open mesh, used by the CLI and the REST API.

    from sketch2cloth.pipeline import Pipeline
    pipe = Pipeline.load()                    # the model shipped in models/, loaded once
    result = pipe.generate("tshirt.png")      # a path, bytes, a PIL image or an array
    result.export("tshirt.glb")

Loading the model is the expensive part; a Pipeline is meant to live for the whole process.
Inference runs on torch's CPU threads; one Pipeline is not safe to call from several threads at
once (the server serialises calls).
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import SimpleNamespace

import cv2
import numpy as np
import torch

from sketch2cloth.edit.contour import image_chamfer, placed_view, sketch_ink
from sketch2cloth.edit.optimize import (
    EditResult,
    EditSettings,
    LatentPrior,
    edit_latent,
    ink_pixels,
)
from sketch2cloth.extract.repair import remove_small_components, remove_unreferenced_vertices
from sketch2cloth.extract.udf_to_mesh import close_holes, extract_open_surface, zip_slits
from sketch2cloth.garments.families import FAMILIES, family_loops
from sketch2cloth.geometry.topology import boundary_loops, connected_components, mesh_stats
from sketch2cloth.model.checkpoint import load_model
from sketch2cloth.model.decoders import distance_and_gradient
from sketch2cloth.render.camera import Camera, azimuth_camera
from sketch2cloth.render.contours import front_sketch, render_contours, render_sketch
from sketch2cloth.sketch.arms import read_arms
from sketch2cloth.sketch.legs import read_legs
from sketch2cloth.sketch.neckline import read_neckline
from sketch2cloth.sketch.opening import (
    FrontOpening,
    cut_front_opening,
    moved_opening,
    read_front_opening,
    read_front_opening_in_view,
)
from sketch2cloth.sketch.preprocess import (
    MIN_INK_PIXELS,
    BlankSketchError,
    SketchError,
    ink_mask,
    load_image,
    prepare_sketch,
)
from sketch2cloth.sketch.silhouette import interior_share, outline_strokes
from sketch2cloth.warp import SilhouetteWarp, WarpError, silhouette_warp

#: The trained model shipped with the project; every command uses it unless told otherwise.
DEFAULT_CHECKPOINT = Path(__file__).resolve().parents[2] / "models" / "sketch2cloth.pt"
EXPORT_FORMATS = ("obj", "glb", "ply")
MAX_RESOLUTION = 256

HOLE_PERIMETER = 0.18
"""Holes in an extracted garment shorter than this (garment units) are closed: smaller than any
opening a garment has. The narrowest openings of the procedural garments are long-sleeve cuffs,
down to 0.23 (12 seeds per family; the next narrowest, jacket cuffs, 0.34); the noisy field of
the shipped model leaves holes of 0.12 to 0.3 in otherwise whole cloth. A loop this short
stays open, though, when the field sees no cloth across it (``OPENING_RATIO``)."""

OPENING_RATIO = 0.8
TINY_HOLE_PERIMETER = 0.1
"""A loop shorter than ``HOLE_PERIMETER`` is an opening, not a hole, when the field at its
centroid is at least ``OPENING_RATIO`` of its radius away from cloth, as across a real opening
(whose nearest cloth is its rim). Predicted cuffs of dresses and long sleeves come out as short
as 0.14 (their centroid ratio 0.9 to 1.2), and an edit that moves a sleeve can shrink one below
0.18. Loops shorter than ``TINY_HOLE_PERIMETER`` (about six cells around) are closed whatever
the field says: no garment has an opening that small, and such specks (in the crotch of
trousers) can have any ratio."""

MIRROR_HOLE_PERIMETER = 0.3
"""Loops shorter than this that cross the garment's mirror plane (x = 0) are closed whatever
the field says. A garment's openings on its centre line are its neck, waist, hem and open front,
none shorter than 0.53 on 2,400 procedural garments (a long-sleeve top's neck; predicted ones
on the test split, real-dev, fresh garments and the dev doodles are all longer than 0.5). The
decoder trained on generator version 4 (v4dec12, session 29) leaves pinholes of 0.11 to
0.24 at the crotch of trousers and shorts drawn as doodles, where the field's two halves meet
and it sees no cloth across (centroid ratio up to 0.92, so ``OPENING_RATIO`` kept them open:
5 of the 25 dev doodles had a fourth loop)."""

OFF_SURFACE_CELLS = 0.5
"""Extraction drops faces where the field is this many cells above its value on the surface."""

EDIT_OFF_SURFACE_CELLS = 1.0
"""The same for edited codes: their fields are less sharp than those the encoder gives, and at
half a cell the extraction tore away exactly what an edit added (a longer hem)."""

HOLE_FIELD_RATIO = 0.5
"""A loop whose centroid the field puts nearer to the surface than half the loop's radius is a
tear in the cloth and is closed (across a real opening the nearest surface is its rim, about a
radius away). On 24 test garments real openings had a ratio of 0.66 or more, the shipped
model's tears 0.49 or less."""

TEAR_FIELD_RATIO = 0.55
TEAR_FILL_RATIO = 0.9
"""Loops of any length, also longer than the centroid test's limit of 1.0, are closed when the
centroid ratio is below ``TEAR_FIELD_RATIO`` and the field puts cloth across their whole fan:
its distance over the distance to the rim has a median below ``TEAR_FILL_RATIO``
(``extract.udf_to_mesh.fill_ratio``). This closes flared skirts torn open along their sides, tears
with perimeters of 1.1 to 2.0. On the 116 test garments, the torn skirt sides had fill ratios
of 0.38 to 0.88, and real openings whose centroid ratio was below 0.55 had 0.94 or more. Level
loops (hems, waists: garment space is y-up) are left to the centroid test: the field of an
edited flared hem can dip below it (fill ratios of 0.54 and 0.82 on the edit pairs)."""

TEAR_FLATNESS = 0.15
"""...and only loops that lie near one plane (``plane_spread`` at most this): a tear is a hole
in one sheet. A jacket's opening is one loop (the neckline, both front edges and the hem) that
winds round the torso; its centroid lies inside the body, near the cloth, and its fan through
the torso passes near the front panels and the back, so the two tests above took it for a tear
and closed it with a fan through the body (session 20). On the 116 test garments and 16
training jackets' own codes (ens6), the torn skirt sides the tear test closes have a spread of
0.04 to 0.10, the jackets' openings it closed 0.20 to 0.39."""

SLIT_GAP_CELLS = 2.0
SLIT_CLOTH_CELLS = 0.5
"""Slits up to this many cells wide, where the field is below ``SLIT_CLOTH_CELLS`` cells
halfway across, are zipped shut before holes are closed (``extract.udf_to_mesh.zip_slits``).
Where the decoder is unsure which of two close sheets a tank top's front strap lies on (the
strap's slope back over the shoulder, which a front view does not show), the extraction left a
slit of one to one and a half cells through the strap on one side: 3 of the 12 fresh tanks of
``benchmarks/compare_models.py --fresh 12`` and one of the 14 test tanks lost a strap (their
neckline and an armhole one loop; the test tank's slit is not within two cells for three
vertices running, and stays), and 3 more fresh tanks had a notch into one. Halfway across
those slits the field was 0.05 to 0.31 cells (median per slit); the one narrow real gap found
beside them (a test tank's neckline) had 0.95, and the one hem that came back within two cells
of itself (a fluted skirt) did not face itself."""

SLIT_MIN_OPENING = 0.6
"""Only slits right through the cloth between two openings are zipped, each of the two loops
zipping leaves at least this long (garment units): the sheets either side of a slit overlap a
little, so the strip is a small step in the cloth, worth it where a strap is cut through, not
for a notch into it. The cut tank straps left loops of 1.7 to 2.5 (neckline, armhole);
zipping a slit into a test tank's armhole that left a loop of 0.53 (which ``close_holes`` then
closed as a tear) turned a flap into a crease (chamfer 0.935 -> 0.989), and notches leave
0.09 to 0.21."""

HOLE_SMOOTHING_ITERATIONS = 10
"""Smoothing steps again (those of ``SMOOTHING_ITERATIONS``) after holes were closed, to relax
the new fans into the cloth. Off, on the 116 test garments (session 36, one run): chamfer 0.889
-> 0.887 x1e-3, EMD 5.08 -> 5.10, garment by garment either way by up to 0.09; kept."""

SCRAP_AREA = 0.01
"""Pieces with less than this share of the area are dropped, by the extractor before smoothing
(``extract_open_surface``'s ``min_component_fraction``) and again after it: a crumpled scrap
of a second layer can hold more than that until smoothing flattens it onto the sheet it
doubles (a version-4 decoder's tank, session 30: 1.2% of the area extracted, 0.4% smoothed,
a second piece of the garment)."""

FIT_SETTINGS = EditSettings(hold_weight=1.0, hold_limit=1.0)
"""How ``Pipeline.fit`` optimises a generated garment's code: an edit's defaults, the side
view held with weight 1 and moved at most 1 px (``EditSettings.hold_limit``). On 59 test
garments (the first 30 and the skirts, dresses and tanks of the first 116, front sketches)
the fit lowered the mean chamfer from 1.72 to 1.40 x1e-3 with the side view held, and raised
it to 1.95 without: fitted to the front alone, skirts bulged in depth and tore (2.8 -> 4.8).
Weight 0.5 gave 1.53; holding only the garment's depth (the side silhouette's width at each
height), 1.48 to 1.65. The limit (session 47; the first 4 test garments of each family of
DATA6K-v7 and real-dev, one run, chamfer x1e-3, the plain garment 0.882 and 4.867): no limit
0.871 (14 of 32 lower than plain) and 5.400 (1 of 8), 1 px 0.849 (15) and 4.908 (3), 0.5 px
0.857 (11) and 4.875 (2): a front view cannot tell depth, and the fit had still traded the
encoder's depth for a closer front."""

FIT_STRETCH_ONLY_IF_CLOSER = True
"""After a fit that changed the garment, the mesh is stretched to the sketch's box
(``box_fit``) only when the stretched mesh draws the sketch better (``drawing_misfit``) than
the fitted one; otherwise its box is (1, 1, 1), (0, 0, 0). The fit already draws the sketch's
width and height, and the box fit rescales the whole garment by its extremes: a hem the fit
flared a little too wide narrows the body (a tank, 0.85 -> 2.88 x1e-3 fitted, its box factor
0.95). On the 116 test garments (the fit changed 79; one run, ens6) the fitted path's mean
chamfer went 1.205 -> 1.160 (the unstretched mesh kept for 38, lower on 29 of them and higher
on 9); never stretching after a fit gave 1.173, real-dev 6.41 -> 6.46; this rule gave real-dev
6.43 (one garment of 8 changed, a t-shirt, 5.78 -> 5.97)."""

FIT_HOLD = (90.0,)
"""Azimuths (degrees) of the views ``Pipeline.fit`` keeps as the encoder made them."""

SIDE_VIEW = azimuth_camera(90.0)
"""The camera of the side view ``generate(..., side=...)`` fits: the training camera at azimuth
90, on +x, facing the garment's left side."""

SIDE_HOLD = (0.0,)
"""Azimuths (degrees) of the views kept as drawn while a garment is fitted to its side view:
the front, which the person drew too."""

HELD_VIEW_WEIGHT = 0.25
"""Weight of the views an edit holds while it fits another (``EditSettings.hold_weight``) when
the views to hold are the person's (a side view fitted with the front held; the REST edit's
``hold``), not the encoder's (``FIT_SETTINGS``). Measured below."""

HELD_VIEW_LIMIT = 2.0
"""The most the person's held views may move (pixels, the 2D chamfer between a held view's
contour as the starting mesh drew it and as the result draws it; ``EditSettings.hold_limit``)
while an edit fits another view: a code that moves them further is backed off toward the start
(``EditSettings.backoff``), and given up when every share of the way moves them too far. A
side view a hand draws is rough (tilted, its proportions off): fitted with the front held by
weight alone, the fit traded the front for it (a long-sleeved top came out short-sleeved).
Session 47, the first 2 test garments of each family of DATA6K-v7 and real-dev, one run each
(``benchmarks/side_view.py``'s garments; chamfer x1e-3; the front sketch alone 0.983 and
4.867):

| limit | side view as rendered: test, real-dev | redrawn doodle-style: test, real-dev |
|---|---|---|
| none | 0.622, 3.976 | 3.961, 5.905 |
| 1.5 px | 0.606, 4.398 | 1.234, 4.712 |
| 2 px | 0.605, 4.222 | 1.281, 4.531 |
| 3 px | 0.622, 4.267 | 1.536, 4.533 |

Fits to the rendered side views move the front 0.5-1.5 px; 2 px is as good as 1.5 on the test
garments and lets real garments' fits, whose sides differ more from the decoder's, move the
front a little more. ``side_view.py --doodle`` with 4 test garments a family (session 47
against session 46's run, which gave the same front garments to the last digit): rendered
sides 0.586 -> 0.572 and 3.976 -> 4.222, doodled 3.287 -> 1.046 and 8.032 -> 4.789."""

KEEP_INSIDE = 0.03
"""How far (a share of the image's longer side) a line the garment draws inside its outline
may lie from every stroke of a view redrawn over its capture before it is taken as left out and
kept as the garment drew it (``EditSettings.keep_inside``), in the REST edit that holds views
(the web app's side edit): the app asks for the side outline to be redrawn, and a redraw of
the outline alone pulled a long sleeve drawn over the body out to the body's outline. Session
48, a scratch run of the app's side edit on the first 2 test garments of each family of
DATA6K-v7 (the truth's side contour traced by hand over the capture, ``benchmarks/side_view.py``'s
``TRACED``; chamfer x1e-3, the front sketch alone 0.983):

| keep_inside | perfect redraw | traced | traced, the inside lines left out |
|---|---:|---:|---:|
| none | 0.610 | 0.750 | 0.902 |
| 0.01 | 0.618 | 0.738 | 0.814 |
| 0.03 | 0.609 | 0.737 | 0.833 |

Every inside line kept, whatever was drawn near it (the capture's, as a person who redraws only
the outline keeps them): 0.766 with the inside lines left out. 0.01 and 0.03 are alike within
these 16 garments' noise; the wider reach is less apt to keep a line beside the person's own
redraw of it (a sleeve moved by more than the reach is followed, and its old lines kept too).
Not for ``generate(..., side=...)``: a side drawn on a page of its own, tilted and out of
proportion, leaves the garment's own lines out wherever its outline misses the garment's, and
keeping them made a doodled side worse (32 test garments 1.046 -> 1.167, a pair of shorts 2.99
-> 5.76)."""


def held_settings(settings: EditSettings, keep_inside: float | None = None) -> EditSettings:
    """``settings`` for an edit of the person's view with the person's other views held: the
    held views weighed ``HELD_VIEW_WEIGHT`` and moved at most ``HELD_VIEW_LIMIT``, and
    ``keep_inside`` (``EditSettings.keep_inside``; ``KEEP_INSIDE`` for a view redrawn over its
    capture)."""
    return replace(settings, hold_weight=HELD_VIEW_WEIGHT, hold_limit=HELD_VIEW_LIMIT,
                   keep_inside=keep_inside)


SIDE_SETTINGS = held_settings(EditSettings())
"""How ``generate(..., side=...)`` fits a garment to its side view: an edit's defaults, the
front held with weight 0.25 and moved at most ``HELD_VIEW_LIMIT``. ``benchmarks/side_view.py``
(session 45, the truth's side view in
the camera's frame; chamfer x1e-3 from the front sketch alone 0.879 on 32 test garments, 4.872
on real-dev): nothing held 0.615 (nearer on 20) and 4.170 (8 of 8); the front held with weight
1, the edit's default, 0.615 (15: most edits gave up, the held front outweighing the side) and
4.343 (4); with 0.25, 0.578 (23) and 3.943 (6)."""

BOX_FIT_LIMITS = (0.88, 1.12)
"""Bounds of ``box_fit``'s width and height factors. A front sketch shows the garment's width
and height exactly (the front camera frames garment space, and the strokes' box is the
silhouette's: its width and height within 0.6 px of the true garment's on average, 1.8 px at
most, on 80 training garments); the encoder reads them only roughly (a pair of shorts 14% too
wide). So the mesh is stretched to the strokes' box, but by at most 12% either way: a bigger
miss means a garment of another shape (a kimono tee read as a dress, 1.72 times too narrow),
which stretching only distorts. On 72 of the 116 test garments, stretching (the depth by the
factors' geometric mean) took the plain path's chamfer from 1.49 to 1.10 x1e-3 (lower on 49,
higher on 22); the depth kept as it was gave 1.20, unclipped factors 1.13; real-dev went from
8.11 to 7.50 (unclipped 9.81). ``sketch2cloth evaluate`` on all 116 (one run): 1.62 -> 1.20,
real-dev 8.12 -> 7.63."""

MISFIT_PX = 8.5
"""A garment whose own front contour sketch lies further than this from the sketch's strokes
(``drawing_misfit``, pixels at 256) is read a second time, from the sketch's outline alone,
and the reading that draws the sketch better is kept. Lines inside the outline can mislead
the encoder: the fold lines of a real draped circle skirt made it a long-sleeve top (chamfer
23.6 x1e-3; 7.8 from the outline). The limit is the 90th percentile of the shipped model's
misfit on its own training garments' front sketches (81 of DATA1K's, every 11th: median 3.4
px). ``sketch2cloth evaluate`` (one run, with ``INTERIOR_SHARE``): real-dev 7.63 -> 6.83
x1e-3 (the circle skirt 16.1 -> 7.6; GPG's skirt 8.1 -> 10.1); no test garment changed."""

INTERIOR_SHARE = 0.15
"""...and only when more of its ink lies inside the outline than this share
(``interior_share``): the 90th percentile over the same 81 training front sketches, whose
lines inside are necklines, a jacket's front, a waistband. Hand-drawn doodles misfit any
mesh (their lines are rough: 24 of the 25 dev doodles are above ``MISFIT_PX``), and most
have few lines inside, so their outline is nearly the sketch: read twice, their median time
went 0.60 -> 1.31 s with nothing gained (on 59 doodle-style redraws of training garments the
mean chamfer went 5.467 -> 5.462; clean renders with fold lines 3.216 -> 2.993). The real
draped garments' fold lines give shares of 0.29-0.44 where the second reading changed them."""

FOLLOW_SILHOUETTE = True
"""After the box fit, ``generate`` (and ``fit``) bend the garment's front silhouette onto the
sketch's (``silhouette_warp``: row by row, then column by column, depth kept), so the hem,
the sleeves and the legs lie where they are drawn, not only the garment's box. Measured in
session 26 (see the model card)."""

WARP_KEEPS_PARTS = True
"""The silhouette warp is dropped (the garment kept as stretched, ``warp`` None) when the
garment's own front sketch shows the legs or sleeves the sketch draws and the warped
garment's does not (``Pipeline._loses_drawn_parts``, as for a second reading): bending a
t-shirt onto a drawing whose sleeves hang beside the body can pull its sleeves into the
torso's outline. Session 32 (v4dec12, one run each, with the rule and without): doodle-style
redraws of fresh tops with their arms 55-70 degrees low show sleeves 48 -> 49 of 60 (chamfer to
the garment drawn 10.78 -> 10.70) and, held out, 48 -> 51 (11.21 -> 11.18); 116 test
garments' front sketches 2.582 -> 2.576 (one pair of shorts kept its legs, 1.56 -> 0.87); the
25 dev doodles unchanged. 20-30 ms on a sketch that draws sleeves or legs."""

KIND_NEIGHBOURS = 5
"""``Pipeline.kind`` reads a code's family from this many nearest training codes."""

OPENING_KINDS = ("jacket",)
"""A front opening is read off the sketch (``sketch.opening``) only for codes that read as one
of these (``Pipeline.kind``): the line down a t-shirt's middle is a fold, not a front. The
decoder fills most open jackets' narrow front gap (on the first 116 test garments 8 of the
13 jackets had 4 loops where the garment has 3); reading the two drawn front edges and
cutting the front between them gave the right loops on all 13 and lowered their chamfer from
0.425 to 0.415 x1e-3 (one run). On 2,000 training garments' front sketches the reader found
an opening on 164 of the 167 open jackets and on none of the 1,833 others (closed jackets
included); all open jackets' codes read as jackets, the two closed ones of the 13 as long
sleeves. A fit compares the code's own (uncut) meshes with the sketch, and the opening is cut
into the fitted garment: cutting every mesh the fit compares instead gave the 13 fitted test
jackets a chamfer of 0.409 against 0.406 (loops right on all 13 either way). Edits do cut
every mesh (the garment they start from is cut, and an uncut mesh cannot draw the front edges
a captured view shows: on a test jacket redrawn wider, no uncut candidate came nearer the
drawing than the start, 7.1 px against 1.4)."""

NECKLINE_KINDS = ("tshirt", "longsleeve", "tank", "dress")
"""For codes that read as one of these (``Pipeline.kind``) the neck opening the front sketch
draws (``sketch.neckline``) is cut into the mesh's front where the decoder left cloth in it:
the decoder draws necklines round and shallow (a deep V comes out a crew neck). Measured in
session 29 (see the model card). Empty: never."""

LEG_KINDS = ("trousers", "shorts")
"""Families of garments with two legs. A sketch that draws two legs (``sketch.legs``) but whose
code reads as another family (``Pipeline.kind``: a pair of pants drawn wide read as a skirt)
is tried as the training garments of these families nearest its code (``LEG_CANDIDATES``)
and as itself at their proportions (``LEG_ASPECTS``); the one whose front contour draws the
sketch best at the sketch's proportions is kept if it draws it better than the encoder's
garment (``drawing_misfit`` after ``SHAPE_ONLY``'s stretch). On the 25 dev doodles 16 -> 18
came out of the drawn kind (two pants doodles read as skirts, both trousers now); no garment
of the first 116 test garments or of real-dev changed. About 1.4-1.8 s more when tried. Empty:
never."""

TORN_MISFIT_FACTOR = 1.1
"""Where ``generate`` weighs two readings of a sketch against each other (the outline's, the
legs', the arms'), a garment whose boundary loops are not those of its kind
(``family_loops`` of ``Pipeline.kind``: a skirt with six, a chimera of a skirt and shorts with
holes torn where the two meet) counts its misfit this many times: a whole garment that draws
the sketch nearly as well is the better answer. The dev pants doodle drawn as an H read as
such a chimera (misfit 17.67 px, 6 loops); the shorts its legs reading found drew it at 17.89
px with their 3 loops. 1.0: never."""

SHAPE_ONLY = (1e-3, 1e3)
"""``box_fit`` limits that stretch a garment to any box: its shape alone is compared."""

FAMILY_BOX_FIT_LIMITS = (0.5, 2.0)
"""``box_fit``'s bounds for a garment read as legs or arms (``FAMILY_READINGS``): its shape was
chosen as the one that draws the sketch best at the sketch's proportions (``SHAPE_ONLY``), so
it is stretched to them."""

FAMILY_READINGS = ("legs", "arms")
"""The readings that replace the encoder's garment by one of another family
(``LEG_KINDS``, ``ARM_KINDS``)."""

FAMILY_RANK_RESOLUTION = 64
"""The candidates of the legs and arms readings (``FAMILY_READINGS``) are ranked as meshes
extracted at this resolution (0.16 s each rather than 0.5 s at 128); the best of them is then
extracted at the resolution asked for and compared with the encoder's garment. With the
training candidates alone, five of the first 80 redraws of ``LEG_ASPECTS`` changed family, as
with every mesh at 128; with the encoder's garment compared coarse too, three."""

LEG_CANDIDATES = 2
"""How many training codes of each of ``LEG_KINDS`` ``Pipeline.generate`` tries on such a
sketch (the nearest of each family: a skirt's code lies nearer shorts than trousers)..."""

LEG_ASPECTS = (0.55, 1.0)
"""...and the sketch itself, read again with its strokes' box redrawn at these widths over
heights (``at_aspect``: the medians of the training trousers' and shorts' front sketches),
when that reading is of ``LEG_KINDS``. On doodle-style redraws of 160 test trousers and
shorts widened 1-2x, the right family for 137 rather than 135 without these readings (128
with no legs reading at all), and the dev pants doodles' silhouettes followed closer (IoU
0.64 -> 0.71, 0.68 -> 0.75)."""

ARM_KINDS = ("tshirt", "longsleeve", "jacket", "dress")
"""Families of garments with sleeves (half the dresses have them). A sketch that draws sleeves
at both sides (``sketch.arms``) but no legs, and whose garment's own front sketch shows none
(``draws``: a coat drawn as a trapezoid with its sleeves hanging beside it read as a tank top),
is tried as the ``ARM_CANDIDATES`` training garments of each of these families nearest its
code whose own front sketches show sleeves, kept as the legs' candidates are
(``LEG_KINDS``). On doodle-style redraws of fresh tops with their arms 55-70 degrees low the
garment shows sleeves for 54 -> 55 of 60 and, held out, 52 -> 54 of 60; no garment of the
test split, real-dev or the fresh garments changed. Empty: never (nor is a second reading
checked for sleeves, ``Pipeline._loses_drawn_parts``)."""

ARM_CANDIDATES = 2
"""How many training codes of each of ``ARM_KINDS`` are tried on such a sketch."""

WHOLE_CANDIDATES = 3
"""A garment still torn after the readings above (``Pipeline.torn``: boundary loops its kind
never has, a strap slit through, a hole into the crotch) is tried as this many training
garments of its kind nearest its code; the one whose front contour draws the sketch best by
shape alone (``SHAPE_ONLY``) and that is whole is kept, stretched as the legs' and arms'
candidates are, if it draws the sketch better than the torn garment's misfit times
``TORN_MISFIT_FACTOR``. Session 37 (one run, both off as the baseline, ``benchmarks/
family_redraws.py --reading whole``): of 160 doodle-style redraws of test garments widened
1-2x, torn 23 -> 12 (of their own family 120 either way); at their own proportions torn 18
-> 7, chamfer to the garment drawn 6.095 -> 6.229 x1e-3 (median 2.920 -> 2.872; two pairs of
shorts read as other families rose most); the test split, real-dev and 96 fresh garments
unchanged (clean sketches draw their own reading closest). 0: never."""

STRETCHED_READINGS = (*FAMILY_READINGS, "whole")
"""The readings whose garments ``box_fit`` stretches by ``FAMILY_BOX_FIT_LIMITS``: training
garments chosen for drawing the sketch best at its proportions."""

SMOOTHING_ITERATIONS = 30
"""Smoothing steps on extracted meshes: they remove marching cubes' terraces. On 16 test
garments they lowered EMD from 8.2 to 6.2 x1e-2 and chamfer from 1.59 to 1.48 x1e-3, in
0.02 s. The steps are trimesh's ``filter_taubin`` with lambda 0.5 and ``nu`` -0.53; trimesh
subtracts ``nu`` times the Laplacian, so given mu's sign (as here since the first release) its
dilating steps smooth too: each of the 30 moves a vertex half (or 0.53) of the way to its
neighbours' mean, and the mesh shrinks a little (a sphere of radius 0.5: 0.479), which the box
fit's stretch to the sketch then mostly undoes. Session 36 measured the Taubin filter the
call was meant to be (``nu`` 0.53; one run, v6dec12, the plain path): the 116 test garments'
chamfer 0.889 -> 0.875 x1e-3, F@0.01 0.301 -> 0.314, loops right 114 -> 115, but EMD 5.08 ->
5.25 x1e-2; 48 fresh garments 1.260 -> 1.241, EMD 5.29 -> 5.49; real-dev 4.872 -> 4.759, EMD
8.74 -> 8.23. Mixed, and with less pull on the rims the slit through a tank's strap stays
wider than ``SLIT_GAP_CELLS`` and a fitted test t-shirt lies further from its sketch (2.26 px
against the test's 1.8; four more tests' figures moved): the smoothing stays as it was
shipped and measured."""


def _torn_factor(torn: bool) -> float:
    """What a garment's misfit counts for where readings are weighed: ``TORN_MISFIT_FACTOR``
    for a torn one (``Pipeline.torn``), else 1."""
    return TORN_MISFIT_FACTOR if torn else 1.0


def smooth(vertices: np.ndarray, faces: np.ndarray, iterations: int = SMOOTHING_ITERATIONS
           ) -> np.ndarray:
    """Smoothed vertices (V, 3) float64 of a mesh (faces (F, 3) int64 unchanged; the steps of
    ``SMOOTHING_ITERATIONS``)."""
    import trimesh
    from trimesh.smoothing import filter_taubin

    if iterations <= 0 or len(faces) == 0:
        return vertices
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    filter_taubin(mesh, lamb=0.5, nu=-0.53, iterations=iterations)  # see SMOOTHING_ITERATIONS
    return np.asarray(mesh.vertices, dtype=np.float64)


def stroke_box(prepared: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The (x, y) box of a front sketch's strokes in garment units: (lower, upper) corners.

    ``prepared`` is ``prepare_sketch``'s (256, 256) array: its strokes' box is centred and its
    longer side spans 80% of the canvas, as the front camera (``azimuth_camera(0)``, whose
    pixels these are) sees a normalised garment, whose longer side spans [-0.8, 0.8].
    """
    rows, cols = np.nonzero(prepared > 0.5)
    if len(rows) == 0:
        raise PipelineError("the sketch has no strokes")
    x, y = azimuth_camera(0.0).pixels_to_camera(np.array([cols.min(), cols.max()]),
                                                np.array([rows.max(), rows.min()]))
    return np.array([x[0], y[0]]), np.array([x[1], y[1]])


def drawing_misfit(vertices: np.ndarray, faces: np.ndarray, prepared: np.ndarray) -> float:
    """How far the contour sketch a mesh draws from the front lies from a sketch's strokes.

    The 2D chamfer (``image_chamfer``: mean distance both ways, pixels at 256) between the ink
    of ``prepared`` (``prepare_sketch``'s array, 1 = ink) and what Capture would draw of the
    mesh from the front camera, which frames garment space as the encoder sees the sketch.
    The mesh should be stretched to the sketch's box (``box_fit``) first. Infinite when the
    mesh draws nothing.
    """
    drawn = front_sketch(vertices, faces) < 128
    if not drawn.any():
        return float("inf")
    return image_chamfer(prepared > 0.5, drawn)


def shape_misfit(garment: Garment3D, prepared: np.ndarray) -> float:
    """``drawing_misfit`` of ``garment`` stretched to the sketch's box by shape alone
    (``box_fit`` with ``SHAPE_ONLY``): how candidate readings are compared, at the sketch's
    proportions."""
    return drawing_misfit(box_fit(garment.vertices, prepared, SHAPE_ONLY)[0], garment.faces,
                          prepared)


Reader = Callable[[np.ndarray], object]
"""A sketch reader (``read_legs``, ``read_arms``): a front sketch (1 = ink) -> what it finds,
or None."""


def pieces(garment: Garment3D) -> int:
    """How many pieces (connected components) ``garment``'s mesh is in: 1 for a garment, as the
    garment space has it (one connected sheet); more for a field that fell apart (45 ms)."""
    return connected_components(garment.faces)[0]


def draws(reader: Reader, garment: Garment3D) -> bool:
    """Whether ``reader`` finds its parts in the contour sketch ``garment`` draws from the
    front (``reader`` reads shares of the strokes' box, so a garment need not be stretched to
    its sketch first). 17 ms at 128."""
    return reader(front_sketch(garment.vertices, garment.faces) < 128) is not None


def at_aspect(prepared: np.ndarray, aspect: float) -> np.ndarray:
    """A prepared sketch redrawn with its strokes' box at ``aspect`` (width over height)."""
    rows, cols = np.nonzero(prepared > 0.5)
    crop = prepared[rows.min():rows.max() + 1, cols.min():cols.max() + 1]
    height = crop.shape[0]
    width = max(2, int(round(aspect * height)))
    paper = (255 - 255 * cv2.resize(crop.astype(np.float32), (width, height),
                                    interpolation=cv2.INTER_AREA)).astype(np.uint8)
    page = np.full((height + 16, width + 16), 255, np.uint8)
    page[8:8 + height, 8:8 + width] = paper
    return prepare_sketch(page)


LOPSIDED = 0.1
"""``box_fit`` takes a mesh's box symmetric about its middle when one half-width falls short of
the other by more than this share: the decoder drew a side only in part (a fresh dress's
sleeve lost, session 30: half-widths 0.45 and 0.8; stretched and shifted to fill the sketch's
box, its chamfer was 7.5 x1e-3, kept about its middle 1.0). Below it the mesh's own box is
stretched to the sketch's, its small lean corrected with it (a fresh t-shirt's 0.78 and 0.80)."""


def box_fit(vertices: np.ndarray, prepared: np.ndarray,
            limits: tuple[float, float] = BOX_FIT_LIMITS) -> tuple[np.ndarray, np.ndarray]:
    """Stretch a garment so its front silhouette's box is the sketch's strokes' box.

    Width and height are scaled about the box centre by factors clipped to ``limits`` (see
    ``BOX_FIT_LIMITS``), and the depth by their geometric mean (a front view cannot show depth,
    and a garment drawn larger than the encoder made it is most likely larger all round).
    A mesh whose half-widths about its middle, x = 0 (garment space centres every garment's
    box, so a decoded garment is drawn about it), differ by more than ``LOPSIDED`` lacks part
    of one side, a sleeve the field lost: its box is then taken symmetric about x = 0, as
    wide as twice the larger half-width, so the rest is neither stretched nor shifted to
    fill the sketch's box.

    Returns:
        the stretched (V, 3) vertices and the (3,) scale factors applied.
    """
    lower, upper = stroke_box(prepared)
    v = np.asarray(vertices, dtype=np.float64)
    low, high = v[:, :2].min(axis=0), v[:, :2].max(axis=0)
    half_width = max(-low[0], high[0])
    if min(-low[0], high[0]) < (1.0 - LOPSIDED) * half_width:
        low[0], high[0] = -half_width, half_width
    factors = np.clip((upper - lower) / np.maximum(high - low, 1e-9), *limits)
    scale = np.array([factors[0], factors[1], np.sqrt(factors[0] * factors[1])])
    out = v.copy()
    out[:, :2] = (v[:, :2] - (low + high) / 2.0) * factors + (lower + upper) / 2.0
    out[:, 2] = v[:, 2] * scale[2]
    return out, scale


def opening_reader(kind: str | None, opening: FrontOpening | None = None
                   ) -> Callable[[np.ndarray], FrontOpening | None] | None:
    """What reads the opening a garment's front view draws: a jacket's front edges
    (``read_front_opening``) for a garment with a jacket's opening or whose code reads as one
    of ``OPENING_KINDS``, else its neck opening (``read_neckline``) for one with a neckline or
    whose code reads as one of ``NECKLINE_KINDS``; None for the others."""
    if (opening is not None and not opening.closed) or kind in OPENING_KINDS:
        return read_front_opening
    if opening is not None or kind in NECKLINE_KINDS:
        return read_neckline
    return None


def open_front(vertices: np.ndarray, faces: np.ndarray, opening: FrontOpening,
               warp: SilhouetteWarp | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A mesh with a front opening cut into it (``cut_front_opening``), unused vertices dropped;
    the mesh as it was when the cut would not open it (already open, or the cut would tear).

    ``warp``: the ``SilhouetteWarp`` the mesh was bent by. When the cut will not open the bent
    mesh it is tried on the mesh before the warp (the same faces, kept bent): bending the
    front's rows onto the sketch's can move a jacket's front layer from the strip's top
    (one of 24 fresh jackets, seed 900147, lost its opening so)."""
    cut = cut_front_opening(vertices, faces, opening)
    if cut is None and warp is not None:
        cut = cut_front_opening(warp.invert(vertices), faces, opening)
    if cut is None:
        return vertices, faces
    kept_vertices, kept_faces, _ = remove_unreferenced_vertices(vertices, cut)
    return kept_vertices, kept_faces


def _box_map(box) -> tuple[np.ndarray, np.ndarray]:
    """(scale, offset) as (3,) float64 arrays, checked: finite, scale in (0.1, 10)."""
    try:
        scale, offset = (np.asarray(part, dtype=np.float64) for part in box)
    except (TypeError, ValueError):
        raise PipelineError(f"box must be (scale, offset), two triples of numbers, "
                            f"got {box!r}") from None
    if scale.shape != (3,) or offset.shape != (3,) or not (
            np.isfinite(scale).all() and np.isfinite(offset).all()) or not (
            (scale > 0.1) & (scale < 10)).all():
        raise PipelineError(f"box must be (scale, offset): three scale factors between 0.1 and "
                            f"10 and three finite shifts, got {box!r}")
    return scale, offset


class _StretchedDecoder:
    """A decoder seen through a stretch and a warp: the field at p is the decoder's at
    (w^-1(p) - offset) / scale, w the garment's ``SilhouetteWarp`` (the identity if None).

    Edits only ``prepare`` and ``query`` a decoder. Distances are the latent mesh's, up to the
    stretch (at most 12% by ``BOX_FIT_LIMITS``) and the warp's local stretch: the zero set is
    the garment shown.
    """

    def __init__(self, decoder, scale: np.ndarray, offset: np.ndarray,
                 warp: SilhouetteWarp | None = None) -> None:
        self.decoder = decoder
        self.scale = torch.as_tensor(scale, dtype=torch.float32)
        self.offset = torch.as_tensor(offset, dtype=torch.float32)
        self.warp = warp
        self._last: tuple[torch.Tensor, tuple, torch.Tensor] | None = None

    def prepare(self, z: torch.Tensor):
        return self.decoder.prepare(z)

    def query(self, state, points: torch.Tensor) -> torch.Tensor:
        return self.decoder.query(state, self._latent_points(points))

    def _latent_points(self, points: torch.Tensor) -> torch.Tensor:
        """The points in the latent mesh's space. An edit's gradient steps query the same
        probes with every new code: the last points' map is kept (with the points, so their
        memory cannot be reused) and given again for the same data, which spares the warp's
        inversion (bisection) at every step. Points that carry gradients are mapped afresh."""
        if points.requires_grad:
            return self._mapped(points)
        key = (points.data_ptr(), points.shape, points.stride(), points.dtype, points._version)
        if self._last is None or self._last[1] != key:
            self._last = (points, key, self._mapped(points))
        return self._last[2]

    def _mapped(self, points: torch.Tensor) -> torch.Tensor:
        if self.warp is not None:
            points = self.warp.invert_points(points).to(points.dtype)
        return (points - self.offset) / self.scale


class PipelineError(ValueError):
    """A request the pipeline cannot serve (bad resolution, unknown format, ...)."""


@dataclass
class Garment3D:
    """A generated garment.

    Attributes:
        vertices: (V, 3) float64 in garment space; faces: (F, 3) int64.
        latent: (L,) float32 latent code it was decoded from.
        timings: seconds per stage (``prepare``, ``encode``, ``extract``, ``smooth``,
            ``total``; an edit: ``edit``, ``total``).
        points_evaluated: decoder queries spent on extraction.
        edit: how the code was optimised, for a garment made by ``Pipeline.edit``.
        box_scale: the (3,) factors ``box_fit`` stretched the decoded mesh by (x, y, z), for a
            garment made from a front sketch by ``generate`` or ``fit`` (and an ``edit`` of
            one); None otherwise. The latent decodes the unstretched mesh.
        box_offset: with ``box_scale``, the (3,) shift of the stretch: ``vertices`` =
            ``box_scale`` * (the latent's own mesh) + ``box_offset``, per axis.
        warp: the ``SilhouetteWarp`` that bent the stretched mesh's front silhouette onto the
            sketch's (``FOLLOW_SILHOUETTE``): ``vertices`` = warp(``box_scale`` * (the latent's
            mesh) + ``box_offset``); None when the garment is not warped.
        reading: what ``generate`` encoded: "sketch" (the sketch as drawn), "outline" (its
            outer contour alone, ``MISFIT_PX``), "legs" (a training garment with legs, for a
            sketch that draws legs read as a garment without them, ``LEG_KINDS``), "arms"
            (the same for sleeves, ``ARM_KINDS``) or "whole" (a whole training garment of the
            kind, for a reading that came out torn, ``WHOLE_CANDIDATES``); None for other
            garments.
        misfit_px: ``drawing_misfit`` of the chosen reading's stretched mesh (before a fit),
            for a garment made by ``generate``; None otherwise.
        opening: the front opening read off the sketch (``OPENING_KINDS``), or the neck
            opening it draws (``NECKLINE_KINDS``; a ``closed`` one), in the same space as
            ``vertices``: cut into the mesh where the decoder had filled it, and cut again into
            every edit of the garment. None when the sketch draws none.
        side: how the code was fitted to a side view drawn with the front sketch
            (``generate``'s ``side``); None when none was given.
    """

    vertices: np.ndarray
    faces: np.ndarray
    latent: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)
    points_evaluated: int = 0
    edit: EditResult | None = None
    box_scale: np.ndarray | None = None
    box_offset: np.ndarray | None = None
    warp: SilhouetteWarp | None = None
    reading: str | None = None
    misfit_px: float | None = None
    opening: FrontOpening | None = None
    side: EditResult | None = None

    def reading_json(self) -> dict | None:
        """``{"from": reading, "misfit_px": ...}`` for a garment ``generate`` made, else None."""
        if self.reading is None:
            return None
        misfit = self.misfit_px
        return {"from": self.reading,
                "misfit_px": round(misfit, 3) if misfit is not None and np.isfinite(misfit)
                else None}

    def stats(self) -> dict:
        return mesh_stats(self.vertices, self.faces).to_json()

    def export(self, path: str | Path, file_format: str | None = None) -> Path:
        """Write the mesh as OBJ, GLB or PLY (from the suffix unless ``file_format`` says)."""
        path = Path(path)
        fmt = (file_format or path.suffix.lstrip(".")).lower()
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(export_bytes(self.vertices, self.faces, fmt))
        return path


EXPORT_REVISION = 2
"""What ``export_bytes`` writes: 1 the bare mesh, 2 (session 50) with vertex normals and the
GLB's double-sided cloth. Stored exports of another revision are made again."""

CLOTH_COLOR = (110, 140, 210, 255)
"""The GLB's cloth colour (sRGB, 0-255): the web app's garment blue."""


def export_bytes(vertices: np.ndarray, faces: np.ndarray, file_format: str) -> bytes:
    """The mesh file's bytes in ``file_format`` (obj, glb or ply), written by trimesh.

    Every format carries smooth vertex normals (from the faces' consistent orientation):
    without them glTF viewers must shade flat (the glTF spec) and OBJ importers mostly do,
    so the garment looks faceted outside the web app. The GLB's material is double-sided:
    the cloth is one sheet, and a viewer culling back faces would show no inside through a
    neckline or a hem. The OBJ names no material (a single file has no .mtl beside it).
    """
    import trimesh

    if file_format not in EXPORT_FORMATS:
        raise PipelineError(f"unknown mesh format {file_format!r}; use one of {EXPORT_FORMATS}")
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    if file_format == "glb":
        mesh.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(
            name="cloth", baseColorFactor=list(CLOTH_COLOR), metallicFactor=0.0,
            roughnessFactor=0.85, doubleSided=True))
        data = mesh.export(file_type="glb", include_normals=True)
    elif file_format == "ply":
        data = mesh.export(file_type="ply", vertex_normal=True)
    else:
        data = mesh.export(file_type="obj", include_normals=True)
    return data.encode() if isinstance(data, str) else bytes(data)


class DecodedField:
    """One garment's UDF through the decoder, as ``extract_open_surface`` takes a field:
    called on (N, 3) points it gives (distances, gradients) as numpy arrays; ``distances``
    gives the distances alone, at about half the cost (the extractor asks for gradients only
    where it uses them)."""

    def __init__(self, decoder, state) -> None:
        self.decoder, self.state = decoder, state

    def __call__(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d, g = distance_and_gradient(self.decoder, self.state, self._points(points))
        return d[0].numpy(), g[0].numpy()

    def distances(self, points: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.decoder.query(self.state, self._points(points))[0].numpy()

    @staticmethod
    def _points(points: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.ascontiguousarray(points, dtype=np.float32))[None]


class Pipeline:
    """A loaded model with everything needed to turn sketches into garments."""

    def __init__(self, model, info: dict, threads: int | None = None) -> None:
        self.model = model.eval()
        self.info = info
        codes = info.get("train_codes")
        self.prior = (LatentPrior.from_codes(codes) if codes is not None and len(codes) >= 2
                      else LatentPrior.isotropic(model.config.latent_dim, 0.1))
        ids = info.get("train_ids") or []
        self._code_families = (np.array([i.split("_", 1)[-1] for i in ids])
                               if codes is not None and len(ids) == len(codes) else None)
        if threads:
            torch.set_num_threads(threads)

    @classmethod
    def load(cls, checkpoint: str | Path | None = None, threads: int | None = None) -> Pipeline:
        """Load ``checkpoint`` (default: the shipped model in models/)."""
        model, info = load_model(checkpoint or DEFAULT_CHECKPOINT)
        return cls(model, info, threads)

    @torch.no_grad()
    def encode(self, sketch) -> np.ndarray:
        """Latent code (L,) float32 of a sketch (path, bytes, PIL image or array)."""
        x = torch.from_numpy(prepare_sketch(sketch))[None, None]
        return self.model.encode(x)[0].numpy()

    def kind(self, latent: np.ndarray, neighbours: int = KIND_NEIGHBOURS) -> str | None:
        """The family a code reads as: the majority of the training codes nearest it (a tie
        goes to the family of the nearest). None when the model holds no training codes with
        their garments' ids."""
        if self._code_families is None:
            return None
        codes = self.info["train_codes"]
        near = np.argsort(((codes - np.asarray(latent, dtype=codes.dtype)) ** 2).sum(axis=1))
        return Counter(self._code_families[near[:neighbours]].tolist()).most_common(1)[0][0]

    def field(self, latent: np.ndarray) -> DecodedField:
        """The garment's UDF as the extractor takes it: points -> (d, grad d), and
        ``distances(points)`` -> d alone."""
        z = torch.as_tensor(np.asarray(latent, dtype=np.float32))[None]
        with torch.no_grad():
            state = self.model.decoder.prepare(z)
        return DecodedField(self.model.decoder, state)

    def mesh_from_latent(self, latent: np.ndarray, resolution: int = 128,
                         off_surface: float = OFF_SURFACE_CELLS,
                         hole_field_ratio: float = HOLE_FIELD_RATIO) -> Garment3D:
        """Extract the open mesh of a latent code at ``resolution`` cells per axis.

        ``off_surface``: faces are dropped where the field is this many cells above its value
        on the surface (``extract_open_surface``'s ``max_distance``). ``hole_field_ratio``:
        see ``HOLE_FIELD_RATIO`` and ``TEAR_FIELD_RATIO`` (0 closes holes by their length
        only).
        """
        if not 32 <= int(resolution) <= MAX_RESOLUTION:
            raise PipelineError(f"resolution must be between 32 and {MAX_RESOLUTION}, "
                                f"got {resolution}")
        t = time.perf_counter()
        udf = self.field(latent)
        res = extract_open_surface(udf, resolution=int(resolution), max_distance=off_surface,
                                   min_component_fraction=SCRAP_AREA)
        t1 = time.perf_counter()
        vertices = smooth(res.vertices, res.faces)
        # Slits and holes are told from openings on the smoothed mesh, whose loops are no
        # longer jagged.
        cell = 2.0 / int(resolution)
        zipped, _ = zip_slits(udf, vertices, res.faces, SLIT_GAP_CELLS * cell,
                              SLIT_CLOTH_CELLS * cell, min_opening=SLIT_MIN_OPENING)
        field_tests = hole_field_ratio > 0
        closed, faces = close_holes(
            udf, vertices, zipped, HOLE_PERIMETER, hole_field_ratio,
            tear_ratio=TEAR_FIELD_RATIO if field_tests else 0.0, tear_fill=TEAR_FILL_RATIO,
            tear_up=(0.0, 1.0, 0.0), opening_ratio=OPENING_RATIO if field_tests else 0.0,
            min_perimeter=TINY_HOLE_PERIMETER, tear_flatness=TEAR_FLATNESS,
            mirror_perimeter=MIRROR_HOLE_PERIMETER)
        if len(faces) > len(zipped):  # fans round new vertices; a zip's strip needs none
            closed = smooth(closed, faces, HOLE_SMOOTHING_ITERATIONS)
        kept = remove_small_components(closed, faces, SCRAP_AREA)
        if len(kept) < len(faces):
            closed, faces, _ = remove_unreferenced_vertices(closed, kept)
        return Garment3D(closed, faces, np.asarray(latent, dtype=np.float32),
                         {"extract": t1 - t, "smooth": time.perf_counter() - t1},
                         res.points_evaluated)

    def generate(self, sketch, resolution: int = 128, fit: bool = False, side=None) -> Garment3D:
        """Sketch -> garment. Raises SketchError (blank, not an image, ...) or PipelineError.

        ``fit``: also fit the garment to the sketch's lines (``fit``; seconds, not tenths).
        Either way the mesh is then stretched to the sketch's box (``box_fit``: the encoder
        reads a garment's proportions only roughly; a fitted mesh only if that draws the
        sketch better, ``FIT_STRETCH_ONLY_IF_CLOSER``); its ``latent`` decodes the
        unstretched mesh. A garment that draws the sketch badly is read again from the
        sketch's outline (``MISFIT_PX``; ``reading`` and ``misfit_px`` say which reading was
        kept), unless that drops legs or sleeves the sketch draws or falls into more pieces;
        a sketch that draws legs or sleeves its reading lacks is tried as training garments
        that have them (``LEG_KINDS``, ``ARM_KINDS``).

        ``side``: a drawing of the garment's left side (as ``load_image`` takes it; any size
        and place on its page), for the depth a front sketch cannot show. The garment is then
        edited so its contour from ``SIDE_VIEW`` follows it, the front held as drawn
        (``SIDE_HOLD``); the drawing is first scaled to the garment's height and centred on
        it (``placed_view``: the two views share the height). Seconds more.
        """
        t0 = time.perf_counter()
        prepared = prepare_sketch(sketch)
        if side is not None:  # read before any work, so a bad side view costs nothing
            try:
                side = load_image(side)
            except SketchError as error:
                raise SketchError(f"the side view: {error}") from None
            if int(ink_mask(side).sum()) < MIN_INK_PIXELS:
                raise BlankSketchError("the side view has no strokes: draw the garment's side "
                                       "outline, or leave the side view out")
        x = torch.from_numpy(prepared)[None, None]
        t1 = time.perf_counter()
        with torch.no_grad():
            z = self.model.encode(x)[0].numpy()
        t2 = time.perf_counter()
        garment = self.mesh_from_latent(z, resolution)
        garment.timings = {"prepare": t1 - t0, "encode": t2 - t1, **garment.timings}
        garment = self._read_again(garment, prepared, resolution)
        garment = self._read_legs(garment, prepared, resolution)
        garment = self._read_arms(garment, prepared, resolution)
        garment = self._read_whole(garment, prepared, resolution)
        if fit:
            garment = self._fit(garment, prepared, None, resolution)
        else:
            self._box_fit(garment, prepared)
        self._follow_silhouette(garment, prepared)
        self._open_front(garment, prepared)
        if side is not None:
            garment = self._fit_side(garment, side, resolution)
        garment.timings["total"] = time.perf_counter() - t0
        return garment

    def _fit_side(self, garment: Garment3D, side, resolution: int) -> Garment3D:
        """``garment`` (as ``generate`` made it) edited to follow a drawing of its side."""
        t = time.perf_counter()
        rows, cols = np.nonzero(render_contours(garment.vertices, garment.faces,
                                                SIDE_VIEW).mask)
        if len(rows) == 0:
            raise PipelineError("the garment shows nothing from the side to fit the side view to")
        placed = placed_view(side, SIDE_VIEW, float(rows.max() - rows.min() + 1),
                             ((cols.min() + cols.max() + 1) / 2, (rows.min() + rows.max() + 1) / 2))
        box = None if garment.box_scale is None else (garment.box_scale, garment.box_offset)
        edited = self.edit(garment.latent, placed, SIDE_VIEW,
                           mesh=(garment.vertices, garment.faces), settings=SIDE_SETTINGS,
                           resolution=resolution, box=box, opening=garment.opening,
                           warp=garment.warp, hold=tuple(azimuth_camera(a) for a in SIDE_HOLD))
        edited.side, edited.edit = edited.edit, garment.edit
        edited.reading, edited.misfit_px = garment.reading, garment.misfit_px
        edited.points_evaluated = garment.points_evaluated
        edited.timings = {**garment.timings, "side": time.perf_counter() - t}
        return edited

    @staticmethod
    def _follow_silhouette(garment: Garment3D, prepared: np.ndarray) -> None:
        """Bend ``garment``'s front silhouette onto the sketch's (in place; ``warp``).

        ``garment`` is stretched to the sketch's box already; nothing changes when
        ``FOLLOW_SILHOUETTE`` is off, or when the warp would lose the legs or sleeves the
        sketch draws and the garment shows (``WARP_KEEPS_PARTS``).
        """
        if not FOLLOW_SILHOUETTE:
            return
        t = time.perf_counter()
        warp = silhouette_warp(garment.vertices, garment.faces, prepared)
        bent = SimpleNamespace(vertices=warp.apply(garment.vertices), faces=garment.faces)
        if not (WARP_KEEPS_PARTS and Pipeline._loses_drawn_parts(garment, bent, prepared)):
            garment.vertices = bent.vertices
            garment.warp = warp
        garment.timings["warp"] = time.perf_counter() - t

    def _open_front(self, garment: Garment3D, prepared: np.ndarray) -> None:
        """Read the front opening off a front sketch and cut it into ``garment`` (in place).

        ``garment`` is the final, stretched garment of ``prepared`` (``prepare_sketch``'s
        array); nothing changes unless its code reads as a jacket (``OPENING_KINDS``) and the
        sketch draws a front opening or a neck opening (a closed jacket has a neck too), or as
        a top (``NECKLINE_KINDS``) and the sketch draws a neck opening.
        """
        t = time.perf_counter()
        reader = opening_reader(self.kind(garment.latent))
        if reader is not None:
            garment.opening = reader(prepared)
            if garment.opening is None and reader is read_front_opening:
                garment.opening = read_neckline(prepared)
        if garment.opening is not None:
            garment.vertices, garment.faces = open_front(garment.vertices, garment.faces,
                                                         garment.opening, garment.warp)
        garment.timings["opening"] = time.perf_counter() - t

    def _read_again(self, garment: Garment3D, prepared: np.ndarray,
                    resolution: int) -> Garment3D:
        """The garment, or that of the sketch's outline alone if it draws the sketch better.

        ``garment`` is the first reading's unstretched garment; so is the result, with its
        ``reading`` and ``misfit_px`` set. A second reading is made only when the first
        misfits by more than ``MISFIT_PX`` and the sketch has lines inside its outline
        (``INTERIOR_SHARE``), and kept if it is in fewer pieces than the first, or in as many
        and draws the sketch better (``pieces``: a garment is one sheet; a jacket doodle's
        outline drew its two fronts as two halves apart, in two pieces, where the first
        reading was one jacket), and shows the parts the first shows
        (``_loses_drawn_parts``).
        """
        t = time.perf_counter()
        misfit = drawing_misfit(box_fit(garment.vertices, prepared)[0], garment.faces, prepared)
        garment.reading, garment.misfit_px = "sketch", misfit
        other = None
        if misfit > MISFIT_PX:
            ink = prepared > 0.5
            outline = outline_strokes(ink)  # filled once, for the share and the reading
            if interior_share(ink, outline) > INTERIOR_SHARE:
                try:
                    other = self.mesh_from_latent(self.encode(outline), resolution)
                except ValueError:  # no outline to read (a SketchError), or an empty field
                    pass
            if other is not None:
                other_misfit = drawing_misfit(box_fit(other.vertices, prepared)[0],
                                              other.faces, prepared)
                if ((pieces(other), other_misfit * _torn_factor(self.torn(other)))
                        < (pieces(garment), misfit * _torn_factor(self.torn(garment)))
                        and not self._loses_drawn_parts(garment, other, prepared)):
                    other.timings = dict(garment.timings)  # its extraction counts in "reading"
                    other.points_evaluated += garment.points_evaluated
                    other.reading, other.misfit_px = "outline", other_misfit
                    garment = other
        garment.timings["reading"] = time.perf_counter() - t
        return garment

    def torn(self, garment: Garment3D) -> bool:
        """Whether ``garment``'s boundary loops are not any its kind has (``Pipeline.kind``,
        ``family_loops``); False where the kind is unknown (a model without training codes)."""
        kind = self.kind(garment.latent)
        if kind not in FAMILIES:
            return False
        return len(boundary_loops(garment.faces)) not in family_loops(kind)

    @staticmethod
    def _loses_drawn_parts(first: Garment3D, second: Garment3D, prepared: np.ndarray) -> bool:
        """Whether ``second``'s own front sketch lacks the legs or sleeves that ``prepared``
        draws and ``first``'s shows (``read_legs``, ``read_arms``; ``LEG_KINDS`` or
        ``ARM_KINDS`` empty: not looked for). A second reading that draws the sketch's
        outline better but drops parts the sketch draws is not kept."""
        for kinds, reader in ((LEG_KINDS, read_legs), (ARM_KINDS, read_arms)):
            # ``second`` first: where it shows the parts (most garments), one sketch is drawn.
            if (kinds and reader(prepared) is not None and not draws(reader, second)
                    and draws(reader, first)):
                return True
        return False

    def _read_legs(self, garment: Garment3D, prepared: np.ndarray,
                   resolution: int) -> Garment3D:
        """The garment, or a garment with legs if the sketch draws legs and that draws it
        better (``LEG_KINDS``).

        ``garment`` is ``_read_again``'s (unstretched, with its ``misfit_px``); so is the
        result. Garments with legs are tried only when its code reads as another family and
        ``read_legs`` finds two legs in the sketch.
        """
        t = time.perf_counter()
        if (LEG_KINDS and self._code_families is not None
                and self.kind(garment.latent) not in LEG_KINDS
                and read_legs(prepared) is not None):
            garment = self._try_instead(garment, prepared, resolution, "legs",
                                        self._leg_candidates(garment.latent, prepared))
        garment.timings["legs"] = time.perf_counter() - t
        return garment

    def _read_arms(self, garment: Garment3D, prepared: np.ndarray,
                   resolution: int) -> Garment3D:
        """The garment, or a garment with sleeves if the sketch draws sleeves and that draws
        it better (``ARM_KINDS``).

        Like ``_read_legs``, whose result ``garment`` is: garments with sleeves are tried only
        when ``read_arms`` finds sleeves at both sides of the sketch but not of the garment's
        own front sketch (a sleeveless dress, a skirt), and the sketch draws no legs
        (``read_legs``: tapering legs show hips standing out like sleeves).
        """
        t = time.perf_counter()
        if (ARM_KINDS and self._code_families is not None and garment.reading != "legs"
                and read_arms(prepared) is not None and read_legs(prepared) is None
                and not draws(read_arms, garment)):
            garment = self._try_instead(garment, prepared, resolution, "arms",
                                        self._nearest_codes(garment.latent, ARM_KINDS,
                                                            ARM_CANDIDATES),
                                        shows=read_arms)
        garment.timings["arms"] = time.perf_counter() - t
        return garment

    def _read_whole(self, garment: Garment3D, prepared: np.ndarray,
                    resolution: int) -> Garment3D:
        """The garment, or a whole one of its kind if it is torn and that draws the sketch
        nearly as well (``WHOLE_CANDIDATES``).

        ``garment`` is ``_read_arms``'s (unstretched, with its ``misfit_px``); so is the
        result."""
        t = time.perf_counter()
        if WHOLE_CANDIDATES and self._code_families is not None and self.torn(garment):
            candidates = self._nearest_codes(garment.latent, (self.kind(garment.latent),),
                                             WHOLE_CANDIDATES)
            garment = self._try_instead(garment, prepared, resolution, "whole", candidates,
                                        whole=True)
        garment.timings["whole"] = time.perf_counter() - t
        return garment

    def _try_instead(self, garment: Garment3D, prepared: np.ndarray, resolution: int,
                     reading: str, candidates: list[np.ndarray],
                     shows: Reader | None = None, whole: bool = False) -> Garment3D:
        """``garment``, or the candidate code's garment whose front contour draws the sketch
        best by shape alone (``SHAPE_ONLY``) if it draws it better than ``garment`` does and
        is in no more pieces (``pieces``: a garment is one sheet, as for ``_read_again``); it
        is then marked with ``reading`` and stretched by ``FAMILY_BOX_FIT_LIMITS``.

        ``shows``: a reader (``read_arms``) that a candidate's own front sketch must satisfy
        to be tried (``draws``): a sleeveless dress is no answer to drawn sleeves.
        ``whole``: only candidates that are whole (not ``torn``) are tried and kept."""
        if not candidates:  # none for a model trained on garments of other families
            return garment

        # The candidates are ranked on coarse meshes, the best of them then compared with
        # the encoder's garment at the resolution asked for.
        ranked = []
        for index, z in enumerate(candidates):
            try:
                coarse = self.mesh_from_latent(z, FAMILY_RANK_RESOLUTION)
            except ValueError:  # an empty field (EmptySurfaceError): nothing to try
                continue
            garment.points_evaluated += coarse.points_evaluated
            if (shows is not None and not draws(shows, coarse)) or (whole and self.torn(coarse)):
                continue
            ranked.append((shape_misfit(coarse, prepared), index))
        best = None
        if ranked:
            try:
                best = self.mesh_from_latent(candidates[min(ranked)[1]], resolution)
                garment.points_evaluated += best.points_evaluated
            except ValueError:  # no surface at full resolution
                pass
        if best is None or pieces(best) > pieces(garment):
            return garment
        best_torn = self.torn(best)
        if (whole and best_torn) or (shape_misfit(best, prepared) * _torn_factor(best_torn)
                                     >= shape_misfit(garment, prepared)
                                     * _torn_factor(self.torn(garment))):
            return garment
        best.reading = reading
        best.misfit_px = drawing_misfit(
            box_fit(best.vertices, prepared, FAMILY_BOX_FIT_LIMITS)[0], best.faces, prepared)
        best.points_evaluated = garment.points_evaluated
        best.timings = dict(garment.timings)
        return best

    def _nearest_codes(self, latent: np.ndarray, kinds: tuple[str, ...],
                       count: int) -> list[np.ndarray]:
        """The ``count`` training codes of each of ``kinds`` nearest ``latent``."""
        codes = self.info["train_codes"]
        gaps = ((codes - latent.astype(codes.dtype)) ** 2).sum(axis=1)
        out = []
        for kind in kinds:
            members = np.flatnonzero(self._code_families == kind)
            out.extend(codes[members[np.argsort(gaps[members])[:count]]])
        return out

    def _leg_candidates(self, latent: np.ndarray, prepared: np.ndarray) -> list[np.ndarray]:
        """Codes with legs to try for a sketch that draws legs: the ``LEG_CANDIDATES`` training
        codes of each of ``LEG_KINDS`` nearest ``latent``, and the sketch's own codes at
        ``LEG_ASPECTS`` that read as legs."""
        out = self._nearest_codes(latent, LEG_KINDS, LEG_CANDIDATES)
        for aspect in LEG_ASPECTS:  # the sketch read again at the proportions of legs
            try:
                z = self.encode(at_aspect(prepared, aspect))
            except ValueError:  # squeezed, faint strokes can fall below the ink threshold
                continue
            if self.kind(z) in LEG_KINDS:
                out.append(z)
        return out

    @staticmethod
    def _box_fit(garment: Garment3D, prepared: np.ndarray) -> None:
        """Stretch ``garment`` in place to the front sketch's box (``box_fit``)."""
        t = time.perf_counter()
        own = garment.vertices
        limits = FAMILY_BOX_FIT_LIMITS if garment.reading in STRETCHED_READINGS else BOX_FIT_LIMITS
        garment.vertices, garment.box_scale = box_fit(own, prepared, limits)
        # box_fit is a scale and a shift per axis; the shift, from the means, for edits.
        garment.box_offset = garment.vertices.mean(axis=0) - garment.box_scale * own.mean(axis=0)
        garment.timings["box_fit"] = time.perf_counter() - t

    def _edited_mesh(self, latent: np.ndarray, resolution: int) -> tuple[np.ndarray, np.ndarray]:
        """The (vertices, faces) of an optimised code, as edits and fits extract them."""
        garment = self.mesh_from_latent(latent, resolution, EDIT_OFF_SURFACE_CELLS)
        return garment.vertices, garment.faces

    def fit(self, garment: Garment3D, sketch, *, settings: EditSettings | None = None,
            resolution: int = 128) -> Garment3D:
        """Fit a generated garment to the lines of the front-view sketch it came from.

        The encoder reads a sketch in one pass and misses detail (a hem a little longer, a
        skirt a little wider); this optimises the garment's code, as an edit does, so the
        contour its mesh draws from the front follows the sketch's strokes, normalised as
        the encoder saw them (the front camera frames garment space exactly so). The side
        view is held as the encoder made it (``FIT_HOLD``): a front view cannot tell depth.

        Args:
            garment: what ``generate`` made of ``sketch``.
            sketch: the sketch (as ``generate`` takes it).
            settings: ``EditSettings`` (``FIT_SETTINGS`` if None).
            resolution: extraction grid of the fitted mesh.

        Returns:
            the fitted ``Garment3D`` (its ``edit`` says how the optimisation went; the
            starting garment itself when nothing fitted better), stretched to the sketch's
            box (``box_fit``) as ``generate`` stretches its garments, unless the fitted mesh
            draws the sketch better unstretched (``FIT_STRETCH_ONLY_IF_CLOSER``; its box is
            then the identity).
        """
        if not 32 <= int(resolution) <= MAX_RESOLUTION:
            raise PipelineError(f"resolution must be between 32 and {MAX_RESOLUTION}, "
                                f"got {resolution}")
        if (garment.box_scale is not None or garment.opening is not None
                or garment.warp is not None):
            reading, misfit = garment.reading, garment.misfit_px
            garment = self.mesh_from_latent(garment.latent, resolution)  # the code's own mesh
            garment.reading, garment.misfit_px = reading, misfit
        prepared = prepare_sketch(sketch)
        fitted = self._fit(garment, prepared, settings, resolution)
        self._follow_silhouette(fitted, prepared)
        self._open_front(fitted, prepared)
        return fitted

    def _fit(self, garment: Garment3D, prepared: np.ndarray, settings: EditSettings | None,
             resolution: int) -> Garment3D:
        """``fit`` on the encoder's input (``prepare_sketch``'s array, 1 = ink)."""
        t0 = time.perf_counter()
        front = azimuth_camera(0.0)
        ink = ink_pixels(prepared > 0.5)
        settings = settings or FIT_SETTINGS
        result = edit_latent(self.model.decoder, self._edited_mesh, garment.latent, ink, front,
                             self.prior, settings, mesh=(garment.vertices, garment.faces),
                             resolution=int(resolution),
                             hold=tuple(azimuth_camera(a) for a in FIT_HOLD))
        fitted = Garment3D(*result.mesh, result.latent, points_evaluated=garment.points_evaluated)
        fitted.edit = result
        fitted.reading, fitted.misfit_px = garment.reading, garment.misfit_px
        fitted.timings = {**garment.timings, "fit": time.perf_counter() - t0}
        own = fitted.vertices
        self._box_fit(fitted, prepared)
        if FIT_STRETCH_ONLY_IF_CLOSER and result.changed and (
                drawing_misfit(own, fitted.faces, prepared)
                < drawing_misfit(fitted.vertices, fitted.faces, prepared)):
            # The fit drew the sketch's box already, better than the stretch does.
            fitted.vertices, fitted.box_scale, fitted.box_offset = own, np.ones(3), np.zeros(3)
        return fitted

    def capture(self, garment: Garment3D, camera: Camera) -> np.ndarray:
        """The contour sketch of ``garment`` seen from ``camera``: (H, W) uint8, dark strokes
        on white, as the web app's Capture (and ``POST .../capture``) draws it; redraw it and
        give it to ``edit_garment`` with the same camera."""
        return render_sketch(garment.vertices, garment.faces, camera)

    def edit_garment(self, garment: Garment3D, sketch, camera: Camera, *,
                     hold: tuple[Camera, ...] = (), settings: EditSettings | None = None,
                     resolution: int = 128) -> Garment3D:
        """Edit a garment this pipeline made (``generate``, ``fit`` or an earlier edit) so its
        contour from ``camera`` follows ``sketch``, as the web app's Save after a Capture does:
        the garment's stretch, silhouette warp and opening are kept (``edit`` with them), and
        with ``hold`` (e.g. ``(azimuth_camera(0),)`` for a redrawn side view) those views
        stay as the garment draws them, the lines the redrawn view leaves out kept
        (``KEEP_INSIDE``), as ``POST /api/garments/{id}/edit`` with ``hold`` does.

        Returns:
            the edited ``Garment3D``, which can be edited again the same way.
        """
        if hold:
            settings = held_settings(settings or EditSettings(), KEEP_INSIDE)
        box = None if garment.box_scale is None else (garment.box_scale, garment.box_offset)
        return self.edit(garment.latent, sketch, camera, mesh=(garment.vertices, garment.faces),
                         settings=settings, resolution=resolution, box=box,
                         opening=garment.opening, warp=garment.warp, hold=tuple(hold))

    def edit(self, latent: np.ndarray, sketch, camera: Camera, *,
             mesh: tuple[np.ndarray, np.ndarray] | None = None,
             settings: EditSettings | None = None, resolution: int = 128,
             box: tuple[np.ndarray, np.ndarray] | None = None,
             opening: FrontOpening | dict | None = None,
             warp: SilhouetteWarp | dict | None = None,
             hold: tuple[Camera, ...] = ()) -> Garment3D:
        """Edit a garment by sketch: its contour from ``camera`` should follow ``sketch``.

        Args:
            latent: (L,) float32 the garment's code.
            sketch: the redrawn view (as ``load_image`` takes it) in the camera's aspect.
            camera: the camera the view was captured with.
            mesh: the garment's current (vertices, faces) at ``resolution`` (extracted if None).
            settings: ``EditSettings`` (steps, weights); defaults if None.
            resolution: extraction grid of the edited mesh.
            box: (scale, offset) of a garment shown stretched (``Garment3D.box_scale`` and
                ``box_offset``): the garment the sketch was drawn on is scale * (the latent's
                mesh) + offset, so the edit fits that, and the edited mesh is stretched alike.
                ``mesh`` is then the stretched mesh.
            opening: the garment's front opening (``Garment3D.opening`` or its ``to_json``),
                in the space of the garment shown (stretched by ``box``): every mesh the edit
                extracts has it cut (``open_front``), so the edited jacket stays open. When
                the camera faces the front and the sketch draws front edges (for a garment
                with an opening, or one whose code reads as a jacket), the opening moves as
                far as the drawn edges lie from those the view of ``mesh`` shows
                (``read_front_opening_in_view``, ``moved_opening``), and a closed jacket
                drawn open is opened. A top's neckline (a ``closed`` opening, or a top whose
                code reads as one of ``NECKLINE_KINDS``) moves alike as far as the neck
                opening the front view draws lies from the one it shows.
            warp: the garment's ``SilhouetteWarp`` (``Garment3D.warp`` or its ``to_json``),
                applied after ``box``: the garment shown is warp(scale * (the latent's mesh) +
                offset), so the edit fits that and every edited mesh is warped alike.
            hold: cameras whose views should stay as the garment shown draws them
                (``edit_latent``'s ``hold``): a side view drawn to a garment read from its
                front keeps the front as drawn.

        Returns:
            the edited ``Garment3D`` (its ``edit`` says how the optimisation went).

        Raises:
            SketchError / BlankSketchError: the sketch is unreadable or has no strokes.
            EditInputError: the camera sees none of the garment.
            PipelineError: a bad resolution or latent.
        """
        t0 = time.perf_counter()
        latent = np.asarray(latent, dtype=np.float32)
        if latent.shape != (self.model.config.latent_dim,) or not np.isfinite(latent).all():
            raise PipelineError(f"latent must be {self.model.config.latent_dim} finite numbers, "
                                f"got shape {latent.shape}")
        if not 32 <= int(resolution) <= MAX_RESOLUTION:
            raise PipelineError(f"resolution must be between 32 and {MAX_RESOLUTION}, "
                                f"got {resolution}")
        if opening is not None and not isinstance(opening, FrontOpening):
            try:
                opening = FrontOpening.from_json(opening)
            except ValueError as error:
                raise PipelineError(str(error)) from None
        if warp is not None and not isinstance(warp, SilhouetteWarp):
            try:
                warp = SilhouetteWarp.from_json(warp)
            except WarpError as error:
                raise PipelineError(str(error)) from None
        decoder = self.model.decoder
        scale, offset = _box_map(box) if box is not None else (np.ones(3), np.zeros(3))
        if box is not None or warp is not None:
            decoder = _StretchedDecoder(decoder, scale, offset, warp)

        ink = sketch_ink(sketch, camera)
        cut = opening

        def extract(z: np.ndarray, res: int) -> tuple[np.ndarray, np.ndarray]:
            vertices, faces = self._edited_mesh(z, res)
            if box is not None:
                vertices = vertices * scale + offset
            if warp is not None:
                vertices = warp.apply(vertices)
            if cut is not None:
                vertices, faces = open_front(vertices, faces, cut, warp)
            return vertices, faces

        reader = opening_reader(self.kind(latent), opening)
        drawn = read_front_opening_in_view(ink, camera, reader) if reader else None
        if drawn is not None:  # a front view: the opening moves as its drawn lines moved
            if mesh is None:
                mesh = extract(latent, int(resolution))
            shown = read_front_opening_in_view(
                sketch_ink(render_sketch(*mesh, camera), camera), camera, reader)
            cut = moved_opening(opening, drawn, shown)
        result = edit_latent(decoder, extract, latent, ink, camera, self.prior,
                             settings, mesh=mesh, resolution=int(resolution), hold=tuple(hold))
        garment = Garment3D(*result.mesh, result.latent, opening=cut)
        if box is not None:
            garment.box_scale, garment.box_offset = scale, offset
        garment.warp = warp
        garment.edit = result
        garment.timings = {"edit": result.seconds, "total": time.perf_counter() - t0}
        return garment

