"""Training a Sketch2ClothModel in three stages, resumable, on one CPU or many machines.

The paper trains encoder and decoder end to end for 2,000 epochs on two GPUs (5.5 hours).
Two CPU cores cannot afford that: every step would run the CNN and the decoder on a batch of
sketches. Training is therefore staged (``STAGES``):

1. ``decoder``: an auto-decoder (DeepSDF). Every training garment has a free latent code
   (``nn.Embedding``, initialised N(0, 0.01^2)) optimised together with the decoder on the
   paper's UDF objective (clamped L1 + latent norm + geometric regulariser). No sketches and no
   encoder: a step costs only the decoder.
2. ``encoder``: the encoder learns to regress those codes (MSE) from augmented sketches of
   random views, 85% near-front views because people draw front views. No decoder in the loop,
   so this is cheap.
3. ``finetune``: encoder and decoder together on the UDF objective from augmented sketches,
   the paper's end-to-end training, for a short time and at low rates (``schedule.py``), with
   an anchor that keeps the encoder's codes near the fitted ones (``FINETUNE_CODE_WEIGHT``):
   it closes the gap between the codes the encoder predicts and the ones the decoder was
   fitted to. ``surface_weight`` adds the squared chamfer of the decoded surface
   (``losses.surface_chamfer``), the evaluation's measure, to its loss.

Each stage runs the paper's step schedule (``schedule.py``) over its own epochs. An epoch visits
every training garment once (``batch_size`` garments a step; a remainder is left to the next
epoch's shuffle). Every random draw is keyed by (seed, stage, epoch, position), so a run
resumed from a checkpoint repeats the uninterrupted run's steps exactly.

A run folder RUN holds:

- ``checkpoint.pt``: the whole training state (model, codes, optimizer, schedule, position,
  torch RNG), written every ``checkpoint_minutes``, at each stage end and when a run stops early;
- ``model.pt``: the model alone (with the training codes, for editing), written at each stage
  end; this is what ``load_model`` and the other commands take;
- ``log.jsonl``: one JSON object per line: start, step (every ``log_every`` steps), val,
  stage_end, stop.

Cost on two idle CPU cores (torch 2.13, 2 threads), 1,000 garments (884 in the training split),
defaults (16 garments x 2,048 points a step, 55 steps an epoch): decoder stage 0.28 s a step, 16
s an epoch; encoder stage 0.29 s a step, 16 s an epoch (augmentation in the main process: a
DataLoader worker was no faster on two cores); fine-tuning 0.55 s a step, 30 s an epoch.
``DEFAULT_EPOCHS`` (100, 30, 40) thus take about 27 + 8 + 20 minutes plus validation, an hour in
all, 60-75 minutes on a machine shared with light work. Fine-tuning gets more time than the
encoder stage because it buys more per second: on 1,000 garments (decoder fitted for 6 epochs),
2 fine-tuning epochs (65 s) took the test split's clamped L1 from 0.0125 after an 8-epoch
encoder stage to 0.0114, while a 16-epoch encoder stage went from 0.0116 after its 8th epoch to
0.0113 after its 16th (150 s). On a machine shared with other jobs two OpenMP threads of one
process wait for each other and steps can get many times slower; two processes of one thread
each (``torchrun --nproc_per_node 2 ... --threads 1``, as fast as one process of two threads on
an idle machine: 0.29 s a decoder step) do not.

Under ``torchrun`` (``WORLD_SIZE`` > 1) the same entry point trains with
DistributedDataParallel (gloo on CPU, nccl on GPU): every process loads the data set, each
global batch is split among the processes (process r takes garments r, r + world, ...), gradients
are averaged, and only rank 0 validates and writes files.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import torch
import torch.distributed as torch_dist
import torch.nn.functional as F
from torch import nn
from torch.nn.parallel import DistributedDataParallel

from sketch2cloth.model import ModelConfig, ModelConfigError, Sketch2ClothModel
from sketch2cloth.model.checkpoint import (
    lineage_done,
    load_checkpoint,
    model_from_payload,
    save_checkpoint,
)
from sketch2cloth.model.decoders import DECODERS, DecoderError, UDFDecoder
from sketch2cloth.model.losses import LossConfig, clamped_l1, surface_chamfer, udf_objective
from sketch2cloth.train.data import (
    BANDS,
    BOUNDARY_SHARE,
    GarmentSet,
    PointSampler,
    SketchSamples,
    band_mix,
    clean_sketch,
    draw_generator,
    load_garments,
    read_split,
)
from sketch2cloth.train.schedule import StepSchedule

STAGES = ("decoder", "encoder", "finetune")
"""The training stages, in the order they must run."""

STAGE_IDS = {"decoder": 1, "encoder": 2, "finetune": 3}
"""Each stage's key in the random draws."""

DEFAULT_EPOCHS = {"decoder": 100, "encoder": 30, "finetune": 40}
"""Epochs per stage: on 1,000 garments about an hour on two idle CPU cores (module docstring)."""

FINETUNE_CODE_WEIGHT = 1.0
"""Weight of the fine-tuning stage's anchor: MSE between the encoder's codes and the garments'
fitted codes. The UDF loss only sees the directions of the latent space that the decoder
responds to; without the anchor Adam lets the codes drift along the others (measured: their
mean norm grew from 1.7 to 5.8 in one epoch, 21 at the paper's encoder rate), out of the
region that latent editing and the decoder know."""

ANCHOR_WEIGHT = 3e-4
"""Weight of ``anchor_encoder``'s prior, ANCHOR_WEIGHT * ||z - a||^2 with a the encoder's code for
the garment's clean front sketches. The encoder regresses codes it cannot reach: with the
shipped weights of session 9 its code for a training garment's own front sketch lay 4-7 from
the garment's fitted code (the fitted codes lie 6.5 from their mean), and in between the
decoder draws something else (a pencil skirt came out as a tank top, chamfer 16.5 x1e-3
against 0.32 from its own code). Refitted from halfway with this prior (the decoder frozen,
30 Adam steps of 4,096 points), four training garments' codes came to lie 2.1-3.4 from the
encoder's, decoding as well as before (chamfer 0.22-0.84 against 0.21-0.88); at 1e-3 (200 steps)
they came closer still (1.2-2.3) and fitted worse (0.26-1.23). On the whole training set, with
the encoder and then the decoder trained further on the moved codes, real-dev's chamfer fell
12% and the procedural test split's rose 5% (the model card's session-11 runs; not shipped)."""

SURFACE_TRUTH_POINTS = 2048
"""``surface_weight``: true surface points per garment per step (of its 24,000 stored). Their
spacing leaves a floor of up to about 4e-4 in the decoded -> truth direction, along the cloth,
which the projection along the normal does not push against."""

SURFACE_UNIFORM_POINTS = 1024
"""``surface_weight``: extra uniform points per garment per step, so that a decoded sheet far
from the cloth (which the UDF samples, drawn near the true surface, rarely reach) is seen."""

SURFACE_DRAW_KEY = 7
"""The last key of ``surface_weight``'s draws (apart from the UDF samples' of the step)."""

ANCHOR_VIEWS = (0, 1, 35)
"""The clean sketches whose encoder codes ``anchor_encoder`` averages: the front and the views
10 degrees to either side (of the 36)."""

CODE_INIT_STD = 0.01
"""Standard deviation of the auto-decoder's initial codes."""

VAL_POINTS = 8192
"""Points per garment in validation (fixed draw)."""

VAL_FIT_GARMENTS = 64
"""Training garments on which the decoder stage measures its fit."""

