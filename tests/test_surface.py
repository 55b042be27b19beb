"""The closed-surface energies of the model declaration (derive/surface.py): primitives against exact
sphere geometry, the second-order check against the kernel term, and the refusals by name."""

import pytest
import sympy as sp

from derive.model import R0, ModelError
from derive.models import BUILTIN
from derive.surface import AREA_STRAIN, RADIAL, VOLUME, check_coupling, refusal, second_order, surface_report


def test_primitives_match_exact_sphere_geometry():
    """a = dA/dA0 - 1 and v = (dV - dV0)/dA0 of r = R0 + eps g(theta), expanded to eps^2, are the
    formulas second_order substitutes (|grad f|^2 = f_theta^2/R0^2)."""
    th, eps = sp.symbols("theta eps", positive=True)
    g = sp.Function("g")(th)
    f = eps * g
    R = R0 + f
    a_exact = R * sp.sqrt(R**2 + sp.diff(R, th) ** 2) / R0**2 - 1
    v_exact = (R**3 - R0**3) / (3 * R0**2)
    a_formula = 2 * f / R0 + f**2 / R0**2 + sp.diff(f, th) ** 2 / R0**2 / 2
    v_formula = f + f**2 / R0
    for exact, formula in ((a_exact, a_formula), (v_exact, v_formula)):
        ser = sp.series(exact, eps, 0, 3).removeO()
        assert sp.simplify(sp.expand(ser - formula)) == 0


def test_builtin_models_surface_report():
    """tension and substrate reproduce their kernel terms; kappa6 is refused by its coupling's name."""
    for name in ("paper", "tension", "substrate"):
        assert refusal(BUILTIN[name]()) is None, name
    reason = refusal(BUILTIN["kappa6"]())
    assert reason is not None and "kappa_6" in reason
    assert set(surface_report(BUILTIN["tension"]())) == {"kappa", "p", "Y", "sigma"}


def test_tension_density_gives_sigma_q2_and_a_shallow_remainder():
    sigma, q = sp.Symbol("sigma", real=True), sp.Symbol("q_s", positive=True)
    e = second_order(sigma * (AREA_STRAIN - 2 * VOLUME / R0))
    assert e.linear == 0
    assert sp.expand(e.kernel - (sigma * q**2 - 2 * sigma / R0**2)) == 0
    k = sp.Symbol("k_sub", nonnegative=True)
    e = second_order(k / 2 * RADIAL**2 * (1 + AREA_STRAIN))
    assert e.linear == 0 and sp.expand(e.kernel - k) == 0


def _with_surface(name, density):
    m = BUILTIN[name]()
    c = m.couplings[-1]
    return m, type(c)(**{**c.__dict__, "surface": density})


def test_literal_surface_tension_is_refused_for_its_prestress():
    m, c = _with_surface("tension", sp.Symbol("sigma", real=True) * AREA_STRAIN)
    with pytest.raises(ModelError, match="exerts no pressure.*2\\*sigma/R0"):
        check_coupling(m.name, c)


def test_density_that_misses_its_kernel_term_is_refused():
    # sigma * v^2/R0^2 has the dimension of an energy per area but gives 2 sigma/R0^2, not sigma q^2
    m, c = _with_surface("tension", sp.Symbol("sigma", real=True) * VOLUME**2 / R0**2)
    with pytest.raises(ModelError, match="reproduces its kernel term"):
        check_coupling(m.name, c)


def test_density_of_wrong_dimension_and_stray_symbols_are_refused():
    m, c = _with_surface("substrate", sp.Symbol("k_sub", nonnegative=True) * RADIAL)
    with pytest.raises(ModelError, match="energy per area"):
        check_coupling(m.name, c)
    m, c = _with_surface("substrate", sp.Symbol("k_sub", nonnegative=True) * sp.Symbol("w") * RADIAL**2)
    with pytest.raises(ModelError, match="unknown symbols w"):
        check_coupling(m.name, c)
