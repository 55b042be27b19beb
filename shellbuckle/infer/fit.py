"""Weighted least squares with bounds, the covariance from the Jacobian, chi^2, p-value, degenerate directions.

The fit works in internal coordinates t: ln(theta) for positive parameters (kappa, Y, E, h), theta itself
for signed ones (sigma), so that a bound theta > 0 never binds and the Fisher matrix F = J^T J (J = d r/d t,
r = (model - data)/error) is in relative units for the moduli.  With the errors taken as known standard
deviations (lmfit's scale_covar=False, scipy's absolute_sigma=True) the covariance is F^-1, mapped to theta
by the delta method; chi^2 is tested against dof = n - k.  A fit whose p-value is below P_THRESHOLD is
flagged ``no_fit`` (the command exits 5): no parameter set of the model describes the data within its errors.

Degenerate directions: the eigenvectors of F; a direction whose standard deviation 1/sqrt(lambda) exceeds
DEGENERATE (1: not determined to a factor e in the moduli) is reported as unidentified and flagged
``degenerate``, the parameters' own errors then being meaningless beyond "large".

Posterior: "laplace" (default) is the Gaussian N(t_hat, F^-1) in the internal coordinates, i.e. log-normal
moduli: exact for a model linear in t, and costs no model evaluations beyond the Jacobian (each costs one flow
per mode).  "emcee" (the `infer` extra) samples the likelihood with flat priors in t inside the bounds
(log-uniform moduli), with a seeded generator, for when the Laplace approximation is in doubt (degenerate or
strongly curved directions); the summary then gives the posterior medians and 16-84 % intervals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from shellbuckle import validity as _validity
from shellbuckle.errors import InputError, NumericalError

P_THRESHOLD = 1e-3
DEGENERATE = 1.0
# the fit's flags -> exit code (None: informative); kept here, beside the fit that sets them, since they are
# the flags of a fit are the project's (shellbuckle.validity.FLAGS): (exit code or None, meaning)
FIT_FLAGS = ("no_fit", "solver_untrusted", "degenerate")
FLAGS = {f: (_validity.FLAGS[f].exit_code, _validity.FLAGS[f].doc) for f in FIT_FLAGS}


def exit_code(flags, best_effort: bool = False) -> int:
    """0, or the exit code of the first untrusted flag (5) unless best_effort."""
    codes = [FLAGS[f][0] for f in flags if FLAGS.get(f, (None,))[0] is not None]
    return 0 if not codes or best_effort else min(codes)


@dataclass(frozen=True)
class Parameter:
    """A fitted parameter: name, starting value, bounds (in theta), log (fit ln theta), unit (for the report)."""

    name: str
    value: float
    lower: float = -math.inf
    upper: float = math.inf
    log: bool = True
    unit: str = ""

    def to_t(self, theta):
        return math.log(theta) if self.log else float(theta)

    def from_t(self, t):
        return (math.exp(t) if t < 709.0 else math.inf) if self.log else float(t)


@dataclass
class FitResult:
    """A fit: ``estimates`` {name: value}, ``errors`` {name: standard error}, ``covariance`` (k x k, in the
    order of ``names``), ``correlation``, ``chi2``, ``dof``, ``pvalue``, ``flags``, ``directions`` (Fisher
    eigen-decomposition), ``posterior`` (summary), and ``predict(x)`` (the fitted model at the data's abscissa
    kind: l or q for a spectrum, (R0, T) for buckling)."""

    names: list
    estimates: dict
    errors: dict
    covariance: np.ndarray
    correlation: np.ndarray
    chi2: float
    dof: int
    pvalue: float
    flags: list
    directions: list
    theory: str
    kind: str
    data: dict = field(default_factory=dict)
    fitted: np.ndarray | None = None
    posterior: dict = field(default_factory=dict)
    jacobian: str = ""
    notes: list = field(default_factory=list)
    units: dict = field(default_factory=dict)
    _predict: object = None

    def predict(self, x, theta: dict | None = None):
        """The model at x (the data's abscissa: q for a spectrum, the conditions for buckling) with the estimates,
        or with ``theta`` {name: value}; a scalar x gives a scalar."""
        xa = np.asarray(x, float)
        out = np.asarray(self._predict(np.atleast_1d(xa), dict(self.estimates if theta is None else theta)))
        return float(out.reshape(-1)[0]) if xa.ndim == 0 and out.size == 1 else out

    @property
    def trusted(self) -> bool:
        return exit_code(self.flags) == 0

    def as_dict(self) -> dict:
        return {"kind": self.kind, "theory": self.theory, "names": list(self.names),
                "estimates": self.estimates, "errors": self.errors,
                "covariance": self.covariance.tolist(), "correlation": self.correlation.tolist(),
                "chi2": self.chi2, "dof": self.dof, "pvalue": self.pvalue, "p_threshold": P_THRESHOLD,
                "flags": list(self.flags), "trusted": self.trusted, "directions": self.directions,
                "posterior": self.posterior, "jacobian": self.jacobian, "notes": list(self.notes),
                "units": self.units, "data": {k: np.asarray(v).tolist() for k, v in self.data.items()},
                "fitted": None if self.fitted is None else np.asarray(self.fitted).tolist()}


def check_count(n: int, params: list, source: str) -> None:
    """At least k + 1 points for k parameters (one degree of freedom for the chi^2 test)."""
    if n < len(params) + 1:
        raise InputError(f"{source}: too few points: {n} for {len(params)} parameters "
                         f"({', '.join(p.name for p in params)}); need at least {len(params) + 1} "
                         "(one degree of freedom for the chi^2 test)")


def least_squares(residuals, jacobian, params: list, max_nfev: int = 200):
    """Minimise |r(t)|^2 over t in the bounds.  residuals(theta) -> r; jacobian(theta) -> dr/dt (n x k).

    Returns (theta_hat, r, J) at the optimum."""
    from scipy.optimize import least_squares as _ls

    t0 = np.array([p.to_t(p.value) for p in params])
    lo = np.array([p.to_t(p.lower) if not (p.log and p.lower <= 0) else -np.inf for p in params])
    hi = np.array([p.to_t(p.upper) for p in params])

    def theta(t):
        return [p.from_t(v) for p, v in zip(params, t)]

    res = _ls(lambda t: residuals(theta(t)), t0, jac=lambda t: jacobian(theta(t)), bounds=(lo, hi),
              method="trf", x_scale="jac", max_nfev=max_nfev, xtol=1e-12, ftol=1e-12, gtol=1e-12)
    if res.status <= 0 or not np.all(np.isfinite(res.fun)):
        raise NumericalError(f"the fit did not converge ({res.message}); try other starting values (--start)")
    th = theta(res.x)
    return th, residuals(th), jacobian(th)


def summarize(params: list, theta: list, r: np.ndarray, J: np.ndarray) -> dict:
    """Covariance, correlation, chi^2, p-value, Fisher directions and flags at the optimum (module docstring)."""
    from scipy.stats import chi2 as _chi2

    names = [p.name for p in params]
    n, k = J.shape
    F = J.T @ J
    lam, V = np.linalg.eigh(F)
    with np.errstate(divide="ignore"):
        sd_dir = np.where(lam > 0, 1.0 / np.sqrt(np.maximum(lam, 1e-300)), np.inf)
    cov_t = np.linalg.pinv(F, rcond=1e-15)
    scale = np.array([th if p.log else 1.0 for p, th in zip(params, theta)])  # d theta/d t
    cov = cov_t * np.outer(scale, scale)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    d = np.sqrt(np.maximum(np.diag(cov_t), 1e-300))
    corr = cov_t / np.outer(d, d)
    chi2 = float(r @ r)
    dof = n - k
    pvalue = float(_chi2.sf(chi2, dof))
    flags = []
    if pvalue < P_THRESHOLD:
        flags.append("no_fit")
    directions = []
    for j in np.argsort(lam):
        v = V[:, j] * np.sign(V[np.argmax(np.abs(V[:, j])), j])
        unidentified = bool(sd_dir[j] > DEGENERATE)
        directions.append({"vector": {nm: float(c) for nm, c in zip(names, v)},
                           "coordinates": ["ln " + p.name if p.log else p.name for p in params],
                           "eigenvalue": float(lam[j]), "sd": float(sd_dir[j]), "unidentified": unidentified})
    if any(dd["unidentified"] for dd in directions):
        flags.append("degenerate")
    return {"names": names, "estimates": dict(zip(names, map(float, theta))), "errors": dict(zip(names, map(float, se))),
            "covariance": cov, "correlation": corr, "chi2": chi2, "dof": dof, "pvalue": pvalue, "flags": flags,
            "directions": directions, "cov_t": cov_t}


def laplace(params: list, theta: list, cov_t: np.ndarray) -> dict:
    """The Laplace posterior's medians and 16-84 % intervals (log-normal for log parameters)."""
    out = {"method": "laplace"}
    for i, (p, th) in enumerate(zip(params, theta)):
        s = math.sqrt(max(cov_t[i, i], 0.0))
        t = p.to_t(th)
        out[p.name] = {"median": th, "lo": p.from_t(t - s), "hi": p.from_t(t + s)}
    return out


def emcee_posterior(residuals, params: list, theta: list, cov_t: np.ndarray, seed: int, steps: int = 300,
                    walkers: int = 0) -> dict:
    """Posterior by emcee (flat priors in t inside the bounds), started in a small ball of the Laplace
    posterior; ``seed`` makes it reproducible.  Summary: medians and 16-84 % intervals, acceptance."""
    try:
        import emcee
    except ImportError:
        raise InputError("posterior 'emcee' needs emcee: pip install 'shellbuckle[infer]' "
                         "(or use the Laplace posterior, the default)") from None
    k = len(params)
    walkers = walkers or max(4 * k, 8)
    t_hat = np.array([p.to_t(v) for p, v in zip(params, theta)])
    lo = np.array([p.to_t(p.lower) if not (p.log and p.lower <= 0) else -np.inf for p in params])
    hi = np.array([p.to_t(p.upper) for p in params])

    def logp(t):
        if np.any(t <= lo) or np.any(t >= hi):
            return -np.inf
        r = residuals([p.from_t(v) for p, v in zip(params, t)])
        return -0.5 * float(r @ r) if np.all(np.isfinite(r)) else -np.inf

    rng = np.random.default_rng(seed)
    L = np.linalg.cholesky(cov_t + 1e-300 * np.eye(k)) if np.all(np.linalg.eigvalsh(cov_t) > 0) else np.eye(k) * 1e-3
    start = t_hat + 0.1 * (rng.standard_normal((walkers, k)) @ L.T)
    sampler = emcee.EnsembleSampler(walkers, k, logp)
    sampler.random_state = np.random.RandomState(seed).get_state()  # emcee's own proposals: seeded as well
    sampler.run_mcmc(start, steps, progress=False)
    chain = sampler.get_chain(discard=steps // 3, flat=True)
    out = {"method": "emcee", "seed": int(seed), "walkers": walkers, "steps": steps,
           "acceptance": float(np.mean(sampler.acceptance_fraction))}
    for i, p in enumerate(params):
        q16, q50, q84 = np.percentile(chain[:, i], [16, 50, 84])
        out[p.name] = {"median": p.from_t(q50), "lo": p.from_t(q16), "hi": p.from_t(q84)}
    return out