CHECKPOINT = "checkpoint.pt"
MODEL = "model.pt"
LOG = "log.jsonl"


class TrainError(ValueError):
    """Training settings or a run folder that cannot be used."""


@dataclass
class TrainConfig:
    """Settings of a training run (``sketch2cloth train`` flags).

    data: the data set folder. out: the run folder.
    stages: which stages to run, in ``STAGES`` order.
    epochs: epochs of each stage.
    batch_size: garments per step (all processes together).
    points_per_shape: UDF samples drawn per garment per step.
    decoder: "grid" or "paper".
    workers: DataLoader worker processes for sketch augmentation (0: the main process).
    seed: seeds the initial weights and every random draw.
    val_every: validate every this many epochs (0: only at the end of each stage).
    device: "auto" (cuda if available), "cpu", "cuda" or "cuda:N".
    threads: torch threads per process on a CPU; None for the cores divided by the processes
        on this machine.
    checkpoint_minutes: how often to write checkpoint.pt within a stage.
    log_every: steps between log.jsonl step lines.
    max_steps: stop (with a checkpoint) after this many steps in this invocation.
    max_minutes: stop (with a checkpoint) after this much wall time in this invocation.
    resume: continue the run in ``out`` from its checkpoint.
    init_from: a new run starts from this model file (``model.pt`` of a run, or the shipped
        model): its networks, and the fitted code of every training garment it knows. Garments it
        does not know start at the mean of its codes. Use it to grow a data set without
        refitting the decoder from scratch.
    freeze_decoder: the decoder stage optimises only the codes (DeepSDF's auto-decoder
        inference): with ``init_from`` it fits codes for new garments to a trained decoder.
        The finetune stage then trains only the encoder, on the UDF loss through the frozen
        decoder (and the code anchor), so the decoder's surfaces stay as they are (the joint
        finetune blurred them, see the model card).
    anchor_encoder: with ``init_from`` and its trained encoder, the decoder stage starts
        every code halfway between its fitted value and the encoder's code a for the garment's
        clean front sketches (``ANCHOR_VIEWS``) and adds ``ANCHOR_WEIGHT`` * ||z - a||^2 to
        the loss: the codes move toward what the encoder can predict while they keep fitting
        their garments (with ``freeze_decoder``, the decoder as it is). An encoder stage on
        the moved codes then follows.
    freeze_codes: the decoder stage trains only the decoder, every code kept as ``init_from``
        has it: the encoder, trained to regress those codes, stays valid, so a decoder can be
        trained further (another boundary weight, more epochs) without retraining the encoder.
    fresh_encoder: with ``init_from``, the encoder starts from new random weights (seeded)
        rather than the model's: to retrain it, with other augmentation or more epochs, on a
        decoder and codes kept as they are. From an ensemble it is one encoder (the run's
        model holds it alone), which ``combine_encoders`` can add to the ensemble's members.
        When ``init_from`` knows a code for every training garment, its decoder stage counts
        as done, so ``--stage encoder`` can run at once.
    new_codes_only: with ``init_from``, the decoder stage fits only the codes of the training
        garments the model has none for: the decoder is frozen (``freeze_decoder`` is implied)
        and every known code stays exactly as it was, so growing a data set costs steps for
        the new garments alone. Each new code starts at the model's encoder code for its
        garment's clean front sketches (``ANCHOR_VIEWS``; the mean code if the model has no
        trained encoder), which lies nearer its garment than the mean does.
    planes: the side of the grid decoder's fine planes (``FinePlanes``; 0: none). A new run
        builds its decoder with them; with ``init_from`` they are added to the model's
        decoder, where they start out adding nothing, so it draws what it drew until they are
        trained (``planes_only`` trains them alone).
    planes_only: the decoder stage trains only the decoder's fine planes: codes and the rest of
        the decoder are kept exactly (``freeze_codes`` is implied), so the encoders stay valid
        and the decoder can only add detail to what it drew.
    progress: show tqdm bars (rank 0 only).
    boundary_share, boundary_weight: on data sets with a boundary band, the share of each
        garment's points drawn from it and their weight in the L1 term (``LossConfig``).
    oversample: family -> k: every epoch of every stage draws each training garment of that
        family k times instead of once (an epoch grows accordingly), for a family the model
        finds hard, such as jackets, whose open fronts are a small part of the data. Empty
        (the default) gives the plain shuffle.
    surface_weight: the finetune stage adds this times ``surface_chamfer`` (the squared
        chamfer between the decoded and the true surfaces, as the evaluation measures it) to
        its UDF loss; 0 (the default) leaves it out.
    model: the architecture of a new run; None for ``ModelConfig(decoder=decoder)``. A run
        that exists keeps its own.
    """

    data: Path
    out: Path
    stages: tuple[str, ...] = STAGES
    epochs: dict[str, int] = field(default_factory=lambda: dict(DEFAULT_EPOCHS))
    batch_size: int = 16
    points_per_shape: int = 2048
    decoder: str = "grid"
    workers: int = 0
    seed: int = 0
    val_every: int = 10
    device: str = "auto"
    threads: int | None = None
    checkpoint_minutes: float = 5.0
    log_every: int = 10
    max_steps: int | None = None
    max_minutes: float | None = None
    resume: bool = False
    progress: bool = True
    model: ModelConfig | None = None
    init_from: Path | None = None
    freeze_decoder: bool = False
    freeze_codes: bool = False
    fresh_encoder: bool = False
    anchor_encoder: bool = False
    new_codes_only: bool = False
    planes: int = 0
    planes_only: bool = False
    boundary_share: float = BOUNDARY_SHARE
    boundary_weight: float = LossConfig.boundary_weight
    oversample: dict[str, int] = field(default_factory=dict)
    surface_weight: float = 0.0

    def __post_init__(self) -> None:
        self.data, self.out = Path(self.data), Path(self.out)
        if self.init_from is not None:
            self.init_from = Path(self.init_from)
        if self.model is not None:
            self.decoder = self.model.decoder
        unknown = [s for s in self.stages if s not in STAGES]
        if unknown or not self.stages:
            raise TrainError(f"stages must be among {STAGES}, got {self.stages}")
        self.stages = tuple(s for s in STAGES if s in self.stages)
        self.epochs = {**DEFAULT_EPOCHS, **self.epochs}
        checks = {
            "batch size": self.batch_size >= 1, "points per shape": self.points_per_shape >= 4,
            "epochs": all(isinstance(e, int) and e >= 0 for e in self.epochs.values()),
            "workers": self.workers >= 0, "val every": self.val_every >= 0,
            "checkpoint minutes": self.checkpoint_minutes > 0, "log every": self.log_every >= 1,
            "max steps": self.max_steps is None or self.max_steps >= 1,
            "max minutes": self.max_minutes is None or self.max_minutes > 0,
            "threads": self.threads is None or self.threads >= 1,
            "boundary share": 0 <= self.boundary_share < 1,
            "boundary weight": self.boundary_weight > 0,
            "surface weight": self.surface_weight >= 0,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            raise TrainError(f"bad training settings: {', '.join(bad)} ({self})")
        for family, k in self.oversample.items():
            if not isinstance(k, int) or isinstance(k, bool) or not 1 <= k <= 100:
                raise TrainError(f"oversample: {family} needs a whole factor from 1 to 100, "
                                 f"got {k!r}")
        if self.freeze_codes and self.freeze_decoder:
            raise TrainError("freeze_codes (--freeze-codes) with freeze_decoder "
                             "(--freeze-decoder) leaves the decoder stage nothing to train")
        if self.freeze_codes and self.init_from is None:
            raise TrainError("freeze_codes (--freeze-codes) needs init_from (--init-from): "
                             "fresh codes are random and must be fitted")
        if self.fresh_encoder and self.init_from is None:
            raise TrainError("fresh_encoder (--fresh-encoder) needs init_from (--init-from): "
                             "without it every network starts fresh anyway")
        if self.anchor_encoder and (self.init_from is None or self.fresh_encoder
                                    or self.freeze_codes):
            raise TrainError("anchor_encoder (--anchor-encoder) needs init_from (--init-from) "
                             "with its trained encoder (no --fresh-encoder) and codes free to "
                             "move (no --freeze-codes)")
        if self.new_codes_only:
            if self.init_from is None or self.freeze_codes or self.anchor_encoder:
                raise TrainError("new_codes_only (--new-codes-only) needs init_from "
                                 "(--init-from), whose codes it keeps, and fits the new codes "
                                 "alone (no --freeze-codes or --anchor-encoder)")
            self.freeze_decoder = True
        if (self.planes or self.planes_only) and self.decoder != "grid":
            raise TrainError("planes (--planes, --planes-only) are a grid decoder's")
        if self.planes_only:
            if self.init_from is None or self.freeze_decoder or self.new_codes_only \
                    or self.anchor_encoder:
                raise TrainError("planes_only (--planes-only) needs init_from (--init-from) and "
                                 "trains the planes alone (no --freeze-decoder, "
                                 "--new-codes-only or --anchor-encoder)")
            self.freeze_codes = True
        if self.surface_weight > 0 and "finetune" not in self.stages:
            raise TrainError("surface_weight (--surface-weight) weighs a term of the finetune "
                             f"stage's loss; stages {self.stages} do not include it")
        if self.decoder not in DECODERS:
            raise TrainError(f"decoder must be one of {sorted(DECODERS)}, got {self.decoder!r}")

    def exactness_key(self) -> dict:
        """The settings a resumed stage must share with the interrupted one."""
        return {"batch_size": self.batch_size, "points_per_shape": self.points_per_shape,
                "seed": self.seed, "decoder": self.decoder,
                "freeze_decoder": self.freeze_decoder, "freeze_codes": self.freeze_codes,
                "anchor_encoder": self.anchor_encoder,
                "new_codes_only": self.new_codes_only,
                "planes_only": self.planes_only,
                "boundary_share": self.boundary_share,
                "boundary_weight": self.boundary_weight,
                "surface_weight": self.surface_weight,
                "oversample": dict(sorted(self.oversample.items()))}


@dataclass
class TrainResult:
    """What a ``train`` call did.

    finished: every requested stage is done (False when it stopped at max_steps/max_minutes).
    done: all stages done in the run folder so far.
    steps: optimizer steps taken in this call.
    seconds: wall time of this call.
    last_val: the last validation metrics.
    """

    out: Path
    finished: bool
    done: list[str]
    steps: int
    seconds: float
    last_val: dict


def _with_planes(model: Sketch2ClothModel, resolution: int, path: Path) -> Sketch2ClothModel:
    """``model`` with fine planes of side ``resolution`` added to its grid decoder, every other
    weight as it was (the planes start out adding nothing)."""
    if model.config.plane_resolution:
        raise TrainError(f"--planes: {path}'s decoder has fine planes already")
    try:
        grown = Sketch2ClothModel(replace(model.config, plane_resolution=resolution))
    except (ModelConfigError, DecoderError) as exc:
        raise TrainError(f"--planes {resolution}: {exc}") from exc
    missing, unexpected = grown.load_state_dict(model.state_dict(), strict=False)
    if unexpected or any(not k.startswith("decoder.planes.") for k in missing):
        raise TrainError(f"--planes: {path} does not fit the grown model "
                         f"(missing {missing}, unexpected {unexpected})")
    return grown


# --------------------------------------------------------------------------------------------
# Processes and devices


@dataclass
class _Dist:
    rank: int
    world: int
    device: torch.device

    @property
    def main(self) -> bool:
        return self.rank == 0


def _setup_processes(device: str, threads: int | None) -> _Dist:
    """Join the torchrun process group if there is one; pick the device and the threads."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise TrainError(f"--device {device}: no CUDA device is available")
    if device == "cuda":
        device = f"cuda:{local_rank}" if world > 1 else "cuda"
    dev = torch.device(device)
    if dev.type == "cuda":
        if dev.index is not None:
            torch.cuda.set_device(dev)
    else:
        local_world = int(os.environ.get("LOCAL_WORLD_SIZE", str(world)))
        torch.set_num_threads(threads or max(1, (os.cpu_count() or 1) // local_world))
    if world > 1 and not torch_dist.is_initialized():
        torch_dist.init_process_group("nccl" if dev.type == "cuda" else "gloo")
    try:  # OpenCV (sketch augmentation) must not compete with torch for the cores
        import cv2

        cv2.setNumThreads(1)
    except ImportError:  # pragma: no cover - opencv is a dependency
        pass
    return _Dist(rank, world, dev)


def _barrier(dist: _Dist) -> None:
    if dist.world > 1:
        torch_dist.barrier()


# --------------------------------------------------------------------------------------------
# Trainable modules of the stages


class AutoDecoder(nn.Module):
    """Decoder + one free code per training garment: (garments, points) -> (distances, codes)."""

    def __init__(self, decoder: UDFDecoder, codes: nn.Embedding) -> None:
        super().__init__()
        self.decoder = decoder
        self.codes = codes

    def forward(self, garments: torch.Tensor, points: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        """(B,) int64 garment indices, (B, N, 3) points -> (B, N) distances, (B, L) codes."""
        z = self.codes(garments)
        return self.decoder(z, points), z


class SketchToUDF(nn.Module):
    """The full model for fine-tuning: (sketches, points) -> (distances, codes)."""

    def __init__(self, model: Sketch2ClothModel) -> None:
        super().__init__()
        self.model = model

    def forward(self, sketches: torch.Tensor, points: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, 1, 256, 256) sketches, (B, N, 3) points -> (B, N) distances, (B, L) codes."""
        z = self.model.encode(sketches)
        return self.model.decoder(z, points), z


class _Batches:
    """The batch sampler of a stage's DataLoader: the keys of the current epoch's batches."""

    def __init__(self) -> None:
        self.batches: list[list[tuple[int, ...]]] = []

    def __iter__(self) -> Iterator[list[tuple[int, ...]]]:
        return iter(self.batches)

    def __len__(self) -> int:
        return len(self.batches)


def _worker_init(_: int) -> None:
    import cv2

    cv2.setNumThreads(1)


# --------------------------------------------------------------------------------------------
# The trainer


class Trainer:
    """Runs the requested stages of a run folder; see the module docstring."""

    def __init__(self, config: TrainConfig) -> None:
        self.cfg = config
        self.dist = _setup_processes(config.device, config.threads)
        self.t_start = time.perf_counter()
        self.steps_this_call = 0
        self.last_val: dict = {}
        self._last_save = time.perf_counter()
        self._log_file = None
        torch.manual_seed(config.seed)
        split = read_split(config.data)
        if not split.get("train"):
            raise TrainError(f"{config.data} has no training garments")
        families = {_family(gid) for gid in split["train"]}
        missing = sorted(set(config.oversample) - families)
        if missing:
            raise TrainError(f"--oversample names families with no training garment in "
                             f"{config.data}: {', '.join(missing)} (it has "
                             f"{', '.join(sorted(families))})")
        self.train_set = load_garments(config.data, split["train"])
        self.test_set = load_garments(config.data, split["test"]) if split.get("test") else None
        if min(config.batch_size, len(self.train_set)) < self.dist.world:
            raise TrainError(f"a batch of {min(config.batch_size, len(self.train_set))} "
                             f"garments cannot be split among {self.dist.world} processes")
        self.sampler = PointSampler(
            self.train_set.band_bounds, config.points_per_shape,
            band_mix(len(self.train_set.band_bounds), config.boundary_share))
        bands = len(self.train_set.band_bounds)
        # surface_weight's draws: one band each (the true surfaces; far-sheet candidates).
        self.surface_samplers = tuple(
            PointSampler(self.train_set.band_bounds, count,
                         tuple(float(i == BANDS.index(band)) for i in range(bands)))
            for band, count in (("surface", SURFACE_TRUTH_POINTS),
                                ("uniform", SURFACE_UNIFORM_POINTS)))
        self.loss_config = LossConfig(boundary_weight=config.boundary_weight)
        self.parent: dict | None = None  # the model an --init-from run started from
        self.anchors: torch.Tensor | None = None  # anchor_encoder's codes, per training garment
        self.new_rows: list[int] | None = None  # training garments init_from knew no code for
        self._restore_or_init()

    # ---- state --------------------------------------------------------------------------

    def _restore_or_init(self) -> None:
        cfg = self.cfg
        path = cfg.out / CHECKPOINT
        self.progress: dict | None = None
        self.optimizer_state: dict | None = None
        self.history: list[dict] = []
        self.init_note: dict | None = None
        self.inherited: list[str] = []  # stages an --init-from model stands in for
        self.done: list[str] = []
        self.elapsed_before = 0.0
        if not path.exists():
            if cfg.resume:
                raise TrainError(f"--resume: {path} does not exist")
            if cfg.init_from is not None:
                self._init_from(cfg.init_from)
            else:
                config = cfg.model or ModelConfig(decoder=cfg.decoder)
                try:
                    self.model = Sketch2ClothModel(replace(config, plane_resolution=cfg.planes)
                                                   if cfg.planes else config)
                except DecoderError as exc:
                    raise TrainError(f"--planes {cfg.planes}: {exc}") from exc
                self.codes = nn.Embedding(len(self.train_set), self.model.config.latent_dim)
                nn.init.normal_(self.codes.weight, 0.0, CODE_INIT_STD)
        else:
            payload = load_checkpoint(path)
            extra = payload["extra"]
            self.model = model_from_payload(payload)
            if self.model.config.decoder != cfg.decoder:
                raise TrainError(f"{cfg.out} trains a {self.model.config.decoder!r} decoder, "
                                 f"not {cfg.decoder!r}")
            if extra["train_ids"] != self.train_set.ids:
                raise TrainError(f"{cfg.out} was trained on other garments than the training "
                                 f"split of {cfg.data}")
            self.codes = nn.Embedding.from_pretrained(extra["codes"], freeze=False)
            self.parent = extra.get("parent")
            self.inherited = list(extra.get("inherited", []))
            self.new_rows = extra.get("new_rows")
            self.done = list(extra["done"])
            self.history = list(extra["history"])
            self.elapsed_before = float(extra["elapsed_s"])
            if extra["progress"] is not None:
                if not cfg.resume:
                    raise TrainError(f"{cfg.out} has an interrupted {extra['progress']['stage']} "
                                     f"stage: pass --resume to continue it, or use another --out")
                legacy = {"freeze_decoder": False, "freeze_codes": False, "anchor_encoder": False,
                          "new_codes_only": False, "planes_only": False,
                          "boundary_share": 0.0, "boundary_weight": 1.0, "oversample": {},
                          "surface_weight": 0.0}
                if {**legacy, **extra["settings"]} != cfg.exactness_key():
                    raise TrainError(f"--resume needs the interrupted stage's settings "
                                     f"{extra['settings']}, got {cfg.exactness_key()}")
                self.progress = dict(extra["progress"])
                self.optimizer_state = extra["optimizer"]
                torch.set_rng_state(extra["torch_rng"])
        self.model.to(self.dist.device)
        self.codes.to(self.dist.device)

    def _init_from(self, path: Path) -> None:
        """Networks and known codes from a model file; new garments start at the mean code."""
        if not path.is_file():
            raise TrainError(f"--init-from: {path} is not a model file")
        payload = load_checkpoint(path)
        self.model = model_from_payload(payload)
        self.parent = {"model": str(path), "training": payload.get("training") or {}}
        if self.model.config.decoder != self.cfg.decoder:
            raise TrainError(f"--init-from: {path} has a {self.model.config.decoder!r} decoder, "
                             f"not {self.cfg.decoder!r}")
        if self.cfg.planes:
            self.model = _with_planes(self.model, self.cfg.planes, path)
        if self.cfg.planes_only and self.model.decoder.planes is None:
            raise TrainError(f"--planes-only: {path}'s decoder has no fine planes (add them "
                             f"with --planes R)")
        extra = payload.get("extra") or {}
        known_codes, known_ids = extra.get("codes"), extra.get("train_ids")
        if known_codes is None or not known_ids:
            raise TrainError(f"--init-from: {path} holds no training codes")
        row = {gid: k for k, gid in enumerate(known_ids)}
        codes = known_codes.mean(dim=0, keepdim=True).repeat(len(self.train_set), 1)
        hits = [(k, row[gid]) for k, gid in enumerate(self.train_set.ids) if gid in row]
        if hits:
            mine, theirs = (torch.tensor(c) for c in zip(*hits, strict=True))
            codes[mine] = known_codes[theirs]
        self.codes = nn.Embedding.from_pretrained(codes.clone(), freeze=False)
        known = {k for k, _ in hits}
        self.new_rows = [k for k in range(len(self.train_set)) if k not in known]
        has_encoder = "encoder" in lineage_done(payload.get("training"))
        start = "mean"
        if self.cfg.new_codes_only:
            if not self.new_rows:
                raise TrainError(f"--new-codes-only: {path} already holds a code for every "
                                 f"training garment of {self.cfg.data}: no new code to fit")
            if has_encoder:
                self.model.to(self.dist.device)
                with torch.no_grad():
                    self.codes.weight[self.new_rows] = self._encoder_anchors(
                        torch.tensor(self.new_rows)).to(self.codes.weight)
                start = "encoder"
        if not self.new_rows:
            self.inherited = ["decoder"]
            if has_encoder and not self.cfg.fresh_encoder:
                self.inherited.append("encoder")
        members = self.model.config.encoders
        if self.cfg.fresh_encoder:
            # One fresh encoder, also from an ensemble: the run's model holds it alone, with
            # the decoder and codes its members read, and ``combine-encoders`` adds it to them
            # (training a fresh ensemble through its mean would cost a pass per member).
            torch.manual_seed(self.cfg.seed)
            fresh = Sketch2ClothModel(replace(self.model.config, encoders=1))
            fresh.decoder.load_state_dict(self.model.decoder.state_dict())
            self.model = fresh
        self.init_note = {"model": str(path), "known_codes": len(hits),
                          "new_codes": len(self.new_rows),
                          "fresh_encoder": self.cfg.fresh_encoder,
                          **({"encoders_of_model": members}
                             if self.cfg.fresh_encoder and members > 1 else {}),
                          **({"new_codes_start": start} if self.cfg.new_codes_only else {})}

    def _state(self, optimizer: torch.optim.Optimizer | None) -> dict:
        return {
            "codes": self.codes.weight.detach().cpu(), "train_ids": self.train_set.ids,
            "done": self.done, "history": self.history, "progress": self.progress,
            "optimizer": optimizer.state_dict() if optimizer is not None else None,
            "settings": self.cfg.exactness_key(), "torch_rng": torch.get_rng_state(),
            "elapsed_s": self.elapsed_before + time.perf_counter() - self.t_start,
            "parent": self.parent, "inherited": self.inherited, "new_rows": self.new_rows,
        }

    def summary(self) -> dict:
        """The training summary stored in checkpoints (and shown by load_model's info)."""
        recipe_path = self.cfg.data / "dataset.json"
        recipe = json.loads(recipe_path.read_text()) if recipe_path.exists() else {}
        return {
            "data": str(self.cfg.data), "data_recipe": recipe,
            "train_garments": len(self.train_set),
            "test_garments": len(self.test_set) if self.test_set is not None else 0,
            "stages": self.history, "done": self.done,
            "settings": {**self.cfg.exactness_key(), "epochs": self.cfg.epochs,
                         "world_size": self.dist.world, "device": str(self.dist.device)},
            "hardware": {"machine": platform.machine(), "processor": platform.processor(),
                         "cpu_count": os.cpu_count(), "torch": str(torch.__version__),
                         "threads": torch.get_num_threads()},
            "wall_s": round(self.elapsed_before + time.perf_counter() - self.t_start, 1),
            # A run grown from another model keeps that model's own summary: its lineage.
            "init_from": self.parent,
        }

    def _save(self, optimizer: torch.optim.Optimizer | None, model_too: bool = False) -> None:
        if not self.dist.main:
            return
        save_checkpoint(self.cfg.out / CHECKPOINT, self.model, extra=self._state(optimizer),
                        training=self.summary())
        if model_too:
            save_checkpoint(self.cfg.out / MODEL, self.model,
                            extra={"codes": self.codes.weight.detach().cpu(),
                                   "train_ids": self.train_set.ids},
                            training=self.summary())
        self._last_save = time.perf_counter()

    def _log(self, event: str, **fields: object) -> None:
        if not self.dist.main:
            return
        if self._log_file is None:
            self.cfg.out.mkdir(parents=True, exist_ok=True)
            self._log_file = open(self.cfg.out / LOG, "a")  # closed in run()
        record = {"event": event, "time": round(time.time(), 3), **fields}
        self._log_file.write(json.dumps(record) + "\n")
        self._log_file.flush()

    # ---- the run ------------------------------------------------------------------------

    def run(self) -> TrainResult:
        """Run (or continue) the requested stages; returns what was done."""
        cfg = self.cfg
        try:
            todo = self._stages_to_run()
            self._log("start", stages=todo, resume=cfg.resume, world=self.dist.world,
                      device=str(self.dist.device), settings=cfg.exactness_key(),
                      epochs=cfg.epochs)
            if self.init_note is not None:
                self._log("init_from", **self.init_note)
            finished = True
            for stage in todo:
                if not self._run_stage(stage):
                    finished = False
                    break
            seconds = time.perf_counter() - self.t_start
            return TrainResult(cfg.out, finished, list(self.done), self.steps_this_call,
                               seconds, self.last_val)
        finally:
            if self._log_file is not None:
                self._log_file.close()
                self._log_file = None

    def _stages_to_run(self) -> list[str]:
        cfg = self.cfg
        if self.progress is not None:
            current = self.progress["stage"]
            return [current] + [s for s in cfg.stages if STAGES.index(s) > STAGES.index(current)]
        again = [s for s in cfg.stages if s in self.done]
        if again and not cfg.resume:
            raise TrainError(f"stage(s) {', '.join(again)} already done in {cfg.out}: use "
                             f"another --out, --stage for a later stage, or --resume")
        todo = [s for s in cfg.stages if s not in self.done]
        for stage in todo:
            needs = STAGES[:STAGES.index(stage)]
            missing = [s for s in needs
                       if s not in self.done and s not in todo and s not in self.inherited]
            if missing:
                raise TrainError(f"stage {stage} needs the {', '.join(missing)} stage(s) done "
                                 f"first in {cfg.out}")
        return todo

    def _modules(self, stage: str) -> tuple[nn.Module, list[dict]]:
        """The module a stage trains and its named optimizer groups."""
        if stage == "decoder":
            module: nn.Module = AutoDecoder(self.model.decoder, self.codes)
            groups = ([] if self.cfg.freeze_codes
                      else [{"name": "codes", "params": [self.codes.weight]}])
            if self.cfg.planes_only:
                groups.insert(0, {"name": "decoder",
                                  "params": self.model.decoder.plane_parameters()})
            elif not self.cfg.freeze_decoder:
                groups.insert(0, {"name": "decoder",
                                  "params": list(self.model.decoder.parameters())})
        elif stage == "encoder":
            module = self.model.encoder
            groups = [{"name": "encoder", "params": list(self.model.encoder.parameters())}]
        else:
            module = SketchToUDF(self.model)
            groups = [{"name": "encoder", "params": list(self.model.encoder.parameters())}]
            if not self.cfg.freeze_decoder:
                groups.append({"name": "decoder",
                               "params": list(self.model.decoder.parameters())})
        return module, groups

    def _epoch_batches(self, stage: str, epoch: int) -> list[torch.Tensor]:
        """The global batches of an epoch: (B,) int64 garment indices each."""
        pool = self._epoch_pool(stage)
        n = len(pool)
        b = min(self.cfg.batch_size, n)
        perm = pool[torch.randperm(n, generator=draw_generator(self.cfg.seed, STAGE_IDS[stage],
                                                                epoch))]
        return [perm[i * b:(i + 1) * b] for i in range(n // b)]

    def _epoch_pool(self, stage: str) -> torch.Tensor:
        """Every training garment's index once, and again for each extra draw ``oversample``
        asks of its family (the decoder stage of ``new_codes_only``: the new garments only)."""
        ids = self.train_set.ids
        rows = list(range(len(ids)))
        if stage == "decoder" and self.cfg.new_codes_only:
            rows = list(self.new_rows or [])
        extra = [i for i in rows for _ in range(self.cfg.oversample.get(_family(ids[i]), 1) - 1)]
        return torch.tensor(rows + extra, dtype=torch.int64)

    def _run_stage(self, stage: str) -> bool:
        """Train one stage from its saved position; False when stopped early."""
        cfg, dist = self.cfg, self.dist
        if self.progress is not None and self.progress["stage"] == stage:
            epochs = int(self.progress["epochs"])
            schedule = StepSchedule(**self.progress["schedule"])
            epoch, batch, step = (int(self.progress[k]) for k in ("epoch", "batch", "step"))
            stage_seconds = float(self.progress["seconds"])
            ema = self.progress["loss_ema"]
            self._log("resume", stage=stage, epoch=epoch, batch=batch, step=step)
        else:
            epochs = cfg.epochs[stage]
            schedule = StepSchedule.for_stage(stage, max(epochs, 1))
            epoch, batch, step, stage_seconds, ema = 0, 0, 0, 0.0, None
            self.optimizer_state = None
        if stage == "decoder" and cfg.anchor_encoder:
            if "encoder" not in self.done and "encoder" not in self.inherited:
                raise TrainError("anchor_encoder (--anchor-encoder) needs a trained encoder: "
                                 f"{cfg.init_from} has none")
            # The decoder stage does not train the encoder, so a resumed stage computes the
            # same anchors; its codes were moved halfway when it began.
            self.anchors = self._encoder_anchors()
            if self.progress is None:
                with torch.no_grad():
                    self.codes.weight.copy_(0.5 * (self.codes.weight + self.anchors))
        module, groups = self._modules(stage)
        # What the optimizer trains is what needs gradients (frozen decoder or codes do not).
        trains = {id(p) for group in groups for p in group["params"]}
        params = [*self.model.parameters(), self.codes.weight]
        for p in params:
            p.requires_grad_(id(p) in trains)
        module.train()
        self.model.train()
        trained = module
        if dist.world > 1:
            trained = DistributedDataParallel(module, device_ids=[dist.device.index]
                                              if dist.device.type == "cuda" else None)
        optimizer = torch.optim.Adam(groups, lr=schedule.lr_init)
        if self.optimizer_state is not None:
            optimizer.load_state_dict(self.optimizer_state)
            self.optimizer_state = None
        n_batches = len(self._epoch_batches(stage, 0))
        loader, batches = self._sketch_loader(stage)
        from tqdm import tqdm

        bar = tqdm(total=epochs * n_batches, initial=epoch * n_batches + batch, unit="step",
                   desc=stage, dynamic_ncols=True, disable=not (cfg.progress and dist.main),
                   file=sys.stderr)
        t_stage = time.perf_counter() - stage_seconds
        try:
            while epoch < epochs:
                rates = schedule.apply(optimizer, epoch)
                all_batches = self._epoch_batches(stage, epoch)
                sketch_iter = self._sketch_batches(loader, batches, stage, epoch, all_batches,
                                                   batch)
                for b in range(batch, len(all_batches)):
                    t = time.perf_counter()
                    garments = all_batches[b][dist.rank::dist.world]
                    loss, parts = self._step(stage, trained, optimizer, epoch, b, garments,
                                             sketch_iter)
                    step += 1
                    self.steps_this_call += 1
                    ema = loss if ema is None else 0.9 * ema + 0.1 * loss
                    bar.update(1)
                    bar.set_postfix(loss=f"{ema:.4g}", epoch=epoch, lr=f"{max(rates.values()):.2g}")
                    if step % cfg.log_every == 0 or b == len(all_batches) - 1:
                        self._log("step", stage=stage, epoch=epoch, batch=b, step=step,
                                  loss=loss, **parts, lr=rates,
                                  step_s=round(time.perf_counter() - t, 4))
                    position = (epoch, b + 1)
                    if b + 1 == len(all_batches):
                        position = (epoch + 1, 0)
                    self.progress = {"stage": stage, "epochs": epochs,
                                     "schedule": schedule.to_dict(), "epoch": position[0],
                                     "batch": position[1], "step": step, "loss_ema": ema,
                                     "seconds": time.perf_counter() - t_stage}
                    if self._should_stop():
                        self._save(optimizer)
                        self._log("stop", stage=stage, epoch=position[0], batch=position[1],
                                  step=step, reason="max_steps or max_minutes reached")
                        return False
                    if (time.perf_counter() - self._last_save) / 60.0 >= cfg.checkpoint_minutes:
                        self._save(optimizer)
                epoch, batch = epoch + 1, 0
                if cfg.val_every and epoch % cfg.val_every == 0 and epoch < epochs:
                    self._validate(stage, epoch)
        finally:
            bar.close()
            for p in params:
                p.requires_grad_(True)
        val = self._validate(stage, epochs)
        seconds = time.perf_counter() - t_stage
        self.history.append({"stage": stage, "epochs": epochs, "steps": step,
                             "seconds": round(seconds, 1), "final_loss": ema, "val": val})
        self.progress = None
        if stage not in self.done:
            self.done.append(stage)
        self._save(None, model_too=True)
        self._log("stage_end", stage=stage, epochs=epochs, steps=step, seconds=round(seconds, 1),
                  final_loss=ema, val=val)
        _barrier(dist)
        return True

    def _should_stop(self) -> bool:
        """max_steps reached, or max_minutes (rank 0's clock decides for every process)."""
        cfg = self.cfg
        if cfg.max_steps is not None and self.steps_this_call >= cfg.max_steps:
            return True
        if cfg.max_minutes is None:
            return False
        late = (time.perf_counter() - self.t_start) / 60.0 >= cfg.max_minutes
        if self.dist.world > 1:
            flag = torch.tensor([float(late)], device=self.dist.device)
            torch_dist.broadcast(flag, 0)
            late = bool(flag.item())
        return late

    # ---- sketches -----------------------------------------------------------------------

    def _sketch_loader(self, stage: str
                       ) -> tuple[torch.utils.data.DataLoader | None, _Batches | None]:
        if stage == "decoder":
            return None, None
        batches = _Batches()
        loader = torch.utils.data.DataLoader(
            SketchSamples(self.train_set), batch_sampler=batches, num_workers=self.cfg.workers,
            persistent_workers=self.cfg.workers > 0, worker_init_fn=_worker_init,
            prefetch_factor=2 if self.cfg.workers > 0 else None)
        return loader, batches

    def _sketch_batches(self, loader: torch.utils.data.DataLoader | None,
                        batches: _Batches | None, stage: str, epoch: int,
                        all_batches: list[torch.Tensor], start: int
                        ) -> Iterator[tuple[torch.Tensor, torch.Tensor]] | None:
        """This process's sketches for the epoch's batches from ``start`` on."""
        if loader is None or batches is None:
            return None
        cfg, dist = self.cfg, self.dist
        b = len(all_batches[0])
        batches.batches = [
            [(int(g), cfg.seed, STAGE_IDS[stage], epoch, k * b + j)
             for j, g in list(enumerate(all_batches[k].tolist()))[dist.rank::dist.world]]
            for k in range(start, len(all_batches))]
        return iter(loader)

    # ---- steps --------------------------------------------------------------------------

    def _step(self, stage: str, module: nn.Module, optimizer: torch.optim.Optimizer,
              epoch: int, batch: int, garments: torch.Tensor,
              sketch_iter: Iterator | None) -> tuple[float, dict[str, float]]:
        dev = self.dist.device
        if stage != "encoder":
            points, target, uniform = self.sampler.sample(
                self.train_set, garments,
                draw_generator(self.cfg.seed, STAGE_IDS[stage], epoch, batch, self.dist.rank))
            points, target, uniform = points.to(dev), target.to(dev), uniform.to(dev)
            boundary = self.sampler.boundary_mask(len(garments)).to(dev)
        if stage == "decoder":
            pred, z = module(garments.to(dev), points)
            loss, parts = udf_objective(pred, target, uniform, z, self.loss_config, boundary)
            if self.anchors is not None:
                pull = ANCHOR_WEIGHT * (z - self.anchors[garments.to(dev)]).square().sum(1).mean()
                loss = loss + pull
                parts["anchor"] = float(pull.detach())
        else:
            sketches, sketch_garments = next(sketch_iter)
            if not torch.equal(sketch_garments, garments):
                raise RuntimeError("sketch batches out of step with the garment batches")
            sketches = sketches.to(dev)
            if stage == "encoder":
                z = module(sketches)
                loss = F.mse_loss(z, self.codes.weight[garments.to(dev)].detach())
                parts = {"mse": float(loss.detach())}
            else:
                pred, z = module(sketches, points)
                loss, parts = udf_objective(pred, target, uniform, z, self.loss_config,
                                            boundary)
                anchor = F.mse_loss(z, self.codes.weight[garments.to(dev)].detach())
                loss = loss + FINETUNE_CODE_WEIGHT * anchor
                parts["code_mse"] = float(anchor.detach())
                if self.cfg.surface_weight > 0:
                    truth, extra = self._surface_draw(stage, epoch, batch, garments)
                    term = surface_chamfer(self.model.decoder, z,
                                           torch.cat([points, extra.to(dev)], dim=1),
                                           truth.to(dev))
                    loss = loss + self.cfg.surface_weight * term
                    parts["chamfer"] = float(term.detach())
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        return float(loss.detach()), parts

    def _surface_draw(self, stage: str, epoch: int, batch: int, garments: torch.Tensor
                      ) -> tuple[torch.Tensor, torch.Tensor]:
        """``surface_weight``'s points of a step: (B, SURFACE_TRUTH_POINTS, 3) of the garments'
        surface band (the true surfaces) and (B, SURFACE_UNIFORM_POINTS, 3) more of their
        uniform band (candidates for a decoded sheet far from the cloth), drawn apart from the
        UDF samples."""
        g = draw_generator(self.cfg.seed, STAGE_IDS[stage], epoch, batch, self.dist.rank,
                           SURFACE_DRAW_KEY)
        truth, extra = (sampler.sample(self.train_set, garments, g)[0]
                        for sampler in self.surface_samplers)
        return truth, extra

    # ---- validation ---------------------------------------------------------------------

    @torch.no_grad()
    def _validate(self, stage: str, epoch: int) -> dict:
        """Rank 0 measures; the others wait. Returns (and logs) the metrics."""
        metrics: dict = {}
        if self.dist.main:
            self.model.eval()
            try:
                if stage == "decoder":
                    metrics["fit_l1"] = self._fit_l1()
                else:
                    metrics.update(self._val_metrics())
            finally:
                self.model.train()
            self._log("val", stage=stage, epoch=epoch, **metrics)
            self.last_val = metrics
        _barrier(self.dist)
        return metrics

    def _fixed_points(self, data: GarmentSet, rows: torch.Tensor
                      ) -> tuple[torch.Tensor, torch.Tensor]:
        # The paper's bands only, so validation figures compare across data sets.
        sampler = PointSampler(data.band_bounds, VAL_POINTS,
                               band_mix(len(data.band_bounds), boundary_share=0.0))
        points, target, _ = sampler.sample(data, rows, draw_generator(self.cfg.seed, 0, 0, 0))
        return points, target

    def _fit_l1(self) -> float:
        """Clamped L1 of the decoder with the fitted codes on some training garments."""
        rows = torch.arange(len(self.train_set))
        if self.cfg.new_codes_only:  # the known codes do not move
            rows = torch.tensor(self.new_rows, dtype=torch.int64)
        rows = rows[:VAL_FIT_GARMENTS]
        points, target = self._fixed_points(self.train_set, rows)
        total = 0.0
        for at in torch.arange(len(rows)).split(8):
            z = self.codes.weight[rows[at].to(self.dist.device)]
            pred = self.model.decoder(z, points[at].to(self.dist.device))
            total += float(clamped_l1(pred, target[at].to(pred.device))) * len(at)
        return total / len(rows)

    @torch.no_grad()
    def _encoder_anchors(self, rows: torch.Tensor | None = None) -> torch.Tensor:
        """(N, L) the encoder's code per training garment (or per garment of ``rows``),
        averaged over ``ANCHOR_VIEWS``."""
        rows = torch.arange(len(self.train_set)) if rows is None else rows
        self.model.eval()
        try:
            total = torch.zeros(len(rows), self.codes.weight.shape[1], device=self.dist.device)
            for view in ANCHOR_VIEWS:
                for at in torch.arange(len(rows)).split(32):
                    sketches = torch.stack([
                        torch.from_numpy(clean_sketch(self.train_set.sketches[int(k)], view))
                        for k in rows[at]])[:, None].to(self.dist.device)
                    total[at.to(self.dist.device)] += self.model.encode(sketches)
        finally:
            self.model.train()
        return total / len(ANCHOR_VIEWS)

    def _val_metrics(self) -> dict:
        """Clamped L1 with the codes the encoder gives for the clean front views, on the test
        split (``val_l1``) and on training garments (``train_front_l1``), and how much of the
        training codes' variance the encoder explains from those views (``train_code_r2``)."""
        rows = torch.arange(min(VAL_FIT_GARMENTS, len(self.train_set)))
        sketches = torch.stack([torch.from_numpy(clean_sketch(self.train_set.sketches[int(k)]))
                                for k in rows])[:, None].to(self.dist.device)
        z = torch.cat([self.model.encode(chunk) for chunk in sketches.split(16)])
        codes = self.codes.weight[rows.to(self.dist.device)]
        residual = (z - codes).square().sum()
        spread = (self.codes.weight - self.codes.weight.mean(0)).square().sum(1).mean()
        out = {"train_code_r2": float(1.0 - residual / (len(rows) * spread))}
        for name, data in (("val_l1", self.test_set), ("train_front_l1", self.train_set)):
            if data is None:
                continue
            rows = torch.arange(min(VAL_FIT_GARMENTS, len(data)))
            points, target = self._fixed_points(data, rows)
            total = 0.0
            for chunk in rows.split(8):
                sketches = torch.stack([torch.from_numpy(clean_sketch(data.sketches[int(k)]))
                                        for k in chunk])[:, None].to(self.dist.device)
                pred = self.model(sketches, points[chunk].to(self.dist.device))
                total += float(clamped_l1(pred, target[chunk].to(pred.device))) * len(chunk)
            out[name] = total / len(rows)
        return out


def train(config: TrainConfig) -> TrainResult:
    """Run a training (see the module docstring); the Python entry point of the command."""
    return Trainer(config).run()


# --------------------------------------------------------------------------------------------
# Command line


def _parse_epochs(text: str) -> dict[str, int] | int:
    try:
        values = [int(v) for v in text.split(",")]
    except ValueError:
        raise TrainError(f"--epochs takes N or D,E,F (integers), got {text!r}") from None
    if len(values) == 1:
        return values[0]
    if len(values) != len(STAGES):
        raise TrainError(f"--epochs takes N or three numbers D,E,F (decoder, encoder, "
                         f"finetune), got {text!r}")
    return dict(zip(STAGES, values, strict=True))


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``sketch2cloth train`` flags to a parser (the CLI's ``train`` subcommand).

    Flags: --data DIR, --out RUN, --resume, --epochs N | D,E,F, --batch-size,
    --points-per-shape, --decoder {grid,paper}, --stage {all,decoder,encoder,finetune},
    --workers, --seed, --val-every, --device, --threads, --checkpoint-minutes, --max-steps,
    --max-minutes, --init-from MODEL, --freeze-decoder, --anchor-encoder, --freeze-codes,
    --new-codes-only, --fresh-encoder, --boundary-share, --boundary-weight, --oversample,
    --surface-weight, --quiet, --log-every.
    Defaults suit two CPU cores and a data set of about 1,000 garments.
    """
    d = DEFAULT_EPOCHS
    parser.add_argument("--data", required=True, type=Path, help="data set folder")
    parser.add_argument("--out", required=True, type=Path,
                        help="run folder: checkpoint.pt, model.pt, log.jsonl")
    parser.add_argument("--resume", action="store_true",
                        help="continue the run in --out exactly where its checkpoint stopped")
    parser.add_argument("--epochs", default=None,
                        help=f"epochs per stage, N for each chosen stage or D,E,F for decoder, "
                             f"encoder, finetune (default {d['decoder']},{d['encoder']},"
                             f"{d['finetune']})")
    parser.add_argument("--batch-size", type=int, default=16,
                        help="garments per step, all processes together (default 16)")
    parser.add_argument("--points-per-shape", type=int, default=2048,
                        help="UDF samples per garment per step (default 2048)")
    parser.add_argument("--decoder", choices=sorted(DECODERS), default="grid",
                        help="decoder architecture (default grid: fast on a CPU)")
    parser.add_argument("--stage", choices=("all",) + STAGES, default="all",
                        help="run one stage or all in order (default all)")
    parser.add_argument("--workers", type=int, default=0,
                        help="DataLoader processes for sketch augmentation (default 0: the "
                             "main process, fastest on two cores)")
    parser.add_argument("--seed", type=int, default=0, help="seed of weights and draws")
    parser.add_argument("--val-every", type=int, default=10,
                        help="validate every N epochs (0: at stage ends only; default 10)")
    parser.add_argument("--device", default="auto",
                        help="auto (cuda if available), cpu, cuda or cuda:N (default auto)")
    parser.add_argument("--threads", type=int, default=None,
                        help="torch threads per process on a CPU (default: the cores divided "
                             "by the processes on this machine)")
    parser.add_argument("--checkpoint-minutes", type=float, default=5.0,
                        help="minutes between checkpoints within a stage (default 5)")
    parser.add_argument("--max-steps", type=int, default=None,
                        help="stop after N steps (checkpointed; --resume continues)")
    parser.add_argument("--max-minutes", type=float, default=None,
                        help="stop after this many minutes (checkpointed; --resume continues)")
    parser.add_argument("--init-from", type=Path, default=None,
                        help="start a new run from this model file (networks and the codes of "
                             "the garments it was trained on; new garments start at the mean "
                             "code), e.g. to grow the data set")
    parser.add_argument("--freeze-decoder", action="store_true",
                        help="the decoder stage fits only the codes (with --init-from: codes "
                             "for new garments, the decoder kept as it is); the finetune stage "
                             "trains only the encoder, through the frozen decoder")
    parser.add_argument("--anchor-encoder", action="store_true",
                        help="with --init-from and --stage decoder: move every code toward the "
                             "encoder's code for its front sketch while it keeps fitting its "
                             "garment (start halfway, prior centred there), so an encoder "
                             "stage on the moved codes has targets it can reach")
    parser.add_argument("--freeze-codes", action="store_true",
                        help="with --init-from: the decoder stage trains only the decoder, the "
                             "codes kept, so the encoder trained on them stays valid")
    parser.add_argument("--new-codes-only", action="store_true",
                        help="with --init-from and --stage decoder: fit codes only for the "
                             "training garments the model has none for, each starting at the "
                             "encoder's code for its front sketch; the decoder and every known "
                             "code are kept (the cheap way to grow a data set)")
    parser.add_argument("--fresh-encoder", action="store_true",
                        help="with --init-from: start the encoder from new random weights (the "
                             "decoder and codes kept), e.g. --stage encoder with other "
                             "augmentation; from an ensemble, one encoder, to add to its "
                             "members with combine-encoders")
    parser.add_argument("--boundary-share", type=float, default=BOUNDARY_SHARE,
                        help=f"share of the points drawn from the boundary band, on data sets "
                             f"that have one (default {BOUNDARY_SHARE})")
    parser.add_argument("--boundary-weight", type=float, default=LossConfig.boundary_weight,
                        help=f"weight of the boundary band's points in the L1 term (default "
                             f"{LossConfig.boundary_weight:g})")
    parser.add_argument("--oversample", action="append", default=[], metavar="FAMILY=K",
                        type=_oversample_arg,
                        help="draw each training garment of FAMILY K times per epoch (again "
                             "for more families), e.g. jacket=3")
    parser.add_argument("--planes", type=int, default=0, metavar="R",
                        help="give the grid decoder fine feature planes of side R (16, 32, 64, "
                             "128, ...); with --init-from they are added to its decoder and add "
                             "nothing until trained")
    parser.add_argument("--planes-only", action="store_true",
                        help="with --init-from: the decoder stage trains only the decoder's fine "
                             "planes, codes and the rest of the decoder kept (the encoders stay "
                             "valid)")
    parser.add_argument("--surface-weight", type=float, default=0.0, metavar="W",
                        help="finetune stage: add W times the squared chamfer between the "
                             "decoded and the true surfaces (surface_chamfer) to the UDF loss "
                             "(default 0: off)")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument("--log-every", type=int, default=10, help="steps between log lines")


def _family(gid: str) -> str:
    """The family in a garment id ``<index>_<family>``."""
    return gid.split("_", 1)[-1]


def _oversample_arg(text: str) -> tuple[str, int]:
    family, sep, k = text.partition("=")
    if not sep or not family or not k.isdigit() or int(k) < 1:
        raise argparse.ArgumentTypeError(f"expected FAMILY=K with K a whole number >= 1, "
                                         f"got {text!r}")
    return family, int(k)


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    """The ``TrainConfig`` that ``add_train_arguments``' flags describe."""
    stages = STAGES if args.stage == "all" else (args.stage,)
    epochs: dict[str, int] = {}
    if args.epochs is not None:
        parsed = _parse_epochs(args.epochs)
        epochs = {s: parsed for s in stages} if isinstance(parsed, int) else parsed
    return TrainConfig(
        data=args.data, out=args.out, stages=stages, epochs=epochs, batch_size=args.batch_size,
        points_per_shape=args.points_per_shape, decoder=args.decoder, workers=args.workers,
        seed=args.seed, val_every=args.val_every, device=args.device, threads=args.threads,
        checkpoint_minutes=args.checkpoint_minutes, max_steps=args.max_steps,
        max_minutes=args.max_minutes, log_every=args.log_every, resume=args.resume,
        progress=not args.quiet, init_from=args.init_from, freeze_decoder=args.freeze_decoder,
        freeze_codes=args.freeze_codes, anchor_encoder=args.anchor_encoder,
        new_codes_only=args.new_codes_only, planes=args.planes,
        planes_only=args.planes_only,
        fresh_encoder=args.fresh_encoder, boundary_share=args.boundary_share,
        boundary_weight=args.boundary_weight, oversample=dict(args.oversample),
        surface_weight=args.surface_weight)


def run_train(args: argparse.Namespace) -> int:
    """Run ``sketch2cloth train`` from parsed flags; prints a JSON summary line (rank 0).

    Returns:
        0 when the requested stages are done or the run stopped at --max-steps/--max-minutes
        (the summary says ``"finished": false``; run again with --resume).

    Raises:
        TrainError, TrainDataError, CheckpointError: unusable settings, data or run folder.
    """
    result = train(config_from_args(args))
    if int(os.environ.get("RANK", "0")) == 0:
        record = {k: str(v) if isinstance(v, Path) else v for k, v in asdict(result).items()}
        record["seconds"] = round(result.seconds, 2)
        record["model"] = str(result.out / MODEL)
        print(json.dumps(record))
    if torch_dist.is_initialized():
        torch_dist.destroy_process_group()
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m sketch2cloth.train.trainer``: the same flags, e.g. under torchrun."""
    parser = argparse.ArgumentParser(prog="sketch2cloth train", description=__doc__.split("\n")[0])
    add_train_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_train(args)
    except ValueError as exc:
        print(f"sketch2cloth train: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
