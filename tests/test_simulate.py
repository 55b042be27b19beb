"""Thermal sampler (shellbuckle.simulate): random numbers, equipartition, reproducibility, resume, energy conservation."""

import numpy as np
import pytest
import simulate_testmodels as tm  # tests/simulate_testmodels.py (test energies)

from shellbuckle.simulate import langevin as L
from shellbuckle.simulate import rng
from shellbuckle.simulate import run as R
from shellbuckle.simulate import spectrum as S


def test_xoshiro_reference_stream():
    # xoshiro256** from state (1, 2, 3, 4): the reference implementation's first outputs
    s = np.array([1, 2, 3, 4], dtype=np.uint64)
    assert [int(rng.next_u64(s)) for _ in range(4)] == [11520, 0, 1509978240, 1215971899390074240]


def test_normals_moments():
    out = np.empty(200_000)
    rng.fill_normal(rng.seed_state(7), out)
    n = out.size
    assert abs(out.mean()) < 4 / np.sqrt(n)
    assert abs(out.var() - 1) < 4 * np.sqrt(2 / n)
    assert abs((out**4).mean() - 3) < 4 * np.sqrt(96 / n)


def test_baoab_harmonic_equipartition_is_exact():
    # BAOAB samples a harmonic potential exactly at any stable dt: here omega dt up to 1.6
    k = np.array([1.0, 4.0, 16.0, 64.0])
    f, p = tm.harmonic_oscillators(k)
    lg = L.Langevin(f, p, L.Integrator(dt=0.2, kT=0.5, friction=1.0))
    st = lg.start(np.zeros(4), seed=3)
    samples = np.empty((20_000, 4))
    for i in range(samples.shape[0]):
        lg.advance(st, 5)
        samples[i] = k * st.x**2 / 0.5
    mean, err = R.block_error(samples, 20)
    assert np.all(np.abs(mean - 1) < 4 * err), (mean, err)
    assert np.all(err < 0.03)


def _kabsch(x, ref):
    P, Q = x.reshape(-1, 3), ref.reshape(-1, 3)
    pc, qc = P.mean(0), Q.mean(0)
    U, _, Vt = np.linalg.svd((P - pc).T @ (Q - qc))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return ((P - pc) @ (U @ D @ Vt) + qc).ravel()


@pytest.fixture(scope="module")
def small_shell():
    from shellbuckle.simulate.model import shell_system

    return shell_system(gamma=300.0, nu=1.0 / 3.0, mesh="ico", n_vertices=42)


def test_shell_equipartition_per_mode_and_spectrum(small_shell):
    # production kernels (generated/shell3d.py) on the 42-vertex icosphere at small T and p = 0.3 p_c(0):
    # every Hessian eigenmode holds kT/2, and <f_lm^2> matches the discrete harmonic theory
    sy = small_shell
    p = 0.3 * sy.pc0
    kT = sy.kT_of_tbar(1e-3)
    xm = S.minimize_enthalpy(sy.force, sy.params, sy.x_ref, p)
    H = sy.hessian(xm, p).toarray()
    lam, V = np.linalg.eigh(H)
    keep = np.sort(np.argsort(np.abs(lam))[6:])
    assert lam[keep].min() > 0
    dt = 0.6 / np.sqrt(lam.max())
    lg = L.Langevin(sy.force, sy.params, L.Integrator(dt=dt, kT=kT, friction=0.5 * np.sqrt(lam[keep].min())))
    st = lg.start(xm, seed=11, pressure=p)
    proj = S.Projector(sy.x_ref, sy.tris, 3, l_min=2)
    theory, _ = S.discrete_spectrum(H, xm, proj, kT)
    n = 4000
    ratio, flm = np.empty((n, keep.size)), np.empty((n, proj.l.size))
    lg.advance(st, 200)
    for i in range(n):
        lg.advance(st, 10)
        y = V[:, keep].T @ (_kabsch(st.x, xm) - xm)
        ratio[i] = y * y * lam[keep] / kT
        flm[i] = proj(st.x)
    mode_mean, mode_err = R.block_error(ratio, 10)
    # all 120 modes together: the mean ratio is 1 to within the statistics and the O(dt^2) bias
    assert abs(mode_mean.mean() - 1) < 0.03
    z = (mode_mean - 1) / mode_err
    assert np.mean(np.abs(z) < 3) > 0.9
    fm = flm - flm.mean(0)
    var, var_err = R.block_error(fm * fm, 10)
    assert np.all(np.abs(var / theory - 1) < np.maximum(4 * var_err / theory, 0.05))


def test_seeded_run_is_bit_for_bit_reproducible(small_shell):
    sy = small_shell
    it = L.Integrator(dt=0.2, kT=sy.kT_of_tbar(10.0), friction=0.3)
    a = R.sample(sy, it, 600, 50, seed=5, pressure=0.2 * sy.pc0)
    b = R.sample(sy, it, 600, 50, seed=5, pressure=0.2 * sy.pc0)
    c = R.sample(sy, it, 600, 50, seed=6, pressure=0.2 * sy.pc0)
    assert np.array_equal(a.final_state.x, b.final_state.x)
    assert np.array_equal(a.enthalpy, b.enthalpy) and np.array_equal(a.volume, b.volume)
    assert not np.array_equal(a.final_state.x, c.final_state.x)


