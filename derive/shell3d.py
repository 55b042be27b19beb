"""Discrete energy of a triangulated, geometrically nonlinear spherical shell.

Model (Baumgarten & Kierfeld PRE 97, 052801, Eq. (eq:Fdim)), energies in units of
Y R0^2, lengths in units of R0, so only gamma = Y R0^2/kappa (kappa = 1/gamma), nu
and the pressure p (in units of Y/R0) appear:

* *stretching*: Hookean constant-strain triangles relative to the rest triangle, in
  the principal stretches lambda_1,2 of the triangle (G, G0 the current and rest metric
  of the two edge vectors x1 - x0, x2 - x0; lambda_i^2 the eigenvalues of G0^{-1} G);
  per rest area, with e_i = lambda_i - 1,
      w_S = (e1^2 + 2 nu e1 e2 + e2^2) / (2 (1 - nu^2)),
  exactly the form of derive/axisym.py (same finite-strain law, so the two solvers share
  one continuum model);
* *pressure work* p (V - V0) with p > 0 compressive (as derive/axisym.py), V the sum
  of the signed tetrahedron volumes x0 . (x1 x x2)/6 of the outward-oriented triangles
  (exact for a closed surface, independent of the origin);
* *bending*: Helfrich per actual area, w_B = (1/(2 gamma)) (2H - 2H0)^2 (nu_b = 1, as
  the paper), discretised by the cotangent formula (Meyer, Desbrun, Schroeder & Barr
  2003) at every vertex v:
      K_v = 1/2 sum_{edges vj} (cot a_vj + cot b_vj) (x_v - x_j)   (= 2H n A_v),
      A_v = 1/8 sum_{edges vj} (cot a_vj + cot b_vj) |x_v - x_j|^2 (Voronoi area),
      N_v = sum of the area normals of the triangles at v,
      2H_v = K_v . N_v / (|N_v| A_v),   E_v = (1/(2 gamma)) A_v (2H_v - c0_v)^2,
  with c0_v the discrete 2H_v of the rest sphere (= 2/R0 + O(h^2)), so that the rest
  mesh is exactly stress- and moment-free (as c0 in derive/axisym.py).

K_v, A_v and N_v are sums of per-triangle contributions q (15 numbers per triangle:
K and A for each of its three corners and the common area normal N).  The generated
kernels are the triangle energy (stretching + pressure) with gradient and Hessian,
the contributions q with their Jacobian dq/dx and the Hessian of a weighted sum
w . q, and the vertex energy E_v(K, N, A) with gradient and Hessian; the chain rule
that joins them (gradient J^T w, Hessian J^T H_v J + sum w d2q) is assembled in the
template (derive/templates/shell3d.py.jinja).
"""

from __future__ import annotations

import sympy as sp

from .axisym import _egh_outputs
from .codegen import GeneratedModule, KernelSpec

X = sp.symbols("x0:9", real=True)  # triangle corners (x0, y0, z0, x1, ..., z2)
a00, a01, a11 = sp.symbols("a00 a01 a11", real=True)  # inverse rest metric G0^{-1}
A0, V0 = sp.symbols("A0 V0", real=True)  # rest area, rest tetra volume
nu, p, inv_gamma, c0 = sp.symbols("nu p inv_gamma c0", real=True)
Q = sp.symbols("K0:3 N0:3 Av", real=True)  # vertex sums: K (3), N (3), A
W = sp.symbols("w0:15", real=True)  # weights of the 15 triangle contributions

Q_LAYOUT = "K_0 (3), A_0, K_1 (3), A_1, K_2 (3), A_2, N (3)"


def _corners():
    return [sp.Matrix(X[3 * i:3 * i + 3]) for i in range(3)]


