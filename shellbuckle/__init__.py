"""shellbuckle: buckling of thermally fluctuating spherical shells."""
