"""A test model with a q^8 term (kernel of degree 4 in q^2): D += kappa_8 q^8, kappa_8 fixed.

Generated once into tests/data/models/q8/ (python -m derive --model tests/data/models/q8.py --out
tests/data/models/q8) for tests/test_roots_certified.py: a kernel of degree > 3 in q^2 through the
whole solver (the double zero by Newton's method, the dip resolution of the flow, the certified scan).
"""
import sympy as sp

from derive.model import PAPER_VERTEX_TERMS, R0, Coupling, Parameter, ShellModel, Y, kappa, paper_couplings, paper_vertices

k8 = Parameter("kappa8", 0.1, 0.0, 100.0, "q^8 bending kappa_8 q_el^4/kappa")
kappa_8 = sp.Symbol("kappa_8", positive=True)
V3, V4 = paper_vertices()
MODEL = ShellModel(
    name="test-q8",
    couplings=paper_couplings() + (Coupling("kappa_8", kappa_8, 8, kappa_8, (1, 4), False,
                                            value=k8.symbol * kappa**2 * R0**2 / Y, doc="q^8 bending"),),
    cubic=V3, quartic=V4, vertex_terms=PAPER_VERTEX_TERMS, parameters=(k8,),
    doc="A test model: D += kappa_8 q^8 (kernel of degree 4 in q^2), kappa_8 fixed.",
)
