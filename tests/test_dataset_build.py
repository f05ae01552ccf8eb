"""The data set builder: layout, resumability, sharding, ingestion of real meshes, the CLI."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from sketch2cloth.cli import main
from sketch2cloth.dataset.build import (
    GENERATOR_CHANGES,
    GENERATOR_VERSION,
    DatasetError,
    build_dataset,
    family_of,
    finished_ids,
    garment_id,
    garment_seed,
    guess_family,
    is_test,
    parse_shard,
    unpack_views,
    upgrade_dataset,
)
from sketch2cloth.dataset.samples import SampleSpec
from sketch2cloth.garments.families import FAMILIES
from sketch2cloth.garments.generate import generate_garment

REAL_DEV = Path(__file__).resolve().parents[2] / "shared" / "data" / "real-dev"


COUNT = 6
"""``built``'s garments: a t-shirt, a long sleeve, a tank, a jacket, a dress and a skirt, so
every generator version changed one of them at least."""


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds") / "d"
    report = build_dataset(root, count=COUNT, seed=11, workers=2, progress=False)
    return root, report


def test_layout_and_contents(built):
    root, report = built
    assert report.made == COUNT and not report.failed
    ids = sorted(finished_ids(root))
    assert ids == [garment_id(i) for i in range(COUNT)]
    recipe = json.loads((root / "dataset.json").read_text())
    assert recipe["seed"] == 11 and recipe["views"] == 36
    spec = SampleSpec()
    for gid in ids:
        g = root / "garments" / gid
        meta = json.loads((g / "meta.json").read_text())
        assert meta["family"] == gid.split("_", 1)[1]
        assert meta["stats"]["boundary_loops"] == meta["expected_boundary_loops"]
        points = np.load(g / "points.npy", mmap_mode="r")
        udf = np.load(g / "udf.npy", mmap_mode="r")
        assert points.shape == (spec.total, 3) and points.dtype == np.float16
        assert udf.shape == (spec.total,) and udf.dtype == np.float16
        assert np.abs(points).max() <= 1.0
        # Bands in order: the near band is within 0.05, the surface band on the surface.
        assert udf[: spec.near].max() <= 0.05 + 1e-3
        surface = udf[spec.near + spec.mid : spec.near + spec.mid + spec.surface]
        assert surface.max() < 1e-3
        views = unpack_views(np.load(g / "sketches.npy"))
        assert views.shape == (36, 3, 256, 256)
        # Every one of the 36 views sees the garment: outline strokes and a silhouette.
        assert views[:, 0].reshape(36, -1).sum(1).min() > 100
        assert views[:, 2].reshape(36, -1).sum(1).min() > 500
        assert not any(p.name.startswith(".tmp") for p in (root / "garments").iterdir())


def test_split_is_stable_and_about_ninety_ten(built):
    root, _ = built
    split = json.loads((root / "split.json").read_text())
    assert sorted(split["train"] + split["test"]) == sorted(finished_ids(root))
    ids = [garment_id(i) for i in range(2000)]
    frac = np.mean([is_test(i) for i in ids])
    assert 0.07 < frac < 0.13
    assert [is_test(i) for i in ids[:50]] == [is_test(i) for i in ids[:50]]


def test_resume_skips_finished_and_ignores_partial_garments(built, tmp_path):
    root, _ = built
    copy = tmp_path / "copy"
    shutil.copytree(root, copy)
    # A killed build leaves at most a temporary folder behind; it is not a finished garment.
    (copy / "garments" / ".tmp-000004_tshirt-999").mkdir()
    shutil.rmtree(copy / "garments" / garment_id(2))
    report = build_dataset(copy, count=COUNT + 1, seed=11, progress=False)
    assert report.skipped == COUNT - 1 and report.made == 2
    assert sorted(finished_ids(copy)) == [garment_id(i) for i in range(COUNT + 1)]
    # The rebuilt garment is bit-identical to the original.
    for name in ("points.npy", "udf.npy", "sketches.npy"):
        a = np.load(root / "garments" / garment_id(2) / name)
        b = np.load(copy / "garments" / garment_id(2) / name)
        assert np.array_equal(a, b), name


def test_a_different_recipe_in_the_same_folder_is_refused(built):
    root, _ = built
    with pytest.raises(DatasetError, match="seed"):
        build_dataset(root, count=4, seed=12, progress=False)


def test_a_set_made_by_an_older_generator_is_not_resumed(built, tmp_path):
    root, _ = built
    old = tmp_path / "old"
    old.mkdir()
    recipe = json.loads((root / "dataset.json").read_text())
    assert recipe["generator"] == GENERATOR_VERSION
    del recipe["generator"]  # how a set built before the version was recorded reads
    (old / "dataset.json").write_text(json.dumps(recipe))
    with pytest.raises(DatasetError, match="generator version 1"):
        build_dataset(old, count=4, seed=11, progress=False)
    assert not (old / "garments").exists()


@pytest.fixture(scope="module")
def built_before(tmp_path_factory):
    """``built``'s garments as the generator version before this one makes them."""
    root = tmp_path_factory.mktemp("ds") / "old"
    build_dataset(root, count=COUNT, seed=11, workers=2, progress=False,
                  generator=GENERATOR_VERSION - 1)
    return root


