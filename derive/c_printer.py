"""Print CasADi SX functions as C: straight-line code over named values, invariants hoisted.

The generic half of the code generator (the model-specific half is :mod:`derive.codegen`): it
reads a function's algorithm (``instruction_id/input/output``) into a graph of values and prints one
C function per CasADi function, plain pointer arguments in the order of its inputs and then its
outputs::

    from derive.c_printer import Printer
    text = Printer(f, invariant=("p", "dt")).c()

With ``invariant`` inputs, the values that depend on them alone (the parameters' constants: K_H
per arc, E*, damping coefficients, dt / 6, ...) are computed once by ``NAME_prepare(inputs...,
d)`` into a derived vector ``d``, and ``NAME_fast(other inputs..., d, outputs...)`` computes the
rest; ``NAME(all inputs..., outputs...)`` is the two in one. Every value is a ``const`` local, so
that the C compiler allocates registers; ``if_else`` is a select, ``fmin``/``fmax`` compare and
select (no calls through the PLT), every division by a value is a multiplication by its reciprocal,
sin and cos are footsim/csrc/numerics.h's (branch-free, the lanes' own operations). In the scalar
print, the row of a table of invariants (an arc's constants) and a step's 0 or 1 times a value (the
slope of a force kept from pulling) are branches that the processor predicts (:data:`PREDICTED`),
so that their conditions stay off the path of the data.

Two flavours print the same graph: :class:`Scalar` (doubles) and :class:`Lanes` (``NAME_lanesW``:
GCC vectors of W = ``FS_LANES`` doubles, one stance per lane, branch-free; the vector helpers are in
footsim/csrc/lanes.h), so that a batch of stances runs the very operations of the scalar step.
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace

import casadi as ca

_BINARY = {
    ca.OP_ADD: "{0} + {1}", ca.OP_SUB: "{0} - {1}", ca.OP_MUL: "{0} * {1}", ca.OP_DIV: "{0} / {1}",
}
_CALL2 = {ca.OP_POW: "pow", ca.OP_CONSTPOW: "pow", ca.OP_ATAN2: "atan2", ca.OP_FMOD: "fmod",
          ca.OP_COPYSIGN: "copysign", ca.OP_HYPOT: "hypot"}
_CALL1 = {ca.OP_SQRT: "sqrt", ca.OP_EXP: "exp", ca.OP_LOG: "log", ca.OP_SIN: "sin", ca.OP_COS: "cos",
          ca.OP_TAN: "tan", ca.OP_ASIN: "asin", ca.OP_ACOS: "acos", ca.OP_ATAN: "atan", ca.OP_SINH: "sinh",
          ca.OP_COSH: "cosh", ca.OP_TANH: "tanh", ca.OP_FABS: "fabs", ca.OP_FLOOR: "floor", ca.OP_CEIL: "ceil",
          ca.OP_ERF: "erf", ca.OP_LOG1P: "log1p", ca.OP_EXPM1: "expm1"}
_COMPARE = {ca.OP_LT: "<", ca.OP_LE: "<=", ca.OP_EQ: "==", ca.OP_NE: "!="}
SELECT = -1
"""Pseudo-operation: CasADi's if_else(c, a, b), read from if_else_zero(c, a) + if_else_zero(!c, b)."""
ROW = -2
"""Pseudo-operation of the scalar print: a chain of selects among invariants, read from a table."""
TABLE = -3
"""Pseudo-operation of the scalar print: the row pointer of a table, chosen once by its conditions."""
PREDICTED = "FOOTSIM_PREDICTED"
"""The macro around the conditions of a table's row and of a step's product (defined at the top of
the C source): GCC's and clang's ``__builtin_expect_with_probability``, so that the compiler keeps
the branches (which the processor predicts: an arc changes twice per stance, the force is positive
throughout the contact) instead of selects or a conversion, which would put the conditions (the
junction residuals, the force's sign) on the path of every Newton step's data."""
_PREDICTED_DEFINITION = (f"#if defined(__has_builtin)\n#if __has_builtin(__builtin_expect_with_probability)\n"
                         f"#define {PREDICTED}(c) __builtin_expect_with_probability((c), 1, 0.999)\n#endif\n#endif\n"
                         f"#ifndef {PREDICTED}\n#define {PREDICTED}(c) (c)\n#endif\n")


