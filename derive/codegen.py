"""Printing and templating: the one place where SymPy expressions become source text.

A derivation module returns :class:`KernelSpec` objects (plain data).  This module
turns a list of specs into a Python module of ``@numba.njit(cache=True)`` kernels
through a Jinja2 template, deterministically:

* explicit argument order, ``cse(order='canonical')`` with numbered temporaries;
* no dates, no tool versions; a header naming the derivation, the template and a
  SHA-256 of the inputs (the printed expressions, the template and macros.jinja), and for the
  files of a model folder the one derivation hash they share (derive/contract.py);
* files are rewritten only when their bytes change (numba's cache keys on mtime).
"""

from __future__ import annotations

import difflib
import functools
import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import jinja2
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

TEMPLATE_DIR = Path(__file__).parent / "templates"


@dataclass(frozen=True)
class KernelSpec:
    """A kernel: name, ordered scalar arguments, named outputs, documentation.

    ``outputs`` is a sequence of (name, expression); the kernel returns them in
    order (a single value if there is one output, else a tuple).
    ``equation`` names the paper equation the kernel corresponds to.
    """

    name: str
    args: tuple[sp.Symbol, ...]
    outputs: tuple[tuple[str, sp.Expr], ...]
    doc: str
    equation: str = ""
    cse: bool = True
    exp_var: str = ""  # name of an argument v: exp(c v) are printed as powers of one exp (one_exp)
    max_mul_power: int = 8  # integer powers up to this (and x^(+-3/2)) by multiplication, not pow()


@dataclass
class GeneratedModule:
    """A module to be written into generated/: its specs and template context."""

    filename: str
    derivation: str  # dotted name of the derive/ function that produced the specs
    template: str  # template file name in derive/templates
    specs: list[KernelSpec]
    context: dict = field(default_factory=dict)


class NumbaPrinter(PythonCodePrinter):
    """Python printer whose output numba compiles: math.* functions, float literals.

    Rationals are printed as float literals divided out exactly in double, powers
    with small integer exponents as repeated multiplication (faster in numba and
    deterministic), and Piecewise always with a final True branch.
    """

    def __init__(self, settings=None):
        super().__init__({"fully_qualified_modules": True, **(settings or {})})

    def _print_Rational(self, expr):
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Integer(self, expr):
        return f"{float(expr)!r}"

    def _print_Float(self, expr):
        return repr(float(expr))

    max_mul_power = 8

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 1 <= abs(int(exp)) <= self.max_mul_power:
            n = abs(int(exp))
            b = self.parenthesize(base, 100)  # always parenthesize non-atoms
            body = _mul_power(b, n)
            return f"({body})" if exp > 0 else f"(1.0/({body}))"
        if self.max_mul_power > 8 and abs(exp) == sp.Rational(3, 2):
            b = self.parenthesize(base, 100)
            body = f"{b}*math.sqrt({self._print(base)})"
            return f"({body})" if exp > 0 else f"(1.0/({body}))"
        if exp == sp.Rational(1, 2):
            return f"math.sqrt({self._print(base)})"
        if exp == -sp.Rational(1, 2):
            return f"(1.0/math.sqrt({self._print(base)}))"
        return f"({self.parenthesize(base, 100)}**({self._print(exp)}))"

    def _print_Piecewise(self, expr):
        if expr.args[-1].cond != sp.true:
            raise ValueError("Piecewise must end with a True branch for numba")
        out = self._print(expr.args[-1].expr)
        for e, c in reversed(expr.args[:-1]):
            out = f"(({self._print(e)}) if ({self._print(c)}) else ({out}))"
        return out

    def _print_Function(self, expr):
        name = getattr(expr.func, "kernel_name", None)
        if name is None:
            return super()._print_Function(expr)
        return f"{name}({', '.join(self._print(a) for a in expr.args)})"

    def _print_Abs(self, expr):
        return f"abs({self._print(expr.args[0])})"

    def _print_exp(self, expr):
        return f"math.exp({self._print(expr.args[0])})"

    def _print_log(self, expr):
        return f"math.log({self._print(expr.args[0])})"