def stretch_energy() -> sp.Expr:
    """Triangle (x0, x1, x2): Hookean stretching (rest area A0) + pressure work p (V - V0).

    The principal stretches lambda_i are the square roots of the eigenvalues of G0^{-1} G = 1 + 2M
    (M the Green-Lagrange strain).  Their sum and product are smooth in tr M and det M, and the
    strains e_i = lambda_i - 1 are written without cancellation (so that the energy is quadratic in
    the rounding error of M at rest):
        q = lambda_1 lambda_2 = sqrt(1 + 2 tr M + 4 det M),  s = lambda_1 + lambda_2 = sqrt(2 + 2 tr M + 2 q),
        e_1 + e_2 = (2 tr M + (4 tr M + 8 det M)/(q + 1))/(s + 2),   e_1 e_2 = 4 det M/(q + s + 1),
        e_1^2 + 2 nu e_1 e_2 + e_2^2 = (e_1 + e_2)^2 - 2 (1 - nu) e_1 e_2."""
    P0, P1, P2 = _corners()
    e1, e2 = P1 - P0, P2 - P0
    G = sp.Matrix([[e1.dot(e1), e1.dot(e2)], [e1.dot(e2), e2.dot(e2)]])
    Ginv0 = sp.Matrix([[a00, a01], [a01, a11]])
    M = (Ginv0 * G - sp.eye(2)) / 2
    trM, detM = M.trace(), M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]  # not M.det(): it expands
    q = sp.sqrt(1 + 2 * trM + 4 * detM)
    s = sp.sqrt(2 + 2 * trM + 2 * q)
    u = (2 * trM + (4 * trM + 8 * detM) / (q + 1)) / (s + 2)
    v = 4 * detM / (q + s + 1)
    w = (u**2 - 2 * (1 - nu) * v) / (2 * (1 - nu**2))
    vol = P0.dot(P1.cross(P2)) / 6
    return A0 * w + p * (vol - V0)


def _cot(a, b):
    return a.dot(b) / sp.sqrt(a.cross(b).dot(a.cross(b)))


def curvature_contributions() -> list[sp.Expr]:
    """The 15 contributions q of one triangle, layout Q_LAYOUT."""
    P = _corners()
    out = []
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        cot_k = _cot(P[i] - P[k], P[j] - P[k])  # angle at k, opposite edge ij
        cot_j = _cot(P[i] - P[j], P[k] - P[j])  # angle at j, opposite edge ik
        eij, eik = P[i] - P[j], P[i] - P[k]
        K = (cot_k * eij + cot_j * eik) / 2
        A = (cot_k * eij.dot(eij) + cot_j * eik.dot(eik)) / 8
        out.extend(list(K) + [A])
    N = (P[1] - P[0]).cross(P[2] - P[0]) / 2
    out.extend(list(N))
    return out


def vertex_bend_energy() -> sp.Expr:
    """E_v = (1/(2 gamma)) A (K.N/(|N| A) - c0)^2 = (1/(2 gamma)) (K.N/|N| - c0 A)^2 / A."""
    K = sp.Matrix(Q[0:3])
    N = sp.Matrix(Q[3:6])
    A = Q[6]
    return inv_gamma / 2 * (K.dot(N) / sp.sqrt(N.dot(N)) - c0 * A) ** 2 / A


def vertex_mean_curvature() -> sp.Expr:
    K, N, A = sp.Matrix(Q[0:3]), sp.Matrix(Q[3:6]), Q[6]
    return K.dot(N) / sp.sqrt(N.dot(N)) / A


def _jac_outputs(qs, vars_):
    outs = [(f"q{k}", q) for k, q in enumerate(qs)]
    for k, q in enumerate(qs):
        for i, v in enumerate(vars_):
            outs.append((f"J{k}_{i}", sp.diff(q, v)))
    return tuple(outs)


def _weighted_gradient_outputs(qs, vars_):
    s = sum(w * q for w, q in zip(W, qs))
    return tuple((f"g{i}", sp.diff(s, v)) for i, v in enumerate(vars_))


def _weighted_hessian_outputs(qs, vars_):
    s = sum(w * q for w, q in zip(W, qs))
    grads = [sp.diff(s, v) for v in vars_]
    n = len(vars_)
    return tuple((f"h{i}_{j}", sp.diff(grads[i], vars_[j])) for i in range(n) for j in range(i, n))