@dataclass
class _Value:
    """One value of the algorithm: an operation on other values (``deps``), a constant or an input."""

    op: int
    deps: tuple[int, ...] = ()
    constant: float = 0.0
    source: tuple[int, int] = (0, 0)   # OP_INPUT: (input, nonzero)
    is_bool: bool = False
    invariant: bool = False
    name: str = ""                     # the local's name (empty: a literal)
    position: float = 0.0              # where it is defined in the printed body
    slot: int = 0                      # ROW: its offset in the table; TABLE: the table's offset in d


def literal(v: float) -> str:
    """A double literal that reads back to exactly ``v``."""
    if math.isnan(v):
        return "NAN"
    if math.isinf(v):
        return "INFINITY" if v > 0 else "-INFINITY"
    text = repr(float(v))
    return text if any(c in text for c in ".en") else text + ".0"


class Scalar:
    """C doubles; comparisons are ints."""

    real, boolean = "double", "int"

    def name(self, function: str) -> str:
        return function

    def literal(self, v: float) -> str:
        return literal(v)

    def arg(self, e: str, is_literal: bool) -> str:
        return e

    def to_real(self, e: str) -> str:
        return e

    def select(self, c: str, a: str, b: str) -> str:
        return f"{c} ? {a} : {b}"

    def compare(self, op: str, a: str, b: str) -> str:
        return f"{a} {op} {b}"

    def logic(self, op: int, a: str, b: str = "") -> str:
        return {ca.OP_AND: f"{a} && {b}", ca.OP_OR: f"{a} || {b}", ca.OP_NOT: f"!{a}"}[op]

    def minmax(self, op: int, a: str, b: str) -> str:
        return f"({a} < {b} ? {a} : {b})" if op == ca.OP_FMIN else f"({a} > {b} ? {a} : {b})"

    def call(self, name: str, *args: str) -> str:
        name = {"sin": "footsim_sin", "cos": "footsim_cos", "sqrt": "footsim_sqrt"}.get(name, name)   # footsim/csrc/numerics.h
        return f"{name}({', '.join(args)})"

    def sign(self, a: str) -> str:
        return f"(double)(({a} > 0) - ({a} < 0))"


class Lanes(Scalar):
    """GCC vectors (fs_vd of FS_LANES doubles, fs_vl masks), with footsim/csrc/lanes.h."""

    real, boolean = "fs_vd", "fs_vl"

    def name(self, function: str) -> str:
        return f"FS_LANES_NAME({function})"   # NAME_lanes4, NAME_lanes8: the width it is compiled for

    def arg(self, e: str, is_literal: bool) -> str:
        return f"FS_V({e})" if is_literal else e

    def to_real(self, e: str) -> str:
        return f"fs_b2d({e})"

    def select(self, c: str, a: str, b: str) -> str:
        return f"fs_sel({c}, {a}, {b})"

    def compare(self, op: str, a: str, b: str) -> str:
        return f"(fs_vl)({a} {op} {b})"

    def logic(self, op: int, a: str, b: str = "") -> str:
        return {ca.OP_AND: f"{a} & {b}", ca.OP_OR: f"{a} | {b}", ca.OP_NOT: f"~{a}"}[op]

    def minmax(self, op: int, a: str, b: str) -> str:
        return f"fs_sel((fs_vl)({a} {'<' if op == ca.OP_FMIN else '>'} {b}), {a}, {b})"

    def call(self, name: str, *args: str) -> str:
        return f"fs_{name}({', '.join(args)})"

    def sign(self, a: str) -> str:
        return f"(fs_b2d((fs_vl)({a} > 0)) - fs_b2d((fs_vl)({a} < 0)))"


