"""Thermal simulation of the triangulated shell: BAOAB Langevin sampler, spectra, collapse pressures.

Modules: rng (checkpointable xoshiro256**), langevin (BAOAB in numba, checkpoints),
run (systems, sampling runs, block errors), model (the production shell on
generated/shell3d.py), spectrum (f_lm, harmonic theories), collapse (ramps, waiting
times, T = 0 threshold of the mesh), compare (against the RG flow), io (HDF5),
study (journaled grids), plots (figures of the study).  The command is shellbuckle/cli/simulate.py; the grids
run from research/simulation_study.py; the test energies are tests/simulate_testmodels.py.
docs/notes/simulation/ has the method, checks, cost and results.
"""
