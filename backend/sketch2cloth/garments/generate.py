"""From a family and a seed to a finished garment sheet.

Pattern (2D panels around the body) -> panel meshes -> depth from the Poisson profile, folds and
wrinkles -> front panels at +z, back panels at -z -> stitched along the seams by shared vertices
-> sag and droop -> seam creases relaxed -> normalised into the garment space of conventions.md.

Front surfaces are graphs z = d(x, y) > 0 and back surfaces z = -d(x, y) < 0 over non-overlapping
panel regions, so the sheet cannot intersect itself; what is open in the pattern is open in the
sheet, so the boundary loops are right by construction.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.ndimage import maximum_filter1d
from scipy.spatial import cKDTree

from sketch2cloth.garments.body import Body, sample_body
from sketch2cloth.garments.cloth import (
    depth_factor,
    flute,
    sample_detail,
    taubin_smooth,
    warp,
)
from sketch2cloth.garments.families import (
    FAMILIES,
    SKIRT_FLUTES,
    Pattern,
    build_pattern,
    sample_params,
    smoothstep,
)
from sketch2cloth.garments.outline import is_simple, sample_outline, signed_area
from sketch2cloth.garments.panels import (
    PanelError,
    folded_edges,
    panel_depth,
    triangulate_panel,
    wrap_panel,
)
from sketch2cloth.garments.versions import GENERATOR_VERSION, GENERATOR_VERSIONS
from sketch2cloth.geometry.normalize import normalize

#: Faces the sheet is meshed with, before the few percent that stitching shares.
TARGET_FACES = 14_000


class GarmentError(ValueError):
    """No valid garment could be made for these parameters."""


@dataclass
class Garment:
    """A procedural garment in the normalised garment space.

    Attributes:
        vertices: (V, 3) float64, inside [-0.8, 0.8]^3.
        faces: (F, 3) int64, consistently oriented (outward-ish normals on the front).
        family: family name.
        params: the design parameters.
        seed: the seed it was made from.
        expected_loops: boundary loops this garment must have.
        body: the body proxy's measurements (cm).
        center_cm, scale: the frame ``normalize`` put it in: ``vertices / scale + center_cm``
            is the garment in centimetres, around the body proxy (None where not known).
    """

    vertices: np.ndarray
    faces: np.ndarray
    family: str
    params: dict
    seed: int
    expected_loops: int
    body: dict = field(default_factory=dict)
    center_cm: np.ndarray | None = None
    scale: float | None = None

    def metadata(self) -> dict:
        """JSON-serialisable description (family, parameters, seed, topology)."""
        return {
            "family": self.family,
            "seed": int(self.seed),
            "params": {k: (round(v, 5) if isinstance(v, float) else v)
                       for k, v in self.params.items()},
            "expected_boundary_loops": int(self.expected_loops),
            "body_cm": self.body,
            "vertices": int(len(self.vertices)),
            "faces": int(len(self.faces)),
        }

    def save(self, directory: str | Path, stem: str = "mesh") -> tuple[Path, Path]:
        """Write ``stem.obj`` and ``stem.json`` into ``directory``; returns both paths."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        obj = directory / f"{stem}.obj"
        meta = directory / f"{stem}.json"
        write_obj(obj, self.vertices, self.faces)
        meta.write_text(json.dumps(self.metadata(), indent=2))
        return obj, meta


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """Plain OBJ: ``v x y z`` lines (6 decimals) then 1-based ``f a b c`` lines.

    The text is the one ``np.savetxt`` writes with these formats, byte for byte (data sets
    built before keep their meshes), formatted in one ``%`` per block instead of one per
    line: about 5x faster, 7% of a data set garment's build."""
    v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    tri = np.asarray(faces, dtype=np.int64).reshape(-1, 3) + 1
    with open(path, "w") as f:
        f.write("# Sketch2Cloth procedural garment\n")
        f.write(("v %.6f %.6f %.6f\n" * len(v)) % tuple(v.ravel().tolist()))
        f.write(("f %d %d %d\n" * len(tri)) % tuple(tri.ravel().tolist()))