@dataclass
class Printer:
    """The C text of one CasADi SX function (see the module docstring)."""

    f: ca.Function
    invariant: tuple[str, ...] = ()
    values: list[_Value] = field(default_factory=list, init=False)
    outputs: list[tuple[int, int, int]] = field(default_factory=list, init=False)  # (out, nz, value)

    def __post_init__(self) -> None:
        names = [self.f.name_in(i) for i in range(self.f.n_in())]
        unknown = set(self.invariant) - set(names)
        if unknown:
            raise ValueError(f"{self.f.name()}: no inputs {sorted(unknown)}")
        self._invariant_inputs = {names.index(n) for n in self.invariant}
        self._read()

    # --- the graph -------------------------------------------------------------------------

    def _read(self) -> None:
        f = self.f
        slot: dict[int, int] = {}
        for k in range(f.n_instructions()):
            op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_OUTPUT:
                self.outputs.append((outs[0], outs[1], slot[ins[0]]))
                continue
            index = len(self.values)
            if op == ca.OP_CONST:
                v = _Value(op, constant=f.instruction_constant(k), invariant=True)
            elif op == ca.OP_INPUT:
                v = _Value(op, source=(ins[0], ins[1]), invariant=ins[0] in self._invariant_inputs)
            else:
                deps = tuple(slot[i] for i in ins)
                if self._is_truth(op, deps):
                    slot[outs[0]] = deps[1]
                    continue
                v = self._operation(op, deps)
            if v.op != ca.OP_CONST:
                v.name = f"a{index}"
            v.position = index
            self.values.append(v)
            slot[outs[0]] = index
        self._reciprocals()
        self._invariant_selects()

    def _operation(self, op: int, deps: tuple[int, ...]) -> _Value:
        invariant = all(self.values[d].invariant for d in deps)
        if op == ca.OP_ADD and self._is_select(deps):
            (c, a), (_, b) = self.values[deps[0]].deps, self.values[deps[1]].deps
            op, deps = SELECT, (c, a, b)
        elif not (op in _BINARY or op in _CALL1 or op in _CALL2 or op in _COMPARE or op in (
                ca.OP_IF_ELSE_ZERO, ca.OP_NOT, ca.OP_AND, ca.OP_OR, ca.OP_FMIN, ca.OP_FMAX, ca.OP_ASSIGN,
                ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_INV, ca.OP_SIGN)):
            raise NotImplementedError(f"{self.f.name()}: no C for CasADi operation {op}")
        is_bool = op in _COMPARE or op in (ca.OP_NOT, ca.OP_AND, ca.OP_OR)
        return _Value(op, deps, is_bool=is_bool, invariant=invariant)

    def _is_truth(self, op: int, deps: tuple[int, ...]) -> bool:
        """c < b with b a comparison (0 or 1) and 0 <= c < 1 is b itself (Eq. 6's solver passes
        its arc choice as comparisons to the model, which reads each as side > 1/2)."""
        if op != ca.OP_LT:
            return False
        c, b = (self.values[d] for d in deps)
        return c.op == ca.OP_CONST and 0 <= c.constant < 1 and b.is_bool

    def _is_select(self, deps: tuple[int, ...]) -> bool:
        """ADD(if_else_zero(c, a), if_else_zero(!c, b)): CasADi's if_else(c, a, b)."""
        x, y = (self.values[d] for d in deps)
        if x.op != ca.OP_IF_ELSE_ZERO or y.op != ca.OP_IF_ELSE_ZERO:
            return False
        neg = self.values[y.deps[0]]
        return neg.op == ca.OP_NOT and neg.deps[0] == x.deps[0]

    def _reciprocals(self) -> None:
        """x / b becomes x * (1 / b) for every b but a literal, 1 / b computed once (with the
        invariants when b is one): one division per divisor (CasADi writes x * (1 / b) as x / b).
        Differs from x / b by at most an ulp, and the same way in every function that divides by b,
        so that a step and its sensitivity step agree bit for bit."""
        recip: dict[int, int] = {}
        for k, v in enumerate(list(self.values)):
            if v.op != ca.OP_DIV or self.values[v.deps[1]].op == ca.OP_CONST:
                continue
            b = v.deps[1]
            if b not in recip:
                recip[b] = len(self.values)
                self.values.append(_Value(ca.OP_INV, (b,), invariant=self.values[b].invariant, name=f"r{b}",
                                          position=k - 0.5))
            r = self.values[recip[b]]
            r.position = min(r.position, k - 0.5)
            v.op, v.deps = ca.OP_MUL, (v.deps[0], recip[b])

    def _invariant_selects(self) -> None:
        """if_else_zero(c, a b) with c and a invariant becomes if_else_zero(c, a) b, the select
        computed once with the invariants (CasADi pushes a product into the select: a damping law's
        switch would otherwise be a test and a branch at each use). The same value but for the sign
        of a zero where c does not hold."""
        for k, v in enumerate(list(self.values)):
            if v.op != ca.OP_IF_ELSE_ZERO or v.invariant or not self.values[v.deps[0]].invariant:
                continue
            product = self.values[v.deps[1]]
            if product.op != ca.OP_MUL:
                continue
            fixed = [d for d in product.deps if self.values[d].invariant]
            if not fixed or len(fixed) == 2:
                continue
            other = product.deps[1] if fixed[0] == product.deps[0] else product.deps[0]
            w = len(self.values)
            self.values.append(_Value(ca.OP_IF_ELSE_ZERO, (v.deps[0], fixed[0]), invariant=True, name=f"z{k}",
                                      position=k - 0.25))
            v.op, v.deps = ca.OP_MUL, (w, other)

    def _needed(self, roots: set[int], within: set[int] | None = None) -> set[int]:
        """The values that ``roots`` depend on (stopping at values outside ``within``)."""
        seen: set[int] = set()
        stack = list(roots)
        while stack:
            k = stack.pop()
            if k in seen:
                continue
            seen.add(k)
            if within is None or k in within:
                stack.extend(self.values[k].deps)
        return seen

    def derived(self) -> list[int]:
        """Invariant values (not literals) that the variant part reads: the derived vector ``d``."""
        if not self._invariant_inputs:
            return []
        out = set()
        for k in self._needed({v for _, _, v in self.outputs}):
            v = self.values[k]
            if not v.invariant:
                out.update(d for d in v.deps if self.values[d].invariant and self.values[d].name)
        out.update(v for _, _, v in self.outputs if self.values[v].invariant and self.values[v].name)
        return sorted(out)

    # --- printing --------------------------------------------------------------------------

    def _ref(self, k: int, fl: Scalar, as_real: bool = True, in_call: bool = False) -> str:
        v = self.values[k]
        if v.op == ca.OP_CONST:
            return fl.arg(fl.literal(v.constant), in_call)
        return fl.to_real(v.name) if (v.is_bool and as_real) else v.name

    def _cond(self, k: int, fl: Scalar) -> str:
        v = self.values[k]
        if v.is_bool:
            return v.name
        return fl.compare("!=", self._ref(k, fl), "0.0")

    def _code(self, k: int, fl: Scalar) -> str:
        """The right-hand side that defines value k."""
        v = self.values[k]
        op, d = v.op, v.deps
        r = lambda i, call=False: self._ref(d[i], fl, in_call=call)  # noqa: E731
        if op == ca.OP_INPUT:
            return f"{self.f.name_in(v.source[0])}[{v.source[1]}]"
        if op == ROW:
            return f"{self.values[d[0]].name}[{v.slot}]"
        if op == TABLE:   # an if-else chain: branches that predict well (see _tabled), not selects
            base, rows = v.source
            row = lambda i: f"{v.name} = d + {base + i * rows};"  # noqa: E731
            chain = [f"if ({PREDICTED}({self._cond(c, fl)})) {row(i)}" for i, c in enumerate(d)]
            return " else ".join(chain + [row(len(d))])
        if op == SELECT:
            return fl.select(self._cond(d[0], fl), r(1, True), r(2, True))
        if op == ca.OP_IF_ELSE_ZERO:
            return fl.select(self._cond(d[0], fl), r(1, True), fl.arg("0.0", True))
        if op == ca.OP_MUL and type(fl) is Scalar and any(self.values[i].is_bool for i in d):
            b = 0 if self.values[d[0]].is_bool else 1   # a step's 0 or 1 times x: a branch, x or 0
            return f"{PREDICTED}({self._cond(d[b], fl)}) ? {r(1 - b, True)} : 0.0"
        if op in _BINARY:
            return _BINARY[op].format(r(0), r(1))
        if op in _COMPARE:
            return fl.compare(_COMPARE[op], r(0), r(1))
        if op == ca.OP_NOT:
            return fl.logic(op, self._cond(d[0], fl))
        if op in (ca.OP_AND, ca.OP_OR):
            return fl.logic(op, self._cond(d[0], fl), self._cond(d[1], fl))
        if op in (ca.OP_FMIN, ca.OP_FMAX):
            return fl.minmax(op, r(0, True), r(1, True))
        if op in _CALL1:
            return fl.call(_CALL1[op], r(0, True))
        if op in _CALL2:
            return fl.call(_CALL2[op], r(0, True), r(1, True))
        return {ca.OP_ASSIGN: "{0}", ca.OP_NEG: "-{0}", ca.OP_SQ: "{0} * {0}", ca.OP_TWICE: "{0} + {0}",
                ca.OP_INV: "1.0 / {0}"}.get(op, "").format(r(0)) if op != ca.OP_SIGN else fl.sign(r(0))

    def _body(self, keep: set[int], fl: Scalar, loads: dict[int, str] | None = None,
              at: dict[int, float] | None = None) -> list[str]:
        lines = []
        at = at or {}
        for k in sorted(keep, key=lambda i: at.get(i, self.values[i].position)):
            v = self.values[k]
            if not v.name:
                continue
            ctype = fl.boolean if v.is_bool else fl.real
            if v.op == TABLE:
                lines += [f"  const {fl.real} *restrict {v.name};", f"  {self._code(k, fl)}"]
                continue
            code = loads[k] if loads and k in loads else self._code(k, fl)
            if not v.is_bool and v.deps and all(self.values[d].op == ca.OP_CONST for d in v.deps):
                code = fl.arg(code, True)   # an operation on literals alone is a scalar: broadcast it
            lines.append(f"  const {ctype} {v.name} = {code};")
        return lines

    def _signature(self, name: str, inputs: list[int], extra_in: list[str], outputs: bool,
                   extra_out: list[str], fl: Scalar, restrict: str = "restrict ") -> str:
        """``name(const double *in..., double *out...)`` (restrict pointers in definitions only:
        a top-level qualifier, so the header's prototypes without it match, in C++ too)."""
        f, r, t = self.f, restrict, fl.real
        args = [f"const {t} *{r}{f.name_in(i)}" for i in inputs]
        args += [f"const {t} *{r}{a}" for a in extra_in]
        if outputs:
            args += [f"{t} *{r}{f.name_out(i)}" for i in range(f.n_out())]
        args += [f"{t} *{r}{a}" for a in extra_out]
        return f"{name}({', '.join(args)})"

    def _store(self, fl: Scalar) -> list[str]:
        return [f"  {self.f.name_out(o)}[{nz}] = {self._ref(v, fl, in_call=True)};" for o, nz, v in self.outputs]

    def c(self) -> str:
        """The C definitions (plain; with invariants also ``_prepare`` and ``_fast``)."""
        f, name, fl = self.f, self.f.name(), Scalar()
        everything = self._needed({v for _, _, v in self.outputs})
        parts = [f"/* {self.describe()} */"]
        plain = list(range(f.n_in()))
        if not self._invariant_inputs:
            parts.append(f"void {self._signature(name, plain, [], True, [], fl)} {{")
            parts += self._body(everything, fl) + self._store(fl) + ["}"]
            return "\n".join(parts) + "\n"
        d = self.derived()
        tab, entries = self._tabled()
        everything = tab._needed({v for _, _, v in self.outputs})
        inv_in = sorted(self._invariant_inputs)
        var_in = [i for i in plain if i not in self._invariant_inputs]
        invariant_values = {k for k in self._needed({v for _, _, v in self.outputs}) if self.values[k].invariant}
        leaves = {k for _, k in entries if tab.values[k].name}
        prep = tab._needed(set(d) | leaves, invariant_values) & invariant_values
        parts.append(f"void {self._signature(name + '_prepare', inv_in, [], False, ['d'], fl)} {{")
        parts += tab._body(prep, fl) + [f"  d[{j}] = {self.values[k].name};" for j, k in enumerate(d)]
        parts += [f"  d[{j}] = {tab._ref(k, fl)};" for j, k in entries] + ["}"]
        parts.append(tab._fast(name, var_in, d, everything, fl))
        call_prep = ", ".join([f.name_in(i) for i in inv_in] + ["d"])
        call_fast = ", ".join([f.name_in(i) for i in var_in] + ["d"] + [f.name_out(i) for i in range(f.n_out())])
        parts.append(f"void {self._signature(name, plain, [], True, [], fl)} {{")
        parts += [f"  double d[{self.nd()}];", f"  {name}_prepare({call_prep});",
                  f"  {name}_fast({call_fast});", "}"]
        return "\n".join(parts) + "\n"

    def nd(self) -> int:
        """Length of the derived vector ``d`` of the scalar step: :meth:`derived`, then the tables."""
        return max(len(self.derived()) + len(self._tabled()[1]), 1)

    def _tabled(self) -> tuple["Printer", list[tuple[int, int]]]:
        """The graph of the scalar print, with every chain of selects among invariant values,
        select(c1, a1, select(c2, a2, ... an)), as a ROW of a table: per set of conditions, one
        TABLE value picks once the row of the branch taken (``d + base + m i``, i the first
        condition that holds, m the table's width), and each chain reads its entry there (an arc's
        constants: its centre, radius, Hertz stiffness, ...). The same values as the selects, bit
        for bit; the lanes print keeps the selects (branch-free). Returns the graph and the table
        entries (index into d, the value written there by ``_prepare``), after :meth:`derived`."""
        if getattr(self, "_tabled_cache", None) is not None:
            return self._tabled_cache
        values = [replace(v) for v in self.values]
        chains: dict[int, tuple[tuple[int, ...], tuple[int, ...]]] = {}
        for k, v in enumerate(values):
            if v.op != SELECT or v.invariant or not self._invariant_inputs:
                continue
            conds, leaves, cur = [], [], k
            while values[cur].op == SELECT and not values[cur].invariant and values[values[cur].deps[1]].invariant:
                conds.append(values[cur].deps[0])
                leaves.append(values[cur].deps[1])
                cur = values[cur].deps[2]
            if conds and values[cur].invariant:
                chains[k] = (tuple(conds), (*leaves, cur))
        tab = copy.copy(self)
        tab.values = values
        tables: dict[tuple[int, ...], int] = {}
        for k, (conds, _) in chains.items():
            if conds not in tables:
                tables[conds] = len(values)
                values.append(_Value(TABLE, conds, name=f"t{k}", position=k - 0.25))
            values[k].op, values[k].deps = ROW, (tables[conds],)
        needed = tab._needed({v for _, _, v in self.outputs})
        base, entries = len(self.derived()), []
        written: dict[tuple[tuple[int, ...], ...], int] = {}   # the same rows: the same table in d
        for conds, t in tables.items():
            rows = [k for k in sorted(chains) if chains[k][0] == conds and k in needed]
            if not rows or t not in needed:
                continue
            distinct = tuple(dict.fromkeys(chains[k][1] for k in rows))
            for k in rows:
                values[k].slot = distinct.index(chains[k][1])
            values[t].position = min(values[k].position for k in rows) - 0.25
            if distinct not in written:
                written[distinct] = base
                for i in range(len(conds) + 1):
                    entries += [(base + i * len(distinct) + j, leaves[i]) for j, leaves in enumerate(distinct)]
                base += len(distinct) * (len(conds) + 1)
            values[t].source = (written[distinct], len(distinct))
        tab._numeric_flags(needed)
        self._tabled_cache = (tab, entries)
        return self._tabled_cache

    def _numeric_flags(self, needed: set[int]) -> None:
        """Comparisons of the invariants that the variant part uses as numbers only (a 0 or 1 weight
        of a term) become doubles, 0.0 or 1.0, so that ``_fast`` reads them from d as they are
        (a comparison read back from d is a test at each use)."""
        as_number = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_NEG}
        used: dict[int, bool] = {}
        for k in needed:
            v = self.values[k]
            for dep in v.deps:
                if self.values[dep].is_bool:
                    used[dep] = used.get(dep, True) and v.op in as_number
        for k, numeric in used.items():
            if numeric and self.values[k].invariant:
                self.values[k].is_bool = False

    def _fast(self, name: str, var_in: list[int], d: list[int], everything: set[int], fl: Scalar) -> str:
        fast = {k for k in everything if not self.values[k].invariant} | set(d)
        loads = {k: fl.compare("!=", f"d[{j}]", "0.0") if self.values[k].is_bool else f"d[{j}]"
                 for j, k in enumerate(d)}
        first: dict[int, float] = {}
        for k in fast:
            for dep in self.values[k].deps:
                if dep in loads:
                    first[dep] = min(first.get(dep, math.inf), self.values[k].position - 0.125)
        head = f"void {self._signature(fl.name(name + '_fast'), var_in, ['d'], True, [], fl)} {{"
        return "\n".join([head, *self._body(fast, fl, loads, first), *self._store(fl), "}"])

    def lanes(self) -> str:
        """``NAME_fast_lanesW``: the variant part on fs_vd vectors of W lanes (one stance per lane),
        the derived vector ``d`` of each lane transposed into fs_vd (d[j] holds entry j of every
        lane); W is FS_LANES where the source is compiled (footsim.model.artifacts compiles it for 4 and 8)."""
        if not self._invariant_inputs:
            raise ValueError(f"{self.f.name()}: lanes need the invariant inputs hoisted")
        everything = self._needed({v for _, _, v in self.outputs})
        var_in = [i for i in range(self.f.n_in()) if i not in self._invariant_inputs]
        return f"/* {self.describe()}, on lanes */\n" + self._fast(self.f.name(), var_in, self.derived(),
                                                                  everything, Lanes()) + "\n"

    def batch(self) -> str:
        """``NAME_batch(n, in, stride, out)``: NAME on n samples; input i of sample k at
        ``in[i] + k stride[i]`` (stride 0: shared), output o at ``out[o] + k nnz(o)``."""
        f, name = self.f, self.f.name()
        ins = ", ".join(f"in[{i}] + k * stride[{i}]" for i in range(f.n_in()))
        outs = ", ".join(f"out[{o}] + k * {f.nnz_out(o)}" for o in range(f.n_out()))
        return (f"void {name}_batch(long n, const double *const *in, const long *stride, double *const *out) {{\n"
                f"  for (long k = 0; k < n; ++k) {name}({ins}, {outs});\n}}\n")

    def describe(self) -> str:
        f = self.f
        ins = ", ".join(f"{f.name_in(i)}[{f.nnz_in(i)}]" for i in range(f.n_in()))
        outs = ", ".join(f"{f.name_out(i)}[{f.nnz_out(i)}]" for i in range(f.n_out()))
        return f"{f.name()}: {ins} -> {outs}"

    def declarations(self) -> str:
        """Prototypes for the header."""
        f, name, fl = self.f, self.f.name(), Scalar()
        plain = list(range(f.n_in()))
        sizes = [f"#define {name.upper()}_NNZ_{f.name_in(i).upper()} {f.nnz_in(i)}" for i in plain]
        sizes += [f"#define {name.upper()}_NNZ_{f.name_out(i).upper()} {f.nnz_out(i)}" for i in range(f.n_out())]
        lines = [f"/* {self.describe()} */", *sizes, f"void {self._signature(name, plain, [], True, [], fl, '')};",
                 f"void {name}_batch(long n, const double *const *in, const long *stride, double *const *out);"]
        if self._invariant_inputs:
            inv_in = sorted(self._invariant_inputs)
            var_in = [i for i in plain if i not in self._invariant_inputs]
            lines.insert(1, f"#define {name.upper()}_ND {self.nd()}")
            lines.append(f"void {self._signature(name + '_prepare', inv_in, [], False, ['d'], fl, '')};")
            lines.append(f"void {self._signature(name + '_fast', var_in, ['d'], True, [], fl, '')};")
        return "\n".join(lines) + "\n"

    def lanes_declaration(self) -> str:
        f, name, lanes = self.f, self.f.name(), Lanes()
        var_in = [i for i in range(f.n_in()) if i not in self._invariant_inputs]
        return f"void {self._signature(lanes.name(name + '_fast'), var_in, ['d'], True, [], lanes, '')};\n"


