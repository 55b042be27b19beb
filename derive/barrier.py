"""Energy barrier against dimple formation and its thermal activation (Sec. III.A-C, App. B.C).

Units: energies in Y R0^2, lengths in R0 (so V0 = 4 pi/3), pressures as P = p R0/Y or
x = p/p_c with p_c = 4 sqrt(Y kappa)/R0^2, i.e. P = 4 x gamma^(-1/2), gamma = Y R0^2/kappa.
Volumes as fractions u = DeltaV/V0, ub = DeltaV_b/V0.

1. Pogorelov energy U_Pog (Eq. UPog, c_Pog a symbol with default 15.09), the uniform
   compression energy U_sph exact and to second order (Eq. eq:Usph, the second order by
   Taylor expansion of the exact form), p = dU_sph/dDeltaV (Eq. psph) and the enthalpy
   F(p, DeltaV_b, DeltaV) of Eq. (min) with U_Pog(DeltaV - DeltaV_b, V0).
2. The barrier along (ub, u) = (u_i, u_i) + w (-A, 1) from the metastable sphere u_i:
   in scaling variables w = sigma/((1+A) gamma), F = gamma^(-3/2) f the path enthalpy
   is f0(sigma) + gamma^(-1/2) f1(sigma, A); f0 does not contain A, its maximum is
   a(nu) x^-3 (Eq. FbarrTh) at (u-ub) ~ gamma^-1 x^-4.  f1 = K A^2 sigma^2/(1+A)^2 >= 0
   vanishes for A = 0, the path through the saddle point of F (shown below), so
   a(nu) x^-3 is exact at the saddle and A-independent only to leading order.
3. DeltaV_cu (Eq. Vcu), DeltaV_b (Eq. DeltaVpre), p_cu, the Maxwell pressure p_c1 and
   p_c(T) of Eq. (bcT1).
4. The paper's fits, transcribed once here: f_p,num (Eq. eq:fnum; the printed cases are
   2 f_p,num, the two-dimple barrier), f_nu (Eq. eq:fnu), alpha (Eq. eq:alpha),
   f_p,app (Eq. eq:fapp); their jumps, crossings and zero.

Steps 1-3 are derive/pogorelov.py, step 4 derive/barrier_fits.py; this module prints them as
the kernels of generated/barrier.py and re-exports their names (derive.barrier.derivation, ...).
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from .barrier_fits import (  # noqa: F401 - re-exported: derive.barrier is the barrier's public face
    F_NU_FIT,
    F_P_APP_RAW,
    FNUM_BRANCH_NAMES,
    FNUM_BREAKS,
    FNUM_TERMS,
    FNUM_TWO_DIMPLE,
    fapp,
    fit_analysis,
    fnum_continuous,
    fnum_literal,
    fnum_single,
)
from .codegen import GeneratedModule, KernelSpec
from .pogorelov import (  # noqa: F401 - re-exported
    A_NU_PRINTED,
    ALPHA_FIT,
    APP_TOLERANCE_PRINTED,
    C_POG_PAPER,
    FIT_NU_MAX,
    FIT_NU_MIN,
    ONE_MINUS_NU,
    POGOROLEV_MAX_P_RATIO,
    R0,
    SMALL_P_EXPONENT_PRINTED,
    TBAR_NEAR_ONE_PRINTED,
    V0,
    VCU_PREFACTOR_PRINTED,
    A,
    Derivation,
    P,
    Result,
    Y,
    alpha,
    c_pog,
    derivation,
    enthalpy,
    eps,
    f_nu_value,
    f_p_value,
    gamma,
    in_nu,
    kappa,
    kT,
    ln_time_ratio,
    nu,
    om,
    op,
    p_of_ratio,
    pogorelov_energy,
    pressure_of_volume,
    same_monomial,
    sigma,
    solve_positive,
    sphere_energy_exact,
    sphere_energy_small,
    t_ind,
    tbar,
    u,
    ub,
    w,
    x,
)


# ---------------------------------------------------------------------------
# kernels
def kernel_specs() -> list[KernelSpec]:
    """The kernels of generated/barrier.py: energies, Pogorelov results, fits and activation, constants."""
    D = derivation().results
    specs = _energy_specs(D) + _pogorelov_specs(D) + _fit_specs(D) + _constant_specs()
    return [replace(s, outputs=tuple((n, _printable_powers(in_nu(e))) for n, e in s.outputs)) for s in specs]


def _energy_specs(D) -> list[KernelSpec]:
    """Energies and the enthalpy, Eqs. (UPog), (eq:Usph), (psph), (min)."""
    return [
        KernelSpec(
            "pogorelov_energy",
            (u, gamma, nu, c_pog),
            (("U_pog", pogorelov_energy(u * V0)),),
            "U_Pog/(Y R0^2) of an indentation DeltaV = u V0.",
            "UPog",
        ),
        KernelSpec(
            "sphere_energy",
            (u, nu),
            (("U_sph", sphere_energy_exact(u * V0)),),
            "U_sph/(Y R0^2), uniform compression to V0 (1 - u), exact form.",
            "eq:Usph",
        ),
        KernelSpec(
            "sphere_energy_small",
            (u, nu),
            (("U_sph", sphere_energy_small(u * V0)),),
            "U_sph/(Y R0^2) to second order in u = DeltaV/V0.",
            "eq:Usph",
        ),
        KernelSpec(
            "sphere_volume_deficit",
            (x, gamma, nu),
            (("u_i", D["sphere_volume_deficit"].expr),),
            "DeltaV/V0 of the compressed sphere at p/p_c.",
            "psph",
        ),
        KernelSpec(
            "enthalpy",
            (x, ub, u, gamma, nu, c_pog),
            (("F", enthalpy(p_of_ratio(x), ub * V0, u * V0)),),
            "F(p, DeltaV_b, DeltaV)/(Y R0^2) with u_b = DeltaV_b/V0, u = DeltaV/V0.",
            "min",
        ),
    ]


def _pogorelov_specs(D) -> list[KernelSpec]:
    """The Pogorelov barrier, the unbuckling volume and pressures, p_c(T) (Sec. III.A)."""
    pog = (x, gamma, nu, c_pog)
    return [
        KernelSpec("pogorelov_a", (nu, c_pog), (("a", D["pogorelov_a"].expr),), "a(nu) of Eq. (FbarrTh).", "FbarrTh"),
        KernelSpec(
            "barrier_pogorelov",
            pog,
            (("F_B", D["barrier_pogorelov"].expr),),
            "F_B/(Y R0^2) = a(nu) gamma^(-3/2) (p/p_c)^(-3), single dimple.\nValid for gamma^(-1/4) << p/p_c < 0.8.",
            "FbarrTh",
        ),
        KernelSpec(
            "barrier_dimple_volume",
            pog,
            (("dV", D["barrier_dimple_volume"].expr),),
            "(DeltaV - DeltaV_b)/V0 at the barrier (transition state).",
            "FbarrTh",
        ),
        KernelSpec(
            "unbuckling_volume",
            (gamma, nu, c_pog),
            (("u_cu", D["unbuckling_volume"].expr),),
            "DeltaV_cu/V0, critical unbuckling volume deficit.",
            "Vcu",
        ),
        KernelSpec(
            "precompression",
            (u, gamma, nu, c_pog),
            (("u_b", D["precompression"].expr),),
            "Optimal pre-compression DeltaV_b/V0 in the buckled state (DeltaV_b << DeltaV).",
            "DeltaVpre",
        ),
        KernelSpec(
            "unbuckling_pressure_ratio",
            (gamma, nu, c_pog),
            (("x_cu", D["unbuckling_pressure_ratio"].expr),),
            "p_cu/p_c = (dU_Pog/dDeltaV)(V0, V0)/p_c.",
            "PogSection",
        ),
        KernelSpec(
            "maxwell_pressure_ratio",
            (gamma, nu, c_pog),
            (("x_c1", D["maxwell_pressure_ratio"].expr),),
            "p_c1/p_c = 4 p_cu/(3 p_c), leading order in gamma^(-3/4).",
            "PogSection",
        ),
        KernelSpec(
            "pc_ratio_pogorelov",
            (tbar, ln_time_ratio, nu, c_pog),
            (("x_T", D["pc_ratio_pogorelov"].expr),),
            "p_c(T)/p_c from F_B,Pog = kT ln(t/tau).",
            "eq:bcT1",
        ),
    ]


def _fit_specs(D) -> list[KernelSpec]:
    """The barrier's scaling form and the paper's fits (Sec. III.B-C, App. B.C)."""
    b = fnum_single()
    return [
        KernelSpec(
            "barrier_scaling",
            (f_nu_value, f_p_value, gamma, alpha),
            (("F_B", D["barrier_scaling"].expr),),
            "F_B/(Y R0^2) = f_nu gamma^(-alpha) f_p.",
            "eq:Fbarrscaling",
        ),
        KernelSpec(
            "barrier_over_kT",
            (f_nu_value, f_p_value, gamma, tbar, alpha),
            (("F_B_over_kT", D["barrier_over_kT"].expr),),
            "F_B/kT = f_nu f_p gamma^(3/2 - alpha)/Tbar.",
            "eq:bcT2",
        ),
        KernelSpec(
            "activation_target",
            (tbar, ln_time_ratio, f_nu_value, gamma, alpha),
            (("f_p_target", D["activation_target"].expr),),
            "Right side of f_p(p_c(T)/p_c) = ln(t/tau) Tbar gamma^(alpha-3/2)/f_nu.",
            "eq:bcT2",
        ),
        KernelSpec(
            "f_p_num",
            (x,),
            (("f_p", fnum_literal()),),
            "Single-dimple f_p,num (half the printed cases), literal breakpoints,\n0 for p/p_c >= x0 (zero of f1).",
            "eq:fnum",
        ),
        KernelSpec(
            "f_p_num_continuous",
            (x,),
            (("f_p", fnum_continuous()),),
            "Single-dimple f_p,num with breakpoints at the branch crossings (continuous).",
            "eq:fnum",
        ),
        KernelSpec(
            "f_p_num_branches",
            (x,),
            tuple((n, e) for n, e in zip(FNUM_BRANCH_NAMES, b)),
            "The four single-dimple branches f4/2, f3/2, f2/2, f1/2 (increasing x).",
            "eq:fnum",
        ),
        KernelSpec("f_nu", (nu,), (("f_nu", F_NU_FIT),), "f_nu(nu), fitted for nu <= 0.5.", "eq:fnu"),
        KernelSpec("f_p_app", (x,), (("f_p", fapp()),), "f_p,app(p/p_c), 0 for p/p_c >= 1.", "eq:fapp"),
        KernelSpec("f_p_pogorelov", (x,), (("f_p", x**-3),), "Pogorelov scaling function (f_nu = a(nu)).", "FbarrTh"),
    ]


def _constant_specs() -> list[KernelSpec]:
    """Printed constants, breakpoints and validity bounds."""
    fa = fit_analysis()
    const = lambda *vals: tuple((f"v{i}", sp.Float(v, 30)) for i, v in enumerate(vals))
    return [
        KernelSpec("c_pog_paper", (), (("c_pog", C_POG_PAPER),), "c_Pog of Eq. (UPog).", "UPog"),
        KernelSpec("alpha_fit", (), (("alpha", ALPHA_FIT),), "Fitted gamma exponent of the barrier.", "eq:alpha"),
        KernelSpec(
            "f_p_num_breakpoints",
            (),
            const(*FNUM_BREAKS, fa["x0"]),
            "Printed breakpoints 0.198, 0.418, 0.910 and the zero x0 of f1.",
            "eq:fnum",
        ),
        KernelSpec(
            "f_p_num_continuous_breakpoints",
            (),
            const(*fa["crossings"], fa["x0"]),
            "Branch crossings near the printed breakpoints and x0.",
            "eq:fnum",
        ),
        KernelSpec(
            "validity_bounds",
            (),
            const(POGOROLEV_MAX_P_RATIO, FIT_NU_MIN, FIT_NU_MAX),
            "Pogorelov p/p_c < 0.8; fits simulated for 0.05 <= nu <= 0.5.",
            "PogSection",
        ),
    ]


def _printable_powers(e):
    """b**(sum) -> exp(sum log b): codegen's NumbaPrinter does not parenthesize a compound
    exponent (gamma**(alpha - 3/2) came out as gamma**alpha - 1.5).  Bases here are positive."""
    return e.replace(
        lambda q: q.is_Pow and q.exp.is_Add and not q.exp.is_number, lambda q: sp.exp(q.exp * sp.log(q.base))
    )


# Statements of derivation() that the generated barrier kernels rely on. They are checked
# while generating (ModelError names the failed one, and barrier.py is not written). The
# "*_matches_print" checks compare with the paper's printed forms instead (misprints are
# possible there, docs/notes/errata.md): the tests assert them, generation does not depend on them.
REQUIRED_CHECKS = (
    "path_linear_in_eps",
    "leading_order_independent_of_A",
    "correction_is_KA2sigma2",
    "f0_is_maximum",
    "dimple_scaling_gamma^-1_x^-4",
    "saddle_at_ub_eq_u_i",
    "saddle_indentation_eq_barrier",
    "over_kT_gamma_free_at_3/2",
    "pogorelov_over_kT_gamma_free",
)


def verify(deriv: Derivation | None = None) -> None:
    """Raise ModelError if an identity the barrier kernels rely on does not hold."""
    from .model import ModelError

    checks = (deriv or derivation()).checks
    for name in REQUIRED_CHECKS:
        if checks.get(name) is not True:
            raise ModelError("pogorelov-barrier", name, f"derive.barrier.derivation() gives {checks.get(name)!r}")


def generated_module() -> GeneratedModule:
    verify()
    return GeneratedModule(
        filename="barrier.py",
        derivation="derive.barrier.kernel_specs",
        template="kernels.py.jinja",
        specs=kernel_specs(),
        context={
            "module_doc": "Energy barrier of a dimple and thermal activation, Baumgarten & Kierfeld "
            "PRE 97, 052801 (2018), Sec. III.A-C and App. B.C.  Energies in Y R0^2, pressures as p/p_c.",
            "jit": False,  # scalar formulas called from Python only: no numba at import (start-up)
        },
    )
