"""The sketch encoder: a small ResNet from a (B, 1, 256, 256) sketch to a (B, L) latent code.

Written here (torchvision does not import beside the CPU build of torch, and no pretrained
weights can be downloaded). ResNet-18's layout at half its widths (32 to 256 channels): a
strided 7x7 stem and a max pool (256 -> 64 pixels), four stages of two BasicBlocks, then an
average pool to 4 x 4 cells whose features are flattened into a linear head. Pooling to a 4 x 4
layout rather than to one vector keeps where things are in the drawing (how long the sleeves
are, how wide the hem is), which is what the latent has to encode.

By default every stage halves the resolution (32, 16, 8 and 4 pixels, where ResNet runs at 64,
32, 16 and 8): the code describes the garment's overall shape, which the coarser stages still
see (the stem reads the strokes at 128 pixels), and the cost falls to about a half (the quality
of the two was not compared). On 2 threads that is about 7 ms per sketch at inference and 15 ms
per sketch for a training step (against 13 and 35 ms at ResNet's strides;
benchmarks/decoder_speed.py).
"""

from __future__ import annotations

import torch
from torch import nn

NORMS = ("batch", "group")
"""Normalisation layers the encoder can use."""

INPUT_SIZE = 256
"""Side of the square, one-channel input sketch (``prepare_sketch`` gives this size)."""


class EncoderError(ValueError):
    """Bad sizes for an encoder, or an input it cannot encode."""


def _norm(kind: str, channels: int) -> nn.Module:
    if kind == "batch":
        return nn.BatchNorm2d(channels)
    return nn.GroupNorm(min(8, channels), channels)


class BasicBlock(nn.Module):
    """Two 3x3 convolutions with a residual connection (He et al. 2016, ResNet-18/34)."""

    def __init__(self, c_in: int, c_out: int, stride: int, norm: str) -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(c_in, c_out, 3, stride, 1, bias=False)
        self.norm1 = _norm(norm, c_out)
        self.conv2 = nn.Conv2d(c_out, c_out, 3, 1, 1, bias=False)
        self.norm2 = _norm(norm, c_out)
        self.relu = nn.ReLU(inplace=True)
        self.shortcut: nn.Module = nn.Identity()
        if stride != 1 or c_in != c_out:
            self.shortcut = nn.Sequential(nn.Conv2d(c_in, c_out, 1, stride, bias=False),
                                          _norm(norm, c_out))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, c_in, H, W) -> (B, c_out, H / stride, W / stride)."""
        y = self.relu(self.norm1(self.conv1(x)))
        y = self.norm2(self.conv2(y))
        return self.relu(y + self.shortcut(x))


class SketchEncoder(nn.Module):
    """ResNet-style CNN: (B, 1, 256, 256) float32 sketch (1 = ink) -> (B, latent_dim) code."""

    def __init__(self, latent_dim: int = 256, widths: tuple[int, ...] = (32, 64, 128, 256),
                 blocks: tuple[int, ...] = (2, 2, 2, 2), strides: tuple[int, ...] = (2, 2, 2, 2),
                 norm: str = "batch", pool_cells: int = 4) -> None:
        """Build the encoder.

        Args:
            latent_dim: size of the output code.
            widths: channels of each stage.
            blocks: BasicBlocks per stage (same length as ``widths``).
            strides: stride of each stage's first block (1 or 2); after the stem's 4x
                reduction, (1, 2, 2, 2) runs the stages at 64, 32, 16 and 8 pixels as ResNet
                does, (2, 2, 2, 2) at 32, 16, 8 and 4 for a quarter of the cost.
            norm: "batch" (BatchNorm2d) or "group" (GroupNorm with 8 groups).
            pool_cells: the last feature map is average-pooled to pool_cells x pool_cells.
        """
        super().__init__()
        if (len(widths) != len(blocks) or len(strides) != len(widths) or not widths
                or min(widths) < 1 or min(blocks) < 1 or not set(strides) <= {1, 2}):
            raise EncoderError(f"widths, blocks and strides must be equally long lists of "
                               f"positive sizes and strides 1 or 2, got {widths}, {blocks} "
                               f"and {strides}")
        if norm not in NORMS:
            raise EncoderError(f"norm must be one of {NORMS}, got {norm!r}")
        if latent_dim < 1 or pool_cells < 1:
            raise EncoderError("latent_dim and pool_cells must be positive")
        self.latent_dim = latent_dim
        self.stem = nn.Sequential(nn.Conv2d(1, widths[0], 7, 2, 3, bias=False),
                                  _norm(norm, widths[0]), nn.ReLU(inplace=True),
                                  nn.MaxPool2d(3, 2, 1))
        layers: list[nn.Module] = []
        c_in = widths[0]
        for width, count, stride in zip(widths, blocks, strides, strict=True):
            for j in range(count):
                layers.append(BasicBlock(c_in, width, stride if j == 0 else 1, norm))
                c_in = width
        self.stages = nn.Sequential(*layers)
        self.pool = nn.AdaptiveAvgPool2d(pool_cells)
        self.head = nn.Linear(c_in * pool_cells * pool_cells, latent_dim)

    def forward(self, sketches: torch.Tensor) -> torch.Tensor:
        """Encode sketches.

        Args:
            sketches: (B, 1, 256, 256) float32 in [0, 1], 1 = ink (``prepare_sketch``'s output
                with a channel axis).

        Returns:
            (B, latent_dim) float32 codes.
        """
        if sketches.ndim != 4 or sketches.shape[1:] != (1, INPUT_SIZE, INPUT_SIZE):
            raise EncoderError(f"sketches must be (B, 1, {INPUT_SIZE}, {INPUT_SIZE}), got "
                                     f"{tuple(sketches.shape)}")
        x = self.pool(self.stages(self.stem(sketches)))
        return self.head(torch.flatten(x, 1))
