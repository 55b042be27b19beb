"""Figures of what shellbuckle computes: flows, scenes and barriers (the extra ``plot``: matplotlib).

    shellbuckle run my_shell.toml --plot figs/          # per scene: flow, D_R, barrier figures
    shellbuckle flow --tbar 1 --p-ratio 0.7 --plot flow.png
    shellbuckle barrier --gamma 1e5 --nu 0.3 --p-ratio 0.5 --plot barrier.svg

Every function returns a ``matplotlib.figure.Figure`` (built without pyplot, so
nothing global is touched and no window opens); :func:`save` writes it as PNG or
SVG, chosen by the file's suffix or by ``fmt``.  matplotlib is imported only
when a figure is made.  Each figure carries a caption line naming the scene (or
the inputs), Tbar and gamma.

Lengths are shown in units of the elastic length l_el = pi R0 gamma^(-1/4)
(Eq. eq:lel), wave numbers in q_el = gamma^(1/4)/R0; l_th/l_el = q_el/q_th =
1/sqrt(3 Tbar/(16 pi)) (Eq. eq:barT); D_R in Y/R0^2 (Eq. eq:DRq).
"""

from __future__ import annotations

import math
from pathlib import Path

FORMATS = ("png", "svg")
DPI = 130


from shellbuckle.errors import InputError  # noqa: E402


class PlotError(InputError):
    """A figure cannot be written (matplotlib missing, unknown format, no file name): exit 2."""


def _figure(*args, **kw):
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise PlotError("figures need matplotlib: pip install 'shellbuckle[plot]'") from None
    return Figure(*args, **kw)


def out_path(path, fmt: str | None = None) -> Path:
    """The file a figure goes to: the suffix of ``path`` decides, ``fmt`` overrides (or is added)."""
    if not str(path) or Path(path).name in ("", ".", ".."):
        raise PlotError(f"--plot {str(path)!r}: give a file name, e.g. figure.png or figure.svg")
    path = Path(path)
    suffix = path.suffix.lower().lstrip(".")
    if fmt is not None:
        fmt = fmt.lower()
        if fmt not in FORMATS:
            raise PlotError(f"format = {fmt!r}: allowed: {', '.join(FORMATS)}")
        return path.with_suffix("." + fmt) if suffix in FORMATS else path.with_name(path.name + "." + fmt)
    if suffix in FORMATS:
        return path
    if suffix:
        raise PlotError(f"{path}: suffix .{suffix} is not a figure format; allowed: {', '.join(FORMATS)}")
    return path.with_name(path.name + ".png")


def save(fig, path, fmt: str | None = None) -> Path:
    """Write ``fig`` to ``path`` (PNG or SVG by suffix, or ``fmt``); returns the path written."""
    p = out_path(path, fmt)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, format=p.suffix[1:], dpi=DPI)
    return p


def caption(fig, text: str) -> None:
    """The caption line under a figure (also kept in ``fig._shellbuckle_caption`` for tests and notebooks)."""
    import textwrap

    width = int(fig.get_figwidth() * 17)
    fig.text(0.01, 0.01, textwrap.fill(text, width), fontsize=7.5, ha="left", va="bottom", color="0.25")
    fig._shellbuckle_caption = text
    fig.subplots_adjust(bottom=0.2)


def _g(v):
    return f"{v:.4g}"


def describe(name: str, tbar: float, gamma: float, nu: float | None = None, extra: str = "") -> str:
    s = f"{name}: Tbar = {_g(tbar)}, gamma = {_g(gamma)}"
    if nu is not None:
        s += f", nu = {_g(nu)}"
    return s + (f"; {extra}" if extra else "")


# ----------------------------------------------------------------------------- flows


def _no_minor_labels(*axes):
    """Log x axes spanning little more than a decade label their minor ticks, which then overlap: keep the decades."""
    from matplotlib.ticker import NullFormatter

    for ax in axes:
        ax.xaxis.set_minor_formatter(NullFormatter())


def bare_kernel(x, p_ratio: float, kernels=None):
    """Bare D(q)/(Y/R0^2) at x = q/q_el (kappa_R = kappa, Y_R = Y, p_R = p): Eq. eq:DRq without renormalization.

    kernels: a model's bound kernels (shellbuckle.models; its own kernel, e.g. with the tension term);
    default the paper's generated/rg_flow.py."""
    if kernels is None:
        from generated import rg_flow as kernels

    return [kernels.reduced_kernel(1.0, p_ratio, 1.0, float(v)) for v in x]


def _lengths(tbar: float) -> dict:
    from shellbuckle.rg.flow import thermal_x

    out = {"l_el": 1.0}
    if tbar > 0:
        out["l_th"] = 1.0 / thermal_x(tbar)
    return out


