"""The sampler's peer for `shellbuckle bench sampler`: the same mesh in OpenMM's CPU platform (optional).

Harmonic bonds on the edges (k = 2 Y/sqrt 3 per unit length squared, the Seung-Nelson spring of a triangular
lattice of Young's modulus Y, at the rest edge lengths) and dihedral bending on every pair of adjacent
triangles (E = k_b (1 - cos(theta - theta_0)), k_b = 2 kappa/sqrt 3, theta_0 the rest dihedral), unit masses,
LangevinMiddleIntegrator at kT, dt, friction; no pressure term.  OpenMM's units are nm, ps, amu, kJ/mol: with
R0 = 1 nm, Y R0^2 = 1 kJ/mol and a mass of 1 amu, its time unit is ours, so dt and friction carry over, and
T = kT / (R kJ/mol/K).  OpenMM is an optional extra (`pip install shellbuckle[bench]`), never imported by the
package at run time.
"""

from __future__ import annotations

import math
import time

import numpy as np

R_KJ = 0.00831446261815324  # kJ/(mol K)


def available() -> str:
    """'' if OpenMM imports, else why not (the bench prints it and skips the peer)."""
    try:
        import openmm  # noqa: F401
    except ImportError as exc:
        return f"OpenMM is not installed ({exc}); `pip install shellbuckle[bench]` or `pip install openmm`"
    return ""


def _dihedral(p, i, j, k, l):
    b1, b2, b3 = p[j] - p[i], p[k] - p[j], p[l] - p[k]
    n1, n2 = np.cross(b1, b2), np.cross(b2, b3)
    m1 = np.cross(n1, b2 / np.linalg.norm(b2))
    return math.atan2(float(m1 @ n2), float(n1 @ n2))


def openmm_rate(system, kT: float, dt: float, friction: float, steps: int, threads: int = 1) -> dict:
    """Vertex-steps per second of the peer on ``system``'s mesh (a ShellSystem; best of 3 blocks of steps)."""
    import openmm as mm
    from openmm import unit

    p = system.x_ref.reshape(-1, 3)
    n = p.shape[0]
    s = mm.System()
    for _ in range(n):
        s.addParticle(1.0)
    bonds = mm.HarmonicBondForce()
    k = 2.0 * system.Y / math.sqrt(3.0)
    t = np.asarray(system.tris)
    edges = np.unique(np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1), axis=0)
    for i, j in edges:
        bonds.addBond(int(i), int(j), float(np.linalg.norm(p[i] - p[j])), k)
    bend = mm.CustomTorsionForce("kb*(1 - cos(theta - theta0))")
    bend.addGlobalParameter("kb", 2.0 * system.kappa / math.sqrt(3.0))
    bend.addPerTorsionParameter("theta0")
    from shellbuckle.simulate.forces import hinges as _hinges

    hinges = _hinges(t)
    for u, v, wa, wb in hinges:  # the dihedral about the edge u-v between the triangles (u, v, w_A), (v, u, w_B)
        bend.addTorsion(int(wa), int(u), int(v), int(wb), [_dihedral(p, wa, u, v, wb)])
    s.addForce(bonds)
    s.addForce(bend)
    integ = mm.LangevinMiddleIntegrator(kT / R_KJ * unit.kelvin, friction / unit.picosecond, dt * unit.picosecond)
    integ.setRandomNumberSeed(1)
    plat = mm.Platform.getPlatformByName("CPU")
    ctx = mm.Context(s, integ, plat, {"Threads": str(threads)})
    ctx.setPositions(p * unit.nanometer)
    ctx.setVelocitiesToTemperature(kT / R_KJ * unit.kelvin, 1)
    integ.step(10)
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        integ.step(steps)
        ctx.getState(getEnergy=True)  # the steps are done when the state is read
        best = min(best, time.perf_counter() - t0)
    return {"vertex_steps_per_s": steps * n / best, "threads": threads, "bonds": int(edges.shape[0]),
            "hinges": len(hinges), "precision": plat.getPropertyValue(ctx, "Precision")
            if "Precision" in plat.getPropertyNames() else "single (CPU platform)"}
