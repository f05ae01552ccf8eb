"""Sketch -> garment with the shipped model: the pipeline facade and the generate command."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np
import pytest
import trimesh
from test_neckline import neck_bottom
from test_topology import grid

from sketch2cloth.cli import main
from sketch2cloth.evaluation.metrics import chamfer
from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.geometry.topology import boundary_loops, connected_components
from sketch2cloth.pipeline import DEFAULT_CHECKPOINT, Pipeline, PipelineError, export_bytes
from sketch2cloth.render.camera import azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.sketch.doodles import load_quickdraw, rasterize_strokes
from sketch2cloth.sketch.preprocess import BlankSketchError, prepare_sketch

DOODLES = Path(__file__).resolve().parents[2] / "shared" / "data" / "doodles-dev"


@pytest.fixture(scope="module")
def pipe():
    return Pipeline.load()


@pytest.fixture(scope="module")
def sketches(tmp_path_factory):
    """Front sketches of fresh procedural garments (not in any training set: seed 424242)."""
    folder = tmp_path_factory.mktemp("sketches")
    out = {}
    for family in FAMILIES:
        g = generate_garment(family, 424242)
        path = folder / f"{family}.png"
        cv2.imwrite(str(path), render_sketch(g.vertices, g.faces, azimuth_camera(0)))
        out[family] = (path, g)
    blank = folder / "blank.png"
    cv2.imwrite(str(blank), np.full((300, 200), 255, np.uint8))
    out["blank"] = (blank, None)
    return out


def test_the_shipped_model_is_the_default(pipe):
    assert DEFAULT_CHECKPOINT.is_file()
    assert pipe.info["architecture"] and pipe.info["name"] and pipe.info["version"]


def test_a_code_reads_as_the_family_of_its_nearest_training_codes(pipe, sketches):
    codes, ids = pipe.info["train_codes"], pipe.info["train_ids"]
    alike = {"jacket": {"jacket", "longsleeve"}}  # a closed jacket is a long-sleeve top
    for i in range(0, len(ids), 401):  # a training garment's own code: its own family
        family = ids[i].split("_", 1)[1]
        assert pipe.kind(codes[i]) in alike.get(family, {family})
    assert pipe.kind(pipe.generate(sketches["trousers"][0]).latent) == "trousers"


def test_generate_gives_an_open_garment_in_garment_space(pipe, sketches):
    path, truth = sketches["tshirt"]
    g = pipe.generate(path)
    assert len(g.faces) > 1000
    assert np.isfinite(g.vertices).all() and np.abs(g.vertices).max() <= 1.0
    # The garment's size follows the sketch: it spans most of the normalised width.
    assert np.ptp(g.vertices[:, 0]) > 0.8
    st = g.stats()
    assert st["boundary_loops"] >= 1  # an open sheet, not a closed blob
    assert set(g.timings) >= {"prepare", "encode", "extract", "total"}
    assert g.latent.shape == (pipe.model.config.latent_dim,)


def test_box_fit_stretches_to_the_strokes_box_within_limits():
    from sketch2cloth.pipeline import BOX_FIT_LIMITS, box_fit, stroke_box

    # Strokes from x = -0.5 to 0.5 and y = -0.8 to 0.8 (128 pixels a unit, centre 127.5).
    prepared = np.zeros((256, 256), np.float32)
    prepared[round(127.5 - 0.8 * 128):round(127.5 + 0.8 * 128) + 1, 64:192] = 1.0
    prepared[30:200, 70:180] = 0.0  # a hollow box: only its strokes are ink
    lower, upper = stroke_box(prepared)
    np.testing.assert_allclose(lower, [-0.496, -0.8], atol=0.005)
    np.testing.assert_allclose(upper, [0.496, 0.8], atol=0.005)
    rng = np.random.default_rng(0)
    narrow = rng.uniform(-1, 1, (500, 3)) * [0.45, 0.8, 0.3]  # 10% too narrow
    narrow = np.concatenate([narrow, narrow * [-1, 1, 1]])  # left-right symmetric
    out, scale = box_fit(narrow, prepared)
    np.testing.assert_allclose(out[:, :2].min(0), lower, atol=1e-9)
    np.testing.assert_allclose(out[:, :2].max(0), upper, atol=1e-9)
    np.testing.assert_allclose(scale[2], np.sqrt(scale[0] * scale[1]))
    np.testing.assert_allclose(out[:, 2], narrow[:, 2] * scale[2])
    # A garment of another shape (half as wide) is stretched by the limit only.
    thin = narrow * [0.5, 1.0, 1.0]
    out, scale = box_fit(thin, prepared)
    assert scale[0] == BOX_FIT_LIMITS[1] and np.ptp(out[:, 0]) < 0.6 * (upper - lower)[0]
    # A garment that leans a little is stretched to the box exactly...
    leaning = narrow[narrow[:, 0] < 0.44]
    out, _ = box_fit(leaning, prepared)
    np.testing.assert_allclose(out[:, 0].min(), lower[0], atol=1e-9)
    np.testing.assert_allclose(out[:, 0].max(), upper[0], atol=1e-9)
    # ...one that lacks part of its right side (a lost sleeve) as the whole would be, about
    # its middle: what is left is not moved over into the missing side.
    lopsided = narrow[narrow[:, 0] < 0.25]
    out, scale = box_fit(lopsided, prepared)
    np.testing.assert_allclose(scale[0], (upper - lower)[0] / 0.9, rtol=0.02)
    np.testing.assert_allclose(out[:, 0].min(), lower[0], atol=0.01)
    assert out[:, 0].max() < 0.3
    with pytest.raises(PipelineError, match="no strokes"):
        stroke_box(np.zeros((256, 256), np.float32))


def test_generated_garments_take_the_sketch_s_width_and_height(pipe, sketches):
    """A front sketch shows the garment's width and height; the encoder's mesh is stretched to
    them, and lies closer to the truth for it (its latent still decodes the unstretched one)."""
    from sketch2cloth.evaluation.metrics import chamfer
    from sketch2cloth.pipeline import BOX_FIT_LIMITS

    stretched, decoded = 0.0, 0.0
    for family in FAMILIES:  # one garment each: a single one may come out either way
        path, truth = sketches[family]
        g = pipe.generate(path)
        box = np.array([truth.vertices[:, :2].min(0), truth.vertices[:, :2].max(0)])
        assert np.all((BOX_FIT_LIMITS[0] <= g.box_scale) & (g.box_scale <= BOX_FIT_LIMITS[1]))
        boxed = g.warp.invert(g.vertices)  # before the silhouette warp (test_warp.py)
        if np.all(np.abs(g.box_scale[:2] - 1) < 0.11):  # not clipped: the box is the truth's
            got = np.array([boxed[:, :2].min(0), boxed[:, :2].max(0)])
            np.testing.assert_allclose(got, box, atol=0.016)  # 2 pixels of the sketch
        plain = pipe.mesh_from_latent(g.latent)  # then stretched, then warped (test_warp.py)
        np.testing.assert_allclose(
            np.ptp(g.vertices[:, :2], axis=0),
            np.ptp(g.warp.apply(plain.vertices * g.box_scale + g.box_offset)[:, :2], axis=0))
        assert "box_fit" in g.timings and "warp" in g.timings
        rng = np.random.default_rng(0)
        stretched += chamfer((g.vertices, g.faces), (truth.vertices, truth.faces), rng=rng)
        decoded += chamfer((plain.vertices, plain.faces), (truth.vertices, truth.faces), rng=rng)
    assert stretched < decoded


def test_bad_resolution_and_blank_sketch_are_clear_errors(pipe, sketches):
    with pytest.raises(PipelineError, match="resolution"):
        pipe.generate(sketches["tshirt"][0], resolution=8)
    with pytest.raises(BlankSketchError):
        pipe.generate(sketches["blank"][0])


def test_generate_command_batch(sketches, tmp_path, capsys):
    paths = [str(sketches[k][0]) for k in ("tshirt", "blank", "skirt")]
    code = main(["generate", *paths, "--out-dir", str(tmp_path), "--format", "glb"])
    captured = capsys.readouterr()
    assert code == 1  # one sketch failed
    assert "blank.png" in captured.err
    lines = [json.loads(x) for x in captured.out.strip().splitlines()]
    assert [Path(x["sketch"]).stem for x in lines] == ["tshirt", "skirt"]
    for line in lines:
        mesh = trimesh.load(line["output"], force="mesh")
        assert len(mesh.faces) == line["faces"] > 0
        assert line["timings"]["total"] > 0
    assert "load_model" in lines[0]["timings"]


def test_generate_command_single_output_formats(sketches, tmp_path, capsys):
    out = tmp_path / "pants.ply"
    assert main(["generate", str(sketches["trousers"][0]), "-o", str(out)]) == 0
    assert trimesh.load(out, force="mesh").faces.shape[0] > 0
    assert main(["generate", str(sketches["trousers"][0]), str(sketches["skirt"][0]),
                 "-o", str(out)]) == 2


def test_generate_command_takes_a_side_view_per_sketch(sketches, tmp_path, capsys):
    path, g = sketches["shorts"]
    side = tmp_path / "shorts-side.png"
    cv2.imwrite(str(side), render_sketch(g.vertices, g.faces, azimuth_camera(90)))
    out = tmp_path / "shorts.obj"
    assert main(["generate", str(path), "-o", str(out), "--side", str(side)]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["side"]["view"] == str(side) and "changed" in line["side"]
    assert line["timings"]["side"] > 0 and trimesh.load(out, force="mesh").faces.shape[0] > 0
    assert main(["generate", str(path), str(sketches["skirt"][0]), "--out-dir", str(tmp_path),
                 "--side", str(side)]) == 2
    assert "one side view per sketch" in capsys.readouterr().err
    blank = sketches["blank"][0]
    assert main(["generate", str(path), "-o", str(out), "--side", str(blank)]) == 1
    assert "side view has no strokes" in capsys.readouterr().err
    not_an_image = tmp_path / "notes.png"
    not_an_image.write_text("a shopping list")
    assert main(["generate", str(path), "-o", str(out), "--side", str(not_an_image)]) == 1
    assert "the side view: " in capsys.readouterr().err


def _front_fit(garment, sketch) -> float:
    """2D chamfer (pixels) between a sketch and the front contour of a garment."""
    from sketch2cloth.edit.contour import image_chamfer

    return image_chamfer(sketch, render_sketch(garment.vertices, garment.faces,
                                               azimuth_camera(0)))


def test_generated_garments_follow_the_drawn_silhouette(pipe, sketches, monkeypatch):
    """After the box fit the front silhouette is bent onto the sketch's (``silhouette_warp``):
    over one garment of each family the front contour then lies closer to the strokes, and
    the garments closer to the true ones, than stretched to the box alone."""
    import sketch2cloth.pipeline as module
    from sketch2cloth.evaluation.metrics import chamfer

    warped, boxed = [], []
    for follow, out in ((True, warped), (False, boxed)):
        monkeypatch.setattr(module, "FOLLOW_SILHOUETTE", follow)
        for family in FAMILIES:
            path, truth = sketches[family]
            g = pipe.generate(path)
            assert (g.warp is not None) == follow
            out.append((_front_fit(g, cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)),
                        chamfer((g.vertices, g.faces), (truth.vertices, truth.faces),
                                rng=np.random.default_rng(0))))
    warped, boxed = np.array(warped), np.array(boxed)
    assert np.all(warped[:, 0] < boxed[:, 0] + 0.1)  # px: none follows the strokes worse
    assert warped[:, 0].mean() < 0.8 * boxed[:, 0].mean()
    assert warped[:, 1].mean() < boxed[:, 1].mean()


def test_fitting_follows_the_sketch_closer_than_the_encoder_alone(pipe, sketches, monkeypatch):
    """A dress: the encoder's garment, then fitted to the same sketch. The fit draws the
    sketch's lines closer, lies closer to the true garment, keeps its openings, and
    ``Pipeline.fit`` on the plain garment gives the same code as ``generate(fit=True)``. Both
    are measured before the silhouette warp (``FOLLOW_SILHOUETTE``), which bends either
    garment onto the sketch afterwards (``test_generated_garments_follow_the_drawn_
    silhouette``)."""
    import sketch2cloth.pipeline as module
    from sketch2cloth.evaluation.metrics import chamfer
    from sketch2cloth.geometry.topology import boundary_loops

    monkeypatch.setattr(module, "FOLLOW_SILHOUETTE", False)

    path, truth = sketches["dress"]
    sketch = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    plain = pipe.generate(path)
    fitted = pipe.generate(path, fit=True)
    assert fitted.edit is not None and fitted.edit.changed and plain.edit is None
    # The encoder's garment lies about 2.9 px from the strokes (the shipped weights of
    # session 35; their trousers lie within 1 px already, so the fit keeps their code); the
    # fit takes a sixth of that off at least and brings the contour within 2.2 px of the
    # strokes (1.93 px; 1.0 px before session 47 let the fit move the side view at most 1 px,
    # FIT_SETTINGS.hold_limit).
    fitted_px, plain_px = _front_fit(fitted, sketch), _front_fit(plain, sketch)
    assert fitted_px < 0.82 * plain_px and fitted_px < 2.2
    rng = np.random.default_rng(0)
    assert chamfer((fitted.vertices, fitted.faces), (truth.vertices, truth.faces), rng=rng) < \
        chamfer((plain.vertices, plain.faces), (truth.vertices, truth.faces), rng=rng)
    assert len(boundary_loops(fitted.faces)) == len(boundary_loops(plain.faces)) == 4
    # The side view, which a front sketch cannot show, is held within FIT_SETTINGS' limit.
    assert fitted.edit.held_px <= module.FIT_SETTINGS.hold_limit
    assert fitted.edit.to_json()["held"]["moved_px"] == round(fitted.edit.held_px, 3)
    assert set(fitted.timings) >= {"encode", "extract", "fit", "total"}
    again = pipe.fit(plain, path)
    np.testing.assert_allclose(again.latent, fitted.latent, atol=1e-5)
    with pytest.raises(PipelineError, match="resolution"):
        pipe.fit(plain, path, resolution=8)


def test_a_fitted_garment_is_stretched_to_the_box_only_when_that_draws_the_sketch_better(
        pipe, sketches):
    """After a fit, the box fit rescales the whole garment by its extremes, which can undo
    what the fit drew; the mesh kept is the one, stretched or not, that draws the sketch
    closer. With the shipped weights the test dress is kept stretched and a tank (seed 2) as
    fitted, so both branches are taken."""
    from sketch2cloth.pipeline import box_fit, drawing_misfit
    from sketch2cloth.sketch.preprocess import prepare_sketch

    tank = generate_garment("tank", 2)
    tank_sketch = render_sketch(tank.vertices, tank.faces, azimuth_camera(0))
    dress_sketch = cv2.imread(str(sketches["dress"][0]), cv2.IMREAD_GRAYSCALE)
    stretched_kept = []
    for sketch in (dress_sketch, tank_sketch):
        fitted = pipe.generate(sketch, fit=True)
        assert fitted.edit is not None and fitted.edit.changed
        prepared = prepare_sketch(sketch)
        unwarped = fitted.warp.invert(fitted.vertices)  # the warp comes after (test_warp.py)
        own = (unwarped - fitted.box_offset) / fitted.box_scale
        stretched = box_fit(own, prepared)[0]
        kept = drawing_misfit(unwarped, fitted.faces, prepared)
        assert kept == min(drawing_misfit(own, fitted.faces, prepared),
                           drawing_misfit(stretched, fitted.faces, prepared))
        stretched_kept.append(not np.allclose(fitted.box_scale, 1.0))
        if not stretched_kept[-1]:
            assert np.array_equal(fitted.box_offset, np.zeros(3))
            np.testing.assert_allclose(unwarped, own, atol=1e-9)
    assert stretched_kept == [True, False]


def test_generate_command_fit_reports_the_fit(sketches, tmp_path, capsys):
    out = tmp_path / "skirt.obj"
    assert main(["generate", str(sketches["skirt"][0]), "-o", str(out), "--fit",
                 "--resolution", "64"]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["fit"]["steps"] == 32 and "fit" in line["timings"]
    assert line["fit"]["chamfer_2d_px"]["after"] <= line["fit"]["chamfer_2d_px"]["before"]
    assert trimesh.load(out, force="mesh").faces.shape[0] == line["faces"]


def test_an_edit_of_a_stretched_garment_fits_and_keeps_the_stretch(pipe, sketches):
    """generate stretches its mesh to the sketch's box (its latent decodes the unstretched
    mesh); an edit of it must fit the stretched garment the person drew on and come back
    stretched alike, not as the latent's own mesh."""
    from sketch2cloth.edit.optimize import EditSettings

    # (Not a top: generate cuts its neck opening into the stretched mesh, so its vertices
    # are not the latent's own mesh stretched and warped.)
    made = {f: pipe.generate(sketches[f][0]) for f in ("skirt", "trousers")}
    g = max(made.values(), key=lambda x: np.abs(x.box_scale[:2] - 1).max())
    assert np.abs(g.box_scale[:2] - 1).max() > 0.02
    own = pipe.mesh_from_latent(g.latent)
    np.testing.assert_allclose(g.warp.apply(own.vertices * g.box_scale + g.box_offset),
                               g.vertices, atol=1e-9)
    # The person redraws the front view 8% wider.
    front = azimuth_camera(0)
    wider = render_sketch(g.vertices * [1.08, 1.0, 1.0], g.faces, front)
    box = (g.box_scale, g.box_offset)
    edited = pipe.edit(g.latent, wider, front, mesh=(g.vertices, g.faces),
                       settings=EditSettings.for_steps(20), box=box, warp=g.warp.to_json())
    assert not np.array_equal(edited.latent, g.latent)  # the code moved
    np.testing.assert_array_equal(edited.box_scale, g.box_scale)
    np.testing.assert_array_equal(edited.warp.dx, g.warp.dx)
    v, f = pipe._edited_mesh(edited.latent, 128)
    np.testing.assert_allclose(edited.vertices, g.warp.apply(v * g.box_scale + g.box_offset),
                               atol=1e-9)
    np.testing.assert_array_equal(edited.faces, f)
    assert np.ptp(edited.vertices[:, 0]) > np.ptp(g.vertices[:, 0])  # wider than the garment
    for bad in (([1, 1], [0, 0, 0]), ([1, 1, 0], [0, 0, 0]), ([1, 1, 1], [0, np.nan, 0]), 3):
        with pytest.raises(PipelineError, match="box must be"):
            pipe.edit(g.latent, wider, front, box=bad)
    with pytest.raises(PipelineError, match="warp"):
        pipe.edit(g.latent, wider, front, box=box, warp={"grid": 64, "dx": "AAAA"})



