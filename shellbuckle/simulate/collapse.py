"""Collapse pressures by simulation: the T = 0 threshold of the mesh, slow pressure ramps, waiting times.

* :func:`mesh_pc0`: the pressure where the lowest non-rigid Hessian eigenvalue of the
  compressed sphere crosses zero (T = 0 linear buckling of the triangulated model),
  found by the secant method on lambda_min(p).  Simulated p_c(T) are reported over
  this value, which takes out the mesh's discretisation error of p_c(0) to first order.
* :func:`ramp_collapse`: p(t) = p_start + rate t from an equilibrated state at p_start;
  the shell has collapsed when its volume falls ``drop`` (relative) below the
  unbuckled volume at the current pressure, V_ref(p) = V_eq(p_start, T) - |dV/dp|_0 (p - p_start)
  (V_eq measured at the start, the slope from the T = 0 compression): :class:`CollapseCriterion`,
  the one test of every path (also the command line's).  Returns p at the crossing; a run whose
  mesh crumpled (checks.Integrity) is marked ``crumpled``.  A slower ramp lowers p_c when
  collapse is thermally activated.
* :func:`waiting_time`: time to collapse at fixed p (censored at t_max); an
  exponential distribution over seeds means activation (Kramers), a narrow one
  means the state was no longer metastable.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from shellbuckle.simulate.langevin import Integrator
from shellbuckle.simulate.run import ShellSystem, sample
from shellbuckle.simulate.spectrum import minimize_enthalpy


def lowest_internal_eigenvalue(system: ShellSystem, x, pressure: float, n_zero: int = 6) -> float:
    H = system.hessian(x, pressure)
    lam = None
    if hasattr(H, "toarray") and H.shape[0] > 1500:
        from scipy.sparse.linalg import ArpackNoConvergence, eigsh

        # shift-invert just below 0: the 6 rigid zeros and the lowest internal eigenvalues.  k leaves room for a
        # whole near-degenerate l multiplet of the sphere: with k = n_zero + 4 ARPACK did not converge at V = 1002
        # (the lowest internal eigenvalue is several-fold degenerate to 1e-10), and a failure falls back to the dense solver
        try:
            v0 = np.random.default_rng(0).standard_normal(H.shape[0])  # ARPACK's start: fixed, so runs repeat
            lam = eigsh(H.tocsc(), k=n_zero + 20, sigma=-1e-3 * abs(H.diagonal()).max(), which="LM",
                        return_eigenvectors=False, maxiter=5000, v0=v0)
        except ArpackNoConvergence:
            lam = None
    if lam is None:
        H = H.toarray() if hasattr(H, "toarray") else np.asarray(H)
        lam = np.linalg.eigvalsh(0.5 * (H + H.T))
    order = np.argsort(np.abs(lam))
    return float(np.min(lam[np.sort(order[n_zero:])]))


def mesh_pc0(system: ShellSystem, tol: float = 1e-4, max_iter: int = 16, relax: float = 0.9) -> dict:
    """T = 0 buckling pressure of the triangulated model: the root of the lowest internal eigenvalue lambda(p).

    lambda(p) is evaluated only on the stable side (lambda > 0), from below: the root is extrapolated by
    the parabola (the line, at first) through the last three stable points and the next trial goes
    ``relax`` of the way there.  Past the root the unbuckled minimum is a saddle, where L-BFGS takes
    1-2 orders of magnitude longer and ARPACK's shift-invert did not converge (V = 1002: 250 s for one
    evaluation, against 2-3 s below the root), or the minimiser slides into a dimpled minimum whose
    lambda is positive (once at V = 1002: a "root" at 1.053 p_c(0)); a trial that lands there (lambda <= 0,
    or a spread of the radii above 4 times that of the compressed-sphere branch + 1 %: a dimple; a tighter
    test rejected the near-critical minima at gamma = 1e3) is discarded and the step halved.  Each minimisation starts from the previous stable minimum.  Returns the
    extrapolated root, its change in the last iteration (``root_step``) and the last stable lambda.  A model's
    system (shell_system(model=...)) is searched about its classical p_c (system.pc_model) with its rigid zero
    modes (system.n_rigid); ``ratio`` stays over the paper's p_c(0), ``ratio_to_model`` is over p_c(model).
    """
    pc = system.pc_model  # the paper's: pc0 * 1.0, the same number
    stable = []  # (p, lambda, x, radial spread) with lambda > 0, p increasing
    evaluations = 0

    def lam(p, x0):
        nonlocal evaluations
        evaluations += 1
        try:
            x = minimize_enthalpy(system.force, system.params, x0, p)
        except ZeroDivisionError:  # a triangle degenerated in a line search: far past the root
            return -1.0, x0, math.inf
        r = np.linalg.norm(x.reshape(-1, 3) - x.reshape(-1, 3).mean(axis=0), axis=1)
        spread = (r.max() - r.min()) / r.mean()  # grows ~ p on the compressed-sphere branch (mesh anisotropy)
        if stable and spread > 4.0 * stable[0][3] * p / stable[0][0] + 1e-2:
            return -1.0, x, spread  # the minimiser left the spherical branch (a dimple): past the root
        return lowest_internal_eigenvalue(system, x, p, system.n_rigid), x, spread

    def root():
        ps = np.array([q[0] for q in stable[-3:]])
        ls = np.array([q[1] for q in stable[-3:]])
        if ps.size == 3:
            c2, c1, c0 = np.polyfit(ps - ps[-1], ls, 2)
            disc = c1 * c1 - 4.0 * c2 * c0
            if disc >= 0.0 and c2 != 0.0:
                r = [(-c1 + sg * math.sqrt(disc)) / (2.0 * c2) for sg in (1.0, -1.0)]
                r = [v for v in r if v > 0.0]
                if r:
                    return ps[-1] + min(r)
        return ps[-1] - ls[-1] * (ps[-1] - ps[-2]) / (ls[-1] - ls[-2])

    x = system.x_ref
    for p in (0.7 * pc, 0.8 * pc):
        v, x, sp = lam(p, x)
        if v <= 0.0:
            raise RuntimeError(f"mesh_pc0: the compressed sphere is unstable at p = {p / pc:.2f} p_c(0) already")
        stable.append((p, v, x, sp))
    r_old = math.inf
    r = root()
    for _ in range(max_iter):
        if abs(r - r_old) < tol * pc:
            break
        p_last, _, x_last, _ = stable[-1]
        step = relax * (min(r, 1.5 * pc) - p_last)
        for _ in range(6):
            v, x, sp = lam(p_last + step, x_last)
            if v > 0.0:
                stable.append((p_last + step, v, x, sp))
                break
            step *= 0.5  # past the root: closer
        else:
            break
        r_old, r = r, root()
    out = {"pc0_mesh": float(r), "pc0_continuum": pc, "ratio": float(r / pc), "lambda_at_root": float(stable[-1][1]),
           "last_stable_p": float(stable[-1][0]), "root_step": float(abs(r - r_old)), "evaluations": evaluations}
    if "model" in system.info:
        out.update(pc0_continuum=system.pc0, ratio=float(r / system.pc0), ratio_to_model=float(r / pc),
                   pc_model=pc, model=system.info["model"], model_params=system.info["model_params"])
    return out


@dataclass(frozen=True)
class CollapseCriterion:
    """The one collapse test of every path: ramps, waiting times and ``shellbuckle simulate --stop-on-collapse``.

    The shell has collapsed when its volume falls ``drop`` (relative) below the unbuckled volume at the
    current pressure, V_ref(p) = v_eq - slope (p - p_start): v_eq is the *thermal* mean volume measured at
    p_start (the second half of an equilibration there), slope = -dV/dp of the T = 0 unbuckled state.  The
    T = 0 volume is never the reference: at gamma 1e3, Tbar 10 the thermal shell is already 8 % smaller
    (3.818 against 4.153 on V = 642), so a T = 0 reference "collapsed" every such run at once."""

    v_eq: float
    v_std: float
    slope: float
    p_start: float
    drop: float = 0.05

    def v_ref(self, p):
        return self.v_eq - self.slope * (p - self.p_start)

    def __call__(self, row) -> str:
        return "collapse" if row["volume"] < (1.0 - self.drop) * self.v_ref(row["pressure"]) else ""

    def as_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> CollapseCriterion:
        return cls(**{k: float(d[k]) for k in ("v_eq", "v_std", "slope", "p_start", "drop")})


@dataclass
class RampResult:
    """One pressure ramp: p at collapse (units of p_c(0) of the continuum and of the mesh)."""

    tbar: float
    rate: float  # dp/dt in units p_c(0) per time unit
    seed: int
    p_collapse: float | None  # absolute (Y/R0)
    p_ratio: float | None  # p_collapse / p_c(0) (continuum)
    p_ratio_mesh: float | None  # p_collapse / p_c(0) of the mesh
    steps: int
    seconds: float
    V_eq_start: float
    note: str = ""
    steps_dt: float = 0.0
    V_std_start: float = 0.0  # thermal volume std at the start
    p_onset_ratio: float | None = None  # p/p_c(0) of the last sample inside V_ref - 3 sigma (collapse onset)
    p_onset_ratio_mesh: float | None = None
    crumpled: bool = False  # the mesh degenerated (checks.Integrity): not a buckling, flag "collapsed"

    def as_dict(self):
        return asdict(self)


_SLOPES: dict = {}  # (system key, p) -> compression_slope: a deterministic T = 0 computation, once per process


def _slope_key(system: ShellSystem, p: float):
    info = system.info or {}
    keep = tuple(sorted((k, repr(v)) for k, v in info.items()))
    return (system.name, hash(system.x_ref.tobytes()), float(system.kappa), float(system.Y), float(system.nu),
            float(system.R0), keep, float(p))


def compression_slope(system: ShellSystem, p: float) -> float:
    """-dV/dp of the T = 0 unbuckled state at p (finite difference of two minima).

    Cached per process by the system's name, rest shape, moduli and info (which name the kernels, their input hash, the
    model and its parameters) and p: the seeds of a sweep share it (two minimisations, 7 s at 4002 vertices, 38 s
    at 10242), and the cached value is the value computed (the minimiser is deterministic)."""
    key = _slope_key(system, p)
    if key not in _SLOPES:
        dp = 0.01 * system.pc0
        xa = minimize_enthalpy(system.force, system.params, system.x_ref, p)
        xb = minimize_enthalpy(system.force, system.params, xa, p + dp)
        _SLOPES[key] = (system.volume(xa) - system.volume(xb)) / dp
    return _SLOPES[key]


def _integrity(system, integrity):
    from shellbuckle.simulate.checks import Integrity

    return Integrity(system) if integrity is None else integrity


def equilibrate(system: ShellSystem, integrator: Integrator, pressure: float, n_steps: int, seed: int,
                sample_every: int = 50, integrity=None):
    """A thermalised state at fixed pressure, its mean volume and the volume's std over the second half.

    A volume 20 % below the T = 0 minimum's, or a crumpled mesh, raises CollapsedDuringEquilibration
    (its ``crumpled`` says which)."""
    x0 = minimize_enthalpy(system.force, system.params, system.x_ref, pressure)
    tr = sample(system, integrator, n_steps, sample_every, seed=seed, pressure=pressure, x0=x0,
                stop=lambda row: "collapse" if row["volume"] < 0.8 * system.volume(x0) else "",
                integrity=_integrity(system, integrity))
    if tr.stopped:
        from shellbuckle.simulate.checks import stop_is_crumpled

        raise CollapsedDuringEquilibration(f"collapsed while equilibrating at p = {pressure:.6g}: {tr.stopped}",
                                           crumpled=stop_is_crumpled(tr.stopped))
    half = tr.volume[tr.volume.size // 2:]
    return tr.final_state, float(half.mean()), float(half.std())


class CollapsedDuringEquilibration(RuntimeError):
    """The shell collapsed at the starting pressure: p_c(T) lies below it (or its mesh crumpled: ``crumpled``)."""

    def __init__(self, msg: str, crumpled: bool = False):
        super().__init__(msg)
        self.crumpled = crumpled


def thermal_start(system: ShellSystem, integrator: Integrator, p_start: float, equilibration_steps: int, seed: int,
                  drop: float = 0.05, slope: float | None = None, integrity=None):
    """(state at step 0, CollapseCriterion): equilibrate at p_start, the thermal reference volume from it.

    The start of every collapse measurement (ramp_collapse, waiting_time, the command line)."""
    st, V_eq, V_std = equilibrate(system, integrator, p_start, equilibration_steps, seed, integrity=integrity)
    st.step = 0
    slope = compression_slope(system, p_start) if slope is None else slope
    return st, CollapseCriterion(v_eq=V_eq, v_std=V_std, slope=float(slope), p_start=float(p_start), drop=drop)


def ramp_collapse(system: ShellSystem, integrator: Integrator, tbar: float, p_start_ratio: float, rate: float,
                  seed: int, equilibration_steps: int, max_steps: int, drop: float = 0.05, sample_every: int = 20,
                  pc0_mesh: float | None = None, slope: float | None = None) -> RampResult:
    """Collapse pressure of one ramp (module docstring); rate in p_c(0) per time unit."""
    import time

    from shellbuckle.simulate.checks import Integrity, stop_is_crumpled

    t0 = time.perf_counter()
    pc = system.pc0
    p0 = p_start_ratio * pc
    integrity = Integrity(system)
    try:
        st, crit = thermal_start(system, integrator, p0, equilibration_steps, seed, drop, slope, integrity)
    except CollapsedDuringEquilibration as exc:
        return RampResult(tbar=tbar, rate=rate, seed=seed, p_collapse=None, p_ratio=None, p_ratio_mesh=None, steps=0,
                          seconds=time.perf_counter() - t0, V_eq_start=0.0, note=f"{exc}: p_c(T) < p_start",
                          crumpled=exc.crumpled)
    tr = sample(system, integrator, max_steps, sample_every, seed=seed, pressure=p0, pressure_rate=rate * pc,
                state=st, stop=crit, integrity=integrity)
    crumpled = stop_is_crumpled(tr.stopped)
    collapsed = tr.stopped == "collapse" or crumpled
    pcol = float(tr.pressure[-1]) if collapsed and tr.pressure.size else None
    onset = None
    if pcol is not None:
        # the last sample still inside the thermal band V_ref - 3 sigma: where the collapse started
        inside = np.flatnonzero(tr.volume >= crit.v_ref(tr.pressure) - 3.0 * crit.v_std)
        onset = float(tr.pressure[inside[-1]] / pc) if inside.size else float(p0 / pc)
    return RampResult(
        tbar=tbar, rate=rate, seed=seed, p_collapse=pcol, p_ratio=None if pcol is None else pcol / pc,
        p_ratio_mesh=None if (pcol is None or pc0_mesh is None) else pcol / pc0_mesh,
        steps=int(tr.step[-1]) if tr.step.size else 0,
        seconds=time.perf_counter() - t0, V_eq_start=crit.v_eq, V_std_start=crit.v_std, p_onset_ratio=onset,
        p_onset_ratio_mesh=None if (onset is None or pc0_mesh is None) else onset * pc / pc0_mesh,
        note=tr.stopped if tr.stopped != "collapse" else "",
        steps_dt=integrator.dt, crumpled=crumpled,
    )


def waiting_time(system: ShellSystem, integrator: Integrator, p_ratio: float, seed: int, equilibration_ratio: float,
                 equilibration_steps: int, max_steps: int, drop: float = 0.05, sample_every: int = 20,
                 slope: float | None = None) -> float:
    """Time to collapse at fixed p = p_ratio p_c(0) after equilibrating at equilibration_ratio; inf if censored."""
    from shellbuckle.simulate.checks import Integrity, stop_is_crumpled

    pc = system.pc0
    integrity = Integrity(system)
    st, crit = thermal_start(system, integrator, equilibration_ratio * pc, equilibration_steps, seed, drop, slope,
                             integrity)
    st.pressure = p_ratio * pc
    st.enthalpy = float(system.force(st.x, st.grad, st.pressure, system.params))
    tr = sample(system, integrator, max_steps, sample_every, seed=seed, pressure=p_ratio * pc, state=st, stop=crit,
                integrity=integrity)
    if stop_is_crumpled(tr.stopped):
        raise RuntimeError(f"waiting time at p = {p_ratio:g} p_c(0): the mesh crumpled ({tr.stopped}), not a collapse")
    collapsed = tr.stopped == "collapse"
    return float(tr.time[-1]) if collapsed and tr.time.size else (0.0 if collapsed else math.inf)
