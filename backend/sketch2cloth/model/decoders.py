"""UDF decoders: (latent code, query points) -> non-negative distances, behind one interface.

Every decoder splits its work into a per-shape part and a per-point part:

- ``prepare(z)`` does what depends on the code only, once per garment;
- ``query(state, points)`` answers distances at any number of points of those garments;
- ``forward(z, points) = query(prepare(z), points)``.

Two architectures:

``GridDecoder`` ("grid", the CPU-first default): the code is decoded by a linear layer into a C0
x 4^3 volume and by transposed 3D convolutions into a C x R^3 feature grid (R = 32 by default)
spanning the UDF cube [-1, 1]^3. A query point reads the grid by trilinear interpolation,
appends the Fourier encoding of its coordinates and goes through a small MLP. Building the grid
(8-11 ms) is paid once per garment; a point costs one trilinear read of C = 16 channels and a
(16 + 39) -> 64 -> 64 -> 1 MLP, 1/30 to 1/50 of what it costs the paper's decoder
(benchmarks/decoder_speed.py, 2 threads, two runs: 0.95-1.1 million against 19,000-35,000
points/s). The sizes were chosen by fitting 29 garments for the same CPU time: this grid reached
a clamped L1 of 0.0067, the wider 256 -> 32-channel one of measured-facts.md 0.0126, its steps
being 2.6x dearer.

``PaperDecoder`` ("paper"): the paper's DeepSDF-style MLP, 9 linear layers of 512, ReLU, the
input (code and Fourier encoding) concatenated again into the middle (5th) layer. The code's
share of the first and of the skip layer is computed in ``prepare``, so a query point only
pays for its own features; it is still 30-50x slower per point than the grid decoder on a CPU
(a dense 128^3 grid takes 60-110 s) and meant for machines with a GPU and for comparison.

Both end in ``abs``: distances are non-negative, exact zeros are reachable with a gradient on
both sides of the surface (softplus would only reach zero as its input goes to -inf), and the
raw output may change sign across the sheet as a true UDF's gradient does.

Points are (B, N, 3) float32 in garment space; the field is trained on [-1, 1]^3 and the grid
decoder clamps its feature lookup to the cube's border outside it.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

DecoderState = tuple[torch.Tensor, ...]
"""What ``prepare`` returns: per-shape tensors whose first axis is the batch of codes."""


class DecoderError(ValueError):
    """Bad decoder sizes, or codes and points of the wrong shape."""


def fourier_features(points: torch.Tensor, frequencies: int) -> torch.Tensor:
    """Positional encoding [p, sin(2^k pi p), cos(2^k pi p)] for k = 0 .. frequencies - 1.

    Args:
        points: (..., 3) float32 coordinates.
        frequencies: number of octaves (the paper's decoders use 6).

    Returns:
        (..., 3 + 6 * frequencies) float32.
    """
    scales = (2.0 ** torch.arange(frequencies, dtype=points.dtype, device=points.device)) * math.pi
    angles = (points[..., None, :] * scales[:, None]).flatten(-2)  # (..., 3 F), octave-major
    return torch.cat([points, torch.sin(angles), torch.cos(angles)], dim=-1)


def encoding_size(frequencies: int) -> int:
    """Width of ``fourier_features`` for the given number of octaves."""
    return 3 + 6 * frequencies


class UDFDecoder(nn.Module):
    """Interface of every decoder; subclasses implement ``prepare`` and ``_query``.

    ``query`` evaluates at most ``query_chunk`` points per shape at a time: the intermediate
    activations of a chunk stay in the CPU's cache, which makes large queries (an extraction
    grid) about 1.5x faster than one pass over all points.
    """

    latent_dim: int
    query_chunk: int = 32768

    def prepare(self, z: torch.Tensor) -> DecoderState:
        """Per-shape work, done once per code.

        Args:
            z: (B, latent_dim) float32 codes.

        Returns:
            the decoder's state for these B shapes (tensors with a leading B axis).
        """
        raise NotImplementedError

    def query(self, state: DecoderState, points: torch.Tensor) -> torch.Tensor:
        """Distances at points.

        Args:
            state: ``prepare``'s output for B shapes.
            points: (B, N, 3) float32 query points, row b belonging to shape b.

        Returns:
            (B, N) float32 non-negative unsigned distances.
        """
        self._check_points(state, points)
        n = points.shape[1]
        if n <= self.query_chunk:
            return self._query(state, points)
        return torch.cat([self._query(state, points[:, i:i + self.query_chunk])
                          for i in range(0, n, self.query_chunk)], dim=1)

    def _query(self, state: DecoderState, points: torch.Tensor) -> torch.Tensor:
        """``query`` on checked points, all at once."""
        raise NotImplementedError

    def forward(self, z: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
        """``query(prepare(z), points)``: (B, L) codes, (B, N, 3) points -> (B, N) distances."""
        return self.query(self.prepare(z), points)

    def distance_and_gradient(self, state: DecoderState, points: torch.Tensor
                              ) -> tuple[torch.Tensor, torch.Tensor]:
        """Distances and d D / d p at (B, N, 3) points, both detached (B, N), (B, N, 3); the
        distances are ``query``'s. By autograd here; a decoder may do it faster by hand."""
        return _autograd_distance_and_gradient(self, state, points)

    def _check_codes(self, z: torch.Tensor) -> None:
        if z.ndim != 2 or z.shape[1] != self.latent_dim:
            raise DecoderError(f"codes must be (B, {self.latent_dim}), got {tuple(z.shape)}")

    @staticmethod
    def _check_points(state: DecoderState, points: torch.Tensor) -> None:
        if points.ndim != 3 or points.shape[2] != 3 or points.shape[0] != state[0].shape[0]:
            raise DecoderError(f"points must be (B, N, 3) with B = {state[0].shape[0]} shapes, "
                               f"got {tuple(points.shape)}")


