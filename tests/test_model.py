"""The networks, the losses and checkpoints: shapes, the decoder interface, gradients, the
objective on known inputs, and a checkpoint that rebuilds its own model."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from sketch2cloth.model import ModelConfig, ModelConfigError, Sketch2ClothModel
from sketch2cloth.model.checkpoint import (
    CheckpointError,
    combine_encoders,
    load_checkpoint,
    load_model,
    save_checkpoint,
)
from sketch2cloth.model.decoders import (
    DecoderError,
    GridDecoder,
    PaperDecoder,
    distance_and_gradient,
    encoding_size,
    fourier_features,
)
from sketch2cloth.model.encoder import EncoderError, SketchEncoder
from sketch2cloth.model.losses import (
    LossConfig,
    LossError,
    clamped_l1,
    geometric_regulariser,
    latent_norm,
    surface_chamfer,
    udf_objective,
)

LATENT = 32
SMALL = ModelConfig(latent_dim=LATENT, grid_channels=(32, 16, 8), grid_mlp_hidden=32,
                    paper_hidden=128, encoder_widths=(8, 16, 16, 32),
                    encoder_blocks=(1, 1, 1, 1))


@pytest.fixture(autouse=True)
def _seed_and_one_thread():
    """Fixed weights; one torch thread (on a shared two-core machine two can wait for each
    other)."""
    torch.manual_seed(0)
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def small_decoders():
    return [GridDecoder(LATENT, (32, 16, 8), mlp_hidden=32),
            GridDecoder(LATENT, (32, 16, 8), mlp_hidden=32, plane_resolution=32),
            PaperDecoder(LATENT, hidden=128, layers=9)]


def random_points(b: int, n: int) -> torch.Tensor:
    return torch.rand(b, n, 3) * 2.0 - 1.0


# --------------------------------------------------------------------------------------------
# Decoders


@pytest.mark.parametrize("decoder", small_decoders(), ids=["grid", "planes", "paper"])
def test_decoder_shapes_non_negative_and_prepare_query_is_forward(decoder):
    z = torch.randn(3, LATENT)
    points = random_points(3, 500)
    d = decoder(z, points)
    assert d.shape == (3, 500) and d.dtype == torch.float32
    assert (d >= 0).all() and torch.isfinite(d).all()
    state = decoder.prepare(z)
    assert all(s.shape[0] == 3 for s in state)
    torch.testing.assert_close(decoder.query(state, points), d, rtol=0, atol=1e-6)
    # Row b of the points belongs to code b only.
    d0 = decoder(z[:1], points[:1])
    torch.testing.assert_close(d0, d[:1], rtol=1e-5, atol=1e-6)
    assert not torch.allclose(decoder(z[1:2], points[:1]), d0)
    # Large queries go in chunks, with the same answers.
    decoder.query_chunk = 64
    torch.testing.assert_close(decoder.query(state, points), d, rtol=1e-5, atol=1e-6)


@pytest.mark.parametrize("decoder", small_decoders(), ids=["grid", "planes", "paper"])
def test_gradients_reach_codes_and_points(decoder):
    z = torch.randn(2, LATENT, requires_grad=True)
    points = random_points(2, 200).requires_grad_(True)
    decoder(z, points).sum().backward()
    assert z.grad is not None and z.grad.abs().sum() > 0 and torch.isfinite(z.grad).all()
    assert points.grad is not None and points.grad.abs().sum() > 0
    # d D / d p by autograd agrees with central differences (in float64: the Fourier
    # encoding's top octave makes float32 differences too coarse).
    decoder = decoder.double()
    state = decoder.prepare(z.detach().double())
    p = random_points(2, 50).double()
    _, g = distance_and_gradient(decoder, state, p)
    h = 1e-6
    for axis in range(3):
        step = torch.zeros(3, dtype=torch.float64)
        step[axis] = h
        fd = (decoder.query(state, p + step) - decoder.query(state, p - step)) / (2 * h)
        close = (fd - g[..., axis]).abs() < 1e-4 * (1 + fd.abs())
        assert close.float().mean() > 0.95  # a kink of ReLU or abs may fall between


@pytest.mark.parametrize("mlp_layers", [1, 2, 3])
def test_grid_decoder_gradient_by_hand_is_autogradients(mlp_layers):
    """The grid decoder's hand-written d D / d p (what extraction's pseudo-signs read) is
    autograd's, its distances ``query``'s bit for bit: inside the cube, on its faces and
    corners, outside it (the feature read clamped, so no gradient through it), on the grid's
    nodes, over several shapes and over more points than one chunk."""
    decoder = GridDecoder(LATENT, (32, 16, 8), mlp_hidden=32, mlp_layers=mlp_layers).double()
    decoder.query_chunk = 300
    state = decoder.prepare(torch.randn(2, LATENT, dtype=torch.float64))
    nodes = torch.linspace(-1, 1, decoder.resolution, dtype=torch.float64)
    special = torch.tensor([[1.0, 1.0, 1.0], [-1.0, -1.0, -1.0], [1.0, 0.2, -0.3],
                            [0.1, -1.0, 0.5], [1.3, 0.0, -1.2], [-2.0, 0.4, 0.4],
                            [nodes[5], nodes[7], nodes[12]]], dtype=torch.float64)
    points = torch.cat([special, torch.rand(793, 3, dtype=torch.float64) * 2.6 - 1.3])
    points = torch.stack([points, points.flip(0)])
    d, g = decoder.distance_and_gradient(state, points)
    d_auto, g_auto = super(GridDecoder, decoder).distance_and_gradient(state, points)
    assert torch.equal(d, decoder.query(state, points)) and torch.equal(d, d_auto)
    torch.testing.assert_close(g, g_auto, rtol=1e-9, atol=1e-9)
    assert g.shape == (2, 800, 3) and g.abs().sum() > 0 and not g.requires_grad
    # Outside the cube only the Fourier encoding moves with the point along a clamped axis.
    far = torch.tensor([[[1.5, 0.0, 0.0]]], dtype=torch.float64)
    step = torch.tensor([[[1e-6, 0.0, 0.0]]], dtype=torch.float64)
    plain = GridDecoder(LATENT, (32, 16, 8), mlp_hidden=32, frequencies=0).double()
    plain_state = plain.prepare(torch.randn(1, LATENT, dtype=torch.float64))
    _, g_far = plain.distance_and_gradient(plain_state, far)
    fd = (plain.query(plain_state, far + step) - plain.query(plain_state, far - step)) / 2e-6
    torch.testing.assert_close(g_far[..., 0], fd, rtol=1e-6, atol=1e-9)


def test_paper_decoder_code_share_equals_plain_concatenation():
    dec = PaperDecoder(LATENT, hidden=128, layers=9)
    z = torch.randn(2, LATENT)
    points = random_points(2, 40)
    enc = fourier_features(points, 6)
    x = torch.cat([z[:, None].expand(-1, 40, -1), enc], dim=-1)
    h = x
    for k, lin in enumerate(dec.layers):
        if k == dec.skip:
            h = torch.cat([h, x], dim=-1)
        h = lin(h)
        if k < len(dec.layers) - 1:
            h = F.relu(h)
    torch.testing.assert_close(dec(z, points), h.squeeze(-1).abs(), rtol=1e-4, atol=1e-5)
    assert len(dec.layers) == 9 and dec.layers[dec.skip].in_features == 128
    assert dec.layers[0].in_features == LATENT + encoding_size(6)


def test_grid_decoder_grid_size_and_fourier_values():
    dec = GridDecoder(LATENT, (32, 16, 8, 4))
    (grid,) = dec.prepare(torch.zeros(1, LATENT))
    assert grid.shape == (1, 4, 32, 32, 32) and dec.resolution == 32
    p = torch.tensor([[0.25, -0.5, 1.0]])
    f = fourier_features(p, 2)
    assert f.shape == (1, 15)
    # [p, sin(pi p), sin(2 pi p), cos(pi p), cos(2 pi p)], octave-major within sin and cos.
    expected_sin = [math.sin(math.pi * v * s) for s in (1, 2) for v in (0.25, -0.5, 1.0)]
    torch.testing.assert_close(f[0, 3:9], torch.tensor(expected_sin), atol=1e-6, rtol=0)
    torch.testing.assert_close(f[0, 9:12], torch.cos(math.pi * p[0]), atol=1e-6, rtol=0)


def test_fine_planes_add_nothing_until_trained_and_then_detail():
    plain = GridDecoder(LATENT, (32, 16, 8), mlp_hidden=32)
    fine = GridDecoder(LATENT, (32, 16, 8), mlp_hidden=32, plane_resolution=64,
                       plane_channels=4)
    fine.load_state_dict(plain.state_dict(), strict=False)
    z, p = torch.randn(2, LATENT), random_points(2, 300)
    grid, planes = fine.prepare(z)
    assert planes.shape == (2, 3, 4, 64, 64) and grid.shape == (2, 8, 16, 16, 16)
    with torch.no_grad():
        assert torch.equal(fine(z, p), plain(z, p))  # the planes' map into the MLP is zero
        fine.planes.to_hidden.weight.normal_()
        changed = fine(z, p) - plain(z, p)
    assert changed.abs().max() > 0
    assert len(fine.plane_parameters()) == 9 and plain.plane_parameters() == []
    for bad in (12, 8, 0.5):
        with pytest.raises(DecoderError, match="planes need"):
            GridDecoder(LATENT, (32, 16, 8), plane_resolution=bad)


def test_decoders_reject_bad_shapes():
    dec = GridDecoder(LATENT, (32, 16, 8))
    with pytest.raises(DecoderError, match="codes must be"):
        dec.prepare(torch.zeros(2, LATENT + 1))
    state = dec.prepare(torch.zeros(2, LATENT))
    with pytest.raises(DecoderError, match="points must be"):
        dec.query(state, torch.zeros(3, 10, 3))
    with pytest.raises(DecoderError, match="points must be"):
        dec.query(state, torch.zeros(2, 10))
    with pytest.raises(DecoderError, match="hidden"):
        PaperDecoder(256, hidden=256)


# --------------------------------------------------------------------------------------------
# Encoder and the whole model


def test_encoder_shapes_and_input_check():
    enc = SketchEncoder(LATENT, (8, 16, 16, 32), (1, 1, 1, 1)).eval()
    out = enc(torch.rand(2, 1, 256, 256))
    assert out.shape == (2, LATENT) and torch.isfinite(out).all()
    with pytest.raises(EncoderError, match="sketches must be"):
        enc(torch.rand(2, 3, 256, 256))
    with pytest.raises(EncoderError, match="strides"):
        SketchEncoder(LATENT, (8, 16), (1, 1), (1, 3))
    with pytest.raises(EncoderError, match="norm"):
        SketchEncoder(norm="layer")
    group = SketchEncoder(LATENT, (8, 16), (1, 1), (2, 2), norm="group")
    assert group(torch.rand(1, 1, 256, 256)).shape == (1, LATENT)


def test_model_encode_and_forward():
    model = Sketch2ClothModel(SMALL).eval()
    sketches = torch.rand(2, 1, 256, 256)
    z = model.encode(sketches)
    assert z.shape == (2, LATENT)
    points = random_points(2, 100)
    torch.testing.assert_close(model(sketches, points), model.decoder(z, points))


def test_model_config_round_trip_and_errors():
    cfg = ModelConfig(decoder="paper", latent_dim=64, grid_channels=(64, 32, 16))
    assert ModelConfig.from_dict(cfg.to_dict()) == cfg
    assert "paper decoder" in cfg.architecture()
    assert "16x16^3" in ModelConfig(grid_channels=(64, 32, 16)).architecture()
    fine = ModelConfig(plane_resolution=64, plane_channels=4)
    assert ModelConfig.from_dict(fine.to_dict()) == fine
    assert "4x64^2 planes" in fine.architecture()
    # A decoder without planes writes no plane keys: its file reads as before they existed.
    assert "plane_resolution" not in ModelConfig().to_dict()
    with pytest.raises(ModelConfigError, match="unknown"):
        ModelConfig.from_dict({"latent_dim": 8, "colour": "red"})
    with pytest.raises(ModelConfigError, match="decoder"):
        ModelConfig(decoder="siren")


# --------------------------------------------------------------------------------------------
# Losses


def test_clamped_l1_known_values_and_gradient():
    pred = torch.tensor([[0.05, 0.2, 0.3, 0.0]], requires_grad=True)
    target = torch.tensor([[0.1, 0.5, 0.05, 0.0]])
    loss = clamped_l1(pred, target, delta=0.1)
    # |0.05 - 0.1| + |0.1 - 0.1| + |0.1 - 0.05| + 0, over 4.
    assert loss.item() == pytest.approx(0.1 / 4, abs=1e-7)
    loss.backward()
    # Above delta a prediction gets no gradient; below it the sign of the error.
    torch.testing.assert_close(pred.grad, torch.tensor([[-0.25, 0.0, 0.0, 0.0]]))
    with pytest.raises(LossError, match="one shape"):
        clamped_l1(pred, target[:, :3])


def test_latent_norm_and_geometric_regulariser():
    z = torch.tensor([[3.0, 4.0], [0.0, 0.0]])
    assert latent_norm(z, 1e-4).item() == pytest.approx(1e-4 * 2.5)
    pred = torch.tensor([[0.0, 0.01, 0.2, 0.0]], requires_grad=True)
    far = torch.tensor([[True, True, True, False]])
    geo = geometric_regulariser(pred, far, gamma=100.0)
    assert geo.item() == pytest.approx((1 + math.exp(-1) + math.exp(-20)) / 3, rel=1e-5)
    geo.backward()
    assert pred.grad[0, 0] < pred.grad[0, 1] < 0  # pushes small distances up, hardest at 0
    assert pred.grad[0, 3] == 0 and abs(pred.grad[0, 2]) < 1e-6
    assert geometric_regulariser(pred, torch.zeros_like(far)).item() == 0.0
    with pytest.raises(LossError, match="bool"):
        geometric_regulariser(pred, far.float())


def test_objective_uses_only_far_uniform_points():
    cfg = LossConfig()
    pred = torch.zeros(1, 4, requires_grad=True)
    target = torch.tensor([[0.0, 0.01, 0.3, 0.3]])
    uniform = torch.tensor([[False, True, True, False]])
    z = torch.zeros(1, 8)
    loss, parts = udf_objective(pred, target, uniform, z, cfg)
    # Only point 2 is uniform and far (>= far_min): geo = weight * exp(0) over 1 point.
    assert parts["geo"] == pytest.approx(cfg.geo_weight)
    assert parts["l1"] == pytest.approx((0.01 + 0.1 + 0.1) / 4)
    assert loss.item() == pytest.approx(parts["l1"] + parts["geo"] + parts["latent"])
    with pytest.raises(LossError):
        LossConfig(delta=0.0)


def test_boundary_points_weigh_more_in_the_l1_term():
    """Errors on the boundary band count boundary_weight times those elsewhere."""
    cfg = LossConfig(boundary_weight=4.0)
    pred = torch.zeros(1, 4)
    target = torch.tensor([[0.0, 0.0, 0.0, 0.04]])  # only the last point is wrong
    uniform = torch.zeros(1, 4, dtype=torch.bool)
    boundary = torch.tensor([[False, False, False, True]])
    z = torch.zeros(1, 8)
    _, plain = udf_objective(pred, target, uniform, z, cfg)
    _, weighted = udf_objective(pred, target, uniform, z, cfg, boundary)
    assert plain["l1"] == pytest.approx(0.04 / 4)
    assert weighted["l1"] == pytest.approx(4 * 0.04 / (3 + 4))
    # An error off the band weighs less than before: the band takes a larger share.
    target_off = torch.tensor([[0.04, 0.0, 0.0, 0.0]])
    _, off = udf_objective(pred, target_off, uniform, z, cfg, boundary)
    assert off["l1"] == pytest.approx(0.04 / 7)
    # No boundary point in the batch: the plain mean.
    _, none = udf_objective(pred, target, uniform, z, cfg, torch.zeros_like(boundary))
    assert none["l1"] == pytest.approx(plain["l1"])
    with pytest.raises(LossError):
        LossConfig(boundary_weight=0.0)
    with pytest.raises(LossError, match="boundary mask"):
        udf_objective(pred, target, uniform, z, cfg, boundary[:, :2])


class _PlaneField:
    """A decoder-like field: the distance to the plane z = code[0] (exact everywhere)."""

    def prepare(self, z):
        return (z,)

    def query(self, state, points):
        return (points[..., 2] - state[0][:, :1]).abs()


def _plane_points(rng, n, z=0.0, spread=0.0):
    xy = rng.uniform(-0.5, 0.5, (n, 2))
    return torch.tensor(np.c_[xy, z + rng.uniform(-spread, spread, n)], dtype=torch.float32)


def test_surface_chamfer_is_the_squared_chamfer_of_the_decoded_surface_and_pulls_it_in():
    rng = np.random.default_rng(0)
    truth = _plane_points(rng, 4000)[None]  # the true cloth: the plane z = 0
    for offset in (0.03, 0.3):
        code = torch.tensor([[offset]], requires_grad=True)
        # Candidates around the decoded plane, as the uniform band gives near a far sheet.
        candidates = _plane_points(rng, 3000, z=offset, spread=0.06)[None]
        loss = surface_chamfer(_PlaneField(), code, candidates, truth)
        # Both directions summed: offset^2 from the truth (clamped at 0.1 there, as the
        # decoder's distances are) and offset^2 back, plus the truth samples' spacing.
        expected = min(offset, 0.1) ** 2 + offset ** 2
        assert float(loss.detach()) == pytest.approx(expected, rel=0.05, abs=2e-4)
        loss.backward()
        assert float(code.grad[0, 0]) > 0  # descent moves the sheet onto the cloth
    # The clamped L1 costs a sheet 0.3 away as much as one 0.1 away; this term does not.
    near = surface_chamfer(_PlaneField(), torch.tensor([[0.1]]),
                           _plane_points(rng, 3000, z=0.1, spread=0.06)[None], truth)
    far = surface_chamfer(_PlaneField(), torch.tensor([[0.3]]),
                          _plane_points(rng, 3000, z=0.3, spread=0.06)[None], truth)
    assert float(far) > 4 * float(near)


def test_surface_chamfer_with_no_candidate_near_the_sheet_and_bad_input():
    rng = np.random.default_rng(1)
    truth = _plane_points(rng, 500)[None]
    code = torch.tensor([[0.05]])
    nowhere = _plane_points(rng, 100, z=0.9)[None]  # every candidate out of reach
    assert float(surface_chamfer(_PlaneField(), code, nowhere, truth)) == \
        pytest.approx(0.05 ** 2, rel=1e-3)
    with pytest.raises(LossError, match="share their batch"):
        surface_chamfer(_PlaneField(), code, nowhere, torch.cat([truth, truth]))
    with pytest.raises(LossError, match="settings"):
        surface_chamfer(_PlaneField(), code, nowhere, truth, reach=0.2)


# --------------------------------------------------------------------------------------------
# Checkpoints


def test_checkpoint_round_trip_rebuilds_the_same_model(tmp_path):
    model = Sketch2ClothModel(SMALL)
    model.train()
    model.encode(torch.rand(4, 1, 256, 256))  # move BatchNorm's running statistics
    model.eval()
    path = save_checkpoint(tmp_path / "m" / "model.pt", model, extra={"codes": torch.ones(3, 2)},
                           name="test-model", version="9.9", training={"steps": 7})
    assert [p.name for p in path.parent.iterdir()] == ["model.pt"]  # no temporary left over
    loaded, info = load_model(path)
    assert not loaded.training and loaded.config == SMALL
    assert info["name"] == "test-model" and info["version"] == "9.9"
    assert info["training"] == {"steps": 7} and info["architecture"] == SMALL.architecture()
    sketches, points = torch.rand(2, 1, 256, 256), random_points(2, 300)
    with torch.no_grad():
        torch.testing.assert_close(loaded(sketches, points), model(sketches, points),
                                   rtol=0, atol=0)


def test_checkpoint_errors(tmp_path):
    with pytest.raises(CheckpointError, match="no checkpoint"):
        load_model(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable"):
        load_model(junk)
    foreign = tmp_path / "foreign.pt"
    torch.save({"state": 1}, foreign)
    with pytest.raises(CheckpointError, match="not a Sketch2Cloth"):
        load_model(foreign)
    model = Sketch2ClothModel(SMALL)
    with pytest.raises(CheckpointError, match="does not match"):
        save_checkpoint(tmp_path / "x.pt", model, ModelConfig())
    path = save_checkpoint(tmp_path / "ok.pt", model)
    payload = torch.load(path, weights_only=True)
    payload["config"]["grid_channels"] = [32, 16, 4]
    torch.save(payload, path)
    with pytest.raises(CheckpointError, match="do not fit"):
        load_model(path)


# --------------------------------------------------------------------------------------------
# Encoder ensembles


def _member(tmp_path, name, decoder_state=None, codes=None, config=SMALL):
    """A model file with its own encoder and, unless given, its own decoder and codes."""
    model = Sketch2ClothModel(config)
    if decoder_state is not None:
        model.decoder.load_state_dict(decoder_state)
    codes = torch.randn(5, config.latent_dim) if codes is None else codes
    ids = [f"{i:06d}_skirt" for i in range(5)]
    path = save_checkpoint(tmp_path / f"{name}.pt", model, name="m", version="1",
                           extra={"codes": codes, "train_ids": ids},
                           training={"done": ["decoder", "encoder"], "steps": 3})
    return path, model, codes


def test_combined_encoders_give_the_mean_code_and_keep_decoder_and_codes(tmp_path):
    a_path, a, codes = _member(tmp_path, "a")
    b_path, b, _ = _member(tmp_path, "b", a.decoder.state_dict(), codes)
    out = combine_encoders([a_path, b_path], tmp_path / "ens.pt", float16=False)
    model, info = load_model(out)
    assert model.config.encoders == 2 and "2 x ResNet encoder" in info["architecture"]
    sketches, points = torch.rand(3, 1, 256, 256), random_points(3, 200)
    a.eval(), b.eval()
    with torch.no_grad():
        mean = (a.encode(sketches) + b.encode(sketches)) / 2
        torch.testing.assert_close(model.encode(sketches), mean)
        torch.testing.assert_close(model.decoder(mean, points), a.decoder(mean, points),
                                   rtol=0, atol=0)
    torch.testing.assert_close(torch.from_numpy(info["train_codes"]), codes, rtol=0, atol=0)
    assert info["train_ids"] == [f"{i:06d}_skirt" for i in range(5)]
    assert info["training"]["done"] == ["decoder", "encoder"]
    assert [m["model"] for m in info["training"]["members"]] == [str(a_path), str(b_path)]
    # An ensemble combined again with a third model adds all its members.
    c_path, c, _ = _member(tmp_path, "c", a.decoder.state_dict(), codes)
    three, _ = load_model(combine_encoders([out, c_path], tmp_path / "ens3.pt", float16=False))
    c.eval()
    with torch.no_grad():
        torch.testing.assert_close(three.encode(sketches),
                                   (a.encode(sketches) + b.encode(sketches)
                                    + c.encode(sketches)) / 3)


def test_combined_encoders_are_stored_as_float16_and_computed_in_float32(tmp_path):
    a_path, a, codes = _member(tmp_path, "a")
    b_path, b, _ = _member(tmp_path, "b", a.decoder.state_dict(), codes)
    full = combine_encoders([a_path, b_path], tmp_path / "full.pt", float16=False)
    half = combine_encoders([a_path, b_path], tmp_path / "half.pt")
    stored = load_checkpoint(half)
    assert stored["float16"] == ["encoder."]
    for key, tensor in stored["model"].items():
        if not tensor.is_floating_point():
            assert tensor.dtype == torch.int64  # BatchNorm's batch count is kept as it is
        else:
            assert tensor.dtype == (torch.float16 if key.startswith("encoder.") else torch.float32)
    assert stored["extra"]["codes"].dtype == torch.float32
    encoder_bytes = sum(t.numel() * 4 for k, t in stored["model"].items()
                        if k.startswith("encoder.") and t.is_floating_point())
    assert full.stat().st_size - half.stat().st_size > 0.45 * encoder_bytes
    model, info = load_model(half)
    assert all(p.dtype == torch.float32 for p in model.parameters())
    torch.testing.assert_close(torch.from_numpy(info["train_codes"]), codes, rtol=0, atol=0)
    sketches, points = torch.rand(3, 1, 256, 256), random_points(3, 200)
    a.eval(), b.eval()
    with torch.no_grad():
        mean = (a.encode(sketches) + b.encode(sketches)) / 2
        code = model.encode(sketches)
        assert ((code - mean).norm(dim=1) / mean.norm(dim=1)).max() < 2e-3
        torch.testing.assert_close(model.decoder(mean, points), a.decoder(mean, points),
                                   rtol=0, atol=0)
    # A float16 ensemble combines again with a float32 model of its lineage.
    c_path, c, _ = _member(tmp_path, "c", a.decoder.state_dict(), codes)
    three, _ = load_model(combine_encoders([half, c_path], tmp_path / "three.pt"))
    assert three.config.encoders == 3


def test_single_encoder_files_keep_their_layout():
    # Files written before ensembles existed have no "encoders" key and encoder.* weights.
    assert "encoders" not in SMALL.to_dict()
    assert any(k.startswith("encoder.stem.") for k in Sketch2ClothModel(SMALL).state_dict())
    two = ModelConfig(encoders=2)
    assert ModelConfig.from_dict(two.to_dict()) == two
    with pytest.raises(ModelConfigError, match="encoders"):
        ModelConfig(encoders=0)


def test_combining_models_that_differ_beyond_their_encoders_is_refused(tmp_path):
    a_path, a, codes = _member(tmp_path, "a")
    with pytest.raises(CheckpointError, match="at least two"):
        combine_encoders([a_path], tmp_path / "x.pt")
    other_decoder, _, _ = _member(tmp_path, "d", codes=codes)
    with pytest.raises(CheckpointError, match="another decoder"):
        combine_encoders([a_path, other_decoder], tmp_path / "x.pt")
    other_codes, _, _ = _member(tmp_path, "c", a.decoder.state_dict())
    with pytest.raises(CheckpointError, match="other training codes"):
        combine_encoders([a_path, other_codes], tmp_path / "x.pt")
    wider = ModelConfig(**{**SMALL.__dict__, "encoder_widths": (8, 16, 16, 16)})
    other_arch, _, _ = _member(tmp_path, "w", a.decoder.state_dict(), codes, wider)
    with pytest.raises(CheckpointError, match="another architecture"):
        combine_encoders([a_path, other_arch], tmp_path / "x.pt")
    assert not (tmp_path / "x.pt").exists()


def test_the_command_line_combines_encoders(tmp_path, capsys):
    import json

    from sketch2cloth.cli import main

    a_path, a, codes = _member(tmp_path, "a")
    b_path, _, _ = _member(tmp_path, "b", a.decoder.state_dict(), codes)
    out = tmp_path / "ens.pt"
    assert main(["combine-encoders", str(a_path), str(b_path), "-o", str(out)]) == 0
    line = json.loads(capsys.readouterr().out)
    assert line["encoders"] == 2 and line["model"] == str(out) and out.is_file()
    assert main(["combine-encoders", str(a_path), str(tmp_path / "none.pt"), "-o",
                 str(tmp_path / "x.pt")]) == 2
    assert "no checkpoint" in capsys.readouterr().err


def test_an_ensemble_takes_a_decoder_trained_further_on_the_same_codes(tmp_path):
    """--decoder-from: the decoder of a run that kept every code (``--freeze-codes``) reads the
    codes the encoders regressed, so the ensemble keeps its encoders and takes that decoder;
    a decoder fitted with other codes is refused."""
    a_path, a, codes = _member(tmp_path, "a")
    b_path, b, _ = _member(tmp_path, "b", a.decoder.state_dict(), codes)
    ens = combine_encoders([a_path, b_path], tmp_path / "ens.pt")
    further, donor, _ = _member(tmp_path, "further", codes=codes)  # its own decoder weights
    out = combine_encoders([ens], tmp_path / "swapped.pt", decoder_from=further)
    model, info = load_model(out)
    ensemble, _ = load_model(ens)
    assert model.config.encoders == 2
    sketches, points = torch.rand(2, 1, 256, 256), random_points(2, 100)
    with torch.no_grad():
        torch.testing.assert_close(model.encode(sketches), ensemble.encode(sketches),
                                   rtol=0, atol=0)
        z = ensemble.encode(sketches)
        torch.testing.assert_close(model.decoder(z, points), donor.decoder(z, points),
                                   rtol=0, atol=0)
        assert not torch.equal(model.decoder(z, points), a.decoder(z, points))
    torch.testing.assert_close(torch.from_numpy(info["train_codes"]), codes, rtol=0, atol=0)
    assert info["training"]["decoder_from"]["model"] == str(further)
    other, _, _ = _member(tmp_path, "other")  # its own codes
    with pytest.raises(CheckpointError, match="other training codes.*freeze-codes"):
        combine_encoders([ens], tmp_path / "x.pt", decoder_from=other)
    assert not (tmp_path / "x.pt").exists()