def module(printers: list[Printer], name: str) -> tuple[str, str]:
    """The C source and header of a set of printed functions."""
    guard = name.upper() + "_H"
    head = [f"/* {name}.h: generated by derive (make derive); do not edit. */", f"#ifndef {guard}",
            f"#define {guard}", "#ifdef __cplusplus", 'extern "C" {', "#endif"]
    nd = max([p.nd() for p in printers if p.invariant] + [1])
    head.append(f"#define {name.upper()}_ND_MAX {nd}  /* the longest derived vector d */\n")
    head += [p.declarations() for p in printers]
    head += ["#ifdef __cplusplus", "}", "#endif", f"#endif /* {guard} */", ""]
    body = [f"/* {name}.c: generated by derive (make derive); do not edit. */", "#include <math.h>",
            '#include "numerics.h"', f'#include "{name}.h"', "", _PREDICTED_DEFINITION]
    for p in printers:
        body += [p.c(), p.batch()]
    return "\n".join(body), "\n".join(head)


def lanes_module(printers: list[Printer], name: str) -> tuple[str, str]:
    """The C source and header of the lanes versions of ``printers`` (compiled with lanes.h)."""
    guard = name.upper() + "_H"
    head = [f"/* {name}.h: generated by derive (make derive); do not edit. */", f"#ifndef {guard}",
            f"#define {guard}", '#include "lanes.h"', ""]
    head += [p.lanes_declaration() for p in printers]
    head += [f"#endif /* {guard} */", ""]
    body = [f"/* {name}.c: generated by derive (make derive); do not edit. */", f'#include "{name}.h"', ""]
    body += [p.lanes() for p in printers]
    return "\n".join(body), "\n".join(head)