def _mul_power(b: str, n: int) -> str:
    """b^n as products: b*b*... up to 8 factors (as always printed), above that the two
    halves (the same subexpression twice: computed once by the compiler)."""
    if n <= 8:
        return "*".join([b] * n)
    h = n // 2
    return f"({_mul_power(b, h)})*({_mul_power(b, n - h)})"


def _printer(max_mul_power: int = 8) -> NumbaPrinter:
    pr = NumbaPrinter()
    pr.max_mul_power = max_mul_power
    return pr


def one_exp(exprs, var):
    """exp(c var) for rational c, all as integer powers of one exp(g var) (g the rational gcd
    of the c, negative if all are): (expressions over the symbols e_<var>, e_<var>_<n>,
    [(symbol, definition)] to print first).  The same value to a few ulp, one exp instead of
    one per coefficient; powers above 2 by multiplying lower ones (no pow call)."""
    atoms = sorted({a for e in exprs for a in e.atoms(sp.exp) if (a.args[0] / var).is_Rational},
                   key=sp.default_sort_key)
    cs = [a.args[0] / var for a in atoms]
    if len(atoms) < 2:
        return exprs, []
    g = functools.reduce(sp.gcd, cs)
    if all(c < 0 for c in cs):
        g = -abs(g)
    ns = {a: int(c / g) for a, c in zip(atoms, cs)}
    if min(ns.values()) < 1:  # mixed signs: left as they are
        return exprs, []
    base = sp.Symbol(f"e_{var}")
    pw = {1: base}
    prelude = [(base, sp.exp(g * var))]
    for n in range(2, max(ns.values()) + 1):
        pw[n] = sp.Symbol(f"e_{var}_{n}")
        half = n // 2
        prelude.append((pw[n], sp.Mul(pw[half], pw[n - half], evaluate=False)))
    sub = {a: pw[n] for a, n in ns.items()}
    need = set(sub.values())
    for s_, d in reversed(prelude):  # what the used powers are built from
        if s_ in need:
            need |= d.free_symbols - {var}
    prelude = [(s_, d) for s_, d in prelude if s_ in need]
    return [e.xreplace(sub) for e in exprs], prelude


def kernel_body(spec: KernelSpec) -> tuple[list[tuple[str, str]], list[str]]:
    """Return (temporaries, outputs) as source strings, after canonical CSE."""
    pr = _printer(spec.max_mul_power)
    exprs = [e for _, e in spec.outputs]
    prelude = []
    if spec.exp_var:
        var = next(a for a in spec.args if str(a) == spec.exp_var)
        exprs, prelude = one_exp(exprs, var)
    if spec.cse:
        symbols = sp.numbered_symbols("t")
        reps, reduced = sp.cse(exprs, symbols=symbols, order="canonical")
    else:
        reps, reduced = [], exprs
    temps = [(str(s), pr.doprint(e)) for s, e in prelude + list(reps)]
    outs = [pr.doprint(e) for e in reduced]
    return temps, outs


def _idx(fmt: str, start: int, stop: int) -> str:
    """'a[0], a[1], ...': fmt.format(i) for i in range(start, stop), comma-separated (templates: idx)."""
    return ", ".join(fmt.format(i) for i in range(start, stop))


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATE_DIR)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )
    env.globals["idx"] = _idx
    return env


MACROS = "macros.jinja"  # imported by the templates: its source is part of their input hashes


@dataclass
class Prepared:
    """A module's printed kernels (template data) and the hash of everything that determines its text."""

    kernels: list[dict]
    input_hash: str


