"""Linear algebra of the bordered (KKT) system of the Delta R^2-constrained Newton method (shell3d.constraints).

K = H + lambda D (sparse) is factored by MKL PARDISO's LDL^T (with its inertia) or by CHOLMOD/SuperLU; the
rank-8 border [U, a] is eliminated against that factor; the inertia of the Lagrangian Hessian on the tangent
space follows by Haynsworth's additivity (formulas in the docstring of shellbuckle.shell3d.constraints).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from .energy import ShellEnergy
from .linalg import cholesky, lowest_eigenpairs, pardiso_available
from .variance import VarianceHessian


class _SparseSolve:
    """Factor of a sparse symmetric matrix: CHOLMOD if positive definite, else SuperLU (no inertia)."""

    def __init__(self, K: sps.spmatrix):
        self.chol = cholesky(K)
        self.pd = self.chol is not None
        self.n_negative = 0 if self.pd else None
        self.lu = None if self.pd else spla.splu(sps.csc_matrix(K), permc_spec="MMD_AT_PLUS_A")

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.chol.solve(b) if self.pd else self.lu.solve(np.asarray(b, float))


BACKENDS = ("auto", "pardiso", "superlu")


def resolve_backend(backend: str) -> str:
    """"auto" -> "pardiso" if MKL PARDISO loads, else "superlu"; an unknown name is an error."""
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: expected one of {', '.join(BACKENDS)}")
    if backend == "auto":
        return "pardiso" if pardiso_available() else "superlu"
    if backend == "pardiso" and not pardiso_available():
        raise ImportError("backend = 'pardiso' needs the pypardiso package (pip install 'shellbuckle[shell3d]')")
    return backend


class _KSystem:
    """K = H + lambda D (+ mu I) over the free dofs at one state, and its factorizations.

    "pardiso": H's values in the reduced Hessian's fixed pattern (``se.reduced(free)``), D's 3 x 3 blocks
    added into their slots, factorized by PARDISO's LDL^T on that pattern (analysis once per mesh and free
    set; the factor carries K's inertia).  "superlu": the earlier path, H sliced from the full matrix,
    CHOLMOD or SuperLU with a fresh analysis per factorization."""

    def __init__(self, se: ShellEnergy, free: np.ndarray, backend: str):
        self.se, self.free, self.backend = se, free, backend
        if backend == "pardiso":
            self.S = se.reduced(free)
            rh = self.S.rh
            gi, gj = rh.free[rh.lower_rows], rh.free[rh.lower_cols]
            self.dpos = np.flatnonzero(gi // 3 == gj // 3)  # D's entries: dofs of one vertex
            self.dv, self.da, self.db = gi[self.dpos] // 3, gi[self.dpos] % 3, gj[self.dpos] % 3
            self.ddiag = rh.diag

    def at(self, x: np.ndarray, lam: float, Ch: VarianceHessian):
        free = self.free
        if self.backend == "pardiso":
            v = self.S.at(x).data[self.S.rh.lsel]
            v[self.dpos] += lam * Ch.blocks[self.dv, self.da, self.db]
            self.values = v
            self.scale = float(np.abs(v[self.ddiag]).mean())
        else:
            self.K0 = self.se.hessian(x)[free][:, free] + lam * Ch.D[free][:, free]
            self.scale = float(abs(self.K0.diagonal()).mean())
        return self

    def factor(self, mu: float = 0.0):
        if self.backend == "pardiso":
            v = self.values
            if mu > 0:
                v = v.copy()
                v[self.ddiag] += mu
            return self.S.rh.ldl().factor(v)
        return _SparseSolve(self.matrix(mu))

    def matrix(self, mu: float = 0.0) -> sps.csr_matrix:
        if self.backend == "pardiso":
            rh = self.S.rh
            L = sps.csr_matrix((self.values, (rh.lower_rows, rh.lower_cols)), shape=(rh.m, rh.m))
            K = (L + L.T - sps.diags(L.diagonal())).tocsr()
        else:
            K = self.K0
        return K + mu * sps.identity(K.shape[0], format="csr") if mu > 0 else K


def _kkt_solve(F: _SparseSolve, U: np.ndarray, M: np.ndarray, a: np.ndarray, r1: np.ndarray, r2: float):
    """Solve [[K + U M U^T, a], [a^T, 0]] [d; y] = [r1; r2] given a factor F of K."""
    Z = F.solve(np.column_stack([U, a, r1]))  # one solve with every right-hand side
    Z, z1 = Z[:, :-1], Z[:, -1]
    k = U.shape[1]
    # unknowns w = U^T d (k) and y: d = z1 - Z_U M w - Z_a y
    A = np.zeros((k + 1, k + 1))
    A[:k, :k] = np.eye(k) + U.T @ Z[:, :k] @ M
    A[:k, k] = U.T @ Z[:, k]
    A[k, :k] = a @ Z[:, :k] @ M
    A[k, k] = a @ Z[:, k]
    rhs = np.concatenate([U.T @ z1, [a @ z1 - r2]])
    sol = np.linalg.solve(A, rhs)
    w, y = sol[:k], sol[k]
    d = z1 - Z[:, :k] @ (M @ w) - Z[:, k] * y
    return d, y


def _negative_count(K, F, k: int = 8) -> int | None:
    """n_-(K): from the factor's inertia where it has one, else by shift-invert Lanczos on K (a matrix, or a
    callable that makes it)."""
    if F.pd:
        return 0
    if getattr(F, "n_negative", None) is not None:
        return F.n_negative
    K = K() if callable(K) else K
    vals, _, _ = lowest_eigenpairs(sps.csc_matrix(K), k)
    nneg = int((vals < 0).sum())
    return nneg if nneg < k else None


def tangent_negative_count(K, F, U: np.ndarray, M: np.ndarray, a: np.ndarray):
    """Number of negative eigenvalues of K + U M U^T restricted to {d : a.d = 0} (None if not decided).
    F is a factor of K (_SparseSolve or linalg.LDLFactor); K (matrix or callable) is used only when F
    does not know K's inertia."""
    nK = _negative_count(K, F)
    if nK is None:
        return None
    lam, Qm = np.linalg.eigh(0.5 * (M + M.T))
    keep = np.abs(lam) > 1e-14 * max(np.abs(lam).max(), 1e-300)
    Up = U @ Qm[:, keep]
    Lm = lam[keep]
    Bm = np.column_stack([Up, a])
    G = -Bm.T @ F.solve(Bm)
    G[: Lm.size, : Lm.size] -= np.diag(1.0 / Lm)
    g = np.linalg.eigvalsh(0.5 * (G + G.T))
    return nK + int((g < 0).sum()) - int((Lm > 0).sum()) - 1


def tangent_lowest(ks: _KSystem, U: np.ndarray, M: np.ndarray, a: np.ndarray, sigma: float, tol: float = 1e-6):
    """Lowest eigenpair (lambda, e) of the Lagrangian Hessian W = K + U M U^T on the tangent space {a.d = 0}.

    Lanczos on the tangent inverse of W - sigma I, i.e. d = the KKT solve of [[K - sigma I + U M U^T, a],
    [a^T, 0]] [d; y] = [v; 0] (its eigenvalues are 1 / (lambda_i - sigma) on the tangent space and 0 along a);
    sigma must lie below the tangent spectrum (a tangent count of 0 at K - sigma I proves it)."""
    F = ks.factor(-sigma)
    n = a.size
    op = spla.LinearOperator((n, n), dtype=float, matvec=lambda v: _kkt_solve(F, U, M, a, np.ravel(v), 0.0)[0])
    vals, vecs = spla.eigsh(op, k=1, which="LA", tol=tol, v0=np.ones(n))
    e = vecs[:, 0] - (a @ vecs[:, 0]) / (a @ a) * a
    return sigma + 1.0 / float(vals[0]), e / float(np.abs(e).max())