def flow_figure(trajectories, tbar: float, gamma: float, l_star: dict | None = None, name: str = "flow",
                nu: float | None = None, extra: str = "", kernels=None):
    """Two panels: (a) kappa_R/kappa, Y_R/Y, p_R/p_c(0) over l/l_el = q_el/q; (b) D_R(q) bare and renormalized.

    trajectories: a Trajectory (shellbuckle.flow) or a list of them (one per pressure);
    l_star: {label: l*/l_el} marked as vertical lines (e.g. one per criterion);
    kernels: the model the trajectories were computed with (its bare kernel is drawn in (b); default the paper's).
    """
    import numpy as np

    from shellbuckle.rg.flow import boundary_x

    trs = trajectories if isinstance(trajectories, (list, tuple)) else [trajectories]
    fig = _figure(figsize=(10, 4.2))
    a1, a2 = fig.subplots(1, 2)
    marks = _lengths(tbar)
    lmax = 1.0 / boundary_x(gamma)  # R0/l_el
    xmax = 10.0 * max(1.0, 1.0 / marks.get("l_th", 1.0))  # q/q_el shown in (b)
    dmin = kmin = math.inf
    kmax = -math.inf
    trs = [tr for tr in trs if len(tr.x)]
    for i, tr in enumerate(trs):
        ell = 1.0 / np.asarray(tr.x)
        p = tr.summary.p_ratio
        tag = f" (p/p_c(0) = {p:.4g})" if len(trs) > 1 else ""
        ls = ("-", "--", ":", "-.")[i % 4]
        a1.semilogx(ell, tr.k, color="C0", ls=ls, label=r"$\kappa_R/\kappa$" + tag)
        a1.semilogx(ell, tr.y, color="C1", ls=ls, label=r"$Y_R/Y$" + tag)
        a1.semilogx(ell, tr.P, color="C2", ls=ls, label=r"$p_R/p_c(0)$" + tag)
        x = np.asarray(tr.x)
        keep = x <= xmax  # far above q_el and q_th D_R = kappa q^4 dwarfs the rest: not shown
        x, d = x[keep], np.asarray(tr.d)[keep]
        a2.plot(x, d, color="C3", ls=ls, label=r"$D_R$ renormalized" + tag)
        a2.plot(x, bare_kernel(x, p, kernels), color="0.5", ls=ls, lw=1.0, label=r"$D$ bare" + tag)
        dmin = min(dmin, float(np.min(d)) if d.size else dmin)
        kmin = min(kmin, float(np.min(tr.k)), float(np.min(tr.y)), float(np.min(tr.P)))
        kmax = max(kmax, float(np.max(tr.k)), float(np.max(tr.y)), float(np.max(tr.P)))
    for label, v in marks.items():
        for ax, pos in ((a1, v), (a2, 1.0 / v)):
            ax.axvline(pos, color="k", lw=0.7, ls=":" if label == "l_th" else "--")
    a1.axvline(lmax, color="k", lw=0.5)
    for j, (label, v) in enumerate((l_star or {}).items()):
        if v is not None and math.isfinite(v):
            a1.axvline(v, color=f"C{4 + j}", lw=1.0, label=f"l* ({label}) = {v:.3g} l_el")
            a2.axvline(1.0 / v, color=f"C{4 + j}", lw=1.0)
    a1.set_xlabel(r"$\ell/l_{el}$ = $q_{el}/q$   (-- $l_{el}$, : $l_{th}$, | $R_0$)")
    a1.set_ylabel("renormalized / bare")
    if kmin > 0 and kmax / kmin > 10:
        a1.set_yscale("log")
    elif kmin <= 0 and kmax - kmin > 10:
        a1.set_yscale("symlog", linthresh=1e-2)
    a1.set_title(r"(a) $\kappa_R$, $Y_R$, $p_R$ over length scale")
    a1.legend(fontsize=7)
    a2.set_xscale("log")
    if dmin > 0:
        a2.set_yscale("log")
    else:
        a2.set_yscale("symlog", linthresh=1e-3)
        a2.set_ylim(bottom=max(dmin, -1.0))  # past the buckling threshold D_R dives; its depth says nothing
    _no_minor_labels(a1, a2)
    a2.set_xlabel(r"$q/q_{el}$   (-- $q_{el}$, : $q_{th}$)")
    a2.set_ylabel(r"$D(q)\,R_0^2/Y$")
    a2.set_title(r"(b) $D_R(q)$ (Eq. DRq): bare and renormalized")
    a2.legend(fontsize=7)
    fig.tight_layout()
    caption(fig, describe(name, tbar, gamma, nu, extra))
    return fig


# ----------------------------------------------------------------------------- barriers


def fit_barrier_curves(tbar: float, gamma: float, nu: float, models, exponent=None, points: int = 300,
                       p_max: float = 1.0):
    """F_B(p)/kT of the fit models over p/p_c(0) in (0, p_max]: {model: (p_ratios, F_B/kT)}."""
    import warnings

    import numpy as np

    from shellbuckle.barrier.fits import barrier_over_kT

    x = np.linspace(0.01, p_max, points)
    out = {}
    for m in models:
        kw = {"exponent": exponent(m)} if callable(exponent) else {}
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # nu > 0.5 extrapolates the fits: the scene's own result warns already
            out[m] = (x, np.asarray(barrier_over_kT(x, tbar, nu, m, gamma=gamma, **kw), dtype=float))
    return out


