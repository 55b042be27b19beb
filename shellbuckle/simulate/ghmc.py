"""Generalized hybrid Monte Carlo (GHMC, Horowitz 1991): Langevin dynamics made exact by a Metropolis test.

One step of length dt (mass m per coordinate, friction rate ``friction``, kT > 0; c = exp(-friction dt/2)):

    O  v = c v + sqrt((1 - c^2) kT/m) xi                      (half a step of friction and noise)
    B A B   the velocity-Verlet proposal (x', v') from (x, v), H' = H(x')
    accept with probability min(1, exp(-[H(x') + K(v') - H(x) - K(v)]/kT)); on rejection x stays and v = -v
    O  v = c v + sqrt((1 - c^2) kT/m) xi

(OBABO with an accept/reject of its BAB part: Leimkuhler and Matthews, "Molecular Dynamics", ch. 7).  The
BAB map is reversible and volume preserving, so the test makes the chain sample exp(-(H + K)/kT) exactly at any
dt: there is no dt bias, only a lower acceptance at a larger dt.  The O parts preserve the Maxwell distribution;
the momentum flip on rejection keeps detailed balance (a small friction then makes the walk back-track: a
lower acceptance costs more than its fraction of steps).

**The guard.**  A proposal is rejected without computing its force when checks.Integrity would call it
crumpled (checks.integrity_measure and integrity_valid: the same function and thresholds), and when its
enthalpy is not finite: such a state is treated as H = +inf.  So a chain that starts valid stays valid by
construction, and the distribution sampled is exp(-H/kT) restricted to the Integrity-valid meshes (every
triangle >= MIN_AREA_RATIO of its rest area, no two adjacent triangles folded past 150 degrees; with
Integrity(vertex_areas=True) also every vertex area of the bending energy > 0, where that energy is bounded).

The random stream is :mod:`shellbuckle.simulate.rng`: per step n normals, one uniform, n normals (drawn also
for a guarded proposal), so a run is reproducible from its seed and a checkpoint (with the counters)
resumes it exactly.  Counters (int64[3]): proposals, acceptances, proposals rejected by the guard.
"""

from __future__ import annotations

import math

import numba

from shellbuckle.simulate import rng as _rng
from shellbuckle.simulate.checks import integrity_measure, integrity_valid, vertex_areas_positive

PROPOSED, ACCEPTED, GUARDED = 0, 1, 2


@numba.njit(cache=True)
def _refresh(v, c1, c2, rng_state, noise):
    """The O part: v = c1 v + c2 xi."""
    if c2 > 0.0:
        _rng.fill_normal(rng_state, noise)
        for i in range(v.size):
            v[i] = c1 * v[i] + c2 * noise[i]
    elif c1 != 1.0:
        for i in range(v.size):
            v[i] = c1 * v[i]


@numba.njit(cache=True)
def _kinetic(v, mass):
    k = 0.0
    for i in range(v.size):
        k += v[i] * v[i]
    return 0.5 * mass * k


# Not cached, as baoab_steps: compiled for the force function it receives.
@numba.njit(cache=False)
def ghmc_steps(force, params, x, v, grad, H, pressure, inv_mass, dt, friction, kT, n_steps, rng_state, noise,
               scratch, guard_tris, guard_rest, guard_pairs, use_guard, guard_vertex_areas, n_vertices, counters):
    """Advance (x, v) by n_steps GHMC steps in place (module docstring); grad and H are grad H(x) and H(x) on
    entry, and grad holds grad H(x) on exit.  Returns H(x) at the end.

    scratch: float64 (3, x.size) for the state before the proposal; guard_*, n_vertices: Integrity.guard() (checked
    when use_guard; guard_vertex_areas: also every vertex area of the bending energy > 0); counters: int64[3],
    incremented (PROPOSED, ACCEPTED, GUARDED)."""
    mass = 1.0 / inv_mass
    c1 = math.exp(-0.5 * friction * dt)
    c2 = math.sqrt(max(1.0 - c1 * c1, 0.0) * kT * inv_mass)
    h = 0.5 * dt
    n = x.size
    x0, g0, v0 = scratch[0], scratch[1], scratch[2]
    for _ in range(n_steps):
        _refresh(v, c1, c2, rng_state, noise)
        for i in range(n):
            x0[i] = x[i]
            g0[i] = grad[i]
            v0[i] = v[i]
        e_old = H + _kinetic(v, mass)
        for i in range(n):
            v[i] -= h * inv_mass * grad[i]
            x[i] += dt * v[i]
        ok = True
        if use_guard:
            ratio, cos = integrity_measure(x, guard_tris, guard_rest, guard_pairs)
            ok = integrity_valid(ratio, cos)
            if ok and guard_vertex_areas:
                ok = vertex_areas_positive(x, guard_tris, n_vertices)
        H_new = math.inf
        if ok:
            H_new = force(x, grad, pressure, params)
            ok = math.isfinite(H_new)
        u = _rng.next_uniform(rng_state)
        accept = False
        if ok:
            for i in range(n):
                v[i] -= h * inv_mass * grad[i]
            dE = H_new + _kinetic(v, mass) - e_old
            accept = math.isfinite(dE) and (dE <= 0.0 or u < math.exp(-dE / kT))
        else:
            counters[GUARDED] += 1
        counters[PROPOSED] += 1
        if accept:
            counters[ACCEPTED] += 1
            H = H_new
        else:
            for i in range(n):
                x[i] = x0[i]
                grad[i] = g0[i]
                v[i] = -v0[i]
        _refresh(v, c1, c2, rng_state, noise)
    return H
