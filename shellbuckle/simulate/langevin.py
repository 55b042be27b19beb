"""Langevin dynamics with the BAOAB splitting (Leimkuhler and Matthews 2013), in numba, seeded and checkpointed.

One step of length dt (mass m per coordinate, friction rate ``friction``, kT):

    B  v += dt/2 F/m          A  x += dt/2 v
    O  v = c v + sqrt((1 - c^2) kT/m) xi,   c = exp(-friction dt)
    A  x += dt/2 v            B  F = -grad H(x);  v += dt/2 F/m

with H = E(x) + p V(x) the enthalpy (``force`` returns it and writes its gradient).
For a harmonic H the configurational distribution of BAOAB is exactly Boltzmann
at every stable dt, and its error is O(dt^2) otherwise; friction = 0 is velocity
Verlet (energy conservation diagnostics).

The force protocol (a numba-jitted function, passed to the loop as a first-class
function):

    force(x, grad, pressure, params) -> H      x, grad flat float64 (3N), params a tuple

Random numbers come from :mod:`shellbuckle.simulate.rng` (state: four uint64 words),
so a run is reproducible bit for bit from its seed, and a checkpoint (x, v, grad,
H, rng state, step) resumes it exactly.

``Integrator(scheme="ghmc")`` replaces BAOAB by its Metropolis-adjusted relative
(:mod:`shellbuckle.simulate.ghmc`: exact at any dt, and a guard that rejects every
proposal into a crumpled mesh); the state then also carries its acceptance counters.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numba
import numpy as np

from shellbuckle.simulate import rng as _rng


# Not cached: it is compiled for the force function it receives, and a first-class function type
# differs between processes, so a cache would only grow by one entry per process (about 2 s to
# compile instead); the force kernels themselves are cached where that is safe.
@numba.njit(cache=False)
def baoab_steps(force, params, x, v, grad, pressure, inv_mass, dt, friction, kT, n_steps, rng_state, noise):
    """Advance (x, v) by n_steps BAOAB steps in place; grad holds grad H(x) on entry and exit.

    Returns H(x) at the end.  noise is a scratch array of x.size.  The passes are fused where that keeps every
    element's operations and their order (a step's closing B with the next step's B A, its O with the second A):
    the trajectory is that of the unfused loop, bit for bit (tests/test_sampler_simd.py).
    """
    c1 = math.exp(-friction * dt)
    c2 = math.sqrt(max(1.0 - c1 * c1, 0.0) * kT * inv_mass)
    h = 0.5 * dt
    n = x.size
    H = 0.0
    for step in range(n_steps):
        if step == 0:
            for i in range(n):
                v[i] -= h * inv_mass * grad[i]
                x[i] += h * v[i]
        else:  # the previous step's closing B, then this step's B A
            for i in range(n):
                v[i] -= h * inv_mass * grad[i]
                v[i] -= h * inv_mass * grad[i]
                x[i] += h * v[i]
        if c2 > 0.0:
            _rng.fill_normal(rng_state, noise)
            for i in range(n):
                v[i] = c1 * v[i] + c2 * noise[i]
                x[i] += h * v[i]
        elif c1 != 1.0:
            for i in range(n):
                v[i] = c1 * v[i]
                x[i] += h * v[i]
        else:
            for i in range(n):
                x[i] += h * v[i]
        H = force(x, grad, pressure, params)
    if n_steps > 0:
        for i in range(n):
            v[i] -= h * inv_mass * grad[i]
    return H


@dataclass
class LangevinState:
    """Everything a run needs to continue bit for bit."""

    x: np.ndarray
    v: np.ndarray
    grad: np.ndarray
    enthalpy: float
    rng_state: np.ndarray
    step: int = 0
    pressure: float = 0.0
    counters: np.ndarray = field(default_factory=lambda: np.zeros(3, np.int64))  # GHMC: proposed, accepted, guarded

    def copy(self) -> LangevinState:
        return LangevinState(self.x.copy(), self.v.copy(), self.grad.copy(), self.enthalpy, self.rng_state.copy(),
                             self.step, self.pressure, self.counters.copy())

    def acceptance(self) -> dict:
        """The GHMC counters as a dict, with the acceptance rate (nan before the first proposal)."""
        p, a, g = (int(c) for c in self.counters)
        return {"proposed": p, "accepted": a, "rejected_invalid": g, "acceptance": a / p if p else math.nan}


SCHEMES = ("baoab", "ghmc")


@dataclass(frozen=True)
class Integrator:
    """Integrator settings: dt, friction rate, kT, mass per coordinate, scheme (baoab, or ghmc: needs kT > 0)."""

    dt: float
    kT: float
    friction: float = 1.0
    mass: float = 1.0
    scheme: str = "baoab"

    def __post_init__(self):
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme = {self.scheme!r}: the integrators are {', '.join(SCHEMES)}")
        if self.scheme == "ghmc" and not self.kT > 0.0:
            raise ValueError(f"kT = {self.kT!r}: the ghmc scheme's Metropolis test needs kT > 0")
        for name, lo in (("dt", 0.0), ("mass", 0.0)):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > lo):
                raise ValueError(f"{name} = {v!r} outside the allowed range (0, inf)")
        for name in ("kT", "friction"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"{name} = {v!r} outside the allowed range [0, inf)")


_NO_GUARD = (np.zeros((0, 3), np.int64), np.zeros(0), np.zeros((0, 2), np.int64), False, 0)


@dataclass
class Langevin:
    """A BAOAB (or GHMC) sampler of exp(-H/kT) for one model (force, params) and integrator settings.

    guard: checks.Integrity(system).guard() -- the GHMC scheme rejects proposals Integrity calls crumpled
    (None: only a non-finite enthalpy is rejected; BAOAB ignores it)."""

    force: object
    params: tuple
    integrator: Integrator
    meta: dict = field(default_factory=dict)
    guard: tuple | None = None

    def start(self, x0: np.ndarray, seed: int, pressure: float = 0.0, thermal_velocities: bool = True):
        """A fresh state at x0 with Maxwell velocities at kT (drawn from the seeded stream)."""
        x = np.array(x0, dtype=np.float64).ravel().copy()
        grad = np.zeros_like(x)
        H = float(self.force(x, grad, float(pressure), self.params))
        state = _rng.seed_state(seed)
        v = np.zeros_like(x)
        if thermal_velocities and self.integrator.kT > 0:
            _rng.fill_normal(state, v)
            v *= math.sqrt(self.integrator.kT / self.integrator.mass)
        return LangevinState(x, v, grad, H, state, 0, float(pressure))

    def advance(self, st: LangevinState, n_steps: int) -> LangevinState:
        """n_steps steps of the integrator's scheme, in place (st is returned)."""
        it = self.integrator
        noise = np.empty_like(st.x)
        if it.scheme == "ghmc":
            from shellbuckle.simulate.ghmc import ghmc_steps

            g = self.guard or _NO_GUARD
            st.enthalpy = float(ghmc_steps(
                self.force, self.params, st.x, st.v, st.grad, float(st.enthalpy), float(st.pressure), 1.0 / it.mass,
                it.dt, it.friction, it.kT, int(n_steps), st.rng_state, noise, np.empty((3, st.x.size)), g[0], g[1],
                g[2], self.guard is not None, bool(g[3]), int(g[4]), st.counters,
            ))
            st.step += int(n_steps)
            return st
        st.enthalpy = float(baoab_steps(
            self.force, self.params, st.x, st.v, st.grad, float(st.pressure), 1.0 / it.mass, it.dt, it.friction,
            it.kT, int(n_steps), st.rng_state, noise,
        ))
        st.step += int(n_steps)
        return st

    def kinetic(self, st: LangevinState) -> float:
        return 0.5 * self.integrator.mass * float(st.v @ st.v)


# ----------------------------------------------------------------------------- checkpoints


def save_checkpoint(path, st: LangevinState, meta: dict | None = None) -> None:
    """Write the state (and JSON metadata) to an .npz file, atomically."""
    import os

    tmp = f"{path}.tmp"
    with open(tmp, "wb") as fh:
        np.savez(fh, x=st.x, v=st.v, grad=st.grad, enthalpy=np.float64(st.enthalpy), rng_state=st.rng_state,
                 step=np.int64(st.step), pressure=np.float64(st.pressure), counters=st.counters,
                 meta=np.frombuffer(json.dumps(meta or {}, sort_keys=True).encode(), dtype=np.uint8))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def load_checkpoint(path) -> tuple[LangevinState, dict]:
    with np.load(path) as d:
        st = LangevinState(d["x"].copy(), d["v"].copy(), d["grad"].copy(), float(d["enthalpy"]),
                           d["rng_state"].astype(np.uint64), int(d["step"]), float(d["pressure"]),
                           d["counters"].astype(np.int64) if "counters" in d else np.zeros(3, np.int64))
        meta = json.loads(bytes(d["meta"]).decode() or "{}")
    return st, meta
