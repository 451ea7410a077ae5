r"""Switching laws: the term that pulls the sliding variable ``s`` back to 0 (a loop's part).

Each joint's acceleration command is the equivalent control plus a switching
term (:mod:`ivsrc.control.loop`):

.. math::

   v = \ddot\theta_d + K_p X_2 + K_I X_1 + \mathrm{term}(s)

The paper's term (Eq. 33, divided by :math:`J_N`) is
:math:`k_{x1} s + k_{x2} \frac{s}{\lvert s \rvert + \delta}`: linear near :math:`s = 0` with
slope :math:`k_{x1} + k_{x2}/\delta` and bounded by :math:`k_{x1} \lvert s \rvert + k_{x2}`
far from it, so the loop's gain falls when :math:`\lvert s \rvert` is much larger than
:math:`\delta`. Other laws are one subclass of :class:`SwitchingLaw`:

- :class:`PaperSwitching` (the default): the paper's continuous term;
- :class:`LinearSwitching`: ``(kx1 + kx2/delta) s``, the paper's slope everywhere;
- :class:`SaturatedSwitching`: ``kx1 s + kx2 sat(s / delta)``, the classical boundary layer.

With ``kx1 = kx2 = 0`` every law is zero and IVSRC is time-delay control on
the integral surface. The built-in laws run inside the compiled joint-loop
kernel (their :attr:`~SwitchingLaw.code`); any other law's :meth:`~SwitchingLaw.term`
runs in numpy after it, every sample.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..errors import ParameterError, PartError

__all__ = ["SwitchingLaw", "PaperSwitching", "LinearSwitching", "SaturatedSwitching",
           "SWITCHING_LAWS", "switching_law", "NO_TERM"]

#: The kernel's code for "no switching term here" (a law computed in numpy after it).
NO_TERM = -1


class SwitchingLaw(ABC):
    """The switching term of every joint's loop (an extension point of the loop).

    Attributes:
        code: The compiled kernel's number for this law, or ``None`` for a law
            whose :meth:`term` runs in numpy every sample.
        kind: Its name in a scenario file.
    """

    code: ClassVar[int | None] = None
    kind: ClassVar[str] = ""

    @abstractmethod
    def term(self, s: np.ndarray, kx1: np.ndarray, kx2: np.ndarray,
             delta: np.ndarray) -> np.ndarray:
        """The switching term [rad/s^2] of each joint at surface values ``s`` [rad/s].

        Args:
            s: Surface value per joint [rad/s].
            kx1: Linear gains [1/s].
            kx2: Switching gains [rad/s^2].
            delta: Boundary layers [rad/s].
        """

    def slope(self, kx1: np.ndarray, kx2: np.ndarray, delta: np.ndarray) -> np.ndarray:
        """The term's slope at ``s = 0`` [1/s]: what the sampled loop's stability sees."""
        return np.asarray(kx1, dtype=float) + np.asarray(kx2, dtype=float) / delta


@dataclass(frozen=True)
class PaperSwitching(SwitchingLaw):
    r"""The paper's continuous switching (Eq. 33), :math:`k_{x1} s + k_{x2} s/(|s| + \delta)`."""

    code: ClassVar[int | None] = 0
    kind: ClassVar[str] = "paper"

    def term(self, s: np.ndarray, kx1: np.ndarray, kx2: np.ndarray,
             delta: np.ndarray) -> np.ndarray:
        """``kx1 s + kx2 s / (|s| + delta)``."""
        return kx1 * s + kx2 * s / (np.abs(s) + delta)


@dataclass(frozen=True)
class LinearSwitching(SwitchingLaw):
    """A linear term of the paper's slope, ``(kx1 + kx2/delta) s``, at every ``s``."""

    code: ClassVar[int | None] = 1
    kind: ClassVar[str] = "linear"

    def term(self, s: np.ndarray, kx1: np.ndarray, kx2: np.ndarray,
             delta: np.ndarray) -> np.ndarray:
        """``(kx1 + kx2/delta) s``."""
        return (kx1 + kx2 / delta) * s


@dataclass(frozen=True)
class SaturatedSwitching(SwitchingLaw):
    """The classical boundary layer, ``kx1 s + kx2 sat(s / delta)`` (``sat`` clips to [-1, 1])."""

    code: ClassVar[int | None] = 2
    kind: ClassVar[str] = "saturated"

    def term(self, s: np.ndarray, kx1: np.ndarray, kx2: np.ndarray,
             delta: np.ndarray) -> np.ndarray:
        """``kx1 s + kx2 clip(s / delta, -1, 1)``."""
        return kx1 * s + kx2 * np.clip(s / delta, -1.0, 1.0)


#: The built-in laws by name.
SWITCHING_LAWS: dict[str, type[SwitchingLaw]] = {
    law.kind: law for law in (PaperSwitching, LinearSwitching, SaturatedSwitching)}


def switching_law(law: str | SwitchingLaw) -> SwitchingLaw:
    """``law`` itself, or the built-in law of that name.

    Raises:
        ParameterError: an unknown name.
        PartError: neither a name nor a :class:`SwitchingLaw`.
    """
    if isinstance(law, SwitchingLaw):
        return law
    if isinstance(law, str):
        if law not in SWITCHING_LAWS:
            raise ParameterError("switching", law, " or ".join(f"'{k}'" for k in SWITCHING_LAWS)
                                 + " (or an ivsrc SwitchingLaw)")
        return SWITCHING_LAWS[law]()
    raise PartError("switching", law, "a switching law's name or an ivsrc.SwitchingLaw")
