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

Only tensors, numbers, strings, lists and dicts are stored, so ``torch.load(weights_only=True)``
reads it. Files are written to a temporary name beside the target and renamed into place, so a
crash never leaves a half-written checkpoint.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch

from sketch2cloth import __version__
from sketch2cloth.model import ModelConfig, ModelConfigError, Sketch2ClothModel

FORMAT = "sketch2cloth-checkpoint"
FORMAT_VERSION = 1


class CheckpointError(ValueError):
    """A file that is not a readable Sketch2Cloth checkpoint, or one that does not fit."""


def save_checkpoint(path: str | Path, model: Sketch2ClothModel, config: ModelConfig | None = None,
                    extra: dict | None = None, *, name: str = "sketch2cloth",
                    version: str = __version__, training: dict | None = None) -> Path:
    """Write a checkpoint atomically.

    Args:
        path: the file to write (its folder is created).
        model: the model whose weights are saved.
        config: its config; ``model.config`` if None (they must agree).
        extra: further state to keep (tensors, numbers, strings, lists, dicts).
        name: the model's name.
        version: the model's version string.
        training: JSON-able training summary.

    Returns:
        the path written.
    """
    config = config or model.config
    if config != model.config:
        raise CheckpointError("the config given does not match the model's own config")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT, "format_version": FORMAT_VERSION, "name": name, "version": version,
        "architecture": config.architecture(), "config": config.to_dict(),
        "model": model.state_dict(), "training": training or {}, "extra": extra or {},
    }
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
        raise CheckpointError(f"{path} is not a readable checkpoint: {exc}") from exc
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
