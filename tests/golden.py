"""Golden records: the answers of a fixed set of inputs, recorded before a change and compared after it.

    python tests/golden.py --write      # record tests/data/golden_records.json (say why in the commit)
    python tests/golden.py --add        # record only the cases not yet in the file (new cases)
    python tests/golden.py              # compare the current code against the file (also tests/test_golden.py)

A refactor moves no number: tests/test_golden.py recomputes every case and compares its answer keys
with the recorded ones at the case's stated accuracy (ANSWER_KEYS: values; flags are compared as sets).
A deliberate change of a number (a bug fixed, a better computation) rewrites the file in the same commit
and says so in docs/ with the old value and the new.
"""

from __future__ import annotations

import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
PATH = os.path.join(HERE, "data", "golden_records.json")

# (case id, kind, kwargs).  pc: shellbuckle.api.pc_record; barrier: shellbuckle.api.barrier.
CASES = [
    *[(f"pc-{c}-{t:g}", "pc", dict(criterion=c, tbar=t, gamma=1e8)) for c in ("dr", "kn") for t in (0.01, 1.0, 100.0)],
    *[(f"pc-kappa-{t:g}", "pc", dict(criterion="kappa", tbar=t, gamma=1e8)) for t in (1.0, 100.0)],
    *[(f"pc-activation-{m}", "pc", dict(criterion="activation", tbar=1.0, gamma=1e8, barrier_model=m))
      for m in ("num", "app")],
    ("pc-combined-dr-1", "pc", dict(criterion="combined-dr", tbar=1.0, gamma=1e8)),
    ("pc-combined-kn-1", "pc", dict(criterion="combined-kn", tbar=1.0, gamma=1e8)),
    ("pc-dr-gamma1e5-1", "pc", dict(criterion="dr", tbar=1.0, gamma=1e5)),
    ("pc-tension-dr-1", "pc", dict(criterion="dr", tbar=1.0, gamma=1e8, model="tension",
                                   model_params={"tension": 0.5})),
    ("pc-tension-kn-1", "pc", dict(criterion="kn", tbar=1.0, gamma=1e8, model="tension",
                                   model_params={"tension": 0.5})),
    ("pc-substrate-dr-1", "pc", dict(criterion="dr", tbar=1.0, gamma=1e8, model="substrate")),
    ("pc-asymmetric-dr-1", "pc", dict(criterion="dr", tbar=1.0, gamma=1e8, model="paper-asymmetric")),
    ("barrier-num", "barrier", dict(p_ratio=0.5, gamma=1e8, nu=1 / 3, model="num", tbar=1.0)),
    ("barrier-pogorelov", "barrier", dict(p_ratio=0.5, gamma=1e8, nu=1 / 3, model="pogorelov", tbar=1.0)),
    ("barrier-axisym-1e4", "barrier", dict(p_ratio=0.5, gamma=1e4, nu=0.3, model="simulate")),
    # one 3D saddle (shell3d.records.barrier_record, 642 vertices and its 0.8n, 0.64n sequence; ~3 s)
    ("saddle-gamma100-642", "saddle", dict(method="saddle", gamma=100.0, nu=0.3, p_ratio=0.6, n_vertices=642)),
    # one scene (every row of the built-in red blood cell scene; ~2 s)
    ("scene-red_blood_cell", "scene", dict(scene="red_blood_cell")),
]

# the keys that are answers (not costs); relative tolerance per key (the accuracy each is computed to)
ANSWER_KEYS = {
    "pc_ratio": 1e-7, "q_star_over_q_el": 1e-5, "l_star_over_R0": 1e-5,
    "F_B_over_YR0sq": 1e-9, "F_B_over_kT": 1e-9,
    # the saddle: Newton to a stationary point, F_B second order in its position error; the error estimate and
    # order from three such solves
    "F_B_over_YR2": 1e-8, "error_estimate": 1e-6, "observed_order": 1e-6, "pc_Pa": 1e-7,
}
# the axisymmetric simulation's Newton solves converge to ~1e-10 relative; fits are closed forms
KIND_TOL = {"barrier-axisym-1e4": {"F_B_over_YR0sq": 1e-7}}


