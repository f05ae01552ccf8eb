"""The one camera and renderer: depth/face-id rasterisation, contour sketches, shaded figures."""

from .camera import Camera, CameraError, RenderError, azimuth_camera, training_cameras
from .contours import (
    ContourMaps,
    contour_maps,
    render_contours,
    render_sketch,
    render_views,
    sketch_image,
)
from .raster import rasterize
from .shade import contact_sheet, shade

__all__ = [
    "Camera",
    "CameraError",
    "ContourMaps",
    "RenderError",
    "azimuth_camera",
    "contact_sheet",
    "contour_maps",
    "rasterize",
    "render_contours",
    "render_sketch",
    "render_views",
    "shade",
    "sketch_image",
    "training_cameras",
]