def _made_otherwise(gid: str, seed: int = 11) -> bool:
    """Whether this generator version makes the garment otherwise than the one before."""
    index = int(gid.split("_", 1)[0])
    a = generate_garment(family_of(index), garment_seed(seed, index), version=GENERATOR_VERSION)
    b = generate_garment(family_of(index), garment_seed(seed, index),
                         version=GENERATOR_VERSION - 1)
    return a.vertices.shape != b.vertices.shape or not np.allclose(a.vertices, b.vertices,
                                                                    atol=1e-6)


def _as_older_set(root: Path, copy: Path, relabel: bool = False) -> None:
    """``copy``: ``root``, each garment marked; ``relabel``: read as built by the version
    before this one (as a set of the old version whose garments did not change reads)."""
    shutil.copytree(root, copy)
    if relabel:
        recipe = json.loads((copy / "dataset.json").read_text())
        recipe["generator"] = GENERATOR_VERSION - 1
        (copy / "dataset.json").write_text(json.dumps(recipe))
    for gid in finished_ids(copy):
        (copy / "garments" / gid / "kept").touch()


def test_building_an_older_generator_s_set_and_resuming_it(built, built_before):
    recipe = json.loads((built_before / "dataset.json").read_text())
    assert recipe["generator"] == GENERATOR_VERSION - 1
    root, _ = built
    assert sorted(finished_ids(built_before)) == sorted(finished_ids(root))
    # Resumed only as the version it was built with, and the error says how.
    with pytest.raises(DatasetError, match=f"--generator {GENERATOR_VERSION - 1}"):
        build_dataset(built_before, count=COUNT + 1, seed=11, progress=False)
    with pytest.raises(DatasetError, match="--generator must be one of"):
        build_dataset(built_before, count=COUNT + 1, seed=11, progress=False, generator=1)
    assert main(["dataset", "build", "--out", str(built_before), "--count", str(COUNT + 1),
                 "--seed", "11", "--generator", "1", "--quiet"]) == 2


def test_a_generator_s_unchanged_garments_are_kept_by_an_upgrade(built, tmp_path):
    root, _ = built
    old = tmp_path / "old"
    _as_older_set(root, old, relabel=True)  # this version's garments, read as the old one's
    report = upgrade_dataset(old, progress=False)
    changed = [g for g in finished_ids(old)
               if g.split("_", 1)[1] in GENERATOR_CHANGES[GENERATOR_VERSION]]
    # Every garment of a changed family was looked at, and none made otherwise.
    assert report.rebuilt == 0 and report.kept == len(changed) >= 1 and not report.failed
    for gid in finished_ids(old):
        assert (old / "garments" / gid / "kept").exists(), gid
    assert json.loads((old / "dataset.json").read_text())["generator"] == GENERATOR_VERSION