def kernel_specs() -> list[KernelSpec]:
    st = stretch_energy()
    qs = curvature_contributions()
    eb = vertex_bend_energy()
    targs = X + (a00, a01, a11, A0, V0, nu, p)
    vargs = Q + (c0, inv_gamma)
    return [
        KernelSpec("tri_e", targs, (("E", st),),
                   "Stretching + pressure energy of triangle (x0, x1, x2), units Y R0^2.", "eq:Fdim"),
        KernelSpec("tri_egh", targs, _egh_outputs(st, X),
                   "Triangle energy, gradient (9) and upper-triangle Hessian (45) in the corners.", "eq:Fdim"),
        KernelSpec("tri_eg", targs, _egh_outputs(st, X)[:10],
                   "Triangle energy and gradient (9) in the corners (no Hessian: for gradient-only callers).",
                   "eq:Fdim"),
        KernelSpec("tri_volume", X, (("V", sp.Matrix(X[0:3]).dot(sp.Matrix(X[3:6]).cross(sp.Matrix(X[6:9]))) / 6),),
                   "Signed volume of the tetrahedron (origin, x0, x1, x2).", "eq:Fdim"),
        KernelSpec("tri_curv", X, tuple((f"q{k}", q) for k, q in enumerate(qs)),
                   f"Cotangent-formula contributions of a triangle, layout {Q_LAYOUT}.", "eq:Fdim"),
        KernelSpec("tri_curv_jac", X, _jac_outputs(qs, X),
                   "Contributions q (15) and their Jacobian dq_k/dx_i (15 x 9, row-major).", "eq:Fdim"),
        KernelSpec("tri_curv_vjp", X + W, _weighted_gradient_outputs(qs, X),
                   "Gradient (9) of the weighted sum w . q of the contributions (= J^T w).", "eq:Fdim"),
        KernelSpec("tri_curv_whess", X + W, _weighted_hessian_outputs(qs, X),
                   "Upper-triangle Hessian (45) of the weighted sum w . q of the contributions.", "eq:Fdim"),
        KernelSpec("vertex_e", vargs, (("E", eb),),
                   "Helfrich bending energy of a vertex from its sums K (3), N (3), A.", "eq:Fdim"),
        KernelSpec("vertex_egh", vargs, _egh_outputs(eb, Q),
                   "Vertex bending energy, gradient (7) and upper Hessian (28) in (K, N, A).", "eq:Fdim"),
        KernelSpec("vertex_H2", Q, (("H2", vertex_mean_curvature()),),
                   "Discrete mean-curvature sum 2H = K.N/(|N| A) at a vertex.", "eq:Fdim"),
    ]


D = sp.symbols("d0:3", real=True)  # separation x_i - x_j of two vertices
rc2, eps = sp.symbols("rc2 eps", real=True)  # squared range and strength of the excluded volume


def excluded_volume_energy() -> sp.Expr:
    """Soft-core repulsion of two non-neighbouring vertices at separation d (|d| < r_c; 0 beyond):
    U = eps (r_c^2/|d|^2 - 1)^2, which vanishes with its first derivative at r_c and diverges at contact
    (no vertex passes through another: the shell cannot cross itself at a vertex)."""
    r2 = D[0] ** 2 + D[1] ** 2 + D[2] ** 2
    return eps * (rc2 / r2 - 1) ** 2


def reverse_gradient(f: sp.Expr, vars_) -> list[sp.Expr]:
    """The gradient of f in vars_ by reverse accumulation through f's common subexpressions (adjoints of the
    CSE temporaries, last to first), substituted back into expressions of vars_: the same derivative as
    sp.diff, with the structure of f's evaluation kept (the curvature vjp: ~500 operations after CSE instead of
    ~1800 from differentiating the expanded w . q)."""
    reps, (red,) = sp.cse([f], symbols=sp.numbered_symbols("u"), order="canonical")
    bars: dict = {}

    def add(y, val):
        bars[y] = bars.get(y, 0) + val

    for y in sorted(red.free_symbols, key=sp.default_sort_key):
        add(y, sp.diff(red, y))
    adjoints = []
    for sym, e in reversed(reps):
        b = bars.pop(sym, 0)
        if b == 0:
            continue
        bs = sp.Symbol(f"b_{sym}")
        adjoints.append((bs, b))
        for y in sorted(e.free_symbols, key=sp.default_sort_key):
            add(y, bs * sp.diff(e, y))
    sub: dict = {}
    for sym, e in list(reps) + adjoints:
        sub[sym] = e.xreplace(sub)
    return [sp.sympify(bars.get(v, 0)).xreplace(sub) for v in vars_]


def _eg_reverse(f, vars_):
    return (("E", f),) + tuple((f"g{i}", g) for i, g in enumerate(reverse_gradient(f, vars_)))


XH = sp.symbols("h0:12", real=True)  # a hinge: vertices u, v (the shared edge), w_A, w_B
cmin = sp.Symbol("cmin", real=True)  # the barrier acts below this cosine of the fold


def hinge_cos() -> sp.Expr:
    """Cosine of the fold between triangles A = (u, v, w_A) and B = (v, u, w_B) (both outward oriented)."""
    u, v, wa, wb = (sp.Matrix(XH[3 * i:3 * i + 3]) for i in range(4))
    na, nb = (v - u).cross(wa - u), (u - v).cross(wb - v)
    return na.dot(nb) / sp.sqrt(na.dot(na) * nb.dot(nb))


