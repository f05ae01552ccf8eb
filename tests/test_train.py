"""Training: draws, the schedule, overfitting two garments, exact resume, the command's flags,
and two processes under torchrun."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from sketch2cloth.dataset.build import build_dataset, write_split
from sketch2cloth.dataset.samples import SampleSpec
from sketch2cloth.model import ModelConfig
from sketch2cloth.model.checkpoint import combine_encoders, load_checkpoint, load_model
from sketch2cloth.model.decoders import GridDecoder
from sketch2cloth.model.losses import udf_objective
from sketch2cloth.train.data import (
    FRONT_VIEWS,
    PointSampler,
    SketchSamples,
    TrainDataError,
    clean_sketch,
    draw_generator,
    draw_rng,
    load_garments,
    sample_view,
    training_sketch,
)
from sketch2cloth.train.schedule import StepSchedule, stage_gamma, step_lr
from sketch2cloth.train.trainer import (
    ANCHOR_VIEWS,
    AutoDecoder,
    TrainConfig,
    Trainer,
    TrainError,
    add_train_arguments,
    config_from_args,
    train,
)

SPEC = SampleSpec(near=800, mid=400, surface=400, uniform=400, boundary=400, rim=200)
TINY = ModelConfig(latent_dim=32, grid_channels=(32, 16, 8), grid_mlp_hidden=32,
                   encoder_widths=(8, 16, 16, 32), encoder_blocks=(1, 1, 1, 1))


@pytest.fixture(autouse=True)
def _one_thread():
    """One torch thread: on a shared two-core machine two threads can wait for each other."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """Six garments (five train, one test) with 2,000 UDF samples each."""
    root = tmp_path_factory.mktemp("data") / "ds"
    report = build_dataset(root, count=6, seed=4, spec=SPEC, progress=False)
    assert report.made == 6 and report.split["test"]
    return root


@pytest.fixture(scope="module")
def garments(dataset):
    return load_garments(dataset)


def tiny_config(dataset: Path, out: Path, **kw) -> TrainConfig:
    settings = {"stages": ("decoder", "encoder"), "epochs": {"decoder": 2, "encoder": 2},
                "batch_size": 2, "points_per_shape": 256, "val_every": 1, "log_every": 1,
                "progress": False, "model": TINY, "device": "cpu", "threads": 1}
    settings.update(kw)
    return TrainConfig(data=dataset, out=out, **settings)


@pytest.fixture(scope="module")
def trained(dataset, tmp_path_factory) -> Path:
    """The model file of a small run through the decoder and encoder stages (read only)."""
    run = tmp_path_factory.mktemp("trained")
    train(tiny_config(dataset, run, stages=("decoder", "encoder"),
                      epochs={"decoder": 2, "encoder": 1}))
    return run / "model.pt"


def cli_config(*flags: str) -> TrainConfig:
    """The TrainConfig ``sketch2cloth train --data d --out r FLAGS`` makes."""
    parser = argparse.ArgumentParser()
    add_train_arguments(parser)
    return config_from_args(parser.parse_args(["--data", "d", "--out", "r", *flags]))


def changed_networks(before: dict, after: dict) -> set[str]:
    """The networks ("encoder", "decoder") with a weight that differs between two model files."""
    return {name.split(".", 1)[0] for name, value in before["model"].items()
            if not torch.equal(value, after["model"][name])}


def first_training_garments(dataset: Path, out: Path, n: int) -> Path:
    """A data set folder ``out`` of ``dataset``'s first n training garments (linked)."""
    (out / "garments").mkdir(parents=True)
    shutil.copy(dataset / "dataset.json", out / "dataset.json")
    for gid in json.loads((dataset / "split.json").read_text())["train"][:n]:
        (out / "garments" / gid).symlink_to(dataset / "garments" / gid)
    write_split(out)
    return out


@torch.no_grad()
def encoder_anchors(model_path: Path, dataset: Path) -> torch.Tensor:
    """(N, L) a model's encoder code per training garment, averaged over ANCHOR_VIEWS."""
    model, _ = load_model(model_path)
    data = load_garments(dataset)
    return sum(model.encode(torch.stack([torch.from_numpy(clean_sketch(s, view))
                                         for s in data.sketches])[:, None])
               for view in ANCHOR_VIEWS) / len(ANCHOR_VIEWS)


def step_losses(run: Path) -> list[tuple[str, int, float]]:
    lines = [json.loads(x) for x in (run / "log.jsonl").read_text().splitlines()]
    return [(r["stage"], r["step"], r["loss"]) for r in lines if r["event"] == "step"]


