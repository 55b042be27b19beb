"""The three tables of a scene: the Shell, its Conditions and the Effects asked for, each checked on construction."""

from __future__ import annotations

import math
from dataclasses import dataclass

from generated import classical as _cl
from shellbuckle.params import COMBINED_CRITERIA, FIT_MODELS, RANGES, RG_CRITERIA, SCENE_BARRIER_MODELS
from shellbuckle.scenes.checks import SceneError, _check, _check_nu, _is_number, _names, _num, _positive, _pow10, _safe
from shellbuckle.scenes.units import K_B

SADDLE_MESHES = ("ico", "cube")  # effects.saddle_mesh (shellbuckle.shell3d.mesh)
EXPONENTS = (1.5, 1.52)
TBAR_MODES = ("bare", "renormalized")
SHELL_FORMS = ("E, h, R0 [, nu]", "kappa, Y, R0 [, nu]", "gamma [, nu]")
SIMULATIONS = ("thermal",)  # shellbuckle.simulate.scene: simulated pressure ramps (minutes per scene)


@dataclass(frozen=True)
class Shell:
    """A spherical shell: SI moduli (kappa in J, Y in N/m, R0 in m), or only gamma (dimensionless).

    Build with :meth:`from_material`, :meth:`from_moduli` or :meth:`dimensionless`.
    E (Pa) and h (m) are kept when the shell was given by material.
    """

    nu: float = 1.0 / 3.0
    kappa: float | None = None
    Y: float | None = None
    R0: float | None = None
    gamma_value: float | None = None
    E: float | None = None
    h: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "nu", _check_nu(self.nu))
        if self.E is not None or self.h is not None:
            _positive("E", self.E, "Pa")
            _positive("h", self.h, "m")
        if self.gamma_value is not None:
            if any(v is not None for v in (self.kappa, self.Y, self.R0)):
                raise SceneError("shell: give either gamma or kappa, Y, R0, not both")
            _positive("gamma", self.gamma_value)
        else:
            for name, v, unit in (("kappa", self.kappa, "J"), ("Y", self.Y, "N/m"), ("R0", self.R0, "m")):
                if v is None:
                    raise SceneError(f"shell: {name} is missing; a shell is given by one of: {'; '.join(SHELL_FORMS)}")
                _positive(name, v, unit)
        if self.h is not None and self.R0 is not None and self.h >= self.R0:
            raise SceneError(f"h = {self.h:.6g} m outside the allowed range (0, R0 = {self.R0:.6g} m): a thin shell")
        if not self.physical:
            _check("gamma", self.gamma_value)
            return
        self._check_derived()

    def _check_derived(self):
        """gamma = Y R0^2/kappa in the table's range (naming what each modulus may be, the others as given);
        p_c(0) and l_el representable (no 0 or inf: they divide the scene's pressures and lengths)."""
        k, Y, R0 = self.kappa, self.Y, self.R0
        g = _safe(lambda: _cl.foppl_von_karman(Y, R0, k))
        r = RANGES["gamma"]
        if not r.contains(g):
            lk, lY, lR = math.log10(k), math.log10(Y), math.log10(R0)
            lo, hi = math.log10(r.lo), math.log10(r.hi)
            src = f" (from E = {self.E:.4g} Pa, h = {self.h:.4g} m)" if self.E is not None else ""
            raise SceneError(
                f"shell: gamma = Y R0^2/kappa = {_num(g)} (kappa = {k:.4g} J, Y = {Y:.4g} N/m, R0 = {R0:.4g} m"
                f"{src}) is outside the allowed range {r.text()} of gamma; with the other two as given, "
                f"kappa must lie in [{_pow10(lY + 2 * lR - hi)}, {_pow10(lY + 2 * lR - lo)}) J, "
                f"Y in ({_pow10(lo + lk - 2 * lR)}, {_pow10(hi + lk - 2 * lR)}] N/m, "
                f"R0 in ({_pow10((lo + lk - lY) / 2)}, {_pow10((hi + lk - lY) / 2)}] m"
            )
        for what, formula, unit, fn in (
            ("p_c(0)", "4 sqrt(kappa Y)/R0^2", "Pa", lambda: _cl.classical_pc(k, Y, R0)),
            ("l_el", "pi R0 gamma^(-1/4)", "m", lambda: _cl.elastic_length(k, Y, R0)),
        ):
            v = _safe(fn)
            if not (math.isfinite(v) and v > 0.0):
                raise SceneError(
                    f"shell: {what} = {formula} = {_num(v)} {unit} (kappa = {k:.4g} J, Y = {Y:.4g} N/m, "
                    f"R0 = {R0:.4g} m): outside (0, +oo) in double precision; give moduli of a less extreme size"
                )

    @classmethod
    def from_material(cls, E: float, h: float, R0: float, nu: float = 1.0 / 3.0) -> Shell:
        """Isotropic material of Young's modulus E (Pa) and thickness h (m): kappa = E h^3/(12(1-nu^2)), Y = E h."""
        nu = _check_nu(nu)
        E, h = _positive("E", E, "Pa"), _positive("h", h, "m")
        kappa = _safe(lambda: _cl.kappa_from_material(E, h, nu))
        Y = _safe(lambda: _cl.Y_from_material(E, h))
        for name, v, formula, unit in (("kappa", kappa, "E h^3/(12(1-nu^2))", "J"), ("Y", Y, "E h", "N/m")):
            if not (math.isfinite(v) and v > 0.0):
                raise SceneError(f"shell: E = {E:.4g} Pa, h = {h:.4g} m give {name} = {formula} = {_num(v)} {unit}, "
                                 "outside (0, +oo) in double precision")
        return cls(nu=nu, kappa=kappa, Y=Y, R0=R0, E=E, h=h)

    @classmethod
    def from_moduli(cls, kappa: float, Y: float, R0: float, nu: float = 1.0 / 3.0) -> Shell:
        """Bending rigidity kappa (J), 2D Young's modulus Y (N/m), radius R0 (m)."""
        return cls(nu=nu, kappa=kappa, Y=Y, R0=R0)

    @classmethod
    def dimensionless(cls, gamma: float, nu: float = 1.0 / 3.0) -> Shell:
        """Only the Foeppl-von Karman number gamma (and nu): no pressures in Pa, lengths in m."""
        return cls(nu=nu, gamma_value=gamma)

    @property
    def physical(self) -> bool:
        return self.gamma_value is None

    @property
    def gamma(self) -> float:
        """Foeppl-von Karman number Y R0^2/kappa (Eq. eq:FvK)."""
        return self.gamma_value if self.gamma_value is not None else _cl.foppl_von_karman(self.Y, self.R0, self.kappa)

    @property
    def pc0(self) -> float | None:
        """Classical buckling pressure 4 sqrt(kappa Y)/R0^2 in Pa (Eq. eq:pcb)."""
        return _cl.classical_pc(self.kappa, self.Y, self.R0) if self.physical else None

    @property
    def l_el(self) -> float | None:
        """Elastic length pi R0 gamma^(-1/4) in m (Eq. eq:lel)."""
        return _cl.elastic_length(self.kappa, self.Y, self.R0) if self.physical else None

    def tbar(self, temperature: float) -> float:
        """Tbar = kB T sqrt(gamma)/kappa (Eq. eq:barT) at temperature in K."""
        return _cl.tbar_of(K_B * temperature, self.Y, self.R0, self.kappa)

    def tbar_scaling(self, temperature: float) -> float | None:
        """kB T R0/(E h^4): the scaling form of Tbar (the Conclusions' "Tbar ~ 400"); material shells only."""
        if self.E is None:
            return None
        return K_B * temperature * self.R0 / (self.E * self.h**4)


