"""`sb.infer.buckling`: kappa, Y (or E, h) from buckling pressures p_c(R0, T) under a criterion.

Model: p_c = p_c(0) * ratio(Tbar, gamma), p_c(0) = 4 sqrt(kappa Y)/R0^2, Tbar = kB T sqrt(gamma)/kappa,
gamma = Y R0^2/kappa (generated/classical.py), ratio = p_c(T)/p_c(0) of the criterion (dr, kn, activation,
combined-dr, combined-kn; shellbuckle.api.pc_record, with nu and ln(t_exp/tau) for activation and combined).
At T = 0 only sqrt(kappa Y) enters: kappa/Y is determined by the thermal reduction alone, and the fit reports
that direction as unidentified when the data do not resolve it (fit.py, "degenerate").  An answer of the
solver that is not trusted (flags) flags the fit ``solver_untrusted``.

The Jacobian is central differences in ln kappa, ln Y: the generated sensitivities are derivatives in the
bare pressure along one flow, while kappa and Y move Tbar (a parameter of the right-hand side) and gamma (the
end of the flow) of a root p_c, for which none is generated.

File columns: ``p_c`` [pressure] with ``p_c_err`` (or ``err``), and ``R0`` [length] and/or ``T`` [K] (or ``kT``
[energy]) per row; a quantity that is not a column comes from the header or the arguments.  Header: ``nu``
(default 1/3), ``ln_time_ratio`` (default 1).
"""

from __future__ import annotations

import math

import numpy as np

from generated import classical as _cl
from shellbuckle.errors import InputError
from shellbuckle.infer import data as _d
from shellbuckle.infer import fit as _fit

CRITERIA = ("dr", "kn", "activation", "combined-dr", "combined-kn")
FD_STEP = 1e-5


def read(path, R0=None, temperature=None, kT=None, nu=None, ln_time_ratio=None) -> dict:
    """A buckling file as a dict of arrays (R0, kT, p_c, err per row) and conditions (nu, ln_time_ratio, si)."""
    t = _d.read_table(path)
    src = t.source
    pcol = _d.require(t, "p_c", what="the buckling pressure")
    ecol = _d.require(t, "p_c_err", "err", what="the standard error of p_c")
    if not any(c in t.columns for c in ("R0", "T", "kT")):
        raise InputError(f"{src}: missing column 'R0' or 'T' (or 'kT'): buckling pressures must vary with the "
                         f"radius or the temperature; columns found: {', '.join(t.columns)}")
    dims = [c for c in ("R0", "T", "kT", "temperature", "p_c", ecol) if c in t.header or c in t.columns]
    si = _d.one_system(t, dims)
    n = t.columns[pcol][1].size

    def column_or(name, kind, given, header_key):
        if name in t.columns:
            u, v = t.columns[name]
            if si and not u:
                raise InputError(f"{src}: column {name!r}: units that do not fit: the file gives units, {name} has none")
            return _d.positive(name, v * _d.convert(1.0, u, kind, f"{src}: {name}"), src)
        return np.full(n, _d.condition(t, header_key, kind, given, si=si))

    R0v = column_or("R0", "length", R0, "R0")
    if "kT" in t.columns or "kT" in t.header or kT is not None:
        kTv = column_or("kT", "energy", kT, "kT")
    elif "T" in t.columns:
        kTv = _d.K_B * column_or("T", "temperature", None, "temperature")
    else:
        kTv = _d.K_B * np.full(n, _d.condition(t, "temperature", "temperature", temperature, si=True))
    pu, pc = t.columns[pcol]
    eu, pe = t.columns[ecol]
    pc = _d.positive(pcol, pc * _d.convert(1.0, pu, "pressure", f"{src}: {pcol}"), src)
    pe = _d.positive(ecol, pe * _d.convert(1.0, eu, "pressure", f"{src}: {ecol}"), src)
    _d.positive("kT" if "kT" in t.columns else "T", kTv, src, zero_ok=True)
    return {"R0": R0v, "kT": kTv, "p_c": pc, "err": pe, "si": si, "source": src,
            "nu": _d.condition(t, "nu", "dimensionless", nu, default=1.0 / 3.0, si=si),
            "ln_time_ratio": _d.condition(t, "ln_time_ratio", "dimensionless", ln_time_ratio, default=1.0, si=si)}