# --------------------------------------------------------------------------------------------
# Data


def test_load_garments_layout(garments, dataset):
    n = SPEC.total + SPEC.boundary + SPEC.rim
    assert len(garments) == 5 and garments.points.shape == (5, n, 3)
    assert garments.points.dtype == torch.float16 and garments.udf.shape == (5, n)
    assert garments.band_bounds == ((0, 800), (800, 1200), (1200, 1600), (1600, 2000),
                                    (2000, 2600))
    # The boundary band comes last, within its width of the garment, then the rim band
    # (read as part of it), within the rim band's width.
    assert garments.udf[:, 2000:2400].float().max() <= SPEC.boundary_width + 1e-3
    assert garments.udf[:, 2400:].float().max() <= SPEC.rim_width + 0.05
    assert garments.sketches[0].shape == (36, 3, 256, 32)
    assert len(load_garments(dataset, split="test")) == 1
    with pytest.raises(TrainDataError, match="split"):
        load_garments(dataset, split="validation")
    with pytest.raises(TrainDataError, match="no split.json"):
        load_garments(dataset / "garments")


def test_point_sampler_bands_and_determinism(garments):
    sampler = PointSampler(garments.band_bounds, 1000)
    # The boundary band takes its share; the paper's bands share the rest as before.
    assert sampler.counts == (425, 170, 170, 85, 150)
    assert PointSampler(garments.band_bounds[:4], 1000).counts == (500, 200, 200, 100)
    rows = torch.tensor([3, 0])
    points, udf, uniform = sampler.sample(garments, rows, draw_generator(1, 2))
    assert points.shape == (2, 1000, 3) and points.dtype == torch.float32
    assert udf.shape == (2, 1000) and uniform.shape == (2, 1000)
    assert uniform.sum(dim=1).tolist() == [85, 85] and uniform[:, 765:850].all()
    boundary = sampler.boundary_mask(2)
    assert boundary.shape == (2, 1000) and boundary[:, 850:].all() and not boundary[:, :850].any()
    # Near points are within the near band's width; surface points on the surface.
    assert udf[:, :425].max() <= 0.05 + 1e-3 and udf[:, 595:765].max() < 1e-3
    assert udf[:, 850:].max() <= SPEC.rim_width + 0.05
    # Each row comes from its own garment: its points are among that garment's samples.
    g3 = garments.points[3].float()
    assert torch.cdist(points[0, :20], g3).min(dim=1).values.max() == 0
    again = sampler.sample(garments, rows, draw_generator(1, 2))
    assert torch.equal(again[0], points)
    other = sampler.sample(garments, rows, draw_generator(1, 3))
    assert not torch.equal(other[0], points)
    with pytest.raises(TrainDataError, match="share"):
        PointSampler(garments.band_bounds, 1000, mix=(1.0, 1.0))


def test_views_are_mostly_front():
    rng = np.random.default_rng(0)
    views = np.array([sample_view(rng) for _ in range(4000)])
    front = np.isin(views, FRONT_VIEWS).mean()
    assert 0.85 <= front <= 0.9  # 85% drawn near the front, plus the random ones that land there
    counts = np.bincount(views, minlength=36)
    assert counts.argmax() == 0 and (counts > 0).sum() == 36


def test_training_sketches_deterministic_and_independent_of_workers(garments):
    a = training_sketch(garments.sketches[0], draw_rng(5, 1))
    b = training_sketch(garments.sketches[0], draw_rng(5, 1))
    assert a.shape == (256, 256) and a.dtype == np.float32
    assert 0.0 <= a.min() and a.max() <= 1.0 and 50 < (a > 0.5).sum() < 0.3 * a.size
    assert np.array_equal(a, b)
    samples = SketchSamples(garments)
    keys = [[(1, 0, 2, 0, 0), (4, 0, 2, 0, 1)], [(0, 0, 2, 0, 2)]]
    main = list(torch.utils.data.DataLoader(samples, batch_sampler=keys))
    worker = list(torch.utils.data.DataLoader(samples, batch_sampler=keys, num_workers=1))
    for (s0, g0), (s1, g1) in zip(main, worker, strict=True):
        assert s0.shape[1:] == (1, 256, 256) and torch.equal(s0, s1) and torch.equal(g0, g1)


# --------------------------------------------------------------------------------------------
# Schedule


