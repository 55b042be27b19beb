"""The substrate's axisymmetric barrier: below its dimple onset the shell has no dimple state and the barrier is
refused by name (NoDimpleState); the onset measured two ways (the force minimum's root, the sweep's zero or
refusal) agrees, lies above the model's Pogorelov onset and falls with gamma (issue 22, docs/notes/models.md)."""

import math

import numpy as np
import pytest

from shellbuckle import errors
from shellbuckle.barrier import axisym as A
from shellbuckle.barrier import model_pogorelov as MP

SUB = {"model": "substrate", "model_params": {"K": 1.0}}


def test_force_shape_detector_on_synthetic_curves():
    """Concave rise then fall through zero (the paper's force): no refusal; concave rise then convex rise without
    a zero (the substrate below its onset): refused at the third rising slope after the bend."""
    z = np.linspace(0.0, 1.0, 41)
    assert A.no_dimple_state(z, np.sin(np.pi * z)) is None  # bends over and reaches zero at z = 1
    f = z - 0.8 * z**2 + 1.2 * np.maximum(z - 0.5, 0.0) ** 3 * 10  # bend, then convex growth, always > 0
    assert np.all(f[1:] > 0)
    i = A.no_dimple_state(z, f)
    assert i is not None and z[i] > 0.4
    assert A.no_dimple_state(z, z**2) is None  # convex from the start: no bend seen, nothing decided


def test_substrate_below_onset_is_refused_by_name():
    with pytest.raises(A.NoDimpleState) as exc:
        A.barrier(1e3, 0.3, 0.7, refine=False, **SUB)
    assert isinstance(exc.value, errors.InputError)  # bad input, exit 2: no barrier exists at this pressure
    msg = str(exc.value)
    assert "p_ratio = 0.7" in msg and "no dimple state" in msg and "positive minimum" in msg


def test_onset_two_ways_above_pogorelov_and_falling_with_gamma():
    """The onset from Brent on the force minimum separates the sweep's refusals from its barriers (0.01 either
    side), lies above the model's Pogorelov onset (h_max finite from 0.870 p_c(0) = 0.615 p_c(model), nu = 0.3) and
    falls from gamma 1e3 to 1e4 (measured 0.8808 -> 0.8475 at the default meshes)."""
    on3 = A.dimple_onset(1e3, 0.3, bracket=(0.7, 0.95), **SUB)
    on4 = A.dimple_onset(1e4, 0.3, bracket=(0.7, 0.95), **SUB)
    y3, y4 = on3["p_on_over_p_c_model"], on4["p_on_over_p_c_model"]
    with pytest.raises(A.NoDimpleState):
        A.barrier(1e3, 0.3, y3 - 0.01, refine=False, **SUB)
    above = A.barrier(1e3, 0.3, y3 + 0.01, refine=False, **SUB)
    assert above.F_B_over_YR2 > 0 and above.zeta_B_over_R0 < on3["zeta_on"]  # the saddle lies before the fold
    mb = MP.bind("substrate", {"K": 1.0})
    assert math.isinf(MP.h_max(mb, 0.86, 0.3)) and math.isfinite(MP.h_max(mb, 0.88, 0.3))
    pog = 0.87 / math.sqrt(2.0)
    assert pog < y4 < y3 < 1.0


def test_papers_deepest_barrier_is_not_refused():
    """The paper's shell at gamma 1e3, p/p_c = 0.3 (zeta_B = 0.47 R0, the deepest barrier of its table) passes the
    detector: its force falls to zero after the bend."""
    r = A.barrier(1e3, 0.3, 0.3, refine=False)
    assert r.zeta_B_over_R0 > 0.4
    assert A.no_dimple_state(r.zeta, r.force) is None
