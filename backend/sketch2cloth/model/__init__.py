"""The learned model: sketch encoder + UDF decoder, built from one typed config.

- ``encoder.py``: the ResNet-style ``SketchEncoder`` (sketch -> latent code);
- ``decoders.py``: the ``UDFDecoder`` interface and its ``grid`` and ``paper`` architectures;
- ``losses.py``: the paper's objective;
- ``checkpoint.py``: saving a model with its config and loading it back (``load_model``).

This module holds the ``ModelConfig`` a checkpoint stores and the ``Sketch2ClothModel`` it
rebuilds.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

import torch
from torch import nn

from sketch2cloth.model.decoders import DECODERS, GridDecoder, PaperDecoder, UDFDecoder
from sketch2cloth.model.encoder import SketchEncoder


class ModelConfigError(ValueError):
    """A model config with unknown keys or values that cannot build a model."""


@dataclass(frozen=True)
class ModelConfig:
    """Everything needed to rebuild a model's modules (its weights are stored beside it).

    latent_dim: size of the latent code.
    decoder: "grid" (CPU-first default) or "paper".
    grid_channels: the grid decoder's 4^3 volume channels, then each upsampling's output.
    grid_mlp_hidden, grid_mlp_layers: the grid decoder's point MLP.
    plane_resolution, plane_channels: the grid decoder's fine planes (``FinePlanes``; a
        resolution of 0, the default, is none: every model before session 25 has none).
    paper_hidden, paper_layers: the paper decoder's MLP.
    frequencies: octaves of both decoders' Fourier encoding of the coordinates.
    encoder_widths, encoder_blocks, encoder_strides, encoder_norm: the encoder's stages (see
        SketchEncoder).
    encoders: how many such encoders read the sketch; the code is the mean of theirs
        (``EncoderEnsemble``; ``combine_encoders`` in ``checkpoint`` builds one from models
        that share a decoder and codes).
    """

    latent_dim: int = 256
    decoder: str = "grid"
    grid_channels: tuple[int, ...] = (128, 64, 32, 16)
    grid_mlp_hidden: int = 64
    grid_mlp_layers: int = 2
    plane_resolution: int = 0
    plane_channels: int = 8
    paper_hidden: int = 512
    paper_layers: int = 9
    frequencies: int = 6
    encoder_widths: tuple[int, ...] = (32, 64, 128, 256)
    encoder_blocks: tuple[int, ...] = (2, 2, 2, 2)
    encoder_strides: tuple[int, ...] = (2, 2, 2, 2)
    encoder_norm: str = "batch"
    encoders: int = 1

    def __post_init__(self) -> None:
        if isinstance(self.encoders, bool) or not isinstance(self.encoders, int) \
                or self.encoders < 1:
            raise ModelConfigError(f"encoders must be a positive integer, got {self.encoders!r}")
        if self.decoder not in DECODERS:
            raise ModelConfigError(f"decoder must be one of {sorted(DECODERS)}, "
                                   f"got {self.decoder!r}")
        if self.latent_dim < 1 or self.frequencies < 0:
            raise ModelConfigError("latent_dim must be positive and frequencies non-negative")

    def to_dict(self) -> dict:
        """Plain JSON-able dict (tuples as lists). ``encoders`` is left out when it is 1, so a
        single-encoder model's file reads the same as before the key existed."""
        data = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
        if data["encoders"] == 1:
            del data["encoders"]
        if data["plane_resolution"] == 0:  # likewise for a decoder without fine planes
            del data["plane_resolution"], data["plane_channels"]
        return data

    @classmethod
    def from_dict(cls, data: dict) -> ModelConfig:
        """Inverse of ``to_dict``; unknown keys are an error, missing keys take defaults."""
        names = {f.name for f in fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ModelConfigError(f"unknown model config keys: {sorted(unknown)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in data.items()})

    def architecture(self) -> str:
        """One-line description, e.g. for ``/api/health``."""
        enc = (f"ResNet encoder widths {list(self.encoder_widths)} blocks "
               f"{list(self.encoder_blocks)} strides {list(self.encoder_strides)} -> "
               f"{self.latent_dim}")
        if self.encoders > 1:
            enc = f"{self.encoders} x {enc}, codes averaged"
        if self.decoder == "grid":
            c = self.grid_channels
            res = 4 * 2 ** (len(c) - 1)
            dec = (f"grid decoder {c[0]}x4^3 -> {c[-1]}x{res}^3, trilinear + Fourier("
                   f"{self.frequencies}) -> MLP {self.grid_mlp_layers}x{self.grid_mlp_hidden}")
            if self.plane_resolution:
                dec += (f", + {self.plane_channels}x{self.plane_resolution}^2 planes (xy, xz, "
                        f"yz)")
        else:
            dec = (f"paper decoder MLP {self.paper_layers}x{self.paper_hidden}, skip, "
                   f"Fourier({self.frequencies})")
        return f"{enc}; {dec}; abs output"


def build_decoder(config: ModelConfig) -> UDFDecoder:
    """The decoder a config describes, freshly initialised."""
    if config.decoder == "grid":
        return GridDecoder(config.latent_dim, config.grid_channels, config.grid_mlp_hidden,
                           config.grid_mlp_layers, config.frequencies, config.plane_resolution,
                           config.plane_channels)
    return PaperDecoder(config.latent_dim, config.paper_hidden, config.paper_layers,
                        config.frequencies)


class EncoderEnsemble(nn.Module):
    """Several encoders of one architecture read the same sketch; the code is their mean.

    Each member regresses the same training codes from the same sketches, trained apart
    (another run, or more epochs from a parent), so their errors differ in part and the mean
    lies nearer the code than either on average: averaging predictions, not weights (the
    average of two members' weights gave worse garments; model card).
    """

    def __init__(self, members: list[nn.Module]) -> None:
        super().__init__()
        if len(members) < 2:
            raise ModelConfigError("an encoder ensemble needs at least two members")
        self.members = nn.ModuleList(members)

    def forward(self, sketches: torch.Tensor) -> torch.Tensor:
        return torch.stack([m(sketches) for m in self.members]).mean(dim=0)


class Sketch2ClothModel(nn.Module):
    """Encoder + decoder: (B, 1, 256, 256) sketches -> codes -> distances at query points."""

    def __init__(self, config: ModelConfig | None = None) -> None:
        super().__init__()
        self.config = config or ModelConfig()
        c = self.config
        def member() -> SketchEncoder:
            return SketchEncoder(c.latent_dim, c.encoder_widths, c.encoder_blocks,
                                 c.encoder_strides, c.encoder_norm)

        self.encoder: nn.Module = (member() if c.encoders == 1
                                   else EncoderEnsemble([member() for _ in range(c.encoders)]))
        self.decoder = build_decoder(self.config)

    def encode(self, sketches: torch.Tensor) -> torch.Tensor:
        """(B, 1, 256, 256) float32 sketches (1 = ink) -> (B, latent_dim) float32 codes."""
        return self.encoder(sketches)

    def forward(self, sketches: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
        """(B, 1, 256, 256) sketches and (B, N, 3) points -> (B, N) distances."""
        return self.decoder(self.encode(sketches), points)
