"""The variance constraint Delta R^2 of the vertex distances from the centroid: value, gradient, Hessian.

The Hessian is a sparse block diagonal D plus a dense part of rank 7, C'' = D + U S U^T (shellbuckle.shell3d
.constraints has the formulas); VarianceHessian keeps the two parts apart.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sps


def variance(x: np.ndarray) -> float:
    """Delta R^2 (units R0^2): variance of the vertex distances from the centroid."""
    X = x.reshape(-1, 3)
    R = np.linalg.norm(X - X.mean(axis=0), axis=1)
    return float(((R - R.mean()) ** 2).mean())


def variance_gradient(x: np.ndarray) -> np.ndarray:
    """d(Delta R^2)/dx (3V): (2/V)(x_i - c) - (2 Rbar/V)(n_i - nbar)."""
    X = x.reshape(-1, 3)
    V = X.shape[0]
    Y = X - X.mean(axis=0)
    R = np.linalg.norm(Y, axis=1)
    n = Y / R[:, None]
    return ((2.0 / V) * Y - (2.0 * R.mean() / V) * (n - n.mean(axis=0))).ravel()


@dataclass
class VarianceHessian:
    """C'' = D + U S U^T (see the module docstring)."""

    D: sps.csr_matrix
    U: np.ndarray
    S: np.ndarray
    blocks: np.ndarray = field(repr=False, default=None)  # V x 3 x 3: the diagonal blocks of D

    def matvec(self, v: np.ndarray) -> np.ndarray:
        return self.D @ v + self.U @ (self.S @ (self.U.T @ v))

    def dense(self) -> np.ndarray:
        return self.D.toarray() + self.U @ self.S @ self.U.T


def variance_hessian(x: np.ndarray) -> VarianceHessian:
    X = x.reshape(-1, 3)
    V = X.shape[0]
    Y = X - X.mean(axis=0)
    R = np.linalg.norm(Y, axis=1)
    n = Y / R[:, None]
    Rb = R.mean()
    Q = (np.eye(3)[None] - n[:, :, None] * n[:, None, :]) / R[:, None, None]  # V x 3 x 3
    blocks = (2.0 / V) * np.eye(3)[None] - (2.0 * Rb / V) * Q
    rows = (3 * np.arange(V)[:, None, None] + np.arange(3)[None, :, None]).repeat(3, axis=2)
    cols = rows.transpose(0, 2, 1)
    D = sps.csr_matrix((blocks.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * V, 3 * V))
    T = np.tile(np.eye(3), (V, 1))
    B = Q.reshape(3 * V, 3)
    gR = ((n - n.mean(axis=0)) / V).ravel()
    U = np.column_stack([T, B, gR])
    S = np.zeros((7, 7))
    S[:3, :3] = -(2.0 / V**2) * np.eye(3) - (2.0 * Rb / V**3) * Q.sum(axis=0)
    S[:3, 3:6] = S[3:6, :3] = (2.0 * Rb / V**2) * np.eye(3)
    S[6, 6] = -2.0
    return VarianceHessian(D, U, S, blocks)
