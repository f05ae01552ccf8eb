"""Decoder, encoder and training-step speed on the CPU, with the default model sizes.

    .venv/bin/python benchmarks/decoder_speed.py [--threads 2] [--repeats 9] [--no-training]

Prints medians (and the fastest repeat) of:

- per decoder (grid, paper): building the per-shape state (``prepare``) for one code, and
  query throughput on 200,000 points (paper: 20,000) with and without d D / d p (the
  decoder's ``distance_and_gradient``: by hand for the grid decoder), and d D / d p by autograd
  beside it, in the same run;
- the encoder on one sketch;
- sketch -> distances of 250,000 points (encoder + prepare + query: what sketch -> mesh at
  resolution 128 spends in the network);
- one training step of each stage at the trainer's defaults (16 garments x 2,048 points,
  Adam): decoder stage with the grid and with the paper decoder, encoder stage (16 sketches,
  augmentation excluded), fine-tuning stage; and one sketch's augmentation.

Targets (issue 3): grid decoder >= 800,000 points/s on 2 threads, its grid built in <= 0.05 s;
encoder <= 30 ms per sketch. On a machine shared with other jobs two OpenMP threads wait for
each other and the 2-thread figures collapse; the load average is printed for that reason
(compare with ``--threads 1``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import numpy as np
import torch

from sketch2cloth.model import ModelConfig, Sketch2ClothModel
from sketch2cloth.model.decoders import UDFDecoder, distance_and_gradient
from sketch2cloth.model.losses import udf_objective
from sketch2cloth.train.trainer import TrainConfig

POINTS_TARGET = 800_000
BUILD_TARGET_S = 0.05
ENCODER_TARGET_S = 0.030


def timed(fn: Callable[[], object], repeats: int, warmup: int = 2) -> tuple[float, float]:
    """(median, fastest) wall seconds of ``fn`` over ``repeats`` calls after ``warmup``."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times)