def barrier_landscape_figure(curves: dict, tbar: float, gamma: float, scene_p=(), activation_pc: dict | None = None,
                             ln_time_ratio: float = 1.0, simulated=(), name: str = "barrier", nu=None, pc0_Pa=None,
                             extra: str = ""):
    """F_B(p)/kT per barrier model over p/p_c(0), log scale; scene pressures and activation p_c marked.

    curves: {model: (p_ratios, F_B/kT)}; simulated: [(p_ratio, F_B/kT, error/kT)] points;
    activation_pc: {model: p_c/p_c(0)} where F_B/kT = ln(t_exp/tau) (drawn as a horizontal line).
    """
    import numpy as np

    fig = _figure(figsize=(6.4, 4.4))
    ax = fig.subplots()
    for i, (m, (x, f)) in enumerate(curves.items()):
        ok = np.isfinite(f) & (f > 0)
        ax.semilogy(np.asarray(x)[ok], f[ok], color=f"C{i}", label=f"F_B/kT, {m}")
        pc = (activation_pc or {}).get(m)
        if pc is not None and math.isfinite(pc):
            ax.plot([pc], [ln_time_ratio], "o", color=f"C{i}", ms=6, mfc="none")
            ax.axvline(pc, color=f"C{i}", lw=0.8, ls=":", label=f"activation p_c ({m}) = {pc:.4g} p_c(0)")
    if simulated:
        sx, sf, se = zip(*simulated)
        ax.errorbar(sx, sf, yerr=[e if e is not None else 0.0 for e in se], fmt="ks", ms=4, label="simulated (axisym)")
    ax.axhline(ln_time_ratio, color="k", lw=0.7, ls="--", label=f"ln(t_exp/tau) = {ln_time_ratio:.3g}")
    for j, p in enumerate(scene_p):
        ax.axvline(p, color="C3", lw=1.2, label="scene pressure" if j == 0 else None)
    ax.set_xlabel(r"$p/p_c(0)$" + (f"   ($p_c(0)$ = {pc0_Pa:.4g} Pa)" if pc0_Pa else ""))
    ax.set_ylabel(r"$F_B/k_BT$")
    ax.set_title("single-dimple energy barrier (Eqs. bcT1, bcT2)")
    ax.set_xlim(0.0, 1.05 * max(float(np.max(x)) for x, _ in curves.values()) if curves else 1.05)
    ax.legend(fontsize=7)
    fig.tight_layout()
    caption(fig, describe(name, tbar, gamma, nu, extra))
    return fig


def barrier_figure(res):
    """The axisymmetric simulation (shellbuckle.barrier.axisym.BarrierResult): F(zeta) and the barrier shape."""
    import numpy as np

    fig = _figure(figsize=(10, 4.2))
    a1, a2 = fig.subplots(1, 2)
    scale = res.gamma**1.5
    a1.plot(res.zeta, np.array(res.F) * scale, ".-", label=r"$F(\zeta) - F(0)$, constrained minimum")
    a1.axvline(res.zeta_B_over_R0, color="k", lw=0.5)
    a1.axhline(res.F_B_over_YR2 * scale, color="C3", lw=0.7, ls="--",
               label=f"F_B = {res.F_B_over_YR2 * scale:.5g} $YR_0^2\\gamma^{{-3/2}}$ (+- {res.error_estimate * scale:.1g})")
    a1.set_xlabel(r"indentation $\zeta/R_0$")
    a1.set_ylabel(r"$[F(\zeta)-F(0)]\,\gamma^{3/2}/(YR_0^2)$")
    a1.set_title("(a) energy along the indentation")
    a1.legend(fontsize=7)
    r, z = np.array(res.r_barrier), np.array(res.z_barrier)
    s0 = np.array(res.s0)
    a2.plot(r, z, "-", label="barrier shape (saddle)")
    a2.plot(np.sin(s0), np.cos(s0), ":", label="reference sphere")
    a2.set_aspect("equal")
    a2.set_xlabel(r"$r/R_0$")
    a2.set_ylabel(r"$z/R_0$")
    a2.set_title("(b) meridian at the barrier")
    a2.legend(fontsize=7)
    fig.tight_layout()
    caption(fig, f"axisymmetric barrier: gamma = {_g(res.gamma)}, nu = {_g(res.nu)}, p/p_c = {_g(res.p_ratio)}, "
                 f"{res.n_elements} elements (Tbar does not enter F_B/(Y R0^2))")
    return fig


__all__ = [
    "FORMATS",
    "PlotError",
    "bare_kernel",
    "barrier_figure",
    "barrier_landscape_figure",
    "fit_barrier_curves",
    "flow_figure",
    "out_path",
    "save",
]
