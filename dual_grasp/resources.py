"""Where the shipped configuration lives, in a source checkout and when installed."""

from __future__ import annotations

import sys
from pathlib import Path

_PKG = "dual_grasp"


def config_dir() -> Path:
    """Directory holding ``scene.yaml``, ``admittance.yaml`` and ``paths/``.

    Looks in the source checkout first (editable installs, tests), then in the install
    prefix (``share/dual_grasp/config``, both pip and colcon put it there).
    """
    candidates = [Path(__file__).resolve().parents[1] / "config", Path(sys.prefix) / "share" / _PKG / "config"]
    for prefix in _ament_prefixes():
        candidates.append(Path(prefix) / "share" / _PKG / "config")
    for c in candidates:
        if (c / "scene.yaml").is_file():
            return c
    raise FileNotFoundError(f"no {_PKG} config directory found (looked in: {', '.join(map(str, candidates))})")


def config_path(*parts: str) -> Path:
    """Path of a shipped config file, e.g. ``config_path("paths", "6d1.yaml")``."""
    return config_dir().joinpath(*parts)


def _ament_prefixes() -> list[str]:
    import os

    return [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