def test_upgrade_builds_only_the_changed_garments_again(built, built_before, tmp_path):
    root, _ = built
    old = tmp_path / "old"
    _as_older_set(built_before, old)
    changed = set(GENERATOR_CHANGES[GENERATOR_VERSION])
    report = upgrade_dataset(old, progress=False)
    assert report.from_version == GENERATOR_VERSION - 1 and report.to_version == GENERATOR_VERSION
    assert set(report.families) == changed and not report.failed
    ids = sorted(finished_ids(old))
    assert ids == sorted(finished_ids(root))
    looked_at = [g for g in ids if g.split("_", 1)[1] in changed]
    rebuilt = [g for g in looked_at if _made_otherwise(g)]
    # The garments of the families left alone are not even looked at.
    assert report.rebuilt == len(rebuilt) >= 1 and report.kept == len(looked_at) - len(rebuilt)
    for gid in ids:
        folder = old / "garments" / gid
        assert (folder / "kept").exists() == (gid not in rebuilt), gid
        # Rebuilt or kept, every garment is what a fresh build of this version makes.
        for name in ("udf.npy", "sketches.npy", "boundary_udf.npy"):
            assert np.array_equal(np.load(folder / name),
                                  np.load(root / "garments" / gid / name)), (gid, name)
    recipe = json.loads((old / "dataset.json").read_text())
    assert recipe["generator"] == GENERATOR_VERSION and "upgrading" not in recipe
    # Now it grows as a set of this version does, and a second upgrade has nothing to do.
    assert build_dataset(old, count=COUNT + 1, seed=11, progress=False).made == 1
    again = upgrade_dataset(old, progress=False)
    assert again.rebuilt == 0 and again.families == []


def test_an_interrupted_upgrade_finishes_when_run_again(built, built_before, tmp_path,
                                                        monkeypatch):
    import sketch2cloth.dataset.build as build_module

    root, _ = built
    old = tmp_path / "old"
    _as_older_set(built_before, old)
    real = build_module.build_procedural
    calls = []

    def killed_after_one(*args, **kwargs):
        if calls:
            raise KeyboardInterrupt
        calls.append(args)
        return real(*args, **kwargs)

    monkeypatch.setattr(build_module, "build_procedural", killed_after_one)
    with pytest.raises(KeyboardInterrupt):
        upgrade_dataset(old, progress=False)
    recipe = json.loads((old / "dataset.json").read_text())
    assert recipe["upgrading"]["ids"] and len(finished_ids(old)) < len(finished_ids(root))
    # Run again, it builds the rest and clears the record.
    monkeypatch.setattr(build_module, "build_procedural", real)
    report = upgrade_dataset(old, progress=False)
    assert report.rebuilt == len(recipe["upgrading"]["ids"]) - 1
    assert sorted(finished_ids(old)) == sorted(finished_ids(root))
    assert "upgrading" not in json.loads((old / "dataset.json").read_text())


def test_an_upgrade_killed_while_removing_builds_every_changed_garment_again(
        built, built_before, tmp_path, monkeypatch):
    import sketch2cloth.dataset.build as build_module

    root, _ = built
    old = tmp_path / "old"
    _as_older_set(built_before, old)
    real_rmtree = shutil.rmtree

    def killed_at_the_first_removal(path, *args, **kwargs):
        if ".stale-" in str(path) and not kwargs.get("ignore_errors"):
            raise KeyboardInterrupt
        return real_rmtree(path, *args, **kwargs)

    monkeypatch.setattr(build_module.shutil, "rmtree", killed_at_the_first_removal)
    with pytest.raises(KeyboardInterrupt):
        upgrade_dataset(old, progress=False)
    monkeypatch.setattr(build_module.shutil, "rmtree", real_rmtree)
    report = upgrade_dataset(old, progress=False)
    changed = set(GENERATOR_CHANGES[GENERATOR_VERSION])
    rebuilt = [g for g in finished_ids(root)
               if g.split("_", 1)[1] in changed and _made_otherwise(g)]
    assert report.rebuilt == len(rebuilt)
    # None of the old garments survived the interruption.
    for gid in rebuilt:
        assert not (old / "garments" / gid / "kept").exists(), gid
    assert sorted(finished_ids(old)) == sorted(finished_ids(root))


