"""Where the shipped configuration lives, in a source checkout and when installed."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import yaml

from dual_grasp.errors import ConfigError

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


def read_yaml(file: str | os.PathLike[str], what: str) -> Any:
    """The parsed YAML file ``file`` (a ``what`` file: "scene", "path", ...); a ConfigError names the file and, for
    a syntax error, its line and column."""
    try:
        with open(file, encoding="utf-8") as fh:
            return yaml.safe_load(fh)
    except OSError as exc:
        raise ConfigError(os.fspath(file), f"cannot read {what} file ({exc.strerror}); give an existing YAML file") \
            from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(os.fspath(file), f"not valid YAML ({where}{problem})") from None


def _ament_prefixes() -> list[str]:
    return [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
