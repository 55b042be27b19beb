"""Energy barriers (fits, Pogorelov, axisymmetric and Surface Evolver simulations) and thermal activation."""
