"""The sampler's fast and parallel force kernels against the exact one, and the bench's operation count (issue 23)."""

from __future__ import annotations

import ast

import numba
import numpy as np
import pytest

from generated import shell3d as _k
from generated import shell3d_sampler as _s
from shellbuckle.errors import InputError
from shellbuckle.simulate.langevin import Integrator, Langevin
from shellbuckle.simulate.model import shell_force, shell_system


def _perturbed(sy, scale, seed=0):
    rng = np.random.default_rng(seed)
    return sy.x_ref + scale * rng.standard_normal(sy.x_ref.size)


@pytest.fixture(scope="module")
def shells():
    return {k: shell_system(1e4, n_vertices=642, kernel=k) for k in ("exact", "fast", "parallel")}


@pytest.mark.parametrize("scale,p", [(1e-3, 0.0), (3e-2, 0.02)])
def test_fast_force_equals_exact_to_rounding(shells, scale, p):
    """The reverse-accumulated gradient is the same function as the differentiated one: equal to rounding, at a
    thermal and at a strongly deformed configuration under pressure."""
    ex, fa = shells["exact"], shells["fast"]
    x = _perturbed(ex, scale)
    ge, gf = np.zeros_like(x), np.zeros_like(x)
    ee = ex.force(x, ge, p, ex.params)
    ef = fa.force(x, gf, p, fa.params)
    assert abs(ef - ee) <= 1e-13 * abs(ee)
    assert np.max(np.abs(gf - ge)) <= 1e-12 * np.max(np.abs(ge))


def test_parallel_equals_fast_bit_for_bit(shells):
    """Each vertex gathers its triangles in ascending order: the serial sums, with any number of threads."""
    fa, pa = shells["fast"], shells["parallel"]
    x = _perturbed(fa, 2e-2, seed=3)
    gf = np.zeros_like(x)
    ef = fa.force(x, gf, 0.01, fa.params)
    for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
        numba.set_num_threads(threads)
        gp = np.zeros_like(x)
        ep = pa.force(x, gp, 0.01, pa.params)
        assert ep == ef and np.array_equal(gp, gf)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def test_default_is_the_exact_path(shells):
    """No landed trajectory moves: the default force is generated/shell3d.energy_gradient, and a fast run agrees with
    the exact one until the rounding difference grows (50 steps: to 1e-9), while both reproduce themselves."""
    assert shell_system(1e4, n_vertices=162).force is shell_force
    ex, fa = shells["exact"], shells["fast"]
    it = Integrator(dt=0.2, kT=ex.kT_of_tbar(10.0), friction=0.2)
    runs = {}
    for name, sy in (("exact", ex), ("exact again", ex), ("fast", fa)):
        lg = Langevin(sy.force, sy.params, it)
        st = lg.start(sy.x_ref, 7)
        lg.advance(st, 50)
        runs[name] = st.x.copy()
    x = np.zeros_like(runs["exact"])
    e_direct, g_direct = _k.energy_gradient(runs["exact"], *ex.params[:3], ex.params[3], 0.0, ex.params[4])
    assert ex.force(runs["exact"], x, 0.0, ex.params) == e_direct and np.array_equal(x, g_direct)
    assert np.array_equal(runs["exact"], runs["exact again"])
    assert np.max(np.abs(runs["fast"] - runs["exact"])) < 1e-9  # equal to rounding, grown over 50 steps


def test_bad_kernel_and_strength_are_input_errors():
    with pytest.raises(InputError, match="kernel = 'bogus'"):
        shell_system(1e4, n_vertices=42, kernel="bogus")
    with pytest.raises(InputError, match="self_avoid"):
        shell_system(1e4, n_vertices=42, self_avoid=-1.0)
    with pytest.raises(InputError, match="surface energy"):
        shell_system(1e4, n_vertices=42, model="tension", model_params={"tension": 0.5}, kernel="fast")


def test_kernel_ops_counts_the_source(tmp_path):
    """The bench's counter on a source whose operations are known by construction, and the reverse-mode claim."""
    from shellbuckle.bench.sampler import kernel_ops, step_cost

    src = tmp_path / "k.py"
    src.write_text("import math\ndef f(a, b):\n    t = (1.0/2.0)*a + b*b - a\n    return t / math.sqrt(b)\n")
    assert kernel_ops(src, ("f",)) == {"f": {"flops": 4, "divsqrt": 2}}
    new = kernel_ops(_s.__file__, ("tri_curv_vjp",))["tri_curv_vjp"]["flops"]
    old = kernel_ops(_k.__file__, ("tri_curv_vjp",))["tri_curv_vjp"]["flops"]
    assert old > 3 * new  # reverse accumulation through the CSE of w . q
    tree = ast.parse(open(_s.__file__).read())
    assert not any(isinstance(n, ast.BinOp) and isinstance(n.op, ast.Pow) for n in ast.walk(tree))  # no pow()
    c = step_cost(642, 1280)
    assert c["flops_per_vertex"] > 2 * new and c["bytes_per_vertex"] > 100


def test_peer_skips_with_a_message(monkeypatch):
    import builtins

    from shellbuckle.bench import peer

    real = builtins.__import__

    def fake(name, *a, **kw):
        if name == "openmm":
            raise ImportError("No module named 'openmm'")
        return real(name, *a, **kw)

    monkeypatch.setattr(builtins, "__import__", fake)
    assert "pip install" in peer.available()
