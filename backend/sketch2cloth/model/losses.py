"""The paper's training objective: clamped L1 on distances, a latent norm term, and a geometric
regulariser that keeps spurious zero level sets away from empty space.

    L = mean |min(D(z, p), delta) - min(UDF(p), delta)|     (delta = 0.1)
      + lambda * mean_b ||z_b||_2                            (lambda = 1e-4)
      + w_geo * mean_{far p} exp(-gamma * D(z, p))           (gamma = 100, w_geo = 0.01)

Clamping both sides at delta spends the network's capacity near the surface, where the mesh
is extracted: beyond delta a prediction is right as soon as it is at least delta.

The geometric regulariser (Long et al. 2022, NeuralUDF) is taken over the far samples only:
points of the uniform band whose true distance is at least ``far_min`` (0.05). On those the L1
term already pulls a too small prediction up, but only at a constant rate; exp(-gamma D) adds a
push that grows sharply as D nears zero (weight * gamma = 1 at D = 0, 1/e of that at D = 0.01,
nothing left by D = 0.05), which is where a spurious sheet would appear. Taken over all samples
it would fight the L1 term on the surface itself, where D must be zero. With w_geo = 0.01 it
adds at most 0.01 to a loss whose clamped-L1 part starts near 0.05. It does not hurt: fitting
29 garments for 120 CPU-seconds (auto-decoder, 4,096 points a garment) gave a clamped L1 of
0.0068 on held-out samples with it and 0.0072 without, and 1.6% against 1.9% of the far points
predicted closer than 0.02 to a surface (spurious sheets).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from sketch2cloth.model.decoders import distance_and_gradient


class LossError(ValueError):
    """Predictions, targets, masks or codes of mismatched shapes, or bad loss settings."""


@dataclass(frozen=True)
class LossConfig:
    """Weights of the objective's terms (the paper's values, geometric regulariser ours).

    boundary_weight: weight of the boundary band's points in the L1 term (the others weigh 1).
    L1 fits the majority of the points near any place: past a rim, the few points whose
    distance rises across an opening lose to the many on the cloth around it, and openings a
    cell or two wide (a jacket's front gap) come out closed. Overfitting four open jackets
    (1,500 steps, grid decoder, the band 20% of the points) the field's top across the gap was
    0.005-0.023 (truth 0.023-0.064) with the band weighed 1, 0.018-0.056 weighed 5. On the
    1,000-garment set, 30 epochs on from the shipped decoder: weighed 4, cuffs came out right
    more often but flared skirts' hems broke into notches (fitted codes, 20 training garments
    a family: skirts 10/20 against 19/20); weighed 2, both held (skirts 20/20, dresses 18/20
    against 14/20, long sleeves 19/20 against 13/20). Jackets' gaps stayed closed either way.
    """

    delta: float = 0.1
    latent_lambda: float = 1e-4
    geo_gamma: float = 100.0
    geo_weight: float = 0.01
    far_min: float = 0.05
    boundary_weight: float = 2.0

    def __post_init__(self) -> None:
        if not (self.delta > 0 and self.geo_gamma > 0 and self.latent_lambda >= 0
                and self.geo_weight >= 0 and self.far_min >= 0 and self.boundary_weight > 0):
            raise LossError(f"bad loss settings: {self}")


def _check_same(pred: torch.Tensor, other: torch.Tensor, name: str) -> None:
    if pred.shape != other.shape:
        raise LossError(f"predictions {tuple(pred.shape)} and {name} {tuple(other.shape)} "
                        f"must have one shape")


def clamped_l1(pred: torch.Tensor, target: torch.Tensor, delta: float = 0.1,
               weight: torch.Tensor | None = None) -> torch.Tensor:
    """mean |min(pred, delta) - min(target, delta)| over all elements (weighted if asked).

    Args:
        pred: (B, N) float32 predicted distances (non-negative).
        target: (B, N) float true distances.
        delta: the clamp (the paper: 0.1).
        weight: (B, N) non-negative weights; None weighs every point 1.

    Returns:
        () float32: the (weighted) mean.
    """
    _check_same(pred, target, "targets")
    err = (pred.clamp(max=delta) - target.to(pred.dtype).clamp(max=delta)).abs()
    if weight is None:
        return err.mean()
    _check_same(pred, weight, "weights")
    weight = weight.to(pred.dtype)
    return (err * weight).sum() / weight.sum().clamp(min=1e-12)


def latent_norm(z: torch.Tensor, weight: float = 1e-4) -> torch.Tensor:
    """weight * mean over the batch of ||z_b||_2.

    Args:
        z: (B, L) float32 codes.
        weight: lambda (the paper: 1e-4).

    Returns:
        () float32.
    """
    if z.ndim != 2:
        raise LossError(f"codes must be (B, L), got {tuple(z.shape)}")
    return weight * z.norm(dim=1).mean()


def geometric_regulariser(pred: torch.Tensor, far: torch.Tensor, gamma: float = 100.0
                          ) -> torch.Tensor:
    """mean of exp(-gamma * pred) over the points marked far; zero when none is.

    Args:
        pred: (B, N) float32 predicted distances.
        far: (B, N) bool, the points the term applies to.
        gamma: sharpness.

    Returns:
        () float32.
    """
    _check_same(pred, far, "far mask")
    if far.dtype != torch.bool:
        raise LossError(f"the far mask must be bool, got {far.dtype}")
    weights = far.to(pred.dtype)
    return (torch.exp(-gamma * pred) * weights).sum() / weights.sum().clamp(min=1.0)


def udf_objective(pred: torch.Tensor, target: torch.Tensor, uniform: torch.Tensor,
                  z: torch.Tensor, config: LossConfig | None = None,
                  boundary: torch.Tensor | None = None
                  ) -> tuple[torch.Tensor, dict[str, float]]:
    """The whole objective and its parts.

    Args:
        pred: (B, N) float32 predicted distances.
        target: (B, N) float true distances.
        uniform: (B, N) bool, the points drawn from the uniform band; those whose true
            distance is at least ``config.far_min`` are the regulariser's far points.
        z: (B, L) float32 codes that produced ``pred``.
        config: weights; ``LossConfig()`` if None.
        boundary: (B, N) bool, the points of the boundary band, weighed
            ``config.boundary_weight`` in the L1 term; None: no such points.

    Returns:
        the () float32 loss to minimise, and its parts as floats: ``l1``, ``latent``, ``geo``.
    """
    config = config or LossConfig()
    _check_same(pred, uniform, "uniform mask")
    far = uniform & (target >= config.far_min)
    weight = None
    if boundary is not None:
        _check_same(pred, boundary, "boundary mask")
        if boundary.any():
            weight = 1.0 + (config.boundary_weight - 1.0) * boundary.to(pred.dtype)
    l1 = clamped_l1(pred, target, config.delta, weight)
    lat = latent_norm(z, config.latent_lambda)
    geo = config.geo_weight * geometric_regulariser(pred, far, config.geo_gamma)
    total = l1 + lat + geo
    return total, {"l1": float(l1.detach()), "latent": float(lat.detach()),
                   "geo": float(geo.detach())}


SURFACE_REACH = 0.08
"""``surface_chamfer``: candidate points are projected onto the decoded surface from at most
this far (the decoder learned distances up to the clamp, 0.1, so one step lands on it)."""

SURFACE_PICKS = 768
"""``surface_chamfer``: at most this many projected candidates per garment (the first ones
within reach), so the term's cost does not grow with the candidates drawn."""

