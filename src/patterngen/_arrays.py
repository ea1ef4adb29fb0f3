"""Validation of user matrices at the library boundary (validate once, then trust)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .errors import DimensionError, NonFiniteError

__all__ = ["as_matrix", "frozen", "relative_residual"]


def as_matrix(
    value: object,
    name: str,
    shape: Sequence[int | None] | None = None,
    *,
    hint: str = "",
) -> np.ndarray:
    """Return ``value`` as a read-only, finite, 2-D float64 array.

    Parameters
    ----------
    value : array_like
        The user's matrix (nested lists, ndarray, ...).
    name : str
        The matrix's name in the paper, used in every message (``"B1"``).
    shape : sequence of (int or None), optional
        Expected ``(rows, cols)``; ``None`` leaves a dimension free.
    hint : str, optional
        Appended to a shape error, e.g. ``"rows of B1 = n = rows of A"``.

    Raises
    ------
    DimensionError
        If the array is not 2-D or has the wrong shape.
    NonFiniteError
        If it holds NaN or Inf.

    Examples
    --------
    >>> as_matrix([[1, 2]], "C2", (1, 2)).dtype
    dtype('float64')
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise DimensionError(
            f"matrix {name} could not be read as a real 2-D array of numbers: {e}"
        ) from e
    if arr.ndim != 2:
        raise DimensionError(
            f"matrix {name} should be 2-D, got an array with {arr.ndim} dimension(s) and "
            f"shape {arr.shape}; pass a nested list such as [[1.0], [2.0]] for a column"
        )
    if shape is not None:
        for axis, (want, got) in enumerate(zip(shape, arr.shape, strict=True)):
            if want is not None and want != got:
                what = "rows" if axis == 0 else "columns"
                expected = tuple("?" if s is None else s for s in shape)
                raise DimensionError(
                    f"matrix {name} has {got} {what}, expected {want} "
                    f"(expected shape {expected}, got {arr.shape})" + (f"; {hint}" if hint else "")
                )
    if not np.all(np.isfinite(arr)):
        i, j = (int(k) for k in np.argwhere(~np.isfinite(arr))[0])
        raise NonFiniteError(f"matrix {name} has a non-finite entry {name}[{i}, {j}] = {arr[i, j]}")
    return frozen(arr)


def frozen(arr: np.ndarray) -> np.ndarray:
    """Return ``arr`` (a fresh copy) marked read-only, for storage in frozen dataclasses."""
    out = np.array(arr, copy=True)
    out.setflags(write=False)
    return out


def relative_residual(residual: np.ndarray, coefficients, unknowns, rhs=None) -> float:
    """Normwise backward error of a linear matrix equation ``L(unknowns) = rhs``.

    ``‖residual‖_F / ((Σ ‖coefficient‖_F) · ‖unknowns‖_F + ‖rhs‖_F)``: the residual over
    the size of the rounding errors made in evaluating it. Unlike a ratio to the norms of
    the products, it stays meaningful when those products are all small (Λ = 0, A = 0).

    Examples
    --------
    >>> A, B, X, U = np.zeros((1, 1)), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1))
    >>> relative_residual(np.array([1e-16]), (A, B), (X, U))  # residual of A X + B U = 0
    1e-16
    """
    coef = sum(float(np.linalg.norm(c)) for c in coefficients)
    unk = float(np.sqrt(sum(float(np.linalg.norm(u)) ** 2 for u in unknowns)))
    scale = coef * unk + (0.0 if rhs is None else float(np.linalg.norm(rhs)))
    norm = float(np.linalg.norm(residual))
    return norm / scale if scale > 0.0 else norm