class GridDecoder(UDFDecoder):
    """Code -> C x R^3 feature grid (once per shape); trilinear features + Fourier -> MLP."""

    def __init__(self, latent_dim: int = 256, channels: tuple[int, ...] = (128, 64, 32, 16),
                 mlp_hidden: int = 64, mlp_layers: int = 2, frequencies: int = 6,
                 plane_resolution: int = 0, plane_channels: int = 8) -> None:
        """Build the decoder.

        Args:
            latent_dim: size of the codes.
            channels: channels of the 4^3 volume the code is mapped to, then of each transposed
                convolution's output; each doubles the resolution, so (128, 64, 32, 16) ends
                at 16 channels on a 32^3 grid.
            mlp_hidden: width of the point MLP's hidden layers.
            mlp_layers: number of hidden layers of the point MLP (>= 1).
            frequencies: octaves of the coordinates' Fourier encoding.
            plane_resolution: 0 for none, else the side of three feature planes (xy, xz, yz;
                ``PLANE_BASE`` times a power of two) that add detail finer than the grid's
                cells (``FinePlanes``).
            plane_channels: the planes' channels.
        """
        super().__init__()
        if len(channels) < 1 or min(channels) < 1 or mlp_hidden < 1 or mlp_layers < 1:
            raise DecoderError(f"bad grid decoder sizes: channels={channels}, "
                               f"mlp_hidden={mlp_hidden}, mlp_layers={mlp_layers}")
        self.latent_dim = latent_dim
        self.frequencies = frequencies
        self.resolution = 4 * 2 ** (len(channels) - 1)
        self.to_volume = nn.Linear(latent_dim, channels[0] * 4 ** 3)
        ups: list[nn.Module] = []
        for k, (c_in, c_out) in enumerate(zip(channels[:-1], channels[1:], strict=True)):
            ups.append(nn.ConvTranspose3d(c_in, c_out, 4, 2, 1))
            if k < len(channels) - 2:
                ups.append(nn.LeakyReLU(0.2, inplace=True))
        self.upsample = nn.Sequential(*ups)
        self.channels = channels
        dims = [channels[-1] + encoding_size(frequencies)] + [mlp_hidden] * mlp_layers
        mlp: list[nn.Module] = []
        for d_in, d_out in zip(dims[:-1], dims[1:], strict=True):
            mlp += [nn.Linear(d_in, d_out), nn.ReLU(inplace=True)]
        mlp.append(nn.Linear(dims[-1], 1))
        self.mlp = nn.Sequential(*mlp)
        self.planes = (FinePlanes(latent_dim, plane_resolution, plane_channels, mlp_hidden)
                       if plane_resolution else None)

    def prepare(self, z: torch.Tensor) -> DecoderState:
        """(B, L) codes -> ((B, C, R, R, R) feature grid,), axes (z, y, x) as grid_sample reads;
        with planes, also their (B, 3, C', R', R') features."""
        self._check_codes(z)
        volume = F.leaky_relu(self.to_volume(z), 0.2).view(-1, self.channels[0], 4, 4, 4)
        grid = self.upsample(volume)
        return (grid,) if self.planes is None else (grid, self.planes(z))

    def _query(self, state: DecoderState, points: torch.Tensor) -> torch.Tensor:
        """(B, C, R, R, R) grids (and planes) and (B, N, 3) points -> (B, N) distances."""
        x = torch.cat([self._read_grid(state[0], points),
                       fourier_features(points, self.frequencies)], dim=-1)
        if self.planes is None:
            return self.mlp(x).squeeze(-1).abs()
        h = self.mlp[0](x) + self.planes.read(state[1], points)
        for layer in list(self.mlp)[1:]:
            h = layer(h)
        return h.squeeze(-1).abs()

    @staticmethod
    def _read_grid(grid: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
        """(B, C, R, R, R) grid, (B, N, 3) points -> (B, N, C) trilinear features (clamped to
        the cube's border)."""
        b, n = points.shape[:2]
        features = F.grid_sample(grid, points.view(b, 1, 1, n, 3), mode="bilinear",
                                 padding_mode="border", align_corners=True)
        return features.view(b, grid.shape[1], n).transpose(1, 2)

    def distance_and_gradient(self, state: DecoderState, points: torch.Tensor
                              ) -> tuple[torch.Tensor, torch.Tensor]:
        """Distances (``query``'s, bit for bit) and d D / d p, the gradient by hand: one
        backward pass through the small MLP and the trilinear read's derivative from the eight
        corners of each point's cell. Autograd's backward through ``grid_sample`` costs more
        than the whole forward pass on a CPU; this takes the extraction's gradients at about
        three quarters of autograd's time (``benchmarks/decoder_speed.py`` prints both). With
        fine planes, autograd's."""
        if self.planes is not None:
            return super().distance_and_gradient(state, points)
        self._check_points(state, points)
        state = tuple(s.detach() for s in state)
        points = points.detach()
        with torch.no_grad():
            grid = state[0]
            corners = grid.permute(0, 2, 3, 4, 1).reshape(-1, grid.shape[1])  # z, y, x rows
            parts = [self._distance_and_gradient(state, corners,
                                                 points[:, i:i + self.query_chunk])
                     for i in range(0, points.shape[1], self.query_chunk)]
        if len(parts) == 1:
            return parts[0]
        return torch.cat([d for d, _ in parts], dim=1), torch.cat([g for _, g in parts], dim=1)

    def _distance_and_gradient(self, state: DecoderState, table: torch.Tensor,
                               points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """``distance_and_gradient`` on checked, detached points, all at once, no planes;
        ``table`` is the feature grid as (B * R^3, C) rows, z, y, x."""
        grid = state[0]
        b, n = points.shape[:2]
        c, r = grid.shape[1], grid.shape[-1]
        # The forward pass, as _query does it (the same operations, so the same distances).
        encoded = fourier_features(points, self.frequencies)
        h = torch.cat([self._read_grid(grid, points), encoded], dim=-1)
        linears = list(self.mlp)[0::2]
        masks = []
        for layer in linears[:-1]:
            h = layer(h)
            masks.append(h > 0)
            h = torch.relu(h)
        out = linears[-1](h).squeeze(-1)
        # Backward through abs and the MLP to its input [features, p, sin, cos].
        g = torch.sign(out)[..., None] * linears[-1].weight[0]
        for layer, mask in zip(reversed(linears[:-1]), reversed(masks), strict=True):
            g = (g * mask) @ layer.weight
        g_feat, g_p = g[..., :c], g[..., c:c + 3]
        octaves = 3 * self.frequencies
        sin, cos = encoded[..., 3:3 + octaves], encoded[..., 3 + octaves:]
        scales = (2.0 ** torch.arange(self.frequencies, dtype=points.dtype,
                                      device=points.device)) * math.pi
        chain = cos * g[..., c + 3:c + 3 + octaves] - sin * g[..., c + 3 + octaves:]
        grad = g_p + (chain.view(b, n, self.frequencies, 3) * scales[:, None]).sum(-2)
        # The trilinear read: grid_sample's voxel coordinates (align_corners, border: clamped,
        # and no gradient where clamped), the eight corners' features of the point's cell
        # projected on the features' gradient, then the interpolation weights' derivatives.
        raw = (points + 1) * (0.5 * (r - 1))
        u = raw.clamp(0, r - 1)
        cell = u.floor().clamp_(max=r - 2)
        t = u - cell
        cell = cell.long()
        index = ((torch.arange(b, device=points.device)[:, None] * r + cell[..., 2]) * r
                 + cell[..., 1]) * r + cell[..., 0]
        offsets = torch.tensor([(dz * r + dy) * r + dx for dz in (0, 1) for dy in (0, 1)
                                for dx in (0, 1)], device=points.device)
        corners = table[(index[..., None] + offsets).view(-1)].view(b * n, 8, c)
        along = torch.bmm(corners, g_feat.reshape(b * n, c, 1)).view(b, n, 2, 2, 2)  # z, y, x
        tx, ty, tz = t[..., 0, None, None], t[..., 1, None], t[..., 2]
        x_step = along[..., 1] - along[..., 0]  # (b, n, z, y)
        x_read = along[..., 0] + x_step * tx
        y_step = x_read[..., 1] - x_read[..., 0]  # (b, n, z)
        y_read = x_read[..., 0] + y_step * ty
        wy = torch.stack([1 - t[..., 1], t[..., 1]], dim=-1)
        wz = torch.stack([1 - tz, tz], dim=-1)
        d_x = (x_step * wz[..., :, None] * wy[..., None, :]).sum((-2, -1))
        d_y = (y_step * wz).sum(-1)
        d_z = y_read[..., 1] - y_read[..., 0]
        inside = ((raw > 0) & (raw < r - 1)).to(points.dtype) * (0.5 * (r - 1))
        grad = grad + torch.stack([d_x, d_y, d_z], dim=-1) * inside
        return out.abs(), grad

    def plane_parameters(self) -> list[nn.Parameter]:
        """The fine planes' weights (none without planes): what ``train --planes-only``
        trains while the rest of the decoder is kept."""
        return [] if self.planes is None else list(self.planes.parameters())


PLANE_BASE = 8
"""Side of the planes the code is first mapped to; each transposed convolution doubles it."""

PLANE_BASE_CHANNELS = 16
"""Channels of those first planes (the linear map from the code is most of the planes' weights:
latent x 3 x 16 x 8^2, 0.8 M for a 256-d code)."""


class FinePlanes(nn.Module):
    """Three axis-aligned feature planes (xy, xz, yz) decoded from the code, added into the
    point MLP's first layer of a ``GridDecoder``.

    The grid decoder's 32^3 grid has cells of 0.065 garment units; a circle skirt's flutes
    repeat every 0.15-0.4 around its hem, and with its own fitted code the grid decoder draws
    such a skirt as a smooth cone (session 25). Planes of side R cost R^2 per axis where a grid
    costs R^3, so at R = 128 (cells of 0.016) they are built in a few milliseconds (the planes'
    transposed 2D convolutions share their weights across the three planes).

    The map into the MLP starts at zero (``to_hidden``), so a decoder given planes draws exactly
    what it drew without them until they are trained (``train --planes R --planes-only``).
    """

    def __init__(self, latent_dim: int, resolution: int, channels: int, hidden: int) -> None:
        super().__init__()
        steps = int(round(math.log2(resolution / PLANE_BASE))) if resolution > 0 else -1
        if steps < 1 or PLANE_BASE * 2 ** steps != resolution or channels < 1:
            raise DecoderError(f"planes need a side of {PLANE_BASE} x 2^k (k >= 1) and at least "
                               f"one channel, got {resolution} and {channels}")
        self.resolution = resolution
        self.to_planes = nn.Linear(latent_dim, 3 * PLANE_BASE_CHANNELS * PLANE_BASE ** 2)
        base = PLANE_BASE_CHANNELS
        widths = ([base, 2 * base] + [base] * (steps - 2))[:steps] + [channels]
        ups: list[nn.Module] = []
        for k, (c_in, c_out) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
            ups.append(nn.ConvTranspose2d(c_in, c_out, 4, 2, 1))
            if k < steps - 1:
                ups.append(nn.LeakyReLU(0.2, inplace=True))
        self.upsample = nn.Sequential(*ups)
        self.to_hidden = nn.Linear(channels, hidden, bias=False)
        nn.init.zeros_(self.to_hidden.weight)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        """(B, L) codes -> (B, 3, C, R, R) planes: xy, xz, yz (rows the second axis)."""
        base = F.leaky_relu(self.to_planes(z), 0.2)
        planes = self.upsample(base.view(-1, PLANE_BASE_CHANNELS, PLANE_BASE, PLANE_BASE))
        return planes.view(z.shape[0], 3, *planes.shape[1:])

    def read(self, planes: torch.Tensor, points: torch.Tensor) -> torch.Tensor:
        """(B, 3, C, R, R) planes, (B, N, 3) points -> (B, N, hidden): the planes' share of
        the MLP's first layer (the three planes' bilinear features summed)."""
        b, n = points.shape[:2]
        total = 0
        for k, axes in enumerate(((0, 1), (0, 2), (1, 2))):
            at = points[..., list(axes)].reshape(b, 1, n, 2)
            total = total + F.grid_sample(planes[:, k], at, mode="bilinear",
                                          padding_mode="border", align_corners=True)
        return self.to_hidden(total.view(b, -1, n).transpose(1, 2))


class PaperDecoder(UDFDecoder):
    """The paper's DeepSDF-style MLP on [code, Fourier(p)], skip connection into the middle."""

    def __init__(self, latent_dim: int = 256, hidden: int = 512, layers: int = 9,
                 frequencies: int = 6) -> None:
        """Build the decoder.

        Args:
            latent_dim: size of the codes.
            hidden: width of the hidden layers.
            layers: number of linear layers, output layer included (the paper: 9); the input
                is concatenated again into layer ``layers // 2`` (the 5th of 9), and the layer
                before it narrows to ``hidden - input width`` so the skip layer is ``hidden``
                wide, as in DeepSDF.
            frequencies: octaves of the coordinates' Fourier encoding.
        """
        super().__init__()
        self.latent_dim = latent_dim
        self.frequencies = frequencies
        self.in_dim = latent_dim + encoding_size(frequencies)
        self.skip = layers // 2
        if layers < 3 or hidden <= self.in_dim:
            raise DecoderError(f"the paper decoder needs layers >= 3 and hidden > {self.in_dim} "
                               f"(code + encoding), got layers={layers}, hidden={hidden}")
        dims_out = [hidden] * (layers - 1) + [1]
        dims_out[self.skip - 1] = hidden - self.in_dim
        dims_in = [self.in_dim] + [hidden] * (layers - 1)
        self.layers = nn.ModuleList(nn.Linear(i, o) for i, o in zip(dims_in, dims_out,
                                                                    strict=True))

    def _code_share(self, layer: int, z: torch.Tensor) -> torch.Tensor:
        """(B, hidden): the code's part of ``layer``'s pre-activation, bias included."""
        lin = self.layers[layer]
        start = 0 if layer == 0 else lin.in_features - self.in_dim
        return F.linear(z, lin.weight[:, start:start + self.latent_dim], lin.bias)

    def prepare(self, z: torch.Tensor) -> DecoderState:
        """(B, L) codes -> (first layer's code share (B, H), skip layer's code share (B, H))."""
        self._check_codes(z)
        return self._code_share(0, z), self._code_share(self.skip, z)

    def _query(self, state: DecoderState, points: torch.Tensor) -> torch.Tensor:
        """Code shares and (B, N, 3) points -> (B, N) distances."""
        share_in, share_skip = state
        enc = fourier_features(points, self.frequencies)
        first = self.layers[0]
        h = F.relu(F.linear(enc, first.weight[:, self.latent_dim:]) + share_in[:, None])
        for k in range(1, len(self.layers)):
            lin = self.layers[k]
            if k == self.skip:
                n_h = lin.in_features - self.in_dim
                w = lin.weight
                h = (F.linear(h, w[:, :n_h]) + F.linear(enc, w[:, n_h + self.latent_dim:])
                     + share_skip[:, None])
            else:
                h = lin(h)
            if k < len(self.layers) - 1:
                h = F.relu(h)
        return h.squeeze(-1).abs()


DECODERS = {"grid": GridDecoder, "paper": PaperDecoder}
"""Decoder kinds by name (the ``--decoder`` choices)."""


def distance_and_gradient(decoder: UDFDecoder, state: DecoderState, points: torch.Tensor
                          ) -> tuple[torch.Tensor, torch.Tensor]:
    """Distances and their gradients with respect to the points (the decoder's
    ``distance_and_gradient``: by hand for the grid decoder, by autograd otherwise).

    Args:
        decoder: any decoder, or any object with ``query(state, points)`` (autograd's then).
        state: its ``prepare`` output for B shapes (detached or not).
        points: (B, N, 3) float32.

    Returns:
        distances (B, N) float32 and gradients d D / d p (B, N, 3) float32, both detached.
    """
    if isinstance(decoder, UDFDecoder):
        return decoder.distance_and_gradient(state, points)
    return _autograd_distance_and_gradient(decoder, state, points)


def _autograd_distance_and_gradient(decoder, state: DecoderState, points: torch.Tensor
                                    ) -> tuple[torch.Tensor, torch.Tensor]:
    """``distance_and_gradient`` by autograd through ``decoder.query``."""
    with torch.enable_grad():
        p = points.detach().requires_grad_(True)
        d = decoder.query(tuple(s.detach() for s in state), p)
        (g,) = torch.autograd.grad(d.sum(), p)
    return d.detach(), g