def test_schedule_values():
    assert step_lr(1.0, 0, 500) == pytest.approx(5e-4)
    assert step_lr(1.0, 499, 500) == pytest.approx(5e-4)
    assert step_lr(0.1, 500, 500) == pytest.approx(2.5e-5)
    assert step_lr(1.0, 1999, 500) == pytest.approx(5e-4 / 8)
    assert stage_gamma(60) == 15 and stage_gamma(3) == 1 and stage_gamma(1) == 1
    schedule = StepSchedule.for_stage("finetune", 8)
    params = [torch.nn.Parameter(torch.zeros(1)), torch.nn.Parameter(torch.zeros(1))]
    opt = torch.optim.Adam([{"name": "encoder", "params": [params[0]]},
                            {"name": "decoder", "params": [params[1]]}])
    rates = schedule.apply(opt, 3)  # gamma = 2: one halving
    assert rates == pytest.approx({"encoder": 5e-5, "decoder": 2.5e-5})
    assert [g["lr"] for g in opt.param_groups] == pytest.approx([5e-5, 2.5e-5])


# --------------------------------------------------------------------------------------------
# Fitting and the trainer


def test_auto_decoder_overfits_two_garments(garments):
    torch.manual_seed(0)
    decoder = GridDecoder(32, (32, 16, 8), mlp_hidden=32)
    codes = torch.nn.Embedding(2, 32)
    torch.nn.init.normal_(codes.weight, 0.0, 0.01)
    module = AutoDecoder(decoder, codes)
    opt = torch.optim.Adam([{"params": decoder.parameters(), "lr": 2e-3},
                            {"params": codes.parameters(), "lr": 1e-2}])
    sampler = PointSampler(garments.band_bounds[:4], 1024)  # the paper's bands
    rows = torch.tensor([0, 1])
    losses = []
    for step in range(600):
        points, target, uniform = sampler.sample(garments, rows, draw_generator(0, step))
        pred, z = module(rows, points)
        loss, parts = udf_objective(pred, target, uniform, z)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(parts["l1"])
    first, last = losses[0], np.mean(losses[-10:])
    assert last < first / 8, (first, last)


def test_resume_repeats_the_uninterrupted_run(dataset, tmp_path):
    full = tmp_path / "full"
    result = train(tiny_config(dataset, full))
    assert result.finished and result.done == ["decoder", "encoder"]
    reference = step_losses(full)
    assert len(reference) == 8  # 2 stages x 2 epochs x (5 garments // 2) steps

    cut = tmp_path / "cut"
    first = train(tiny_config(dataset, cut, max_steps=3))
    assert not first.finished and first.steps == 3
    saved = load_checkpoint(cut / "checkpoint.pt")["extra"]["progress"]
    assert (saved["stage"], saved["epoch"], saved["batch"], saved["step"]) == ("decoder", 1, 1, 3)
    with pytest.raises(TrainError, match="--resume"):
        train(tiny_config(dataset, cut))
    second = train(tiny_config(dataset, cut, resume=True, max_steps=2))  # into the encoder
    assert not second.finished and second.done == ["decoder"]
    third = train(tiny_config(dataset, cut, resume=True))
    assert third.finished and third.steps == 3
    assert step_losses(cut) == reference  # the same losses, bit for bit

    model, info = load_model(cut / "model.pt")
    ref_model, ref_info = load_model(full / "model.pt")
    assert [h["final_loss"] for h in info["training"]["stages"]] == [
        h["final_loss"] for h in ref_info["training"]["stages"]]
    for a, b in zip(model.state_dict().values(), ref_model.state_dict().values(), strict=True):
        assert torch.equal(a, b)
    assert info["training"]["done"] == ["decoder", "encoder"]
    assert info["training"]["stages"][0]["val"]["fit_l1"] > 0
    assert "val_l1" in info["training"]["stages"][1]["val"]

    with pytest.raises(TrainError, match="already done"):
        train(tiny_config(dataset, cut))
    finetune = train(tiny_config(dataset, cut, stages=("finetune",), epochs={"finetune": 1}))
    assert finetune.finished and finetune.done == ["decoder", "encoder", "finetune"]
    assert "val_l1" in finetune.last_val


