"""The 3D-shell bench (`shellbuckle bench shell3d`): one pole-constrained minimisation, ours against the old path.

    shellbuckle bench shell3d [--frequencies 16,24,32] [--evolver 4] [--dr2 12,24] [--saddle 33] [--json]
    python -m shellbuckle.bench.shell3d [same options]

Case: gamma = 1e4, nu = 0.3, p/p_c = 0.5, icosahedral mesh oriented about a regular vertex; the
compressed sphere, then the minimum with the north pole moved down by zeta = 0.016 R0 (half the
Pogorelov estimate of zeta_B) and the south pole fixed.  "One constrained minimisation" is the
Newton solve from the compressed sphere with its pole moved to zeta to the converged, second-order
checked minimum (gradient max-norm < 1e-10/gamma).

*ours*: shellbuckle.shell3d.minimize.newton_minimize as it is (Hessian summed into the mesh's fixed CSR
pattern, one CHOLMOD symbolic analysis per mesh; shellbuckle.shell3d.linalg.ReducedHessian);
*old*: the previous Newton iteration on the previous path, rebuilt here (COO triplets -> CSR by sort,
H[free][:, free] slicing, a fresh CHOLMOD symbolic analysis (AMD) per factorization, a new Hessian every
step: no chord steps).  Both start from the same state and reach the same minimum; the energies must
agree to rounding (printed).

``--evolver R``: Surface Evolver (shellbuckle.barrier.evolver) on its refined cube with R refinements
(3 4^(R+1) + 2 vertices) and the project's solver on *the same vertices and triangles* at the same
pressure: relax the sphere, fix the north pole at zeta, relax.  Printed: wall time of each (Evolver:
the whole run, sphere and constrained state, as ours), F(zeta) - F(0) of each and their difference.
The models differ slightly (Evolver's linear_elastic is St Venant-Kirchhoff in the Green strain and its
bending is star_perp_sq_mean_curvature; ours is Hookean in the principal stretches with cotangent
bending), so the energies are compared, not required to agree.

``--dr2 N,...``: Delta R^2-constrained minima on the rising branch (``dr2_case``), PARDISO's LDL^T
against the earlier CHOLMOD/SuperLU path, in the same run; the states must agree to rounding (printed);
and one factorization of the indefinite K at the last state each way (best of 3), with K's inertia.

``--saddle N,...``: the index-1 saddle at gamma = 1e5, p/p_c = 0.6 (``saddle_case``): the default graded mesh with
the direct solver (ours) against the uniform ico n = N with the previous solver (old, preconditioned CG), and the
direct solver on the uniform mesh (the solver's share), in the same run, each from the axisymmetric start.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sps

from generated import shell3d as _k
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d.energy import ShellEnergy, critical_pressure
from shellbuckle.shell3d.linalg import cholesky
from shellbuckle.shell3d.mesh import Mesh, icosphere

GAMMA, NU, P_RATIO, ZETA = 1e4, 0.3, 0.5, 0.016
TARGET_10K = 3.0  # s, "a few seconds on 2 cores" at ~10k vertices


class _LegacyReduced:
    """The previous Hessian path, with the interface of linalg.BoundReducedHessian."""

    def __init__(self, se: ShellEnergy, free: np.ndarray):
        self.se, self.free = se, free

    def at(self, x):
        se, m = self.se, self.se.mesh
        r, c, v = _k.hessian_coo(x, *se._args(), m.vt_ptr, m.vt_tri, m.vt_corner)
        H = sps.csr_matrix((v, (r, c)), shape=(x.size, x.size))
        self.H = H[self.free][:, self.free]
        return self

    def diagonal(self):
        return self.H.diagonal()

    def cholesky(self, shift=0.0):
        I = sps.identity(self.free.size, format="csr")
        return cholesky(self.H + shift * I) if shift > 0 else cholesky(self.H)


class _LegacyEnergy(ShellEnergy):
    newton_chord = False  # the previous Newton iteration: a new Hessian and factorization every step

    def reduced(self, free):
        return _LegacyReduced(self, np.asarray(free, np.int64))


def _legacy(se: ShellEnergy) -> ShellEnergy:
    other = object.__new__(_LegacyEnergy)
    other.__dict__.update(se.__dict__)
    return other


def constrained_case(mesh: Mesh, gamma=GAMMA, p_ratio=P_RATIO, zeta=ZETA, old=True) -> dict:
    """Time one constrained minimisation (ours and, with old, the previous path) on an oriented mesh."""
    se = ShellEnergy(mesh, gamma, NU, p_ratio * critical_pressure(gamma))
    ga = mn.gauge_of(mesh)
    t0 = time.perf_counter()
    sph = mn.compressed_sphere(se, ga)
    t_sphere = time.perf_counter() - t0
    x_start = sph.x
    zN = sph.x[3 * ga.north + 2] - zeta
    t0 = time.perf_counter()
    se.reduced(np.setdiff1d(np.arange(se.x0.size), ga.fixed(True)))  # pattern + symbolic analysis, once per mesh
    t_setup = time.perf_counter() - t0
    r = mn.constrained_minimum(se, ga, x_start, zN)
    out = {"n_vertices": mesh.n_vertices, "sphere_seconds": t_sphere, "setup_seconds": t_setup, "ours_seconds": r.seconds,
               "newton_iterations": r.iterations, "factorizations": r.factorizations, "converged": r.converged,
               "second_order": r.second_order, "F_zeta": r.energy - sph.energy, "gradient_norm": r.gnorm}
    if old:
        ro = mn.constrained_minimum(_legacy(se), ga, x_start, zN)
        out.update(old_seconds=ro.seconds, ratio=ro.seconds / r.seconds, old_iterations=ro.iterations,
                   energy_difference=abs(ro.energy - r.energy))
    return out


def evolver_case(refinements: int, gamma=GAMMA, p_ratio=P_RATIO, zeta=ZETA) -> dict:
    """Surface Evolver and ours on Evolver's refined cube (same vertices and triangles), one constrained state."""
    from shellbuckle.barrier import evolver as ev

    text, meta = ev.render_datafile(gamma, NU, p_ratio, refinements, steps=1, zeta_max=zeta)
    out, dt = ev._run(text, "run_barrier()", timeout=3600)
    res = ev.parse_output(out)
    st = res["states"]
    if not res["done"] or len(st) < 2:
        raise RuntimeError("evolver run incomplete:\n" + "\n".join(out.splitlines()[-10:]))
    F_se = float(st[1, 2] - st[0, 2])
    V, T = ev.cube_sphere(refinements, "corner")
    north = int(np.argmax(V[:, 2]))
    m = mn.oriented(Mesh(V, T, "cube", 2**refinements), north)
    t0 = time.perf_counter()
    c = constrained_case(m, gamma, p_ratio, zeta, old=False)
    ours = time.perf_counter() - t0
    return {"n_vertices": meta["n_vertices"], "evolver_seconds": dt, "evolver_F_zeta": F_se,
                "evolver_relax_steps": res["relax_its"], "ours_total_seconds": ours, "ours_F_zeta": c["F_zeta"],
                "relative_difference": (c["F_zeta"] - F_se) / F_se, "ours_converged": c["converged"],
                "ours_second_order": c["second_order"]}


