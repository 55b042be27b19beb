"""Surface Evolver as a peer of the axisymmetric barrier solver (issue 7, last section).

``generated/evolver_shell.fe.jinja`` (from derive/templates/) is rendered (jinja2, StrictUndefined) into an
Evolver datafile for the shell of Baumgarten & Kierfeld PRE 97, 052801 in dimensionless
units (Y = 1, R0 = 1, kappa = 1/gamma, p = p_ratio * 4 gamma^(-1/2)):

* surface: a cube whose faces are triangulated about their centres (24 triangles, the
  Evolver convention for quadrilateral faces), refined ``refinements`` times by edge
  midpoints and projected to the unit sphere after every refinement.  Vertex count
  3 * 4^(r+1) + 2: r = 3 -> 770, r = 4 -> 3074, r = 5 -> 12290 (the paper's
  count, so this is the paper's triangulation family).  The six face centres are 4-fold
  disclinations.  The mesh is rotated so that two antipodal cube corners (regular 6-fold
  vertices, 54.7 deg away from the nearest disclination) are the poles (``pole="corner"``,
  default) -- or the face centres, i.e. disclinations, are the poles (``pole="face"``).
* stretching: Evolver's ``linear_elastic`` (St Venant-Kirchhoff in the Green strain,
  plane stress, per reference area), modulus Y = 1, Poisson ratio nu; reference = the
  projected polyhedron (form factors created by Evolver from the initial facets);
* bending: ``star_perp_sq_mean_curvature``, E = sum_v (h - h0)^2 A_v/3, modulus 2 kappa so
  that E_b = (kappa/2) int (2H - 2H0)^2; h0 per vertex = the discrete h of the reference
  polyhedron (``h0="discrete"``, default: the reference is exactly moment free, the analogue
  of the axisymmetric solver's choice) or h0 = 1/R0 (``h0="uniform"``, the paper's H0);
* pressure: a body with PRESSURE p (energy -p V).

Single dimple: the south pole vertex is fixed; after relaxing the sphere under pressure the
north pole vertex is fixed at z0 = z_south + 2R(p) (its relaxed position) and then moved down
to z0 - zeta, minimising at every step.  F_B = max F(zeta) - F(0), located by a parabola through
the three highest points of the sampled curve.
"""

from __future__ import annotations

import importlib.util
import math
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

# generated/evolver_shell.fe.jinja: derive/templates/evolver_shell.fe.jinja, copied there by `python -m derive`
TEMPLATE_DIR = Path(importlib.util.find_spec("generated").origin).parent
TEMPLATE = "evolver_shell.fe.jinja"


class EvolverNotFound(RuntimeError):
    pass


# ---------------------------------------------------------------------------------
# Mesh
# ---------------------------------------------------------------------------------


def cube_sphere(refinements: int, pole: str = "corner"):
    """Vertices (unit sphere) and triangles of the refined, projected cube."""
    cv = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    idx = {tuple(v): i for i, v in enumerate(cv)}
    verts = [v / np.linalg.norm(v) for v in cv]
    tris = []
    for axis in range(3):
        for s in (-1, 1):
            c = np.zeros(3)
            c[axis] = s
            a1, a2 = [(axis + 1) % 3, (axis + 2) % 3]
            # quad corners in cyclic order, oriented so that (u x w) . c > 0
            corners = []
            for (i, j) in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                q = c.copy()
                q[a1], q[a2] = i, j
                corners.append(idx[tuple(q)])
            if s < 0:
                corners = corners[::-1]
            ci = len(verts)
            verts.append(c)
            for k in range(4):
                tris.append((ci, corners[k], corners[(k + 1) % 4]))
    V = np.array(verts)
    T = np.array(tris)
    # orientation: outward normals
    n = np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]])
    flip = np.einsum("ij,ij->i", n, V[T].mean(axis=1)) < 0
    T[flip] = T[flip][:, [0, 2, 1]]
    for _ in range(refinements):
        V, T = _subdivide(V, T)
    if pole == "corner":
        a = np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0)
        V = V @ _rotation_to_z(a).T
    elif pole != "face":
        raise ValueError(f"pole = {pole!r} must be 'corner' or 'face'")
    return V, T


def _rotation_to_z(a):
    ez = np.array([0.0, 0.0, 1.0])
    v = np.cross(a, ez)
    s, c = np.linalg.norm(v), float(a @ ez)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K * ((1 - c) / s**2)


