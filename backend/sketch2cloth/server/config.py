"""The server's settings, from one place: the ``create_app`` config, then the environment.

| key                 | environment variable              | default                           |
|---------------------|-----------------------------------|-----------------------------------|
| STORE               | SKETCH2CLOTH_STORE                | $XDG_DATA_HOME/sketch2cloth/store |
|                     |                                   | (~/.local/share/sketch2cloth/...) |
| CHECKPOINT          | SKETCH2CLOTH_CHECKPOINT           | the model shipped in models/      |
| THREADS             | SKETCH2CLOTH_THREADS              | torch's default                   |
| QUEUE_LIMIT         | SKETCH2CLOTH_QUEUE_LIMIT          | 64 requests running or waiting    |
| QUEUE_TIMEOUT       | SKETCH2CLOTH_QUEUE_TIMEOUT        | 300 seconds of waiting at most    |
| DEFAULT_RESOLUTION  | SKETCH2CLOTH_DEFAULT_RESOLUTION   | 128 grid cells per axis           |
| CAPTURE_MAX_SIDE    | SKETCH2CLOTH_CAPTURE_MAX_SIDE     | 4096 pixels                       |
| WEB_ROOT            | SKETCH2CLOTH_WEB_ROOT             | frontend/dist/browser             |
| CORS_ORIGINS        | SKETCH2CLOTH_CORS_ORIGINS         | * (comma-separated list)          |

A key given to ``create_app`` wins over its environment variable.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from sketch2cloth.pipeline import MAX_RESOLUTION

REPO_ROOT = Path(__file__).resolve().parents[3]
DEFAULT_WEB_ROOT = REPO_ROOT / "frontend" / "dist" / "browser"
"""Where ``ng build --output-path dist`` in frontend/ puts the web app."""

MIN_RESOLUTION = 32
"""Smallest extraction grid Pipeline.mesh_from_latent accepts (MAX_RESOLUTION is its largest)."""

MAX_HELD_VIEWS = 4
"""Most views an edit request may ask to hold (``hold``; each is rendered every round)."""

ENV_PREFIX = "SKETCH2CLOTH_"


class SettingsError(ValueError):
    """A setting with a value the server cannot use."""


def default_store() -> Path:
    """The store folder under the user's data directory (XDG_DATA_HOME, or ~/.local/share)."""
    base = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(base) / "sketch2cloth" / "store"


@dataclass(frozen=True)
class Settings:
    """What the server needs to know; see the module docstring for keys and defaults."""

    store: Path
    checkpoint: Path | None = None
    threads: int | None = None
    queue_limit: int = 64
    queue_timeout: float = 300.0
    default_resolution: int = 128
    capture_max_side: int = 4096
    web_root: Path = DEFAULT_WEB_ROOT
    cors_origins: tuple[str, ...] = ("*",)

    def __post_init__(self) -> None:
        if self.queue_limit < 1:
            raise SettingsError(f"QUEUE_LIMIT must be at least 1, got {self.queue_limit}")
        if not self.queue_timeout > 0:
            raise SettingsError(f"QUEUE_TIMEOUT must be positive, got {self.queue_timeout}")
        if not MIN_RESOLUTION <= self.default_resolution <= MAX_RESOLUTION:
            raise SettingsError(f"DEFAULT_RESOLUTION must lie in [{MIN_RESOLUTION}, "
                                f"{MAX_RESOLUTION}], got {self.default_resolution}")
        if not 16 <= self.capture_max_side <= 4096:
            raise SettingsError(f"CAPTURE_MAX_SIDE must lie in [16, 4096], got "
                                f"{self.capture_max_side}")
        if self.threads is not None and self.threads < 1:
            raise SettingsError(f"THREADS must be at least 1, got {self.threads}")

    @classmethod
    def keys(cls) -> tuple[str, ...]:
        """The config keys, e.g. ``QUEUE_LIMIT``."""
        return tuple(f.name.upper() for f in fields(cls))

    @classmethod
    def from_mapping(cls, config: Mapping[str, Any],
                     environ: Mapping[str, str] = os.environ) -> Settings:
        """Settings from ``config`` keys, then ``SKETCH2CLOTH_*`` variables, then defaults."""
        values: dict[str, Any] = {}
        for f in fields(cls):
            key = f.name.upper()
            raw = config.get(key)
            if raw is None:
                raw = environ.get(ENV_PREFIX + key) or None
            if raw is not None:
                values[f.name] = _convert(key, f.name, raw)
        values.setdefault("store", default_store())
        return cls(**values)


def _convert(key: str, name: str, raw: Any) -> Any:
    """A config or environment value as the field's type."""
    try:
        if name in ("store", "checkpoint", "web_root"):
            return Path(raw).expanduser()
        if name in ("threads", "queue_limit", "default_resolution", "capture_max_side"):
            if isinstance(raw, bool) or (isinstance(raw, float) and not raw.is_integer()):
                raise ValueError(raw)
            return int(raw)
        if name == "queue_timeout":
            return float(raw)
        if name == "cors_origins":
            items = raw.split(",") if isinstance(raw, str) else list(raw)
            return tuple(s.strip() for s in items if s.strip())
    except (TypeError, ValueError):
        raise SettingsError(f"setting {key} has an unusable value {raw!r}") from None
    raise SettingsError(f"unknown setting {key}")
