"""A human body proxy with real proportions, in centimetres (y up from the floor, x to the left
side, z to the front).

Only what patterns need: heights of the landmarks, half-widths and half-depths of the torso at
those heights, and the limbs as tapered cylinders. The numbers are those of an average adult
(about 170 cm tall); :func:`sample_body` varies height and girth by a few percent.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class Body:
    """Landmarks of the body proxy (cm)."""

    neck_y: float = 151.0  # base of the neck at its side
    shoulder_y: float = 146.0  # shoulder tip (acromion)
    armpit_y: float = 129.0
    waist_y: float = 106.0
    hip_y: float = 92.0
    crotch_y: float = 80.0
    knee_y: float = 50.0
    ankle_y: float = 8.0
    neck_half_width: float = 6.5
    shoulder_half_width: float = 20.0
    chest_half_width: float = 16.5
    waist_half_width: float = 14.0
    hip_half_width: float = 18.0
    chest_half_depth: float = 11.5
    waist_half_depth: float = 10.0
    hip_half_depth: float = 11.5
    arm_length: float = 58.0  # shoulder tip to wrist
    upper_arm_radius: float = 5.2
    wrist_radius: float = 3.0
    thigh_radius: float = 8.5
    knee_radius: float = 5.6
    ankle_radius: float = 4.2

    def torso_half_depth(self, y: np.ndarray) -> np.ndarray:
        """Half-depth (cm, front to middle) of the torso at heights ``y``; 0 where the torso
        is not (below the crotch, above the neck).

        Through the landmarks: a thigh's radius at the crotch (where the legs part), the
        hip's depth at the hip, the waist's, the chest's from the armpit to 8 cm above it,
        then narrowing over the shoulders to the neck's (a round neck: its half-width)."""
        heights = [self.crotch_y, self.hip_y, self.waist_y, self.armpit_y, self.armpit_y + 8.0,
                   self.shoulder_y, self.neck_y]
        depths = [self.thigh_radius, self.hip_half_depth, self.waist_half_depth,
                  self.chest_half_depth, self.chest_half_depth, 0.7 * self.chest_half_depth,
                  self.neck_half_width]
        return self._on_torso(y, heights, depths)

    def torso_half_width(self, y: np.ndarray) -> np.ndarray:
        """Half-width (cm) of the torso at heights ``y``, through the same landmarks as
        ``torso_half_depth`` (the hip's at the crotch); 0 where the torso is not."""
        heights = [self.crotch_y, self.hip_y, self.waist_y, self.armpit_y, self.shoulder_y,
                   self.neck_y]
        widths = [self.hip_half_width, self.hip_half_width, self.waist_half_width,
                  self.chest_half_width, self.shoulder_half_width, self.neck_half_width]
        return self._on_torso(y, heights, widths)

    def _on_torso(self, y: np.ndarray, heights: list[float], values: list[float]
                  ) -> np.ndarray:
        """``values`` at the landmark ``heights``, interpolated at ``y``; 0 off the torso
        (below the crotch, above the neck)."""
        y = np.asarray(y, dtype=np.float64)
        inside = (y >= self.crotch_y) & (y <= self.neck_y)
        return np.where(inside, np.interp(y, heights, values), 0.0)

    def to_json(self) -> dict[str, float]:
        return {f.name: round(float(getattr(self, f.name)), 4) for f in fields(self)}


def sample_body(rng: np.random.Generator) -> Body:
    """An average body scaled by about +-4% in height and +-8% in girth."""
    base = Body()
    height = rng.uniform(0.96, 1.04)
    girth = rng.uniform(0.92, 1.10)
    values = {}
    for f in fields(base):
        v = getattr(base, f.name)
        if f.name.endswith("_y") or f.name == "arm_length":
            values[f.name] = v * height
        else:
            values[f.name] = v * girth
    return Body(**values)