def test_init_from_fits_codes_for_new_garments_with_the_decoder_frozen(dataset, tmp_path):
    # A smaller data set (the first three training garments) trains the model to start from.
    ids = json.loads((dataset / "split.json").read_text())["train"]
    small = first_training_garments(dataset, tmp_path / "small", 3)
    base = tmp_path / "base"
    # Long enough for the tiny decoder to draw its codes: 8 epochs of 256 points a garment left
    # a field the codes hardly moved (a fit 0.0770 that 30 epochs of codes changed by 1e-8).
    train(tiny_config(small, base, stages=("decoder",), epochs={"decoder": 30},
                      points_per_shape=1024))
    before = load_checkpoint(base / "model.pt")
    known = before["extra"]["codes"]

    grown = tmp_path / "grown"
    result = train(tiny_config(dataset, grown, stages=("decoder",), init_from=base / "model.pt",
                               freeze_decoder=True, epochs={"decoder": 20},
                               points_per_shape=1024))
    assert result.finished
    after = load_checkpoint(grown / "model.pt")
    assert after["extra"]["train_ids"] == ids
    # The model card can tell what the grown model started from.
    assert after["training"]["init_from"]["model"] == str(base / "model.pt")
    assert after["training"]["init_from"]["training"]["stages"] == before["training"]["stages"]
    for name, value in before["model"].items():  # the decoder did not move
        if name.startswith("decoder."):
            assert torch.equal(value, after["model"][name]), name
    codes = after["extra"]["codes"]
    assert codes.shape == (len(ids), known.shape[1])
    mean = known.mean(dim=0)
    for k in range(3, len(ids)):  # the new garments' codes left the mean they started at
        assert not torch.allclose(codes[k], mean)
    log = [json.loads(x) for x in (grown / "log.jsonl").read_text().splitlines()]
    note = next(r for r in log if r["event"] == "init_from")
    assert (note["known_codes"], note["new_codes"]) == (3, len(ids) - 3)
    # The codes fit the frozen decoder: the fit on the training garments got better (by
    # 3e-5-4e-5 here; float noise on this fit is about 1e-8).
    fits = [r["fit_l1"] for r in log if r["event"] == "val"]
    assert fits[-1] < fits[0] - 1e-5, fits

    # The encoder stage follows on the grown run as on any other.
    encoder = train(tiny_config(dataset, grown, stages=("encoder",), epochs={"encoder": 1}))
    assert encoder.done == ["decoder", "encoder"]

    with pytest.raises(TrainError, match="not a model file"):
        train(tiny_config(dataset, tmp_path / "x", init_from=tmp_path / "missing.pt"))


def test_new_codes_only_fits_the_new_garments_and_keeps_every_known_code(dataset, tmp_path):
    # A model trained (decoder and encoder) on the first three training garments.
    ids = json.loads((dataset / "split.json").read_text())["train"]
    small = first_training_garments(dataset, tmp_path / "small", 3)
    base = tmp_path / "base"
    # 30 epochs: shorter runs leave the tiny decoder blind to the code (its output moves by 1e-8
    # when a code does), and a fit could not show.
    train(tiny_config(small, base, epochs={"decoder": 30, "encoder": 1}))
    before = load_checkpoint(base / "model.pt")
    anchors = encoder_anchors(base / "model.pt", dataset)

    # Zero epochs: the new codes start at the encoder's codes for their front sketches.
    start = tmp_path / "start"
    train(tiny_config(dataset, start, stages=("decoder",), init_from=base / "model.pt",
                      new_codes_only=True, epochs={"decoder": 0}))
    codes = load_checkpoint(start / "model.pt")["extra"]["codes"]
    assert torch.allclose(codes[3:], anchors[3:], atol=1e-5)

    grown = tmp_path / "grown"
    result = train(tiny_config(dataset, grown, stages=("decoder",), init_from=base / "model.pt",
                               new_codes_only=True, epochs={"decoder": 6}))
    assert result.finished
    after = load_checkpoint(grown / "model.pt")
    assert changed_networks(before, after) == set()  # the decoder is frozen
    codes = after["extra"]["codes"]
    assert torch.equal(codes[:3], before["extra"]["codes"])  # the known codes are kept
    assert all(not torch.allclose(codes[k], anchors[k]) for k in range(3, len(ids)))
    log = [json.loads(x) for x in (grown / "log.jsonl").read_text().splitlines()]
    note = next(r for r in log if r["event"] == "init_from")
    assert (note["known_codes"], note["new_codes"], note["new_codes_start"]) == (
        3, len(ids) - 3, "encoder")
    # Only the two new garments are drawn: one batch of two an epoch.
    assert result.steps == 6
    fits = [r["fit_l1"] for r in log if r["event"] == "val"]  # measured on the new garments
    assert fits[-1] < fits[0] - 1e-6, fits
    # The encoder stage follows on the grown run, on every code.
    assert train(tiny_config(dataset, grown, stages=("encoder",), epochs={"encoder": 1})).finished

    with pytest.raises(TrainError, match="no new code to fit"):
        train(tiny_config(dataset, tmp_path / "x", stages=("decoder",), init_from=grown /
                          "model.pt", new_codes_only=True))
    with pytest.raises(TrainError, match="new_codes_only.*needs init_from"):
        tiny_config(dataset, tmp_path / "y", new_codes_only=True)
    config = cli_config("--init-from", "m.pt", "--new-codes-only")
    assert config.new_codes_only and config.freeze_decoder


