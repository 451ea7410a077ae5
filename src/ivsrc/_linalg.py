"""Small dense linear algebra on NumPy alone (private).

SciPy's ``linalg`` takes about a third of a second to import; a run needs only
the generalized symmetric eigenvalues below, which a Cholesky factor gives.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def generalized_eigvalsh(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Eigenvalues ``lambda`` of ``a x = lambda b x``, ascending.

    ``a`` symmetric, ``b`` symmetric positive definite (an inertia matrix), as
    ``scipy.linalg.eigh(a, b, eigvals_only=True)``: with ``b = L L^T``, the
    eigenvalues of the symmetric ``L^-1 a L^-T``.

    Raises:
        numpy.linalg.LinAlgError: ``b`` is not positive definite.
    """
    lower = np.linalg.cholesky(b)
    half = np.linalg.solve(lower, a)
    whole = np.linalg.solve(lower, half.T)
    return np.asarray(np.linalg.eigvalsh(0.5 * (whole + whole.T)), dtype=float)