def hinge_barrier_energy() -> sp.Expr:
    """Fold barrier of two adjacent triangles whose normals' cosine c is below cmin (0 above):
    U = eps ((cmin - c)/(1 + c))^2, which vanishes with its first derivative at cmin and diverges as the two
    triangles fold flat onto each other (c -> -1: an inverted triangle)."""
    c = hinge_cos()
    return eps * ((cmin - c) / (1 + c)) ** 2


amin = sp.Symbol("amin", real=True)  # the area barrier acts below this fraction of the rest area


def area_barrier_energy() -> sp.Expr:
    """Area barrier of a triangle whose area ratio a = A/A0 is below amin (0 above): U = eps ((amin - a)/a)^2,
    which vanishes with its first derivative at amin and diverges as the triangle collapses (a -> 0)."""
    P0, P1, P2 = _corners()
    n = (P1 - P0).cross(P2 - P0)
    a = sp.sqrt(n.dot(n)) / (2 * A0)
    return eps * ((amin - a) / a) ** 2


def sampler_specs() -> list[KernelSpec]:
    """The force of the sampler: the kernels of its enthalpy gradient, derived for speed (gradients by
    reverse_gradient, x^(-3/2) as 1/(x sqrt x), not pow(): the same functions as kernel_specs', equal to
    rounding), and the excluded volume."""
    st = stretch_energy()
    qs = curvature_contributions()
    eb = vertex_bend_energy()
    targs = X + (a00, a01, a11, A0, V0, nu, p)
    ev = excluded_volume_energy()
    return [
        KernelSpec("tri_eg", targs, _eg_reverse(st, X),
                   "Triangle energy and gradient (9) in the corners (stretching + pressure).", "eq:Fdim",
                   max_mul_power=9),
        KernelSpec("tri_curv", X, tuple((f"q{k}", q) for k, q in enumerate(qs)),
                   f"Cotangent-formula contributions of a triangle, layout {Q_LAYOUT}.", "eq:Fdim", max_mul_power=9),
        KernelSpec("tri_curv_vjp", X + W, tuple((f"g{i}", g) for i, g in enumerate(
                   reverse_gradient(sum(w * q for w, q in zip(W, qs)), X))),
                   "Gradient (9) of the weighted sum w . q of the contributions (= J^T w).", "eq:Fdim",
                   max_mul_power=9),
        KernelSpec("vertex_eg", Q + (c0, inv_gamma), _eg_reverse(eb, Q),
                   "Vertex bending energy and gradient (7) in (K, N, A).", "eq:Fdim", max_mul_power=9),
        KernelSpec("pair_eg", D + (rc2, eps), (("E", ev),) + tuple((f"g{i}", sp.diff(ev, d)) for i, d in enumerate(D)),
                   "Excluded-volume energy of two vertices at separation d (inside r_c) and its gradient in d.",
                   "", max_mul_power=9),
        KernelSpec("area_eg", X + (A0, amin, eps), _eg_reverse(area_barrier_energy(), X),
                   "Area barrier of a triangle (below amin of its rest area A0) and its gradient.", "", max_mul_power=9),
        KernelSpec("hinge_cos", XH, (("c", hinge_cos()),),
                   "Cosine of the fold between triangles (u, v, w_A) and (v, u, w_B).", "", max_mul_power=9),
        KernelSpec("hinge_eg", XH + (cmin, eps), _eg_reverse(hinge_barrier_energy(), XH),
                   "Fold barrier of a hinge (below cmin) and its gradient in the 12 coordinates.", "", max_mul_power=9),
    ]


def generated_module() -> GeneratedModule:
    return GeneratedModule(
        filename="shell3d.py",
        derivation="derive.shell3d.kernel_specs",
        template="shell3d.py.jinja",
        specs=kernel_specs(),
        context={},
    )


def sampler_module() -> GeneratedModule:
    """generated/shell3d_sampler.py: the sampler's fused in-place force (serial and parallel) and self-avoidance.
    A derivation of its own (derive/build.py), after sympy's cache is cleared: its printed CSE does not depend on
    what was derived before it, and deriving it does not touch generated/shell3d.py's."""
    sp.core.cache.clear_cache()
    return GeneratedModule(
        filename="shell3d_sampler.py",
        derivation="derive.shell3d.sampler_specs",
        template="shell3d_sampler.py.jinja",
        specs=sampler_specs(),
        context={},
    )
