"""Generalized symmetric eigenvalues (ivsrc._linalg) against SciPy's ``eigh``."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from ivsrc._linalg import generalized_eigvalsh


@settings(max_examples=80, deadline=None)
@given(n=st.integers(1, 8), seed=st.integers(0, 2**32 - 1))
def test_eigenvalues_are_scipys(n: int, seed: int) -> None:
    """For symmetric ``a`` and positive definite ``b``: SciPy's eigenvalues, to rounding."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal((n, n))
    a = x + x.T
    y = rng.standard_normal((n, n))
    b = y @ y.T + n * np.eye(n)
    expected = scipy.linalg.eigh(a, b, eigvals_only=True)
    got = generalized_eigvalsh(a, b)
    scale = float(np.max(np.abs(expected)))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * max(scale, 1.0))


def test_eigenvalues_ascend() -> None:
    """The eigenvalues come smallest first, as SciPy's do."""
    got = generalized_eigvalsh(np.diag([3.0, -1.0, 2.0]), np.diag([1.0, 1.0, 2.0]))
    np.testing.assert_allclose(got, [-1.0, 1.0, 3.0], rtol=1e-15)


def test_indefinite_b_is_refused() -> None:
    """A ``b`` that is not positive definite is an error, not a wrong answer."""
    with pytest.raises(np.linalg.LinAlgError):
        generalized_eigvalsh(np.eye(2), np.diag([1.0, -1.0]))
