"""The validity contract: one table of flags, one function per kind of answer.

Every answer the project prints (a critical pressure under any criterion and model, a barrier under
any method, a 3D saddle or constrained-minimum barrier, a simulation, a scene row, a sweep row)
carries ``converged``, ``flags`` (sorted) and ``trusted``.  ``trusted`` is true only if no flag of
the untrusted kind is set, i.e. only if every check the method knows passed.  The functions here are
the only places that compute those keys: ``pc`` for critical pressures, ``barrier`` for barriers,
``simulation`` for thermal simulations.  A scene, a sweep, the API and the command line call them
through the same record builders (shellbuckle.api), so a flag computed for one is computed for all.

docs/reference/errors.md lists every flag of FLAGS with what sets it (tests/test_validity.py checks that the
list and this table agree).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shellbuckle.errors import EXIT_NUMERICAL, EXIT_OK, EXIT_OUTSIDE_VALIDITY


@dataclass(frozen=True)
class Flag:
    """One validity flag: ``exit_code`` is None for an informative flag, else the exit code of an
    answer that carries it (the flag makes the answer untrusted)."""

    name: str
    exit_code: int | None
    doc: str
    set_by: str = ""


_FLAGS = (
    # ---- untrusted: a numerical failure (exit 3)
    Flag("no_answer", EXIT_NUMERICAL, "no value was found (no root, no barrier); the value is null",
         set_by="validity.pc / validity.barrier (null or non-finite value); rg criteria (kappa_R never 0 below the D_R "
                 "p_c); simulate (no collapse in any ramp)"),
    Flag("not_converged", EXIT_NUMERICAL, "an iteration stopped before its tolerance (a flow hit max_steps, "
                                          "Newton or a saddle search did not converge)",
         set_by="rg.criteria (a flow hit max_steps, a bracket search failed); validity.flow (a flow row that did not "
                "reach its end); shell3d saddle/mesh searches; simulate; scenes (a row whose builder failed)"),
    Flag("no_bracket", EXIT_NUMERICAL, "a root could not be bracketed",
         set_by="rg.criteria"),
    Flag("root_uncertified", EXIT_NUMERICAL, "the margin scan could not certify that the root is the smallest "
                                             "buckled pressure (a dip narrower than the scan, a non-finite margin)",
         set_by="rg.criteria (the margin scan)"),
    Flag("not_a_saddle", EXIT_NUMERICAL, "the 3D stationary point does not have exactly one negative eigenvalue",
         set_by="shell3d.records (barrier --method saddle)"),
    Flag("nonfinite", EXIT_NUMERICAL, "a reported number is NaN or infinite",
         set_by="api.barrier (F_B/kT beyond the float range); validity.flow; simulate (a non-finite enthalpy)"),
    # ---- untrusted: outside the validity of the answer (exit 5)
    Flag("cutoff", EXIT_OUTSIDE_VALIDITY, "q* at the ultraviolet cutoff Lambda: depends on the arbitrary cutoff_factor",
         set_by="validity.pc (q* at Lambda = cutoff_factor max(q_el, q_th))"),
    Flag("outside_validity", EXIT_OUTSIDE_VALIDITY, "an input lies outside the range where the method or fit "
                                                    "applies (an activation fit's nu or p range, gamma below the "
                                                    "shallow-shell limit pi^4)",
         set_by="api.pc_record and api.barrier (gamma < 1e3, every criterion but simulation); barrier.activation and "
                 "combined (nu outside 0.05-0.5 for num/app, Pogorelov p/p_c >= 0.8); scenes (a row whose builder "
                 "refused its input)"),
    Flag("below_unbuckling_pressure", EXIT_OUTSIDE_VALIDITY, "the pressure lies below the unbuckling pressure of "
                                                             "the barrier fit",
         set_by="barrier.activation (Pogorelov)"),
    Flag("under_resolved", EXIT_OUTSIDE_VALIDITY, "the mesh has fewer edges per elastic length than the method "
                                                  "needs (3D: about 1.5; simulation: its l_max/vertex rule)",
         set_by="validity.barrier (record's resolved = false: shell3d mesh/saddle); simulate (mean edge > l_el/2)"),
    Flag("order_unconfirmed", EXIT_OUTSIDE_VALIDITY, "the mesh sequence does not confirm the asymptotic range "
                                                     "(observed order far from the expected one): no error "
                                                     "estimate is given",
         set_by="shell3d.records (three-mesh sequence)"),
    Flag("paper_component", EXIT_OUTSIDE_VALIDITY, "a component that knows only the paper's model (its barrier "
                                                   "fits, its shell energies) produced part of an answer for "
                                                   "another model",
         set_by="api.pc_record (activation and combined of a non-paper model with a barrier fit); scenes "
                "(barrier-fit rows num/app of a non-paper model)"),
    Flag("branch_incomplete", EXIT_OUTSIDE_VALIDITY, "a constrained-minimum branch ended before its energy maximum",
         set_by="shell3d.records (barrier --method mesh)"),
    Flag("collapsed", EXIT_OUTSIDE_VALIDITY, "the simulated shell crumpled (degenerate triangles), not buckled",
         set_by="simulate.checks (a triangle below 0.1 of its rest area, a fold > 150 degrees)"),
    Flag("no_fit", EXIT_OUTSIDE_VALIDITY, "the chi^2 p-value of a fit is below 1e-3 (shellbuckle.infer.fit.P_THRESHOLD): no "
         "parameter set of the model fits the data within its errors", set_by="infer (spectrum and buckling fits)"),
    Flag("solver_untrusted", EXIT_OUTSIDE_VALIDITY, "a critical pressure a fit needed was not trusted by its solver "
         "(the solver's flags are in the fit's notes)", set_by="infer.buckling"),
    # ---- informative
    Flag("degenerate", None, "a direction of the Fisher matrix of a fit has a standard deviation above 1 in ln of the "
         "moduli (shellbuckle.infer.fit.DEGENERATE): that combination is not determined by the data",
         set_by="infer (spectrum and buckling fits)"),
    Flag("boundary", None, "q* at pi/R0 (l* = R0): the flow ends at the size of the shell",
         set_by="validity.pc"),
    Flag("non_interval", None, "buckling pressures above p_c do not form an interval (see windows)",
         set_by="rg.criteria (windows of buckled pressures above p_c)"),
    Flag("jump_ambiguous", None, "the barrier fit jumps at a breakpoint; the smallest root is returned",
         set_by="barrier.activation (num fit)"),
    Flag("in_jump", None, "F_B/kT steps across ln(t_exp/tau) at a downward jump of the literal num fit, or where a "
                          "model's barrier first appears (its dimple onset: Pogorelov's, or the axisymmetric shell's) below "
                          "ln(t_exp/tau) kT: p_c is the breakpoint",
         set_by="barrier.activation (num fit); barrier.model_pogorelov; scenes (the simulated activation p_c at a "
                "substrate's dimple onset)"),
    Flag("q_star_bracket_dependent", None, "q* of the D_R blow-up depends on how close the root's bracket came to "
                                           "p_c (x ~ dp^0.02, docs/notes/numerics/roots.md): a combined-dr p_c "
                                           "carries the change over two decades of p_tol as pc_error_estimate",
         set_by="barrier.combined (combined-dr)"),
)

FLAGS: dict[str, Flag] = {f.name: f for f in _FLAGS}
UNTRUSTED_FLAGS: dict[str, int] = {f.name: f.exit_code for f in _FLAGS if f.exit_code is not None}
INFO_FLAGS: dict[str, str] = {f.name: f.doc for f in _FLAGS if f.exit_code is None}


def _finish(rec: dict, flags: set, converged: bool) -> dict:
    unknown = flags - set(FLAGS)
    if unknown:  # a flag nobody documented is a bug of the component that set it
        raise RuntimeError(f"undocumented validity flags {sorted(unknown)} (add them to shellbuckle.validity.FLAGS)")
    rec["converged"] = bool(converged)
    rec["flags"] = sorted(flags)
    rec["trusted"] = not (flags & set(UNTRUSTED_FLAGS))
    return rec


def _finite(v) -> bool:
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v)


def pc(rec: dict, cutoff_factor: float = 100.0) -> dict:
    """Add ``converged``, ``flags`` and ``trusted`` to a critical-pressure record (in place; returned).

    flags: the record's own flags plus no_answer (pc_ratio null or not finite), not_converged,
    boundary (q* at pi/R0), cutoff (q* at the cutoff Lambda), non_interval."""
    flags = set(rec.get("flags") or ())
    pc_ratio = rec.get("pc_ratio")
    if not _finite(pc_ratio):
        flags.add("no_answer")
        rec["pc_ratio"] = None
    conv = bool(rec.get("converged", True))
    if not conv:
        flags.add("not_converged")
    if rec.get("boundary"):
        flags.add("boundary")
    if rec.get("non_interval"):
        flags.add("non_interval")
    x = rec.get("q_star_over_q_el")
    tbar = rec.get("tbar")
    if _finite(x) and x > 0 and _finite(tbar):
        from shellbuckle.params import cutoff_x

        if abs(math.log(x / cutoff_x(tbar, cutoff_factor))) < 1e-6:
            flags.add("cutoff")
    return _finish(rec, flags, conv and "no_answer" not in flags)


def barrier(rec: dict, value_key: str = "F_B_over_YR2") -> dict:
    """Add ``converged``, ``flags`` and ``trusted`` to a barrier record (fit, axisymmetric, mesh, saddle).

    The record's own flags are kept; the value ``value_key`` must be finite (else no_answer, and it is
    set to None), ``converged`` False adds not_converged, ``resolved`` False adds under_resolved, an
    ``error_estimate`` that is not finite is set to None."""
    flags = set(rec.get("flags") or ())
    if not _finite(rec.get(value_key)):
        flags.add("no_answer")
        rec[value_key] = None
    conv = bool(rec.get("converged", True))
    if not conv:
        flags.add("not_converged")
    if rec.get("resolved") is False:
        flags.add("under_resolved")
    for k in ("error_estimate", "F_B_richardson"):
        if k in rec and not _finite(rec[k]):
            rec[k] = None
    return _finish(rec, flags, conv and "no_answer" not in flags)


def simulation(rec: dict) -> dict:
    """Add ``converged``, ``flags`` and ``trusted`` to a simulation record (its own flags kept)."""
    flags = set(rec.get("flags") or ())
    conv = bool(rec.get("converged", True))
    if not conv:
        flags.add("not_converged")
    if rec.get("resolved") is False:
        flags.add("under_resolved")
    return _finish(rec, flags, conv)


def flow(rec: dict) -> dict:
    """Add ``converged``, ``flags`` and ``trusted`` to a renormalized-flow record (a scene's flow row).

    ``status`` max_steps or failed (the integrator gave up) adds not_converged; a reported end value
    (``value_keys``) that is not finite adds nonfinite and is set to None."""
    flags = set(rec.get("flags") or ())
    conv = rec.get("status") not in ("max_steps", "failed")
    if not conv:
        flags.add("not_converged")
    for k in rec.get("value_keys", ()):
        if not _finite(rec.get(k)):
            flags.add("nonfinite")
            rec[k] = None
    rec.pop("value_keys", None)
    return _finish(rec, flags, conv)


def exit_code_of(flags, best_effort: bool = False, answered: bool = True) -> int:
    """The exit code for an answer with these flags (0 if trusted, or best effort with an answer)."""
    codes = [UNTRUSTED_FLAGS[f] for f in flags if f in UNTRUSTED_FLAGS]
    if not codes:
        return EXIT_OK
    if best_effort and answered:
        return EXIT_OK
    return min(codes)  # a numerical failure (3) before outside validity (5)


def untrusted(flags) -> list[str]:
    """The flags of ``flags`` that make an answer untrusted, in order."""
    return [f for f in flags if f in UNTRUSTED_FLAGS]


def status_of(rec: dict) -> str:
    """A sweep row's status: "ok" for a trusted answer, else "untrusted: flag, flag"."""
    bad = untrusted(rec.get("flags", ()))
    return "ok" if not bad else "untrusted: " + ", ".join(bad)


def flags_table() -> str:
    """The Markdown table of every flag (docs/reference/errors.md embeds it between the markers
    ``<!-- flags-table -->`` and ``<!-- /flags-table -->``; tests/test_validity.py keeps them equal)."""
    lines = ["| flag | meaning | set by | trusted? |", "| --- | --- | --- | --- |"]
    for f in _FLAGS:
        trust = "yes (informative)" if f.exit_code is None else f"no, exit {f.exit_code}"
        lines.append(f"| `{f.name}` | {f.doc} | {f.set_by} | {trust} |")
    return "\n".join(lines)
