"""Render a saddle exported by `barrier --method saddle --export FILE.vtk` (issue 23): the shell coloured by the
inward depth (matplotlib trisurf, seen from above the dimple) and the cap around the dimple, flattened to
(theta cos phi, theta sin phi) with the mesh drawn (the grading is visible); saved as PNG."""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.tri as mtri  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402

src, out = sys.argv[1], sys.argv[2]
title = sys.argv[3].replace("\\n", "\n") if len(sys.argv) > 3 else ""
m = meshio.read(src)
P, T, depth = m.points, m.get_cells_type("triangle"), m.point_data["depth"]
c = depth[T].mean(axis=1)
fig = plt.figure(figsize=(10, 4.6))
ax = fig.add_subplot(1, 2, 1, projection="3d")
surf = ax.plot_trisurf(P[:, 0], P[:, 1], P[:, 2], triangles=T, linewidth=0.0, antialiased=False, shade=True)
surf.set_array(c)
surf.set_cmap("viridis")
surf.set_clim(0.0, float(depth.max()))
ax.view_init(elev=62, azim=30)
ax.set_box_aspect((1, 1, 1))
ax.set_axis_off()
ax.set_title("the shell, seen from above N", fontsize=9)
# the cap about the deepest point, flattened: polar angle about the dimple axis
X = P - P.mean(axis=0)
u = X[int(np.argmax(depth))] / np.linalg.norm(X[int(np.argmax(depth))])
Xn = X / np.linalg.norm(X, axis=1)[:, None]
th = np.arccos(np.clip(Xn @ u, -1, 1))
e1 = np.cross(u, [1.0, 0, 0]) if abs(u[0]) < 0.9 else np.cross(u, [0, 1.0, 0])
e1 /= np.linalg.norm(e1)
e2 = np.cross(u, e1)
ph = np.arctan2(Xn @ e2, Xn @ e1)
cap = 0.35
keep = np.all(th[T] < cap, axis=1)
tri = mtri.Triangulation(th * np.cos(ph), th * np.sin(ph), T[keep])
b = fig.add_subplot(1, 2, 2)
tp = b.tripcolor(tri, depth, shading="gouraud", cmap="viridis", vmin=0.0, vmax=float(depth.max()))
b.triplot(tri, color="w", lw=0.15, alpha=0.6)
b.set_aspect("equal")
b.set_xlim(-cap, cap)
b.set_ylim(-cap, cap)
b.set_xlabel("polar angle from the dimple (rad)")
b.set_title("the cap around the dimple, with the mesh", fontsize=9)
fig.colorbar(tp, ax=b, label="inward depth / R0")
fig.suptitle(title, fontsize=9)
fig.tight_layout()
fig.savefig(out, dpi=110)
print("wrote", out, P.shape, float(depth.max()))