DR2_GAMMA, DR2_P_RATIO, DR2_FRACTIONS = 1e3, 0.85, (0.5, 0.75)  # the gamma of the curves of docs/notes/shapes/


def dr2_case(n: int, gamma=DR2_GAMMA, p_ratio=DR2_P_RATIO, fractions=DR2_FRACTIONS) -> dict:
    """Delta R^2-constrained minima (z free) on the rising branch, where K = H + lambda D is indefinite:
    the PARDISO LDL^T path (ours) against the CHOLMOD/SuperLU path (old), from the same start.

    Start: the compressed sphere moved half-way to the wrapped axisymmetric barrier shape; the targets
    are ``fractions`` of v_B (Delta R^2 of that shape), each state continued from the previous one."""
    from shellbuckle.barrier.axisym import barrier as axisym_barrier
    from shellbuckle.shell3d import constraints as cs
    from shellbuckle.shell3d import saddle as sd

    m = mn.oriented(icosphere(n))
    se = ShellEnergy(m, gamma, NU, p_ratio * critical_pressure(gamma))
    ga = mn.gauge_of(m)
    sph = mn.compressed_sphere(se, ga)
    ax = axisym_barrier(gamma, NU, p_ratio)
    xa = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
    vB = cs.variance(xa)
    out = {"n_vertices": m.n_vertices, "gamma": gamma, "p_ratio": p_ratio, "fractions": list(fractions)}
    states = {}
    for backend in ("pardiso", "superlu"):
        x, t, its, ok, F = sph.x + 0.5 * (xa - sph.x), 0.0, 0, True, []
        for f in fractions:
            r = cs.constrained_newton(se, x, ga.fixed(False), f * vB, backend=backend)
            t, its, ok = t + r.seconds, its + r.iterations, ok and r.converged and r.second_order
            F.append(r.energy - sph.energy)
            x = r.x
        states[backend] = x
        out[backend] = {"seconds": t, "newton_iterations": its, "accepted": ok, "F": F,
                        "multiplier_last": r.multiplier}
    # one factorization of the indefinite K = H + lambda D at the last state, each way (best of 3)
    x = states["pardiso"]
    free = np.setdiff1d(np.arange(x.size), ga.fixed(False))
    af = cs.variance_gradient(x)[free]
    lam = -float(af @ se.gradient(x)[free]) / float(af @ af)
    Ch = cs.variance_hessian(x)
    for backend in ("pardiso", "superlu"):
        ks = cs._KSystem(se, free, backend).at(x, lam, Ch)
        ks.factor()  # PARDISO: the symbolic analysis, once per pattern
        best = []
        for _ in range(3):
            t0 = time.perf_counter()
            F = ks.factor()
            best.append(time.perf_counter() - t0)
        out[backend]["factor_seconds"] = min(best)
        out[backend]["n_negative_K"] = F.n_negative  # None: SuperLU gives no inertia (unless K is definite)
    out["factor_ratio"] = out["superlu"]["factor_seconds"] / out["pardiso"]["factor_seconds"]
    out["ratio"] = out["superlu"]["seconds"] / out["pardiso"]["seconds"]
    out["max_state_difference"] = float(np.abs(states["pardiso"] - states["superlu"]).max())
    out["max_relative_F_difference"] = max(abs(a - b) / abs(b) for a, b in zip(out["pardiso"]["F"],
                                                                                 out["superlu"]["F"], strict=True))
    return out


