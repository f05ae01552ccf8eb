"""Sketch2Cloth: sketch-based 3D garment generation with unsigned distance fields.

The Python API in three names, imported on first use (torch loads with them)::

    from sketch2cloth import Pipeline, azimuth_camera
    pipe = Pipeline.load()                        # the shipped model
    tee = pipe.generate("tshirt.png")             # a Garment3D
    tee.export("tshirt.glb")
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
__all__ = ["Camera", "Pipeline", "__version__", "azimuth_camera"]

if TYPE_CHECKING:
    from sketch2cloth.pipeline import Pipeline
    from sketch2cloth.render.camera import Camera, azimuth_camera

_LAZY = {"Pipeline": "sketch2cloth.pipeline", "Camera": "sketch2cloth.render.camera",
         "azimuth_camera": "sketch2cloth.render.camera"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'sketch2cloth' has no attribute {name!r}")
