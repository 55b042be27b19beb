import os
import sys

HERE = os.path.dirname(__file__)
sys.path.insert(0, HERE)  # tests/paper_forms.py
sys.path.insert(0, os.path.dirname(HERE))  # the checkout (derive/, generated/, shellbuckle/)

try:  # profiles of the property-based tests: "ci" (default: fixed seed, few examples) and "long" (a deep run)
    from hypothesis import HealthCheck, settings

    _QUIET = [HealthCheck.too_slow, HealthCheck.function_scoped_fixture, HealthCheck.data_too_large]
    settings.register_profile("ci", max_examples=12, derandomize=True, deadline=None, database=None,
                              suppress_health_check=_QUIET, print_blob=True)
    settings.register_profile("long", max_examples=1500, derandomize=False, deadline=None,
                              suppress_health_check=_QUIET, print_blob=True)
except ImportError:  # pragma: no cover
    settings = None


def pytest_configure(config):
    """`pytest --hypothesis-profile=long` for a deep run; without it the "ci" profile."""
    if settings is not None and not config.getoption("hypothesis_profile", None):
        settings.load_profile("ci")