def _subdivide(V, T):
    edges = {}
    newV = list(V)

    def mid(i, j):
        key = (min(i, j), max(i, j))
        if key not in edges:
            m = V[i] + V[j]
            newV.append(m / np.linalg.norm(m))
            edges[key] = len(newV) - 1
        return edges[key]

    newT = []
    for a, b, c in T:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        newT += [(a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca)]
    return np.array(newV), np.array(newT)


def discrete_mean_curvature(V, T):
    """Per-vertex h = (1/2) F.N/N.N of star_perp_sq_mean_curvature (F = area gradient,
    N = volume gradient), for the reference polyhedron."""
    F = np.zeros_like(V)
    N = np.zeros_like(V)
    for k in range(3):
        i, j, l = T[:, k], T[:, (k + 1) % 3], T[:, (k + 2) % 3]
        n = np.cross(V[j] - V[i], V[l] - V[i])  # 2 A nhat
        A2 = np.linalg.norm(n, axis=1)[:, None]
        nh = n / A2
        # d(area)/d x_i = (1/2) nhat x (x_l - x_j)
        np.add.at(F, i, 0.5 * np.cross(nh, V[l] - V[j]))
        # d(volume)/d x_i = (1/6) x_j x x_l
        np.add.at(N, i, np.cross(V[j], V[l]) / 6.0)
    return 0.5 * np.einsum("ij,ij->i", F, N) / np.einsum("ij,ij->i", N, N)


def form_factors(V, T):
    """linear_elastic reference Gram entries s11, s12, s22 of (v2 - v1, v3 - v1) per facet."""
    a, b = V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]]
    return np.stack([np.einsum("ij,ij->i", a, a), np.einsum("ij,ij->i", a, b), np.einsum("ij,ij->i", b, b)], 1)


def mesh_edges(T):
    """Unique oriented edges and, per triangle, signed 1-based edge numbers (head to tail)."""
    emap = {}
    elist = []
    faces = []
    for tri in T:
        f = []
        for k in range(3):
            a, b = int(tri[k]), int(tri[(k + 1) % 3])
            if (a, b) in emap:
                f.append(emap[(a, b)])
            elif (b, a) in emap:
                f.append(-emap[(b, a)])
            else:
                elist.append((a, b))
                emap[(a, b)] = len(elist)
                f.append(len(elist))
        faces.append(f)
    return elist, faces


# ---------------------------------------------------------------------------------
# Rendering
# ---------------------------------------------------------------------------------


def render_datafile(gamma, nu, p_ratio, refinements=3, steps=30, zeta_max=None, pole="corner",
                    h0="discrete", sweeps=None, cg=5) -> tuple[str, dict]:
    import jinja2

    p = p_ratio * 4.0 / math.sqrt(gamma)
    V, T = cube_sphere(refinements, pole)
    if h0 == "discrete":
        hz = discrete_mean_curvature(V, T)
    elif h0 == "uniform":
        hz = np.ones(len(V))
    else:
        raise ValueError(f"h0 = {h0!r} must be 'discrete' or 'uniform'")
    elist, faces = mesh_edges(T)
    south = int(np.argmin(V[:, 2]))
    north = int(np.argmax(V[:, 2]))
    anchor = int(np.argmin(np.abs(V[:, 2]) + 10 * (np.hypot(V[:, 0], V[:, 1]) < 0.5)))
    if zeta_max is None:
        # Pogorelov-type estimate of the barrier depth, zeta_B ~ 0.7 gamma^(-1/2) (p/p_c)^(-2) ... times 2.5
        zeta_max = min(2.5 * 0.055 * math.sqrt(1e4 / gamma) * (0.5 / p_ratio) ** 2, 1.0)
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
                             undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    ctx = dict(
        gamma=gamma, nu=nu, p_ratio=p_ratio, pressure=p, kappa=1.0 / gamma,
        refinements=refinements, pole=pole, h0_mode=h0,
        vertices=[(i + 1, *V[i], hz[i]) for i in range(len(V))],
        edges=[(k + 1, a + 1, b + 1) for k, (a, b) in enumerate(elist)],
        faces=[(k + 1, *f, *ff) for k, (f, ff) in enumerate(zip(faces, form_factors(V, T)))],
        south=south + 1, north=north + 1,
        steps=steps, zeta_max=zeta_max,
        sweeps=sweeps or 30, cg=cg,
        anchor=anchor + 1, anchor_x=float(V[anchor, 0]), anchor_y=float(V[anchor, 1]),
    )
    text = env.get_template(TEMPLATE).render(**ctx)
    meta = dict(n_vertices=len(V), n_facets=len(T), n_edges=len(elist), south=south + 1, north=north + 1,
                pressure=p, zeta_max=zeta_max, h0_min=float(hz.min()), h0_max=float(hz.max()))
    return text, meta


