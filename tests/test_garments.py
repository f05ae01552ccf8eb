"""The procedural garment library: topology, geometry and determinism of every family."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from sketch2cloth.garments.families import FAMILIES, family_loops, sample_params
from sketch2cloth.garments.generate import GarmentError, generate_garment
from sketch2cloth.garments.versions import GENERATOR_VERSION
from sketch2cloth.geometry.topology import mesh_stats, self_intersections

# What a real garment of each family has (conventions.md): neck + 2 cuffs + hem for tops, waist +
# 2 ankles for trousers, waist + hem for skirts; an open jacket's front joins neck and hem.
EXPECTED_LOOPS = {"tshirt": 4, "longsleeve": 4, "tank": 4, "dress": 4, "skirt": 2,
                  "trousers": 3, "shorts": 3}
SEEDS = (0, 1, 2)


@pytest.fixture(scope="module", params=sorted(FAMILIES))
def garments(request):
    return [generate_garment(request.param, s) for s in SEEDS]


def test_there_are_at_least_eight_families():
    assert len(FAMILIES) >= 8
    assert {"tshirt", "longsleeve", "tank", "jacket", "dress", "skirt", "trousers",
            "shorts"} <= set(FAMILIES)


def test_one_manifold_sheet_with_the_family_s_openings(garments):
    for g in garments:
        st = mesh_stats(g.vertices, g.faces)
        expected = EXPECTED_LOOPS.get(g.family, 3 if g.params.get("open_front") else 4)
        assert g.expected_loops == expected
        assert st.boundary_loops == expected, (g.family, g.seed)
        assert st.components == 1
        assert st.non_manifold_edges == 0
        assert st.non_manifold_vertices == 0
        assert st.oriented
        assert 5_000 <= st.faces <= 30_000


def test_a_family_s_loop_counts_are_those_its_garments_have(garments):
    """``family_loops``: what the pipeline takes for a torn garment of a kind is a count no
    garment of that family has."""
    assert {g.expected_loops for g in garments} <= family_loops(garments[0].family)
    assert family_loops("jacket") == {3, 4} and family_loops("skirt") == {2}
    with pytest.raises(KeyError):
        family_loops("cape")


def test_no_self_intersections(garments):
    for g in garments:
        assert self_intersections(g.vertices, g.faces) == 0, (g.family, g.seed)


def test_in_garment_space(garments):
    for g in garments:
        v = g.vertices
        assert np.isfinite(v).all()
        assert np.abs(v).max() == pytest.approx(0.8, abs=1e-9)
        centre = 0.5 * (v.min(0) + v.max(0))
        assert np.abs(centre).max() < 1e-9


def test_front_faces_plus_z_and_up_is_plus_y(garments):
    for g in garments:
        m = trimesh.Trimesh(g.vertices, g.faces, process=False)
        # The sheet is oriented outward: the face normals of the front half point to +z, all
        # but the sides of deep flutes (a real circle skirt's front: 87%; a flipped sheet's
        # would be the other way round).
        assert m.is_winding_consistent
        front = m.triangles_center[:, 2] > 0.05
        assert (m.face_normals[front, 2] > 0).mean() > 0.8
        # Tops have their neck at the top, trousers their waist: the widest point is not at
        # the very bottom for trousers, and tops are taller at the centre top than the hem.
        if g.family in ("trousers", "shorts", "skirt"):
            top = g.vertices[g.vertices[:, 1] > g.vertices[:, 1].max() - 0.05]
            assert np.ptp(top[:, 0]) > 0.3  # the waist opening spans the garment


def test_deterministic_and_seed_dependent():
    for family in FAMILIES:
        a = generate_garment(family, 7)
        b = generate_garment(family, 7)
        c = generate_garment(family, 8)
        assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)
        assert a.params == b.params
        assert a.params != c.params


def test_every_family_has_six_continuous_parameters_and_a_pose():
    rng = np.random.default_rng(0)
    for name, fam in FAMILIES.items():
        p = sample_params(name, rng)
        continuous = [k for k, v in p.items() if isinstance(v, float)]
        assert len(continuous) >= 6, name
        if fam.kind == "top":
            lo, hi = fam.ranges["arm_angle_deg"]
            assert lo == 0.0 and hi == 50.0
        if fam.kind == "trousers":
            assert "leg_stance_deg" in p


def test_arm_angle_moves_the_sleeves_down():
    length = {"hem_drop_cm": 12.0}  # a top, not a tunic
    t_pose = generate_garment("longsleeve", 3, params={"arm_angle_deg": 0.0, **length})
    a_pose = generate_garment("longsleeve", 3, params={"arm_angle_deg": 50.0, **length})
    # In garment units a T-pose is wide and flat, an A-pose narrower and taller.
    t_ext = np.ptp(t_pose.vertices, axis=0)
    a_ext = np.ptp(a_pose.vertices, axis=0)
    assert t_ext[1] / t_ext[0] < 0.5 < a_ext[1] / a_ext[0]


def test_skirt_styles_flare_differently():
    pencil = generate_garment("skirt", 1, params={"style": "pencil", "hem_flare": 0.95})
    circle = generate_garment("skirt", 1, params={"style": "circle", "hem_flare": 2.3})

    def hem_to_waist(g):
        v = g.vertices
        y0, y1 = v[:, 1].min(), v[:, 1].max()
        hem = v[v[:, 1] < y0 + 0.1 * (y1 - y0)]
        waist = v[v[:, 1] > y1 - 0.1 * (y1 - y0)]
        return np.ptp(hem[:, 0]) / np.ptp(waist[:, 0])

    assert hem_to_waist(circle) > 1.8 * hem_to_waist(pencil)


def _band_aspect(g, lo, hi):
    """Depth / width of the garment's cross-section between heights lo..hi (0 hem, 1 top)."""
    v = g.vertices
    y0, y1 = v[:, 1].min(), v[:, 1].max()
    band = v[(v[:, 1] >= y0 + lo * (y1 - y0)) & (v[:, 1] <= y0 + hi * (y1 - y0))]
    return np.ptp(band[:, 2]) / np.ptp(band[:, 0])


