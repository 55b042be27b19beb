"""The validity contract (shellbuckle/validity.py): one table of flags, documented, applied per kind."""

import math
import os
import re

import pytest

from shellbuckle import validity

DOCS = os.path.join(os.path.dirname(__file__), "..", "docs", "reference", "errors.md")


def test_docs_errors_embeds_the_flag_table():
    text = open(DOCS).read()
    m = re.search(r"<!-- flags-table -->\n(.*?)\n<!-- /flags-table -->", text, re.S)
    assert m, "docs/reference/errors.md lacks the <!-- flags-table --> block"
    assert m.group(1).strip() == validity.flags_table().strip(), "regenerate it with validity.flags_table()"


def test_undocumented_flag_is_refused():
    with pytest.raises(RuntimeError, match="undocumented"):
        validity.pc({"pc_ratio": 0.5, "flags": ["made_up"]})


@pytest.mark.parametrize("value", [math.nan, math.inf, None])
def test_a_non_finite_answer_is_never_trusted(value):
    rec = validity.pc({"pc_ratio": value, "converged": True})
    assert rec["pc_ratio"] is None and not rec["trusted"] and "no_answer" in rec["flags"]
    rec = validity.barrier({"F_B_over_YR2": value, "error_estimate": math.nan})
    assert rec["F_B_over_YR2"] is None and rec["error_estimate"] is None and not rec["trusted"]


def test_under_resolved_barrier_is_untrusted_and_exits_5():
    rec = validity.barrier({"F_B_over_YR2": 1e-7, "resolved": False, "converged": True})
    assert rec["flags"] == ["under_resolved"] and not rec["trusted"]
    assert validity.exit_code_of(rec["flags"]) == 5
    assert validity.exit_code_of(rec["flags"], best_effort=True) == 0


def test_numerical_failure_outranks_outside_validity():
    assert validity.exit_code_of(["under_resolved", "not_a_saddle"]) == 3
    assert validity.exit_code_of(["boundary", "non_interval", "q_star_bracket_dependent"]) == 0
    assert validity.status_of({"flags": ["boundary", "paper_component"]}) == "untrusted: paper_component"
