"""Sparse symmetric factorizations for the shell Hessians (CHOLMOD through cvxopt).

``cholesky(A)`` returns a factor or None when A is not positive definite: a successful
supernodal Cholesky factorization *is* the second-order check of a minimum.
``inertia_near_zero`` counts the negative eigenvalues of a symmetric matrix with at most a
few of them (saddles): Cholesky of A - sigma I proves that every eigenvalue exceeds sigma,
and shift-invert Lanczos at sigma then finds the smallest ones.
``PardisoLDL`` factorizes a symmetric *indefinite* matrix of a fixed pattern (MKL PARDISO, LDL^T with
Bunch-Kaufman pivoting; the optional dependency ``pypardiso``) and reports its inertia: the Delta R^2
constraint's Lagrangian Hessian K = H + lambda D is indefinite on the rising branch (docs/notes/shapes/).
"""

from __future__ import annotations

import functools
import os

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla


def _to_cvxopt(A: sps.spmatrix):
    from cvxopt import spmatrix

    L = sps.tril(A, format="coo")
    return spmatrix(L.data, L.row.astype(np.int64), L.col.astype(np.int64), L.shape)


class Factor:
    """Cholesky factor of a sparse symmetric positive-definite matrix.

    A factor made by ReducedHessian.cholesky shares the symbolic analysis with every later
    factorization of the same ReducedHessian; it is valid until the next one, and solving with a
    stale factor raises RuntimeError (never a silently wrong solve)."""

    def __init__(self, F, n, owner=None):
        self._F, self.n = F, n
        self._owner = owner
        self._version = owner.version if owner is not None else 0

    def solve(self, b: np.ndarray) -> np.ndarray:
        from cvxopt import cholmod, matrix

        if self._owner is not None and self._owner.version != self._version:
            raise RuntimeError("stale Cholesky factor: its ReducedHessian has been refactorized since")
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


def nested_dissection(A: sps.spmatrix, coords: np.ndarray, leaf: int = 64) -> np.ndarray:
    """Fill-reducing ordering of the symmetric pattern A by geometric nested dissection.

    The unknowns (rows of ``coords``, their positions) are split at the median of the widest
    coordinate; the rows of the first half coupled to the second form the separator, ordered last;
    both halves recursively.  On the closed shell this beats CHOLMOD's AMD (docs/notes/shapes/ "Speed")."""
    G = (A != 0).tocsr()
    G = (G + G.T).tocsr()
    out: list = []
    # iterative post-order: each separator is emitted after both of its halves
    todo: list = [("split", np.arange(A.shape[0]))]
    while todo:
        kind, idx = todo.pop()
        if kind == "emit":
            out.extend(idx.tolist())
            continue
        if idx.size < leaf:
            out.extend(idx.tolist())
            continue
        P = coords[idx]
        ax = int(np.argmax(P.max(axis=0) - P.min(axis=0)))
        med = np.median(P[:, ax])
        a, b = idx[P[:, ax] <= med], idx[P[:, ax] > med]
        if a.size == 0 or b.size == 0:
            out.extend(idx.tolist())
            continue
        sep_mask = np.asarray(G[a][:, b].sum(axis=1)).ravel() > 0
        sep, a = a[sep_mask], a[~sep_mask]
        todo.append(("emit", sep))
        todo.append(("split", b))
        todo.append(("split", a))
    perm = np.array(out, np.int64)
    if np.unique(perm).size != A.shape[0]:
        raise AssertionError("nested dissection lost or repeated an unknown")
    return perm