def test_flared_skirts_hang_in_flutes_that_draw_fold_lines():
    plain = generate_garment("skirt", 4, params={"style": "circle", "flute_amplitude": 0.0})
    # the middle of a circle skirt's flute depths (generate.CONE_FLUTES)
    fluted = generate_garment("skirt", 4, params={"style": "circle", "flute_amplitude": 0.24})
    for g in (plain, fluted):
        st = mesh_stats(g.vertices, g.faces)
        assert (st.boundary_loops, st.components, st.non_manifold_edges) == (2, 1, 0)
        assert self_intersections(g.vertices, g.faces) == 0

    def hem_wobble(g):
        # Distance from the axis round the hem, against its smooth (ellipse) trend.
        v = g.vertices
        hem = v[v[:, 1] < v[:, 1].min() + 0.04]
        theta = np.arctan2(hem[:, 2], hem[:, 0])
        r = np.hypot(hem[:, 0], hem[:, 2])
        basis = np.column_stack([np.ones_like(theta), np.cos(2 * theta), np.sin(2 * theta)])
        trend = basis @ np.linalg.lstsq(basis, r, rcond=None)[0]
        return np.std(r / trend)

    assert hem_wobble(fluted) > 2.0 * hem_wobble(plain)
    # The flutes turn away from the viewer: a front view shows fold lines inside the outline.
    from sketch2cloth.render.camera import azimuth_camera
    from sketch2cloth.render.contours import render_contours

    folds = [render_contours(g.vertices, g.faces, azimuth_camera(0)).interior.sum()
             for g in (plain, fluted)]
    assert folds[1] > folds[0] + 100