def prepare(module: GeneratedModule) -> Prepared:
    """Print a module's kernels (canonical CSE) and hash its inputs: template, macros, context, kernels."""
    kernels = []
    for spec in module.specs:
        temps, outs = kernel_body(spec)
        kernels.append(
            {
                "name": spec.name,
                "args": [str(a) for a in spec.args],
                "doc": "\n    ".join(spec.doc.strip().splitlines()),
                "equation": spec.equation,
                "temps": temps,
                "outputs": outs,
                "output_names": [n for n, _ in spec.outputs],
            }
        )
    # the hash covers everything that determines the output
    h = hashlib.sha256()
    source = (TEMPLATE_DIR / module.template).read_text()
    h.update(source.encode())
    if f'import "{MACROS}"' in source:  # a template without macros keeps the hash it had before them
        h.update((TEMPLATE_DIR / MACROS).read_text().encode())
    h.update(repr(sorted(module.context.items())).encode())
    for k in kernels:
        h.update(repr(sorted(k.items())).encode())
    return Prepared(kernels, h.hexdigest())


def derivation_hash(prepared: Sequence[tuple[str, Prepared]]) -> str:
    """One hash of the derivation that produced a model folder: its files' names and input hashes."""
    h = hashlib.sha256()
    for filename, prep in sorted(prepared, key=lambda fp: fp[0]):
        h.update(f"{filename}:{prep.input_hash}\n".encode())
    return h.hexdigest()


def render(module: GeneratedModule, prepared: Prepared | None = None, derivation_hash: str = "") -> str:
    """Render a module to source text (deterministic); ``derivation_hash``: its model folder's (header)."""
    prep = prepare(module) if prepared is None else prepared
    text = _environment().get_template(module.template).render(
        kernels=prep.kernels,
        derivation=module.derivation,
        template=module.template,
        input_hash=prep.input_hash,
        derivation_hash=derivation_hash,
        **module.context,
    )
    if module.filename.endswith(".py"):
        missing = undefined_names(text)
        if missing:  # a kernel calls a function the module does not define (a spec left out)
            raise RuntimeError(f"generated {module.filename} ({module.template}): undefined names "
                               f"{', '.join(missing)} (add their specs to {module.derivation})")
    return text


def undefined_names(text: str) -> list[str]:
    """Names a module's functions read as globals that it neither defines, imports nor gets from
    builtins (numba would raise a TypingError at the first call; Python a NameError)."""
    import builtins
    import symtable

    top = symtable.symtable(text, "<generated>", "exec")
    defined = {sym.get_name() for sym in top.get_symbols() if sym.is_assigned() or sym.is_imported()}
    defined |= set(dir(builtins)) | {"__file__", "__name__", "__doc__"}
    missing = {sym.get_name() for sym in top.get_symbols() if sym.is_referenced() and not sym.is_assigned()
               and not sym.is_imported()} - defined

    def walk(table):
        for child in table.get_children():
            for sym in child.get_symbols():
                if sym.is_global() and sym.is_referenced() and sym.get_name() not in defined:
                    missing.add(sym.get_name())
            walk(child)

    walk(top)
    return sorted(missing)


def write_if_changed(path: Path, text: str) -> bool:
    """Write ``text`` to ``path`` only if the bytes differ; return True if written."""
    data = text.encode()
    if path.exists() and path.read_bytes() == data:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(path)
    return True


def diff(path: Path, text: str) -> str:
    """Unified diff between the file on disk and the freshly rendered text."""
    old = path.read_text().splitlines(keepends=True) if path.exists() else []
    new = text.splitlines(keepends=True)
    return "".join(difflib.unified_diff(old, new, str(path) + " (on disk)", str(path) + " (derived)"))


def render_all(modules: Sequence[GeneratedModule]) -> dict[str, str]:
    return {m.filename: render(m) for m in modules}


def exp_in_s(specs, max_mul_power: int = 8):
    """The flow kernels print exp(c s) as powers of one exp (codegen.one_exp; ~25 % of a
    flow's time was in the six exps of its right-hand side); rg_flow also integer powers up
    to 16 by multiplication (a pow() call for t^12 was another ~15 %; docs/notes/numerics/).
    rg_stiff prints its copy of the right-hand side and margins the same way, its Jacobian
    keeps pow() (derive/jacobian.py)."""
    from dataclasses import replace

    return [replace(x, exp_var="s" if any(str(a) == "s" for a in x.args) else "", max_mul_power=max_mul_power)
            for x in specs]
