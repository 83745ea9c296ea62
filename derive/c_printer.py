"""Print CasADi SX functions as C: straight-line code over named values, invariants hoisted.

The generic half of the code generator (the model-specific half is :mod:`derive.codegen`): it
reads a function's algorithm (``instruction_id/input/output``) and prints one C function per
CasADi function, plain pointer arguments in the order of its inputs and then its outputs::

    from derive.c_printer import Printer
    text = Printer(f, invariant=("p", "dt")).c()

With ``invariant`` inputs, the values that depend on them alone (the parameters' constants: K_H
per arc, E*, damping coefficients, dt / 6, ...) are computed once by ``NAME_prepare(inputs...,
d)`` into a derived vector ``d``, and ``NAME_fast(other inputs..., d, outputs...)`` computes the
rest; ``NAME(all inputs..., outputs...)`` is the two in one. Every value is a ``const`` local,
so that the C compiler allocates registers; ``if_else`` is a ternary, ``fmin``/``fmax`` compare
and select (no calls through the PLT), comparisons are ``int``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

REAL = "double"

_BINARY = {
    ca.OP_ADD: "{0} + {1}", ca.OP_SUB: "{0} - {1}", ca.OP_MUL: "{0} * {1}", ca.OP_DIV: "{0} / {1}",
    ca.OP_POW: "pow({0}, {1})", ca.OP_CONSTPOW: "pow({0}, {1})", ca.OP_ATAN2: "atan2({0}, {1})",
    ca.OP_FMIN: "({0} < {1} ? {0} : {1})", ca.OP_FMAX: "({0} > {1} ? {0} : {1})",
    ca.OP_FMOD: "fmod({0}, {1})", ca.OP_COPYSIGN: "copysign({0}, {1})", ca.OP_HYPOT: "hypot({0}, {1})",
}
_UNARY = {
    ca.OP_ASSIGN: "{0}", ca.OP_NEG: "-{0}", ca.OP_SQ: "{0} * {0}", ca.OP_TWICE: "{0} + {0}",
    ca.OP_INV: "1.0 / {0}", ca.OP_SQRT: "sqrt({0})", ca.OP_EXP: "exp({0})", ca.OP_LOG: "log({0})",
    ca.OP_SIN: "sin({0})", ca.OP_COS: "cos({0})", ca.OP_TAN: "tan({0})", ca.OP_ASIN: "asin({0})",
    ca.OP_ACOS: "acos({0})", ca.OP_ATAN: "atan({0})", ca.OP_SINH: "sinh({0})", ca.OP_COSH: "cosh({0})",
    ca.OP_TANH: "tanh({0})", ca.OP_FABS: "fabs({0})", ca.OP_FLOOR: "floor({0})", ca.OP_CEIL: "ceil({0})",
    ca.OP_SIGN: "(double)(({0} > 0) - ({0} < 0))", ca.OP_ERF: "erf({0})", ca.OP_LOG1P: "log1p({0})",
    ca.OP_EXPM1: "expm1({0})",
}
_COMPARE = {ca.OP_LT: "{0} < {1}", ca.OP_LE: "{0} <= {1}", ca.OP_EQ: "{0} == {1}", ca.OP_NE: "{0} != {1}"}
_LOGIC = {ca.OP_AND: "{0} && {1}", ca.OP_OR: "{0} || {1}"}


@dataclass
class _Value:
    """One value of the algorithm: a C expression (a literal, or the name of a local)."""

    expr: str
    is_bool: bool = False
    invariant: bool = False
    deps: tuple[int, ...] = ()   # the values its code reads
    op: int = -1
    code: str = ""               # the right-hand side that defines the local (empty: a literal)
    position: float = 0.0        # where it is defined in the printed body


def literal(v: float) -> str:
    """A double literal that reads back to exactly ``v``."""
    if math.isnan(v):
        return "NAN"
    if math.isinf(v):
        return "INFINITY" if v > 0 else "-INFINITY"
    text = repr(float(v))
    return text if any(c in text for c in ".en") else text + ".0"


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

    # --- reading the algorithm -------------------------------------------------------------

    def _read(self) -> None:
        f = self.f
        slot: dict[int, int] = {}
        for k in range(f.n_instructions()):
            op, ins, outs = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
            if op == ca.OP_OUTPUT:
                self.outputs.append((outs[0], outs[1], slot[ins[0]]))
                continue
            if op == ca.OP_CONST:
                v = _Value(literal(f.instruction_constant(k)), invariant=True, op=op)
            elif op == ca.OP_INPUT:
                v = _Value("", invariant=ins[0] in self._invariant_inputs, op=op,
                           code=f"{self._arg(ins[0])}[{ins[1]}]")
            else:
                args = tuple(slot[i] for i in ins)
                v = self._operation(op, args)
            index = len(self.values)
            if v.code:
                v.expr = f"a{index}"
            v.position = index
            self.values.append(v)
            slot[outs[0]] = index
        self._reciprocals()

    def _reciprocals(self) -> None:
        """x / b becomes x * (1 / b) for every b but a literal, 1 / b computed once (with the
        invariants when b is one): one division per divisor (CasADi writes x * (1 / b) as x / b).
        Differs from x / b by at most an ulp, and the same way in every function that divides by b,
        so that a step and its sensitivity step agree bit for bit."""
        uses: dict[int, int] = {}
        for v in self.values:
            if v.op == ca.OP_DIV and self.values[v.deps[1]].code:
                uses[v.deps[1]] = uses.get(v.deps[1], 0) + 1
        recip: dict[int, int] = {}
        for k, v in enumerate(list(self.values)):
            if v.op != ca.OP_DIV or v.deps[1] not in uses:
                continue
            b = v.deps[1]
            if b not in recip:
                recip[b] = len(self.values)
                self.values.append(_Value(f"r{b}", False, self.values[b].invariant, (b,), ca.OP_INV,
                                          f"1.0 / {self.values[b].expr}", k - 0.5))
            r = self.values[recip[b]]
            r.position = min(r.position, k - 0.5)
            a = v.deps[0]
            v.op, v.deps, v.code = ca.OP_MUL, (a, recip[b]), f"{self.values[a].expr} * {r.expr}"

    def _arg(self, i: int) -> str:
        return self.f.name_in(i)

    def _operation(self, op: int, args: tuple[int, ...]) -> _Value:
        vals = [self.values[a] for a in args]
        e = [v.expr for v in vals]
        invariant = all(v.invariant for v in vals)
        deps = args
        if op == ca.OP_ADD and self._is_select(args):
            (c, a), (_, b) = self.values[args[0]].deps, self.values[args[1]].deps
            code, is_bool, deps = f"{self._cond(c)} ? {self.values[a].expr} : {self.values[b].expr}", False, (c, a, b)
        elif op == ca.OP_IF_ELSE_ZERO:
            code, is_bool = f"{self._cond(args[0])} ? {e[1]} : 0.0", False
        elif op == ca.OP_NOT:
            code, is_bool = f"!{self._cond(args[0])}", True
        elif op in _COMPARE:
            code, is_bool = _COMPARE[op].format(*e), True
        elif op in _LOGIC:
            code, is_bool = _LOGIC[op].format(*(self._cond(a) for a in args)), True
        elif op in _BINARY:
            code, is_bool = _BINARY[op].format(*e), False
        elif op in _UNARY:
            code, is_bool = _UNARY[op].format(*e), False
        else:
            raise NotImplementedError(f"{self.f.name()}: no C for CasADi operation {op}")
        return _Value("", is_bool, invariant, deps, op, code)

    def _cond(self, index: int) -> str:
        v = self.values[index]
        return v.expr if v.is_bool else f"({v.expr} != 0.0)"

    def _is_select(self, args: tuple[int, ...]) -> bool:
        """ADD(if_else_zero(c, a), if_else_zero(!c, b)): CasADi's if_else(c, a, b)."""
        x, y = (self.values[a] for a in args)
        if x.op != ca.OP_IF_ELSE_ZERO or y.op != ca.OP_IF_ELSE_ZERO:
            return False
        neg = self.values[y.deps[0]]
        return neg.op == ca.OP_NOT and neg.deps[0] == x.deps[0]

    # --- printing --------------------------------------------------------------------------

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
        used = {k for k in self._needed({v for _, _, v in self.outputs})}
        out = set()
        for k in used:
            v = self.values[k]
            if v.invariant:
                continue
            out.update(a for a in v.deps if self.values[a].invariant and self.values[a].code)
        out.update(v for _, _, v in self.outputs if self.values[v].invariant and self.values[v].code)
        return sorted(out)

    def _body(self, keep: set[int], loads: dict[int, str] | None = None) -> list[str]:
        lines = []
        for k in sorted(keep, key=lambda i: self.values[i].position):
            v = self.values[k]
            if not v.code:
                continue
            if loads and k in loads:
                lines.append(f"  const {REAL} {v.expr} = {loads[k]};")
                continue
            ctype = "int" if v.is_bool else REAL
            lines.append(f"  const {ctype} {v.expr} = {v.code};")
        return lines

    def _signature(self, name: str, inputs: list[int], extra_in: list[str], outputs: bool,
                   extra_out: list[str], restrict: str = "restrict ") -> str:
        """``name(const double *in..., double *out...)`` (restrict pointers in definitions only:
        a top-level qualifier, so the header's prototypes without it match, in C++ too)."""
        f, r = self.f, restrict
        args = [f"const {REAL} *{r}{self._arg(i)}" for i in inputs] + [f"const {REAL} *{r}{a}" for a in extra_in]
        if outputs:
            args += [f"{REAL} *{r}{f.name_out(i)}" for i in range(f.n_out())]
        args += [f"{REAL} *{r}{a}" for a in extra_out]
        return f"{name}({', '.join(args)})"

    def _store(self) -> list[str]:
        return [f"  {self.f.name_out(o)}[{nz}] = {self.values[v].expr};" for o, nz, v in self.outputs]

    def c(self, prefix: str = "") -> str:
        """The C definitions (plain; with invariants also ``_prepare`` and ``_fast``)."""
        f, name = self.f, prefix + self.f.name()
        roots = {v for _, _, v in self.outputs}
        everything = self._needed(roots)
        parts = [f"/* {self.describe()} */"]
        plain = [i for i in range(f.n_in())]
        if not self._invariant_inputs:
            parts.append(f"void {self._signature(name, plain, [], True, [])} {{")
            parts += self._body(everything) + self._store() + ["}"]
            return "\n".join(parts) + "\n"
        d = self.derived()
        inv_in = sorted(self._invariant_inputs)
        var_in = [i for i in plain if i not in self._invariant_inputs]
        invariant_values = {k for k in everything if self.values[k].invariant}
        prep = self._needed(set(d), invariant_values) & invariant_values
        parts.append(f"void {self._signature(name + '_prepare', inv_in, [], False, ['d'])} {{")
        parts += self._body(prep) + [f"  d[{j}] = {self.values[k].expr};" for j, k in enumerate(d)] + ["}"]
        fast = {k for k in everything if not self.values[k].invariant} | set(d)
        loads = {k: f"d[{j}]" for j, k in enumerate(d)}
        parts.append(f"void {self._signature(name + '_fast', var_in, ['d'], True, [])} {{")
        parts += self._body(fast, loads) + self._store() + ["}"]
        call_prep = ", ".join([self._arg(i) for i in inv_in] + ["d"])
        call_fast = ", ".join([self._arg(i) for i in var_in] + ["d"] + [f.name_out(i) for i in range(f.n_out())])
        parts.append(f"void {self._signature(name, plain, [], True, [])} {{")
        parts += [f"  {REAL} d[{max(len(d), 1)}];", f"  {name}_prepare({call_prep});",
                  f"  {name}_fast({call_fast});", "}"]
        return "\n".join(parts) + "\n"

    def batch(self, prefix: str = "") -> str:
        """``NAME_batch(n, in, stride, out)``: NAME on n samples; input i of sample k at
        ``in[i] + k stride[i]`` (stride 0: shared), output o at ``out[o] + k nnz(o)``."""
        f, name = self.f, prefix + self.f.name()
        ins = ", ".join(f"in[{i}] + k * stride[{i}]" for i in range(f.n_in()))
        outs = ", ".join(f"out[{o}] + k * {f.nnz_out(o)}" for o in range(f.n_out()))
        return (f"void {name}_batch(long n, const {REAL} *const *in, const long *stride, {REAL} *const *out) {{\n"
                f"  for (long k = 0; k < n; ++k) {name}({ins}, {outs});\n}}\n")

    def describe(self) -> str:
        f = self.f
        ins = ", ".join(f"{f.name_in(i)}[{f.nnz_in(i)}]" for i in range(f.n_in()))
        outs = ", ".join(f"{f.name_out(i)}[{f.nnz_out(i)}]" for i in range(f.n_out()))
        return f"{f.name()}: {ins} -> {outs}"

    def declarations(self, prefix: str = "") -> str:
        """Prototypes for the header."""
        f, name = self.f, prefix + self.f.name()
        plain = list(range(f.n_in()))
        sizes = [f"#define {name.upper()}_NNZ_{f.name_in(i).upper()} {f.nnz_in(i)}" for i in plain]
        sizes += [f"#define {name.upper()}_NNZ_{f.name_out(i).upper()} {f.nnz_out(i)}" for i in range(f.n_out())]
        lines = [f"/* {self.describe()} */", *sizes, f"void {self._signature(name, plain, [], True, [], '')};",
                 f"void {name}_batch(long n, const {REAL} *const *in, const long *stride, {REAL} *const *out);"]
        if self._invariant_inputs:
            inv_in = sorted(self._invariant_inputs)
            var_in = [i for i in plain if i not in self._invariant_inputs]
            lines.insert(1, f"#define {name.upper()}_ND {max(len(self.derived()), 1)}")
            lines.append(f"void {self._signature(name + '_prepare', inv_in, [], False, ['d'], '')};")
            lines.append(f"void {self._signature(name + '_fast', var_in, ['d'], True, [], '')};")
        return "\n".join(lines) + "\n"


def module(printers: list[Printer], name: str, prefix: str = "") -> tuple[str, str]:
    """The C source and header of a set of printed functions."""
    guard = name.upper() + "_H"
    head = [f"/* {name}.h: generated by derive (make derive); do not edit. */", f"#ifndef {guard}",
            f"#define {guard}", "#ifdef __cplusplus", 'extern "C" {', "#endif"]
    nd = max([len(p.derived()) for p in printers] + [1])
    head.append(f"#define {name.upper()}_ND_MAX {nd}  /* the longest derived vector d */\n")
    head += [p.declarations(prefix) for p in printers]
    head += ["#ifdef __cplusplus", "}", "#endif", f"#endif /* {guard} */", ""]
    body = [f"/* {name}.c: generated by derive (make derive); do not edit. */", "#include <math.h>",
            f'#include "{name}.h"', ""]
    for p in printers:
        body += [p.c(prefix), p.batch(prefix)]
    return "\n".join(body), "\n".join(head)
