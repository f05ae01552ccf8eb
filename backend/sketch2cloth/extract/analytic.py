"""Exact unsigned distance fields of simple open surfaces, for testing and benchmarking extraction.

Each surface comes as an :class:`AnalyticSurface`: its UDF with exact gradients (the callable form
that :func:`sketch2cloth.extract.udf_to_mesh.extract_open_surface` takes), an area-uniform sampler
of the true surface, its area and its boundary circles.

The shapes stand in for garments: a disc (one opening), an open cylinder (a skirt: two), a
hemisphere (one) and a cylinder closed at its top by a hemisphere (a bag: one opening).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

UDF = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""(N, 3) float32 points -> (N,) float32 distances, (N, 3) float32 unit gradients."""


@dataclass(frozen=True)
class Circle:
    """A circle in 3D. center: (3,) float64. axis: (3,) unit normal of its plane. radius > 0."""

    center: np.ndarray
    axis: np.ndarray
    radius: float


@dataclass(frozen=True)
class AnalyticSurface:
    """An open surface known in closed form.

    name: short label. udf: exact unsigned distance field with gradients (see ``UDF``).
    sample: ``sample(n, rng)`` -> (n, 3) float64 points spread uniformly over the surface's area.
    area: surface area. rims: the boundary curves (openings), all circles here.
    """

    name: str
    udf: UDF
    sample: Callable[[int, np.random.Generator], np.ndarray]
    area: float
    rims: tuple[Circle, ...]

    @property
    def boundary_loops(self) -> int:
        """Number of openings."""
        return len(self.rims)

    @property
    def boundary_length(self) -> float:
        """Total length of the boundary curves."""
        return float(sum(2.0 * np.pi * rim.radius for rim in self.rims))

    def rim_distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (N,) float64 from points (N, 3) to the nearest boundary curve."""
        points = _as_points(points)
        dist = np.full(len(points), np.inf)
        for rim in self.rims:
            height, radius, unit = _radial(points - rim.center, rim.axis)
            dist = np.minimum(dist, _ring_distance(height, radius, unit, rim.axis, rim.radius)[0])
        return dist


def _frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Orthonormal (u, v, axis) with axis normalised; all (3,) float64."""
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u), axis