def test_fresh_encoder_retrains_only_the_encoder_on_a_model_s_codes(dataset, trained, tmp_path):
    before = load_checkpoint(trained)
    # The model knows a code for every training garment, so its decoder stands in for the
    # decoder stage: the encoder stage runs at once, from new weights.
    again = tmp_path / "again"
    result = train(tiny_config(dataset, again, stages=("encoder",), init_from=trained,
                               fresh_encoder=True, epochs={"encoder": 1}, seed=7))
    assert result.finished and result.done == ["encoder"]
    after = load_checkpoint(again / "model.pt")
    assert changed_networks(before, after) == {"encoder"}
    assert torch.equal(before["extra"]["codes"], after["extra"]["codes"])
    # Not the old encoder trained on: a fresh one (its first conv moved far from the old one).
    first = next(n for n in before["model"] if n.startswith("encoder.") and n.endswith("weight"))
    old, new = before["model"][first], after["model"][first]
    assert (new - old).norm() > 0.5 * old.norm()
    log = [json.loads(x) for x in (again / "log.jsonl").read_text().splitlines()]
    note = next(r for r in log if r["event"] == "init_from")
    assert note["fresh_encoder"] and note["new_codes"] == 0
    # A later stage in the same folder still counts the model's decoder as done.
    finetune = train(tiny_config(dataset, again, stages=("finetune",), epochs={"finetune": 1}))
    assert finetune.finished
    with pytest.raises(TrainError, match="needs init_from"):
        tiny_config(dataset, tmp_path / "x", fresh_encoder=True)


def test_fresh_encoder_from_an_ensemble_trains_one_encoder_to_add_to_it(dataset, trained,
                                                                          tmp_path):
    # An ensemble of the trained model's encoder and a fresh one (as the shipped model is).
    second = tmp_path / "second"
    train(tiny_config(dataset, second, stages=("encoder",), init_from=trained,
                      fresh_encoder=True, epochs={"encoder": 1}, seed=3))
    pair = combine_encoders([trained, second / "model.pt"], tmp_path / "pair.pt", float16=False)
    assert load_model(pair)[0].config.encoders == 2
    # A fresh encoder started from the ensemble is one network, not a pair trained together.
    third = tmp_path / "third"
    result = train(tiny_config(dataset, third, stages=("encoder",), init_from=pair,
                               fresh_encoder=True, epochs={"encoder": 1}, seed=5))
    assert result.finished
    model, _ = load_model(third / "model.pt")
    assert model.config.encoders == 1
    before, after = load_checkpoint(pair), load_checkpoint(third / "model.pt")
    assert torch.equal(before["extra"]["codes"], after["extra"]["codes"])
    assert all(torch.equal(v, after["model"][k]) for k, v in before["model"].items()
               if k.startswith("decoder."))
    note = next(json.loads(x) for x in (third / "log.jsonl").read_text().splitlines()
                if json.loads(x)["event"] == "init_from")
    assert note["encoders_of_model"] == 2
    # So it joins the pair's members: three encoders on the one decoder and codes.
    three, _ = load_model(combine_encoders([pair, third / "model.pt"], tmp_path / "three.pt",
                                           float16=False))
    assert three.config.encoders == 3
    x = torch.rand(2, 1, 256, 256)
    with torch.no_grad():
        members = [m(x) for m in three.encoder.members]
        assert torch.allclose(three.encode(x), torch.stack(members).mean(0), atol=1e-5)
        assert torch.allclose(members[2], model.encode(x), atol=1e-5)


