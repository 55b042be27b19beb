"""Driving a sampler: a shell system, sampling runs with observables, block errors, resumable checkpoints.

A :class:`ShellSystem` is what the sampler needs of a model: the force kernel
(protocol of :mod:`shellbuckle.simulate.langevin`), its params, the reference
positions, the triangles, and the moduli (kappa, Y, nu, R0) that set the units.
Production systems come from generated/shell3d.py (:mod:`shellbuckle.simulate.model`);
tests/simulate_testmodels.py builds test systems.

Units: R0 = 1 and kappa = 1 in the production systems; Y = gamma, kT = Tbar/sqrt(gamma)
(Eq. eq:barT), p_c(0) = 4 sqrt(gamma) (Eq. eq:pcb).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shellbuckle.simulate.langevin import Integrator, Langevin, LangevinState, load_checkpoint, save_checkpoint


@dataclass
class ShellSystem:
    """A triangulated closed shell with its enthalpy kernel (force protocol of langevin.py)."""

    name: str
    force: object
    params: tuple
    x_ref: np.ndarray  # flat 3N, the stress-free reference
    tris: np.ndarray
    kappa: float = 1.0
    Y: float = 1.0
    nu: float = 1.0 / 3.0
    R0: float = 1.0
    info: dict = field(default_factory=dict)
    hessian_of: object = None  # (x, pressure) -> Hessian; None: central differences of the gradient
    pc_ratio: float = 1.0  # a model's classical p_c/p_c(0) (shell_system(model=...)); 1: the paper's
    n_rigid: int = 6  # rigid zero modes of the Hessian (3, the rotations, for a model that fixes the centre)

    def hessian(self, x, pressure: float):
        """Hessian of the enthalpy at x (from the model, or by central differences of the force kernel)."""
        if self.hessian_of is not None:
            return self.hessian_of(x, pressure)
        from shellbuckle.simulate.spectrum import numerical_hessian

        return numerical_hessian(self.force, self.params, x, pressure)

    @property
    def n_vertices(self) -> int:
        return self.x_ref.size // 3

    @property
    def gamma(self) -> float:
        return self.Y * self.R0**2 / self.kappa

    @property
    def pc0(self) -> float:
        """Classical buckling pressure 4 sqrt(kappa Y)/R0^2 (Eq. eq:pcb)."""
        return 4.0 * math.sqrt(self.kappa * self.Y) / self.R0**2

    @property
    def pc_model(self) -> float:
        """The model's classical buckling pressure pc_ratio p_c(0) (the paper's: p_c(0))."""
        return self.pc0 * self.pc_ratio

    def kT_of_tbar(self, tbar: float) -> float:
        """kB T = Tbar kappa / sqrt(gamma) (Eq. eq:barT)."""
        return tbar * self.kappa / math.sqrt(self.gamma)

    def volume(self, x) -> float:
        p = np.asarray(x, float).reshape(-1, 3)
        a, b, c = p[self.tris[:, 0]], p[self.tris[:, 1]], p[self.tris[:, 2]]
        return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)

    def mean_edge(self) -> float:
        p = self.x_ref.reshape(-1, 3)
        t = self.tris
        return float(np.mean(np.linalg.norm(p[t[:, 0]] - p[t[:, 1]], axis=1)))


def block_error(series, n_blocks: int = 16) -> tuple[float, float]:
    """(mean, standard error) from n_blocks block means (the blocks should exceed the correlation time)."""
    s = np.asarray(series, float)
    nb = min(n_blocks, s.shape[0])
    if nb < 2:
        return float(s.mean()), math.nan
    n = (s.shape[0] // nb) * nb
    means = s[s.shape[0] - n:].reshape(nb, -1, *s.shape[1:]).mean(axis=1)
    return means.mean(axis=0), means.std(axis=0, ddof=1) / math.sqrt(nb)


def integrated_time(series, max_lag=None) -> float:
    """Integrated autocorrelation time in samples (Sokal's window, c = 5)."""
    s = np.asarray(series, float) - np.mean(series)
    n = s.size
    if n < 8 or not np.any(s):
        return math.nan
    f = np.fft.rfft(s, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n]
    acf /= acf[0]
    tau = 1.0
    for m in range(1, max_lag or n):
        tau = 1.0 + 2.0 * acf[1:m + 1].sum()
        if m >= 5 * tau:
            break
    return float(tau)


@dataclass
class Trajectory:
    """Time series of one run, one row per sample."""

    step: np.ndarray
    time: np.ndarray
    pressure: np.ndarray
    enthalpy: np.ndarray
    kinetic: np.ndarray
    volume: np.ndarray
    flm: np.ndarray | None
    meta: dict = field(default_factory=dict)
    final_state: LangevinState | None = None
    stopped: str = ""
    seconds: float = 0.0


def _stack(rows, key):
    return np.array([r[key] for r in rows]) if rows else np.zeros(0)


def sample(
    system: ShellSystem,
    integrator: Integrator,
    n_steps: int,
    sample_every: int,
    seed: int = 0,
    pressure: float | None = 0.0,
    pressure_rate: float = 0.0,
    projector=None,
    x0=None,
    state: LangevinState | None = None,
    checkpoint: str | Path | None = None,
    checkpoint_every: int = 0,
    stop=None,
    progress=None,
    integrity=None,
    meta: dict | None = None,
    on_sample=None,
) -> Trajectory:
    """Run n_steps steps of the integrator's scheme (BAOAB, or GHMC), recording every sample_every steps.

    pressure, pressure_rate: p(t) = pressure + pressure_rate * t (t = step dt), held
    constant within each block of sample_every steps.  state: continue this state (a
    resumed checkpoint) instead of a fresh one from x0 (default the reference) and seed.
    stop(row) -> str: a non-empty reason ends the run after that sample (e.g. collapse).
    checkpoint: written every checkpoint_every steps and at the end.
    integrity: a checks.Integrity: a crumpled mesh ends the run ("crumpled: ..."); the smallest triangle
    area ratio and fold cosine seen are kept in the trajectory's meta.  meta: extra keys of the
    trajectory's (and the checkpoint's) metadata.  on_sample(state): called after every sample (e.g.
    export.FrameWriter).  GHMC: proposals into a mesh Integrity calls crumpled are rejected (the integrity given,
    else the system's), and meta["acceptance"] holds the state's counters (ghmc.py) after every sample.
    """
    if n_steps < 0 or sample_every < 1:
        raise ValueError(f"n_steps = {n_steps}, sample_every = {sample_every}: need n_steps >= 0, sample_every >= 1")
    ghmc = integrator.scheme == "ghmc"
    lg = _sampler(system, integrator, integrity)
    p0 = float(pressure or 0.0)
    if state is None:
        state = lg.start(system.x_ref if x0 is None else x0, seed, p0)
    start_step = state.step
    end = start_step + int(n_steps)
    rows, flm = [], []
    t0 = time.perf_counter()
    reason = ""
    last_ckpt = start_step
    meta = {"seed": seed, "dt": integrator.dt, "kT": integrator.kT, "friction": integrator.friction,
            "mass": integrator.mass, "pressure": p0, "pressure_rate": pressure_rate, "system": system.name,
            "n_vertices": system.n_vertices, "start_step": start_step, **(meta or {})}
    if ghmc:
        meta["integrator"] = "ghmc"
        meta["acceptance"] = state.acceptance()
    if integrity is not None:
        meta["min_area_ratio"], meta["min_fold_cos"] = integrity.measure(state.x)
    while state.step < end:
        n = min(sample_every, end - state.step)
        reason = _advance(lg, system, integrator, state, n, p0, pressure_rate)
        if reason:
            break
        crumpled = _measure(integrity, state, meta)
        if ghmc:
            meta["acceptance"] = state.acceptance()
        row = {"step": state.step, "time": state.step * integrator.dt, "pressure": state.pressure,
               "enthalpy": state.enthalpy, "kinetic": lg.kinetic(state), "volume": system.volume(state.x)}
        rows.append(row)
        if projector is not None:
            flm.append(projector(state.x))
        if on_sample is not None:
            on_sample(state)
        if checkpoint is not None and checkpoint_every and state.step - last_ckpt >= checkpoint_every:
            save_checkpoint(checkpoint, state, meta)
            last_ckpt = state.step
        if progress is not None:
            progress.update(n)
        if crumpled:
            reason = crumpled
            break
        if stop is not None:
            reason = stop(row) or ""
            if reason:
                break
    if checkpoint is not None:
        save_checkpoint(checkpoint, state, meta)
    return Trajectory(
        step=_stack(rows, "step").astype(np.int64), time=_stack(rows, "time"), pressure=_stack(rows, "pressure"),
        enthalpy=_stack(rows, "enthalpy"), kinetic=_stack(rows, "kinetic"), volume=_stack(rows, "volume"),
        flm=np.array(flm) if projector is not None else None, meta=meta, final_state=state, stopped=reason,
        seconds=time.perf_counter() - t0,
    )


def _sampler(system: ShellSystem, integrator: Integrator, integrity) -> Langevin:
    """The sampler; GHMC's guard is Integrity's (the integrity given, else the system's)."""
    if integrator.scheme != "ghmc":
        return Langevin(system.force, system.params, integrator)
    if integrity is None:
        from shellbuckle.simulate.checks import Integrity

        integrity = Integrity(system)
    return Langevin(system.force, system.params, integrator, guard=integrity.guard())


def _advance(lg: Langevin, system: ShellSystem, integrator: Integrator, state: LangevinState, n: int, p0: float,
             pressure_rate: float) -> str:
    """One block of n steps at p(t) = p0 + pressure_rate t, held constant within it; a non-empty reason when the
    run must end (a degenerate mesh, a non-finite enthalpy)."""
    if pressure_rate:
        state.pressure = p0 + pressure_rate * state.step * integrator.dt
        state.enthalpy = float(system.force(state.x, state.grad, state.pressure, system.params))
    try:
        lg.advance(state, n)
    except (ZeroDivisionError, FloatingPointError):  # a triangle or vertex area reached zero
        return "degenerate mesh (a triangle collapsed to zero area)"
    if not np.isfinite(state.enthalpy):
        return "non-finite enthalpy (dt too large or the mesh degenerated)"
    return ""


def _measure(integrity, state: LangevinState, meta: dict) -> str:
    """The mesh's integrity after a block (None: not checked): the smallest triangle area ratio and fold cosine
    seen are kept in meta; returns the crumpled reason ("" while the mesh is fine)."""
    if integrity is None:
        return ""
    ar, fc, why = integrity.assess(state.x)
    meta["min_area_ratio"] = min(meta["min_area_ratio"], ar)
    meta["min_fold_cos"] = min(meta["min_fold_cos"], fc)
    return why


def resume(system: ShellSystem, integrator: Integrator, checkpoint, n_steps: int, sample_every: int, **kw):
    """Continue the run saved in checkpoint for n_steps more steps (same settings)."""
    st, meta = load_checkpoint(checkpoint)
    kw.setdefault("pressure", meta.get("pressure", st.pressure))
    kw.setdefault("pressure_rate", meta.get("pressure_rate", 0.0))
    return sample(system, integrator, n_steps, sample_every, seed=meta.get("seed", 0), state=st,
                  checkpoint=checkpoint, **kw)
