"""Sketch2Cloth: sketch-based 3D garment generation with unsigned distance fields."""

__version__ = "0.1.0"
