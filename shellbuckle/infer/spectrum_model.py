"""The fluctuation spectrum <f_lm^2> of a sphere from the bare or the renormalized kernel, and its Jacobian.

Mode l of the sphere (real harmonics, f_lm as in shellbuckle/simulate/spectrum.py: int dA f^2 = R0^2 sum f_lm^2)
has the harmonic enthalpy (1/2) R0^2 D(l) f_lm^2, hence

    <f_lm^2> = kB T / (R0^2 D(l)),      q_l = sqrt(l(l+1))/R0 (the flat wave number of mode l, as in
                                         shellbuckle/simulate/compare.py).

D(l) is ``kernel``: "sphere" (default), the linear thin-shell kernel of the whole sphere
(simulate.spectrum.sphere_kernel, b = 0: the bending energy with the sphere's spontaneous curvature, as the
sampler's) or "shallow", the shallow-shell kernel kappa q^4 - p R0 q^2/2 + Y/R0^2 of the RG
(simulate.spectrum.shallow_kernel).  Theory "bare": the bare kappa, Y, p.  Theory "renormalized": kappa_R(q_l),
Y_R(q_l), p_R(q_l) of the one-loop flow (shellbuckle.rg.flow.run, ended exactly at x_l = q_l/q_el) put into
the same kernel; above the flow's cutoff Lambda the moduli are bare.  Both kernels are linear in the moduli,
so their partial derivatives are the kernels at unit moduli (nothing retyped).

Excluded modes: l = 0 (the breathing mode: its amplitude is set by the volume or pressure constraint, not by
D) and l = 1 (a rigid translation, removed by centring: D = 0); in the renormalized theory also every mode with
q_l R0 < pi, i.e. l = 2 (q_2 R0 = sqrt 6): the flow ends at q = pi/R0 and defines no moduli beyond it.
Both theories are fitted on the same modes (l >= 3 unless the data start higher).

A fixed tension sigma enters only as sigma - p R0/2 (docs/notes/models.md, "Tension"): the kernel and the
flow of the tension model are the paper's at the effective bare pressure p - 2 sigma/R0.  The spectrum with
sigma is computed that way, and d<f^2>/d sigma comes from the generated forward sensitivities of the flow in its
initial pressure (shellbuckle.rg.sensitivity; S - F S_s/F_s at the fixed end s).  kappa and Y enter through
Tbar, a parameter of the flow's right-hand side for which no sensitivity is generated, and through gamma
(the end point): their columns are central finite differences in ln kappa, ln Y (step FD_STEP; the flows are
integrated to rtol 1e-10, so the difference is good to ~1e-5 relative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from generated import classical as _cl
from shellbuckle.errors import InputError, NumericalError
from shellbuckle.simulate import spectrum as _sp

FD_STEP = 1e-5
THEORIES = ("bare", "renormalized")
KERNELS = ("sphere", "shallow")


def ell_of_q(q, R0):
    """l with l(l+1) = (q R0)^2 (the inverse of q_l = sqrt(l(l+1))/R0)."""
    return 0.5 * (np.sqrt(1.0 + 4.0 * (np.asarray(q, float) * R0) ** 2) - 1.0)


def q_of_ell(ell, R0):
    ell = np.asarray(ell, float)
    return np.sqrt(ell * (ell + 1.0)) / R0


@dataclass(frozen=True)
class SpectrumModel:
    """<f_lm^2>(l) for given conditions (kT, R0, bare pressure p, nu) under ``theory`` and ``kernel``."""

    kT: float
    R0: float
    p: float = 0.0
    nu: float = 1.0 / 3.0
    theory: str = "renormalized"
    kernel: str = "sphere"
    rtol: float = 1e-10

    def __post_init__(self):
        if self.theory not in THEORIES:
            raise InputError(f"theory = {self.theory!r}: must be one of {', '.join(THEORIES)}")
        if self.kernel not in KERNELS:
            raise InputError(f"kernel = {self.kernel!r}: must be one of {', '.join(KERNELS)}")

    # --- kernels (linear in the moduli) ---
    def D(self, ell, kappa, Y, p):
        if self.kernel == "sphere":
            return _sp.sphere_kernel(ell, kappa, Y, self.nu, p, self.R0, b=0.0)
        return _sp.shallow_kernel(ell, kappa, Y, p, self.R0)

    def partials(self, ell):
        """(dD/dkappa, dD/dY, dD/dp) at l: the kernel at unit moduli."""
        return self.D(ell, 1.0, 0.0, 0.0), self.D(ell, 0.0, 1.0, 0.0), self.D(ell, 0.0, 0.0, 1.0)

    def dimensionless(self, kappa, Y, sigma=0.0):
        """(Tbar, gamma, P_eff = (p - 2 sigma/R0)/p_c(0), p_c(0))."""
        gamma = _cl.foppl_von_karman(Y, self.R0, kappa)
        pc0 = _cl.classical_pc(kappa, Y, self.R0)
        return _cl.tbar_of(self.kT, Y, self.R0, kappa), gamma, (self.p - 2.0 * sigma / self.R0) / pc0, pc0

    def moduli(self, ell, kappa, Y, sigma=0.0, sens=False):
        """(kappa_R, Y_R, p_R,eff) at each l, and with sens the derivatives (dk, dP, dy)/dP0 per l (dimensionless)."""
        ell = np.asarray(ell, float)
        tbar, gamma, P0, pc0 = self.dimensionless(kappa, Y, sigma)
        k, P, y = np.ones(ell.size), np.full(ell.size, P0), np.ones(ell.size)
        dk, dP, dy = np.zeros(ell.size), np.ones(ell.size), np.zeros(ell.size)
        if self.theory == "renormalized":
            from shellbuckle.rg import flow as _flow

            acc = _flow.Accuracy(rtol=self.rtol)
            x = q_of_ell(ell, self.R0) * self.R0 / _cl.qel_R0(gamma)
            x_max = _flow.cutoff_x(tbar, acc.cutoff_factor)
            x_b = _cl.boundary_x(gamma)
            for i, xi in enumerate(x):
                if xi < x_b:
                    raise InputError(f"mode l = {ell[i]:g} (q R0 = {xi * _cl.qel_R0(gamma):.4g}) lies beyond the "
                                     "end of the flow (q R0 < pi): the renormalized theory has no moduli there; "
                                     "fit l >= 3 (--lmin)")
                if xi >= x_max:
                    continue  # above the cutoff: bare moduli
                summ, traj = _flow.run(tbar, gamma, P0, acc, record=4096 if sens else 0, x_end=float(xi))
                if summ.status != "end":
                    raise NumericalError(f"the flow to mode l = {ell[i]:g} ended with status {summ.status!r} "
                                         f"(Tbar = {tbar:.4g}, gamma = {gamma:.4g}, p/p_c(0) = {P0:.4g})")
                k[i], P[i], y[i] = summ.k_end, summ.P_end, summ.y_end
                if sens:
                    from shellbuckle.rg import sensitivity as _sens

                    S, F = _sens.sensitivities(traj, tbar)
                    s_, f_ = S[-1], F[-1]
                    fixed_s = s_ - f_ * (s_[0] / f_[0])
                    dk[i], dP[i], dy[i] = fixed_s[1], fixed_s[2], fixed_s[3]
        out = (kappa * k, Y * y, pc0 * P)
        return (out, (dk, dP, dy)) if sens else out

    def u2(self, ell, theta: dict):
        """<f_lm^2> at l for theta = {kappa, Y[, sigma]}."""
        kR, YR, pR = self.moduli(ell, theta["kappa"], theta["Y"], theta.get("sigma", 0.0))
        D = self.D(ell, kR, YR, pR)
        if np.any(D <= 0):
            i = int(np.argmax(D <= 0))
            raise NumericalError(f"D(l = {np.asarray(ell)[i]:g}) = {D[i]:.3g} <= 0 at kappa = {theta['kappa']:.4g}, "
                                 f"Y = {theta['Y']:.4g}: the shell is buckled at these moduli")
        return self.kT / (self.R0**2 * D)

    def jacobian(self, ell, theta: dict, names: list):
        """d<f_lm^2>/dt (n x k) for t = ln kappa, ln Y (central differences) and sigma (sensitivities)."""
        cols = []
        for name in names:
            if name in ("kappa", "Y"):
                up, dn = dict(theta), dict(theta)
                up[name] = theta[name] * math.exp(FD_STEP)
                dn[name] = theta[name] * math.exp(-FD_STEP)
                cols.append((self.u2(ell, up) - self.u2(ell, dn)) / (2 * FD_STEP))
            elif name == "sigma":
                cols.append(self.du2_dsigma(ell, theta))
            else:
                raise InputError(f"parameter {name!r}: the spectrum model fits kappa, Y and sigma")
        return np.stack(cols, axis=1)

    def du2_dsigma(self, ell, theta: dict):
        """d<f_lm^2>/d sigma from the flow's sensitivities in its initial pressure (module docstring)."""
        kappa, Y, sigma = theta["kappa"], theta["Y"], theta.get("sigma", 0.0)
        (kR, YR, pR), (dk, dP, dy) = self.moduli(ell, kappa, Y, sigma, sens=True)
        pc0 = _cl.classical_pc(kappa, Y, self.R0)
        Dk, DY, Dp = self.partials(ell)
        dD_dP0 = Dk * kappa * dk + DY * Y * dy + Dp * pc0 * dP
        dD_dsigma = dD_dP0 * (-2.0 / (self.R0 * pc0))
        D = self.D(ell, kR, YR, pR)
        return -self.kT / (self.R0**2 * D * D) * dD_dsigma
