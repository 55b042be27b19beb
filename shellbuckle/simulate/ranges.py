"""Allowed ranges of the simulation's command-line parameters (registered in the one table, shellbuckle.params)."""

from shellbuckle import params

params.register(
    params.Range("sim_gamma", params.GAMMA_MIN, 1e8, lo_open=True, doc="gamma of the simulated shell (the mesh must "
                 "resolve l_el = pi R0 gamma^-1/4)"),
    params.Range("sim_nu", -1.0, 0.5, lo_open=True, doc="Poisson ratio of the triangulated shell"),
    params.Range("sim_vertices", 12, 20_000, integer=True, doc="vertices of the simulated mesh"),
    params.Range("sim_steps", 1, 10**10, integer=True, doc="Langevin steps"),
    params.Range("sample_every", 1, 10**8, integer=True, doc="steps between samples"),
    params.Range("sim_dt", 1e-6, 2.0, doc="BAOAB time step (units R0 sqrt(m/Y))"),
    params.Range("friction", 0.0, 1e3, doc="Langevin friction rate"),
    params.Range("p_rate", -10.0, 10.0, doc="ramp rate d(p/p_c(0))/dt"),
    params.Range("seed", 0, 2**63 - 1, integer=True, doc="random seed"),
    params.Range("l_max", 2, 60, integer=True, doc="largest spherical-harmonic degree recorded"),
    params.Range("burn_in", 0, 10**9, integer=True, doc="samples dropped before the spectrum"),
    params.Range("equilibration_steps", 1, 10**8, integer=True, doc="Langevin steps at the starting pressure "
                 "before a --stop-on-collapse run (its thermal reference volume)"),
)
