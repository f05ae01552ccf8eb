"""Calling an unsigned distance field: checking what it returns and counting what it costs.

A field is any callable ``udf(points)`` taking (N, 3) float32 points and returning either a pair
``(distances (N,), gradients (N, 3))`` or the distances alone. A field that returns gradients
may also have a ``distances(points)`` method giving the distances alone, cheaper (a learned
decoder's without its gradients costs about half as much); extraction then asks for gradients
only where it uses them. A learned decoder costs one or two microseconds per point here, so
extraction counts both the calls and the points evaluated.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


class ExtractionError(ValueError):
    """Extraction was asked something it cannot do (bad arguments or a misbehaving field)."""


class EmptySurfaceError(ExtractionError):
    """The field has no zero level set inside the grid: nothing to extract."""


class FieldError(ExtractionError):
    """The distance field returned something of the wrong shape, type or value."""


class FieldProbe:
    """Evaluates a UDF in batches, checks its answers and counts points, calls and time.

    Attributes:
        has_gradients: whether the field returns gradients (known after the first call; None
            before it).
        points_evaluated: total points passed to the field.
        calls: number of times the field was called.
        seconds: wall time spent inside the field.
    """

    def __init__(self, udf: Callable, max_batch: int | None = None) -> None:
        """Wrap a field.

        Args:
            udf: the field (see the module docstring).
            max_batch: largest number of points per call; None for no limit.
        """
        if not callable(udf):
            raise ExtractionError(f"udf must be callable, got {type(udf).__name__}")
        if max_batch is not None and max_batch < 1:
            raise ExtractionError(f"max_batch must be a positive number of points, got {max_batch}")
        self._udf = udf
        distances = getattr(udf, "distances", None)
        self._distances = distances if callable(distances) else None
        self._max_batch = max_batch
        self.has_gradients: bool | None = None
        self.points_evaluated = 0
        self.calls = 0
        self.seconds = 0.0

    @property
    def cheap_distances(self) -> bool:
        """Whether the field can give distances without gradients (a ``distances`` method)."""
        return self._distances is not None

    def __call__(self, points: np.ndarray, gradients: bool = True
                 ) -> tuple[np.ndarray, np.ndarray | None]:
        """Evaluate the field.

        Args:
            points: (N, 3) float array.
            gradients: False when the caller does not need them: a field with a
                ``distances`` method then gives the distances alone (the gradients None);
                another field is called as usual.

        Returns:
            distances: (N,) float64.
            gradients: (N, 3) float64, or None when the field gives no gradients or they
                were not asked for from a field that can skip them.
        """
        points = np.ascontiguousarray(points, dtype=np.float32)
        n = len(points)
        step = n if self._max_batch is None else self._max_batch
        alone = not gradients and self._distances is not None
        dist = np.empty(n, dtype=np.float64)
        grad = None if alone else np.empty((n, 3), dtype=np.float64)
        for begin in range(0, n, max(step, 1)):
            chunk = points[begin : begin + step]
            d, g = self._call(chunk, alone)
            dist[begin : begin + len(chunk)] = d
            if g is not None:
                grad[begin : begin + len(chunk)] = g
        return dist, (grad if grad is not None and self.has_gradients else None)

    def _call(self, chunk: np.ndarray, alone: bool = False
              ) -> tuple[np.ndarray, np.ndarray | None]:
        """One call of the field (``alone``: of its ``distances`` method), checked."""
        start = time.perf_counter()
        out = self._distances(chunk) if alone else self._udf(chunk)
        self.seconds += time.perf_counter() - start
        self.calls += 1
        self.points_evaluated += len(chunk)
        with_grad = not alone and isinstance(out, tuple | list)
        if with_grad and len(out) != 2:
            raise FieldError(
                f"udf must return distances or (distances, gradients), got {len(out)} values"
            )
        if not alone and self.has_gradients is None:
            self.has_gradients = with_grad
        elif not alone and self.has_gradients != with_grad:
            raise FieldError("udf returned gradients on some calls and not on others")
        dist = _checked(out[0] if with_grad else out, (len(chunk),), "distances")
        grad = _checked(out[1], (len(chunk), 3), "gradients") if with_grad else None
        if np.any(dist < 0.0):
            raise FieldError(f"udf returned negative distances (min {dist.min():.3g})")
        return dist, grad


def _checked(array: object, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        out = np.asarray(array, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise FieldError(f"udf {name} are not numeric: {exc}") from exc
    if out.shape != shape:
        raise FieldError(f"udf {name} must have shape {shape}, got {out.shape}")
    if not np.isfinite(out).all():
        raise FieldError(f"udf {name} contain NaN or inf")
    return out
