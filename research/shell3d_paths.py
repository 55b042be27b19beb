"""Constrained enthalpy curves (Figs. Shapes, ShapesDisc, Lower_FB) and the minimum-energy path of the
triangulated shell (docs/notes/shapes/, sections "Constrained enthalpy curves", "Hysteresis",
"Minimum-energy path").  One jsonl line per computed state, appended as it finishes.

    python research/shell3d_paths.py curves GAMMA P_RATIO KIND N [--zetas 0.6 0.8 1 1.2] [--reverse]
    python research/shell3d_paths.py mep GAMMA P_RATIO KIND N

curves: the Delta R^2 curve with z free from the compressed sphere (no perturbation: the first
constrained state is reached along grad Delta R^2 of the mesh), forward and (--reverse) back down from
its last state, the maxima of both by Brent's method on the multiplier, and curves with both
constraints at the pole indentations zeta = f zeta_B(axisym) for f in --zetas, each through its
z-only minimum (the "green dot").  Targets are fractions of v_B = Delta R^2 of the axisymmetric barrier
shape wrapped on the mesh.
mep: the forward Delta R^2 branch, the string through it, the climbing image refined to the saddle,
the z-constrained barrier (pole sweep + Brent) and both-constrained curves, with the axisymmetric F_B.
"""

import argparse
import json
import time

import numpy as np

from shellbuckle.barrier.axisym import barrier as axisym_barrier
from shellbuckle.shell3d import constraints as cs
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d import neb, shapes
from shellbuckle.shell3d import saddle as sd
from shellbuckle.shell3d.energy import ShellEnergy, critical_pressure
from shellbuckle.shell3d.mesh import MESHES

FORWARD = [0.02, 0.05, 0.1, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0]


def setup(gamma, pr, kind, n):
    m = mn.oriented(MESHES[kind](n))
    se = ShellEnergy(m, gamma, 0.3, pr * critical_pressure(gamma))
    ga = mn.gauge_of(m)
    sph = mn.compressed_sphere(se, ga)
    ax = axisym_barrier(gamma, 0.3, pr)
    xa = sd.axisym_start(se, np.array(ax.s0), np.array(ax.r_barrier), np.array(ax.z_barrier))
    return se, ga, sph, ax, xa


class Out:
    def __init__(self, path, **common):
        self.path, self.common = path, common

    def __call__(self, **rec):
        rec = {**self.common, **rec}
        with open(self.path, "a") as fh:
            fh.write(json.dumps(rec, default=float) + "\n")
        print(json.dumps({k: v for k, v in rec.items() if k not in self.common}, default=float), flush=True)


def point(out, kind, p, **extra):
    out(curve=kind, direction=p.direction, dR2=p.dR2, F=p.F, multiplier=p.multiplier, zeta=p.zeta,
        converged=p.converged, second_order=p.second_order, n_dimples=p.n_dimples, **extra)


def free_curve(out, se, ga, sph, vB, fractions, reverse, x_start=None, maxit=60):
    t0 = time.perf_counter()
    pts = shapes.variance_curve(se, ga, sph, vB * np.array(fractions), reverse=reverse, x_start=x_start, maxit=maxit)
    for p in pts:
        point(out, "z_free", p)
    for direction in ("forward", "reverse") if reverse else ("forward",):
        seq = [p for p in pts if p.direction == direction]
        if direction == "reverse":  # ascending order for the maximum search
            seq = [shapes.VariancePoint("forward", *[getattr(p, f) for f in
                                                     ("dR2", "F", "multiplier", "zeta", "converged",
                                                      "second_order", "n_dimples", "x")]) for p in seq[::-1]]
        top = shapes.curve_maximum(se, ga, sph, seq)
        if top is not None:
            point(out, "z_free_max", top, branch=direction)
    out(curve="timing", what="z_free", seconds=time.perf_counter() - t0)
    return pts


