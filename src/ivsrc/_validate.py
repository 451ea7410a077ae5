"""Input checks shared by the public entry points (private module)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Union

import numpy as np

from .errors import ParameterError, PartError, ShapeError

ArrayLike = Union[float, Sequence[float], np.ndarray]


def scalar(name: str, value: object, *, unit: str = "", low: float | None = None,
           low_open: bool = True, high: float | None = None) -> float:
    """Return ``value`` as a finite float inside the given bounds."""
    suffix = f" [{unit}]" if unit else ""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(name, value, f"a real number{suffix}")
    try:
        x = float(value)
    except OverflowError:  # an int past float's range (10**400): not a finite number
        raise ParameterError(name, value, f"finite{suffix}") from None
    if not math.isfinite(x):
        raise ParameterError(name, x, f"finite{suffix}")
    if low is not None and (x <= low if low_open else x < low):
        raise ParameterError(name, x, f"{'>' if low_open else '>='} {low:g}{suffix}")
    if high is not None and x > high:
        raise ParameterError(name, x, f"<= {high:g}{suffix}")
    return x


#: What numpy would turn into a number without a word: ``True`` becomes 1.0, ``"2"`` 2.0,
#: ``None`` NaN, and a complex number loses its imaginary part.
_NOT_NUMBERS = (bool, np.bool_, str, bytes, complex, type(None))


def numbers(name: str, value: object, valid: str) -> None:
    """Refuse ``value`` if any of its elements is a flag, text, complex or None.

    Looked for before numpy converts (it would take them silently); anything else is
    left to the conversion that follows, which says what is wrong with it.

    Raises:
        ParameterError: naming ``name``, with ``valid`` as what is valid.
    """
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        return
    try:
        items = np.asarray(value, dtype=object).reshape(-1)  # nested lists, kept as objects
    except (TypeError, ValueError):
        return
    if any(isinstance(x, _NOT_NUMBERS) for x in items):
        raise ParameterError(name, value, valid)


def array(name: str, value: object, unit: str) -> np.ndarray:
    """``value`` as a new float array of any shape; flags, text and None refused by name.

    Raises:
        ParameterError: naming ``name``.
    """
    valid = f"an array of real numbers [{unit}], not text, booleans or None"
    numbers(name, value, valid)
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(name, value, valid) from None


def vector(name: str, value: object, n: int, *, unit: str = "",
           broadcast: bool = False, low: float | None = None,
           low_open: bool = True, allow_inf: bool = False,
           bound: float | None = None) -> np.ndarray:
    """Return ``value`` as a new finite float array of length ``n``.

    A scalar (or length-1 sequence) is repeated ``n`` times when ``broadcast``;
    ``allow_inf`` also accepts ``+inf`` (a limit that is not there); ``bound`` is the
    largest ``|x|`` an element may have. Flags, text, complex numbers and None are
    refused, not converted.
    """
    suffix = f" [{unit}]" if unit else ""
    numbers(name, value, f"an array of {n} real numbers{suffix}, not text, booleans or None")
    try:
        arr = np.array(value, dtype=float)
    except OverflowError:  # an int past float's range (10**400)
        raise ParameterError(name, value, f"an array of {n} finite numbers{suffix}") from None
    except (TypeError, ValueError):
        raise ParameterError(name, value, f"an array of {n} real numbers{suffix}") from None
    if broadcast and arr.size == 1:
        arr = np.full(n, float(arr.reshape(-1)[0]))
    if arr.ndim != 1 or arr.shape[0] != n:
        raise ShapeError(name, (n,), arr.shape)
    finite = np.isfinite(arr) | (allow_inf & (arr == np.inf))
    if not np.all(finite):
        raise ParameterError(name, arr.tolist(),
                             f"{'finite or +inf' if allow_inf else 'finite'}{suffix}")
    if low is not None:
        bad = arr <= low if low_open else arr < low
        if np.any(bad):
            raise ParameterError(
                name, float(arr[np.argmax(bad)]), f"{'>' if low_open else '>='} {low:g}{suffix}"
            )
    if bound is not None and np.any(np.abs(arr) > bound):
        raise ParameterError(name, float(arr[np.argmax(np.abs(arr) > bound)]),
                             f"within +-{bound:g}{suffix}")
    return arr


def instance(name: str, value: object, cls: type | tuple[type, ...], expected: str) -> None:
    """Check that ``value`` is a ``cls``; otherwise raise :class:`PartError`.

    Args:
        name: The argument's name.
        value: What was given.
        cls: The class (or ABC) it must be an instance of.
        expected: What is valid, in words (e.g. ``"an ivsrc.Sensor (measure(t, q, v))"``).
    """
    if not isinstance(value, cls):
        raise PartError(name, value, expected)


def joint_state(name: str, pair: object, nq: int, nv: int, whose: str,
                call: str) -> tuple[np.ndarray, np.ndarray]:
    """A part's ``(q, v)``, checked where it first comes out: float arrays of ``nq``, ``nv``.

    ``whose`` and ``call`` name the part and its method in the message
    (``"a plant"``, ``"step"``).

    Raises:
        PartError: naming the part and what it returned.
    """
    if not isinstance(pair, tuple) or len(pair) != 2:
        raise PartError(name, pair, f"{whose} whose {call} returns (q, v)")
    for what, arr, size in (("q", pair[0], nq), ("v", pair[1], nv)):
        if not isinstance(arr, np.ndarray) or arr.shape != (size,) or arr.dtype.kind != "f":
            raise PartError(name, arr, f"{whose} whose {call} returns {what} as a float "
                            f"array of shape ({size},)")
        if not np.all(np.isfinite(arr)):
            raise PartError(name, arr, f"{whose} whose first {call} returns a finite {what}")
    return pair[0], pair[1]



def integer(name: str, value: object, *, low: int | None = None, high: int | None = None,
            unit: str = "") -> int:
    """Return ``value`` as an int inside ``[low, high]`` (a float with an integral value too).

    Refuses booleans, text, fractions (``1.5``) and non-finite numbers by name.
    """
    suffix = f" [{unit}]" if unit else ""
    span = (f" from {low} to {high}" if low is not None and high is not None else
            f" >= {low}" if low is not None else f" <= {high}" if high is not None else "")
    valid = f"an integer{span}{suffix}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(name, value, valid)
    if isinstance(value, (float, np.floating)) and not (math.isfinite(value)
                                                        and float(value).is_integer()):
        raise ParameterError(name, value, valid)
    n = int(value)
    if (low is not None and n < low) or (high is not None and n > high):
        raise ParameterError(name, n, valid)
    return n


#: Deepest nesting of lists and objects a JSON text we read may have (ours have 3 or 4).
MAX_JSON_DEPTH = 32


def json_depth_ok(text: str, limit: int = MAX_JSON_DEPTH) -> bool:
    """Whether ``text`` nests brackets at most ``limit`` deep (strings skipped).

    Checked before :func:`json.loads`, whose recursion a deeply nested line would
    exhaust (RecursionError) in the middle of reading a file.
    """
    depth, in_string, escaped = 0, False, False
    for ch in text:
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > limit:
                return False
        elif ch in "]}":
            depth -= 1
    return True
