"""Cloth-like detail without a simulator: gravity sag, folds and wrinkles as smooth fields.

All fields are functions of the flat panel position (x, y) only, so front and back panels get
identical displacements along their shared seams and stay stitched. Depth modulations multiply
the panel depth, which is zero at the seams, so folds never open a seam; in-plane displacements
are kept small against their wavelength so the sheet never folds over itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ClothDetail:
    """Random smooth fields of one garment (all lengths in cm).

    Attributes:
        fold_k, fold_phase, fold_amp: vertical folds, waves in x whose strength grows below the
            hanging line: (n,) wavenumbers, phases, relative amplitudes.
        wrinkle_dir, wrinkle_k, wrinkle_phase, wrinkle_amp: short waves in random directions.
        sag: downward sag at full hang, cm.
        sag_k, sag_phase: waviness of the sagging hem.
        sleeve_droop: how far a horizontal sleeve's cuff hangs below its line, cm.
    """

    fold_k: np.ndarray
    fold_phase: np.ndarray
    fold_amp: np.ndarray
    wrinkle_dir: np.ndarray
    wrinkle_k: np.ndarray
    wrinkle_phase: np.ndarray
    wrinkle_amp: np.ndarray
    sag: float
    sag_k: float
    sag_phase: float
    sleeve_droop: float


def sample_detail(
    rng: np.random.Generator, fold_amplitude: float, wrinkle_amplitude: float, sag: float,
    loose_width: float,
) -> ClothDetail:
    """Draw the fields; wider (looser) garments get longer, stronger folds."""
    n_fold = 5
    wavelength = rng.uniform(7.0, 12.0, n_fold) * np.clip(loose_width / 25.0, 0.8, 2.0)
    fold_amp = fold_amplitude * rng.uniform(0.4, 1.0, n_fold) / np.sqrt(n_fold / 2)
    n_wr = 6
    ang = rng.uniform(0, np.pi, n_wr)
    return ClothDetail(
        fold_k=2 * np.pi / wavelength,
        fold_phase=rng.uniform(0, 2 * np.pi, n_fold),
        fold_amp=fold_amp,
        wrinkle_dir=np.stack([np.cos(ang), np.sin(ang)], axis=1),
        wrinkle_k=2 * np.pi / rng.uniform(6.0, 14.0, n_wr),
        wrinkle_phase=rng.uniform(0, 2 * np.pi, n_wr),
        wrinkle_amp=wrinkle_amplitude * rng.uniform(0.3, 1.0, n_wr) / np.sqrt(n_wr / 2),
        sag=sag,
        sag_k=2 * np.pi / rng.uniform(12.0, 30.0),
        sag_phase=rng.uniform(0, 2 * np.pi),
        sleeve_droop=rng.uniform(0.0, 4.0),
    )


def below(y: np.ndarray, top_y: float, length: float) -> np.ndarray:
    """0 above the hanging line, growing to 1 a ``length`` below it (in a straight line)."""
    return np.clip((top_y - y) / length, 0.0, 1.0)


def hang(y: np.ndarray, top_y: float, length: float) -> np.ndarray:
    """0 above the hanging line, growing to 1 a ``length`` below it (smooth)."""
    t = below(y, top_y, length)
    return t * t * (3.0 - 2.0 * t)


def depth_factor(pts: np.ndarray, detail: ClothDetail, top_y: float, length: float) -> np.ndarray:
    """Multiplicative depth modulation (N,) for panel points (N, 2): folds and wrinkles."""
    h = hang(pts[:, 1], top_y, length)
    folds = np.sin(pts[:, :1] * detail.fold_k + detail.fold_phase) @ detail.fold_amp
    wr = np.sin((pts @ detail.wrinkle_dir.T) * detail.wrinkle_k + detail.wrinkle_phase)
    wrinkles = wr @ detail.wrinkle_amp
    return np.clip(1.0 + (0.25 + 0.75 * h) * folds + wrinkles, 0.4, None)


def warp(
    pts: np.ndarray, detail: ClothDetail, top_y: float, length: float, sleeve_start_x: float,
    arm_dir: np.ndarray,
) -> np.ndarray:
    """In-plane displacement of panel points (N, 2) -> (N, 2): hem sag and sleeve droop.

    The sag is a smooth function of height with a gentle wave across x, so the hem hangs
    unevenly; a sleeve droops in proportion to how horizontal it is and how far out a point is.
    """
    out = pts.copy()
    h = hang(pts[:, 1], top_y, length)
    wave = 1.0 + 0.4 * np.sin(pts[:, 0] * detail.sag_k + detail.sag_phase)
    out[:, 1] -= detail.sag * h**1.5 * wave
    # Folds pull the silhouette in and out a little where the cloth hangs free.
    fold = np.sin(pts[:, :1] * detail.fold_k + detail.fold_phase) @ (
        detail.fold_amp / detail.fold_k
    )
    out[:, 0] += 0.6 * h * fold
    if np.isfinite(sleeve_start_x):
        reach = np.clip(np.abs(pts[:, 0]) - sleeve_start_x, 0.0, None)
        horizontal = abs(arm_dir[0])
        out[:, 1] -= detail.sleeve_droop * horizontal * (reach / 30.0) ** 2
    return out


def taubin_smooth(
    vertices: np.ndarray, faces: np.ndarray, fixed: np.ndarray, iterations: int = 4,
    lam: float = 0.5, mu: float = -0.53,
) -> np.ndarray:
    """Taubin lambda|mu smoothing with uniform weights; ``fixed`` (V,) bool vertices stay put.

    Removes the crease where front and back meet at a seam without shrinking the garment.
    """
    import scipy.sparse as sp

    n = len(vertices)
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e = np.concatenate([e, e[:, ::-1]])
    adj = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
    adj.data[:] = 1.0
    deg = np.asarray(adj.sum(axis=1)).ravel()
    move = (~fixed)[:, None].astype(np.float64)
    v = vertices.copy()
    for _ in range(iterations):
        for f in (lam, mu):
            lap = adj @ v / deg[:, None] - v
            v = v + f * move * lap
    return v


def flute(vertices: np.ndarray, amplitude: float, count: float, top_y: float, length: float,
          rng: np.random.Generator, cone: bool = False) -> np.ndarray:
    """Radial flutes: the hanging part of a skirt waves in and out around the body's axis.

    A flared hem does not hang as a smooth cone: the spare cloth falls in flutes all round,
    which zig-zag the hem and the silhouette and put fold lines into a front view. Each point's
    distance from the vertical axis is scaled by ``1 + a h(y) g(theta)``: ``g`` a sum of two
    waves round the axis (``n`` and about ``1.6 n`` per turn, random phases), ``h`` growing from
    0 at the top of the flutes to 1 a ``length`` below. The cross-section stays star-shaped
    round the axis (``a`` < 0.5), so the sheet never passes through itself.

    Args:
        vertices: (V, 3) the stitched garment, cm, axis at x = z = 0.
        amplitude, count, top_y, length: the pattern's ``flute_*`` fields (``a``, ``n``, the
            top of the flutes and the length they grow over); amplitude 0 leaves the garment
            as it is and draws nothing from ``rng``.
        cone: the flutes of a cone of cloth (generator version 7): ``h`` grows in a straight
            line, as the spare cloth of a flared skirt grows with the distance below where it
            starts, so the silhouette flares in a straight line instead of a bell's, and the
            waves are the first one alone: round lobes, as a real circle skirt's hem hangs in,
            not the zig-zag the second wave (1.6 times as many) adds. The same draws from
            ``rng`` either way.
    Returns:
        (V, 3) the fluted vertices (a copy).
    """
    out = vertices.copy()
    if amplitude <= 0.0 or count <= 0.0:
        return out
    n = np.array([round(count), round(1.6 * count)], dtype=np.float64)
    weight = np.array([1.0, 0.0 if cone else 0.45]) * rng.uniform(0.7, 1.0, 2)
    phase = rng.uniform(0.0, 2.0 * np.pi, 2)
    theta = np.arctan2(vertices[:, 2], vertices[:, 0])
    g = np.sin(theta[:, None] * n + phase) @ weight / weight.sum()
    grow = (below if cone else hang)(vertices[:, 1], top_y, length)
    scale = 1.0 + min(amplitude, 0.45) * grow * g
    out[:, 0] *= scale
    out[:, 2] *= scale
    return out
