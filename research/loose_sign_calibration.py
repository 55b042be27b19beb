"""Are loose-flow KN margins trusted only where their sign is right?  (docs/notes/numerics/,
"Loose sign flows".)  For each (Tbar, gamma), pressures across [p_c - 0.3, p_c + 0.05],
densely within 0.01 of p_c (the window/gap scans), at p_c -+ 1e-7 ... 1e-4 and at p_c, margins at rtol 1e-10 and at
scan_rtol; a loose margin is trusted as the code does (rg.margin.MarginCache.sign).

    python research/loose_sign_calibration.py   # ~1 min on one core
    python research/loose_sign_calibration.py --criterion dr --scan-rtol 1e-6   # D_R, kappa likewise
"""

from __future__ import annotations

import numpy as np

from shellbuckle.rg.criteria import critical_pressure, margin
from shellbuckle.rg.margin import _R_TRUST

# D_R, kappa: loose signs are not counted as trusted this close to the root (the guard tried in
# the session of issue 11, not adopted: docs/notes/numerics/, "Loose flows for D_R and kappa")
_NEAR_ROOT = 1e-6
from shellbuckle.rg.flow import Accuracy  # noqa: E402

TBARS = (1e-3, 1.6e-3, 3e-3, 6e-3, 0.01, 0.0123, 0.1, 1.0, 10.0, 100.0, 1000.0)
GAMMAS = (1e8, 1e4)


def main():
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("--criterion", default="kn", choices=("kn", "dr", "kappa"))
    ap.add_argument("--scan-rtol", type=float, nargs="*", default=[1e-6, 1e-5, 1e-4])
    ap.add_argument("--guard", action="store_true", help="(dr, kappa) no trusted loose sign within 1e-6 of p_c")
    args = ap.parse_args()
    crit = args.criterion
    tight = Accuracy()
    pts = []
    for g in GAMMAS:
        for t in TBARS:
            res = critical_pressure(t, g, crit, Accuracy(p_tol=1e-8, dr_method="threshold"))
            if res.pc_ratio is None:  # (kappa: no root where D_R reaches 0 first) around the D_R root
                res = critical_pressure(t, g, "dr", Accuracy(p_tol=1e-8, dr_method="threshold"))
            pc = res.pc_threshold if res.pc_threshold is not None else res.pc_ratio
            near = np.array([1e-7, 1e-6, 3e-6, 1e-5, 1e-4])
            ps = np.concatenate([np.linspace(pc - 0.3, pc + 0.05, 36), pc + np.linspace(-0.01, 0.01, 41), [0.0],
                                 pc + near, pc - near])
            pts += [(t, g, p, margin(crit, p, t, g, tight).value, pc) for p in ps]
    print(f"{len(pts)} pressures at {len(TBARS) * len(GAMMAS)} (Tbar, gamma)")
    print("| scan_rtol | safety | trusted | wrong sign among trusted | worst trusted |loose - tight| / scan_rtol |")
    print("|---|---|---|---|---|")
    print(f"criterion {crit}")
    for sr in args.scan_rtol:
        la = Accuracy.beyond_honoured(rtol=sr, atol=sr * 1e-2, max_steps=64)  # sign-only flows
        loose = [margin(crit, p, t, g, la) for t, g, p, _, _ in pts]
        for safety in (10.0, 100.0):
            n = bad = 0
            worst = 0.0
            for (_, _, p, a, pc), m in zip(pts, loose):
                clean = m.summary.status not in ("max_steps", "failed") and m.note == "" \
                    and m.summary.min_r > _R_TRUST * tight.dr_threshold
                if crit != "kn" and args.guard and abs(p - pc) <= _NEAR_ROOT:
                    clean = False
                if clean and abs(m.value) > safety * sr:
                    n += 1
                    bad += (a > 0.0) != (m.value > 0.0)
                    if a > -0.0499 and m.value > -0.0499:  # not clipped at the h (kappa) stop
                        worst = max(worst, abs(a - m.value) / sr)
            print(f"| {sr:g} | {safety:g} | {n} | {bad} | {worst:.1f} |")


if __name__ == "__main__":
    main()
