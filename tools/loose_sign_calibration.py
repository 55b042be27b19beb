"""Are loose-flow KN margins trusted only where their sign is right?  (docs/numerics.md,
"Loose sign flows".)  For each (Tbar, gamma), pressures across [p_c - 0.3, p_c + 0.05],
densely within 0.01 of p_c (the window/gap scans), margins at rtol 1e-10 and at
scan_rtol; a loose margin is trusted as the code does (criteria._Counter.sign).

    python tools/loose_sign_calibration.py   # ~1 min on one core
"""

from __future__ import annotations

import numpy as np

from shellbuckle.rg.criteria import _R_TRUST, critical_pressure, margin
from shellbuckle.rg.flow import Accuracy

TBARS = (1e-3, 1.6e-3, 3e-3, 6e-3, 0.01, 0.0123, 0.1, 1.0, 10.0, 100.0, 1000.0)
GAMMAS = (1e8, 1e4)


def main():
    tight = Accuracy()
    pts = []
    for g in GAMMAS:
        for t in TBARS:
            pc = critical_pressure(t, g, "kn", Accuracy(p_tol=1e-8)).pc_threshold
            pc = pc if pc is not None else critical_pressure(t, g, "kn", Accuracy(p_tol=1e-8)).pc_ratio
            ps = np.concatenate([np.linspace(pc - 0.3, pc + 0.05, 36), pc + np.linspace(-0.01, 0.01, 41), [0.0]])
            pts += [(t, g, p, margin("kn", p, t, g, tight).value) for p in ps]
    print(f"{len(pts)} pressures at {len(TBARS) * len(GAMMAS)} (Tbar, gamma)")
    print("| scan_rtol | safety | trusted | wrong sign among trusted | worst trusted |loose - tight| / scan_rtol |")
    print("|---|---|---|---|---|")
    for sr in (1e-6, 1e-5, 1e-4):
        la = Accuracy(rtol=sr, atol=sr * 1e-2, max_steps=256)
        loose = [margin("kn", p, t, g, la) for t, g, p, _ in pts]
        for safety in (10.0, 100.0):
            n = bad = 0
            worst = 0.0
            for (_, _, _, a), m in zip(pts, loose):
                clean = m.summary.status not in ("max_steps", "failed") and m.note == "" \
                    and m.summary.min_r > _R_TRUST * tight.dr_threshold
                if clean and abs(m.value) > safety * sr:
                    n += 1
                    bad += (a > 0.0) != (m.value > 0.0)
                    if a > -0.0499 and m.value > -0.0499:  # not clipped at the h stop
                        worst = max(worst, abs(a - m.value) / sr)
            print(f"| {sr:g} | {safety:g} | {n} | {bad} | {worst:.1f} |")


if __name__ == "__main__":
    main()
