"""Editing by sketch: optimise a garment's latent code so its contour follows redrawn strokes.

The loss is the paper's 2D chamfer between the projected contour points of the current surface
and the ink pixels of the edited sketch, in one camera's image. The decoder (and encoder) stay
frozen; only the code moves. The gradient reaches the code as in the paper's equation: surface
points move along the field's gradient by as much as the field changed,

    dL/dz = sum_v -(dL/dv . grad_v D) dD(v, z)/dz.

The surface points are the nearest surface points q = p - D(p) grad D(p) of probes p a
distance ``h`` beside the contour on both sides of the sheet (on the sheet an unsigned field has
a kink), and beyond the garment's boundary in its surface: when the code moves, q moves along
the (fixed) unit gradient by the change of D(p), so a redrawn hem can pull the garment longer
or shorter, not only wider. One backward pass per step; the gradient directions are central
differences taken once per round.

The steps run in rounds. Each round starts from a fresh mesh of the current code, so its
contour points are where the surface now draws its contour, and ends by scoring the code it
reached with its true rendered contour; the best code is kept, never worse than the start.

Views can be held (``hold``): the contour a held camera sees should stay as the starting mesh
drew it, in the loss and in ranking the rounds' codes, and with ``EditSettings.hold_limit``
within that many pixels of it in the result (a code that moves it further is backed off
toward the start as one that changed the garment's openings is, and given up if none keeps
it). ``Pipeline.fit`` uses this to fit a generated garment to the front sketch it came from
while keeping the side view the encoder gave it: a front view cannot tell depth.

The code is kept a garment's code: it is optimised in units of the training codes' spread per
dimension (``LatentPrior``), with an L2 pull toward its start and a penalty on leaving the
radius that holds 95% of the training codes; a code whose mesh changed its boundary loops or
components must fit markedly better to be chosen.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import torch
from scipy.spatial import cKDTree

from sketch2cloth.edit.contour import (
    ContourSamples,
    contour_samples,
    image_chamfer,
    lines_left_out,
)
from sketch2cloth.geometry.topology import boundary_loops, connected_components
from sketch2cloth.model.decoders import UDFDecoder
from sketch2cloth.render.camera import Camera
from sketch2cloth.render.contours import render_sketch

MAX_EDIT_STEPS = 200
"""Most gradient steps one edit may take."""


class EditSettingsError(ValueError):
    """Edit settings out of range."""


@dataclass(frozen=True)
class EditSettings:
    """How an edit runs.

    steps: gradient steps in all, split evenly over ``rounds``. lr: Adam step in units of the
    codes' spread. probe: distance h at which the field is probed beside the sheet and
    beyond its boundary (garment units); a round moves the surface at most this far.
    anchor: weight of mean(u^2), u the code's offset from its start in units of the spread.
    prior: weight of the squared excess of the code's radius over the training codes' 95%.
    max_points: most contour points and most ink pixels in the chamfer (random subsets).
    round_resolution: extraction grid of the meshes between rounds. topology_margin: how
    many times better a code whose mesh changed topology must fit to rank first.
    final_candidates: how many of the best-ranked codes are extracted at full resolution.
    backoff: when the chosen code's mesh has other boundary loops or components than the
        start's, the codes this share of the way from the start to it are tried in turn
        (at full resolution); the first that keeps the start's topology and still fits
        better than the start is the result. Empty: no back-off.
    hold_weight: weight of the held views (``edit_latent``'s ``hold``): the 2D chamfer
        between a held view's contour now and as the starting mesh drew it (silhouette and
        interior lines, so cloth that bulges, tears or folds into itself shows) against the
        sketched view's, in the loss and in ranking the rounds' codes.
    hold_limit: the most a held view may move in the result (pixels; None: no limit). A code
        that moves one further is backed off as one that changed the topology is.
    keep_inside: the lines the starting mesh draws inside its outline from the sketch's
        camera (a sleeve over the body, a neckline's back) that lie further than this share
        of the image's longer side from every stroke of the sketch are taken as left out, not
        erased: they join the sketch as the start draws them (``lines_left_out``), so a redraw
        of the outline alone does not pull a sleeve out to it. None: the sketch as drawn.
    """

    steps: int = 32
    rounds: int = 3
    lr: float = 0.05
    probe: float = 0.08
    anchor: float = 2e-4
    prior: float = 1e-2
    max_points: int = 1200
    round_resolution: int = 96
    topology_margin: float = 1.5
    final_candidates: int = 2
    backoff: tuple[float, ...] = (0.7, 0.4, 0.2, 0.1)
    hold_weight: float = 1.0
    hold_limit: float | None = None
    keep_inside: float | None = None

    @classmethod
    def for_steps(cls, steps: int | None) -> EditSettings:
        """The defaults with ``steps`` gradient steps (None: the default), the rounds and final
        candidates capped at ``steps`` so that any step count from 1 up is valid."""
        default = cls()
        if steps is None:
            return default
        return cls(steps=steps, rounds=min(default.rounds, steps),
                   final_candidates=min(default.final_candidates, steps))

    def __post_init__(self) -> None:
        if isinstance(self.steps, bool) or not isinstance(self.steps, int) or \
                not 1 <= self.steps <= MAX_EDIT_STEPS:
            raise EditSettingsError(f"steps must be an integer in [1, {MAX_EDIT_STEPS}], got "
                                    f"{self.steps!r}")
        for name in ("lr", "probe"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0 < value < 1):
                raise EditSettingsError(f"{name} must lie in (0, 1), got {value!r}")
        for name in ("anchor", "prior", "hold_weight"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and 0 <= value < float("inf")):
                raise EditSettingsError(f"{name} must be a finite number >= 0, got {value!r}")
        if not 1 <= self.rounds <= self.steps:
            raise EditSettingsError(f"rounds must lie in [1, steps], got {self.rounds!r}")
        if self.max_points < 16 or not 32 <= self.round_resolution <= 256:
            raise EditSettingsError("max_points must be >= 16 and round_resolution in "
                                    "[32, 256]")
        if not 1 <= self.final_candidates <= self.rounds:
            raise EditSettingsError(f"final_candidates must lie in [1, rounds], got "
                                    f"{self.final_candidates!r}")
        if not all(isinstance(t, int | float) and 0 < t < 1 for t in self.backoff):
            raise EditSettingsError(f"backoff shares must lie in (0, 1), got {self.backoff!r}")
        for name in ("hold_limit", "keep_inside"):
            value = getattr(self, name)
            if value is not None and (isinstance(value, bool) or not (
                    isinstance(value, int | float) and 0 < value < float("inf"))):
                raise EditSettingsError(f"{name} must be a positive number or None, got "
                                        f"{value!r}")
        if not self.topology_margin >= 1:
            raise EditSettingsError(f"topology_margin must be >= 1, got "
                                    f"{self.topology_margin!r}")


@dataclass(frozen=True)
class LatentPrior:
    """Where the training codes lie: mean and spread per dimension, and their usual radius.

    mean, std: (L,) float32. radius: the 95th percentile of the training codes' radius
    sqrt(mean(((c - mean) / std)^2)).
    """

    mean: np.ndarray
    std: np.ndarray
    radius: float

    @classmethod
    def from_codes(cls, codes: np.ndarray) -> LatentPrior:
        """The prior of (K, L) training codes (K >= 2)."""
        codes = np.asarray(codes, dtype=np.float64)
        if codes.ndim != 2 or len(codes) < 2:
            raise EditSettingsError(f"training codes must be (K >= 2, L), got {codes.shape}")
        mean, std = codes.mean(axis=0), codes.std(axis=0) + 1e-8
        radii = np.sqrt((((codes - mean) / std) ** 2).mean(axis=1))
        return cls(mean.astype(np.float32), std.astype(np.float32),
                   float(np.quantile(radii, 0.95)))

    @classmethod
    def isotropic(cls, latent_dim: int, std: float) -> LatentPrior:
        """A prior for a model without stored training codes: N(0, std^2) per dimension."""
        return cls(np.zeros(latent_dim, np.float32), np.full(latent_dim, std, np.float32),
                   float(np.sqrt(1 + 2 * 1.645 / np.sqrt(2 * latent_dim))))

    def radius_of(self, z: np.ndarray) -> float:
        """The code's radius in units of the spread (about 1 for a typical training code)."""
        return float(np.sqrt((((np.asarray(z) - self.mean) / self.std) ** 2).mean()))


@dataclass
class EditResult:
    """The optimised code and how it got there.

    latent: (L,) float32 chosen code. mesh: its (vertices, faces) at the edit's resolution.
    losses: the linearised chamfer term per step (squared image sizes). steps: gradient steps
    run. fits: true 2D chamfer (pixels) of each round's code at the rounds' resolution.
    start_fit, fit: 2D chamfer of the starting and of the chosen mesh (pixels). seconds: wall
    time. radius: the chosen code's prior radius. held_px: how far the held views moved in the
    chosen mesh (the largest 2D chamfer to the start's, pixels; None: no view was held).
    held_limited: a code that fitted better was passed over for moving a held view further
    than ``EditSettings.hold_limit``, so the sketch was followed only part of the way or not.
    """

    latent: np.ndarray
    mesh: tuple[np.ndarray, np.ndarray]
    losses: list[float] = field(default_factory=list)
    steps: int = 0
    fits: list[float] = field(default_factory=list)
    start_fit: float = 0.0
    fit: float = 0.0
    seconds: float = 0.0
    radius: float = 0.0
    held_px: float | None = None
    held_limited: bool = False

    @property
    def changed(self) -> bool:
        """Whether the edit moved the code (False: nothing fitted the sketch better)."""
        return self.fit < self.start_fit

    def to_json(self) -> dict:
        out = {"steps": self.steps, "changed": self.changed,
               "chamfer_2d_px": {"before": round(self.start_fit, 3),
                                 "after": round(self.fit, 3),
                                 "rounds": [round(f, 3) for f in self.fits]},
               "seconds": round(self.seconds, 4), "latent_radius": round(self.radius, 4)}
        if self.held_px is not None:
            out["held"] = {"moved_px": round(self.held_px, 3), "limited": self.held_limited}
        return out


def project_points(points: torch.Tensor, camera: Camera) -> torch.Tensor:
    """``Camera.project`` in torch, differentiable: (N, 3) world points -> (N, 2) pixels."""
    basis = torch.as_tensor(camera.basis(), dtype=points.dtype)
    position = torch.as_tensor(camera.position, dtype=points.dtype)
    cam = (points - position) @ basis.T
    s = camera.pixel_scale()
    xy = cam[:, :2] * (s / cam[:, 2:3].clamp_min(1e-3) if camera.is_perspective else s)
    return torch.stack([camera.width / 2 + xy[:, 0], camera.height / 2 - xy[:, 1]], dim=1)


def chamfer_2d(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Squared 2D chamfer: mean nearest squared distance from a to b plus from b to a.

    The nearest neighbours are found by k-d trees outside the graph and the loss is the
    distance to them: the value and gradient of the min over all pairs (the gradient of a min
    flows only to its argmin), without the (N, M) distance matrix and its backward pass, which
    took most of a fit's step (37 ms against 7 ms for 1,200 x 1,200 points, value and
    gradient, on one thread of a loaded 2-core machine).
    """
    with torch.no_grad():
        pa, pb = a.detach().double().numpy(), b.detach().double().numpy()
        a_to_b = torch.from_numpy(cKDTree(pb).query(pa)[1])
        b_to_a = torch.from_numpy(cKDTree(pa).query(pb)[1])
    return ((a - b[a_to_b]).square().sum(dim=1).mean()
            + (b - a[b_to_a]).square().sum(dim=1).mean())


def _subset(n: int, limit: int, rng: np.random.Generator) -> np.ndarray:
    return np.arange(n) if n <= limit else np.sort(rng.choice(n, limit, replace=False))


@dataclass(frozen=True)
class Held:
    """A view that should keep its contour: the points the current surface draws in it and
    the pixels (M, 2) of the view as the starting mesh drew it."""

    camera: Camera
    samples: ContourSamples
    ink: np.ndarray


def ink_pixels(mask: np.ndarray) -> np.ndarray:
    """(M, 2) float64 pixel centres (x, y) of a (H, W) bool ink mask."""
    rows, cols = np.nonzero(mask)
    return np.stack([cols + 0.5, rows + 0.5], axis=1).astype(np.float64)


def _probe_terms(samples: ContourSamples, settings: EditSettings, rng: np.random.Generator):
    """Probes beside a view's contour points (both sides of the sheet, beyond its boundary)
    and the surface points they stand for."""
    keep = _subset(len(samples), settings.max_points, rng)
    x = torch.as_tensor(samples.points[keep], dtype=torch.float32)
    n = torch.as_tensor(samples.normals[keep], dtype=torch.float32)
    t = torch.as_tensor(samples.tangents[keep], dtype=torch.float32)
    edge = torch.nonzero(torch.as_tensor(samples.on_boundary[keep]))[:, 0]
    h = settings.probe
    return torch.cat([x + h * n, x - h * n, x[edge] + h * t[edge]]), torch.cat([x, x, x[edge]])


def optimise_round(decoder: UDFDecoder, latent: np.ndarray, anchor: np.ndarray,
                   samples: ContourSamples, ink: np.ndarray, camera: Camera, prior: LatentPrior,
                   settings: EditSettings, steps: int, seed: int = 0,
                   holds: Sequence[Held] = ()) -> tuple[np.ndarray, list]:
    """One round of gradient steps on the code, linearised around ``latent``'s surface.

    Args:
        decoder: the frozen UDF decoder.
        latent: (L,) float32 code the round starts from, whose surface ``samples`` came from.
        anchor: (L,) float32 code the edit started from (the L2 pull is toward it).
        samples: contour points of ``latent``'s surface from ``camera`` (``contour_samples``).
        ink: (M, 2) float pixel coordinates of the edited sketch's strokes (``sketch_ink``).
        camera: the camera of the sketch.
        prior: the training codes' ``LatentPrior``.
        settings: the edit's settings.
        steps: gradient steps in this round.
        seed: fixes the random subsets of points.
        holds: views that should keep their contour (``Held``); each adds
            ``settings.hold_weight`` times its chamfer term to the loss.

    Returns:
        the round's last code (L,) float32, and the sketched view's chamfer term per step.
    """
    rng = np.random.default_rng(seed)
    scale = float(max(camera.image_size))
    probes, anchors = _probe_terms(samples, settings, rng)
    target = torch.as_tensor(ink[_subset(len(ink), settings.max_points, rng)] / scale,
                             dtype=torch.float32)
    held = [(h.camera, *_probe_terms(h.samples, settings, rng), torch.as_tensor(
        h.ink[_subset(len(h.ink), settings.max_points, rng)] / float(max(h.camera.image_size)),
        dtype=torch.float32)) for h in holds]
    sizes = [len(probes)] + [len(p) for _c, p, _a, _t in held]
    all_probes = torch.cat([probes] + [p for _c, p, _a, _t in held])
    z_start = torch.as_tensor(np.asarray(latent, dtype=np.float32))
    z_anchor = torch.as_tensor(np.asarray(anchor, dtype=np.float32))
    mean, std = torch.as_tensor(prior.mean), torch.as_tensor(prior.std)
    with torch.no_grad():
        base, toward = _distance_and_direction(decoder, z_start, all_probes)

    u = ((z_start - z_anchor) / std).clone().requires_grad_(True)
    adam = _Adam(u, settings.lr)
    losses: list[float] = []
    for _step in range(steps):
        z = z_anchor + std * u
        # Each probe's nearest surface point, q = p - D(p) grad D(p), moves along grad D by
        # as much as the distance to it changed since the round began.
        d = decoder.query(decoder.prepare(z[None]), all_probes[None])[0]
        shift = ((d - base)[:, None] * toward).split(sizes)
        fit = chamfer_2d(project_points(anchors - shift[0], camera) / scale, target)
        loss = fit
        for (cam, _p, a, was), moved in zip(held, shift[1:], strict=True):
            now = project_points(a - moved, cam) / float(max(cam.image_size))
            loss = loss + settings.hold_weight * chamfer_2d(now, was)
        radius = ((((z - mean) / std) ** 2).mean() + 1e-12).sqrt()
        loss = (loss + settings.anchor * u.square().mean()
                + settings.prior * torch.relu(radius - prior.radius).square())
        losses.append(float(fit.detach()))
        (grad,) = torch.autograd.grad(loss, u)
        adam.step(grad)
    return (z_anchor + std * u.detach()).numpy().astype(np.float32), losses


_STENCIL = torch.cat([torch.eye(3), -torch.eye(3)])
"""The six axis offsets of a central difference."""

GRADIENT_STEP = 4e-3
"""Step of the central differences of the field's gradient (garment units; 1/2 of a cell at
256^3, 1/8 of the grid decoder's feature cell)."""


def _distance_and_direction(decoder: UDFDecoder, z: torch.Tensor, points: torch.Tensor
                            ) -> tuple[torch.Tensor, torch.Tensor]:
    """Distances (N,) at (N, 3) points and the unit field gradients there (N, 3).

    The gradient is a central difference of the decoder (no autograd through it needed).
    """
    stencil = (points[:, None] + GRADIENT_STEP * _STENCIL).reshape(-1, 3)
    d = decoder.query(decoder.prepare(z[None]), torch.cat([points, stencil])[None])[0]
    n = len(points)
    side = d[n:].view(n, 6)
    grad = (side[:, :3] - side[:, 3:]) / (2 * GRADIENT_STEP)
    return d[:n], grad / grad.norm(dim=1, keepdim=True).clamp_min(1e-6)


class _Adam:
    """Adam (Kingma and Ba) on one tensor, in place: torch.optim's first use imports dynamo,
    which costs seconds."""

    def __init__(self, param: torch.Tensor, lr: float, betas=(0.9, 0.999), eps=1e-8) -> None:
        self.param, self.lr, self.betas, self.eps = param, lr, betas, eps
        self.m = torch.zeros_like(param)
        self.v = torch.zeros_like(param)
        self.t = 0

    @torch.no_grad()
    def step(self, grad: torch.Tensor) -> None:
        b1, b2 = self.betas
        self.t += 1
        self.m.mul_(b1).add_(grad, alpha=1 - b1)
        self.v.mul_(b2).addcmul_(grad, grad, value=1 - b2)
        m_hat = self.m / (1 - b1 ** self.t)
        v_hat = self.v / (1 - b2 ** self.t)
        self.param.sub_(self.lr * m_hat / (v_hat.sqrt() + self.eps))


def ink_image(ink: np.ndarray, camera: Camera) -> np.ndarray:
    """(H, W) bool mask of the camera's image with the ink pixels of ``ink`` (M, 2) set."""
    mask = np.zeros((camera.height, camera.width), dtype=bool)
    cols = np.clip(np.floor(ink[:, 0]).astype(np.int64), 0, camera.width - 1)
    rows = np.clip(np.floor(ink[:, 1]).astype(np.int64), 0, camera.height - 1)
    mask[rows, cols] = True
    return mask


Extractor = Callable[[np.ndarray, int], tuple[np.ndarray, np.ndarray]]
"""``extract(latent, resolution) -> (vertices (V, 3), faces (F, 3))``: a code's open mesh."""


def edit_latent(decoder: UDFDecoder, extract: Extractor, latent: np.ndarray, ink: np.ndarray,
                camera: Camera, prior: LatentPrior, settings: EditSettings | None = None, *,
                mesh: tuple[np.ndarray, np.ndarray] | None = None, resolution: int = 128,
                seed: int = 0, hold: Sequence[Camera] = ()) -> EditResult:
    """Optimise a code so the contour its surface draws from ``camera`` follows ``ink``.

    The steps run in ``settings.rounds`` rounds. Each round takes the contour points of the
    current code's mesh (extracted at ``settings.round_resolution``), runs its gradient steps
    linearised around that surface, and extracts the mesh of the code it reached; its true
    contour (rendered, as Capture draws it) is scored against the sketch by the 2D chamfer. A
    code whose mesh has other boundary loops or components than the start's must fit
    ``settings.topology_margin`` times better to rank first.

    The best-ranked codes are then extracted at ``resolution`` (at most
    ``settings.final_candidates`` of them) and the first whose mesh fits the sketch better
    than the starting mesh with the starting topology is the result; failing that, the
    best-fitting of them if it fits better than the start, or a code part of the way back to
    the start from it (``settings.backoff``) that fits better and keeps the start's topology;
    failing that, the starting code: an edit never makes the contour fit worse.

    With ``hold`` cameras, the contour the starting mesh draws from each of them is a second
    target: their chamfer terms join the loss with weight ``settings.hold_weight``, and a
    code's score is its fit plus that weight times how far (2D chamfer, pixels) each held
    view moved from the start's. One view cannot tell depth; holding the side view keeps a
    front-view fit from trading depth (or whole cloth) for a better front contour.

    Args:
        decoder: the frozen UDF decoder.
        extract: the code -> mesh extraction.
        latent: (L,) float32 starting code.
        ink: (M, 2) float pixel coordinates of the edited sketch's strokes (``sketch_ink``).
        camera: the camera of the sketch.
        prior: the training codes' ``LatentPrior``.
        settings: ``EditSettings`` (defaults if None).
        mesh: the starting code's mesh at ``resolution`` (extracted if None).
        resolution: extraction grid of the result.
        seed: fixes the random subsets of points.
        hold: cameras whose views should stay as the starting mesh draws them.

    Returns:
        ``EditResult`` with the chosen code and its mesh (its fits are the sketched view's).

    Raises:
        EditInputError: the camera sees none of the garment.
    """
    settings = settings or EditSettings()
    t0 = time.perf_counter()
    target = ink_image(ink, camera)
    z0 = np.asarray(latent, dtype=np.float32)

    def drawn(vertices: np.ndarray, faces: np.ndarray, cam: Camera) -> np.ndarray | None:
        """The ink mask of the mesh's contour sketch from ``cam`` (None: no ink)."""
        sketch = render_sketch(vertices, faces, cam) < 128 if len(faces) else None
        return sketch if sketch is not None and sketch.any() else None

    start = mesh if mesh is not None else extract(z0, resolution)
    contour_samples(*start, camera)  # raises EditInputError if the camera sees nothing
    if settings.keep_inside is not None:
        kept = lines_left_out(*start, camera, target,
                              settings.keep_inside * max(camera.image_size))
        if kept.any():
            target = target | kept
            ink = np.concatenate([np.asarray(ink, np.float64), ink_pixels(kept)])
    held = [(cam, view, ink_pixels(view)) for cam in hold
            if (view := drawn(*start, cam)) is not None]

    def fit_of(vertices: np.ndarray, faces: np.ndarray) -> tuple[float, float, float]:
        """(the sketched view's chamfer, the score: it plus the weighted held views' change,
        the largest held view's change)"""
        sketch = drawn(vertices, faces, camera)
        if sketch is None:
            return float("inf"), float("inf"), float("inf")
        fit = image_chamfer(target, sketch)
        moved = 0.0
        value = fit
        for cam, view, _ink in held:
            now = drawn(vertices, faces, cam)
            change = image_chamfer(view, now) if now is not None else float("inf")
            moved = max(moved, change)
            value += settings.hold_weight * change
        return fit, value, moved

    def score(z: np.ndarray, res: int) -> tuple[tuple[float, float, float], tuple[int, int],
                                                tuple]:
        vertices, faces = extract(z, res)
        return fit_of(vertices, faces), topology_of(faces), (vertices, faces)

    (start_fit, start_score, _moved), start_topology = fit_of(*start), topology_of(start[1])
    limit = float("inf") if settings.hold_limit is None else settings.hold_limit

    def keeps(topo: tuple[int, int], moved: float) -> bool:
        """Whether a code keeps the start's topology and its held views near the start's."""
        return topo == start_topology and moved <= limit

    _fit0, topo0, round_mesh = score(z0, settings.round_resolution)
    ranked: list[tuple[float, int, np.ndarray]] = []
    losses: list[float] = []
    fits: list[float] = []
    z = z0
    per_round = -(-settings.steps // settings.rounds)
    for r in range(settings.rounds):
        steps = min(per_round, settings.steps - len(losses))
        if steps <= 0:
            break
        samples = contour_samples(*round_mesh, camera)
        holds = [Held(cam, contour_samples(*round_mesh, cam), ink)
                 for cam, _view, ink in held]
        z, round_losses = optimise_round(decoder, z, z0, samples, ink, camera, prior,
                                         settings, steps, seed + r, holds)
        losses += round_losses
        (fit, value, _moved), topo, round_mesh = score(z, settings.round_resolution)
        fits.append(fit)
        ranked.append((value * (1.0 if topo == topo0 else settings.topology_margin), r, z))
    ranked.sort(key=lambda item: (item[0], item[1]))

    chosen, chosen_mesh, chosen_fit, chosen_moved = z0, start, start_fit, 0.0
    tried: list[tuple[float, float, float, np.ndarray, tuple]] = []
    for _value, _r, z in ranked[:settings.final_candidates]:
        (fit, value, moved), topo, final = score(z, resolution)
        tried.append((value, fit, moved, z, final))
        if value < start_score and keeps(topo, moved):
            chosen, chosen_mesh, chosen_fit, chosen_moved = z, final, fit, moved
            break
    else:
        better = [t for t in tried if t[0] < start_score]
        if better:
            _value, best_fit, best_moved, best, best_mesh = min(better, key=lambda t: t[0])
            # The best fit changed the garment's openings, or moved a held view too far: go
            # part of the way back. A fit that moves a held view too far even then is not
            # taken; one that changed the openings is.
            if best_moved <= limit:
                chosen, chosen_mesh, chosen_fit, chosen_moved = best, best_mesh, best_fit, \
                    best_moved
            for share in settings.backoff:
                z = (z0 + share * (best - z0)).astype(np.float32)
                (fit, value, moved), topo, final = score(z, resolution)
                if value < start_score and keeps(topo, moved):
                    chosen, chosen_mesh, chosen_fit, chosen_moved = z, final, fit, moved
                    break
    limited = any(value < start_score and moved > limit for value, _f, moved, _z, _m in tried)
    return EditResult(chosen, chosen_mesh, losses, len(losses), fits, start_fit, chosen_fit,
                      time.perf_counter() - t0, prior.radius_of(chosen),
                      held_px=chosen_moved if held else None, held_limited=limited)


def topology_of(faces: np.ndarray) -> tuple[int, int]:
    """(boundary loops, connected components) of a mesh's faces."""
    return len(boundary_loops(faces)), connected_components(faces)[0]
