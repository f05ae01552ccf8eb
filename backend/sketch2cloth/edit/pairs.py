"""Edit pairs: the test set that says whether editing works.

A pair is two procedural garments of one family that differ in one design parameter only (the
same seed, body and every other parameter): garment A, and garment B with a longer sleeve, a
longer skirt or a wider hem. The edit starts from the model's garment for A's front sketch,
replaces one view of it by the same view of B, and is judged by

- the 2D chamfer between that edited sketch and the new mesh's contour from the same camera
  (it should fall by at least half),
- the 3D chamfer to B (it should fall),
- how much views that were not edited change, against the edited view,
- whether the boundary loops and components stay as they were.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sketch2cloth.edit.contour import image_chamfer
from sketch2cloth.edit.optimize import topology_of
from sketch2cloth.evaluation.metrics import chamfer
from sketch2cloth.garments.generate import Garment, generate_garment
from sketch2cloth.render.camera import Camera, azimuth_camera
from sketch2cloth.render.contours import render_sketch

EDIT_KINDS: dict[str, tuple[tuple[str, str, float], ...]] = {
    # kind: (family, parameter, change); a change > 1 multiplies, else it adds (cm).
    "longer sleeve": (("tshirt", "sleeve_length_cm", 12.0), ("dress", "sleeve_length_cm", 14.0)),
    "longer skirt": (("skirt", "length_cm", 18.0), ("dress", "hem_drop_cm", 18.0)),
    "wider hem": (("skirt", "hem_flare", 1.35), ("dress", "hem_flare", 1.35)),
}
"""The edits of the test set, each on two families."""

ADDITIVE = {"sleeve_length_cm", "length_cm", "hem_drop_cm"}


@dataclass(frozen=True)
class EditPair:
    """Garment A, garment B (A with one parameter changed) and the camera of the edited view."""

    kind: str
    a: Garment
    b: Garment
    camera: Camera
    parameter: str

    @property
    def family(self) -> str:
        return self.a.family


def _changed(params: dict, parameter: str, change: float) -> dict:
    value = params[parameter]
    new = value + change if parameter in ADDITIVE else value * change
    return {**params, parameter: float(new)}


def make_edit_pairs(per_kind: int = 4, seed: int = 50_000) -> list[EditPair]:
    """``per_kind`` pairs of each edit kind, alternating its families and a few cameras.

    Seeds start at ``seed``, far from the training garments' (a data set's garment i uses
    seed i). The edited views alternate between the front view (orthographic, as Capture of
    the initial viewer) and a perspective view from 30 degrees to the right.
    """
    pairs: list[EditPair] = []
    cameras = (azimuth_camera(0.0), azimuth_camera(30.0, projection="perspective",
                                                   fov_deg=45.0))
    for kind, options in EDIT_KINDS.items():
        for i in range(per_kind):
            family, parameter, change = options[i % len(options)]
            s = seed + 97 * len(pairs)
            extra = {"sleeves": True} if family == "dress" and "sleeve" in parameter else {}
            a = generate_garment(family, s, params=extra or None)
            params = {**a.params}
            if parameter not in params:  # e.g. a sleeveless dress drew no sleeve length
                continue
            b = generate_garment(family, s, params=_changed(params, parameter, change))
            pairs.append(EditPair(kind, a, b, cameras[i % 2], parameter))
    return pairs


def evaluate_edit(pipeline, pair: EditPair, settings=None) -> dict:
    """Run one edit of ``pair`` with ``pipeline`` and measure it (see the module docstring).

    Returns:
        a JSON-able dict: kind, family, 2D chamfer before/after (pixels), 3D chamfer to B
        before/after (x1e-3), the change of the edited view and of the side view (pixels),
        topology before/after, the edit's timings, and a baseline: the garment generated
        anew from the edited view alone (``regenerate_*``).
    """
    front = azimuth_camera(0.0)
    start = pipeline.generate(render_sketch(pair.a.vertices, pair.a.faces, front))
    target = render_sketch(pair.b.vertices, pair.b.faces, pair.camera)
    edited = pipeline.edit(start.latent, target, pair.camera,
                           mesh=(start.vertices, start.faces), settings=settings)
    side = azimuth_camera(float(np.degrees(np.arctan2(pair.camera.position[0],
                                                      pair.camera.position[2]))) + 90.0)

    def view(g, cam):
        return render_sketch(g.vertices, g.faces, cam)

    before_2d = image_chamfer(target, view(start, pair.camera))
    after_2d = image_chamfer(target, view(edited, pair.camera))
    truth = (pair.b.vertices, pair.b.faces)
    # Baseline: forget the garment and generate anew from the edited view alone.
    fresh = pipeline.generate(target)
    return {
        "kind": pair.kind, "family": pair.family, "parameter": pair.parameter,
        "camera": pair.camera.projection,
        "chamfer_2d_before": before_2d, "chamfer_2d_after": after_2d,
        "chamfer_3d_before": 1e3 * chamfer((start.vertices, start.faces), truth),
        "chamfer_3d_after": 1e3 * chamfer((edited.vertices, edited.faces), truth),
        "change_edited_view": image_chamfer(view(start, pair.camera), view(edited, pair.camera)),
        "change_side_view": image_chamfer(view(start, side), view(edited, side)),
        "expected_loops": pair.b.expected_loops,
        "topology_before": topology_of(start.faces),
        "topology_after": topology_of(edited.faces),
        "regenerate_chamfer_2d": image_chamfer(target, view(fresh, pair.camera)),
        "regenerate_chamfer_3d": 1e3 * chamfer((fresh.vertices, fresh.faces), truth),
        "regenerate_topology": topology_of(fresh.faces),
        "edit": edited.edit.to_json(), "timings": edited.timings,
    }
