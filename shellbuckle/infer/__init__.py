"""Inference of moduli from measurements (issue 24): `sb.infer.spectrum`, `sb.infer.buckling`.

    import shellbuckle as sb
    r = sb.infer.spectrum("spectrum.csv", theory="renormalized")     # kappa, Y from <f_lm^2>(l)
    r.estimates, r.errors, r.covariance, r.chi2, r.pvalue, r.flags, r.predict(q)
    r = sb.infer.buckling("pc.csv", criterion="kn")                   # kappa, Y from p_c(R0, T)

The spectrum model (which l map to which q, the excluded modes, bare and renormalized kernels):
shellbuckle/infer/spectrum_model.py; the buckling model: shellbuckle/infer/buckling_fit.py; the fit and its
uncertainties (Jacobian covariance, chi^2, p-value, Fisher directions, Laplace or emcee posterior):
shellbuckle/infer/fit.py; the file formats: shellbuckle/infer/data.py.
"""

from shellbuckle.infer.buckling_fit import buckling
from shellbuckle.infer.fit import P_THRESHOLD, FitResult
from shellbuckle.infer.spectrum_fit import spectrum

__all__ = ["P_THRESHOLD", "FitResult", "buckling", "spectrum"]
