"""Experiments (issue 23): the eigen solve and the complement solve of one eigenvector-following step at
gamma 1e5, 0.6, ico n (default 33), at the state after 2 plain iterations."""
import sys
import time

import numpy as np
import scipy.sparse.linalg as spla

from shellbuckle.barrier.axisym import barrier as axb
from shellbuckle.shell3d import records as rc
from shellbuckle.shell3d import saddle as sd
from shellbuckle.shell3d.linalg import arpack_start, lowest_eigenpairs

n = int(sys.argv[1]) if len(sys.argv) > 1 else 33
ax = axb(1e5, 0.3, 0.6)
se, ga, sph = rc._setup(1e5, 0.3, 0.6, "ico", n)
x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
r = sd.newton_stationary(se, x0, ga, maxit=2)
x = r.x
fixed = ga.fixed(False)
free = np.setdiff1d(np.arange(x.size), fixed)
system = se.reduced(free)
S = system.at(x)
H = S.matrix()
g = se.gradient(x)[free]
t = time.perf_counter()
vals, vecs, sig = lowest_eigenpairs(H, 2, system=S)
print("k2 cold shift", time.perf_counter() - t, vals, sig)
t = time.perf_counter()
vals, vecs, sig = lowest_eigenpairs(H, 2, sigma=1.5 * vals[0], system=S)
print("k2 warm shift", time.perf_counter() - t, vals)
F = lowest_eigenpairs.factor
op = spla.LinearOperator(H.shape, matvec=F.solve, dtype=float)
for k, v0, tol in ((1, arpack_start(H.shape[0]), 1e-10), (1, vecs[:, 0] + 1e-3 * arpack_start(H.shape[0]), 1e-10),
                   (2, vecs[:, 0] + 1e-3 * arpack_start(H.shape[0]), 1e-10), (2, arpack_start(H.shape[0]), 1e-6),
                   (3, arpack_start(H.shape[0]), 1e-10)):
    cnt = [0]

    def mv(u, cnt=cnt):
        cnt[0] += 1
        return F.solve(u)

    op = spla.LinearOperator(H.shape, matvec=mv, dtype=float)
    t = time.perf_counter()
    w, V = spla.eigsh(H, k=k, sigma=sig, which="LM", OPinv=op, tol=tol, v0=v0)
    print(f"eigsh k={k} tol={tol} v0 {'warm' if v0 is not None and abs(v0 @ vecs[:,0]) > 1 else 'fixed'}:",
          time.perf_counter() - t, "s", cnt[0], "solves", np.sort(w))
t = time.perf_counter()
F = S.cholesky(-sig)
print("one cholesky", time.perf_counter() - t)
v1, lam1 = vecs[:, 0], vals[0]
alpha = abs(lam1) + abs(vals[1])
t = time.perf_counter()
d_cg = sd._complement_step(H, v1, 0.0, alpha, F, g)
print("cg", time.perf_counter() - t)
ldl = system.rh.ldl()
t = time.perf_counter()
L = ldl.factor(S.data[system.rh.lsel])
print("pardiso factor", time.perf_counter() - t, "n_neg", L.n_negative, "perturbed", L.n_perturbed)
t = time.perf_counter()
# Woodbury: A = P K P + alpha v v^T = K + U C U^T, U = [v, K v], C = [[v^T K v + alpha, -1], [-1, 0]]
b = -(g - (v1 @ g) * v1)
Kv = H @ v1
U = np.column_stack([v1, Kv])
C = np.array([[v1 @ Kv + alpha, -1.0], [-1.0, 0.0]])
Z = L.solve(np.column_stack([b, v1]))
KiU = np.column_stack([Z[:, 1], v1])
KiB = Z[:, 0]
M = np.linalg.inv(C) + U.T @ KiU
d = KiB - KiU @ np.linalg.solve(M, U.T @ KiB)
d = d - (v1 @ d) * v1
print("woodbury", time.perf_counter() - t, "rel diff to cg", np.abs(d - d_cg).max() / np.abs(d_cg).max())
A = lambda u: (lambda pu: (pu := u - (v1 @ u) * v1, H @ pu - (v1 @ (H @ pu)) * v1)[1])(u)
res = lambda dd: np.linalg.norm(A(dd) - b) / np.linalg.norm(b)
print("residual cg", res(d_cg), "woodbury", res(d))