def test_the_command_line_edits_the_stretched_mesh_it_exported(pipe, sketches, tmp_path,
                                                                 capsys):
    """generate --save-latent keeps the stretch beside the latent (<stem>.box.json); edit
    finds it there, fits the mesh that was exported (and captured) and writes the edited mesh
    stretched alike, with its own box file; --no-box edits the latent's own mesh."""
    path, _ = sketches["skirt"]
    made = pipe.generate(path)
    out = tmp_path / "g.obj"
    assert main(["generate", str(path), "-o", str(out), "--save-latent"]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["box"] == str(tmp_path / "g.box.json")
    box = json.loads((tmp_path / "g.box.json").read_text())
    np.testing.assert_allclose(box["scale"], made.box_scale)
    np.testing.assert_allclose(box["offset"], made.box_offset)
    assert box["warp"] == made.warp.to_json()
    own = pipe.mesh_from_latent(np.load(tmp_path / "g.latent.npy"))
    np.testing.assert_allclose(trimesh.load(out, force="mesh", process=False).vertices,
                               made.warp.apply(own.vertices * made.box_scale + made.box_offset),
                               atol=1e-5)
    # A clearer stretch than this sketch's, to tell the two edits apart.
    scale, offset = np.array([1.1, 0.95, 1.0]), np.array([0.01, 0.0, 0.0])
    (tmp_path / "g.box.json").write_text(json.dumps({"scale": scale.tolist(),
                                                      "offset": offset.tolist()}))
    exported = trimesh.Trimesh(own.vertices * scale + offset, own.faces, process=False)
    exported.export(out)
    camera = tmp_path / "front.json"
    camera.write_text(json.dumps(azimuth_camera(30).to_json()))
    assert main(["capture", str(out), "--camera", str(camera), "-o",
                 str(tmp_path / "view.png")]) == 0  # the view, redrawn as it is
    edit = ["edit", "--latent", str(tmp_path / "g.latent.npy"), "--sketch",
            str(tmp_path / "view.png"), "--camera", str(camera), "--steps", "2"]
    capsys.readouterr()
    assert main([*edit, "-o", str(tmp_path / "e.obj")]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["box_from"] == str(tmp_path / "g.box.json")
    assert line["box"] == str(tmp_path / "e.box.json")
    edited = trimesh.load(tmp_path / "e.obj", force="mesh", process=False)
    width = np.ptp(edited.vertices[:, 0])
    assert width == pytest.approx(np.ptp(exported.vertices[:, 0]), rel=0.015)
    assert main([*edit, "-o", str(tmp_path / "e.obj"), "--no-box"]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["box"] is None and line["box_from"] is None
    assert not (tmp_path / "e.box.json").exists()  # no stale stretch beside the new latent
    unstretched = trimesh.load(tmp_path / "e.obj", force="mesh", process=False)
    # It starts from the latent's own mesh, not the stretched one (scale[0] = 1.1 times as
    # wide), though the view it follows was captured from the stretched mesh: it may widen
    # toward the view, and stays nearer its own width than the stretched width by far.
    width, own_width = np.ptp(unstretched.vertices[:, 0]), np.ptp(own.vertices[:, 0])
    assert abs(width - own_width) < 0.5 * abs(width - scale[0] * own_width)
    assert main([*edit, "-o", str(tmp_path / "x.obj"), "--box", str(tmp_path / "none.json")]) == 2
    (tmp_path / "bad.json").write_text('{"scale": [1, 1], "offset": [0, 0, 0]}')
    assert main([*edit, "-o", str(tmp_path / "x.obj"), "--box", str(tmp_path / "bad.json")]) == 2
    assert "box must be" in capsys.readouterr().err

@pytest.fixture(scope="module")
def open_jacket(pipe, tmp_path_factory):
    """An open jacket's front sketch (a file) and what ``generate`` made of it: one whose
    front the decoder fills (most open jackets it opens itself since session 32's weights;
    since session 34's, 38 of the first 40 seeds' jackets, so this one's gap is the narrowest
    a jacket has, 1 cm; session 35's still fills it and opens seeds 14-21's but this one)."""
    truth = generate_garment("jacket", 16, {"open_front": True, "front_gap_cm": 1.0})
    path = tmp_path_factory.mktemp("jacket") / "jacket.png"
    cv2.imwrite(str(path), render_sketch(truth.vertices, truth.faces, azimuth_camera(0)))
    return path, pipe.generate(path)


def test_a_jacket_whose_bent_front_the_cut_misses_is_cut_as_it_was_before_the_warp():
    """Bending a jacket's silhouette onto its sketch can move its front layer off the opening's
    strip (fresh jacket 900147 lost its opening so, under session 26's warp): the cut is then
    made on the mesh before the warp, the same faces, and the bent mesh keeps the opening.
    Here a closed jacket's top is bent 48 pixels sideways, tapering to nothing at mid-height;
    the strip is the one its open twin's sketch draws."""
    from sketch2cloth.pipeline import open_front
    from sketch2cloth.sketch.opening import cut_front_opening, read_front_opening
    from sketch2cloth.warp import GRID, SIZE, SilhouetteWarp

    closed = generate_garment("jacket", 1, {"open_front": False})
    twin = generate_garment("jacket", 1, {"open_front": True})
    opening = read_front_opening(prepare_sketch(
        render_sketch(twin.vertices, twin.faces, azimuth_camera(0))))
    assert opening is not None and len(boundary_loops(closed.faces)) == 4
    rows = 4 * np.arange(GRID) + 2  # the grid nodes' pixel rows
    dx = np.repeat((48 * np.clip((SIZE / 2 - rows) / (0.2 * SIZE), 0, 1))[:, None], GRID, 1)
    warp = SilhouetteWarp(dx, np.zeros((GRID, GRID)))
    bent = warp.apply(closed.vertices)
    cut = cut_front_opening(closed.vertices, closed.faces, opening)
    assert len(boundary_loops(cut)) == 3
    assert cut_front_opening(bent, closed.faces, opening) is None  # the premise
    assert len(boundary_loops(open_front(bent, closed.faces, opening)[1])) == 4
    v, f = open_front(bent, closed.faces, opening, warp)
    assert len(boundary_loops(f)) == 3 and connected_components(f)[0] == 1
    np.testing.assert_allclose(v, bent[np.unique(cut)], atol=1e-12)  # the bent mesh, cut


def test_generate_cuts_a_jacket_the_warp_moved_off_its_strip_as_it_was_before(
        pipe, open_jacket, monkeypatch):
    """generate hands the garment's warp to the cut: with a cut that misses the bent mesh,
    the jacket still comes out open, cut where the warp's inverse puts it."""
    import sketch2cloth.pipeline as module

    path, made = open_jacket
    assert made.warp is not None  # the premises: a bent garment whose own front is filled
    assert len(boundary_loops(pipe.mesh_from_latent(made.latent).faces)) == 4
    real, seen = module.cut_front_opening, []

    def misses_the_bent_mesh(vertices, faces, opening):
        seen.append(np.array(vertices))
        return None if len(seen) == 1 else real(vertices, faces, opening)

    monkeypatch.setattr(module, "cut_front_opening", misses_the_bent_mesh)
    g = pipe.generate(path)
    assert len(seen) == 2 and len(boundary_loops(g.faces)) == 3
    np.testing.assert_allclose(seen[1], g.warp.invert(seen[0]), atol=1e-9)


def test_an_open_jacket_comes_out_open_and_its_edits_keep_it_open(pipe, sketches, open_jacket,
                                                                  monkeypatch):
    """The decoder fills an open jacket's narrow front gap (its own mesh has the neckline and
    the hem as two loops); generate reads the two front edges off the sketch and cuts the front
    between them: one opening and two cuffs, one sheet. Edits and fits cut it again."""
    from sketch2cloth.edit.optimize import EditSettings

    path, g = open_jacket
    assert g.opening is not None and g.opening.y[-1] < g.vertices[:, 1].min() + 0.04
    own = pipe.mesh_from_latent(g.latent)
    assert len(boundary_loops(own.faces)) == 4  # the filled front: what the cut is for
    assert len(boundary_loops(g.faces)) == 3 and g.stats()["components"] == 1
    assert g.stats()["non_manifold_edges"] == 0 and len(np.unique(g.faces)) == len(g.vertices)
    assert "opening" in g.timings
    # The person redraws the front view 10% longer: the front stays open down to the new hem.
    front = azimuth_camera(0)
    longer = render_sketch(g.vertices * [1.0, 1.1, 1.0], g.faces, front)
    settings = EditSettings.for_steps(8)
    box = (g.box_scale, g.box_offset)
    import sketch2cloth.pipeline as module

    real, cuts = module.cut_front_opening, []
    monkeypatch.setattr(module, "cut_front_opening",
                        lambda v, f, cut: cuts.append(cut) or real(v, f, cut))
    kept = pipe.edit(g.latent, longer, front, mesh=(g.vertices, g.faces), settings=settings,
                     box=box, opening=g.opening.to_json(), warp=g.warp)
    monkeypatch.undo()
    assert kept.opening is not None and kept.edit.changed  # it follows the longer drawing
    assert kept.vertices[:, 1].min() < g.vertices[:, 1].min() - 0.02
    assert len(boundary_loops(kept.faces)) == 3
    # Every mesh the edit made was cut with the opening it keeps (the edited code's own mesh
    # may be open already, or filled: the decoder fills some fronts, opens most).
    assert cuts and all(cut is kept.opening for cut in cuts)
    with pytest.raises(PipelineError, match="opening"):
        pipe.edit(g.latent, longer, front, box=box, opening={"y": [0.1, 0.2]})
    fitted = pipe.fit(g, path)
    assert fitted.opening is not None and len(boundary_loops(fitted.faces)) == 3
    # A t-shirt's sketch draws no front opening (at most its neckline, a closed one).
    tee = pipe.generate(sketches["tshirt"][0]).opening
    assert tee is None or tee.closed


def test_a_v_neck_comes_out_as_deep_as_drawn_and_its_edits_keep_it(pipe):
    """The decoder draws a deep V as a crew neck; generate reads the neck opening the sketch
    draws and cuts the front to it: the V goes down to the drawn tip, with the t-shirt's four
    loops in one sheet. An edit from the side cuts it again into the edited mesh."""
    from sketch2cloth.edit.optimize import EditSettings

    truth = generate_garment("tshirt", 424243, {"neck_shape": 1.15, "neck_depth_cm": 16.0})
    sketch = render_sketch(truth.vertices, truth.faces, azimuth_camera(0))
    g = pipe.generate(sketch)
    assert g.opening is not None and g.opening.closed
    own = pipe.mesh_from_latent(g.latent)
    own_bottom = neck_bottom(own.vertices * g.box_scale + g.box_offset, own.faces)
    tip = neck_bottom(truth.vertices, truth.faces)
    assert own_bottom > tip + 0.1  # the premise: the decoder's own neck is shallow
    assert neck_bottom(g.vertices, g.faces) == pytest.approx(tip, abs=0.04)
    assert len(boundary_loops(g.faces)) == 4 and g.stats()["components"] == 1
    assert g.stats()["non_manifold_edges"] == 0
    side = azimuth_camera(90)
    longer = render_sketch(g.vertices * [1.0, 1.08, 1.0], g.faces, side)
    kept = pipe.edit(g.latent, longer, side, mesh=(g.vertices, g.faces),
                     settings=EditSettings.for_steps(4), box=(g.box_scale, g.box_offset),
                     opening=g.opening.to_json(), warp=g.warp)
    assert kept.opening is not None and kept.opening.closed
    assert neck_bottom(kept.vertices, kept.faces) < own_bottom - 0.1
    assert len(boundary_loops(kept.faces)) == 4


def test_a_tank_top_keeps_both_straps_where_the_extraction_slit_one(pipe, monkeypatch):
    """The decoder is unsure where a tank's front strap lies (its slope back over the shoulder
    does not show from the front): the field has two close sheets there, and the extraction
    slit one strap right through (a fresh tank, seed 900002: its neckline and an armhole one
    loop). The slit is zipped shut: neckline, two armholes and the hem, in one sheet."""
    import sketch2cloth.pipeline as module

    truth = generate_garment("tank", 900002)
    sketch = render_sketch(truth.vertices, truth.faces, azimuth_camera(0))
    g = pipe.generate(sketch)
    assert len(boundary_loops(g.faces)) == 4 == truth.expected_loops
    assert g.stats()["components"] == 1 and g.stats()["non_manifold_edges"] == 0
    monkeypatch.setattr(module, "SLIT_GAP_CELLS", 0.0)
    monkeypatch.setattr(module, "WHOLE_CANDIDATES", 0)  # no whole training tank tried instead
    assert len(boundary_loops(pipe.generate(sketch).faces)) == 3  # the premise: one strap cut


def test_a_top_read_as_a_jacket_whose_sketch_draws_no_front_edges_gets_its_drawn_neck(
        pipe, monkeypatch):
    """A code can read as a jacket (the nearest training codes) where the sketch draws a
    closed top (in session 36 a long-sleeve top and a dress of the first 116 test garments):
    no front edges to cut, but the neck opening it draws is cut as for a top (a closed jacket
    has a neck too), down to the V's drawn tip where the decoder's neck is shallow."""
    truth = generate_garment("longsleeve", 424244, {"neck_shape": 1.15, "neck_depth_cm": 16.0})
    sketch = render_sketch(truth.vertices, truth.faces, azimuth_camera(0))
    monkeypatch.setattr(pipe, "kind", lambda latent, neighbours=5: "jacket")
    g = pipe.generate(sketch)
    assert g.opening is not None and g.opening.closed  # a neck opening, not a front's
    own = pipe.mesh_from_latent(g.latent)
    tip = neck_bottom(truth.vertices, truth.faces)
    assert neck_bottom(own.vertices * g.box_scale + g.box_offset, own.faces) > tip + 0.1
    assert neck_bottom(g.vertices, g.faces) == pytest.approx(tip, abs=0.04)
    assert len(boundary_loops(g.faces)) == 4 and g.stats()["components"] == 1


def test_a_neckline_redrawn_deeper_from_the_front_is_cut_deeper(pipe):
    """A V-neck t-shirt's front view redrawn with a deeper V: the edit moves the neckline as
    far as the drawn V lies from the shown one, so the edited mesh's V goes down to the new
    tip; redrawn as it is, the neckline stays where it was."""
    from sketch2cloth.edit.optimize import EditSettings

    def tee(depth_cm: float):
        return generate_garment("tshirt", 424244, {"neck_shape": 1.15, "neck_depth_cm": depth_cm})

    front = azimuth_camera(0)
    shallow, deep = tee(9.0), tee(17.0)
    g = pipe.generate(render_sketch(shallow.vertices, shallow.faces, front))
    assert g.opening is not None and g.opening.closed
    settings = EditSettings.for_steps(4)
    box = (g.box_scale, g.box_offset)
    edited = pipe.edit(g.latent, render_sketch(deep.vertices, deep.faces, front), front,
                       mesh=(g.vertices, g.faces), settings=settings, box=box,
                       opening=g.opening, warp=g.warp)
    assert edited.opening is not None and edited.opening.closed
    tip = neck_bottom(deep.vertices, deep.faces)
    assert neck_bottom(g.vertices, g.faces) > tip + 0.05  # the premise
    assert neck_bottom(edited.vertices, edited.faces) == pytest.approx(tip, abs=0.04)
    assert len(boundary_loops(edited.faces)) == 4
    same = pipe.edit(g.latent, render_sketch(g.vertices, g.faces, front), front,
                     mesh=(g.vertices, g.faces), settings=settings, box=box,
                     opening=g.opening, warp=g.warp)
    assert same.opening.y[-1] == pytest.approx(g.opening.y[-1], abs=0.012)


def test_a_front_view_redrawn_with_the_front_edges_apart_moves_the_opening(pipe, open_jacket):
    """An edit from a camera facing the front (here zoomed out, not the training framing)
    reads the front edges the sketch draws: drawn 0.04 further apart, the edited jacket's
    opening follows them; from the side the stored opening is kept."""
    from sketch2cloth.edit.optimize import EditSettings
    from sketch2cloth.pipeline import open_front
    from sketch2cloth.render.camera import Camera
    from sketch2cloth.sketch.opening import FrontOpening

    _, g = open_jacket
    box = (g.box_scale, g.box_offset)
    own = pipe.mesh_from_latent(g.latent)  # uncut: the wider strip is cut into it
    wider = FrontOpening(g.opening.y, g.opening.left - 0.04, g.opening.right + 0.04)
    camera = Camera(ortho_height=2.4)
    drawn = render_sketch(*open_front(own.vertices * box[0] + box[1], own.faces, wider), camera)
    settings = EditSettings.for_steps(4)
    edited = pipe.edit(g.latent, drawn, camera, mesh=(g.vertices, g.faces), settings=settings,
                       box=box, opening=g.opening)
    middle = slice(len(edited.opening.y) // 4, 3 * len(edited.opening.y) // 4)
    at = np.interp(edited.opening.y[middle], g.opening.y[::-1], g.opening.left[::-1])
    # Within 0.025 (0.015 before session 27: the mirrored warp moves the drawn edges a little;
    # 0.02 before session 35, whose decoder's mesh lies up to 0.024 off the warped one's edges
    # in 4 of the jacket's 40 middle rows, 0.020 with session 34's).
    np.testing.assert_allclose(edited.opening.left[middle], at - 0.04, atol=0.025)
    at = np.interp(edited.opening.y[middle], g.opening.y[::-1], g.opening.right[::-1])
    np.testing.assert_allclose(edited.opening.right[middle], at + 0.04, atol=0.025)
    assert len(boundary_loops(edited.faces)) == 3
    # The front view as it is, redrawn unchanged, leaves the opening where it was (its cut's
    # rendered edges lie a little outside the strip: read back as is, it would widen).
    same = pipe.edit(g.latent, render_sketch(g.vertices, g.faces, camera), camera,
                     mesh=(g.vertices, g.faces), settings=settings, box=box, opening=g.opening)
    for side in ("left", "right"):
        at = np.interp(same.opening.y, g.opening.y[::-1], getattr(g.opening, side)[::-1])
        np.testing.assert_allclose(getattr(same.opening, side), at, atol=1e-9)
    side = azimuth_camera(90)
    kept = pipe.edit(g.latent, render_sketch(g.vertices, g.faces, side), side,
                     mesh=(g.vertices, g.faces), settings=settings, box=box, opening=g.opening)
    assert kept.opening is g.opening


def test_the_command_line_keeps_a_jacket_s_opening_for_its_edits(open_jacket, tmp_path, capsys):
    """generate --save-latent writes the opening into <stem>.box.json beside the stretch;
    edit cuts it into the edited mesh and writes it on beside the edited latent (a view that
    does not face the front: a front view's edges would be read again)."""
    path, made = open_jacket
    out = tmp_path / "j.obj"
    assert main(["generate", str(path), "-o", str(out), "--save-latent"]) == 0
    saved = json.loads((tmp_path / "j.box.json").read_text())
    assert saved["opening"] == made.opening.to_json()
    camera = tmp_path / "view.json"
    camera.write_text(json.dumps(azimuth_camera(30).to_json()))
    assert main(["capture", str(out), "--camera", str(camera), "-o",
                 str(tmp_path / "view.png")]) == 0
    capsys.readouterr()
    assert main(["edit", "--latent", str(tmp_path / "j.latent.npy"), "--sketch",
                 str(tmp_path / "view.png"), "--camera", str(camera), "--steps", "2",
                 "-o", str(tmp_path / "e.obj")]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["boundary_loops"] == 3
    assert json.loads((tmp_path / "e.box.json").read_text())["opening"] == saved["opening"]


def _folded(path: Path, out: Path) -> Path:
    """The sketch at ``path`` with fold lines drawn inside its outline, as a draped garment's
    front render shows them."""
    from sketch2cloth.sketch.silhouette import filled_silhouette

    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    inside = cv2.erode(filled_silhouette(image < 128).astype(np.uint8),
                       np.ones((21, 21), np.uint8))
    rows, cols = np.nonzero(inside)
    folds = np.zeros_like(image)
    for x in np.linspace(cols.min(), cols.max(), 9)[1:-1].astype(int):
        ys = rows[cols == x]
        top, bottom = int(ys.min()), int(ys.max())
        cv2.line(folds, (int(x), bottom), (int(x) + 4, (top + bottom) // 2), 1, 2)
    image[(folds > 0) & (inside > 0)] = 0
    cv2.imwrite(str(out), image)
    return out


def test_a_garment_that_misdraws_its_sketch_is_read_again_from_the_outline(
        pipe, sketches, tmp_path, monkeypatch):
    """A garment whose front contour lies far from the strokes (``MISFIT_PX``) is read again
    from the sketch's outline alone, and the reading whose mesh draws the sketch better is
    kept, with the latent that decodes it; lines inside the outline never reach that reading;
    a garment that draws its sketch well, or a sketch with few lines inside its outline
    (``INTERIOR_SHARE``), is read once."""
    from sketch2cloth import pipeline as module
    from sketch2cloth.pipeline import box_fit, drawing_misfit, prepare_sketch
    from sketch2cloth.sketch.silhouette import interior_share, outline_strokes

    path = _folded(sketches["skirt"][0], tmp_path / "folded.png")
    prepared = prepare_sketch(path)
    first, second = pipe.encode(path), pipe.encode(outline_strokes(prepared > 0.5))
    clean_outline = outline_strokes(prepare_sketch(sketches["skirt"][0]) > 0.5)
    np.testing.assert_array_equal(second, pipe.encode(clean_outline))  # the folds are gone
    misfits = []
    for z in (first, second):
        mesh = pipe.mesh_from_latent(z)
        misfits.append(drawing_misfit(box_fit(mesh.vertices, prepared)[0], mesh.faces,
                                      prepared))
    assert interior_share(prepared > 0.5) > module.INTERIOR_SHARE  # the folds
    monkeypatch.setattr(module, "MISFIT_PX", 0.0)  # every garment with folds is read again
    g = pipe.generate(path)
    k = int(np.argmin(misfits))
    assert g.reading == ("sketch", "outline")[k]
    assert g.misfit_px == pytest.approx(misfits[k])
    np.testing.assert_array_equal(g.latent, (first, second)[k])
    assert g.reading_json() == {"from": g.reading, "misfit_px": round(misfits[k], 3)}
    monkeypatch.setattr(module, "MISFIT_PX", float("inf"))  # never
    once = pipe.generate(path)
    assert once.reading == "sketch" and once.misfit_px == pytest.approx(misfits[0])
    assert once.points_evaluated < g.points_evaluated or k == 0
    monkeypatch.setattr(module, "MISFIT_PX", 0.0)
    monkeypatch.setattr(module, "INTERIOR_SHARE", 1.0)  # no sketch has lines enough inside
    assert pipe.generate(path).reading == "sketch"
    monkeypatch.undo()
    clean = pipe.generate(sketches["tshirt"][0])
    assert clean.reading == "sketch" and clean.misfit_px < module.MISFIT_PX


def test_a_second_reading_in_more_pieces_is_not_kept(pipe, sketches, tmp_path, monkeypatch):
    """The outline's reading is kept only if its mesh is in no more pieces than the first
    reading's, and always if in fewer: a garment is one sheet, and a doodle's outline can read
    as two halves apart (``pieces``)."""
    from sketch2cloth import pipeline as module
    from sketch2cloth.pipeline import Garment3D, pieces, prepare_sketch
    from sketch2cloth.sketch.silhouette import outline_strokes

    mesh = pipe.mesh_from_latent(pipe.info["train_codes"][0])
    assert pieces(mesh) == 1
    apart = Garment3D(np.concatenate([mesh.vertices, mesh.vertices + [3.0, 0.0, 0.0]]),
                      np.concatenate([mesh.faces, mesh.faces + len(mesh.vertices)]),
                      mesh.latent)
    assert pieces(apart) == 2

    path = _folded(sketches["tshirt"][0], tmp_path / "folded.png")
    second = pipe.encode(outline_strokes(prepare_sketch(path) > 0.5))
    faces_of_second = len(pipe.mesh_from_latent(second).faces)
    monkeypatch.setattr(module, "MISFIT_PX", 0.0)
    # the outline's reading made to draw this sketch better (whether it does is the model's)
    better = lambda v, f, p: 1.0 if len(f) == faces_of_second else 2.0  # noqa: E731
    monkeypatch.setattr(module, "drawing_misfit", better)
    assert pipe.generate(path).reading == "outline"
    in_two = lambda g: 2 if np.array_equal(g.latent, second) else 1  # noqa: E731
    monkeypatch.setattr(module, "pieces", in_two)
    g = pipe.generate(path)
    assert g.reading == "sketch" and not np.array_equal(g.latent, second)
    monkeypatch.setattr(module, "pieces", lambda g: 3 - in_two(g))  # the first in two
    assert pipe.generate(path).reading == "outline"  # fewer pieces are allowed
    # ...and taken even where they draw the sketch worse: a garment is one sheet.
    worse = lambda v, f, p: 2.0 if len(f) == faces_of_second else 1.0  # noqa: E731
    monkeypatch.setattr(module, "drawing_misfit", worse)
    assert pipe.generate(path).reading == "outline"
    monkeypatch.setattr(module, "pieces", lambda g: 1)
    assert pipe.generate(path).reading == "sketch"  # in as many, the better drawing


def _crumpled_scrap(corner: np.ndarray, side: float = 0.1, cells: int = 10,
                    fold: float = 0.025) -> tuple[np.ndarray, np.ndarray]:
    """A square scrap of sheet (``test_topology.grid``) folded like an accordion (z up and
    down at every column of vertices): about five times its flat area until smoothed flat."""
    vertices, faces = grid(cells, cells)
    vertices[:, 2] = fold * (-1.0) ** vertices[:, 0]
    vertices[:, :2] *= side / cells
    return vertices + corner, faces


def test_a_crumpled_scrap_the_smoothing_flattens_is_dropped(pipe, monkeypatch):
    """The extractor keeps pieces of at least 1% of the area; a scrap of a second layer can
    hold that much crumpled and much less smoothed flat onto the sheet it doubles. The garment
    comes out in one piece, its sheet as it was."""
    from sketch2cloth import pipeline as module
    from sketch2cloth.geometry.topology import face_areas
    from sketch2cloth.pipeline import pieces

    code = pipe.info["train_codes"][0]
    sheet = pipe.mesh_from_latent(code)
    assert pieces(sheet) == 1
    front = sheet.vertices[np.argmax(sheet.vertices[:, 2])]
    sv, sf = _crumpled_scrap(front + [0.0, -0.2, 0.02])
    total = face_areas(sheet.vertices, sheet.faces).sum()
    assert face_areas(sv, sf).sum() > 1.2 * module.SCRAP_AREA * total  # kept by the extractor
    real = module.extract_open_surface(pipe.field(code), resolution=128,
                                       max_distance=module.OFF_SURFACE_CELLS)
    with_scrap = dataclasses.replace(
        real, vertices=np.concatenate([real.vertices, sv]),
        faces=np.concatenate([real.faces, sf + len(real.vertices)]))
    monkeypatch.setattr(module, "extract_open_surface", lambda *a, **k: with_scrap)
    out = pipe.mesh_from_latent(code)
    assert pieces(out) == 1
    assert len(out.faces) == len(sheet.faces)
    np.testing.assert_allclose(out.vertices, sheet.vertices)
    monkeypatch.setattr(module, "SCRAP_AREA", 0.0)
    assert pieces(pipe.mesh_from_latent(code)) == 2


def test_no_garment_has_an_opening_on_its_mirror_plane_as_short_as_the_pinholes_closed():
    from sketch2cloth.extract import repair
    from sketch2cloth.pipeline import MIRROR_HOLE_PERIMETER

    for family in FAMILIES:
        for seed in (1, 2):
            g = generate_garment(family, seed)
            centre = [r for r in repair.boundary_rings(g.faces)
                      if g.vertices[r, 0].min() < 0.0 < g.vertices[r, 0].max()]
            assert centre, family  # a neck, a waist or a hem
            shortest = min(repair.ring_perimeter(g.vertices, r) for r in centre)
            assert shortest > 1.5 * MIRROR_HOLE_PERIMETER, (family, seed)


def test_a_pinhole_on_the_mirror_plane_the_field_sees_open_is_closed(pipe, monkeypatch):
    """A decoder's field can leave a short loop where its two halves meet (the crotch of
    trousers) and see no cloth across it, as across a narrow cuff; on the mirror plane no
    garment has an opening that short, so it is closed (``MIRROR_HOLE_PERIMETER``)."""
    from sketch2cloth import pipeline as module
    from sketch2cloth.extract import repair

    code = pipe.info["train_codes"][0]
    sheet = pipe.mesh_from_latent(code)
    real = module.extract_open_surface(pipe.field(code), resolution=128,
                                       max_distance=module.OFF_SURFACE_CELLS,
                                       min_component_fraction=module.SCRAP_AREA)
    v = real.vertices
    rim = v[np.unique(np.concatenate(repair.boundary_rings(real.faces)))]
    middle = np.flatnonzero((np.abs(v[:, 0]) < 0.02) & (v[:, 2] > 0))  # the front's middle
    off_rim = np.linalg.norm(v[middle, None] - rim[None], axis=2).min(axis=1)
    centre = v[middle[np.argmax(off_rim)]]  # as far from every opening as the front allows
    near = (np.linalg.norm(v[real.faces] - centre, axis=2) < 0.02).any(axis=1)
    hv, hf, _ = repair.remove_unreferenced_vertices(v, real.faces[~near])
    holed = dataclasses.replace(real, vertices=hv, faces=hf)
    rings = repair.boundary_rings(hf)
    # one ring more than the field's own extraction (which may hold small holes of its own
    # that the repairs close: session 35's decoder's does)
    assert len(rings) == len(repair.boundary_rings(real.faces)) + 1
    smoothed = module.smooth(hv, hf)  # holes are told from openings smoothed
    hole = min(rings, key=lambda r: np.linalg.norm(smoothed[r].mean(axis=0) - centre))
    assert (module.TINY_HOLE_PERIMETER < repair.ring_perimeter(smoothed, hole)
            < module.MIRROR_HOLE_PERIMETER)
    assert smoothed[hole, 0].min() < 0.0 < smoothed[hole, 0].max()
    field = pipe.field

    def open_there(latent):  # the field sees no cloth within 0.04 of the hole's middle
        udf = field(latent)

        def bumped(points):
            d, g = udf(points)
            return d + np.maximum(0.0, 0.04 - np.linalg.norm(points - centre, axis=1)), g
        return bumped

    monkeypatch.setattr(module, "extract_open_surface", lambda *a, **k: holed)
    monkeypatch.setattr(pipe, "field", open_there)
    out = pipe.mesh_from_latent(code)
    assert len(boundary_loops(out.faces)) == len(boundary_loops(sheet.faces))
    monkeypatch.setattr(module, "MIRROR_HOLE_PERIMETER", 0.0)  # without the rule it stays
    assert len(boundary_loops(pipe.mesh_from_latent(code).faces)) == len(
        boundary_loops(sheet.faces)) + 1


@pytest.fixture(scope="module")
def wide_pants():
    """examples/wide_pants.png: the example pants doodle drawn twice as wide, as people draw
    pants (``benchmarks/make_examples.py``); the encoder reads it as a skirt."""
    return Path(__file__).resolve().parents[1] / "examples" / "wide_pants.png"


def test_pants_drawn_wide_come_out_with_legs_at_the_drawing_s_proportions(pipe, wide_pants,
                                                                          monkeypatch):
    """A sketch that draws two legs but reads as a garment without them (``LEG_KINDS``) is
    tried as the nearest training garments with legs; the one that draws the sketch best, at
    its proportions, is kept, with its code, and stretched to the sketch's box."""
    from sketch2cloth import pipeline as module
    from sketch2cloth.pipeline import prepare_sketch, stroke_box

    g = pipe.generate(wide_pants)
    assert g.reading == "legs" and pipe.kind(g.latent) == "trousers"
    prepared = prepare_sketch(wide_pants)
    # Its code is a training garment's, or the sketch's own read at the proportions of legs.
    tried = [*pipe.info["train_codes"],
             *(pipe.encode(module.at_aspect(prepared, a)) for a in module.LEG_ASPECTS)]
    assert min(np.abs(z - g.latent).max() for z in tried) == 0
    lower, upper = stroke_box(prepared)
    size = g.vertices[:, :2].max(axis=0) - g.vertices[:, :2].min(axis=0)
    # Beyond BOX_FIT_LIMITS; within 8%, since the mirrored warp (``warp.SYMMETRIC``) takes
    # the mean of the doodle's left and right sides, which reach their widest at other rows.
    np.testing.assert_allclose(size, upper - lower, rtol=0.08)
    assert max(g.box_scale[:2]) > module.BOX_FIT_LIMITS[1]
    assert connected_components(g.faces)[0] == 1 and len(boundary_loops(g.faces)) == 3
    assert g.reading_json()["from"] == "legs"
    fitted = pipe.fit(g, wide_pants)
    assert fitted.reading == "legs" and pipe.kind(fitted.latent) == "trousers"
    monkeypatch.setattr(module, "LEG_KINDS", ())
    plain = pipe.generate(wide_pants)
    assert plain.reading == "sketch" and pipe.kind(plain.latent) == "skirt"


def test_a_garment_with_legs_in_more_pieces_is_not_taken(pipe, wide_pants, monkeypatch):
    """The training garment with legs that draws the sketch best is taken only if it is in no
    more pieces than the encoder's garment: a garment is one sheet."""
    from sketch2cloth import pipeline as module

    assert pipe.generate(wide_pants).reading == "legs"
    legs = lambda g: 2 if pipe.kind(g.latent) in module.LEG_KINDS else 1  # noqa: E731
    monkeypatch.setattr(module, "pieces", legs)
    g = pipe.generate(wide_pants)
    assert g.reading == "sketch" and pipe.kind(g.latent) == "skirt"


def test_a_model_without_garments_with_legs_reads_drawn_legs_as_it_can(pipe, wide_pants):
    """A model trained on other families (its training ids name no trousers or shorts) has
    nothing with legs to try: the sketch is read as the encoder reads it."""
    info = {**pipe.info, "train_ids": [f"{i.split('_')[0]}_top" for i in pipe.info["train_ids"]]}
    other = Pipeline(pipe.model, info)
    g = other.generate(wide_pants)
    assert g.reading == "sketch" and other.kind(g.latent) == "top"


def test_candidates_with_legs_that_decode_to_no_surface_are_passed_over(pipe, wide_pants,
                                                                         monkeypatch):
    """A candidate whose field has no surface is skipped, not raised to the caller; with none
    left the encoder's garment stays."""
    from sketch2cloth import pipeline as module
    from sketch2cloth.extract.field import EmptySurfaceError

    extract = Pipeline.mesh_from_latent

    def no_coarse_surface(self, latent, resolution=128, *args, **kwargs):
        if resolution == module.FAMILY_RANK_RESOLUTION:
            raise EmptySurfaceError("every face was removed")
        return extract(self, latent, resolution, *args, **kwargs)

    monkeypatch.setattr(Pipeline, "mesh_from_latent", no_coarse_surface)
    g = pipe.generate(wide_pants)
    assert g.reading == "sketch" and pipe.kind(g.latent) == "skirt"


def test_a_garment_is_torn_when_its_kind_never_has_its_loops(pipe, sketches):
    """``Pipeline.torn``: a skirt has a waist and a hem; a hole punched into its cloth makes
    a third loop, which no skirt has."""
    g = pipe.generate(sketches["skirt"][0])
    assert pipe.kind(g.latent) == "skirt" and len(boundary_loops(g.faces)) == 2
    assert not pipe.torn(g)
    rim = np.unique(np.concatenate(boundary_loops(g.faces)))
    far = np.linalg.norm(g.vertices[:, None] - g.vertices[rim][None], axis=2).min(axis=1)
    centre = int(np.argmax(far))  # the vertex furthest from both openings
    holed = dataclasses.replace(g, faces=g.faces[~(g.faces == centre).any(axis=1)])
    assert len(boundary_loops(holed.faces)) == 3
    assert pipe.torn(holed)
    info = {**pipe.info, "train_ids": [f"{i.split('_')[0]}_top" for i in pipe.info["train_ids"]]}
    assert not Pipeline(pipe.model, info).torn(holed)  # a kind no family is: not judged


def test_a_whole_garment_with_legs_is_kept_over_a_torn_one_that_draws_a_little_better(
        pipe, wide_pants, monkeypatch):
    """Weighing the legs reading against the encoder's garment, a torn garment's misfit counts
    ``TORN_MISFIT_FACTOR`` times: whole legs that draw the sketch within that of a torn skirt
    are kept, and a whole skirt stays against legs that draw it only a little better."""
    from sketch2cloth import pipeline as module

    legs = lambda g: pipe.kind(g.latent) in module.LEG_KINDS  # noqa: E731
    monkeypatch.setattr(module, "shape_misfit", lambda g, prepared: 10.5 if legs(g) else 10.0)
    monkeypatch.setattr(Pipeline, "torn", lambda self, g: False)
    assert pipe.generate(wide_pants).reading == "sketch"  # 10.5 against 10: the skirt stays
    monkeypatch.setattr(Pipeline, "torn", lambda self, g: not legs(g))
    g = pipe.generate(wide_pants)
    assert g.reading == "legs" and pipe.kind(g.latent) in module.LEG_KINDS
    monkeypatch.setattr(module, "shape_misfit", lambda g, prepared: 9.5 if legs(g) else 10.0)
    monkeypatch.setattr(Pipeline, "torn", lambda self, g: legs(g))
    assert pipe.generate(wide_pants).reading == "sketch"  # torn legs: 10.45 against 10
    monkeypatch.setattr(module, "TORN_MISFIT_FACTOR", 1.0)
    assert pipe.generate(wide_pants).reading == "legs"


def test_a_torn_garment_gives_way_to_a_whole_one_of_its_kind_that_draws_it_nearly_as_well(
        pipe, sketches, monkeypatch):
    """A garment still torn after the other readings is tried as the training garments of its
    kind nearest its code (``WHOLE_CANDIDATES``); a whole one is kept if its misfit is below
    the torn garment's times ``TORN_MISFIT_FACTOR``, and stretched to the sketch's box."""
    from sketch2cloth import pipeline as module

    path = sketches["skirt"][0]
    assert pipe.generate(path).reading == "sketch"
    codes = pipe.info["train_codes"]
    trained = lambda g: bool((codes == g.latent).all(axis=1).any())  # noqa: E731
    monkeypatch.setattr(Pipeline, "torn", lambda self, g: not trained(g))
    monkeypatch.setattr(module, "shape_misfit", lambda g, p: 10.5 if trained(g) else 10.0)
    g = pipe.generate(path)
    assert g.reading == "whole" and trained(g) and pipe.kind(g.latent) == "skirt"
    assert g.reading_json()["from"] == "whole"
    lower, upper = module.stroke_box(prepare_sketch(path))
    size = g.vertices[:, :2].max(axis=0) - g.vertices[:, :2].min(axis=0)
    np.testing.assert_allclose(size, upper - lower, rtol=0.08)
    monkeypatch.setattr(module, "shape_misfit", lambda g, p: 11.5 if trained(g) else 10.0)
    assert pipe.generate(path).reading == "sketch"  # beyond the factor: the torn one stays
    monkeypatch.setattr(module, "shape_misfit", lambda g, p: 9.0 if trained(g) else 10.0)
    monkeypatch.setattr(Pipeline, "torn", lambda self, g: True)
    assert pipe.generate(path).reading == "sketch"  # torn candidates are no answer
    monkeypatch.setattr(Pipeline, "torn", lambda self, g: not trained(g))
    monkeypatch.setattr(module, "WHOLE_CANDIDATES", 0)
    assert pipe.generate(path).reading == "sketch"


@pytest.mark.skipif(not DOODLES.is_dir(), reason="shared/data/doodles-dev not present")
def test_pants_drawn_as_an_h_come_out_as_a_whole_garment_with_legs(pipe, monkeypatch):
    """The dev pants doodle drawn as an H (Quick, Draw!'s third pants drawing) reads as a
    chimera of a skirt and shorts with holes torn where they meet (six loops); the shorts
    its legs reading finds draw it nearly as well, whole."""
    from sketch2cloth import pipeline as module

    doodle = load_quickdraw(DOODLES / "pants.ndjson")[2]
    image = rasterize_strokes(doodle.strokes)
    g = pipe.generate(image)
    assert g.reading == "legs" and pipe.kind(g.latent) in module.LEG_KINDS
    assert len(boundary_loops(g.faces)) == 3 and connected_components(g.faces)[0] == 1
    monkeypatch.setattr(module, "TORN_MISFIT_FACTOR", 1.0)
    chimera = pipe.generate(image)
    assert chimera.reading == "sketch" and len(boundary_loops(chimera.faces)) > 3


def test_garments_read_right_are_not_tried_as_legs(pipe, sketches):
    """Pants read as pants, and garments without legs, are read once."""
    for family in ("trousers", "shorts", "skirt", "tshirt"):
        g = pipe.generate(sketches[family][0])
        assert g.reading == "sketch", family


def test_garments_read_right_are_not_tried_as_sleeves(pipe, sketches, monkeypatch):
    """Tops read as tops, and bottoms whose sketch draws no sleeves, are read once: no
    sleeved candidates are tried."""
    tried, real = [], Pipeline._try_instead

    def recording(self, garment, prepared, resolution, reading, *args, **kwargs):
        tried.append(reading)
        return real(self, garment, prepared, resolution, reading, *args, **kwargs)

    monkeypatch.setattr(Pipeline, "_try_instead", recording)
    for family in ("tshirt", "longsleeve", "jacket", "dress", "skirt", "tank"):
        g = pipe.generate(sketches[family][0])
        assert g.reading == "sketch", family
        assert "arms" not in tried, family


@pytest.fixture(scope="module")
def coat_doodle():
    """examples/coat_doodle.png: a coat drawn as a trapezoid with its sleeves hanging beside
    it (``benchmarks/make_examples.py``); the encoder reads it as a tank top."""
    return Path(__file__).resolve().parents[1] / "examples" / "coat_doodle.png"


@pytest.fixture(scope="module")
def sweater_hanging():
    """examples/sweater_hanging.png: a fresh long-sleeve top with its arms hanging 75 degrees
    low, drawn as a trapezoid (``benchmarks/make_examples.py``); the encoder reads it as a
    skirt."""
    return Path(__file__).resolve().parents[1] / "examples" / "sweater_hanging.png"


def _draws_sleeves(g) -> bool:
    from sketch2cloth.pipeline import draws
    from sketch2cloth.sketch.arms import read_arms

    return draws(read_arms, g)


def test_a_sweater_drawn_with_its_sleeves_hanging_comes_out_with_sleeves(pipe, sweater_hanging,
                                                                        monkeypatch):
    """A sketch that draws sleeves at both sides but reads as a garment without them
    (``ARM_KINDS``) is tried as the nearest training garments with sleeves whose own front
    sketch shows them; the one that draws the sketch best at its proportions is kept. (The
    sleeves are looked for on the decoder's own meshes: the silhouette warp can bend a
    skirt's hem into flaps where the drawing's sleeves hang.)"""
    from sketch2cloth import pipeline as module

    g = pipe.generate(sweater_hanging)
    assert g.reading == "arms" and pipe.kind(g.latent) in ("jacket", "longsleeve", "tshirt")
    assert _draws_sleeves(pipe.mesh_from_latent(g.latent)) and _draws_sleeves(g)
    assert min(np.abs(z - g.latent).max() for z in pipe.info["train_codes"]) == 0
    assert connected_components(g.faces)[0] == 1 and len(boundary_loops(g.faces)) == 4
    assert g.reading_json()["from"] == "arms"
    fitted = pipe.fit(g, sweater_hanging)
    assert fitted.reading == "arms" and _draws_sleeves(fitted)
    monkeypatch.setattr(module, "ARM_KINDS", ())
    monkeypatch.setattr(module, "WHOLE_CANDIDATES", 0)  # the encoder's skirt, torn or not
    plain = pipe.generate(sweater_hanging)
    assert plain.reading in ("sketch", "outline") and pipe.kind(plain.latent) == "skirt"
    skirt = pipe.mesh_from_latent(plain.latent)
    assert not _draws_sleeves(skirt)
    prepared = module.prepare_sketch(sweater_hanging)
    assert (module.shape_misfit(pipe.mesh_from_latent(g.latent), prepared)
            < module.shape_misfit(skirt, prepared))  # as the candidates are compared


def test_the_warp_is_dropped_where_it_would_lose_the_drawn_sleeves(pipe, sketches, monkeypatch):
    """A t-shirt drawn doodle-style with its arms hanging 55-70 degrees low (fresh seed 960000,
    as ``benchmarks/family_redraws.py --arm-angle 55,70`` draws its first): bent onto the
    drawing, its sleeves fold into the torso's outline, so the warp is dropped and the
    garment keeps them, as stretched. A t-shirt drawn as the training sketches are is bent."""
    from sketch2cloth import pipeline as module
    from sketch2cloth.render.contours import render_contours
    from sketch2cloth.sketch.augment import augment_sketch

    rng = np.random.default_rng(7)
    truth = generate_garment("tshirt", 960000, {"arm_angle_deg": float(rng.uniform(55, 70))})
    maps = render_contours(truth.vertices, truth.faces, azimuth_camera(0))
    drawing = augment_sketch(maps.outline, maps.interior, maps.mask, rng, p_doodle=1.0)
    kept = pipe.generate(drawing)
    assert kept.warp is None and _draws_sleeves(kept)
    monkeypatch.setattr(module, "WARP_KEEPS_PARTS", False)
    bent = pipe.generate(drawing)
    assert bent.warp is not None and not _draws_sleeves(bent)  # the premise
    np.testing.assert_allclose(bent.warp.invert(bent.vertices), kept.vertices, atol=1e-4)
    monkeypatch.undo()
    tee = pipe.generate(sketches["tshirt"][0])
    assert tee.warp is not None and _draws_sleeves(tee)


def test_sleeved_candidates_whose_own_sketch_shows_none_are_passed_over(pipe, sweater_hanging,
                                                                        monkeypatch):
    """A candidate is tried only if its own front sketch shows sleeves: with a reader that
    finds them on the drawing alone, the encoder's garment stays."""
    from sketch2cloth import pipeline as module
    from sketch2cloth.sketch.arms import read_arms

    drawing = module.prepare_sketch(sweater_hanging)
    monkeypatch.setattr(module, "read_arms",
                        lambda image: read_arms(image) if np.array_equal(image, drawing)
                        else None)
    monkeypatch.setattr(module, "WHOLE_CANDIDATES", 0)  # the encoder's skirt, torn or not
    g = pipe.generate(sweater_hanging)
    assert g.reading in ("sketch", "outline") and pipe.kind(g.latent) == "skirt"
    assert not _draws_sleeves(pipe.mesh_from_latent(g.latent))


def test_a_second_reading_may_not_drop_the_parts_the_sketch_draws(pipe, coat_doodle,
                                                                  wide_pants):
    """``_read_again`` keeps the outline's reading only if its garment keeps the sleeves or
    legs that the sketch draws and the first reading's garment shows."""
    from sketch2cloth.pipeline import prepare_sketch

    first_of = {}
    for code in pipe.info["train_codes"][:400]:
        first_of.setdefault(pipe.kind(code), code)
    mesh = {kind: pipe.mesh_from_latent(first_of[kind])
            for kind in ("jacket", "tshirt", "skirt", "trousers")}
    coat, pants = prepare_sketch(coat_doodle), prepare_sketch(wide_pants)
    loses = Pipeline._loses_drawn_parts
    assert loses(mesh["jacket"], mesh["skirt"], coat)
    assert not loses(mesh["skirt"], mesh["jacket"], coat)  # gaining them is allowed
    assert not loses(mesh["jacket"], mesh["tshirt"], coat)
    assert loses(mesh["trousers"], mesh["skirt"], pants)
    assert not loses(mesh["jacket"], mesh["skirt"], pants)  # the pants draw no sleeves


def test_a_rough_side_view_does_not_undo_the_front_drawn_with_it(pipe, monkeypatch):
    """A side view drawn tilted 12 degrees and half as deep again: fitted with the front held by
    weight alone the t-shirt's front moves 9 px; with the held view's limit it stays within
    ``HELD_VIEW_LIMIT`` of the front sketch's garment."""
    from sketch2cloth import pipeline
    from sketch2cloth.edit.contour import image_chamfer

    g = generate_garment("tshirt", 5)
    front_camera, side_camera = azimuth_camera(0), azimuth_camera(90)
    front = render_sketch(g.vertices, g.faces, front_camera)
    side = render_sketch(g.vertices, g.faces, side_camera)
    h, w = side.shape
    tilt = cv2.getRotationMatrix2D((w / 2, h / 2), 12, 1.0)
    tilt[0] *= [1.5, 1.0, 1.0]
    tilt[0, 2] -= 0.25 * w
    rough = cv2.warpAffine(side, tilt, (w, h), borderValue=255)
    alone = pipe.generate(front)
    drawn = render_sketch(alone.vertices, alone.faces, front_camera) < 128

    def front_moved() -> float:
        garment = pipe.generate(front, side=rough)
        assert garment.side.changed  # the depth followed the drawing as far as it could
        return image_chamfer(drawn, render_sketch(garment.vertices, garment.faces,
                                                  front_camera) < 128)

    assert front_moved() <= pipeline.HELD_VIEW_LIMIT
    monkeypatch.setattr(pipeline, "SIDE_SETTINGS",
                        dataclasses.replace(pipeline.SIDE_SETTINGS, hold_limit=None))
    assert front_moved() > 2 * pipeline.HELD_VIEW_LIMIT


def test_a_sketch_redrawn_at_an_aspect_keeps_its_lines_in_a_box_of_that_shape(sketches):
    from sketch2cloth.pipeline import at_aspect, prepare_sketch, stroke_box

    prepared = prepare_sketch(sketches["skirt"][0])
    for aspect in (0.5, 1.0, 2.0):
        lower, upper = stroke_box(at_aspect(prepared, aspect))
        width, height = upper - lower
        assert width / height == pytest.approx(aspect, rel=0.04)


def test_a_side_view_drawn_with_the_front_sets_the_depth_the_front_cannot_show(pipe):
    g = generate_garment("tshirt", 5)
    deep = g.vertices * np.array([1.0, 1.0, 1.25])  # deeper than any front sketch says
    front = render_sketch(deep, g.faces, azimuth_camera(0))
    side = render_sketch(deep, g.faces, azimuth_camera(90))
    page = np.full((300, 420), 255, np.uint8)  # drawn small, near a corner of its own page
    page[20:148, 30:158] = cv2.resize(side, (128, 128), interpolation=cv2.INTER_AREA)

    def chamfer_to_truth(garment):
        return chamfer((garment.vertices, garment.faces), (deep, g.faces),
                       rng=np.random.default_rng(0))

    alone = pipe.generate(front)
    both = pipe.generate(front, side=cv2.imencode(".png", page)[1].tobytes())
    assert alone.side is None and both.side is not None and both.side.changed
    assert "side" in both.timings and both.timings["total"] >= both.timings["side"]
    depth = np.ptp(deep[:, 2])
    miss_alone, miss_both = (abs(np.ptp(m.vertices[:, 2]) - depth) for m in (alone, both))
    assert miss_both < 0.5 * miss_alone
    assert chamfer_to_truth(both) < 0.5 * chamfer_to_truth(alone)
    assert both.reading == alone.reading and both.box_scale is not None
    assert len(boundary_loops(both.faces)) == len(boundary_loops(alone.faces))
    with pytest.raises(BlankSketchError, match="side view"):
        pipe.generate(front, side=np.full((200, 200), 255, np.uint8))


def test_exported_meshes_carry_smooth_normals_and_the_glb_shows_both_sides():
    """Outside the web app a garment must look as it does inside it: OBJ, GLB and PLY carry
    one unit normal per vertex, on the side the faces' winding says (a file without normals
    is shaded flat, faceted, by glTF viewers), and the GLB's cloth is double-sided (one sheet:
    culled back faces would leave no inside to see through a neckline). The mesh itself is
    the stored one, vertex for vertex."""
    import io
    import struct

    g = generate_garment("tshirt", 2)
    mesh = trimesh.Trimesh(g.vertices, g.faces, process=False)
    face_normals = mesh.face_normals
    for fmt in ("obj", "glb", "ply"):
        data = export_bytes(g.vertices, g.faces, fmt)
        back = trimesh.load(io.BytesIO(data), file_type=fmt, force="mesh", process=False)
        np.testing.assert_allclose(back.vertices, g.vertices, atol=1e-6)
        np.testing.assert_array_equal(back.faces, g.faces)
        if fmt == "obj":
            lines = data.decode().splitlines()
            normals = np.array([[float(v) for v in line.split()[1:]] for line in lines
                                if line.startswith("vn ")])
            assert not any(line.startswith(("mtllib", "usemtl")) for line in lines)
            assert all("//" in line for line in lines if line.startswith("f "))
        elif fmt == "glb":
            size = struct.unpack("<I", data[12:16])[0]
            gltf = json.loads(data[20:20 + size])
            assert "NORMAL" in gltf["meshes"][0]["primitives"][0]["attributes"]
            assert gltf["materials"][0]["doubleSided"] is True
            normals = back.vertex_normals  # read from the file's NORMAL accessor
        else:
            header = data[:data.index(b"end_header")].decode()
            assert all(f"property float {axis}" in header for axis in ("nx", "ny", "nz"))
            normals = np.asarray(back.metadata["_ply_raw"]["vertex"]["data"][["nx", "ny", "nz"]]
                                 .tolist())
        assert normals.shape == g.vertices.shape, fmt
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-3)
        # Each face's corners' normals lean the way its winding faces.
        agree = np.einsum("fcd,fd->fc", normals[g.faces], face_normals)
        assert (agree.mean(axis=1) > 0).mean() > 0.99, fmt