def test_flare_bulge_shapes_the_side_from_line_to_bell():
    fixed = {"style": "circle", "hem_flare": 2.2, "length_cm": 70.0, "waist_offset_cm": 0.0,
             "flute_amplitude": 0.0}
    line = generate_garment("skirt", 2, params={**fixed, "flare_bulge": -0.05})
    bell = generate_garment("skirt", 2, params={**fixed, "flare_bulge": 0.2})

    def width_at(g, t):
        v = g.vertices
        y0, y1 = v[:, 1].min(), v[:, 1].max()
        y = y1 - t * (y1 - y0)
        return np.ptp(v[np.abs(v[:, 1] - y) < 0.02, 0]) / np.ptp(v[:, 0])

    # Same waist and hem; the bell is wider high up the skirt.
    assert width_at(bell, 0.3) > width_at(line, 0.3) + 0.03


def test_a_t_shirt_hem_can_hang_rounder_than_its_chest():
    flat = generate_garment("tshirt", 6, params={"hem_round": 0.0, "torso_aspect": 0.6})
    round_ = generate_garment("tshirt", 6, params={"hem_round": 0.25, "torso_aspect": 0.6})
    assert _band_aspect(round_, 0.0, 0.1) > _band_aspect(flat, 0.0, 0.1) + 0.08
    # The shoulders and sleeves keep their depth.
    assert abs(_band_aspect(round_, 0.85, 0.95) - _band_aspect(flat, 0.85, 0.95)) < 0.03


def _sleeve_end_aspect(g) -> float:
    """Depth over height of the outer tenth of a T-posed top's right sleeve."""
    v = g.vertices
    end = v[v[:, 0] > v[:, 0].max() - 0.1 * np.ptp(v[:, 0])]
    return float(np.ptp(end[:, 2]) / np.ptp(end[:, 1]))


def test_a_loose_sleeve_can_hang_flat_while_a_jacket_s_stays_a_tube():
    pose = {"arm_angle_deg": 0.0}
    tube = generate_garment("tshirt", 4, params={**pose, "sleeve_aspect": 0.95})
    flat = generate_garment("tshirt", 4, params={**pose, "sleeve_aspect": 0.45})
    assert _sleeve_end_aspect(flat) < 0.6 * _sleeve_end_aspect(tube)
    lo, hi = FAMILIES["tshirt"].ranges["sleeve_aspect"]
    assert lo <= 0.5 and hi >= 0.9  # t-shirts draw both
    assert FAMILIES["jacket"].ranges["sleeve_aspect"][0] >= 0.7


def test_tops_cover_tunics_long_sleeved_dresses_and_deep_necklines():
    # A long-sleeve top can reach below the hips, and a dress's sleeves down to the wrist.
    tunic = generate_garment("longsleeve", 2, params={"hem_drop_cm": 38.0, "arm_angle_deg": 10.0})
    short = generate_garment("longsleeve", 2, params={"hem_drop_cm": 0.0, "arm_angle_deg": 10.0})
    assert np.ptp(tunic.vertices[:, 1]) > 1.3 * np.ptp(short.vertices[:, 1])
    assert mesh_stats(tunic.vertices, tunic.faces).boundary_loops == 4
    dress = generate_garment("dress", 3, params={"sleeves": True, "sleeve_length_cm": 58.0,
                                                 "arm_angle_deg": 0.0})
    capped = generate_garment("dress", 3, params={"sleeves": True, "sleeve_length_cm": 12.0,
                                                  "arm_angle_deg": 0.0})
    def width_over_height(g):
        return np.ptp(g.vertices[:, 0]) / np.ptp(g.vertices[:, 1])

    assert width_over_height(dress) > 1.4 * width_over_height(capped)
    assert mesh_stats(dress.vertices, dress.faces).boundary_loops == 4
    assert FAMILIES["tshirt"].ranges["neck_depth_cm"][1] >= 20.0


