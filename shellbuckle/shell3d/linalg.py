"""Sparse symmetric factorizations for the shell Hessians (CHOLMOD through cvxopt).

``cholesky(A)`` returns a factor or None when A is not positive definite: a successful
supernodal Cholesky factorization *is* the second-order check of a minimum.
``inertia_near_zero`` counts the negative eigenvalues of a symmetric matrix with at most a
few of them (saddles): Cholesky of A - sigma I proves that every eigenvalue exceeds sigma,
and shift-invert Lanczos at sigma then finds the smallest ones.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla


def _to_cvxopt(A: sps.spmatrix):
    from cvxopt import spmatrix

    L = sps.tril(A, format="coo")
    return spmatrix(L.data, L.row.astype(np.int64), L.col.astype(np.int64), L.shape)


class Factor:
    """Cholesky factor of a sparse symmetric positive-definite matrix."""

    def __init__(self, F, n):
        self._F, self.n = F, n

    def solve(self, b: np.ndarray) -> np.ndarray:
        from cvxopt import cholmod, matrix

        B = matrix(np.ascontiguousarray(b, float).reshape(self.n, -1))
        cholmod.solve(self._F, B)
        out = np.array(B)
        return out.ravel() if np.ndim(b) == 1 else out


def cholesky(A: sps.spmatrix) -> Factor | None:
    """Supernodal Cholesky of the symmetric matrix A (lower triangle used), None if not PD."""
    from cvxopt import cholmod

    cholmod.options["supernodal"] = 2
    M = _to_cvxopt(A)
    F = cholmod.symbolic(M)
    try:
        cholmod.numeric(M, F)
    except ArithmeticError:
        return None
    return Factor(F, A.shape[0])


def lowest_eigenpairs(A: sps.spmatrix, k: int = 2, scale: float | None = None, sigma: float | None = None):
    """The k smallest eigenvalues (ascending) and eigenvectors of symmetric sparse A.

    A shift sigma below the spectrum is found by Cholesky of A - sigma I (which proves that no
    eigenvalue lies below sigma); shift-invert Lanczos at sigma then returns the k eigenvalues
    nearest to it, i.e. the k smallest."""
    n = A.shape[0]
    scale = scale or float(abs(A.diagonal()).max())
    sigma = -1e-9 * scale
    I = sps.identity(n, format="csr")
    for _ in range(60):
        F = cholesky(A - sigma * I)
        if F is not None:
            break
        sigma *= 4.0
    else:
        raise RuntimeError(f"no Cholesky-able shift found down to sigma = {sigma:.3e}")
    op = spla.LinearOperator((n, n), matvec=F.solve, dtype=float)
    vals, vecs = spla.eigsh(A, k=k, sigma=sigma, which="LM", OPinv=op, tol=1e-10)
    order = np.argsort(vals)
    lowest_eigenpairs.factor = F  # the Cholesky factor of A - sigma I, reused as a preconditioner
    return vals[order], vecs[:, order], sigma
