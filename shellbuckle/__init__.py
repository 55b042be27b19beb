"""shellbuckle: buckling of thermally fluctuating spherical shells.

Baumgarten and Kierfeld, PRE 97, 052801 (2018): one-loop renormalization of
kappa, Y and p (after Kosmrlj and Nelson, PRX 7, 011002 (2017)), buckling
criteria, energy barriers and thermal activation.

The functions a user reaches for first (docs/reference/api.md), loaded on first use so
that ``import shellbuckle`` stays cheap (nothing is compiled or imported from
numba at import time):

    import shellbuckle as sb
    sb.critical_pressure(1.0, 1e8, "kn").pc_ratio      # p_c(T)/p_c(0)
    sb.flow(1.0, 1e8, 0.5)                             # kappa_R, Y_R, p_R, D_R over q
    sb.barrier(0.5, 1e8, 0.3, "num", tbar=1.0)         # F_B/(Y R0^2), F_B/kT
    sb.Scene.from_toml("my_shell.toml").run()          # a shell in physical units
    sb.sweep.load("results.csv")                       # a sweep as an xarray.Dataset

Everything else lives in the submodules (shellbuckle.rg, .barrier, .scenes, .sweep, .plots).
"""

__version__ = "0.1.0"

# name -> (module, attribute); attribute None: the module itself
_LAZY = {
    "critical_pressure": ("shellbuckle.api", "critical_pressure"),
    "flow": ("shellbuckle.api", "flow"),
    "barrier": ("shellbuckle.barrier", None),  # the package, callable: shellbuckle.api.barrier
    "pc_record": ("shellbuckle.api", "pc_record"),
    "Accuracy": ("shellbuckle.rg.flow", "Accuracy"),
    "Scene": ("shellbuckle.scenes", "Scene"),
    "Shell": ("shellbuckle.scenes", "Shell"),
    "run_scene": ("shellbuckle.scenes", "run_scene"),
    "run_sweep": ("shellbuckle.sweep", "run_sweep"),
    "load_sweep": ("shellbuckle.sweep.dataset", "load"),
    "plots": ("shellbuckle.plots", None),
    "infer": ("shellbuckle.infer", None),  # sb.infer.spectrum, sb.infer.buckling (issue 24)
    "sweep": ("shellbuckle.sweep", None),
}

__all__ = ["__version__", *sorted(_LAZY)]  # noqa: PLE0604


def __getattr__(name):
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'shellbuckle' has no attribute {name!r}") from None
    import importlib

    mod = importlib.import_module(module)
    value = mod if attr is None else getattr(mod, attr)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
