"""derive: the SymPy derivations of shellbuckle (model -> specs -> generated/); `python -m derive` regenerates."""
