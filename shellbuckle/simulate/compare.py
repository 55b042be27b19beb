"""Simulated spectra against the one-loop RG (shellbuckle.rg.flow) at the same Tbar, gamma and bare pressure.

For mode l the flat wave number is q_l = sqrt(l(l+1))/R0, i.e. x_l = q_l/q_el =
sqrt(l(l+1)) gamma^(-1/4).  The RG's D_R(q)/(Y/R0^2) (Eq. eq:DRq, the reduced kernel of
generated/rg_flow.py) is read off the flow at x_l; the flow ends at q = pi/R0, so l = 2
(x_2 = sqrt(6) gamma^(-1/4) < pi gamma^(-1/4)) lies outside it.

The comparison that mesh discretisation affects least is the renormalisation factor

    r(l) = D_sim(l, T) / D_harm(l)     against     r_RG(l) = D_R(q_l, T) / D_R(q_l, T = 0),

with D_harm the exact harmonic theory of the same mesh (spectrum.discrete_spectrum).

Effective moduli: the thermal shift Delta D(l) = D_sim(l) - D_harm(l) is fitted by
weighted least squares with constant shifts of the sphere kernel (spectrum.sphere_kernel):
Delta D = d_kappa (L-2)^2/R0^4 + d_Y (L-2)/((L-1+nu) R0^2) - d_p R0 (L-2)/(2 R0^2), giving
kappa_R = kappa + d_kappa, Y_R = Y + d_Y, p_R = p + d_p over the fitted l window.
"""

from __future__ import annotations

import math

import numpy as np

from shellbuckle.rg import flow as _flow


def rg_spectrum(tbar: float, gamma: float, p_ratio: float, ls, x_max: float | None = None):
    """D_R(q_l)/(Y/R0^2) on the RG flow and at T = 0 (bare kernel), NaN where l is outside the flow."""
    g = _flow.default_kernels()
    ls = np.asarray(ls, float)
    x_l = np.sqrt(ls * (ls + 1.0)) * gamma**-0.25
    summ, traj = _flow.run(tbar, gamma, p_ratio, _flow.Accuracy(), stop_r=1e-3, record=200_000, x_max=x_max)
    s = traj[:, 1]
    order = np.argsort(s)
    s_l = -np.log(x_l)
    inside = (s_l >= s.min()) & (s_l <= s.max())
    # the moduli are smooth in s = -ln x (the kernel is not): interpolate them, then evaluate D_R
    k, P, y = (np.interp(s_l, s[order], traj[order, j]) for j in (2, 3, 4))
    d_T = np.array([g.reduced_kernel(a, b, c, xx) if ok else np.nan for a, b, c, xx, ok in zip(k, P, y, x_l, inside)])
    d_0 = np.array([g.reduced_kernel(1.0, p_ratio, 1.0, xx) for xx in x_l])
    return {"x": x_l, "D_R": d_T, "D_0": d_0, "ratio": d_T / d_0, "kappa_R": np.where(inside, k, np.nan),
            "Y_R": np.where(inside, y, np.nan), "p_R": np.where(inside, P, np.nan), "status": summ.status,
            "x_end": summ.x_end}


def fit_moduli(l, dD, dD_err, nu: float, R0: float = 1.0):
    """(d_kappa, d_Y, d_p) and their standard errors from the thermal shift Delta D(l) (module docstring)."""
    L = np.asarray(l, float) * (np.asarray(l, float) + 1.0)
    A = np.stack([(L - 2.0) ** 2 / R0**4, (L - 2.0) / (L - 1.0 + nu) / R0**2, -0.5 * (L - 2.0) / R0], axis=1)
    w = 1.0 / np.asarray(dD_err, float)
    coef, *_ = np.linalg.lstsq(A * w[:, None], np.asarray(dD) * w, rcond=None)
    cov = np.linalg.inv((A * w[:, None]).T @ (A * w[:, None]))
    chi2 = float(np.sum(((A @ coef - dD) * w) ** 2))
    return coef, np.sqrt(np.diag(cov)), chi2 / max(len(L) - 3, 1)


def mesh_cutoff_x(mean_edge: float, gamma: float, R0: float = 1.0) -> float:
    """Lambda/q_el of a mesh of this mean edge length: pi/a over q_el = gamma^(1/4)/R0."""
    return math.pi / mean_edge / (gamma**0.25 / R0)