class ReducedHessian:
    """The Hessian restricted to the dofs ``free`` in a fixed pattern, factorized by CHOLMOD with one
    symbolic analysis (nested-dissection ordering) for every later numeric factorization.

    Built once per (mesh, free set) from the mesh's HessianPattern: the positions of the free x free
    entries in the full CSR values (so the reduced CSR needs no slicing) and of the lower-triangle
    entries in cvxopt's column-major order (so a factorization needs no triplet sort).
    ``bind(se)`` gives the object that evaluates at a state of one ShellEnergy."""

    def __init__(self, pattern, free: np.ndarray, mesh):
        from cvxopt import cholmod, matrix, spmatrix

        n = pattern.n
        self.free = np.asarray(free, np.int64)
        m = self.free.size
        self.m = m
        where = np.full(n, -1, np.int64)
        where[self.free] = np.arange(m)
        rows_full = np.repeat(np.arange(n), np.diff(pattern.indptr))
        ri, ci = where[rows_full], where[pattern.indices]
        keep = (ri >= 0) & (ci >= 0)
        self.sel = np.flatnonzero(keep)  # full-data positions of the reduced CSR values (CSR order kept)
        self.indices = ci[keep].astype(np.int32)
        self.indptr = np.concatenate([[0], np.cumsum(np.bincount(ri[keep], minlength=m))]).astype(np.int32)
        rr, cc = ri[keep], ci[keep]
        low = np.flatnonzero(rr >= cc)
        order = np.lexsort((rr[low], cc[low]))  # column-major, rows ascending: cvxopt's CCS order
        self.lsel = low[order]  # reduced-data positions of the lower-triangle values, cvxopt order
        I, J = rr[self.lsel], cc[self.lsel]
        self.diag = np.flatnonzero(I == J)
        if self.diag.size != m:
            raise AssertionError("reduced Hessian pattern lacks a diagonal entry")
        self._M = spmatrix(np.ones(I.size), I, J, (m, m))
        if not (np.array_equal(np.array(self._M.I).ravel(), I) and np.array_equal(np.array(self._M.J).ravel(), J)):
            raise AssertionError("cvxopt reordered the reduced pattern")
        Ared = sps.csr_matrix((np.ones(self.sel.size), self.indices, self.indptr), shape=(m, m))
        coords = np.repeat(mesh.vertices, 3, axis=0)[self.free]
        self.perm = nested_dissection(Ared, coords)
        cholmod.options["supernodal"] = 2
        self._F = cholmod.symbolic(self._M, p=matrix(self.perm.astype(int).tolist(), tc="i"))
        self.version = 0
        self._matrix = matrix
        # the lower triangle in cvxopt's column-major order is the upper triangle in CSR order (the matrix is
        # symmetric): the pattern PARDISO takes, and the local (row, column) of every value in it
        self.lower_rows, self.lower_cols = I, J
        self.upper_indptr = np.concatenate([[0], np.cumsum(np.bincount(J, minlength=m))]).astype(np.int32)
        self.upper_indices = I.astype(np.int32)
        self._ldl = None

    def ldl(self) -> PardisoLDL:
        """The PARDISO LDL^T of this pattern (one symbolic analysis, made on first use)."""
        if self._ldl is None:
            self._ldl = PardisoLDL(self.upper_indptr, self.upper_indices, self.m)
        return self._ldl

    def bind(self, se):
        return BoundReducedHessian(self, se)


class BoundReducedHessian:
    """A ReducedHessian evaluated for one ShellEnergy: ``at(x)`` assembles, then ``matrix()``,
    ``diagonal()`` and ``cholesky(shift)`` (Factor of H + shift I, or None if not positive definite)."""

    def __init__(self, rh: ReducedHessian, se):
        self.rh, self.se = rh, se
        self.data = None

    def at(self, x: np.ndarray):
        self.data = self.se.hessian_data(x)[self.rh.sel]
        return self

    def matrix(self) -> sps.csr_matrix:
        rh = self.rh
        return sps.csr_matrix((self.data, rh.indices, rh.indptr), shape=(rh.m, rh.m))

    def diagonal(self) -> np.ndarray:
        return self.data[self.rh.lsel[self.rh.diag]]

    def cholesky(self, shift: float = 0.0) -> Factor | None:
        from cvxopt import cholmod

        rh = self.rh
        v = self.data[rh.lsel]
        if shift:
            v = v.copy()
            v[rh.diag] += shift
        rh._M.V = rh._matrix(v)
        rh.version += 1
        cholmod.options["supernodal"] = 2
        try:
            cholmod.numeric(rh._M, rh._F)
        except ArithmeticError:
            return None
        return Factor(rh._F, rh.m, rh)

    def ldl(self, shift: float = 0.0) -> LDLFactor:
        """PARDISO's LDL^T of H + shift I (H may be indefinite; the factor carries its inertia)."""
        rh = self.rh
        v = self.data[rh.lsel]
        if shift:
            v = v.copy()
            v[rh.diag] += shift
        return rh.ldl().factor(v)


