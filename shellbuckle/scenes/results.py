"""What a scene computed: its rows (critical pressures, barriers, flows), their cost, and the result."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from shellbuckle import errors, validity
from shellbuckle.formats import json_safe
from shellbuckle.scenes.report import format_table


@dataclass
class Cost:
    """What a scene cost: flows integrated and their RHS evaluations, barrier evaluations, wall time.

    flows and rhs_evaluations are read off the records (their ``flows`` and ``nfev``), not counted by
    wrapping the integrator: they are what each answer reports it cost."""

    flows: int = 0
    rhs_evaluations: int = 0
    barrier_evaluations: int = 0  # F_B of a fit model at a scene pressure
    activation_solves: int = 0  # F_B(p)/kT = ln(t_exp/tau) solved for p with a fit model
    simulated_barriers: int = 0  # axisym.barrier calls (0.1-15 s each)
    saddle_barriers: int = 0  # 3D saddle searches: those of a barrier row (the `barrier --method saddle` record
    # searches a mesh sequence) and one per evaluation of the activation "saddle" p_c (one mesh)
    saddle_seconds: float = 0.0  # their wall time
    simulated_steps: int = 0  # Langevin steps of effects.simulation (about 1-2 ms each at 642-1002 vertices)
    seconds: float = 0.0
    computed: list = field(default_factory=list)


@dataclass
class CriticalPressureEntry:
    """p_c under one effect: pc_ratio = p_c(T)/p_c(0); pc_Pa in Pa; q* = x q_el, l* = pi/q* (m).

    The numbers, flags, converged and trusted are those of the record (api.pc_record, validity.pc)."""

    effect: str  # renormalization | activation | combination | simulation
    criterion: str  # dr | kn | kappa | activation-<model> | combined-dr | combined-kn | simulation-thermal
    barrier_model: str | None
    pc_ratio: float | None
    pc_Pa: float | None
    q_star_over_q_el: float | None = None
    q_star_per_m: float | None = None
    l_star_over_l_el: float | None = None
    l_star_m: float | None = None
    l_star_over_R0: float | None = None
    boundary: bool | None = None
    flags: list = field(default_factory=list)
    converged: bool = False
    trusted: bool = False
    note: str = ""
    flows: int = 0  # flows of this row (a combined row: beyond those of the scene's RG row it reuses)
    rhs_evaluations: int = 0
    seconds: float = 0.0
    shell_model: str = "paper"  # the scene's model (shellbuckle.models) and its parameters
    model_params: dict = field(default_factory=dict)
    components: dict = field(default_factory=dict)  # component -> the model it computed with ("paper": the paper's
    # only, flagged paper_component in another model's scene)


@dataclass
class BarrierEntry:
    """F_B at one scene pressure: in Y R0^2, kB T and J; Kramers time t_B/tau = exp(F_B/kB T)."""

    model: str
    p_ratio: float
    pressure_Pa: float | None
    F_B_over_YR0sq: float | None
    F_B_over_kT: float | None
    F_B_J: float | None
    ln_kramers_time_ratio: float | None  # = F_B/kT
    kramers_time_ratio: float | None  # t_B/tau; None on overflow (see ln_...)
    kramers_time_s: float | None  # tau e^(F_B/kT), with the scene's tau
    buckles_within_t_exp: bool | None  # t_B <= t_exp
    error_estimate_over_YR0sq: float | None = None  # simulate and saddle (Richardson)
    note: str = ""
    seconds: float = 0.0
    flags: list = field(default_factory=list)
    converged: bool = False
    trusted: bool = False
    p_over_pc_model: float | None = None  # p/p_c(model) (the closed-surface solvers' unit; = p_ratio for the paper)
    shell_model: str = "paper"  # the scene's model (shellbuckle.models) and its parameters
    model_params: dict = field(default_factory=dict)
    components: dict = field(default_factory=dict)  # component -> the model it computed with ("paper": the paper's
    # only, flagged paper_component in another model's scene)


@dataclass
class FlowEntry:
    """One renormalized flow at a scene pressure, from the cutoff to q = pi/R0 (or to where D_R -> 0)."""

    p_ratio: float
    pressure_Pa: float | None
    status: str  # end: reached pi/R0; stopped/singular: D_R reached 0 (buckled); max_steps/failed: not converged
    buckled: bool
    q_end_over_q_el: float
    kappa_R_over_kappa: float  # at the end of the flow
    Y_R_over_Y: float
    p_R_over_pc0: float
    min_DR_margin: float  # min of D_R/m over the flow
    q_min_DR_over_q_el: float
    rhs_evaluations: int
    x: list = field(default_factory=list)  # q/q_el (<= FLOW_POINTS points)
    k: list = field(default_factory=list)  # kappa_R/kappa
    P: list = field(default_factory=list)  # p_R/p_c(0)
    y: list = field(default_factory=list)  # Y_R/Y
    d: list = field(default_factory=list)  # D_R R0^2/Y
    flags: list = field(default_factory=list)
    converged: bool = False
    trusted: bool = False


@dataclass
class SceneResult:
    """Everything a scene computed, with the derived parameters, cost and warnings."""

    name: str
    description: str
    source: str | None
    outputs: list
    parameters: dict
    assumptions: list
    critical_pressures: list = field(default_factory=list)
    barriers: list = field(default_factory=list)
    flows: list = field(default_factory=list)
    cost: Cost = field(default_factory=Cost)
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready (inf/nan become None)."""
        return _finite(dataclasses.asdict(self))

    def table(self) -> str:
        return format_table(self)

    def rows(self) -> list:
        """(label, entry) of every answer: critical pressures, barriers, flows."""
        out = [(f"pc {e.criterion}", e) for e in self.critical_pressures]
        out += [(f"barrier {b.model} at p/p_c(0) = {b.p_ratio:.4g}", b) for b in self.barriers]
        out += [(f"flow at p/p_c(0) = {f.p_ratio:.4g}", f) for f in self.flows]
        return out

    def untrusted(self) -> list:
        """[(label, untrusted flags)] of the rows that are not trusted."""
        return [(lbl, validity.untrusted(e.flags)) for lbl, e in self.rows() if not e.trusted]

    def exit_code(self, best_effort: bool = False) -> int:
        """validity.exit_code_of over the rows (a numerical failure, 3, before outside validity, 5)."""
        codes = [validity.exit_code_of(e.flags, best_effort, _answered(e)) for _, e in self.rows()]
        codes = [c for c in codes if c]
        return min(codes) if codes else errors.EXIT_OK


def _answered(e) -> bool:
    if isinstance(e, CriticalPressureEntry):
        return e.pc_ratio is not None
    if isinstance(e, BarrierEntry):
        return e.F_B_over_YR0sq is not None
    return True


_finite = json_safe