def test_freeze_codes_trains_the_decoder_and_keeps_every_code(dataset, trained, tmp_path):
    before = load_checkpoint(trained)
    more = tmp_path / "more"
    result = train(tiny_config(dataset, more, stages=("decoder",), init_from=trained,
                               freeze_codes=True, epochs={"decoder": 3}, boundary_weight=3.0))
    assert result.finished
    after = load_checkpoint(more / "model.pt")
    # The codes the encoder was trained to regress are exactly the ones the decoder now reads.
    assert torch.equal(before["extra"]["codes"], after["extra"]["codes"])
    assert changed_networks(before, after) == {"decoder"}  # the encoder is the base model's
    log = [json.loads(x) for x in (more / "log.jsonl").read_text().splitlines()]
    assert all(set(r["lr"]) == {"decoder"} for r in log if r["event"] == "step")
    assert log[0]["settings"]["freeze_codes"] is True
    with pytest.raises(TrainError, match="nothing to train"):
        tiny_config(dataset, tmp_path / "x", init_from=trained, freeze_codes=True,
                    freeze_decoder=True)
    with pytest.raises(TrainError, match="freeze_codes.*needs init_from"):
        tiny_config(dataset, tmp_path / "y", freeze_codes=True)
    assert cli_config("--init-from", "m.pt", "--freeze-codes").freeze_codes


def test_planes_only_adds_fine_planes_and_trains_them_alone(dataset, trained, tmp_path):
    before = load_checkpoint(trained)
    base, _ = load_model(trained)
    grown = tmp_path / "grown"
    result = train(tiny_config(dataset, grown, stages=("decoder",), init_from=trained,
                               planes=32, planes_only=True, epochs={"decoder": 3}))
    assert result.finished
    after = load_checkpoint(grown / "model.pt")
    model, _ = load_model(grown / "model.pt")
    assert model.config.plane_resolution == 32 and model.decoder.planes is not None
    # Codes, encoder and every weight the decoder had are exactly the base model's ...
    assert torch.equal(before["extra"]["codes"], after["extra"]["codes"])
    assert all(torch.equal(value, after["model"][name]) for name, value in before["model"].items())
    # ... and the planes learned something: the field differs from the base model's.
    new = [name for name in after["model"] if name not in before["model"]]
    assert new and all(name.startswith("decoder.planes.") for name in new)
    assert after["model"]["decoder.planes.to_hidden.weight"].abs().sum() > 0
    z = before["extra"]["codes"][:2]
    points = torch.rand(2, 500, 3) * 1.6 - 0.8
    with torch.no_grad():
        assert not torch.allclose(model.decoder(z, points), base.decoder(z, points))
    log = [json.loads(x) for x in (grown / "log.jsonl").read_text().splitlines()]
    assert all(set(r["lr"]) == {"decoder"} for r in log if r["event"] == "step")
    assert log[0]["settings"]["planes_only"] is True
    # The encoders of the lineage take the grown decoder, planes and all.
    combined, _ = load_model(combine_encoders([trained], tmp_path / "c.pt",
                                              decoder_from=grown / "model.pt"))
    assert combined.config.plane_resolution == 32
    with torch.no_grad():
        assert torch.equal(combined.decoder(z, points), model.decoder(z, points))
    with pytest.raises(TrainError, match="fine planes already"):
        train(tiny_config(dataset, tmp_path / "again", stages=("decoder",),
                          init_from=grown / "model.pt", planes=32))
    with pytest.raises(TrainError, match="no fine planes"):
        train(tiny_config(dataset, tmp_path / "none", stages=("decoder",), init_from=trained,
                          planes_only=True))
    with pytest.raises(TrainError, match="planes 24"):
        train(tiny_config(dataset, tmp_path / "odd", stages=("decoder",), init_from=trained,
                          planes=24))
    with pytest.raises(TrainError, match="planes_only.*needs init_from"):
        tiny_config(dataset, tmp_path / "y", planes_only=True)
    for bad in ({"planes": 32}, {"planes_only": True, "init_from": trained}):
        with pytest.raises(TrainError, match="a grid decoder's"):
            tiny_config(dataset, tmp_path / "p", model=replace(TINY, decoder="paper"), **bad)
    flags = cli_config("--init-from", "m.pt", "--planes", "64", "--planes-only")
    assert (flags.planes, flags.planes_only, flags.freeze_codes) == (64, True, True)
    # A new run builds its decoder with planes from the start, trained with everything else.
    fresh = tmp_path / "fresh"
    train(tiny_config(dataset, fresh, stages=("decoder",), planes=16, epochs={"decoder": 1}))
    assert load_model(fresh / "model.pt")[0].config.plane_resolution == 16


