"""Allowed ranges of the 3D-shell command-line parameters (registered in the one table, shellbuckle.errors)."""

from shellbuckle import params

params.register(
    params.Range("shape_vertices", 40, 20000, integer=True, doc="3D mesh vertex count (about; 10n^2+2 or 12n^2+2)"),
    params.Range("shape_steps", 2, 400, integer=True, doc="indentation steps of a shapes sweep"),
    params.Range("shape_zeta_max", 0.0, 2.0, lo_open=True, doc="largest pole indentation zeta/R0 of a sweep"),
    params.Range("shape_dr2_max", 0.0, 1.0, lo_open=True, doc="largest variance Delta R^2/R0^2 of a shapes sweep"),
    params.Range("shape_p_ratio", 0.0, 1.05, lo_open=True, hi_open=True, doc="p/p_c of a 3D shell"),
)