@functools.cache
def pardiso_available() -> bool:
    """Whether MKL PARDISO (the ``pypardiso`` package and its MKL runtime) can be loaded.  pypardiso
    searches the whole prefix for libmkl_rt on every solver it makes (0.5 s); the path found the first
    time is handed to the later ones through pypardiso's own variable PYPARDISO_MKL_RT."""
    try:
        from pypardiso import PyPardisoSolver

        s = PyPardisoSolver()
    except (ImportError, OSError):
        return False
    os.environ.setdefault("PYPARDISO_MKL_RT", s.libmkl._name)
    return True


class LDLFactor:
    """One numeric LDL^T factorization made by PardisoLDL.factor: ``solve``, the inertia ``n_negative`` /
    ``n_positive`` (Sylvester: the signs of D), and ``n_perturbed``, the pivots PARDISO had to perturb (then
    the factor is of a nearby matrix: ``n_negative`` is reported as None and solves are refined).  Valid
    until the next factorization of the same PardisoLDL; a stale factor raises RuntimeError."""

    def __init__(self, owner, n_positive, n_negative, n_perturbed):
        self._owner, self._version = owner, owner.version
        self.n_positive, self.n_perturbed = n_positive, n_perturbed
        self.n_negative = n_negative if n_perturbed == 0 and n_positive + n_negative == owner.n else None
        self.pd = self.n_negative == 0

    def solve(self, b: np.ndarray, refine: int = 2, tol: float = 1e-14) -> np.ndarray:
        """K^-1 b, with up to ``refine`` steps of iterative refinement while the normwise backward error
        max|K x - b| / (|K|_inf |x|_inf + |b|_inf) of a column exceeds ``tol``.  Bunch-Kaufman LDL^T is
        backward stable here (~1e-16 on the shell's K, tests/test_shell3d_paths.py), so refinement is the
        exception (perturbed pivots); PARDISO's own refinement is off (it tripled the cost of a solve)."""
        o = self._owner
        if o.version != self._version:
            raise RuntimeError("stale LDL factor: its PardisoLDL has been refactorized since")
        b = np.asarray(b, float)
        x = o._solve(b)
        for _ in range(refine):
            r = b - o.matvec(x)
            if self.backward_error(b, x, r) <= tol:
                break
            x = x + o._solve(r)
        return x

    def backward_error(self, b: np.ndarray, x: np.ndarray, r: np.ndarray | None = None) -> float:
        """Largest normwise backward error over the columns of x as a solution of K x = b."""
        o = self._owner
        r = b - o.matvec(x) if r is None else r
        ax = 0 if np.ndim(b) > 1 else None
        den = o.norm_inf * np.abs(x).max(axis=ax) + np.abs(b).max(axis=ax)
        return float(np.max(np.abs(r).max(axis=ax) / np.where(den > 0, den, 1.0)))


