"""Saving a model with its config, and loading it back without knowing how it was built.

A checkpoint is one ``torch.save`` file holding a plain dict::

    format          "sketch2cloth-checkpoint"
    format_version  1
    name, version   what the model is called and which release of it this is
    architecture    one line, ModelConfig.architecture()
    config          ModelConfig.to_dict(): enough to rebuild the modules
    model           the Sketch2ClothModel's state_dict
    training        a JSON-able summary (data, stages, steps, wall time, losses)
    extra           anything else the writer wants kept: a training run's checkpoint.pt
                    keeps its optimizer, schedule, position and latent codes here, its
                    model.pt only the codes and garment ids (the training codes' spread is
                    what latent editing stays within)
    float16         (optional) the state_dict key prefixes whose floating-point weights are
                    stored as float16 to halve their size; they are read back into the
                    float32 modules, so a model computes in float32 whatever it was stored as

Only tensors, numbers, strings, lists and dicts are stored, so ``torch.load(weights_only=True)``
reads it. Files are written to a temporary name beside the target and renamed into place, so a
crash never leaves a half-written checkpoint.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import torch

from sketch2cloth import __version__
from sketch2cloth.model import EncoderEnsemble, ModelConfig, ModelConfigError, Sketch2ClothModel

FORMAT = "sketch2cloth-checkpoint"
FORMAT_VERSION = 1


class CheckpointError(ValueError):
    """A file that is not a readable Sketch2Cloth checkpoint, or one that does not fit."""


def save_checkpoint(path: str | Path, model: Sketch2ClothModel, config: ModelConfig | None = None,
                    extra: dict | None = None, *, name: str = "sketch2cloth",
                    version: str = __version__, training: dict | None = None,
                    float16: tuple[str, ...] = ()) -> Path:
    """Write a checkpoint atomically.

    Args:
        path: the file to write (its folder is created).
        model: the model whose weights are saved.
        config: its config; ``model.config`` if None (they must agree).
        extra: further state to keep (tensors, numbers, strings, lists, dicts).
        name: the model's name.
        version: the model's version string.
        training: JSON-able training summary.
        float16: state_dict key prefixes (``"encoder."``) whose floating-point tensors are
            stored as float16. Integer buffers (BatchNorm's batch count) stay as they are.

    Returns:
        the path written.
    """
    config = config or model.config
    if config != model.config:
        raise CheckpointError("the config given does not match the model's own config")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.half() if v.is_floating_point() and k.startswith(float16) else v
             for k, v in model.state_dict().items()} if float16 else model.state_dict()
    payload = {
        "format": FORMAT, "format_version": FORMAT_VERSION, "name": name, "version": version,
        "architecture": config.architecture(), "config": config.to_dict(),
        "model": state, "training": training or {}, "extra": extra or {},
    }
    if float16:
        payload["float16"] = list(float16)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        torch.save(payload, tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict:
    """The raw checkpoint dict (see the module docstring), checked for its format."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # torch raises many types for a corrupt or foreign file
        # torch's own message is pages long and talks of weights_only; the type is enough.
        raise CheckpointError(f"{path} is not a readable checkpoint (torch.load raised "
                              f"{type(exc).__name__})") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not a Sketch2Cloth checkpoint")
    if payload.get("format_version") != FORMAT_VERSION:
        raise CheckpointError(f"{path} has checkpoint format {payload.get('format_version')}, "
                              f"this version reads {FORMAT_VERSION}")
    return payload


def model_from_payload(payload: dict) -> Sketch2ClothModel:
    """Rebuild the model a checkpoint dict describes and load its weights."""
    try:
        config = ModelConfig.from_dict(payload["config"])
    except (ModelConfigError, TypeError) as exc:
        raise CheckpointError(f"the checkpoint's model config is unusable: {exc}") from exc
    model = Sketch2ClothModel(config)
    try:
        model.load_state_dict(payload["model"])
    except RuntimeError as exc:
        raise CheckpointError(f"the checkpoint's weights do not fit its config: {exc}") from exc
    return model


def load_model(path: str | Path, map_location: str | torch.device = "cpu"
               ) -> tuple[Sketch2ClothModel, dict]:
    """Load a model for inference.

    Args:
        path: a checkpoint written by ``save_checkpoint`` (a shipped model or a training run's).
        map_location: where to put the weights.

    Returns:
        the model in eval mode, and its info: ``name``, ``version``, ``architecture``,
        ``config`` (dict), ``training`` (summary dict), ``path``, ``train_codes`` (the
        training garments' fitted codes, (K, L) float32, or None if the file has none) and
        ``train_ids`` (their garment ids, ``<index>_<family>``; empty if none).

    Raises:
        CheckpointError: no file, not a checkpoint, or weights that do not fit the config.
    """
    payload = load_checkpoint(path, map_location)
    model = model_from_payload(payload).eval()
    info = {k: payload[k] for k in ("name", "version", "architecture", "config", "training")}
    info["path"] = str(path)
    extra = payload.get("extra", {})
    codes = extra.get("codes")
    info["train_codes"] = codes.float().numpy() if isinstance(codes, torch.Tensor) else None
    info["train_ids"] = list(extra.get("train_ids") or [])
    return model, info


def lineage_done(training: dict | None) -> set[str]:
    """The stages done by a model's run and by every run it grew from (``init_from``)."""
    done: set[str] = set()
    while training:
        done.update(training.get("done") or ())
        training = (training.get("init_from") or {}).get("training")
    return done


PLANE_KEYS = ("plane_resolution", "plane_channels")
"""The config keys of a grid decoder's fine planes, which ``combine_encoders`` takes from the
model given as ``decoder_from``."""


def combine_encoders(paths: list[str | Path], out: str | Path, *, name: str | None = None,
                     version: str | None = None, float16: bool = True,
                     decoder_from: str | Path | None = None) -> Path:
    """One model whose encoder is the mean of the encoders of several models (an ensemble).

    The models must share everything but their encoders: the config (bar ``encoders``), the
    decoder's weights and the training codes with their garment ids. That is what one
    lineage gives when encoder runs start from one model (``train --stage encoder
    --init-from M``): each member regressed the same codes, which the same decoder reads. A
    member that is itself an ensemble adds all of its encoders.

    The encoders are stored as float16 unless ``float16`` is False. An encoder is the largest
    part of a model file (15 MB; the decoder 11 MB, 5,000 codes 5 MB), and at float16 the code
    moves by less than 1e-3 of its length, which leaves the mesh within the sampling noise of
    the chamfer distance (session 18, on the example sketches). The decoder and the codes stay
    float32: extraction reads the decoder's zero level, and the lineage checks here compare
    them exactly.

    ``decoder_from`` takes the decoder of another model of the lineage whose decoder was
    trained further with every code kept (``train --stage decoder --init-from M
    --freeze-codes``): it reads the same codes, so the members' encoders stay valid. Its codes
    and garment ids must equal the members'. It may have fine planes the members' decoder
    lacks (``train --planes R --planes-only``); the result has them too.

    Args:
        paths: two or more model files (one is enough with ``decoder_from``).
        out: the file to write.
        name, version: the new model's; the first model's if None.
        float16: store the encoders' weights as float16.
        decoder_from: a model file whose decoder the result takes (None: the members').

    Returns:
        the path written.

    Raises:
        CheckpointError: fewer than two models, an unreadable one, or models that differ in
            more than their encoders.
    """
    if len(paths) < (1 if decoder_from is not None else 2):
        raise CheckpointError(f"combining encoders needs at least two models, got {len(paths)}")
    payloads = [load_checkpoint(p) for p in paths]
    models = [model_from_payload(p) for p in payloads]
    first, base = models[0], payloads[0]
    shared = {k: v for k, v in first.config.to_dict().items() if k != "encoders"}
    codes, ids = (base.get("extra") or {}).get("codes"), (base.get("extra") or {}).get("train_ids")
    if not isinstance(codes, torch.Tensor) or not ids:
        raise CheckpointError(f"{paths[0]} holds no training codes: its encoder's targets are "
                              f"unknown")
    decoder = first.decoder.state_dict()

    def same_lineage(path, payload: dict, model: Sketch2ClothModel, codes_hint: str = "",
                     ignore: tuple[str, ...] = ()) -> None:
        """Refuse a model with another architecture or other training codes than the first."""
        mine = {k: v for k, v in shared.items() if k not in ignore}
        theirs = {k: v for k, v in model.config.to_dict().items()
                  if k != "encoders" and k not in ignore}
        if theirs != mine:
            diff = sorted(k for k in mine.keys() | theirs.keys()
                          if mine.get(k) != theirs.get(k))
            raise CheckpointError(f"{path} has another architecture than {paths[0]} ({diff})")
        extra = payload.get("extra") or {}
        their_codes = extra.get("codes")
        if (extra.get("train_ids") != ids or not isinstance(their_codes, torch.Tensor)
                or not torch.equal(their_codes, codes)):
            raise CheckpointError(f"{path} has other training codes than {paths[0]}{codes_hint}")

    for path, payload, model in zip(paths[1:], payloads[1:], models[1:], strict=True):
        same_lineage(path, payload, model)
        other = model.decoder.state_dict()
        if any(not torch.equal(decoder[k], other[k]) for k in decoder):
            raise CheckpointError(f"{path} has another decoder than {paths[0]}: its encoder "
                                  f"regressed codes that decoder does not read")
    source = None
    config = first.config
    if decoder_from is not None:
        source = load_checkpoint(decoder_from)
        donor = model_from_payload(source)
        same_lineage(decoder_from, source, donor, ": its decoder reads codes the encoders did "
                                                  "not regress (train it with --freeze-codes)",
                     ignore=PLANE_KEYS)
        decoder = donor.decoder.state_dict()
        config = replace(config, **{k: getattr(donor.config, k) for k in PLANE_KEYS})
    members = []
    for model in models:
        enc = model.encoder
        members.extend(enc.members if isinstance(enc, EncoderEnsemble) else [enc])
    combined = Sketch2ClothModel(replace(config, encoders=len(members)))
    combined.decoder.load_state_dict(decoder)
    slots = combined.encoder.members if len(members) > 1 else [combined.encoder]
    for slot, member in zip(slots, members, strict=True):
        slot.load_state_dict(member.state_dict())
    done = set().union(*(lineage_done(p.get("training")) for p in payloads))
    training = {
        "combined": "encoders", "done": sorted(done),
        "members": [{"model": str(p), "training": q.get("training") or {}}
                    for p, q in zip(paths, payloads, strict=True)],
        # The lineage the first member grew from, for tools that walk init_from.
        "init_from": {"model": str(paths[0]), "training": base.get("training") or {}},
    }
    if source is not None:
        training["decoder_from"] = {"model": str(decoder_from),
                                    "training": source.get("training") or {}}
        done |= lineage_done(source.get("training"))
        training["done"] = sorted(done)
    return save_checkpoint(out, combined, extra={"codes": codes, "train_ids": list(ids)},
                           name=name or base["name"], version=version or base["version"],
                           training=training, float16=("encoder.",) if float16 else ())
