"""A refactor moves no number: the golden records (tests/golden.py) recomputed and compared."""

import json

import golden
import pytest

with open(golden.PATH) as _fh:
    RECORDED = json.load(_fh)


@pytest.mark.parametrize("case,kind,kw", golden.CASES, ids=[c[0] for c in golden.CASES])
def test_golden_record(case, kind, kw):
    assert case in RECORDED, f"{case} has no golden record: run python tests/golden.py --write"
    new = golden.compute(kind, kw)
    assert golden.compare(case, RECORDED[case], new) == []
    if "flags" in RECORDED[case]:
        # new checks may add flags; a flag that was set must not vanish without the golden file saying so
        assert set(RECORDED[case]["flags"]) <= set(new["flags"])


def test_every_case_is_recorded_once():
    ids = [c[0] for c in golden.CASES]
    assert len(ids) == len(set(ids))
    assert set(ids) == set(RECORDED)
