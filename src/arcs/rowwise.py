"""Linear algebra over a batch whose every row has the bits of its own one-vector call.

A batched product ``X @ W`` (``X`` of shape ``(n, d)``) is a matrix-matrix product, and
BLAS sums it in another order than the vector-matrix product ``x @ W`` of each row alone:
most rows then differ in their last bits (measured on the policies' layer shapes).
Written as a stack of ``n`` one-row matrices, ``X[:, None, :] @ W``, numpy's matmul runs
the same vector-matrix kernel once per row, in C: the rows of a vector env's envs get
exactly what their one-env calls gave, without one Python call per env.  Training runs
stay bit-identical to those made one env at a time, so documented results reproduce.
"""

from __future__ import annotations

import numpy as np


def matmul_rows(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``x @ w`` for a batch ``x`` of shape ``(n, d)``: row ``i`` is bit for bit ``x[i] @ w``."""
    return np.matmul(x[:, None, :], w)[:, 0, :]
