"""Energy barriers (fits, Pogorelov, axisymmetric and Surface Evolver simulations) and thermal activation.

The package is also callable: ``shellbuckle.barrier(p_ratio, gamma, nu, model, tbar=...)``
is :func:`shellbuckle.api.barrier` (docs/reference/api.md), so that ``sb.barrier(...)`` works
whether or not this subpackage has been imported (importing it sets the attribute
``barrier`` of ``shellbuckle`` to this package).
"""

import sys as _sys
import types as _types


class _CallablePackage(_types.ModuleType):
    def __call__(self, *args, **kwargs):
        from shellbuckle.api import barrier

        return barrier(*args, **kwargs)


_sys.modules[__name__].__class__ = _CallablePackage
