"""The `shapes` command: 3D enthalpy curves F(zeta) or F(Delta R^2), forward and reverse, as CSV, and the shapes
as PNG (shellbuckle.shell3d.shapes computes them)."""

from __future__ import annotations

import csv

from shellbuckle.cli import options
from shellbuckle.shell3d import minimize as mn
from shellbuckle.shell3d import (
    ranges,  # noqa: F401  (registers the shape_* ranges)
    shapes,
)
from shellbuckle.shell3d.energy import ShellEnergy, critical_pressure
from shellbuckle.shell3d.mesh import MESHES, frequency_for


def add_cli(subparsers):
    """Add the ``shapes`` subcommand."""
    sp = subparsers.add_parser("shapes", help="3D enthalpy curves F(zeta) forward/reverse (CSV) and shapes (PNG)")
    options.add_argument(sp, "--gamma", "barrier_gamma", required=True, help="Foeppl-von Karman number Y R0^2/kappa")
    options.add_argument(sp, "--nu", default=0.3, help="Poisson ratio")
    options.add_argument(sp, "--p-ratio", "shape_p_ratio", required=True,
                         help="p/p_c with p_c = 4 gamma^(-1/2) Y/R0 (with --model p/p_c(model), its classical p_c)")
    sp.add_argument("--mesh", choices=sorted(set(MESHES) - {"icosahedral"}), default="ico")
    options.add_argument(sp, "--vertices", "shape_vertices", default=1442, help="about this many vertices")
    sp.add_argument("--pole", choices=["regular", "disclination"], default="regular",
                    help="put the constrained pole on a regular vertex or on a disclination")
    options.add_argument(sp, "--zeta-max", "shape_zeta_max", default=None,
                        help="largest indentation (R0); default 3x Pogorelov")
    options.add_argument(sp, "--steps", "shape_steps", default=30)
    sp.add_argument("--no-reverse", action="store_true", help="forward sweep only")
    sp.add_argument("--constraint", choices=["z", "dr2", "both"], default="z",
                    help="z: pole distance (S fixed); dr2: the variance Delta R^2 about the centroid, z free, "
                         "from the compressed sphere; both: Delta R^2 at the fixed pole indentation --zeta")
    options.add_argument(sp, "--dr2-max", "shape_dr2_max", default=None,
                        help="dr2: largest Delta R^2 (R0^2); default 2 x that of the axisymmetric barrier shape")
    options.add_argument(sp, "--zeta", "shape_zeta_max", default=None,
                        help="both: the fixed pole indentation (R0); default the axisymmetric zeta_B")
    sp.add_argument("--csv", default=None, help="write the curves here (default: stdout)")
    sp.add_argument("--png", default=None, help="write depth maps and 3D views of selected states here")
    sp.add_argument("--export", metavar="FILE", default=None,
                    help="write the forward state of largest F (and, as FILE with _last before the suffix, the last "
                         "forward state) for ParaView; format from the suffix (.vtk, .vtu, .ply, ...; needs meshio)")
    options.add_model_args(sp)  # the model's surface energy on the mesh (shellbuckle/shell3d/energy.py)
    sp.set_defaults(func=cmd_shapes)
    return sp


def cmd_shapes(a) -> int:
    if a.export:
        from shellbuckle.shell3d.export import check_path

        check_path(a.export, "--export")
    m = mn.oriented(MESHES[a.mesh](frequency_for(a.mesh, a.vertices)), a.pole)
    model, model_params = options.model_choice(a)
    if model is None and not model_params:
        se = ShellEnergy(m, a.gamma, a.nu, a.p_ratio * critical_pressure(a.gamma))
    else:
        from shellbuckle.barrier.meridian import model_pc_ratio

        model = model or "paper"
        p = a.p_ratio * critical_pressure(a.gamma) * model_pc_ratio(model, model_params)
        se = ShellEnergy(m, a.gamma, a.nu, p, model=model, model_params=model_params)
    ga = mn.gauge_for(se)
    if a.constraint == "z":
        zmax = a.zeta_max or min(3 * mn.pogorelov_zeta(a.gamma, a.p_ratio), 1.0)
        rows, states, _ = shapes.enthalpy_curves(se, ga, zmax, a.steps, reverse=not a.no_reverse)
        head = ["direction", "zeta_over_R0", "F_over_YR2", "force_over_YR0", "converged", "second_order",
                "n_dimples"]
    else:
        rows, states = shapes.variance_rows(se, ga, a.p_ratio, a.constraint, a.steps, dr2_max=a.dr2_max, zeta=a.zeta,
                                            reverse=not a.no_reverse)
        head = ["direction", "dR2_over_R0sq", "F_over_YR2", "multiplier", "zeta_over_R0", "converged",
                "second_order", "n_dimples"]
    ok = head.index("second_order")
    if a.csv:
        with open(a.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(head)
            w.writerows(rows)
        shown = "" if se.model_name is None else f"; model {se.model_name} {se.model_resolved}"
        print(f"wrote {len(rows)} rows to {a.csv} ({m.kind} mesh, {m.n_vertices} vertices{shown})")
    else:
        print(",".join(head))
        for r in rows:
            print(",".join(str(c) for c in r))
    fwd = [i for i, r in enumerate(rows) if r[0] != "reverse" and r[ok]]
    ib = max(fwd, key=lambda i: rows[i][2]) if fwd else 0
    pick = [ib, max(fwd) if fwd else len(rows) - 1]
    if a.export:
        import os

        from shellbuckle.shell3d.export import write_state

        root, ext = os.path.splitext(a.export)
        for path, i in ((a.export, pick[0]), (f"{root}_last{ext}", pick[1])):
            write_state(path, m, states[i])
            print(f"wrote {path} ({rows[i][0]} {head[1]}={rows[i][1]:.3g})")
    if a.png:
        shapes.depth_map_png(se, [states[i] for i in pick],
                             [f"{rows[i][0]} {head[1]}={rows[i][1]:.3g} F={rows[i][2]:.3e}" for i in pick], a.png)
        print(f"wrote {a.png}")
    return 0