# ---------------------------------------------------------------------------------
# Running Evolver
# ---------------------------------------------------------------------------------


def evolver_executable() -> str:
    exe = shutil.which("evolver")
    if exe is None:
        raise EvolverNotFound("Surface Evolver ('evolver') is not on PATH; on Debian/Ubuntu: "
                              "apt-get install -y evolver-nox")
    return exe



def parse_output(out: str) -> dict:
    states = []
    z0 = None
    relax_its = []
    pc = []
    for line in out.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "STATE" and len(parts) == 7:
            states.append([float(v) for v in parts[1:]])
        elif parts[0] == "Z0" and len(parts) == 3:
            z0 = (float(parts[1]), float(parts[2]))
        elif parts[0] == "RELAXED" and len(parts) == 3:
            relax_its.append(int(parts[1]))
        elif parts[0] == "PC" and len(parts) == 5:
            pc.append([float(v) for v in parts[1:]])
    return dict(states=np.array(states).reshape(-1, 6), z0=z0, relax_its=relax_its, pc=np.array(pc).reshape(-1, 4),
                done="DONE" in out.split())


def _run(datafile_text: str, commands: str, timeout: float, keep: str | None = None):
    exe = evolver_executable()
    with tempfile.TemporaryDirectory(prefix="shellbuckle_evolver_") as tmp:
        d = Path(keep) if keep else Path(tmp)
        d.mkdir(parents=True, exist_ok=True)
        (d / "shell.fe").write_text(datafile_text)
        (d / "run.cmd").write_text(commands + "\nquit\n")
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([exe, "-x", "-f", "run.cmd", "shell.fe"], cwd=d, stdin=subprocess.DEVNULL,
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
        except subprocess.TimeoutExpired as e:
            raise RuntimeError(f"evolver timed out after {timeout} s") from e
        dt = time.perf_counter() - t0
        out = proc.stdout
        (d / "evolver.log").write_text(out) if keep else None
    return out, dt


def _parabola_max(x, y):
    """Vertex of the parabola through three points (x sorted)."""
    A = np.vstack([x**2, x, np.ones(3)]).T
    a, b, c = np.linalg.solve(A, y)
    if a >= 0:
        i = int(np.argmax(y))
        return float(x[i]), float(y[i])
    xm = -b / (2 * a)
    return float(xm), float(c - b * b / (4 * a))


def evolver_barrier(gamma: float, nu: float, p_ratio: float, refinements: int = 3, steps: int = 30,
                    timeout: float = 600, zeta_max: float | None = None, pole: str = "corner",
                    h0: str = "discrete", keep: str | None = None) -> dict:
    """Single-dimple barrier from Surface Evolver (units Y R0^2, lengths R0).

    Returns F_B_over_YR2 (parabola through the three highest sampled points of F(zeta) - F(0)),
    zeta_B_over_R0, the raw curve (zeta, F - F0, E_stretch, E_bend, V), n_vertices, seconds."""
    text, meta = render_datafile(gamma, nu, p_ratio, refinements, steps, zeta_max, pole, h0)
    out, dt = _run(text, "run_barrier()", timeout, keep)
    res = parse_output(out)
    st = res["states"]
    if not res["done"] or len(st) < 2:
        tail = "\n".join(out.splitlines()[-15:])
        raise RuntimeError(f"evolver run incomplete ({len(st)} states parsed); output tail:\n{tail}")
    zeta, E = st[:, 0], st[:, 2]
    F = E - E[0]
    i = int(np.argmax(F))
    if i == 0 or i == len(F) - 1:
        has_max = False
        zB, FB = float(zeta[i]), float(F[i])
    else:
        has_max = True
        zB, FB = _parabola_max(zeta[i - 1:i + 2], F[i - 1:i + 2])
    return dict(
        gamma=gamma, nu=nu, p_ratio=p_ratio, refinements=refinements, pole=pole, h0=h0,
        F_B_over_YR2=FB, zeta_B_over_R0=zB, has_maximum=has_max,
        F_B_sampled=float(F[i]), n_vertices=meta["n_vertices"], n_facets=meta["n_facets"],
        seconds=dt, z0_over_R0=res["z0"][1] if res["z0"] else float("nan"),
        R_sphere=res["z0"][1] / 2 if res["z0"] else float("nan"),
        zeta=zeta.tolist(), F=F.tolist(), E_stretch=st[:, 3].tolist(), E_bend=st[:, 4].tolist(),
        volume=st[:, 5].tolist(), relax_sweeps=res["relax_its"],
    )


def evolver_critical_pressure(gamma: float, nu: float, refinements: int = 3, x_start: float = 0.9,
                              x_stop: float = 1.3, dx: float = 0.02, timeout: float = 600) -> dict:
    """p_c,SE of the triangulated sphere (paper Appendix B.A): raise p/p_c from x_start in
    steps dx, relaxing (CG + Newton) from the previous state with only the south pole fixed and
    the north pole on the z axis; buckled = the mean vertex distance from the centroid drops
    below 0.9 R0 (the paper's criterion).  Returns the scan and the first buckled p/p_c.

    Caveat: the sphere is perfect up to round-off and the mesh symmetric, so a Newton
    minimiser can stay on the unstable spherical branch somewhat above the true instability;
    a conjugate-gradient/Newton scan gives an upper bound like the paper's procedure."""
    text, meta = render_datafile(gamma, nu, x_start, refinements, 1, 0.1)
    out, dt = _run(text, f"pc_scan({x_start}, {x_stop}, {dx})", timeout)
    pc = parse_output(out)["pc"]
    buckled = [row[0] for row in pc if row[3] < 0.9]
    # volume criterion: V more than 2 % below the linear extrapolation of the first two points
    vol_buckled = float("nan")
    if len(pc) >= 3:
        slope = (pc[1, 2] - pc[0, 2]) / (pc[1, 0] - pc[0, 0])
        for row in pc[2:]:
            if row[2] < 0.98 * (pc[0, 2] + slope * (row[0] - pc[0, 0])):
                vol_buckled = float(row[0])
                break
    return dict(gamma=gamma, nu=nu, refinements=refinements, n_vertices=meta["n_vertices"],
                scan=pc.tolist(), p_c_SE_over_p_c=buckled[0] if buckled else float("nan"),
                p_c_SE_volume_over_p_c=vol_buckled,
                last_stable=max([row[0] for row in pc if row[3] >= 0.9], default=float("nan")), seconds=dt)


def compare(gamma: float, nu: float, p_ratio: float, refinements: int = 3, steps: int = 30,
            timeout: float = 600, pole: str = "corner", h0: str = "discrete", out=None, progress: bool = False) -> dict:
    """Evolver barrier beside shellbuckle.barrier.axisym.barrier at the same point, with the ratio.

    out: called with each line of the comparison table (default: none; `python -m shellbuckle.cli.evolver`
    prints them)."""
    from shellbuckle.barrier.axisym import barrier
    from shellbuckle.progress import Progress

    with Progress(2, label="runs", enabled=progress) as bar:
        bar.set_label("Surface Evolver")
        ev = evolver_barrier(gamma, nu, p_ratio, refinements=refinements, steps=steps, timeout=timeout, pole=pole,
                             h0=h0)
        bar.update()
        bar.set_label("axisym barrier")
        ax = barrier(gamma, nu, p_ratio)
        bar.update()
    out = out or (lambda line: None)
    g15 = gamma**1.5
    rows = [
        ("", "Surface Evolver", "axisym", "ratio SE/axisym"),
        ("F_B gamma^1.5", f"{ev['F_B_over_YR2'] * g15:.4f}", f"{ax.F_B_over_YR2 * g15:.4f}",
         f"{ev['F_B_over_YR2'] / ax.F_B_over_YR2:.3f}"),
        ("zeta_B/R0", f"{ev['zeta_B_over_R0']:.4f}", f"{ax.zeta_B_over_R0:.4f}",
         f"{ev['zeta_B_over_R0'] / ax.zeta_B_over_R0:.3f}"),
        ("2R(p)/R0", f"{ev['z0_over_R0']:.5f}", f"{2 * ax.R_sphere:.5f}", f"{ev['z0_over_R0'] / (2 * ax.R_sphere):.5f}"),
        ("mesh", f"{ev['n_vertices']} vertices", f"{ax.n_elements} elements", ""),
        ("time [s]", f"{ev['seconds']:.1f}", f"{ax.seconds:.1f}", ""),
    ]
    out(f"gamma = {gamma:g}, nu = {nu:g}, p/p_c = {p_ratio:g} (p_c = 4 gamma^-1/2); Evolver: cube r = {refinements}, "
        f"pole = {pole}, h0 = {h0}, {steps} steps{'' if ev['has_maximum'] else '  (NO interior maximum!)'}")
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    for r in rows:
        out("  ".join(c.rjust(w[i]) for i, c in enumerate(r)))
    return dict(evolver=ev, axisym=ax.to_json(), ratio=ev["F_B_over_YR2"] / ax.F_B_over_YR2)