def test_anchor_encoder_moves_the_codes_toward_the_encoder_s(dataset, trained, tmp_path):
    before = load_checkpoint(trained)
    anchors = encoder_anchors(trained, dataset)
    moved = tmp_path / "moved"
    result = train(tiny_config(dataset, moved, stages=("decoder",), init_from=trained,
                               freeze_decoder=True, anchor_encoder=True,
                               epochs={"decoder": 3}))
    assert result.finished
    after = load_checkpoint(moved / "model.pt")
    assert changed_networks(before, after) == set()  # only the codes moved
    plain = tmp_path / "plain"  # the same refit without the anchor
    train(tiny_config(dataset, plain, stages=("decoder",), init_from=trained,
                      freeze_decoder=True, epochs={"decoder": 3}))
    gap = {name: (load_checkpoint(run / "model.pt")["extra"]["codes"] - anchors).norm(dim=1)
           for name, run in (("anchored", moved), ("plain", plain))}
    start = (before["extra"]["codes"] - anchors).norm(dim=1)
    # Every code starts halfway and the prior holds it nearer the encoder's code than a plain
    # refit leaves it.
    assert (gap["anchored"] < gap["plain"]).all() and (gap["anchored"] < start).all(), gap
    log = [json.loads(x) for x in (moved / "log.jsonl").read_text().splitlines()]
    steps = [r for r in log if r["event"] == "step"]
    assert steps and all(r["anchor"] > 0 for r in steps)
    assert log[0]["settings"]["anchor_encoder"] is True
    # The moved codes are targets for the encoder stage, which continues the model's encoder.
    assert train(tiny_config(dataset, moved, stages=("encoder",), epochs={"encoder": 1})).finished
    for bad in ({"fresh_encoder": True}, {"freeze_codes": True}):
        with pytest.raises(TrainError, match="anchor_encoder.*needs init_from"):
            tiny_config(dataset, tmp_path / "x", init_from=trained, anchor_encoder=True, **bad)
    with pytest.raises(TrainError, match="anchor_encoder.*needs init_from"):
        tiny_config(dataset, tmp_path / "y", anchor_encoder=True)
    assert cli_config("--init-from", "m.pt", "--anchor-encoder").anchor_encoder


def test_finetune_with_the_decoder_frozen_trains_only_the_encoder(dataset, trained, tmp_path):
    before = load_checkpoint(trained)
    # A model whose run trained its encoder stands in for the decoder and encoder stages.
    tuned = tmp_path / "tuned"
    result = train(tiny_config(dataset, tuned, stages=("finetune",), init_from=trained,
                               freeze_decoder=True, epochs={"finetune": 2}))
    assert result.finished and result.done == ["finetune"]
    after = load_checkpoint(tuned / "model.pt")
    assert changed_networks(before, after) == {"encoder"}
    assert torch.equal(before["extra"]["codes"], after["extra"]["codes"])
    log = [json.loads(x) for x in (tuned / "log.jsonl").read_text().splitlines()]
    assert all(set(r["lr"]) == {"encoder"} for r in log if r["event"] == "step")
    # With a fresh encoder there is no trained encoder to fine-tune.
    with pytest.raises(TrainError, match="needs the encoder"):
        train(tiny_config(dataset, tmp_path / "fresh", stages=("finetune",),
                          init_from=trained, fresh_encoder=True))


def test_finetune_with_the_surface_chamfer_logs_it_and_keeps_the_decoder(dataset, trained,
                                                                         tmp_path):
    tuned = tmp_path / "surface"
    result = train(tiny_config(dataset, tuned, stages=("finetune",), init_from=trained,
                               freeze_decoder=True, epochs={"finetune": 1}, surface_weight=10.0))
    assert result.finished
    assert changed_networks(load_checkpoint(trained), load_checkpoint(tuned / "model.pt")) \
        == {"encoder"}
    steps = [json.loads(x) for x in (tuned / "log.jsonl").read_text().splitlines()]
    steps = [r for r in steps if r["event"] == "step"]
    assert steps and all(0 < r["chamfer"] < 0.5 for r in steps)
    # The plain finetune logs no chamfer; a negative weight is refused.
    plain = tmp_path / "plain"
    train(tiny_config(dataset, plain, stages=("finetune",), init_from=trained,
                      freeze_decoder=True, epochs={"finetune": 1}, max_steps=1))
    assert all("chamfer" not in json.loads(x) for x in (plain / "log.jsonl").read_text()
               .splitlines())
    with pytest.raises(TrainError, match="surface weight"):
        tiny_config(dataset, tmp_path / "bad", surface_weight=-1.0)
    with pytest.raises(TrainError, match="finetune stage"):
        tiny_config(dataset, tmp_path / "decoder", surface_weight=1.0)
    assert cli_config("--surface-weight", "10").surface_weight == 10.0
    assert cli_config().surface_weight == 0.0


