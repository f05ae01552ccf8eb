"""The one camera of Sketch2Cloth: JSON form, training views and projection to pixels.

The JSON form is the contract of conventions.md, shared with the three.js viewer and the REST API::

    {"position": [0, 0, 2.5], "target": [0, 0, 0], "up": [0, 1, 0],
     "projection": "orthographic", "ortho_height": 2.0, "fov_deg": 45, "image_size": [256, 256]}

The camera frame is three.js's ``Matrix4.lookAt``: the camera looks from ``position`` toward
``target``, its right axis is ``up x back`` and its up axis ``back x right`` (``back`` pointing
from the target to the camera). An orthographic camera equals a three.js ``OrthographicCamera``
with ``top - bottom = ortho_height`` and ``right - left = ortho_height * W / H`` (zoom folded into
``ortho_height``); a perspective camera equals a ``PerspectiveCamera`` with ``fov = fov_deg`` and
``aspect = W / H``.

Pixel coordinates: x to the right, y down, origin at the top-left corner of the image; pixel
``(i, j)`` (column, row) covers ``[i, i + 1] x [j, j + 1]``, its centre is ``(i + 0.5, j + 0.5)``.
Depth is the distance along the viewing direction, positive in front of the camera.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from numbers import Integral, Real
from typing import Any

import numpy as np

PROJECTIONS = ("orthographic", "perspective")
MIN_IMAGE_SIDE = 16
MAX_IMAGE_SIDE = 4096
TRAINING_DISTANCE = 2.5
"""Distance of the training cameras from the origin (conventions.md)."""


class RenderError(ValueError):
    """Bad input to the renderer (arrays of the wrong shape or type, non-finite values)."""


class CameraError(RenderError):
    """An invalid camera; the message names the offending field."""


def _vector3(name: str, value: Any) -> tuple[float, float, float]:
    if isinstance(value, str | bytes) or not hasattr(value, "__len__"):
        raise CameraError(f"camera field {name!r} must be a list of 3 numbers, got {value!r}")
    if len(value) != 3:
        raise CameraError(f"camera field {name!r} must have 3 components, got {len(value)}")
    return tuple(_real(name, v) for v in value)  # type: ignore[return-value]


def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, Real):
        raise CameraError(f"camera field {name!r} must be numeric, got {value!r}")
    try:
        out = float(value)
    except OverflowError:  # an integer too large for a float (JSON allows any)
        raise CameraError(f"camera field {name!r} must be finite; one of its numbers is too "
                          f"large for a float") from None
    if not math.isfinite(out):
        raise CameraError(f"camera field {name!r} must be finite, got {value!r}")
    return out


def _image_size(value: Any) -> tuple[int, int]:
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != 2:
        raise CameraError(f"camera field 'image_size' must be [width, height], got {value!r}")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, Integral):
            raise CameraError(f"camera field 'image_size' must hold two integers, got {value!r}")
        if not MIN_IMAGE_SIDE <= int(v) <= MAX_IMAGE_SIDE:
            raise CameraError(
                f"camera field 'image_size' sides must lie in [{MIN_IMAGE_SIDE}, "
                f"{MAX_IMAGE_SIDE}], got {value!r}"
            )
        out.append(int(v))
    return out[0], out[1]


@dataclass(frozen=True)
class Camera:
    """A pinhole or orthographic camera in the JSON form of conventions.md.

    Construction validates every field (raising `CameraError`) and normalises the types:
    vectors become tuples of floats, ``image_size`` a tuple of ints ``(width, height)``.
    The defaults are the training front view.
    """

    position: tuple[float, float, float] = (0.0, 0.0, TRAINING_DISTANCE)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    projection: str = "orthographic"
    ortho_height: float = 2.0
    fov_deg: float = 45.0
    image_size: tuple[int, int] = (256, 256)

    def __post_init__(self) -> None:
        position = _vector3("position", self.position)
        target = _vector3("target", self.target)
        up = _vector3("up", self.up)
        if not isinstance(self.projection, str) or self.projection not in PROJECTIONS:
            raise CameraError(
                f"camera field 'projection' must be one of {PROJECTIONS}, got {self.projection!r}"
            )
        ortho_height = _real("ortho_height", self.ortho_height)
        if ortho_height <= 0:
            raise CameraError(f"camera field 'ortho_height' must be > 0, got {ortho_height}")
        fov_deg = _real("fov_deg", self.fov_deg)
        if not 0 < fov_deg < 179:
            raise CameraError(f"camera field 'fov_deg' must lie in (0, 179), got {fov_deg}")
        image_size = _image_size(self.image_size)

        back = np.subtract(position, target)
        distance = float(np.linalg.norm(back))
        if distance <= 1e-9 * max(1.0, float(np.abs(position).max())):
            raise CameraError("camera fields 'position' and 'target' must differ")
        up_norm = float(np.linalg.norm(up))
        if up_norm == 0:
            raise CameraError("camera field 'up' must be a non-zero vector")
        if np.linalg.norm(np.cross(np.divide(up, up_norm), back / distance)) < 1e-6:
            raise CameraError("camera field 'up' must not be parallel to the viewing direction")

        for name, value in (
            ("position", position),
            ("target", target),
            ("up", up),
            ("ortho_height", ortho_height),
            ("fov_deg", fov_deg),
            ("image_size", image_size),
        ):
            object.__setattr__(self, name, value)

    # ----------------------------------------------------------------- JSON

    @classmethod
    def from_json(cls, obj: Mapping[str, Any]) -> Camera:
        """Build a camera from its JSON object; missing fields take the defaults.

        Raises `CameraError` for a non-mapping, unknown keys or any invalid field.
        """
        if not isinstance(obj, Mapping):
            raise CameraError(f"camera must be a JSON object, got {type(obj).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(str(k) for k in obj if k not in known)
        if unknown:
            raise CameraError(f"unknown camera field(s) {unknown}; known: {sorted(known)}")
        return cls(**obj)

    def to_json(self) -> dict[str, Any]:
        """The camera as a JSON-serialisable dict (lists for vectors); `from_json` inverts it."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}

    # ------------------------------------------------------------ geometry

    @property
    def width(self) -> int:
        return self.image_size[0]

    @property
    def height(self) -> int:
        return self.image_size[1]

    @property
    def is_perspective(self) -> bool:
        return self.projection == "perspective"

    def basis(self) -> np.ndarray:
        """Rows right, up, forward of the camera frame in world space: (3, 3) float64.

        ``forward`` is the unit viewing direction (target - position); right and up are the
        three.js ``lookAt`` axes (up orthogonalised against the viewing direction).
        """
        back = np.subtract(self.position, self.target)
        back /= np.linalg.norm(back)
        right = np.cross(self.up, back)
        right /= np.linalg.norm(right)
        up = np.cross(back, right)
        return np.stack([right, up, -back])

    def view_matrix(self) -> np.ndarray:
        """World -> camera (three.js ``matrixWorldInverse``, camera looks down -z): (4, 4) f64."""
        right, up, forward = self.basis()
        rotation = np.stack([right, up, -forward])
        out = np.eye(4)
        out[:3, :3] = rotation
        out[:3, 3] = -rotation @ np.asarray(self.position)
        return out

    def projection_matrix(self, near: float = 0.1, far: float = 100.0) -> np.ndarray:
        """Camera -> clip space exactly as three.js builds it (OpenGL NDC): (4, 4) float64."""
        aspect = self.width / self.height
        out = np.zeros((4, 4))
        if self.is_perspective:
            f = 1.0 / math.tan(math.radians(self.fov_deg) / 2)
            out[0, 0] = f / aspect
            out[1, 1] = f
            out[2, 2] = -(far + near) / (far - near)
            out[2, 3] = -2 * far * near / (far - near)
            out[3, 2] = -1.0
        else:
            half_h = self.ortho_height / 2
            out[0, 0] = 1.0 / (half_h * aspect)
            out[1, 1] = 1.0 / half_h
            out[2, 2] = -2.0 / (far - near)
            out[2, 3] = -(far + near) / (far - near)
            out[3, 3] = 1.0
        return out

    def pixel_scale(self) -> float:
        """Pixels per world unit: at any depth (orthographic), or times 1/depth (perspective)."""
        if self.is_perspective:
            return self.height / (2 * math.tan(math.radians(self.fov_deg) / 2))
        return self.height / self.ortho_height

    def pixel_footprint(self, depth: np.ndarray | float) -> np.ndarray | float:
        """World size of one pixel at the given depth (constant for orthographic cameras)."""
        if self.is_perspective:
            return np.asarray(depth) / self.pixel_scale()
        return 1.0 / self.pixel_scale()

    def to_camera_space(self, points: np.ndarray) -> np.ndarray:
        """World points (N, 3) -> camera coordinates (N, 3) float64: (right, up, depth)."""
        pts = _as_points(points)
        return (pts - np.asarray(self.position)) @ self.basis().T

    def camera_to_pixels(self, cam: np.ndarray) -> np.ndarray:
        """Camera coordinates (N, 3) (right, up, depth) -> pixel coordinates (N, 2) float64.

        Perspective points with depth <= 0 have no image and come out as NaN.
        """
        s = self.pixel_scale()
        x, y = cam[:, 0], cam[:, 1]
        if self.is_perspective:
            d = cam[:, 2]
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = np.where(d > 0, s / d, np.nan)
            x, y = x * inv, y * inv
        else:
            x, y = x * s, y * s
        return np.stack([self.width / 2 + x, self.height / 2 - y], axis=1)

    def pixels_to_camera(self, cols: np.ndarray, rows: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray]:
        """``camera_to_pixels`` inverted for pixel centres: the (right, up) camera coordinates
        of the pixels (column i, row j), whose centres lie at (i + 0.5, j + 0.5).

        Orthographic cameras only (through a perspective camera a pixel sees a ray); for the
        front camera (``azimuth_camera(0)``) these are garment space's x and y.
        """
        if self.is_perspective:
            raise CameraError("pixels map back to the image plane only for orthographic cameras")
        s = self.pixel_scale()
        return ((np.asarray(cols, dtype=np.float64) + 0.5 - self.width / 2) / s,
                (self.height / 2 - (np.asarray(rows, dtype=np.float64) + 0.5)) / s)

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Project world points to the image.

        Args:
            points: (N, 3) float world coordinates.

        Returns:
            pixels: (N, 2) float64 pixel coordinates (x right, y down, top-left origin, centres
                at i + 0.5); NaN for perspective points with depth <= 0.
            depth: (N,) float64 distance along the viewing direction (positive in front).
        """
        cam = self.to_camera_space(points)
        return self.camera_to_pixels(cam), cam[:, 2].copy()


def _as_points(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise RenderError(f"points must have shape (N, 3), got {pts.shape}")
    if not np.issubdtype(pts.dtype, np.number) or np.issubdtype(pts.dtype, np.complexfloating):
        raise RenderError(f"points must be real numbers, got dtype {pts.dtype}")
    pts = pts.astype(np.float64, copy=False)
    if not np.isfinite(pts).all():
        raise RenderError("points must be finite")
    return pts


def azimuth_camera(deg: float, **overrides: Any) -> Camera:
    """The training camera at azimuth ``deg`` (degrees), rotated about +y (right-handed).

    position = (2.5 sin a, 0, 2.5 cos a): azimuth 0 is the front view (on +z looking toward -z),
    azimuth 90 sits on +x. ``overrides`` replace any other field (``projection``, ``image_size``
    ...); overriding ``position`` is refused since the azimuth defines it.
    """
    if "position" in overrides:
        raise CameraError("azimuth_camera sets 'position' itself; do not override it")
    a = math.radians(_real("azimuth", deg))
    position = (TRAINING_DISTANCE * math.sin(a), 0.0, TRAINING_DISTANCE * math.cos(a))
    return Camera(position=position, **overrides)


def training_cameras(n: int = 36, **overrides: Any) -> list[Camera]:
    """``n`` training cameras at azimuths 0, 360/n, ... (36 -> 0, 10, ..., 350 degrees)."""
    if isinstance(n, bool) or not isinstance(n, Integral) or n < 1:
        raise CameraError(f"number of training cameras must be a positive integer, got {n!r}")
    return [azimuth_camera(360.0 * i / n, **overrides) for i in range(int(n))]
