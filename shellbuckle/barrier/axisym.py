"""Single-dimple buckling energy barrier F_B(p) of an axisymmetric nonlinear shell.

The shell of Baumgarten & Kierfeld PRE 97, 052801, Eq. (eq:Fdim) -- Hookean
stretching (Y, nu) in the stretches lambda_s, lambda_phi, Helfrich bending
(kappa, spontaneous curvature 1/R0, nu_b = 1), pressure work -p Delta V -- is
discretised along the meridian (derive/axisym.py, kernels in
generated/axisym_shell.py).  Units: energies Y R0^2, lengths R0, pressure Y/R0;
the parameters are gamma = Y R0^2/kappa, nu and p/p_c with p_c = 4 gamma^(-1/2).

The barrier (Sec. III.B): the south pole is fixed, the north pole is pushed in by
the indentation depth zeta (measured from the compressed sphere), and the energy
is minimised at every fixed zeta by Newton's method on the banded Hessian.  The
constrained minimum F(zeta) - F(0) rises, passes a maximum where the reaction
force dF/dzeta vanishes (the force-free saddle = transition state) and falls;
F_B = max_zeta [F(zeta) - F(0)].  The maximum is located as the root of the
reaction force by Brent's method.  The mesh (uniform in s0, ~14 elements per elastic length
R0 gamma^(-1/4)) is doubled to estimate the error.

The model and its solver live in shellbuckle/barrier/meridian.py (re-exported here); this module traces
the barrier branch on them.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.linalg import eig_banded, solve_banded
from scipy.optimize import brentq, minimize_scalar

from shellbuckle.barrier.meridian import (  # noqa: F401  (the model's names, re-exported for callers of axisym)
    BW,
    NewtonFailure,
    NewtonStats,
    Shell,
    _dirichlet,
    _sym_to_general,
    compressed_sphere,
    critical_pressure,
    default_elements,
    elastic_length,
    lowest_eigenvalue,
    model_pc_ratio,
    newton,
    numerical_critical_pressure,
    sphere_radius_estimate,
    uniform_nodes,
)
from shellbuckle.errors import InputError

# ---------------------------------------------------------------------------------
# Barrier by indentation-depth control
# ---------------------------------------------------------------------------------


@dataclass
class SweepResult:
    F_B: float
    zeta_B: float
    zeta: np.ndarray
    F: np.ndarray
    force: np.ndarray
    x_barrier: np.ndarray
    x_sphere: np.ndarray
    R_sphere: float
    E_sphere: float
    n_elements: int
    newton_iterations: int
    solves: int
    seconds: float


class BranchJump(RuntimeError):
    pass


class NoDimpleState(InputError):
    """The pressure is below the shell's dimple onset: on the depth-controlled branch the reaction force f = dF/dzeta
    has left its shallow-dimple regime (where it bends over, concave) and rises again, convex and positive, without
    having vanished.  No force-free state (no dimple, no saddle) lies on the branch: F(zeta) rises monotonically and
    the axisymmetric single-dimple barrier does not exist (F_B infinite on this path).

    The physics: a substrate (k/2) rho^2 resists the inverted cap by ~ k pi R0 d^3/6, which outgrows the pressure
    work ~ p pi R0 d^2/2 at depth d; below an onset pressure the dimple never lowers the enthalpy (the model's
    Pogorelov barrier has the same threshold, at a lower pressure, shellbuckle.barrier.model_pogorelov).  Measured
    onsets: docs/notes/models.md.  Bad input (exit 2): the record's p_ratio lies outside the range with a barrier."""


