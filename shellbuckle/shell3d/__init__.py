"""Triangulated 3D shell: meshes, energy (generated/shell3d.py), constrained minima, saddles, shapes."""