@dataclass(frozen=True)
class Conditions:
    """Temperature (K) or Tbar, pressures (Pa) or p/p_c(0), ln(t_exp/tau), tau (s, optional)."""

    temperature: float | None = None
    tbar: float | None = None
    pressures: tuple = ()
    p_ratios: tuple = ()
    ln_time_ratio: float = 1.0
    tau: float | None = None

    def __post_init__(self):
        if (self.temperature is None) == (self.tbar is None):
            raise SceneError("conditions: give exactly one of temperature (physical shell) or tbar "
                             "(dimensionless shell)")
        if self.temperature is not None:
            _positive("temperature", self.temperature, "K")
        if self.tbar is not None:
            _positive("tbar", self.tbar)
            _check("tbar", self.tbar)
        if self.pressures and self.p_ratios:
            raise SceneError("conditions: give pressure or p_ratio, not both")
        for name, vals in (("pressure", self.pressures), ("p_ratio", self.p_ratios)):
            for v in vals:
                if not (_is_number(v) and math.isfinite(v)):
                    raise SceneError(f"{name} = {v!r} must be a finite number")
        L = self.ln_time_ratio
        if not _is_number(L):
            raise SceneError(f"ln_time_ratio = {L!r} must be a number in {RANGES['ln_time_ratio'].text()}")
        _check("ln_time_ratio", L)
        if self.tau is not None:
            _positive("tau", self.tau, "s")