class _Indenter:
    """Constrained minima E(zeta) on one branch, with state continuation.

    Depth control does not make the constrained minimum unique: a shallow-dimple branch
    and deeper (or wrinkled) branches coexist at the same zeta, and a large continuation
    step lands on another branch.  A step is accepted only if the result is a minimum
    (positive definite Hessian) and its energy change agrees with the trapezoidal
    integral of the reaction force, int f dzeta, from the nearest accepted state."""

    def __init__(self, shell: Shell, x_sphere, E_sphere, stats, tol):
        self.shell, self.stats, self.tol = shell, stats, tol
        self.z_top = float(x_sphere[1])
        self.E0 = E_sphere
        self.fixed = shell.fixed_dofs(True)
        self.accepted = {0.0: (0.0, 0.0, x_sphere.copy())}
        self.switches = 0

    def _neighbours(self, zeta):
        zs = sorted(self.accepted, key=lambda z: abs(z - zeta))
        return zs[:2]

    def _switch_branch(self, x, zeta):
        """Newton stopped on a constrained saddle (past a bifurcation of the branch it followed):
        push along the unstable eigenvector both ways, minimise, keep the lower minimum."""
        _, g, ab = self.shell.egh(x)
        _, abf = _dirichlet(g, ab, self.fixed, diag=1e3 * float(np.max(ab[BW])))
        w = eig_banded(abf, lower=False, eigvals_only=True, select="i", select_range=(0, 1))
        # eigenvector by inverse iteration (eig_banded's vectors cost O(n^2))
        sigma = w[0] - 0.01 * abs(w[1] - w[0])
        a = _sym_to_general(abf)
        a[BW] -= sigma
        v = np.random.default_rng(0).standard_normal(x.size)
        for _ in range(4):
            v = solve_banded((BW, BW), a, v)
            v /= np.max(np.abs(v))
        v[self.fixed] = 0.0
        best = None
        for sign in (1.0, -1.0):
            try:
                xn, En, gn = newton(self.shell, x + sign * 0.05 * zeta * v, self.fixed, mode="min",
                                    stats=self.stats, tol=self.tol)
            except NewtonFailure:
                continue
            if self.stats.last_pd and (best is None or En < best[1]):
                best = (xn, En, gn)
        if best is None:
            raise BranchJump(f"zeta = {zeta}: no constrained minimum next to the saddle (eigenvalue {w[0]:.3e})")
        self.switches += 1
        return best

    def solve(self, zeta, consistency=0.05):
        if zeta in self.accepted:
            return self.accepted[zeta]
        nb = self._neighbours(zeta)
        z1 = nb[0]
        F1, f1, x1 = self.accepted[z1]
        if len(nb) == 1:
            # first step off the sphere: a smooth indentation on the elastic length, not a kink at the pole
            x = x1.copy()
            x[1::2] -= (zeta - z1) * np.exp(-((self.shell.s0 / (2 * elastic_length(self.shell.gamma))) ** 2))
        else:
            z2 = nb[1]
            x2 = self.accepted[z2][2]
            w = max(min((zeta - z1) / (z2 - z1), 1.5), -1.5)
            x = x1 + w * (x2 - x1)
        x[1] = self.z_top - zeta
        x, E, g = newton(self.shell, x, self.fixed, mode="min", stats=self.stats, tol=self.tol)
        if not self.stats.last_pd:
            x, E, g = self._switch_branch(x, zeta)
        F, f = E - self.E0, -float(g[1])  # dF/dzeta at the constrained minimum (z_north = z_top - zeta)
        dF = F - F1
        trap = 0.5 * (f + f1) * (zeta - z1)
        fscale = max(abs(f), abs(f1), max(abs(v[1]) for v in self.accepted.values()))
        if abs(dF - trap) > consistency * fscale * abs(zeta - z1) + 1e-13 * abs(self.E0):
            raise BranchJump(f"zeta = {zeta}: energy change {dF:.4e} != int f dzeta {trap:.4e}")
        self.accepted[zeta] = (F, f, x)
        return F, f, x


CONVEX_RISE_STEPS = 3  # consecutive increasing positive force slopes (f convex and rising) that end the search


def no_dimple_state(zeta, force, steps: int = CONVEX_RISE_STEPS) -> int | None:
    """Index of the state at which the force f(zeta) (the accepted continuation states, zeta increasing) is seen to
    rise convexly after its shallow-dimple regime without a zero, else None (see :class:`NoDimpleState`).

    The shallow-dimple regime is where the force's slope s = df/dzeta falls (f bends over); it is over when s has
    risen ``steps`` times in a row with s > 0 and f > 0.  The paper's shell never meets this before its zero (past
    its maximum f falls, s < 0); its deep, whole-sphere regime (p/p_c < gamma^(-1/4)) may, and has no dimple either."""
    z, f = np.asarray(zeta, float), np.asarray(force, float)
    if z.size < steps + 3:
        return None
    s = np.diff(f) / np.diff(z)
    bent = False
    rise = 0
    for i in range(1, s.size):
        if s[i] < s[i - 1]:
            bent, rise = True, 0
        elif bent and s[i] > 0 and f[i + 1] > 0:
            rise += 1
            if rise >= steps:
                return i + 1
        else:
            rise = 0
    return None