def test_a_garment_goes_back_to_centimetres_around_its_body():
    """``vertices / scale + center_cm`` is the garment where it was made: on its body proxy
    (benchmarks/body_clearance.py compares its depth with the body's there)."""
    tee = generate_garment("tshirt", 3)
    cm = tee.vertices / tee.scale + tee.center_cm
    assert abs(cm[:, 1].max() - tee.body["neck_y"]) < 3.0  # the collar at the neck
    assert tee.body["ankle_y"] < cm[:, 1].min() < tee.body["waist_y"]  # the hem below it
    assert np.abs(cm[:, 0]).max() > tee.body["chest_half_width"]  # the sleeves past the chest
    trousers = generate_garment("trousers", 3)
    cm = trousers.vertices / trousers.scale + trousers.center_cm
    assert cm[:, 1].max() < trousers.body["armpit_y"]
    assert cm[:, 1].min() < trousers.body["knee_y"]
    assert np.allclose((cm - trousers.center_cm) * trousers.scale, trousers.vertices)


def _in_cm(garment) -> np.ndarray:
    """The garment's vertices in centimetres, around its body proxy."""
    return garment.vertices / garment.scale + garment.center_cm


def _chest_half_depth_over_body(garment) -> float:
    """The garment's half-depth on its centre line 6 cm below the armpit, over its body's."""
    cm = _in_cm(garment)
    body = garment.body
    strip = cm[(np.abs(cm[:, 1] - (body["armpit_y"] - 6.0)) < 2.0)
               & (np.abs(cm[:, 0]) < 0.2 * body["chest_half_width"])]
    return float((strip[:, 2].max() - strip[:, 2].min()) / 2.0 / body["chest_half_depth"])


def test_a_garment_s_torso_holds_its_body():
    """Version 4: no chest runs inside the body it was made around (version 3's t-shirts and
    dresses did, about half of them: the cross-section's aspect was drawn without the
    body's depth)."""
    from sketch2cloth.garments.generate import BODY_CLEARANCE_CM

    inside_before = 0
    for family in ("tshirt", "dress", "tank"):
        for seed in range(6):
            garment = generate_garment(family, seed)
            now = _chest_half_depth_over_body(garment)
            before = _chest_half_depth_over_body(generate_garment(family, seed, version=3))
            # the clearance itself, less the strip's 2 cm of slope around the chest
            assert now >= 1.0 + 0.5 * BODY_CLEARANCE_CM / garment.body["chest_half_depth"], (
                family, seed)
            assert now >= before - 1e-3, (family, seed)  # depth is only ever added
            inside_before += before < 1.0
    assert inside_before >= 3


def test_a_top_s_front_slopes_back_above_the_bust():
    """Version 5: over the shoulders a top's front lies nearer its middle than its back
    does (version 4's were as deep in front as behind); below the bust, its back, and
    everything else about the garment are version 4's."""
    from sketch2cloth.garments.generate import FRONT_SLOPE

    for family in ("tshirt", "tank", "longsleeve", "dress", "jacket"):
        for seed in range(2):
            old, new = (generate_garment(family, seed, version=v) for v in (4, 5))
            assert FRONT_SLOPE[0] <= new.params["front_slope"] <= FRONT_SLOPE[1]
            assert "front_slope" not in old.params
            a, b, body = _in_cm(old), _in_cm(new), new.body
            assert new.scale == old.scale and new.faces.shape == old.faces.shape
            below = a[:, 1] < body["armpit_y"] - 6.0
            assert np.abs(a[below] - b[below]).max() < 1e-3, (family, seed)  # cm
            top = ((a[:, 1] > body["shoulder_y"] - 3.0)
                   & (np.abs(a[:, 0]) < body["neck_half_width"] + 4.0))
            # the back stays; the front comes back by at least a quarter of its depth
            assert np.isclose(b[top, 2].min(), a[top, 2].min(), atol=1e-6), (family, seed)
            assert b[top, 2].max() < 0.75 * a[top, 2].max(), (family, seed)
            assert b[top, 2].max() < 0.8 * -b[top, 2].min(), (family, seed)
            # a slope of 1 is no slope: the garment is version 4's, parameters and all
            flat = generate_garment(family, seed, params={"front_slope": 1.0}, version=5)
            assert np.array_equal(flat.vertices, old.vertices), (family, seed)