def compute(kind: str, kw: dict) -> dict:
    if kind == "pc":
        from shellbuckle.api import pc_record

        rec = pc_record(**kw)
        return {k: rec.get(k) for k in ("pc_ratio", "q_star_over_q_el", "l_star_over_R0", "flags", "trusted")}
    if kind == "barrier":
        from shellbuckle.api import barrier

        b = barrier(**kw)
        return {"F_B_over_YR0sq": b.F_B_over_YR0sq, "F_B_over_kT": b.F_B_over_kT}
    if kind == "saddle":
        from shellbuckle.shell3d.records import barrier_record

        rec = barrier_record(**kw)
        return {k: rec.get(k) for k in ("F_B_over_YR2", "error_estimate", "observed_order", "flags", "trusted")}
    if kind == "scene":
        import glob

        from shellbuckle.scenes import Scene, run_scene

        root = os.path.join(os.path.dirname(HERE), "shellbuckle", "scenes")
        (path,) = glob.glob(os.path.join(root, "**", kw["scene"] + ".toml"), recursive=True)
        d = run_scene(Scene.from_toml(path)).to_dict()
        out = {}
        for r in d["critical_pressures"]:  # keys "pc_ratio[criterion]": compared at pc_ratio's tolerance
            for k in ("pc_ratio", "pc_Pa", "q_star_over_q_el", "l_star_over_R0"):
                out[f"{k}[{r['criterion']}]"] = r[k]
            out[f"flags[{r['criterion']}]"] = r["flags"]
        for r in d["barriers"]:
            for k in ("F_B_over_YR0sq", "F_B_over_kT"):
                out[f"{k}[{r['model']}@{r['p_ratio']:.6g}]"] = r[k]
        return out
    raise ValueError(kind)


def compare(case: str, old: dict, new: dict) -> list[str]:
    """Differences between a recorded and a recomputed answer (empty: the same)."""
    out = []
    keys = sorted((set(old) | set(new)) - {"flags", "trusted"})
    for k in keys:
        base = k.split("[", 1)[0]
        if base == "flags":
            if sorted(old.get(k) or []) != sorted(new.get(k) or []):
                out.append(f"{case}: {k} recorded {old.get(k)!r}, now {new.get(k)!r}")
            continue
        if base not in ANSWER_KEYS:
            continue
        tol = KIND_TOL.get(case, {}).get(base, ANSWER_KEYS[base])
        a, b = old.get(k), new.get(k)
        if a is None and b is None:
            continue
        if (a is None) != (b is None) or not math.isclose(a, b, rel_tol=tol, abs_tol=1e-300):
            out.append(f"{case}: {k} recorded {a!r}, now {b!r} (rel tol {tol:g})")
    return out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    sys.path.insert(0, os.path.dirname(HERE))
    if "--add" in argv:
        with open(PATH) as fh:
            old = json.load(fh)
        added = {cid: compute(kind, kw) for cid, kind, kw in CASES if cid not in old}
        with open(PATH, "w") as fh:
            json.dump({**old, **added}, fh, indent=1, sort_keys=True)
            fh.write("\n")
        print(f"added {len(added)} records to {PATH}: {', '.join(added) or '-'}")
        return 0
    new = {cid: compute(kind, kw) for cid, kind, kw in CASES}
    if "--write" in argv:
        with open(PATH, "w") as fh:
            json.dump(new, fh, indent=1, sort_keys=True)
            fh.write("\n")
        print(f"wrote {len(new)} records to {PATH}")
        return 0
    with open(PATH) as fh:
        old = json.load(fh)
    diffs = [d for cid in new for d in compare(cid, old.get(cid, {}), new[cid])]
    print("\n".join(diffs) or f"all {len(new)} records agree")
    return 1 if diffs else 0


if __name__ == "__main__":
    raise SystemExit(main())
