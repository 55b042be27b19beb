"""A truncated power series in one small parameter, with SymPy coefficients.

The small-q expansion of the one-loop integrands is done with this class instead
of ``sympy.series``: the integrands are built from dot products, projectors and
propagators of momenta ``k + beta*q``, each of which is a short polynomial in q,
so every operation is a truncated Cauchy product (microseconds per term instead
of minutes for ``series`` on the assembled rational function).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import sympy as sp


@dataclass(frozen=True)
class Ser:
    """sum_{n=0}^{order} c[n] eps**n, truncated at ``order``."""

    c: tuple
    order: int

    @staticmethod
    def const(x, order: int) -> "Ser":
        return Ser((sp.sympify(x),) + (sp.S.Zero,) * order, order)

    @staticmethod
    def from_coeffs(coeffs: Sequence, order: int) -> "Ser":
        cs = [sp.sympify(x) for x in coeffs][: order + 1]
        cs += [sp.S.Zero] * (order + 1 - len(cs))
        return Ser(tuple(cs), order)

    def _lift(self, other) -> "Ser":
        return other if isinstance(other, Ser) else Ser.const(other, self.order)

    def __add__(self, other):
        o = self._lift(other)
        return Ser(tuple(sp.expand(a + b) for a, b in zip(self.c, o.c)), self.order)

    __radd__ = __add__

    def __neg__(self):
        return Ser(tuple(-a for a in self.c), self.order)

    def __sub__(self, other):
        return self + (-self._lift(other))

    def __rsub__(self, other):
        return self._lift(other) - self

    def __mul__(self, other):
        if not isinstance(other, Ser):
            x = sp.sympify(other)
            return Ser(tuple(sp.expand(a * x) for a in self.c), self.order)
        n = self.order
        out = []
        for k in range(n + 1):
            out.append(sp.expand(sum((self.c[i] * other.c[k - i] for i in range(k + 1)), sp.S.Zero)))
        return Ser(tuple(out), n)

    __rmul__ = __mul__

    def is_zero(self) -> bool:
        return all(sp.expand(a) == 0 for a in self.c)

    def valuation(self) -> int:
        """Lowest order with a nonzero coefficient (order+1 if identically zero)."""
        for i, a in enumerate(self.c):
            if sp.expand(a) != 0:
                return i
        return self.order + 1

    def shift_down(self, m: int) -> "Ser":
        """Divide by eps**m (the first m coefficients must vanish)."""
        if m == 0:
            return self
        assert all(sp.expand(a) == 0 for a in self.c[:m])
        return Ser.from_coeffs(list(self.c[m:]), self.order)

    def inverse(self, leading=None) -> "Ser":
        """1/self; ``leading`` may replace the constant coefficient by a symbol."""
        a0 = self.c[0] if leading is None else leading
        if a0 == 0:
            raise ZeroDivisionError("series with vanishing constant term")
        b = [1 / a0]
        for n in range(1, self.order + 1):
            b.append(sp.expand(-sum((self.c[j] * b[n - j] for j in range(1, n + 1)), sp.S.Zero) / a0))
        return Ser(tuple(b), self.order)

    def compose(self, f: Callable, x0, f0_symbol=None) -> "Ser":
        """f(self) by Taylor expansion of f about the constant term x0 = self.c[0].

        ``f0_symbol`` replaces f(x0) (e.g. the symbol D for the kernel on the shell).
        """
        z = sp.Dummy("z")
        fz = f(z)
        delta = Ser((sp.S.Zero,) + self.c[1:], self.order)
        term = Ser.const(1, self.order)
        out = Ser.const(0, self.order)
        deriv = fz
        for n in range(self.order + 1):
            val = deriv.subs(z, x0)
            if n == 0 and f0_symbol is not None:
                val = f0_symbol
            out = out + term * (sp.expand(val) / sp.factorial(n))
            term = term * delta
            deriv = sp.diff(deriv, z)
        return out

    def flip(self) -> "Ser":
        """eps -> -eps."""
        return Ser(tuple(a if i % 2 == 0 else -a for i, a in enumerate(self.c)), self.order)