def decoder_figures(kind: str, repeats: int) -> None:
    model = Sketch2ClothModel(ModelConfig(decoder=kind)).eval()
    dec = model.decoder
    n = 200_000 if kind == "grid" else 20_000
    z = torch.randn(1, model.config.latent_dim) * 0.1
    points = torch.rand(1, n, 3) * 2 - 1
    with torch.no_grad():
        build = timed(lambda: dec.prepare(z), repeats * 2)
        state = dec.prepare(z)
        query = timed(lambda: dec.query(state, points), repeats)
    grad = timed(lambda: distance_and_gradient(dec, state, points), max(3, repeats // 2), 1)
    # The same by autograd (the base class's way), in this run, as the baseline of the above.
    autograd = timed(lambda: UDFDecoder.distance_and_gradient(dec, state, points),
                     max(3, repeats // 2), 1)
    params = sum(p.numel() for p in dec.parameters())
    print(f"{kind} decoder ({params / 1e6:.2f} M parameters): {model.config.architecture()}")
    print(f"  prepare (per shape):     {build[0] * 1e3:8.1f} ms median, {build[1] * 1e3:.1f} "
          f"fastest" + (f"   target <= {BUILD_TARGET_S * 1e3:.0f} ms" if kind == "grid" else ""))
    print(f"  query:                   {n / query[0]:10,.0f} points/s median, "
          f"{n / query[1]:,.0f} fastest"
          + (f"   target >= {POINTS_TARGET:,}" if kind == "grid" else ""))
    print(f"  query + d D / d p:       {n / grad[0]:10,.0f} points/s median, "
          f"{n / grad[1]:,.0f} fastest")
    print(f"  ... the same by autograd: {n / autograd[0]:10,.0f} points/s median, "
          f"{n / autograd[1]:,.0f} fastest ({grad[0] / autograd[0]:.2f}x its time)")
    print(f"  dense 128^3 grid:        {128 ** 3 * query[0] / n:8.2f} s")


def encoder_figures(repeats: int) -> None:
    model = Sketch2ClothModel().eval()
    sketch = torch.rand(1, 1, 256, 256)
    points = torch.rand(1, 250_000, 3) * 2 - 1
    with torch.no_grad():
        enc = timed(lambda: model.encode(sketch), repeats * 2)

        def sketch_to_field() -> torch.Tensor:
            return model.decoder.query(model.decoder.prepare(model.encode(sketch)), points)

        total = timed(sketch_to_field, repeats)
    params = sum(p.numel() for p in model.encoder.parameters())
    print(f"encoder ({params / 1e6:.2f} M parameters): {enc[0] * 1e3:.1f} ms median per sketch, "
          f"{enc[1] * 1e3:.1f} fastest   target <= {ENCODER_TARGET_S * 1e3:.0f} ms")
    print(f"sketch -> 250,000 distances (grid): {total[0]:.3f} s median, {total[1]:.3f} fastest")


def training_figures(repeats: int) -> None:
    defaults = TrainConfig.__dataclass_fields__
    b, p = defaults["batch_size"].default, defaults["points_per_shape"].default
    rng = np.random.default_rng(0)

    def step_fn(model: Sketch2ClothModel, stage: str, n_points: int) -> Callable[[], None]:
        params = list(model.decoder.parameters()) if stage == "decoder" else list(
            model.encoder.parameters()) if stage == "encoder" else list(model.parameters())
        codes = torch.nn.Parameter(torch.randn(b, model.config.latent_dim) * 0.01)
        opt = torch.optim.Adam(params + [codes], lr=1e-4)
        points = torch.rand(b, n_points, 3) * 2 - 1
        target = torch.rand(b, n_points) * 0.1
        uniform = torch.zeros(b, n_points, dtype=torch.bool)
        uniform[:, -n_points // 10:] = True
        sketches = torch.from_numpy((rng.random((b, 1, 256, 256)) < 0.05).astype(np.float32))

        def step() -> None:
            if stage == "decoder":
                loss, _ = udf_objective(model.decoder(codes, points), target, uniform, codes)
            elif stage == "encoder":
                loss = torch.nn.functional.mse_loss(model.encode(sketches), codes.detach())
            else:
                z = model.encode(sketches)
                loss, _ = udf_objective(model.decoder(z, points), target, uniform, z)
            opt.zero_grad()
            loss.backward()
            opt.step()

        return step

    grid = Sketch2ClothModel().train()
    paper = Sketch2ClothModel(ModelConfig(decoder="paper")).train()
    rows = [("decoder stage, grid", step_fn(grid, "decoder", p), f"{b} x {p}"),
            ("decoder stage, paper", step_fn(paper, "decoder", p), f"{b} x {p}"),
            ("encoder stage", step_fn(grid, "encoder", p), f"{b} sketches"),
            ("finetune stage, grid", step_fn(grid, "finetune", p), f"{b} x {p} + sketches")]
    print("training steps (Adam, the trainer's defaults):")
    for name, fn, what in rows:
        med, fast = timed(fn, max(3, repeats // 2), 1)
        print(f"  {name:<22s} {what:<24s} {med:6.2f} s median, {fast:.2f} fastest")
    augment_figure(repeats)


def augment_figure(repeats: int) -> None:
    from sketch2cloth.dataset.build import render_garment_views
    from sketch2cloth.garments.generate import generate_garment
    from sketch2cloth.train.data import draw_rng, training_sketch

    garment = generate_garment("tshirt", 0)
    packed = render_garment_views(garment.vertices, garment.faces)
    keys = iter(range(10_000))
    med, fast = timed(lambda: training_sketch(packed, draw_rng(0, next(keys))), repeats * 4)
    print(f"  sketch augmentation + normalisation: {med * 1e3:.1f} ms median per sketch, "
          f"{fast * 1e3:.1f} fastest")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--no-training", action="store_true", help="skip the training steps")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at start")
    decoder_figures("grid", args.repeats)
    decoder_figures("paper", max(3, args.repeats // 3))
    encoder_figures(args.repeats)
    if not args.no_training:
        training_figures(args.repeats)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
