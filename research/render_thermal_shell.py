"""The picture of a thermal shell in docs (issue 23): one exported frame of the sampler, coloured by radius.

    shellbuckle simulate --gamma 1e4 --tbar 10 --steps 6000 --n-vertices 1002 --out /tmp/thermal.h5 \\
        --export '/tmp/thermal_{step}.vtu' --export-every 6000
    PYTHONPATH=$PWD python research/render_thermal_shell.py /tmp/thermal_6000.vtu docs/figures/thermal_shell.png
"""

from __future__ import annotations

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import meshio  # noqa: E402
import numpy as np  # noqa: E402


def main(argv=None) -> int:
    src, dst = (argv or sys.argv[1:])[:2]
    m = meshio.read(src)
    X = m.points
    tri = m.cells_dict["triangle"]
    r = np.linalg.norm(X, axis=1)
    R = float(np.mean(r))
    fig = plt.figure(figsize=(7.5, 4.2))
    for i, (elev, azim) in enumerate(((20, 30), (-60, 200))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        c = (r[tri].mean(axis=1) - R) / R
        surf = ax.plot_trisurf(X[:, 0], X[:, 1], X[:, 2], triangles=tri, cmap="RdBu_r", linewidth=0.1,
                               edgecolor=(0, 0, 0, 0.15), antialiased=True, vmin=-abs(c).max(), vmax=abs(c).max())
        surf.set_array(c)
        ax.view_init(elev, azim)
        for lim in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
            lim(-0.75 * R, 0.75 * R)
        ax.set_box_aspect((1, 1, 1))
        ax.set_axis_off()
    fig.colorbar(surf, ax=fig.axes, shrink=0.6, label="(r − ⟨r⟩)/⟨r⟩")
    fig.suptitle(f"A thermal shell: gamma = 1e4, Tbar = 10, p = 0, {len(X)} vertices, after 6000 BAOAB steps\n"
                 f"(shellbuckle simulate --export; rms radial deviation {np.std(r) / R:.3f} ⟨r⟩)", fontsize=9)
    fig.subplots_adjust(left=0.0, right=0.85, top=0.88, bottom=0.0, wspace=0.0)
    fig.savefig(dst, dpi=120)
    print(f"wrote {dst}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