class BucklingModel:
    """p_c at rows (R0, kT) for {kappa, Y} or {E, h} (module docstring); records the solver's flags."""

    def __init__(self, criterion, nu, ln_time_ratio, material=False, shell_model=None, model_params=None):
        if criterion not in CRITERIA:
            raise InputError(f"criterion = {criterion!r}: must be one of {', '.join(CRITERIA)}")
        self.criterion, self.nu, self.ln_time_ratio, self.material = criterion, nu, ln_time_ratio, material
        self.solver_flags: set = set()
        # the shell model (shellbuckle.models; None: the paper's), its parameters fixed, and its T = 0 p_c/p_c(0)
        from shellbuckle.models import checked, load

        self.shell_model, self.model_params = checked(shell_model, dict(model_params or {}))
        self.classical_ratio = 1.0 if self.shell_model is None and not self.model_params else \
            load(self.shell_model).classical_pc_ratio(self.model_params)

    def moduli(self, theta: dict):
        if self.material:
            return _cl.kappa_from_material(theta["E"], theta["h"], self.nu), _cl.Y_from_material(theta["E"], theta["h"])
        return theta["kappa"], theta["Y"]

    def p_c(self, R0, kT, theta: dict):
        from shellbuckle import validity
        from shellbuckle.api import pc_record

        kappa, Y = self.moduli(theta)
        out = np.empty(len(R0))
        for i, (r, e) in enumerate(zip(np.atleast_1d(R0), np.atleast_1d(kT))):
            gamma = _cl.foppl_von_karman(Y, r, kappa)
            tbar = _cl.tbar_of(e, Y, r, kappa)
            if tbar == 0.0:
                out[i] = _cl.classical_pc(kappa, Y, r) * self.classical_ratio
                continue
            rec = pc_record(self.criterion, tbar, gamma, nu=self.nu, ln_time_ratio=self.ln_time_ratio,
                            model=self.shell_model, model_params=self.model_params or None)
            self.solver_flags |= {f for f in rec["flags"] if f in validity.UNTRUSTED_FLAGS}
            out[i] = _cl.classical_pc(kappa, Y, r) * (rec["pc_ratio"] if rec["pc_ratio"] is not None else math.nan)
        return out


def _scan_start(m: BucklingModel, d, names):
    """kappa/Y on a grid (25 values, gamma at the median radius 1e2.5..1e12) with sqrt(kappa Y) from the T = 0
    formula at each; the best chi^2 is the start (the problem has one scale fixed by p_c(0))."""
    R0m = float(np.median(d["R0"]))
    s = float(np.median(d["p_c"] * d["R0"] ** 2 / 4.0))  # sqrt(kappa Y) if there were no thermal reduction
    best = None
    for lg in np.linspace(2.5, 12.0, 25):
        ratio = 10.0**lg / R0m**2  # Y/kappa
        kappa, Y = s / math.sqrt(ratio), s * math.sqrt(ratio)
        th = {"kappa": kappa, "Y": Y}
        if m.material:  # E, h from kappa, Y: h^2 = 12 (1 - nu^2) kappa/Y
            h = math.sqrt(12.0 * (1.0 - m.nu**2) * kappa / Y)
            th = {"E": Y / h, "h": h}
        try:
            pred = m.p_c(d["R0"], d["kT"], th)
        except InputError:  # outside the solver's ranges (gamma <= pi^4, Tbar too large): not a start
            continue
        c2 = float(np.nansum(((pred - d["p_c"]) / d["err"]) ** 2)) if np.all(np.isfinite(pred)) else math.inf
        if best is None or c2 < best[0]:
            best = (c2, th)
    if best is None:
        raise InputError(f"{d['source']}: no starting point of the scan lies inside the solver's ranges; give --start")
    return {n: best[1][n] for n in names}