def test_a_top_s_shoulders_lie_behind_its_chest():
    """Version 6: over the shoulders a top's whole cross-section, back and front, sits
    further back than version 5's, by its drawn share of the chest depth at the neck; below
    the bust it is version 5's, and its front view is unchanged (a shear along the depth)."""
    from sketch2cloth.garments.generate import SHOULDERS_BACK

    for family in ("tshirt", "tank", "longsleeve", "dress", "jacket"):
        for seed in range(2):
            old, new = (generate_garment(family, seed, version=v) for v in (5, 6))
            back = new.params["shoulders_back"]
            assert SHOULDERS_BACK[0] <= back <= SHOULDERS_BACK[1]
            assert "shoulders_back" not in old.params
            assert old.params == {k: v for k, v in new.params.items() if k != "shoulders_back"}
            a, b, body = _in_cm(old), _in_cm(new), new.body
            assert new.faces.shape == old.faces.shape
            below = a[:, 1] < body["armpit_y"] - 6.0
            assert np.abs(a[below] - b[below]).max() < 0.05, (family, seed)  # cm
            # width and height stay where they were: the front sketch is the same drawing
            assert np.abs(a[:, :2] - b[:, :2]).max() < 0.05, (family, seed)
            top = a[:, 1] > body["neck_y"] - 1.0
            moved = (a[top, 2] - b[top, 2]) / (2.0 * body["chest_half_depth"])
            assert np.all(np.abs(moved - back) < 0.01), (family, seed)
            assert b[top, 2].max() < a[top, 2].max() and b[top, 2].min() < a[top, 2].min()
            # no shift is version 5's garment
            same = generate_garment(family, seed, params={"shoulders_back": 0.0}, version=6)
            assert np.array_equal(same.vertices, old.vertices), (family, seed)


def test_versions_5_and_6_leave_skirts_trousers_and_shorts_as_they_were():
    for family in ("skirt", "trousers", "shorts"):
        old, new, newest = (generate_garment(family, 3, version=v) for v in (4, 5, 6))
        assert np.array_equal(old.vertices, new.vertices) and old.params == new.params
        assert np.array_equal(old.vertices, newest.vertices) and old.params == newest.params


def test_skirts_and_dresses_hang_in_cone_flutes():
    """Version 7: a skirt's and a dress's flutes grow in a straight line below where they
    start and are one round wave, deeper on flared skirts (``CONE_FLUTES``: the same draw of
    version 6's range, mapped onto the new one); the rest of the garment is version 6's."""
    from sketch2cloth.garments.families import SKIRT_FLUTES
    from sketch2cloth.garments.generate import CONE_FLUTES

    for family, seed in (("skirt", 0), ("skirt", 1), ("skirt", 4), ("dress", 0), ("dress", 1)):
        old, new = (generate_garment(family, seed, version=v) for v in (6, 7))
        assert {k: v for k, v in old.params.items() if k != "flute_amplitude"} == \
            {k: v for k, v in new.params.items() if k != "flute_amplitude"}
        key = old.params.get("style", "dress")
        lo, hi = SKIRT_FLUTES[key][0] if family == "skirt" else (0.0, 0.12)
        share = (old.params["flute_amplitude"] - lo) / (hi - lo)
        new_lo, new_hi = CONE_FLUTES[key]
        assert new.params["flute_amplitude"] == pytest.approx(new_lo + share * (new_hi - new_lo))
        assert new.faces.shape == old.faces.shape
        st = mesh_stats(new.vertices, new.faces)
        assert (st.boundary_loops, st.components, st.non_manifold_edges) == \
            (EXPECTED_LOOPS[family], 1, 0), (family, seed)
        # Without flutes the two versions make the same garment.
        flat = [generate_garment(family, seed, params={"flute_amplitude": 0.0}, version=v)
                for v in (6, 7)]
        assert np.array_equal(flat[0].vertices, flat[1].vertices), (family, seed)
    # A circle skirt's flutes are deeper than version 6's.
    assert CONE_FLUTES["circle"][0] > SKIRT_FLUTES["circle"][0][0]
    assert CONE_FLUTES["circle"][1] > SKIRT_FLUTES["circle"][0][1]