@dataclass(frozen=True)
class Effects:
    """Which physics: RG criteria, barrier models of activation, combined criteria (and their options)."""

    renormalization: tuple = ()
    activation: tuple = ()
    combination: tuple = ()
    combination_barrier: str = "num"
    combination_tbar_mode: str = "bare"
    barrier_exponent: float = 1.5
    simulation: tuple = ()
    saddle_vertices: int | None = None  # mesh of activation "saddle" (about; ico 10 n^2 + 2, cube 12 n^2 + 2);
    # None: the smallest resolved mesh at the scene's gamma (shell3d.records.min_resolved_vertices)
    saddle_mesh: str = "ico"

    def __post_init__(self):
        if self.saddle_mesh not in SADDLE_MESHES:
            raise SceneError(f"effects.saddle_mesh = {self.saddle_mesh!r}: allowed: {', '.join(SADDLE_MESHES)}")
        from shellbuckle.shell3d import ranges as _ranges3d  # noqa: F401  (registers the shape_* ranges)

        sv = RANGES["shape_vertices"]
        if self.saddle_vertices is not None and not (
                isinstance(self.saddle_vertices, int) and not isinstance(self.saddle_vertices, bool)
                and sv.contains(self.saddle_vertices)):
            raise SceneError(f"effects.saddle_vertices = {self.saddle_vertices!r} outside the allowed range "
                             f"{sv.text()}")
        object.__setattr__(self, "simulation", _names(self.simulation, "effects.simulation", SIMULATIONS))
        for name, allowed in (("renormalization", RG_CRITERIA), ("activation", SCENE_BARRIER_MODELS)):
            object.__setattr__(self, name, _names(getattr(self, name), f"effects.{name}", allowed))
        object.__setattr__(self, "combination", _names(self.combination, "effects.combination", COMBINED_CRITERIA))
        if self.combination_barrier not in FIT_MODELS:
            raise SceneError(
                f"effects.combination_barrier = {self.combination_barrier!r}: allowed: {', '.join(FIT_MODELS)}"
            )
        if self.combination_tbar_mode not in TBAR_MODES:
            raise SceneError(
                f"effects.combination_tbar_mode = {self.combination_tbar_mode!r}: allowed: {', '.join(TBAR_MODES)}"
            )
        if not (_is_number(self.barrier_exponent) and float(self.barrier_exponent) in EXPONENTS):
            raise SceneError(
                f"effects.barrier_exponent = {self.barrier_exponent!r}: allowed: 1.5 (Eq. bcT2) or 1.52 (Eq. eq:alpha, "
                "model num only)"
            )

    @property
    def any(self) -> bool:
        return bool(self.renormalization or self.activation or self.combination or self.simulation)

    def exponent(self, model: str) -> float:
        """alpha for a fit model: 1.52 applies to "num" only, the others use 3/2."""
        return float(self.barrier_exponent) if model == "num" else 1.5

