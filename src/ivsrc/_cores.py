"""How many cores this process may use (the default worker and thread count)."""

from __future__ import annotations

import os

__all__ = ["default_workers"]


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1