def test_upgrade_refuses_a_newer_set_and_a_folder_that_is_not_one(built, tmp_path):
    root, _ = built
    newer = tmp_path / "newer"
    newer.mkdir()
    recipe = json.loads((root / "dataset.json").read_text())
    (newer / "dataset.json").write_text(json.dumps({**recipe, "generator": GENERATOR_VERSION + 1}))
    with pytest.raises(DatasetError, match="cannot go back"):
        upgrade_dataset(newer, progress=False)
    with pytest.raises(DatasetError, match="not a data set folder"):
        upgrade_dataset(tmp_path / "nothing", progress=False)
    assert main(["dataset", "upgrade", str(tmp_path / "nothing")]) == 2


def test_shards_together_make_the_single_build(built, tmp_path):
    root, _ = built
    shard_root = tmp_path / "sharded"
    a = build_dataset(shard_root, count=COUNT, seed=11, shard=(0, 2), progress=False)
    b = build_dataset(shard_root, count=COUNT, seed=11, shard=(1, 2), progress=False)
    assert a.made == COUNT // 2 and b.made == COUNT // 2
    assert finished_ids(shard_root) == finished_ids(root)
    gid = garment_id(3)
    assert np.array_equal(np.load(root / "garments" / gid / "udf.npy"),
                          np.load(shard_root / "garments" / gid / "udf.npy"))


def test_families_take_turns():
    assert {garment_id(i).split("_", 1)[1] for i in range(len(FAMILIES))} == set(FAMILIES)


def test_ingest_meshes_with_bad_files_reported(tmp_path):
    meshes = tmp_path / "meshes"
    meshes.mkdir()
    generate_garment("skirt", 3).save(meshes, "my_skirt")
    (meshes / "broken.obj").write_text("this is not a mesh\n")
    (meshes / "notes.txt").write_text("ignored: not a mesh file\n")
    if REAL_DEV.is_dir():
        shutil.copy(REAL_DEV / "gpg_tee_sim.obj", meshes / "gpg_tee_sim.obj")
    out = tmp_path / "out"
    report = build_dataset(out, meshes=meshes, progress=False)
    assert [name for name, _ in report.failed] == [str(meshes / "broken.obj")]
    ids = finished_ids(out)
    assert "mesh_my_skirt" in ids
    meta = json.loads((out / "garments" / "mesh_my_skirt" / "meta.json").read_text())
    assert meta["family"] == "skirt" and meta["stats"]["boundary_loops"] == 2
    if REAL_DEV.is_dir():
        assert "mesh_gpg_tee_sim" in ids
        v = np.load(out / "garments" / "mesh_gpg_tee_sim" / "points.npy")
        assert v.shape == (120_000, 3)


def test_guess_family_from_file_names():
    assert guess_family("garmentcode_t-shirt") == "tshirt"
    assert guess_family("TShirtNoCoat") == "tshirt"
    assert guess_family("ShortPants") == "shorts"
    assert guess_family("ShirtNoCoat") == "longsleeve"
    assert guess_family("LongCoat") == "jacket"
    assert guess_family("LongPants") == "trousers"
    assert guess_family("garmentcode_dress_fitted_circle") == "dress"
    assert guess_family("scan_0042") == "unknown"


