"""ROS 2 message definitions as rosbag2 embeds them in MCAP (schema encoding ``ros2msg``).

The full text of a type is its ``.msg`` file followed by the files of every type it depends on,
each introduced by a separator line of 80 ``=`` and ``MSG: pkg/Type``, depth first, each dependency
once — the layout of rosbag2's ``LocalMessageDefinitionSource``, which rosbags, Foxglove and
``ros2 bag`` parse. The ``.msg`` files come from the installed interface packages
(``<prefix>/share/<pkg>/msg/<Type>.msg`` under the Python prefix and ``AMENT_PREFIX_PATH``): no ROS
import is needed.
"""

from __future__ import annotations

import os
import re
import sys
from functools import cache
from pathlib import Path

from dual_grasp.errors import ConfigError

SEPARATOR = "=" * 80
BUILTIN_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
})  # fmt: skip
_FIELD = re.compile(r"^\s*([A-Za-z][\w/]*)(?:<=\d+)?(?:\[[^\]]*\])?\s+(\w+)(.*)$")


def split_type(type_name: str) -> tuple[str, str]:
    """``"pkg/msg/Type"`` or ``"pkg/Type"`` → ``("pkg", "Type")``; raises ConfigError otherwise."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ConfigError("type", f"{type_name!r} is not a message type name like 'std_msgs/msg/Header'")


def _prefixes() -> list[Path]:
    env = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [Path(sys.prefix), *env]


@cache
def msg_file_text(pkg: str, name: str) -> str:
    """Content of the installed ``share/<pkg>/msg/<name>.msg``; raises ConfigError when absent."""
    for prefix in _prefixes():
        f = prefix / "share" / pkg / "msg" / f"{name}.msg"
        if f.is_file():
            return f.read_text(encoding="utf-8")
    raise ConfigError("type", f"no definition of {pkg}/msg/{name} installed (looked in share/{pkg}/msg of "
                              f"{', '.join(map(str, _prefixes()))}); install its interface package")


def fields(text: str) -> list[tuple[str, str]]:
    """(type, name) of the fields of a ``.msg`` text, constants excluded; types as written."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        m = _FIELD.match(line)
        if not m or m.group(3).lstrip().startswith("="):
            continue
        out.append((m.group(1), m.group(2)))
    return out


def _resolve(field_type: str, pkg: str) -> str | None:
    """Full ``pkg/Type`` of a non-builtin field type, None for builtins."""
    if field_type in BUILTIN_TYPES:
        return None
    if field_type == "Header":
        return "std_msgs/Header"
    return field_type if "/" in field_type else f"{pkg}/{field_type}"


def dependencies(pkg: str, name: str) -> list[str]:
    """Direct non-builtin dependencies ``pkg/Type`` of one message, sorted, each once."""
    deps = {_resolve(t, pkg) for t, _ in fields(msg_file_text(pkg, name))}
    return sorted(d for d in deps if d)


@cache
def message_definition(type_name: str) -> str:
    """Full ``ros2msg`` text of a type (its .msg plus all dependencies), as rosbag2 writes it."""
    pkg, name = split_type(type_name)
    seen: set[str] = set()

    def text_of(p: str, n: str) -> str:
        out = msg_file_text(p, n)
        for dep in dependencies(p, n):
            if dep in seen:
                continue
            seen.add(dep)
            dp, dn = dep.split("/")
            out += f"\n{SEPARATOR}\nMSG: {dep}\n" + text_of(dp, dn)
        return out

    return text_of(pkg, name)


def starts_with_header(type_name: str) -> bool:
    """True when the first field of the type is a ``std_msgs/Header`` (its stamp opens the CDR body)."""
    pkg, name = split_type(type_name)
    f = fields(msg_file_text(pkg, name))
    return bool(f) and _resolve(f[0][0], pkg) == "std_msgs/Header"