def _forward(ind: _Indenter, zeta_step: float, zeta_max: float):
    """Accepted continuation states (zeta, f) forward in zeta from the sphere: a failed step (NewtonFailure,
    BranchJump) is halved (down to 1e-6 zeta_step, then re-raised), an easy one (<= 4 Newton iterations) grows by
    1.3 up to 3 zeta_step; RuntimeError past zeta_max (F still rises)."""
    shell, stats = ind.shell, ind.stats
    zeta, step, max_step = 0.0, zeta_step, 3 * zeta_step
    while True:
        zn = zeta + step
        if zn > zeta_max:
            raise RuntimeError(f"no barrier maximum found up to zeta = {zeta_max} (gamma={shell.gamma}, p={shell.p}): "
                               "F(zeta) still rises; below the unbuckling pressure there is no dimple state (a "
                               "tension raises it by tau p_c(0), a substrate's d^3 cost too: docs/notes/models.md)")
        try:
            it0 = stats.iterations
            _, f, _ = ind.solve(zn)
            nit = stats.iterations - it0
        except (NewtonFailure, BranchJump):
            step *= 0.5
            if step < 1e-6 * zeta_step:
                raise
            continue
        yield zn, f
        zeta = zn
        if nit <= 4:
            step = min(1.3 * step, max_step)


def _states(ind: _Indenter):
    zs = sorted(ind.accepted)
    return zs, [ind.accepted[z][1] for z in zs]


def _no_dimple_error(shell: Shell, zs, fs, stop: int) -> NoDimpleState:
    i = int(np.argmin(np.diff(fs[:stop + 1]) / np.diff(zs[:stop + 1])))  # the slope's minimum (the bend)
    j = i + int(np.argmin(fs[i:stop + 1]))  # the force's smallest value past its bend
    return NoDimpleState(
        f"no dimple state at p = {shell.p / critical_pressure(shell.gamma):.6g} p_c(0) (gamma = {shell.gamma:g}, "
        f"nu = {shell.nu:g}, {shell.n_nodes - 1} elements): past its shallow-dimple bend (zeta = {zs[i]:.4g} R0) "
        f"the reaction force keeps a positive minimum f = {fs[j]:.4g} Y R0 at zeta = {zs[j]:.4g} R0 and rises "
        f"convexly (f = {fs[stop]:.4g} at zeta = {zs[stop]:.4g}): F(zeta) has no maximum, there is no "
        "axisymmetric barrier")


def _indenter(shell: Shell, tol: float | None):
    stats = NewtonStats()
    tol = tol if tol is not None else 1e-13 * shell.gamma**-1.5
    xs, Es, _ = compressed_sphere(shell, stats=stats)
    return _Indenter(shell, xs, Es, stats, tol), xs, Es


def sweep_barrier(shell: Shell, zeta_step: float, zeta_max: float = 1.6, xtol: float = 1e-10,
                  tol: float | None = None) -> SweepResult:
    """F(zeta) - F(0) by continuation in zeta along the shallow-dimple branch until the
    reaction force changes sign, then Brent's method on the force for zeta_B, F_B.  NoDimpleState if the force
    rises convexly after its bend without a zero (:func:`no_dimple_state`)."""
    t0 = time.perf_counter()
    ind, xs, Es = _indenter(shell, tol)
    R = 0.5 * (xs[1] - xs[-1])
    zeta = 0.0
    for zn, f in _forward(ind, zeta_step, zeta_max):
        if f < 0:
            lo, hi = zeta, zn
            break
        zeta = zn
        zs, fs = _states(ind)
        stop = no_dimple_state(zs, fs)
        if stop is not None:
            raise _no_dimple_error(shell, zs, fs, stop)
    zeta_B = brentq(lambda z: ind.solve(z)[1], lo, hi, xtol=xtol * hi, rtol=1e-13)
    FB, _, xB = ind.solve(zeta_B)
    items = sorted((z, v[0], v[1]) for z, v in ind.accepted.items())
    z, F, f = (np.array(a) for a in zip(*items))
    return SweepResult(FB, zeta_B, z, F, f, xB, xs, R, Es, shell.n_nodes - 1,
                       ind.stats.iterations, ind.stats.solves, time.perf_counter() - t0)


