"""The D_R threshold -> 0 limit applied to a threshold root: the stiff twin of the kernels (touching regime)."""

from __future__ import annotations


def _stiff_twin(kernels):
    """(stiff kernels for touching_limit, available?): None means the paper's generated/rg_stiff.py."""
    if kernels is None:
        return None, True
    twin = getattr(kernels, "stiff", None)
    if callable(twin):  # a model's BoundKernels (shellbuckle.models)
        got = twin()
        return got, got is not None
    # a bare module: only the paper's rg_flow has a known twin
    return None, getattr(kernels, "MODEL_NAME", "") == "paper"