def _spacing(pattern: Pattern) -> float:
    area = sum(abs(signed_area(sample_outline(p.segments, 2.0).points)) for p in pattern.panels)
    # 3D area exceeds the flat panels' by roughly a third (the wrap around the body).
    return float(np.sqrt(2.0 * area * 1.3 / (np.sqrt(3.0) / 2.0 * TARGET_FACES)))


def _valid(pattern: Pattern) -> bool:
    return all(is_simple(sample_outline(p.segments, 2.5).points) for p in pattern.panels)


#: Cloth and air between a garment's torso and the body it is made around (cm; generator
#: version 4, ``hold_body``).
BODY_CLEARANCE_CM = 1.0
_CLEARANCE_ROW_CM = 1.5  # height of the rows whose deepest point is compared with the body's
_CLEARANCE_SMOOTH_ROWS = 2  # rows either side a row's depth factor is spread over
_CLEARANCE_MIDDLE = 0.45  # a row is read where it has cloth this share of the body's half-width
#                           from the centre line (a neckline's or waistband's edge rows do not)
_CLEARANCE_MAX_FACTOR = 1.6  # version 3's flattest torso needed about 1.35

#: A top's front depth at the neck's height over what its pattern gives there (generator
#: version 5, ``slope_front``), drawn uniformly per garment: the chest stands out at the bust,
#: and above it the front slopes back to the collarbones while the back hangs straight from
#: the shoulder blades, so a worn top's cross-section over the shoulders lies behind its
#: middle (the real t-shirts of ``../shared/data/real-dev`` lie 0.2-0.3 of their depth behind
#: it in the top eighth of their height; version 4's are centred).
FRONT_SLOPE = (0.25, 0.6)
_SLEEVE_FADE_CM = 4.0  # a torso's depth factor fades out over this much of a sleeve

#: How far a top's shoulders and neck lie behind its chest, at the neck's height, over the
#: body's chest depth (generator version 6, ``shift_shoulders_back``), drawn uniformly per
#: garment: a standing body's neck and shoulders sit behind the middle of its chest, and a
#: worn top hangs from them, so its whole cross-section over the shoulders, back and front,
#: lies further back than version 5's (which only thinned the front): the real t-shirts of
#: ``../shared/data/real-dev`` still lie 0.1-0.2 of their depth behind version 5's in the top
#: eighth of their height (``benchmarks/depth_oracle.py``'s band middles). 0.16 of a chest
#: depth is about 3.8 cm.
SHOULDERS_BACK = (0.04, 0.16)
#: A top's parameters added by later generator versions: (name, the version, its range).
_ADDED_TOP_PARAMS = (("front_slope", 5, FRONT_SLOPE), ("shoulders_back", 6, SHOULDERS_BACK))


#: How deep a flared skirt's and a dress's flutes are in generator version 7 (``flute``'s
#: ``cone``), by skirt style and for the dress family, against version 6's
#: (``families.SKIRT_FLUTES``, the dress's ``flute_amplitude``): the same draw, mapped from
#: the one range onto the other, so the rest of the garment stays version 6's.
CONE_FLUTES = {"pencil": (0.0, 0.02), "a-line": (0.05, 0.15), "circle": (0.16, 0.32),
               "dress": (0.0, 0.2)}


def cone_flute_amplitude(family: str, params: dict) -> float:
    """A skirt's or dress's version-6 ``flute_amplitude`` mapped onto its ``CONE_FLUTES``
    range (version 7); any other garment's is returned as it is."""
    if family == "dress":
        old, new = FAMILIES["dress"].ranges["flute_amplitude"], CONE_FLUTES["dress"]
    elif family == "skirt":
        old, new = SKIRT_FLUTES[params["style"]][0], CONE_FLUTES[params["style"]]
    else:
        return params.get("flute_amplitude", 0.0)
    u = (params["flute_amplitude"] - old[0]) / (old[1] - old[0])
    return float(new[0] + u * (new[1] - new[0]))