def _radial(q: np.ndarray, axis: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split offsets q (N, 3) into height along axis (N,), radius (N,) and radial unit (N, 3).

    Points on the axis get an arbitrary but fixed radial direction perpendicular to it.
    """
    height = q @ axis
    radial = q - height[:, None] * axis
    radius = np.linalg.norm(radial, axis=1)
    fallback = _frame(axis)[0]
    unit = np.where(radius[:, None] > 1e-12, radial / np.maximum(radius, 1e-12)[:, None], fallback)
    return height, radius, unit


def _ring_distance(
    height: np.ndarray, radius: np.ndarray, unit: np.ndarray, axis: np.ndarray, ring_radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Distance (N,) and unit gradient (N, 3) to a circle of ring_radius in the plane height 0."""
    dr = radius - ring_radius
    dist = np.hypot(dr, height)
    safe = np.maximum(dist, 1e-12)[:, None]
    grad = (dr[:, None] * unit + height[:, None] * axis) / safe
    return dist, grad


def _as_points(points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    return points


def _output(dist: np.ndarray, grad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return dist.astype(np.float32), grad.astype(np.float32)


def _disc_field(points: np.ndarray, center: np.ndarray, normal: np.ndarray, radius: float):
    q = points - center
    height, rad, unit = _radial(q, normal)
    inside = rad <= radius
    side = np.where(height >= 0.0, 1.0, -1.0)
    ring_d, ring_g = _ring_distance(height, rad, unit, normal, radius)
    dist = np.where(inside, np.abs(height), ring_d)
    grad = np.where(inside[:, None], side[:, None] * normal, ring_g)
    return dist, grad


def _cylinder_field(
    points: np.ndarray, center: np.ndarray, axis: np.ndarray, radius: float, half_height: float
):
    height, rad, unit = _radial(points - center, axis)
    beside = np.abs(height) <= half_height
    side = np.where(rad >= radius, 1.0, -1.0)
    end = np.sign(height) * half_height
    ring_d, ring_g = _ring_distance(height - end, rad, unit, axis, radius)
    dist = np.where(beside, np.abs(rad - radius), ring_d)
    grad = np.where(beside[:, None], side[:, None] * unit, ring_g)
    return dist, grad


def _hemisphere_field(points: np.ndarray, center: np.ndarray, axis: np.ndarray, radius: float):
    q = points - center
    height, rad, unit = _radial(q, axis)
    norm = np.linalg.norm(q, axis=1)
    direction = np.where(norm[:, None] > 1e-12, q / np.maximum(norm, 1e-12)[:, None], axis)
    side = np.where(norm >= radius, 1.0, -1.0)
    ring_d, ring_g = _ring_distance(height, rad, unit, axis, radius)
    upper = height >= 0.0
    dist = np.where(upper, np.abs(norm - radius), ring_d)
    grad = np.where(upper[:, None], side[:, None] * direction, ring_g)
    return dist, grad


def _sample_disc(n: int, rng: np.random.Generator, center, normal, radius) -> np.ndarray:
    u, v, _ = _frame(normal)
    r = radius * np.sqrt(rng.random(n))
    t = rng.uniform(0.0, 2.0 * np.pi, n)
    return center + (r * np.cos(t))[:, None] * u + (r * np.sin(t))[:, None] * v


def _sample_cylinder(n: int, rng: np.random.Generator, center, axis, radius, half_height):
    u, v, a = _frame(axis)
    t = rng.uniform(0.0, 2.0 * np.pi, n)
    h = rng.uniform(-half_height, half_height, n)
    ring = np.cos(t)[:, None] * u + np.sin(t)[:, None] * v
    return center + radius * ring + h[:, None] * a


def _sample_hemisphere(n: int, rng: np.random.Generator, center, axis, radius) -> np.ndarray:
    # Archimedes: the height of a uniform point on a sphere is uniform.
    u, v, a = _frame(axis)
    h = radius * rng.random(n)
    r = np.sqrt(np.maximum(radius**2 - h**2, 0.0))
    t = rng.uniform(0.0, 2.0 * np.pi, n)
    return center + (r * np.cos(t))[:, None] * u + (r * np.sin(t))[:, None] * v + h[:, None] * a


def tilted_disc(
    radius: float = 0.6,
    center: tuple[float, float, float] = (0.013, -0.021, 0.017),
    normal: tuple[float, float, float] = (0.3, 1.0, 0.45),
) -> AnalyticSurface:
    """A flat disc in a plane that is not axis aligned (one boundary loop)."""
    c, n = np.asarray(center, dtype=np.float64), _frame(normal)[2]

    def udf(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _output(*_disc_field(_as_points(points), c, n, radius))

    return AnalyticSurface(
        name="disc",
        udf=udf,
        sample=lambda k, rng: _sample_disc(k, rng, c, n, radius),
        area=float(np.pi * radius**2),
        rims=(Circle(c, n, radius),),
    )


def open_cylinder(
    radius: float = 0.4,
    height: float = 1.0,
    center: tuple[float, float, float] = (0.011, 0.019, -0.014),
    axis: tuple[float, float, float] = (0.0, 1.0, 0.0),
) -> AnalyticSurface:
    """A cylinder without caps (two boundary loops), like a tube skirt."""
    c, a, half = np.asarray(center, dtype=np.float64), _frame(axis)[2], 0.5 * height

    def udf(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _output(*_cylinder_field(_as_points(points), c, a, radius, half))

    return AnalyticSurface(
        name="cylinder",
        udf=udf,
        sample=lambda k, rng: _sample_cylinder(k, rng, c, a, radius, half),
        area=float(2.0 * np.pi * radius * height),
        rims=(Circle(c - half * a, a, radius), Circle(c + half * a, a, radius)),
    )


def hemisphere(
    radius: float = 0.6,
    center: tuple[float, float, float] = (-0.012, -0.23, 0.016),
    axis: tuple[float, float, float] = (0.0, 1.0, 0.0),
) -> AnalyticSurface:
    """Half a sphere, its dome toward +axis, open at the equator (one boundary loop)."""
    c, a = np.asarray(center, dtype=np.float64), _frame(axis)[2]

    def udf(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _output(*_hemisphere_field(_as_points(points), c, a, radius))

    return AnalyticSurface(
        name="hemisphere",
        udf=udf,
        sample=lambda k, rng: _sample_hemisphere(k, rng, c, a, radius),
        area=float(2.0 * np.pi * radius**2),
        rims=(Circle(c, a, radius),),
    )


def capped_cylinder(
    radius: float = 0.4,
    height: float = 1.0,
    center: tuple[float, float, float] = (0.011, -0.186, -0.014),
    axis: tuple[float, float, float] = (0.0, 1.0, 0.0),
) -> AnalyticSurface:
    """An open cylinder closed at its +axis end by a hemisphere: a bag, one boundary loop.

    ``center`` is the centre of the cylinder part; the cap's dome rises ``radius`` above its top.
    """
    c, a, half = np.asarray(center, dtype=np.float64), _frame(axis)[2], 0.5 * height
    top = c + half * a
    tube_area = 2.0 * np.pi * radius * height
    cap_area = 2.0 * np.pi * radius**2

    def udf(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = _as_points(points)
        d_tube, g_tube = _cylinder_field(p, c, a, radius, half)
        d_cap, g_cap = _hemisphere_field(p, top, a, radius)
        cap = d_cap < d_tube
        return _output(np.where(cap, d_cap, d_tube), np.where(cap[:, None], g_cap, g_tube))

    def sample(k: int, rng: np.random.Generator) -> np.ndarray:
        n_cap = rng.binomial(k, cap_area / (cap_area + tube_area))
        return np.concatenate(
            [
                _sample_hemisphere(n_cap, rng, top, a, radius),
                _sample_cylinder(k - n_cap, rng, c, a, radius, half),
            ]
        )

    return AnalyticSurface(
        name="bag",
        udf=udf,
        sample=sample,
        area=float(tube_area + cap_area),
        rims=(Circle(c - half * a, a, radius),),
    )


def with_smooth_noise(
    surface: AnalyticSurface, amplitude: float = 0.002, wavenumber: float = 9.0
) -> AnalyticSurface:
    """The same surface seen through a field with a smooth positive error, like a learned UDF.

    The field becomes ``d(p) + amplitude * (1 + sin(k x + 0.3) sin(k y + 1.1) sin(k z + 2.3))``:
    it never quite reaches zero (between 0 and 2 * amplitude on the surface) and its gradient is
    the exact one plus the noise's (up to about amplitude * k * sqrt(3) in size). The gradient
    returned is that full derivative, not renormalised, as autograd on a network would give it.

    Args:
        surface: the exact surface.
        amplitude: size of the error (field units).
        wavenumber: k, radians per unit length.

    Returns:
        A surface with the same geometry and samplers but the perturbed ``udf``.
    """
    phase = np.array([0.3, 1.1, 2.3])

    def udf(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p = _as_points(points)
        dist, grad = surface.udf(p)
        arg = wavenumber * p + phase
        s, c = np.sin(arg), np.cos(arg)
        noise = amplitude * (1.0 + s.prod(axis=1))
        noise_grad = amplitude * wavenumber * np.stack(
            [c[:, 0] * s[:, 1] * s[:, 2], s[:, 0] * c[:, 1] * s[:, 2], s[:, 0] * s[:, 1] * c[:, 2]],
            axis=1,
        )
        return _output(dist + noise, grad + noise_grad)

    return replace(surface, name=f"{surface.name}+noise", udf=udf)



def thick_tube(half_width: float, floor: float = 0.002, amplitude: float = 0.001,
               **cylinder) -> AnalyticSurface:
    """An open cylinder seen through a field that is flat near zero across a thick slab.

    The field is ``hypot(max(|r - R| - half_width, 0), max(|h| - H, 0)) + floor``, then
    ``with_smooth_noise`` of ``amplitude``: unsure of the tube's radius by ``half_width`` but
    sure of where its rims are, as a learned decoder is of a messy skirt (its flutes, its depth
    that a front sketch does not show) but not of its hem, which the sketch draws. Inside the
    slab the field's only gradient is the noise's. The slab's medial surface is the tube.

    Args:
        half_width: half the slab's thickness. floor: the field's value inside it.
        amplitude: size of the noise (0: none). cylinder: ``open_cylinder``'s arguments.
    """
    tube = open_cylinder(**cylinder)
    low, high = tube.rims
    centre, axis, radius = 0.5 * (low.center + high.center), low.axis, low.radius
    half = 0.5 * float(np.linalg.norm(high.center - low.center))

    def udf(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        height, rad, unit = _radial(_as_points(points) - centre, axis)
        across = np.maximum(np.abs(rad - radius) - half_width, 0.0)
        along = np.maximum(np.abs(height) - half, 0.0)
        dist = np.hypot(across, along)
        safe = np.maximum(dist, 1e-12)[:, None]
        grad = (across[:, None] * np.sign(rad - radius)[:, None] * unit
                + along[:, None] * np.sign(height)[:, None] * axis) / safe
        return _output(dist + floor, grad)

    flat = replace(tube, name="tube+slab", udf=udf)
    return with_smooth_noise(flat, amplitude=amplitude) if amplitude > 0 else flat
