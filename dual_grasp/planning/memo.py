"""Per-process memory of expensive planner pieces (solvers, derivative kernels, tracked joint paths)."""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import TypeVar

K = TypeVar("K", bound=Hashable)
V = TypeVar("V")


def remembered(cache: dict[K, V], key: K, build: Callable[[], V], limit: int) -> V:
    """``cache[key]``, built by ``build()`` the first time it is asked for.

    Beyond ``limit`` entries the oldest is forgotten: a planner node that serves many different paths and
    scenes would otherwise keep every solver and kernel it ever built.
    """
    if key not in cache:
        if len(cache) >= limit:
            cache.pop(next(iter(cache)))
        cache[key] = build()
    return cache[key]
