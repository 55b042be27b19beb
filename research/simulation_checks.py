"""Correctness checks of the thermal sampler, printed for docs/notes/simulation/ (about a minute on one core).

1. BAOAB on harmonic oscillators (omega dt = 0.2 ... 1.6): <k x^2>/kT per oscillator.
2. Production shell (generated/shell3d.py), 42-vertex icosphere, gamma = 300, Tbar = 1e-3, p = 0.3 p_c(0):
   <y_k^2> lambda_k / kT per Hessian eigenmode (120 modes) and <f_lm^2> against the discrete harmonic theory.
3. Energy conservation at zero friction: std of the total energy for dt = 0.2, 0.1, 0.05 (ratio ~4 per halving).
4. Harmonic theory of the mesh against the continuum sphere kernel (p = 0, gamma = 1e3): N = 642 and 2562.
"""

import sys
from pathlib import Path

import numpy as np

from shellbuckle.simulate import langevin as L
from shellbuckle.simulate import run as R
from shellbuckle.simulate import spectrum as S
from shellbuckle.simulate.model import shell_system

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import simulate_testmodels as tm  # noqa: E402  (tests/simulate_testmodels.py: the test energies)


def kabsch(x, ref):
    P, Q = x.reshape(-1, 3), ref.reshape(-1, 3)
    pc, qc = P.mean(0), Q.mean(0)
    U, _, Vt = np.linalg.svd((P - pc).T @ (Q - qc))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return ((P - pc) @ (U @ D @ Vt) + qc).ravel()


k = np.array([1.0, 4.0, 16.0, 64.0])
f, p = tm.harmonic_oscillators(k)
lg = L.Langevin(f, p, L.Integrator(dt=0.2, kT=0.5, friction=1.0))
st = lg.start(np.zeros(4), seed=3)
s = np.empty((100_000, 4))
for i in range(s.shape[0]):
    lg.advance(st, 5)
    s[i] = k * st.x**2 / 0.5
m, e = R.block_error(s, 20)
print("1. oscillators <k x^2>/kT:", " ".join(f"{a:.4f}+-{b:.4f}" for a, b in zip(m, e)))

sy = shell_system(300.0, 1.0 / 3.0, "ico", 42)
pr = 0.3 * sy.pc0
kT = sy.kT_of_tbar(1e-3)
xm = S.minimize_enthalpy(sy.force, sy.params, sy.x_ref, pr)
H = sy.hessian(xm, pr).toarray()
lam, V = np.linalg.eigh(H)
keep = np.sort(np.argsort(np.abs(lam))[6:])
dt = 0.6 / np.sqrt(lam.max())
lg = L.Langevin(sy.force, sy.params, L.Integrator(dt=dt, kT=kT, friction=0.5 * np.sqrt(lam[keep].min())))
st = lg.start(xm, seed=11, pressure=pr)
proj = S.Projector(sy.x_ref, sy.tris, 3, l_min=2)
theory, _ = S.discrete_spectrum(H, xm, proj, kT)
n = 20000
ratio, flm = np.empty((n, keep.size)), np.empty((n, proj.l.size))
lg.advance(st, 200)
for i in range(n):
    lg.advance(st, 10)
    y = V[:, keep].T @ (kabsch(st.x, xm) - xm)
    ratio[i] = y * y * lam[keep] / kT
    flm[i] = proj(st.x)
mm, me = R.block_error(ratio, 20)
z = (mm - 1) / me
print(f"2. shell eigenmodes: mean ratio {mm.mean():.4f} (modes {keep.size}), min {mm.min():.3f}, max {mm.max():.3f}, "
      f"|z| < 2: {np.mean(np.abs(z) < 2):.2f}, |z| < 3: {np.mean(np.abs(z) < 3):.2f}; omega_max dt = 0.6")
fm = flm - flm.mean(0)
v, ve = R.block_error(fm * fm, 20)
ls, vl = proj.per_l(v / theory)
print("   <f_lm^2>/harmonic per l (mean over m):", " ".join(f"l={a}: {b:.4f}" for a, b in zip(ls, vl)),
      f"(typical error {np.mean(ve / theory):.4f} per mode)")

for dt in (0.2, 0.1, 0.05):
    lg = L.Langevin(sy.force, sy.params, L.Integrator(dt=dt, kT=sy.kT_of_tbar(1.0), friction=0.0))
    st = lg.start(S.minimize_enthalpy(sy.force, sy.params, sy.x_ref, 0.0), seed=2)
    en = []
    for _ in range(int(200 / dt) // 4):
        lg.advance(st, 4)
        en.append(st.enthalpy + lg.kinetic(st))
    en = np.array(en)
    print(f"3. NVE dt = {dt}: std(E)/kT = {en.std() / sy.kT_of_tbar(1.0):.3e}, drift/kT = "
          f"{(en[-len(en) // 4:].mean() - en[:len(en) // 4].mean()) / sy.kT_of_tbar(1.0):.2e}")

for nv in (642, 2562):
    sy = shell_system(1e3, 1.0 / 3.0, "ico", nv)
    P = S.Projector(sy.x_ref, sy.tris, 12, l_min=2)
    v = S.discrete_spectrum_sparse(sy.hessian(sy.x_ref, 0.0), sy.x_ref, P, 1.0)
    ls, vl = P.per_l(v)
    r = (1 / vl) / S.sphere_kernel(ls, 1e-3, 1.0, 1.0 / 3.0, 0.0)
    print(f"4. N = {nv}: D_mesh/D_sphere at l = 2..12:", " ".join(f"{x:.4f}" for x in r))