def test_cli_build_and_errors(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["dataset", "build", "--out", str(out), "--count", "1", "--quiet"]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["made"] == 1 and line["garments_per_second"] > 0
    assert main(["dataset", "build", "--out", str(out), "--count", "1", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out.strip())["already_done"] == 1
    assert main(["dataset", "build", "--out", str(out), "--count", "2", "--shard", "2/2"]) == 2
    assert "--shard" in capsys.readouterr().err
    assert main(["dataset", "build", "--out", str(tmp_path / "x")]) == 2
    assert "nothing to build" in capsys.readouterr().err
    # --rim-band adds the rim band to the set built without it; then it is part of the recipe.
    from sketch2cloth.dataset.build import RIM_FILES

    assert main(["dataset", "build", "--out", str(out), "--count", "1", "--quiet",
                 "--rim-band", "300"]) == 0
    capsys.readouterr()
    recipe = json.loads((out / "dataset.json").read_text())
    assert recipe["samples"]["rim"] == 300 and recipe["samples"]["rim_width"] == 0.15
    gid = sorted(finished_ids(out))[0]
    assert np.load(out / "garments" / gid / RIM_FILES[0]).shape == (300, 3)
    # Resuming without the flag is refused, with what to do.
    assert main(["dataset", "build", "--out", str(out), "--count", "1", "--quiet"]) == 2
    assert "same settings" in capsys.readouterr().err
    assert main(["dataset", "build", "--out", str(tmp_path / "y"), "--count", "1",
                 "--rim-band", "-5"]) == 2
    assert "--rim-band" in capsys.readouterr().err


def test_parse_shard():
    assert parse_shard("3/8") == (3, 8)
    for bad in ("8/8", "a/b", "1", "-1/2"):
        with pytest.raises(DatasetError):
            parse_shard(bad)


def test_preview_contact_sheet(built, tmp_path):
    import cv2

    root, _ = built
    png = tmp_path / "p.png"
    assert main(["dataset", "preview", str(root), "--out", str(png), "--limit", "2"]) == 0
    img = cv2.imread(str(png))
    assert img is not None and img.shape[0] > 256 and (img < 128).any()


def test_a_set_built_before_the_boundary_band_is_upgraded_in_place(tmp_path):
    """Building again on an older set (no boundary or rim band in dataset.json or the
    garments) adds the bands without rebuilding the garments; training refuses a
    half-upgraded set."""
    from sketch2cloth.dataset.build import BOUNDARY_FILES, RIM_FILES
    from sketch2cloth.train.data import TrainDataError, load_garments

    spec = SampleSpec(near=100, mid=100, surface=100, uniform=100, boundary=200, rim=150)
    root = tmp_path / "old"
    build_dataset(root, count=3, seed=5, spec=spec, progress=False)
    # Make it look like a set of an earlier release.
    recipe = json.loads((root / "dataset.json").read_text())
    for key in ("boundary", "boundary_width", "rim", "rim_width"):
        recipe["samples"].pop(key)
    (root / "dataset.json").write_text(json.dumps(recipe))
    stored = {}
    for gid in finished_ids(root):
        for name in (*BOUNDARY_FILES, *RIM_FILES):
            stored[gid, name] = np.load(root / "garments" / gid / name)
            (root / "garments" / gid / name).unlink()
    assert len(load_garments(root, split="train").band_bounds) == 4  # still trains as it was
    report = build_dataset(root, count=3, seed=5, spec=spec, progress=False)
    assert report.made == 0 and report.skipped == 3
    recipe = json.loads((root / "dataset.json").read_text())
    assert recipe["samples"]["boundary"] == 200 and recipe["samples"]["boundary_width"] == 0.06
    assert recipe["samples"]["rim"] == 150 and recipe["samples"]["rim_width"] == 0.15
    for (gid, name), array in stored.items():  # the same points a fresh build writes
        assert np.array_equal(np.load(root / "garments" / gid / name), array)
    # The rim band is read as the end of the boundary band.
    train = load_garments(root, split="train")
    assert train.band_bounds[-1] == (400, 750) and train.points.shape[1] == 750
    rim = np.load(root / "garments" / train.ids[0] / RIM_FILES[0])
    assert np.array_equal(train.points[0, 600:].numpy(), rim)
    # A garment that lost a band is named, with what to run.
    gid = train.ids[0]
    (root / "garments" / gid / RIM_FILES[1]).unlink()
    with pytest.raises(TrainDataError, match=f"{gid} has no rim band.*dataset build"):
        load_garments(root, split="train")
    (root / "garments" / gid / BOUNDARY_FILES[0]).unlink()
    with pytest.raises(TrainDataError, match=f"{gid} has no boundary band.*dataset build"):
        load_garments(root, split="train")
