"""Issue 20 items 1 and 7: 3D barrier records whose `trusted` means right (validity.barrier, resolution, the
observed order of a three-mesh sequence, collapsed saddles), and properties of the saddle search that hold on
any machine (docs/notes/shapes/, "`barrier --method mesh|saddle`: resolution, error estimate and validity";
docs/notes/hard-cases.md)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from shellbuckle import errors, validity
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d import records
from shellbuckle.shell3d.mesh import icosphere


def _no_nan(s: str):
    return json.loads(s, parse_constant=lambda c: pytest.fail(f"JSON holds {c}"))


# --- the observed order and the error estimate (pure) ----------------------------------------------------------

@given(p=st.floats(1.0, 3.0), F0=st.floats(1e-9, 1.0), c=st.floats(-50.0, 50.0).filter(lambda c: abs(c) > 1e-3),
       n=st.integers(8, 60))
def test_observed_order_recovers_a_power_law_and_the_limit(p, F0, c, n):
    freqs = records.mesh_sequence("ico", n)
    h = [1.0 / f for f in freqs]
    F = [F0 + c * F0 * x**p for x in h]
    assert records.observed_order(h, F) == pytest.approx(p, rel=1e-6)
    est = records.sequence_estimate(h, F)
    assert est["order_confirmed"] == (abs(p - 2.0) <= records.ORDER_TOLERANCE)
    if est["order_confirmed"]:
        # the estimate bounds the true error of the finest value
        assert abs(F[0] - F0) <= est["error_estimate"] * (1 + 1e-9)
        assert abs(est["F_B_richardson"] - F0) <= est["F_B_richardson_error"] * (1 + 1e-9) + 1e-12 * F0
    else:
        assert est["error_estimate"] is None and est["F_B_richardson"] is None


def test_observed_order_is_none_for_an_oscillating_sequence():
    h = [1 / 30, 1 / 24, 1 / 19]
    assert records.observed_order(h, [1.0, 0.9, 0.95]) is None  # differences change sign
    est = records.sequence_estimate(h, [1.0, 0.9, 0.95])
    assert not est["order_confirmed"] and est["error_estimate"] is None
    assert records.sequence_estimate(h, [1.0, 0.99, 0.5])["order_confirmed"] is False  # order far from 2


def test_default_mesh_is_the_smallest_resolved_one_or_refused():
    assert records.default_vertices(1e5) == 10892  # docs/notes/shapes/: >= 1.5 edges per elastic length at gamma 1e5
    se = __import__("shellbuckle.shell3d.energy", fromlist=["ShellEnergy"]).ShellEnergy(icosphere(33), 1e5)
    assert records.edges_per_elastic_length(se) >= records.MIN_EDGES_PER_ELASTIC_LENGTH
    se32 = type(se)(icosphere(32), 1e5)
    assert records.edges_per_elastic_length(se32) < records.MIN_EDGES_PER_ELASTIC_LENGTH
    with pytest.raises(errors.InputError, match=r"needs vertices >= 32492, outside the allowed range \[40, 20000\]"):
        records.default_vertices(1e6)
    with pytest.raises(errors.InputError, match="vertices = 30"):
        records.barrier_record("saddle", 100.0, 0.3, 0.5, "ico", 30)


# --- records and the command ---------------------------------------------------------------------------------

def test_saddle_and_mesh_barriers_agree_with_the_axisymmetric_one_within_the_reported_estimate():
    """The differential test: gamma = 100 (a resolved mesh is small), p/p_c = 0.5, 642 vertices (2.1 edges per
    elastic length; sequence 642/362/252 V).  The saddle record is trusted, its observed order confirms 2, and
    F_B and the Richardson limit lie within their estimates (plus the axisymmetric reference's own error) of the
    axisymmetric barrier."""
    rec = records.barrier_record("saddle", 100.0, 0.3, 0.5, "ico", 642)
    assert rec["trusted"] and rec["flags"] == [] and rec["resolved"]
    assert rec["edges_per_elastic_length"] >= records.MIN_EDGES_PER_ELASTIC_LENGTH
    assert [s["n_vertices"] for s in rec["sequence"]] == [642, 362, 252] and all(s["accepted"] for s in rec["sequence"])
    assert abs(rec["observed_order"] - 2.0) <= records.ORDER_TOLERANCE
    ax, ax_err = rec["F_B_axisym"], rec["F_B_axisym_error"]
    assert abs(rec["F_B_over_YR2"] - ax) <= rec["error_estimate"] + ax_err
    assert abs(rec["F_B_richardson"] - ax) <= rec["F_B_richardson_error"] + ax_err
    assert rec["error_estimate"] < 0.1 * ax  # an estimate that says something
    assert validity.exit_code_of(rec["flags"]) == 0


def test_mesh_barrier_record_is_trusted_only_within_its_estimate():
    """The pole-constrained ("mesh") record: trusted only if its branch reached the force-free point on every mesh
    of a resolved sequence with a confirmed order, and then within its estimate of the axisymmetric barrier;
    otherwise its flags say why.  At gamma = 100 the branch never reaches its maximum (the barrier dimple is
    1.3 R0 deep, the sweep ends at 1 R0; the same at gamma 300 and 1e3, docs/notes/shapes/), so it is a lower bound:
    branch_incomplete, below the axisymmetric barrier."""
    rec = records.barrier_record("mesh", 100.0, 0.3, 0.5, "ico", 162)
    assert "resolved" in rec and "edges_per_elastic_length" in rec and rec["resolved"] is False
    if rec["trusted"]:
        assert abs(rec["F_B_over_YR2"] - rec["F_B_axisym"]) <= rec["error_estimate"] + rec["F_B_axisym_error"]
    else:
        assert set(validity.untrusted(rec["flags"])) & {"branch_incomplete", "under_resolved", "order_unconfirmed"}
    assert "branch_incomplete" in rec["flags"] and rec["F_B_over_YR2"] < rec["F_B_axisym"]
    assert rec["error_estimate"] is None and validity.exit_code_of(rec["flags"]) == errors.EXIT_OUTSIDE_VALIDITY


def test_under_resolved_barrier_command_is_flagged_and_its_json_is_finite(capsys):
    """162 vertices at gamma = 100 (1.06 edges per elastic length): an answer, flagged under_resolved, no error
    estimate (the 92-vertex mesh of the sequence is no saddle: order_unconfirmed), exit 5; --best-effort exit 0."""
    from shellbuckle.cli import main

    argv = ["barrier", "--gamma", "100", "--p-ratio", "0.5", "--method", "saddle", "--vertices", "162", "--json"]
    assert main(argv) == errors.EXIT_OUTSIDE_VALIDITY
    rec = _no_nan(capsys.readouterr().out)
    assert rec["resolved"] is False and rec["trusted"] is False
    assert {"under_resolved", "order_unconfirmed"} <= set(rec["flags"])
    assert rec["error_estimate"] is None and rec["F_B_richardson"] is None and rec["F_B_over_YR2"] > 0
    assert rec["edges_per_elastic_length"] < records.MIN_EDGES_PER_ELASTIC_LENGTH
    assert main(["--best-effort", *argv[:-1]]) == 0
    out = capsys.readouterr().out
    assert "NOT TRUSTED (order_unconfirmed, under_resolved)" in out and "UNDER-RESOLVED" in out


def test_collapsed_saddle_search_is_no_answer_and_exit_3(monkeypatch, capsys):
    """gamma = 1e4, p/p_c = 0.95, 1002 vertices, the plain search capped at 15 iterations: it leaves the index-1
    region (it collapsed on every one of the 60 symmetry-equivalent pole choices, docs/notes/hard-cases.md).  Whatever it
    ends in, a record that is not an index-1 saddle with F_B > 0 has F_B null, not_a_saddle and no_answer, exit 3,
    and JSON without NaN; the record agrees with an independent dense index check."""
    from shellbuckle.cli import main

    original = records.saddle_barrier
    seen = []

    def plain(*a, **kw):
        if seen:  # the record's second (trust-region) search: the same plain one again, deterministic; skip it
            return dict(seen[0])
        kw.update(trust=False, maxit=15, keep_state=True)
        r = original(*a, **kw)
        seen.append(r)
        return r

    monkeypatch.setattr(records, "saddle_barrier", plain)
    code = main(["barrier", "--gamma", "1e4", "--p-ratio", "0.95", "--method", "saddle", "--vertices", "1002",
                 "--json"])
    rec = _no_nan(capsys.readouterr().out)
    r = seen[0]
    accepted = r["is_saddle"] and r["F_B_over_YR2"] > 0
    if accepted:  # not on the machines tried; then the record must be an honest saddle answer
        assert rec["F_B_over_YR2"] == pytest.approx(r["F_B_over_YR2"]) and "not_a_saddle" not in rec["flags"]
        return
    assert code == errors.EXIT_NUMERICAL
    assert rec["F_B_over_YR2"] is None and {"not_a_saddle", "no_answer"} <= set(rec["flags"]) and not rec["trusted"]
    assert rec["F_B_last_iterate"] == pytest.approx(r["F_B_over_YR2"])
    assert len(rec["sequence"]) == 1  # no estimate from coarser meshes for an answer that does not exist
    # the index the record reports is the dense one
    m = mn.oriented(icosphere(10))
    ga = mn.gauge_of(m)
    from shellbuckle.shell3d.energy import ShellEnergy, critical_pressure

    se = ShellEnergy(m, 1e4, 0.3, 0.95 * critical_pressure(1e4))
    free = np.setdiff1d(np.arange(r["x"].size), ga.fixed(False))
    from test_shell3d_scale import dense_negative_count  # tests/ is on sys.path (conftest.py)

    neg = dense_negative_count(se.hessian(r["x"])[free][:, free].toarray())
    assert not r["is_saddle"] and (not r["converged"] or neg != 1)
    assert r["n_negative"] == min(neg, len(r["eigenvalues"]))


def test_axisym_barrier_command_goes_through_the_validity_contract(capsys):
    from shellbuckle.cli import main

    assert main(["barrier", "--gamma", "1e3", "--p-ratio", "0.5", "--json"]) == 0
    rec = _no_nan(capsys.readouterr().out)
    assert rec["trusted"] is True and rec["flags"] == [] and rec["converged"] is True and rec["method"] == "axisym"


# --- machine independence (item 7) ---------------------------------------------------------------------------

@pytest.mark.parametrize("n", [6, 10, 12])
def test_pole_vertex_does_not_depend_on_rounding(n):
    """The regular pole is one of 20-60 symmetry-equivalent vertices that tie to 1e-16; the choice must not
    depend on the last bit of a product (another BLAS kernel): perturbing the coordinates at the rounding level
    keeps it, and it is the tie of smallest index."""
    m = icosphere(n)
    iv = mn.regular_pole_vertex(m)
    d = m.vertices[m.disclinations()]
    dist = (m.vertices @ d.T).max(axis=1)
    ties = np.flatnonzero(dist <= dist.min() + 1e-12)
    assert ties.size >= 20 and iv == ties[0]
    rng = np.random.default_rng(n)
    for _ in range(5):
        v = m.vertices * (1 + 4e-16 * rng.standard_normal(m.vertices.shape))
        m2 = type(m)(v, m.triangles, m.kind, m.frequency)
        assert mn.regular_pole_vertex(m2) == iv


def test_lowest_eigenpairs_are_reproducible_run_to_run():
    """A fixed ARPACK start vector: two solves of one matrix give bit-identical eigenvalues (scipy >= 1.16
    draws a start from OS entropy when none is given)."""
    import scipy.sparse as sps

    from shellbuckle.shell3d.linalg import lowest_eigenpairs

    n = 400
    A = sps.diags([np.linspace(-1.0, 5.0, n), -0.3 * np.ones(n - 1), -0.3 * np.ones(n - 1)], [0, -1, 1], format="csr")
    a, va, _ = lowest_eigenpairs(A, 2)
    b, vb, _ = lowest_eigenpairs(A, 2)
    assert np.array_equal(a, b) and np.array_equal(np.abs(va), np.abs(vb))
    lam = np.linalg.eigvalsh(A.toarray())[:2]
    assert np.allclose(a, lam, rtol=1e-9, atol=1e-12)
    assert math.isfinite(a[0])
