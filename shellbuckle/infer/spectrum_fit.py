"""`sb.infer.spectrum`: kappa, Y (and sigma) from a fluctuation spectrum <f_lm^2>(l), bare or renormalized.

The model of the spectrum and the modes it excludes: shellbuckle/infer/spectrum_model.py.  The file format and
its checks: shellbuckle/infer/data.py; the fit, covariance, chi^2 and flags: shellbuckle/infer/fit.py.

Spectrum file columns: ``l`` (mode degree) or ``q`` (flat wave number sqrt(l(l+1))/R0, [1/length]);
``u2`` (<f_lm^2> averaged over m, [length^2]) with ``u2_err``, or ``u2_over_R0sq`` with ``u2_over_R0sq_err``
(the normalised form <f_lm^2>/R0^2, dimensionless); optional ``response``: a known factor per mode that
multiplies the model (an instrument's or a mesh's transfer function, e.g. the sampler's harmonic spectrum over
the continuum kernel's, research/infer_spectra.py; default 1).  Conditions (header or arguments): ``kT`` [energy] or
``temperature`` [K] (units only), ``R0`` [length], ``pressure`` (bare p, [pressure], default 0), ``nu`` (default
1/3; only the sphere kernel uses it).  Other columns are ignored.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shellbuckle.errors import InputError
from shellbuckle.infer import data as _d
from shellbuckle.infer import fit as _fit
from shellbuckle.infer.spectrum_model import SpectrumModel, ell_of_q, q_of_ell

MODELS = ("paper", "tension")
LMIN = 3  # both theories fit the same modes by default: l = 2 lies beyond the flow's end (spectrum_model.py)


@dataclass
class SpectrumData:
    """A measured spectrum in one system of units (SI when the file has units, else the file's own)."""

    ell: np.ndarray
    u2: np.ndarray
    err: np.ndarray
    kT: float
    R0: float
    p: float
    nu: float
    si: bool
    source: str
    dropped: list
    response: np.ndarray | None = None

    def subset(self, keep):
        r = None if self.response is None else self.response[keep]
        return SpectrumData(self.ell[keep], self.u2[keep], self.err[keep], self.kT, self.R0, self.p, self.nu, self.si,
                            self.source, self.dropped, r)

    @property
    def q(self):
        return q_of_ell(self.ell, self.R0)


def read(path, kT=None, temperature=None, R0=None, pressure=None, nu=None, lmin=None, lmax=None) -> SpectrumData:
    """A spectrum file (module docstring) as SpectrumData; arguments override the header (numbers in the file's
    system, or strings with units).  Modes l <= 1 and those outside [lmin, lmax] (lmin default LMIN = 3) are
    dropped and listed in the notes."""
    t = _d.read_table(path)
    src = t.source
    xcol = _d.require(t, "l", "q", what="the mode degree l or the wave number q")
    ycol = _d.require(t, "u2", "u2_over_R0sq", what="the mode variance <f_lm^2> or <f_lm^2>/R0^2")
    ecol = _d.require(t, ycol + "_err", "err", what=f"the standard error of {ycol}")
    dims = [c for c in ("R0", "kT", "temperature", "pressure", "q") if c in t.header or c in t.columns]
    if ycol == "u2":
        dims += ["u2", ecol]
    si = _d.one_system(t, dims) or any(isinstance(v, str) and len(v.split()) > 1 for v in (kT, temperature, R0,
                                                                                            pressure))
    R0v = _d.condition(t, "R0", "length", R0, si=si)
    if kT is None and temperature is None and "kT" not in t.header and "temperature" in t.header:
        kTv = _d.K_B * _d.condition(t, "temperature", "temperature", None, si=si)
    elif temperature is not None:
        kTv = _d.K_B * _d.condition(t, "temperature", "temperature", temperature, si=True)
    else:
        kTv = _d.condition(t, "kT", "energy", kT, si=si)
    if not si and kT is None and "kT" not in t.header:
        raise InputError(f"{src}: kT: a temperature needs units (the file has none); give kT in the file's system")
    pv = _d.condition(t, "pressure", "pressure", pressure, default=0.0, si=si)
    nuv = _d.condition(t, "nu", "dimensionless", nu, default=1.0 / 3.0, si=si)
    for name, v in (("R0", R0v), ("kT", kTv)):
        if not v > 0:
            raise InputError(f"{src}: {name} = {v!r}: must be > 0")
    xu, x = t.columns[xcol]
    if xcol == "q":
        ell = ell_of_q(_d.positive("q", _d.convert(1.0, xu, "inverse_length", f"{src}: q") * x, src), R0v)
    else:
        ell = x
        if np.any(np.abs(ell - np.round(ell)) > 1e-9) or np.any(ell < 0):
            raise InputError(f"{src}: column 'l' must hold whole numbers >= 0 (mode degrees)")
    kind = "area" if ycol == "u2" else "dimensionless"
    yu, y = t.columns[ycol]
    eu, e = t.columns[ecol]
    y = _d.positive(ycol, y * _d.convert(1.0, yu, kind, f"{src}: {ycol}"), src)
    e = _d.positive(ecol, e * _d.convert(1.0, eu, kind, f"{src}: {ecol}"), src)
    if ycol == "u2_over_R0sq":
        y, e = y * R0v**2, e * R0v**2
    keep = ell > 1.0 + 1e-9
    dropped = [f"l = {v:g} (l = 0 breathing, l = 1 translation: not fluctuation modes of D)" for v in ell[~keep]]
    lo, hi = (lmin if lmin is not None else LMIN), (lmax if lmax is not None else np.inf)
    inside = (ell >= lo - 1e-9) & (ell <= hi + 1e-9)
    dropped += [f"l = {v:g} (outside --lmin/--lmax)" for v in ell[keep & ~inside]]
    keep &= inside
    resp = _d.positive("response", t.columns["response"][1], src) if "response" in t.columns else None
    return SpectrumData(ell, y, e, kTv, R0v, pv, nuv, si, src, dropped, resp).subset(keep)


def _start(model: SpectrumModel, d: SpectrumData, names):
    """Starting values: the bare kernel is linear in (kappa, Y, sigma), so D = kT/(R0^2 u2) is fitted linearly."""
    D = d.kT * (1.0 if d.response is None else d.response) / (d.R0**2 * d.u2)
    sD = D * d.err / d.u2
    Dk, DY, Dp = model.partials(d.ell)
    cols = [Dk, DY] + ([-2.0 / d.R0 * Dp] if "sigma" in names else [])
    A = np.stack(cols, axis=1) / sD[:, None]
    norm = np.linalg.norm(A, axis=0)  # the columns differ by ~ (q_el R0)^4 R0^-2: scale them first
    coef, *_ = np.linalg.lstsq(A / norm, (D - d.p * Dp) / sD, rcond=None)
    coef = coef / norm
    scale = np.abs(coef[:2]).max() if np.any(coef[:2] > 0) else 1.0
    start = {"kappa": coef[0] if coef[0] > 0 else 1e-3 * scale, "Y": coef[1] if coef[1] > 0 else 1e-3 * scale}
    if "sigma" in names:
        start["sigma"] = float(coef[2])
    return start


def spectrum(data, theory: str = "renormalized", model: str = "paper", kernel: str = "sphere", start=None,
             bounds=None, posterior: str = "laplace", seed: int = 0, emcee_steps: int = 300, **conditions):
    """Fit kappa, Y (and sigma with model="tension") to a spectrum.

    data: a file path or SpectrumData (shellbuckle.infer.spectrum_fit.read); conditions: kT, temperature, R0,
    pressure, nu, lmin, lmax (override the file's header).  theory: "bare" or "renormalized" (the one-loop flow,
    spectrum_model.py); kernel: "sphere" or "shallow"; start: {name: value}; bounds: {name: (lo, hi)};
    posterior: "laplace" or "emcee" (seeded by ``seed``).  Returns a FitResult (shellbuckle.infer.fit)."""
    if model not in MODELS:
        raise InputError(f"model = {model!r}: infer spectrum fits the models {', '.join(MODELS)}")
    if posterior not in ("laplace", "emcee"):
        raise InputError(f"posterior = {posterior!r}: must be laplace or emcee")
    d = data if isinstance(data, SpectrumData) else read(data, **conditions)
    if theory == "renormalized" and np.any(d.ell < 3 - 1e-9):
        raise InputError(f"{d.source}: lmin = {d.ell.min():g}: the renormalized theory has no moduli at l = 2 "
                         "(q R0 = sqrt 6 < pi, beyond the end of the flow); fit l >= 3 (the default lmin)")
    m = SpectrumModel(d.kT, d.R0, d.p, d.nu, theory, kernel)
    c = np.ones(d.ell.size) if d.response is None else d.response
    names = ["kappa", "Y"] + (["sigma"] if model == "tension" else [])
    units = {n: {"kappa": "J", "Y": "N/m", "sigma": "N/m"}[n] if d.si else "(file's units)" for n in names}
    s0 = _start(m, d, names)
    s0.update(start or {})
    b = bounds or {}
    params = [_fit.Parameter(n, float(s0[n]), *b.get(n, (0.0 if n != "sigma" else -np.inf, np.inf)),
                             log=(n != "sigma"), unit=units[n]) for n in names]
    _fit.check_count(d.ell.size, params, d.source)

    def resid(theta):
        return (c * m.u2(d.ell, dict(zip(names, theta))) - d.u2) / d.err

    def jac(theta):
        th = dict(zip(names, theta))
        return m.jacobian(d.ell, th, names) * (c / d.err)[:, None]

    theta, r, J = _fit.least_squares(resid, jac, params)
    s = _fit.summarize(params, theta, r, J)
    post = (_fit.laplace(params, theta, s["cov_t"]) if posterior == "laplace"
            else _fit.emcee_posterior(resid, params, theta, s["cov_t"], seed, emcee_steps))
    q = d.q

    def predict(qq, th):
        return m.u2(ell_of_q(qq, d.R0), th)

    notes = [f"dropped {x}" for x in d.dropped]
    notes.append(f"kernel {kernel}; {d.ell.size} modes l = {d.ell.min():g}..{d.ell.max():g}; conditions kT = "
                 f"{d.kT:.6g}, R0 = {d.R0:.6g}, p = {d.p:.6g}, nu = {d.nu:.6g} ({'SI' if d.si else 'the file units'})")
    tbar, gamma, _, _ = m.dimensionless(theta[0], theta[1])
    notes.append(f"at the estimates: Tbar = {tbar:.4g}, gamma = {gamma:.4g}")
    return _fit.FitResult(
        names=s["names"], estimates=s["estimates"], errors=s["errors"], covariance=s["covariance"],
        correlation=s["correlation"], chi2=s["chi2"], dof=s["dof"], pvalue=s["pvalue"], flags=s["flags"],
        directions=s["directions"], theory=theory, kind="spectrum", posterior=post,
        data={"q": q, "l": d.ell, "u2": d.u2, "u2_err": d.err}, fitted=d.u2 + r * d.err,
        jacobian="kappa, Y: central differences in ln (no generated sensitivity in Tbar); sigma: generated "
                 "forward sensitivities" if theory == "renormalized" else "kappa, Y: central differences in ln; "
                 "sigma: generated forward sensitivities (bare: exact)",
        notes=notes, units=units, _predict=predict)
