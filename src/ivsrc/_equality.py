"""Value equality for frozen dataclasses whose fields hold arrays.

A dataclass's generated ``__eq__`` compares field tuples, which is ambiguous
for numpy arrays; the parts that hold arrays (references, a torque limit) are
declared ``eq=False`` and take their equality from :class:`FieldEquality`
instead, so a scenario read back from its file equals the one written.
"""

from __future__ import annotations

from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

__all__ = ["FieldEquality"]


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return bool(np.shape(a) == np.shape(b) and np.array_equal(a, b))
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


class FieldEquality:
    """Equal when of the same type with equal init fields (arrays compared by value)."""

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self) or not is_dataclass(self):
            return NotImplemented if not is_dataclass(self) else False
        return all(_same(getattr(self, f.name), getattr(other, f.name))
                   for f in fields(self) if f.init)

    def __hash__(self) -> int:
        # Equal values share a type; the fields may hold unhashable arrays.
        return hash(type(self))