def both_curves(out, se, ga, sph, xa, zeta_B, fzetas, spread=(0.7, 0.85, 1.15, 1.3), ring=False):
    zN0 = sph.x[3 * ga.north + 2]
    fixed = shapes.south_ring_fixed(se, ga) if ring else ga.fixed(True)
    for f in fzetas:
        t0 = time.perf_counter()
        zeta = f * zeta_B
        x = sph.x + f * (xa - sph.x)
        x[fixed] = sph.x[fixed]  # the pins (S, its ring) where the compressed sphere has them
        x[3 * ga.north + 2] = zN0 - zeta
        r = mn.newton_minimize(se, x, fixed)
        v0 = cs.variance(r.x)
        out(curve="z_only", f_zeta=f, zeta=zeta, dR2=v0, F=r.energy - sph.energy, converged=r.converged,
            second_order=r.second_order, n_dimples=sd.count_dimples(se, r.x), south_ring=ring)
        if not (r.converged and r.second_order):
            continue
        for side in ([s for s in spread if s < 1][::-1], [s for s in spread if s > 1]):
            pts = shapes.variance_curve(se, ga, sph, v0 * np.array(side), x_start=r.x, fixed=fixed)
            for p in pts:
                point(out, "both", p, f_zeta=f, south_ring=ring)
        out(curve="timing", what=f"both f={f}", seconds=time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["curves", "mep"])
    ap.add_argument("gamma", type=float)
    ap.add_argument("p_ratio", type=float)
    ap.add_argument("kind")
    ap.add_argument("n", type=int)
    ap.add_argument("--zetas", type=float, nargs="*", default=[0.6, 0.8, 1.0, 1.2])
    ap.add_argument("--reverse", action="store_true")
    ap.add_argument("--south-ring", action="store_true", help="fixed-z curves with the south one-ring pinned")
    ap.add_argument("--only-both", action="store_true", help="curves: only the fixed-z curves")
    ap.add_argument("--only-free", action="store_true", help="curves: only the z-free curve (and its maxima)")
    ap.add_argument("--start", choices=["sphere", "dimple"], default="sphere",
                    help="curves: the z-free curve's first state from the compressed sphere (the mesh's own "
                         "grad Delta R^2 pattern, as a constraint-projecting minimiser starts) or from the sphere "
                         "moved by the first fraction towards the wrapped axisymmetric barrier shape")
    ap.add_argument("--fractions", type=float, nargs="*", default=FORWARD,
                    help="curves: z-free targets as fractions of v_B")
    ap.add_argument("--out", default=None)
    ap.add_argument("--maxit", type=int, default=60, help="curves: Newton steps per z-free state (the dimple may "
                    "slide far over the mesh at gamma = 1e5)")
    ap.add_argument("--verbose", action="store_true", help="log every constrained Newton step to stderr")
    a = ap.parse_args()
    if a.verbose:
        import logging

        logging.basicConfig(level=logging.DEBUG, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
        for noisy in ("numba", "matplotlib"):
            logging.getLogger(noisy).setLevel(logging.WARNING)
    se, ga, sph, ax, xa = setup(a.gamma, a.p_ratio, a.kind, a.n)
    vB = cs.variance(xa)
    out = Out(a.out or f"docs/data/shell3d_paths_{a.mode}.jsonl", gamma=a.gamma, p_ratio=a.p_ratio, mesh=a.kind,
              frequency=a.n, n_vertices=se.n_vertices)
    out(curve="reference", F_B_axisym=ax.F_B_over_YR2, zeta_B_axisym=ax.zeta_B_over_R0, vB=vB,
        sphere_dR2=cs.variance(sph.x))
    if a.mode == "curves":
        if not a.only_both:
            x0 = None if a.start == "sphere" else sph.x + a.fractions[0] * (xa - sph.x)
            out(curve="start", start=a.start, fractions=a.fractions)
            free_curve(out, se, ga, sph, vB, a.fractions, a.reverse, x0, a.maxit)
        if not a.only_free:
            both_curves(out, se, ga, sph, xa, ax.zeta_B_over_R0, a.zetas, ring=a.south_ring)
        return
    # mep
    t0 = time.perf_counter()
    fr = [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4]
    pts = shapes.variance_curve(se, ga, sph, vB * np.array(fr), x_start=sph.x + fr[0] * (xa - sph.x))
    for p in pts:
        point(out, "z_free", p)
    top = shapes.curve_maximum(se, ga, sph, pts)
    if top is not None:
        point(out, "z_free_max", top, branch="forward")
    out(curve="timing", what="dR2 branch", seconds=time.perf_counter() - t0)
    t0 = time.perf_counter()
    ok = [p.x for p in pts if p.converged and p.second_order]
    path = neb.path_through([sph.x, *ok])
    s = neb.string_method(se, path[0], path[-1], ga, path0=path)
    out(curve="string", F_string=s.barrier, energies=s.energies.tolist(), climbing=s.climbing,
        iterations=s.iterations, best_iteration=s.best_iteration, residual=s.residual, seconds=s.seconds)
    r = neb.refine_climbing_image(se, s, ga)
    out(curve="saddle", F_saddle=r.energy - sph.energy, is_saddle=r.is_saddle, n_negative=r.n_negative,
        eigenvalues=r.eigenvalues, newton_iterations=r.iterations, gnorm=r.gnorm, n_dimples=sd.count_dimples(se, r.x),
        zeta=float(sd.radial_depth(se, r.x).max()), seconds=time.perf_counter() - t0)
    t0 = time.perf_counter()
    try:
        b = mn.pole_barrier(se, ga, ax.zeta_B_over_R0 / 6, sphere=sph)
        out(curve="z_barrier", F_z=b.F_B, zeta_B=b.zeta_B, all_second_order=b.all_second_order,
            seconds=time.perf_counter() - t0)
    except RuntimeError as e:
        out(curve="z_barrier", error=str(e), seconds=time.perf_counter() - t0)
    both_curves(out, se, ga, sph, xa, ax.zeta_B_over_R0, [0.8, 1.0, 1.2])


if __name__ == "__main__":
    main()
