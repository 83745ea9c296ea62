"""A generic SymPy-to-CasADi translator: walks the expression tree, no text is ever evaluated.

Shared sub-expressions stay shared (one CasADi node per distinct SymPy node), in the spirit of
PyDy's split between the matrix-to-code generator and the language printers.
"""
from __future__ import annotations

from typing import Callable

import casadi as ca
import sympy as sp

_FUNCTIONS: dict[type, Callable] = {
    sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.atan: ca.atan, sp.exp: ca.exp,
    sp.log: ca.log, sp.Abs: ca.fabs, sp.floor: ca.floor, sp.sign: ca.sign, sp.atan2: ca.atan2,
    sp.tanh: ca.tanh,
}
_RELATIONS: dict[type, Callable] = {
    sp.StrictLessThan: lambda a, b: a < b, sp.LessThan: lambda a, b: a <= b,
    sp.StrictGreaterThan: lambda a, b: a > b, sp.GreaterThan: lambda a, b: a >= b,
}


class Translator:
    """Translate SymPy expressions over ``symbols`` into CasADi expressions over ``values``."""

    def __init__(self, mapping: dict[sp.Symbol, ca.SX], constants: frozenset[sp.Symbol] = frozenset(),
                 fast: frozenset[sp.Symbol] = frozenset()):
        self._memo: dict[sp.Basic, ca.SX] = dict(mapping)
        self._constants = constants
        self._fast = fast

    def _split(self, e: sp.Basic, op: Callable, sums: bool) -> ca.SX:
        """A sum (product) as the part of ``constants`` alone (one value of the constants, hoisted
        out of a step by derive.c_printer) and the part that varies, each folded on its own, then
        combined: one operation per varying term (factor), and the varying part the same value in
        every expression that shares it (the Hertz force of each arc, K_H times one product). A
        sum's varying part is split further into the terms free of the ``fast`` symbols (those of
        an inner loop: Eq. 6's unknown, which each Newton step changes), folded first and so
        computed once outside the loop, and the rest (products keep one varying part: split
        alike, they measured more instructions per step once compiled, the loop's values
        living longer)."""
        tiers: tuple[list, list, list] = ([], [], [])
        for a in e.args:
            free = a.free_symbols
            tiers[0 if free <= self._constants else 2 if sums and free & self._fast else 1].append(self(a))
        return _fold([_fold(x, op) for x in tiers if x], op)

    def bind(self, symbol: sp.Symbol, value: ca.SX) -> None:
        """Give ``symbol`` a CasADi value (before translating expressions that hold it)."""
        self._memo[symbol] = value

    def __call__(self, expr: sp.Basic) -> ca.SX:
        hit = self._memo.get(expr)
        if hit is None:
            hit = self._memo[expr] = self._node(expr)
        return hit

    def _node(self, e: sp.Basic) -> ca.SX:
        if isinstance(e, sp.Symbol):
            raise KeyError(f"symbol {e} has no CasADi value")
        if e is sp.true:
            return ca.SX(1)
        if e is sp.false:
            return ca.SX(0)
        if e.is_Number or e.is_NumberSymbol:
            return ca.SX(float(e))
        if isinstance(e, sp.Piecewise):
            return self._piecewise(e)
        if hasattr(e, "translated"):   # a function of derive/ with its own expression for the code
            return self(e.translated())
        if hasattr(e, "casadi"):       # ... or its own CasADi operation
            return e.casadi(*[self(a) for a in e.args])
        if isinstance(e, sp.Add):
            return self._split(e, lambda a, b: a + b, True)
        if isinstance(e, sp.Mul):
            return self._split(e, lambda a, b: a * b, False)
        args = [self(a) for a in e.args]
        if isinstance(e, sp.Pow):
            return _power(e, args)
        if isinstance(e, sp.Max):
            return _fold(args, ca.fmax)
        if isinstance(e, sp.Min):
            return _fold(args, ca.fmin)
        if isinstance(e, sp.And):
            return _fold(args, ca.logic_and)
        if isinstance(e, sp.Or):
            return _fold(args, ca.logic_or)
        if isinstance(e, sp.Not):
            return ca.logic_not(args[0])
        for kind, op in _RELATIONS.items():
            if isinstance(e, kind):
                return op(*args)
        for kind, op in _FUNCTIONS.items():
            if isinstance(e, kind):
                return op(*args)
        raise NotImplementedError(f"no CasADi translation for {type(e).__name__}")

    def _piecewise(self, e: sp.Piecewise) -> ca.SX:
        result = None
        for value, cond in reversed(e.args):
            v = self(value)
            result = v if result is None or cond is sp.true else ca.if_else(self(cond), v, result)
        return result


def _fold(args: list, op: Callable):
    out = args[0]
    for a in args[1:]:
        out = op(out, a)
    return out


def _power(e: sp.Pow, args: list):
    base, exp = args
    if e.exp == sp.Rational(1, 2):
        return ca.sqrt(base)
    if e.exp == sp.Rational(3, 2):
        return base * ca.sqrt(base)
    if e.exp == sp.Rational(1, 4):
        return ca.sqrt(ca.sqrt(base))
    if e.exp == sp.Rational(-1, 2):
        return 1 / ca.sqrt(base)
    if e.exp == -1:
        return 1 / base
    if e.exp.is_Integer and 0 < int(e.exp) <= 4:
        return _fold([base] * int(e.exp), lambda a, b: a * b)
    return base ** exp