class PardisoLDL:
    """Symmetric indefinite LDL^T (MKL PARDISO, mtype -2: Bunch-Kaufman pivoting within supernodes) of the
    matrices of one sparsity pattern: the symbolic analysis (reordering) is done once, in the constructor;
    ``factor(values)`` is the numeric phase.  The pattern is the upper triangle in CSR order (sorted
    column indices, every diagonal entry present), ``values`` its entries in that order."""

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, n: int):
        from pypardiso import PyPardisoSolver

        if not pardiso_available():
            raise ImportError("PardisoLDL needs the pypardiso package and MKL (pip install 'shellbuckle[shell3d]')")
        self.n = n
        self._s = PyPardisoSolver(mtype=-2)
        self._A = sps.csr_matrix((np.ones(len(indices)), np.asarray(indices, np.int32),
                                  np.asarray(indptr, np.int32)), shape=(n, n))
        self._diag = np.asarray(self._A.diagonal() != 0)
        if not self._diag.all():
            raise ValueError("PardisoLDL: the pattern lacks a diagonal entry")
        # explicit parameters (iparm(1) = 1; 1-based numbers as in MKL's manual): METIS nested dissection (2),
        # no iterative refinement inside PARDISO (8; LDLFactor.solve refines when the backward error asks),
        # pivot perturbation 1e-8 (10), no scaling or matching (11, 13), Bunch-Kaufman pivoting (21),
        # report the factor's nonzeros (18)
        for i, v in ((1, 1), (2, 2), (8, 0), (10, 8), (11, 0), (13, 0), (18, -1), (21, 1)):
            self._s.set_iparm(i, v)
        self._s.set_phase(11)
        self._s._call_pardiso(self._A, np.zeros((n, 1)))
        self.version = 0
        self.norm_inf = 0.0

    def factor(self, values: np.ndarray) -> LDLFactor:
        self._A.data[:] = values
        self._s.set_phase(22)
        self._s._call_pardiso(self._A, np.zeros((self.n, 1)))
        self.version += 1
        a = np.abs(self._A)  # |K|_inf of the symmetric K from its upper triangle: row sums + column sums - diagonal
        self.norm_inf = float((np.asarray(a.sum(axis=1)).ravel() + np.asarray(a.sum(axis=0)).ravel()
                               - a.diagonal()).max())
        g = self._s.get_iparm
        return LDLFactor(self, int(g(22)), int(g(23)), int(g(14)))

    def _solve(self, b: np.ndarray) -> np.ndarray:
        self._s.set_phase(33)
        B = np.asfortranarray(b.reshape(self.n, -1))
        return self._s._call_pardiso(self._A, B).reshape(b.shape)

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """K x with K the symmetric matrix of the last factorization."""
        A = self._A
        X = x.reshape(self.n, -1)
        out = A @ X + A.T @ X - A.diagonal()[:, None] * X
        return out.reshape(x.shape)

    def __del__(self):
        # at interpreter shutdown the modules (contextlib, scipy, numpy) may already be gone (None): MKL's memory
        # goes with the process then, so any failure here is ignored
        try:
            self._s.set_phase(-1)
            self._s._call_pardiso(sps.csr_matrix((0, 0)), np.zeros(0))
        except Exception:  # noqa: BLE001 - a destructor at shutdown
            pass


def arpack_start(n: int) -> np.ndarray:
    """A fixed ARPACK start vector (cos of the golden angle times the index): scipy >= 1.16 draws eigsh's start
    from the operating system's entropy when none is given, so two runs of one search differed (in the 11th digit
    of a saddle's F_B)."""
    return np.cos(2.399963229728653 * np.arange(n) + 0.5)


def lowest_eigenpairs(A: sps.spmatrix, k: int = 2, scale: float | None = None, sigma: float | None = None,
                      system: BoundReducedHessian | None = None):
    """The k smallest eigenvalues (ascending) and eigenvectors of symmetric sparse A.

    A shift sigma below the spectrum is found by Cholesky of A - sigma I (which proves that no
    eigenvalue lies below sigma); shift-invert Lanczos at sigma then returns the k eigenvalues
    nearest to it, i.e. the k smallest.  ``sigma`` (< 0) is the first shift tried (e.g. 1.5 times
    the lowest eigenvalue of the previous Newton step), else -1e-9 scale; it is lowered 4-fold until
    the Cholesky succeeds.  With ``system`` (A's BoundReducedHessian) the factorizations reuse its
    symbolic analysis."""
    n = A.shape[0]
    scale = scale or float(abs(A.diagonal()).max())
    sigma = sigma if (sigma is not None and sigma < 0) else -1e-9 * scale
    I = sps.identity(n, format="csr")
    for _ in range(60):
        F = system.cholesky(-sigma) if system is not None else cholesky(A - sigma * I)
        if F is not None:
            break
        sigma *= 4.0
    else:
        raise RuntimeError(f"no Cholesky-able shift found down to sigma = {sigma:.3e}")
    op = spla.LinearOperator((n, n), matvec=F.solve, dtype=float)
    vals, vecs = spla.eigsh(A, k=k, sigma=sigma, which="LM", OPinv=op, tol=1e-10, v0=arpack_start(n))
    order = np.argsort(vals)
    lowest_eigenpairs.factor = F  # the Cholesky factor of A - sigma I, reused as a preconditioner
    return vals[order], vecs[:, order], sigma
