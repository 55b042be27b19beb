"""shellbuckle: buckling of thermally fluctuating spherical shells.

Baumgarten and Kierfeld, PRE 97, 052801 (2018): one-loop renormalization of
kappa, Y and p (after Kosmrlj and Nelson, PRX 7, 011002 (2017)), buckling
criteria, energy barriers and thermal activation.

Import what you need from the submodules (nothing is compiled at import time):

    from shellbuckle.rg.criteria import critical_pressure
    from shellbuckle.rg.flow import renormalized_flow, Accuracy
"""

__version__ = "0.1.0"