def buckling(data, criterion: str = "kn", material: bool = False, start=None, bounds=None,
             posterior: str = "laplace", seed: int = 0, emcee_steps: int = 200, shell_model: str | None = None,
             model_params: dict | None = None, **conditions):
    """Fit kappa, Y (material=True: E, h) to buckling pressures; returns a FitResult (shellbuckle.infer.fit).

    data: a file path or the dict of ``read``; conditions: R0, temperature, kT, nu, ln_time_ratio.
    shell_model, model_params: the shell model whose p_c is fitted (shellbuckle.models; default the paper's),
    its parameters held fixed."""
    d = data if isinstance(data, dict) else read(data, **conditions)
    m = BucklingModel(criterion, d["nu"], d["ln_time_ratio"], material, shell_model, model_params)
    names = ["E", "h"] if material else ["kappa", "Y"]
    units = ({"E": "Pa", "h": "m"} if material else {"kappa": "J", "Y": "N/m"}) if d["si"] else \
        {n: "(file's units)" for n in names}
    b = bounds or {}
    s0 = dict(start) if start else _scan_start(m, d, names)
    params = [_fit.Parameter(n, float(s0[n]), *b.get(n, (0.0, np.inf)), log=True, unit=units[n]) for n in names]
    _fit.check_count(d["p_c"].size, params, d["source"])

    def resid(theta):
        return (m.p_c(d["R0"], d["kT"], dict(zip(names, theta))) - d["p_c"]) / d["err"]

    def jac(theta):
        cols = []
        for j in range(len(names)):
            up, dn = list(theta), list(theta)
            up[j], dn[j] = theta[j] * math.exp(FD_STEP), theta[j] * math.exp(-FD_STEP)
            cols.append((resid(up) - resid(dn)) / (2 * FD_STEP))
        return np.stack(cols, axis=1)

    theta, r, J = _fit.least_squares(resid, jac, params)
    m.solver_flags = set()  # the flags of the answer at the estimates, not of the trial points on the way
    r = resid(theta)
    s = _fit.summarize(params, theta, r, J)
    flags = list(s["flags"]) + (["solver_untrusted"] if m.solver_flags else [])
    post = (_fit.laplace(params, theta, s["cov_t"]) if posterior == "laplace"
            else _fit.emcee_posterior(resid, params, theta, s["cov_t"], seed, emcee_steps))

    def predict(x, th):
        x = np.atleast_2d(x)
        return m.p_c(x[:, 0], x[:, 1], th)

    notes = [f"shell model {m.shell_model or 'paper'} {m.model_params or ''}".rstrip(),
             f"criterion {criterion}; {d['p_c'].size} pressures; nu = {d['nu']:g}, ln(t_exp/tau) = "
             f"{d['ln_time_ratio']:g} ({'SI' if d['si'] else 'the file units'})"]
    if m.solver_flags:
        notes.append(f"the solver flagged: {', '.join(sorted(m.solver_flags))}")
    return _fit.FitResult(
        names=s["names"], estimates=s["estimates"], errors=s["errors"], covariance=s["covariance"],
        correlation=s["correlation"], chi2=s["chi2"], dof=s["dof"], pvalue=s["pvalue"], flags=flags,
        directions=s["directions"], theory=criterion, kind="buckling", posterior=post,
        data={"R0": d["R0"], "kT": d["kT"], "p_c": d["p_c"], "p_c_err": d["err"]}, fitted=d["p_c"] + r * d["err"],
        jacobian="central differences in ln of the parameters (no generated sensitivity in Tbar or gamma)",
        notes=notes, units=units, _predict=predict)