SADDLE_GAMMA, SADDLE_P_RATIO = 1e5, 0.6  # the paper's gamma, the pressure of docs/notes/shapes/accuracy.md


def saddle_case(n: int, gamma=SADDLE_GAMMA, p_ratio=SADDLE_P_RATIO) -> dict:
    """The index-1 saddle from the axisymmetric start (shellbuckle.shell3d.saddle.newton_stationary), three searches
    in one run: *ours*, the default of `barrier --method saddle` (records.default_mesh: ico graded towards the dimple,
    the direct solver: PARDISO LDL^T and inertia-gated Lanczos); the direct solver on the uniform ico n; *old*, the
    previous path, the previous solver ("cg": two Lanczos vectors and preconditioned CG per iteration) on the
    uniform ico n (n = 33, 10892 V, was the default at gamma 1e5).  ``ratio`` = old / ours (whole search), and
    ``solver_ratio`` = old / direct on the same mesh, where the two F_B must agree to the search's convergence.  The
    compressed sphere and the axisymmetric barrier are shared costs, printed apart."""
    from shellbuckle.barrier.axisym import barrier as axisym_barrier
    from shellbuckle.shell3d import records as rc
    from shellbuckle.shell3d import saddle as sd

    t0 = time.perf_counter()
    ax = axisym_barrier(gamma, NU, p_ratio)
    t_ax = time.perf_counter() - t0

    def run(freq, a, solver):
        t0 = time.perf_counter()
        se, ga, sph = rc._setup(gamma, NU, p_ratio, "ico", freq, grading=a)
        t_sph = time.perf_counter() - t0
        x0 = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
        r = sd.newton_stationary(se, x0, ga, maxit=80, solver=solver)
        F = r.energy - sph.energy
        return {"frequency": freq, "grading": a, "n_vertices": se.n_vertices, "solver": solver,
                "edges_per_elastic_length": rc.edges_per_elastic_length(se), "seconds": r.seconds,
                "sphere_seconds": t_sph, "iterations": r.iterations, "is_saddle": r.is_saddle, "F_B": F,
                "ratio_to_axisym": F / ax.F_B_over_YR2}

    out = {"gamma": gamma, "p_ratio": p_ratio, "F_B_axisym": ax.F_B_over_YR2, "axisym_seconds": t_ax,
           "ours": run(*rc.default_mesh(gamma), "direct"), "direct_uniform": run(n, 0.0, "direct"),
           "old": run(n, 0.0, "cg")}
    o, d, u = out["old"], out["direct_uniform"], out["ours"]
    out.update(ratio=o["seconds"] / u["seconds"], solver_ratio=o["seconds"] / d["seconds"],
               F_B_relative_difference=abs(d["F_B"] - o["F_B"]) / abs(o["F_B"]))
    return out


if __name__ == "__main__":  # python -m shellbuckle.bench.shell3d: the command `shellbuckle bench shell3d`
    import sys

    from shellbuckle.cli import main

    sys.exit(main(["bench", "shell3d", *sys.argv[1:]]))