def test_stage_order_and_run_folder_errors(dataset, tmp_path):
    with pytest.raises(TrainError, match="needs the decoder"):
        train(tiny_config(dataset, tmp_path / "a", stages=("encoder",)))
    with pytest.raises(TrainError, match="does not exist"):
        train(tiny_config(dataset, tmp_path / "b", resume=True))
    with pytest.raises(TrainError, match="bad training settings"):
        tiny_config(dataset, tmp_path / "c", batch_size=0)


def test_oversample_draws_a_family_k_times_per_epoch(dataset, tmp_path):
    ids = json.loads((dataset / "split.json").read_text())["train"]
    family = ids[0].split("_", 1)[1]
    ours = [i for i, gid in enumerate(ids) if gid.endswith("_" + family)]
    plain = Trainer(tiny_config(dataset, tmp_path / "plain", batch_size=1))
    heavy = Trainer(tiny_config(dataset, tmp_path / "heavy", batch_size=1,
                                oversample={family: 3}))
    for epoch in (0, 1):
        drawn = [int(b) for batch in heavy._epoch_batches("decoder", epoch) for b in batch]
        counts = np.bincount(drawn, minlength=len(ids))
        assert all(counts[i] == 3 for i in ours)
        assert all(counts[i] == 1 for i in range(len(ids)) if i not in ours)
    # Without oversampling the shuffle is the one runs before the option drew.
    base = plain._epoch_batches("decoder", 0)
    perm = torch.randperm(len(ids), generator=draw_generator(0, 1, 0))
    assert [int(b) for batch in base for b in batch] == perm.tolist()
    with pytest.raises(TrainError, match="no training garment.*cape"):
        Trainer(tiny_config(dataset, tmp_path / "x", oversample={"cape": 2}))
    with pytest.raises(TrainError, match="whole factor"):
        tiny_config(dataset, tmp_path / "y", oversample={family: 0})


def test_command_line_flags(tmp_path):
    parser = argparse.ArgumentParser()
    add_train_arguments(parser)
    args = parser.parse_args(["--data", "d", "--out", "r", "--stage", "encoder",
                              "--epochs", "7", "--decoder", "paper", "--quiet"])
    cfg = config_from_args(args)
    assert cfg.stages == ("encoder",) and cfg.epochs["encoder"] == 7
    assert cfg.decoder == "paper" and not cfg.progress and cfg.batch_size == 16
    args = parser.parse_args(["--data", "d", "--out", "r", "--epochs", "3,2,1"])
    cfg = config_from_args(args)
    assert cfg.stages == ("decoder", "encoder", "finetune")
    assert cfg.epochs == {"decoder": 3, "encoder": 2, "finetune": 1}
    args = parser.parse_args(["--data", "d", "--out", "r", "--oversample", "jacket=3",
                              "--oversample", "skirt=2"])
    assert config_from_args(args).oversample == {"jacket": 3, "skirt": 2}
    with pytest.raises(SystemExit):
        parser.parse_args(["--data", "d", "--out", "r", "--oversample", "jacket"])
    with pytest.raises(TrainError, match="--epochs"):
        config_from_args(parser.parse_args(["--data", "d", "--out", "r", "--epochs", "1,2"]))


def test_two_processes_under_torchrun(dataset, tmp_path):
    run = tmp_path / "ddp"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node",
           "2", "-m", "sketch2cloth.train.trainer", "--data", str(dataset), "--out", str(run),
           "--epochs", "2,1,1", "--batch-size", "2", "--points-per-shape", "256", "--quiet",
           "--device", "cpu"]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr[-3000:]
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    assert summary["finished"] and summary["done"] == ["decoder", "encoder", "finetune"]
    model, info = load_model(run / "model.pt")
    assert info["training"]["settings"]["world_size"] == 2
    start = json.loads((run / "log.jsonl").read_text().splitlines()[0])
    assert start["world"] == 2
    with torch.no_grad():
        d = model(torch.zeros(1, 1, 256, 256), torch.zeros(1, 5, 3))
    assert d.shape == (1, 5) and (d >= 0).all()