def force_minimum(shell: Shell, zeta_step: float, zeta_max: float = 1.6, tol: float | None = None):
    """(f_min, zeta_min): the reaction force's local minimum past its shallow-dimple bend on the depth-controlled
    branch (the sweep runs through a zero of f, if any, to the minimum), refined by Brent's minimisation on the
    sampled bracket.  f_min < 0: a barrier and a dimple state exist; f_min > 0: neither.  None where f has no local
    minimum before it rises convexly (far below the dimple onset)."""
    ind, _, _ = _indenter(shell, tol)
    for _ in _forward(ind, zeta_step, zeta_max):
        zs, fs = _states(ind)
        if len(fs) >= 3 and fs[-2] < fs[-3] and fs[-2] <= fs[-1]:
            res = minimize_scalar(lambda z: ind.solve(z)[1], bracket=(zs[-3], zs[-2], zs[-1]),
                                  method="brent", tol=1e-8)
            return float(res.fun), float(res.x)
        if no_dimple_state(zs, fs) is not None:
            return None
    return None


def dimple_onset(gamma: float, nu: float, model=None, model_params=None, bracket=(0.5, 0.99),
                 n_nodes: int | None = None, xtol: float = 1e-6) -> dict:
    """The shell's dimple onset: the p/p_c(model) where the reaction force's minimum past its bend touches zero
    (below it the axisymmetric shell has no dimple state and no barrier, NoDimpleState; above it a saddle and a
    dimple state are born in a fold).  Brent's method on f_min(p) (:func:`force_minimum`) inside ``bracket``, first
    narrowed by halving where f has no minimum.  Returns p_on/p_c(model), p_on/p_c(0), zeta at the touching point,
    the mesh and the cost."""
    t0 = time.perf_counter()
    n_nodes = n_nodes or default_elements(gamma)
    ratio = model_pc_ratio(model, model_params)
    pc = critical_pressure(gamma) * ratio
    calls = []

    def fmin(y):
        sh = Shell(gamma, nu, y * pc, uniform_nodes(n_nodes), model, model_params)
        out = force_minimum(sh, zeta_step=min(pogorelov_zeta_estimate(gamma, y), 1.0) / 25)
        calls.append((y, out))
        return out

    lo, hi = bracket
    if fmin(hi) is None or calls[-1][1][0] >= 0:
        raise ValueError(f"no barrier at p/p_c(model) = {hi} (gamma = {gamma:g}): the bracket's top must have one")
    while True:
        out = fmin(lo)
        if out is not None and out[0] > 0:
            break
        if out is not None:
            hi = lo  # a barrier already: the onset is lower
            lo = 0.5 * lo
        else:
            lo = 0.5 * (lo + hi)  # no minimum yet (far below the onset): closer
        if hi - lo < xtol:
            raise ValueError(f"no pressure with a positive force minimum below {hi} (gamma = {gamma:g})")
    y = brentq(lambda v: fmin(v)[0], lo, hi, xtol=xtol)
    _, z = fmin(y)
    return {"p_on_over_p_c_model": y, "p_on_over_p_c": y * ratio, "zeta_on": z, "gamma": gamma, "nu": nu,
            "n_elements": n_nodes, "model": model, "model_params": model_params, "evaluations": len(calls),
            "seconds": time.perf_counter() - t0}


def pogorelov_zeta_estimate(gamma: float, p_ratio: float) -> float:
    """Rough barrier indentation ~ 0.8 gamma^(-1/2) (p/p_c)^(-2) R0 (Pogorelov scaling), for meshing."""
    return 0.8 * gamma**-0.5 * p_ratio**-2


