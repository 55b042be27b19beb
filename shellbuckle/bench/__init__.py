"""Speed benches: rg (the flow and p_c against a lambdify + solve_ivp baseline), sweep (throughput per backend),
shell3d (a constrained minimisation of the 3D shell against the old path).  Each returns rows; the command
`shellbuckle bench [rg|sweep|shell3d]` (shellbuckle/cli/bench.py) prints them."""