def test_checkpoint_resume_equals_uninterrupted_run(small_shell, tmp_path):
    sy = small_shell
    it = L.Integrator(dt=0.2, kT=sy.kT_of_tbar(10.0), friction=0.3)
    ck = tmp_path / "run.npz"
    whole = R.sample(sy, it, 800, 40, seed=9, pressure=0.1 * sy.pc0, pressure_rate=1e-4 * sy.pc0)
    first = R.sample(sy, it, 400, 40, seed=9, pressure=0.1 * sy.pc0, pressure_rate=1e-4 * sy.pc0, checkpoint=ck)
    second = R.resume(sy, it, ck, 400, 40)
    assert first.final_state.step == 400 and second.final_state.step == 800
    assert np.array_equal(second.final_state.x, whole.final_state.x)
    assert np.array_equal(second.final_state.v, whole.final_state.v)
    assert np.array_equal(second.final_state.rng_state, whole.final_state.rng_state)
    assert np.array_equal(np.concatenate([first.enthalpy, second.enthalpy]), whole.enthalpy)


def test_energy_conservation_at_zero_friction_is_second_order(small_shell):
    # friction 0: velocity Verlet; the energy error shrinks by ~4 when dt halves
    sy = small_shell
    xm = S.minimize_enthalpy(sy.force, sy.params, sy.x_ref, 0.0)
    spread = []
    for dt in (0.2, 0.1):
        lg = L.Langevin(sy.force, sy.params, L.Integrator(dt=dt, kT=sy.kT_of_tbar(1.0), friction=0.0))
        st = lg.start(xm, seed=2)
        e = []
        for _ in range(int(40 / dt) // 4):
            lg.advance(st, 4)
            e.append(st.enthalpy + lg.kinetic(st))
        spread.append(np.std(e))
    assert 3.0 < spread[0] / spread[1] < 5.0, spread


def test_scene_effect_simulation_is_parsed_and_refuses_unresolvable_gamma():
    from shellbuckle.scenes import Effects, Scene, SceneError, run_scene

    with pytest.raises(SceneError, match="effects.simulation"):
        Effects(simulation=["monte-carlo"])
    sc = Scene.from_dict({"shell": {"gamma": 1e8}, "conditions": {"tbar": 1.0}, "effects": {"simulation": ["thermal"]}})
    res = run_scene(sc)
    (e,) = [c for c in res.critical_pressures if c.effect == "simulation"]
    assert e.pc_ratio is None and "needs more than 2562 vertices" in e.note
    assert "pc:simulation-thermal" in res.cost.computed and res.cost.simulated_steps == 0


def test_simulate_cli_writes_hdf5_and_resumes(tmp_path):
    h5py = pytest.importorskip("h5py")
    from shellbuckle.cli import main

    out, ck = tmp_path / "a.h5", tmp_path / "a.npz"
    args = ["simulate", "--gamma", "300", "--tbar", "1", "--n-vertices", "162", "--l-max", "4", "--no-progress",
            "--checkpoint", str(ck)]
    assert main(args + ["--steps", "400", "--out", str(out)]) == 0
    assert main(args + ["--steps", "200", "--resume", "--out", str(tmp_path / "b.h5")]) == 0
    with h5py.File(out) as h:
        assert h["trajectory/volume"].shape == (40,) and h["trajectory/flm"].shape == (40, 21)
        assert np.all(h["spectrum/D"][:] > 0)
    with h5py.File(tmp_path / "b.h5") as h:
        assert h["trajectory/step"][0] == 410 and h["trajectory/step"][-1] == 600


def test_simulation_criterion_in_api_and_sweep_spec():
    from shellbuckle.api import ALL_CRITERIA, pc_record
    from shellbuckle.sweep import SweepSpec

    assert "simulation" in ALL_CRITERIA
    spec = SweepSpec.from_dict({"axes": {"criterion": "simulation", "tbar": [1.0, 10.0], "gamma": 1e3}})
    assert [p.criterion for p in spec.points()] == ["simulation", "simulation"]
    with pytest.raises(ValueError, match="2562 vertices"):
        pc_record("simulation", 1.0, 1e8)


def test_spring_network_potential_energy_equipartition():
    # an energy written here (not generated/shell3d.py): a Hookean spring network on the 42-vertex
    # icosphere; at small T the mean potential energy is (3N - 6) kT / 2 (6 rigid zero modes)
    f, p, x0, _ = tm.spring_shell(frequency=2, k=100.0)
    kT = 1e-4
    g = np.zeros_like(x0)
    H0 = f(x0, g, 0.0, p)
    lg = L.Langevin(f, p, L.Integrator(dt=0.5 / np.sqrt(600.0), kT=kT, friction=1.0))
    st = lg.start(x0, seed=4)
    lg.advance(st, 500)
    pe = np.empty(8000)
    for i in range(pe.size):
        lg.advance(st, 10)
        pe[i] = (st.enthalpy - H0) / (0.5 * kT * (x0.size - 6))
    mean, err = R.block_error(pe, 16)
    assert abs(mean - 1) < max(4 * err, 0.01), (mean, err)


def test_mesh_pc0_brackets_the_zero_of_the_lowest_internal_eigenvalue(small_shell):
    # the mesh's T = 0 threshold (approached from the stable side, docs/notes/simulation/): the lowest internal
    # Hessian eigenvalue of the compressed sphere is positive 0.5 % below it and negative 0.5 % above it
    from shellbuckle.simulate.collapse import lowest_internal_eigenvalue, mesh_pc0

    sy = small_shell
    r = mesh_pc0(sy)
    assert r["root_step"] < 1e-4 * sy.pc0 and r["last_stable_p"] <= r["pc0_mesh"]
    for f, sign in ((0.995, 1.0), (1.005, -1.0)):
        p = f * r["pc0_mesh"]
        x = S.minimize_enthalpy(sy.force, sy.params, sy.x_ref, p)
        assert sign * lowest_internal_eigenvalue(sy, x, p) > 0.0