@dataclass
class BarrierResult:
    """Single-dimple energy barrier F_B (units Y R0^2) at depth zeta_B (units R0)."""

    gamma: float
    nu: float
    p_ratio: float
    F_B_over_YR2: float
    zeta_B_over_R0: float
    error_estimate: float  # absolute, units Y R0^2 (Richardson estimate of the error of F_B)
    F_B_richardson: float
    F_B_coarse: float
    zeta_B_coarse: float
    n_elements: int  # fine mesh
    R_sphere: float
    zeta: list = field(repr=False)
    F: list = field(repr=False)
    force: list = field(repr=False)
    s0: list = field(repr=False)
    r_barrier: list = field(repr=False)
    z_barrier: list = field(repr=False)
    seconds: float = 0.0
    newton_iterations: int = 0
    linear_solves: int = 0
    model: str | None = None  # with a model: its name, its parameters and p_c(model)/p_c(0) (p_ratio's unit)
    model_params: dict | None = None
    p_c_model_over_p_c: float | None = None

    def to_json(self, full=False) -> dict:
        d = asdict(self)
        if self.model is None:  # the paper's record, as it was
            for k in ("model", "model_params", "p_c_model_over_p_c"):
                d.pop(k)
        if not full:
            for k in ("zeta", "F", "force", "s0", "r_barrier", "z_barrier"):
                d.pop(k)
        return d


def barrier(gamma: float, nu: float, p_ratio: float, n_nodes: int | None = None, refine: bool = True,
            zeta_estimate: float | None = None, model=None, model_params=None) -> BarrierResult:
    """Single-dimple barrier F_B/(Y R0^2) at gamma = Y R0^2/kappa, nu and p/p_c (p_c = 4 sqrt(Y kappa)/R0^2).

    Sweeps the indentation depth on a uniform mesh of ``n_nodes`` elements (default
    :func:`default_elements`) and, with refine=True, on 2 n_nodes.  F_B is the fine value;
    error_estimate = |F_2n - F_n|/3 is the Richardson estimate of its error (the scheme is
    second order, checked in docs/notes/axisym-barrier.md) and F_B_richardson the extrapolation.
    With ``model`` (a name or folder) and ``model_params``: the shell carries the model's surface energy
    (meridian.Shell) and p_ratio is p/p_c(model) with the model's classical p_c (its kernel's double zero)."""
    from shellbuckle import params

    gamma = params.check("barrier_gamma", gamma, "gamma")
    nu = params.check("nu", nu)
    p_ratio = params.check("barrier_p_ratio", p_ratio, "p_ratio")
    n_nodes = params.check("barrier_nodes", n_nodes or default_elements(gamma), "n_nodes")
    t0 = time.perf_counter()
    ratio = model_pc_ratio(model, model_params)
    p = p_ratio * critical_pressure(gamma) * ratio
    zest = min(zeta_estimate or pogorelov_zeta_estimate(gamma, p_ratio), 1.0)
    sh1 = Shell(gamma, nu, p, uniform_nodes(n_nodes), model, model_params)
    try:
        r1 = sweep_barrier(sh1, zeta_step=zest / 25)
    except NoDimpleState as exc:
        raise NoDimpleState(f"p_ratio = {p_ratio:g}: {exc}; a barrier needs p_ratio above the shell's dimple onset "
                            "(the paper's shell: well above gamma^(-1/4); a substrate: its onset, "
                            "axisym.dimple_onset, docs/notes/models.md)") from None
    runs = [r1]
    if refine:
        sh2 = Shell(gamma, nu, p, uniform_nodes(2 * n_nodes), model, model_params)
        r2 = sweep_barrier(sh2, zeta_step=r1.zeta_B / 20)
        runs.append(r2)
        fine, fine_shell = r2, sh2
        err = abs(r2.F_B - r1.F_B) / 3.0
        rich = r2.F_B + (r2.F_B - r1.F_B) / 3.0
    else:
        fine, fine_shell, err, rich = r1, sh1, float("nan"), float("nan")
    return BarrierResult(
        gamma=gamma, nu=nu, p_ratio=p_ratio,
        F_B_over_YR2=fine.F_B, zeta_B_over_R0=fine.zeta_B, error_estimate=err, F_B_richardson=rich,
        F_B_coarse=r1.F_B, zeta_B_coarse=r1.zeta_B, n_elements=fine.n_elements,
        R_sphere=fine.R_sphere,
        zeta=fine.zeta.tolist(), F=fine.F.tolist(), force=fine.force.tolist(),
        s0=fine_shell.s0.tolist(), r_barrier=fine.x_barrier[0::2].tolist(), z_barrier=fine.x_barrier[1::2].tolist(),
        seconds=time.perf_counter() - t0,
        newton_iterations=sum(r.newton_iterations for r in runs),
        linear_solves=sum(r.solves for r in runs),
        **({} if model is None else {"model": sh1.model_name, "model_params": sh1.model_resolved,
                                     "p_c_model_over_p_c": ratio}),
    )
