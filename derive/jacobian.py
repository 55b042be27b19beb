"""The exact Jacobian of the arc-length RG flow and the stiff integrator built on it.

Consumes what derive/rg.py returns (``kernel_specs``): the regularized right-hand
side F(s, k, P, y) (the flow parametrized by arc length, finite at D_R = 0) is
differentiated here with SymPy, J = dF/d(s, k, P, y), and printed with the kernels
the integrator needs into generated/rg_stiff.py (template rg_stiff.py.jinja): a
compiled Rosenbrock-Wanner method, Rodas4 (Hairer and Wanner, order 4 with an
embedded order-3 estimate, L-stable, stiffly accurate), stepping with this J.

The bare pressure enters the flow only through the initial value P(Lambda) = p, so
the forward sensitivity S = dX/dp obeys the variational equation dS/dtau = J S with
S(0) = e_P: the same generated J (``variational_rhs`` below is J S, printed
symbolically).

The right-hand side and margins are printed again (from the same specs, not retyped)
so that the stiff module is self-contained: numba caches a function per file, and a
cached integrator that called kernels of another file would not notice when those
change.
"""

from __future__ import annotations

import sympy as sp

# Rodas4 in the W-transformed form of Hairer's rodas.f (autonomous system):
#   (I/(h gamma) - J) U_i = F(y0 + sum_j a_ij U_j) + sum_j (c_ij/h) U_j,
#   y1 = y0 + sum_i m_i U_i,  error estimate U_6 (y1 minus the embedded solution).
# Coefficients: E. Hairer, G. Wanner, Solving ODEs II (1996), Sec. IV.7, Table 7.2
# transformed as in rodas.f (RODAS4 coefficients).
RODAS4 = {
    "gamma": 0.25,
    "a": {
        2: (1.544,),
        3: (0.9466785280815826, 0.2557011698983284),
        4: (3.314825187068521, 2.896124015972201, 0.9986419139977817),
        5: (1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950),
        6: (1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0),
    },
    "c": {
        2: (-5.6688,),
        3: (-2.430093356833875, -0.2063599157091915),
        4: (-0.1073529058151375, -9.594562251023355, -20.47028614809616),
        5: (7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160),
        6: (8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136, -6.058818238834054),
    },
    "m": (1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 1.0, 1.0),
    "order": 4,
}


def jacobian_specs(model, rg_specs=None):
    """KernelSpecs: the rg kernels the stiff integrator uses, the Jacobian, J S.

    rg_specs: the model's ``derive.rg.kernel_specs`` if already derived (not derived twice).
    A model's parameters stay trailing scalar arguments (``param_<name>``), as in rg_flow.
    """
    from .codegen import KernelSpec
    from .rg import kernel_specs

    specs = {sp_.name: sp_ for sp_ in (rg_specs if rg_specs is not None else kernel_specs(model))}
    reg = specs["regularized_rhs"]
    n = len(reg.outputs)  # the state (s, k, P, y, extras...)
    state = reg.args[:n]
    F = [e for _, e in reg.outputs]
    names = [nm.split("_")[0] for nm, _ in reg.outputs]  # ds, dk, dP, dy, ...
    J = [[sp.diff(f, v) for v in state] for f in F]
    what = ", ".join(map(str, state))
    jac = KernelSpec(
        "regularized_jac",
        reg.args,
        tuple((f"J_{names[i]}_{state[j]}", J[i][j]) for i in range(n) for j in range(n)),
        f"Exact Jacobian dF/d({what}) of regularized_rhs (row-major, {n * n} entries),\n"
        "differentiated symbolically in derive/jacobian.py.",
        reg.equation,
    )
    S = sp.symbols(" ".join(f"S_{v}" for v in state), real=True)
    e_P = ", ".join("1" if str(v) == "P" else "0" for v in state)
    var = KernelSpec(
        "variational_rhs",
        tuple(reg.args) + S,
        tuple((f"dS_{state[i]}", sum(J[i][j] * S[j] for j in range(n))) for i in range(n)),
        f"Forward sensitivity dS/dtau = J S of the arc-length flow, S = d({what})/dp\n"
        f"(the bare pressure enters only through P(Lambda) = p: S(0) = ({e_P})).",
        reg.equation,
    )
    # kernels the margins call (the double zero of a kernel of degree > 2 in q^2: derive.rg.newton_specs)
    helpers = [specs[n] for n in _HELPERS if n in specs]
    return helpers + [reg, specs["margins"], specs["margin_slopes"], jac, var]


_HELPERS = ("double_zero_newton_step", "double_zero_u", "extra_initial")


_AS_IN_RG_FLOW = ("regularized_rhs", "margins", "margin_slopes", "double_zero_newton_step", "double_zero_u",
                  "extra_initial")


def _rows(d):
    return {i: [(j, repr(float(v))) for j, v in enumerate(row)] for i, row in d.items()}


def stiff_module(model, filename="rg_stiff.py", rg_specs=None):
    """The GeneratedModule rg_stiff.py of a model (its parameters as trailing arguments)."""
    from .codegen import GeneratedModule, exp_in_s
    from .rg import state_context

    return GeneratedModule(
        filename=filename,
        derivation="derive.jacobian.jacobian_specs",
        template="rg_stiff.py.jinja",
        # the right-hand side and margins printed as in rg_flow (the same function, bit for bit);
        # the Jacobian and J S keep pow() for large powers
        specs=[exp_in_s([x], 16 if x.name in _AS_IN_RG_FLOW else 8)[0] for x in jacobian_specs(model, rg_specs)],
        context={
            "model_name": model.name,
            "parameters": [pp.name for pp in model.parameters],
            "pargs": "".join(f", param_{pp.name}" for pp in model.parameters),
            "gamma_ros": repr(RODAS4["gamma"]),
            "A": _rows(RODAS4["a"]),
            "C": _rows(RODAS4["c"]),
            "M": [(j, repr(float(v))) for j, v in enumerate(RODAS4["m"])],
            "order": RODAS4["order"],
            **state_context(model),
        },
    )