def hold_body(xy: np.ndarray, depth: np.ndarray, body: Body, sleeve_start_x: float
              ) -> np.ndarray:
    """A panel's depth made to hold the body's torso: in every row (``_CLEARANCE_ROW_CM``
    high) whose cloth near the centre line (within ``_CLEARANCE_MIDDLE`` of the body's
    half-width) is less deep than the body's half-depth there plus ``BODY_CLEARANCE_CM``, the
    whole row's depth is scaled up to that (the cross-section keeps its shape; the seams, at
    depth 0, stay put). Rows without cloth there (a neckline's, a waistband's edge, the
    shoulders beside the neck) are not read. Factors (at most ``_CLEARANCE_MAX_FACTOR``) are
    spread over neighbouring rows so the cloth does not step, and fade out past
    ``sleeve_start_x`` (sleeves hang from the arms, not the torso). A pattern draws its
    cross-section's aspect (``torso_aspect``...) apart from the body's depth; before version 4
    about half the t-shirts' chests ran inside their body (``benchmarks/body_clearance.py``).

    Args:
        xy: (V, 2) panel positions (cm); depth: (V,) their depth (>= 0).
    Returns:
        (V,) the new depth (never less than ``depth``).
    """
    need = body.torso_half_depth(xy[:, 1])
    need = np.where(need > 0, need + BODY_CLEARANCE_CM, 0.0)
    middle = ((np.abs(xy[:, 0]) < np.minimum(sleeve_start_x, _CLEARANCE_MIDDLE
                                              * body.torso_half_width(xy[:, 1])))
              & (need > 0))
    if not middle.any():
        return depth
    low = xy[:, 1].min()
    row = ((xy[:, 1] - low) // _CLEARANCE_ROW_CM).astype(int)
    rows = row.max() + 1
    deepest = np.zeros(rows)
    needed = np.zeros(rows)
    np.maximum.at(deepest, row[middle], depth[middle])
    np.maximum.at(needed, row[middle], need[middle])
    factor = np.where(deepest > 0, needed / np.maximum(deepest, 1e-6), 1.0).clip(
        1.0, _CLEARANCE_MAX_FACTOR)
    spread = maximum_filter1d(factor, 2 * _CLEARANCE_SMOOTH_ROWS + 1, mode="nearest")
    # a max over neighbours never lowers a row's own factor; a mean of that smooths the steps
    kernel = np.ones(2 * _CLEARANCE_SMOOTH_ROWS + 1) / (2 * _CLEARANCE_SMOOTH_ROWS + 1)
    padded = np.pad(spread, _CLEARANCE_SMOOTH_ROWS, mode="edge")
    smooth = np.maximum(np.convolve(padded, kernel, mode="valid"), factor)
    centres = low + (np.arange(rows) + 0.5) * _CLEARANCE_ROW_CM
    return depth * _off_the_sleeves(np.interp(xy[:, 1], centres, smooth), xy, sleeve_start_x)


def _off_the_sleeves(factor: np.ndarray, xy: np.ndarray, sleeve_start_x: float) -> np.ndarray:
    """A torso's depth ``factor`` faded out to 1 over ``_SLEEVE_FADE_CM`` of a sleeve past
    ``sleeve_start_x`` (np.inf: no sleeves, the factor as it is): sleeves hang from the arms,
    not the torso."""
    if not np.isfinite(sleeve_start_x):
        return factor
    fade = np.clip((sleeve_start_x + _SLEEVE_FADE_CM - np.abs(xy[:, 0])) / _SLEEVE_FADE_CM,
                   0.0, 1.0)
    return 1.0 + (factor - 1.0) * fade


def slope_front(xy: np.ndarray, depth: np.ndarray, body: Body, sleeve_start_x: float,
                slope: float) -> np.ndarray:
    """A top's front panel depth, sloping back above the bust: scaled by 1 at the armpit's
    height and below, ``slope`` at the neck's and above, along a smoothstep between; sleeves
    keep their depth past ``sleeve_start_x`` (``_off_the_sleeves``). The back panel is left
    as it is.

    Args:
        xy: (V, 2) panel positions (cm); depth: (V,) their depth (>= 0).
    Returns:
        (V,) the new depth (never more than ``depth``).
    """
    factor = 1.0 - (1.0 - slope) * smoothstep(body.armpit_y, body.neck_y, xy[:, 1])
    return depth * _off_the_sleeves(factor, xy, sleeve_start_x)


def shift_shoulders_back(v: np.ndarray, body: Body, back: float) -> np.ndarray:
    """A top's vertices (V, 3, cm) with everything above the armpit moved back: by 0 at the
    armpit's height and below, ``back`` times the body's chest depth at the neck's and
    above, along a smoothstep between. A shear along the depth axis: sleeves move with the
    shoulders they hang from, nothing tears, and the front view is unchanged."""
    out = np.array(v, dtype=np.float64)
    out[:, 2] -= (back * 2.0 * body.chest_half_depth
                  * smoothstep(body.armpit_y, body.neck_y, out[:, 1]))
    return out


def _assemble(pattern: Pattern, spacing: float, rng: np.random.Generator, params: dict,
              body: Body | None = None, front_slope: float | None = None):
    """The stitched sheet (V, 3) vertices and faces of a pattern; ``body``: the body proxy
    its torso is made to hold (``hold_body``), None for none (generator version 3);
    ``front_slope``: how far a top's front slopes back above the bust (``slope_front``), None
    for not at all (version 4 and before, and garments that are not tops)."""
    detail = sample_detail(rng, params["fold_amplitude"], params["wrinkle_amplitude"],
                           params["sag_cm"], pattern.loose_width)
    verts3, faces_all, stitched_all = [], [], []
    offset = 0
    for panel in pattern.panels:
        mesh = triangulate_panel(sample_outline(panel.segments, spacing), spacing)
        d0 = panel_depth(mesh)
        shift, d_wrapped = wrap_panel(mesh, d0)
        # The lifted panel must not fold over: back off the re-spacing until no pair of
        # neighbouring faces turns against each other, and give up on the pattern if even
        # the plain lift does.
        for lam in (1.0, 0.8, 0.6, 0.4, 0.2, 0.0):
            xy = mesh.vertices + lam * shift
            d = d0 + lam * (d_wrapped - d0)
            d = d * panel.aspect(xy) * depth_factor(xy, detail, pattern.hang_top_y,
                                                     pattern.hang_length)
            if body is not None:
                d = hold_body(xy, d, body, pattern.sleeve_start_x)
                if front_slope is not None and panel.side > 0:
                    d = slope_front(xy, d, body, pattern.sleeve_start_x, front_slope)
            moved = warp(xy, detail, pattern.hang_top_y, pattern.hang_length,
                         pattern.sleeve_start_x, pattern.arm_dir)
            lifted = np.column_stack([moved, panel.side * d])
            if folded_edges(lifted, mesh.faces) == 0:
                break
        else:
            raise PanelError("the cloth detail folds the panel over itself")
        verts3.append(lifted)
        f = mesh.faces if panel.side > 0 else mesh.faces[:, [0, 2, 1]]
        faces_all.append(f + offset)
        stitched_all.append(mesh.stitched)
        offset += len(xy)
    v = np.concatenate(verts3)
    faces = np.concatenate(faces_all)
    stitched = np.concatenate(stitched_all)
    v, faces = _stitch(v, faces, stitched, spacing)
    return flute(v, pattern.flute_amplitude, pattern.flute_count, pattern.flute_top_y,
                 pattern.flute_length, rng, cone=pattern.flute_cone), faces


def _stitch(v: np.ndarray, faces: np.ndarray, stitched: np.ndarray, spacing: float):
    """Merge the seam vertices that panels share (same position) into one vertex each."""
    idx = np.flatnonzero(stitched)
    tree = cKDTree(v[idx])
    pairs = tree.query_pairs(1e-3 * spacing, output_type="ndarray")
    remap = np.arange(len(v))
    # Union by always pointing to the smallest index in a group (groups are pairs here).
    for a, b in np.sort(idx[pairs], axis=1):
        remap[b] = remap[a]
    unmatched = stitched.copy()
    unmatched[idx[pairs.ravel()]] = False
    if unmatched.any():
        raise PanelError(f"{int(unmatched.sum())} seam vertices have no partner panel")
    faces = remap[faces]
    used, inverse = np.unique(faces, return_inverse=True)
    return v[used], inverse.reshape(faces.shape).astype(np.int64)


def _boundary_vertices(faces: np.ndarray, n: int) -> np.ndarray:
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    keys, counts = np.unique(e[:, 0] * n + e[:, 1], return_counts=True)
    single = keys[counts == 1]
    mask = np.zeros(n, dtype=bool)
    mask[single // n] = True
    mask[single % n] = True
    return mask


def generate_garment(family: str, seed: int, params: dict | None = None,
                     body: Body | None = None, version: int = GENERATOR_VERSION) -> Garment:
    """Make one garment of ``family``; the same (family, seed) always gives the same mesh.

    Args:
        family: one of :data:`~sketch2cloth.garments.families.FAMILIES`.
        seed: any non-negative integer.
        params: design parameters to use instead of sampled ones (missing keys are sampled).
        body: body proxy to use instead of a sampled one.
        version: the generator version (``GENERATOR_VERSIONS``) whose garment to make; the
            same (family, seed, version) always gives the same mesh.
    Raises:
        GarmentError: for an unknown family or version, or parameters that give no valid
            pattern.
    """
    if isinstance(version, bool) or version not in GENERATOR_VERSIONS:
        raise GarmentError(f"unknown generator version {version!r}; this sketch2cloth makes "
                           f"versions {', '.join(map(str, GENERATOR_VERSIONS))}")
    if family not in FAMILIES:
        raise GarmentError(f"unknown garment family {family!r}; known: {sorted(FAMILIES)}")
    stream = [int(seed), sorted(FAMILIES).index(family)]
    rng = np.random.default_rng(stream)
    body = body or sample_body(rng)
    # The tops' parameters that later versions added, each drawn from a stream of its own
    # (the version that added it), so a version 4 garment's other parameters, body and cloth
    # detail are the same in versions 5 and 6, and version 5's slope in version 6.
    added = {name: float(np.random.default_rng([*stream, since]).uniform(*bounds))
             for name, since, bounds in _ADDED_TOP_PARAMS
             if version >= since and FAMILIES[family].kind == "top"}
    last_error = "no valid pattern"
    for _attempt in range(25):
        p = {**sample_params(family, rng), **added}
        if version >= 7 and "flute_amplitude" in p:
            p["flute_amplitude"] = cone_flute_amplitude(family, p)
        if params:
            p.update(params)
        pattern = build_pattern(family, p, body)
        if version >= 7:
            pattern = replace(pattern, flute_cone=True)
        if not _valid(pattern):
            last_error = "the pattern's outline crosses itself"
            continue
        spacing = _spacing(pattern)
        try:
            v, f = _assemble(pattern, spacing, rng, p, body if version >= 4 else None,
                             p["front_slope"] if "front_slope" in added else None)
        except PanelError as exc:  # draw the other parameters and the cloth detail again
            last_error = str(exc)
            continue
        if "shoulders_back" in added:
            v = shift_shoulders_back(v, body, p["shoulders_back"])
        v = taubin_smooth(v, f, _boundary_vertices(f, len(v)))
        v, center, scale = normalize(v)
        return Garment(v, f, family, p, int(seed), FAMILIES[family].loops(p), body.to_json(),
                       center, float(scale))
    raise GarmentError(f"could not make a {family} for seed {seed}: {last_error}")