SURFACE_TRUTH_QUERIES = 1024
"""``surface_chamfer``: the first this many true surface points are the truth -> decoded
direction's (all of them are the decoded -> truth direction's nearest-point targets)."""


def surface_chamfer(decoder, z: torch.Tensor, candidates: torch.Tensor,
                    truth: torch.Tensor, reach: float = SURFACE_REACH, clamp: float = 0.1,
                    picks: int = SURFACE_PICKS, truth_queries: int = SURFACE_TRUTH_QUERIES
                    ) -> torch.Tensor:
    """Squared-L2 chamfer between the decoded surfaces and the true ones, both directions
    summed (the Sketch2Mesh protocol the evaluation reports), differentiable in the codes.

    The clamped L1 of the paper costs a sheet in the wrong place at most ``delta`` a point
    however far it lies from the cloth, and a hedge between two shapes costs it little; this
    term costs both what the evaluation's chamfer costs them. Where the decoded surface lies is
    read off the field: a candidate point p with D(p) < ``reach`` is moved onto it,
    p' = p - D(p) n, with n the field's unit gradient at p (held fixed, so the surface moves
    along its normal as the code changes D). Then

        truth -> decoded: mean over true surface points t of min(D(t), clamp)^2
        decoded -> truth: mean over projected points p' of |p' - t(p')|^2

    with t(p') the true point nearest p' (found without gradients: a matched pair's gradient
    is the chamfer's).

    Args:
        decoder: the decoder (a ``UDFDecoder``; frozen or not).
        z: (B, L) codes, with gradients.
        candidates: (B, P, 3) points around the garments in random order (any bands; those
            farther than ``reach`` from the decoded surface are left out, and of the others
            the first ``picks``).
        truth: (B, T, 3) points on the true surfaces, in random order.
        reach, clamp, picks, truth_queries: see above and the module's constants.

    Returns:
        () float32: the mean over the garments of the two directions' sum. A garment with no
        candidate within ``reach`` adds only its truth -> decoded part.
    """
    if candidates.ndim != 3 or truth.ndim != 3 or candidates.shape[0] != truth.shape[0] \
            or z.shape[0] != truth.shape[0]:
        raise LossError(f"codes {tuple(z.shape)}, candidates {tuple(candidates.shape)} and "
                        f"truth {tuple(truth.shape)} must share their batch")
    if not 0 < reach <= clamp or picks < 1 or truth_queries < 1:
        raise LossError(f"bad surface_chamfer settings: reach {reach} (must be in (0, "
                        f"clamp {clamp}]), picks {picks}, truth_queries {truth_queries}")
    state = decoder.prepare(z)
    candidates, truth = candidates.detach(), truth.detach()
    d0, grad = distance_and_gradient(decoder, state, candidates)
    n = d0.shape[1]
    near = d0 < reach
    order = torch.arange(n, 0, -1, dtype=torch.float32, device=d0.device) / (2 * n)
    rows = torch.topk(near.float() + order, min(picks, n), dim=1).indices
    chosen = torch.gather(near, 1, rows).float()
    at = rows.unsqueeze(-1).expand(-1, -1, 3)
    picked = torch.gather(candidates, 1, at)
    normal = torch.gather(grad, 1, at)
    normal = normal / normal.norm(dim=-1, keepdim=True).clamp(min=1e-6)
    queries = truth[:, :truth_queries]
    d = decoder.query(state, torch.cat([queries, picked], dim=1))
    to_decoded = d[:, :queries.shape[1]].clamp(max=clamp).square().mean(dim=1)
    projected = picked - d[:, queries.shape[1]:].unsqueeze(-1) * normal
    with torch.no_grad():
        match = torch.cdist(projected, truth).argmin(dim=2)
    matched = torch.gather(truth, 1, match.unsqueeze(-1).expand(-1, -1, 3))
    nearest = (projected - matched).square().sum(dim=-1)
    to_truth = (nearest * chosen).sum(dim=1) / chosen.sum(dim=1).clamp(min=1.0)
    return (to_decoded + to_truth).mean()