def test_cone_flutes_grow_in_a_line_as_one_round_wave():
    from sketch2cloth.garments.cloth import flute

    # A cylinder of radius 1 round the y axis, rings every 0.1 from y = 0 down to y = -1.
    theta = np.linspace(0.0, 2.0 * np.pi, 360, endpoint=False)
    y = -np.arange(11) / 10.0
    tt, yy = np.meshgrid(theta, y)
    v = np.column_stack([np.cos(tt).ravel(), yy.ravel(), np.sin(tt).ravel()])
    depth = {}
    for cone in (False, True):
        out = flute(v, 0.2, 8.0, 0.0, 1.0, np.random.default_rng(3), cone=cone)
        r = np.hypot(out[:, 0], out[:, 2]).reshape(len(y), len(theta))
        depth[cone] = r.max(axis=1) - r.min(axis=1)
        assert np.allclose(out[:, 1], v[:, 1])
        assert np.allclose(r[0], 1.0)  # nothing above where the flutes start
    # Straight-line growth: halfway down, half as deep, and three tenths down, three tenths
    # (a smoothstep's is a fifth there).
    assert depth[True][5] == pytest.approx(depth[True][10] / 2, rel=0.02)
    assert depth[False][3] < 0.3 * depth[False][10]
    assert depth[True][3] == pytest.approx(0.3 * depth[True][10], rel=0.02)
    # One wave: the bottom ring crosses its mean radius twice per flute, 8 flutes.
    out = flute(v, 0.2, 8.0, 0.0, 1.0, np.random.default_rng(3), cone=True)
    ring = np.hypot(out[-360:, 0], out[-360:, 2])
    crossings = np.count_nonzero(np.diff(np.sign(ring - 1.0)) != 0)
    assert crossings == 16


def test_version_7_leaves_every_other_family_as_it_was():
    for family in sorted(set(FAMILIES) - {"skirt", "dress"}):
        old, new = (generate_garment(family, 2, version=v) for v in (6, 7))
        assert np.array_equal(old.vertices, new.vertices) and old.params == new.params, family


def test_version_3_garments_are_still_made_and_unknown_versions_refused():
    old = generate_garment("tshirt", 5, version=3)
    assert np.array_equal(old.vertices, generate_garment("tshirt", 5, version=3).vertices)
    for bad in (2, GENERATOR_VERSION + 1, True, "4"):
        with pytest.raises(GarmentError, match="generator version"):
            generate_garment("tshirt", 5, version=bad)


def test_save_writes_obj_and_json(tmp_path):
    g = generate_garment("trousers", 5)
    obj, meta = g.save(tmp_path, "pants")
    loaded = trimesh.load(obj, force="mesh", process=False)
    assert loaded.faces.shape == g.faces.shape
    np.testing.assert_allclose(loaded.vertices, g.vertices, atol=1e-6)
    np.testing.assert_array_equal(loaded.faces, g.faces)
    # Byte for byte what the first releases wrote (np.savetxt), so a data set built by them
    # and one built now hold the same meshes.
    import io

    before = io.StringIO()
    before.write("# Sketch2Cloth procedural garment\n")
    np.savetxt(before, g.vertices, fmt="v %.6f %.6f %.6f")
    np.savetxt(before, g.faces + 1, fmt="f %d %d %d")
    assert obj.read_text() == before.getvalue()
    info = json.loads(meta.read_text())
    assert info["family"] == "trousers" and info["seed"] == 5
    assert info["expected_boundary_loops"] == 3
    assert set(g.params) == set(info["params"])


def test_unknown_family_is_a_clear_error():
    with pytest.raises(GarmentError, match="unknown garment family"):
        generate_garment("poncho", 0)
