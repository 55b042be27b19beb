"""Renormalization: the one-loop RG flow, the buckling criteria on it, and their accuracy."""
