"""Shaded renders and labelled contact sheets, for figures and side-by-side comparisons."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from .camera import Camera, RenderError
from .raster import as_mesh_arrays, rasterize

AMBIENT = 0.35
"""Share of the light that reaches every surface, however it is turned."""

LIGHT_IN_CAMERA = np.array([-0.35, 0.5, -1.0]) / np.linalg.norm([-0.35, 0.5, -1.0])
"""Unit direction toward the light in camera axes (right, up, forward): upper left, behind the
viewer."""


def shade(
    vertices: np.ndarray,
    faces: np.ndarray,
    camera: Camera,
    color: tuple[float, float, float] = (0.8, 0.8, 0.85),
) -> np.ndarray:
    """Flat two-sided Lambert + ambient render on a white background.

    Each face is lit on the side the camera sees (its normal is flipped toward the viewer), by
    one directional light fixed to the camera (see `LIGHT_IN_CAMERA`) plus `AMBIENT`.

    Args:
        vertices: (V, 3) float; faces: (F, 3) int.
        camera: the camera.
        color: RGB albedo in [0, 1].

    Returns:
        (H, W, 3) uint8 RGB image.
    """
    albedo = np.asarray(color, dtype=np.float64)
    if albedo.shape != (3,) or not np.isfinite(albedo).all() or (albedo < 0).any() or (
        albedo > 1
    ).any():
        raise RenderError(f"color must be 3 numbers in [0, 1], got {color!r}")
    vertices, faces = as_mesh_arrays(vertices, faces)
    _, face_id = rasterize(vertices, faces, camera)
    hit = face_id >= 0
    width, height = camera.image_size
    image = np.full((height, width, 3), 255, dtype=np.uint8)
    if not hit.any():
        return image

    visible = np.unique(face_id[hit])
    corners = vertices[faces[visible]]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    right, up, forward = camera.basis()
    if camera.is_perspective:
        to_eye = np.asarray(camera.position) - corners.mean(axis=1)
    else:
        to_eye = np.broadcast_to(-forward, normal.shape)
    normal *= np.where(np.einsum("ij,ij->i", normal, to_eye) < 0, -1.0, 1.0)[:, None]
    light = LIGHT_IN_CAMERA @ np.stack([right, up, forward])
    intensity = AMBIENT + (1 - AMBIENT) * np.clip(normal @ light, 0, None)
    face_rgb = np.clip(np.round(255 * intensity[:, None] * albedo), 0, 255).astype(np.uint8)
    image[hit] = face_rgb[np.searchsorted(visible, face_id[hit])]
    return image


def contact_sheet(
    images: Sequence[np.ndarray],
    cols: int,
    labels: Sequence[str] | None = None,
    *,
    gap: int = 4,
    label_height: int = 16,
) -> np.ndarray:
    """Tile images into a grid on white, each with an optional text label underneath.

    Args:
        images: (H_i, W_i) or (H_i, W_i, 3) uint8 (RGB) or bool (True drawn black) images;
            sizes may differ, each cell is as large as the largest image.
        cols: images per row.
        labels: one string per image (drawn with cv2.putText, cut to the cell's width), or None.
        gap: white pixels between cells and around the sheet.
        label_height: height of the label strip under each image, when there are labels.

    Returns:
        (rows * (cell_h + gap) + gap, cols * (cell_w + gap) + gap, 3) uint8 RGB image.
    """
    if not len(images):
        raise RenderError("contact_sheet needs at least one image")
    if isinstance(cols, bool) or not isinstance(cols, int) or cols < 1:
        raise RenderError(f"cols must be a positive integer, got {cols!r}")
    if labels is not None and len(labels) != len(images):
        raise RenderError(f"got {len(labels)} labels for {len(images)} images")
    tiles = [_as_rgb(image, i) for i, image in enumerate(images)]
    cell_h = max(t.shape[0] for t in tiles) + (label_height if labels is not None else 0)
    cell_w = max(t.shape[1] for t in tiles)
    rows = -(-len(tiles) // cols)
    sheet = np.full(
        (rows * (cell_h + gap) + gap, cols * (cell_w + gap) + gap, 3), 255, dtype=np.uint8
    )
    for i, tile in enumerate(tiles):
        top = gap + (i // cols) * (cell_h + gap)
        left = gap + (i % cols) * (cell_w + gap)
        sheet[top : top + tile.shape[0], left : left + tile.shape[1]] = tile
        if labels is not None:
            strip = np.full((label_height, cell_w, 3), 255, dtype=np.uint8)
            cv2.putText(
                strip,
                str(labels[i]),
                (2, label_height - 4),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.4,
                (0, 0, 0),
                1,
                cv2.LINE_AA,
            )
            bottom = top + cell_h
            sheet[bottom - label_height : bottom, left : left + cell_w] = strip
    return sheet


def _as_rgb(image: np.ndarray, index: int) -> np.ndarray:
    img = np.asarray(image)
    if img.dtype == bool:
        img = np.where(img, 0, 255).astype(np.uint8)
    if img.dtype != np.uint8:
        raise RenderError(f"image {index} must be uint8 or bool, got dtype {img.dtype}")
    if img.ndim == 2:
        img = np.repeat(img[:, :, None], 3, axis=2)
    if img.ndim != 3 or img.shape[2] != 3 or min(img.shape[:2]) < 1:
        raise RenderError(f"image {index} must be (H, W) or (H, W, 3), got {img.shape}")
    return img
