"""A small recursive-descent parser for DEAP prefix syntax, with type checking.

``add(x_velocity, mul(-0.5, ctrl_0))`` becomes a list of DEAP nodes in prefix
order. Nothing read is ever evaluated as code: tokens are matched against the
primitive set's names, the feature names, ``True``/``False`` and a strict
float-literal pattern.
"""

from __future__ import annotations

import math
import re

from deap import gp

from revolverl.gp.primitives import type_name

#: Deepest nesting accepted by the parser (DEAP trees are capped at 17 by default).
MAX_DEPTH = 200

_TOKEN = re.compile(
    r"\s*(?:(?P<num>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)|(?P<name>[A-Za-z_]\w*)|(?P<punct>[(),]))"
)


def make_constant(value: float) -> gp.Terminal:
    """A float constant node (prints back exactly, since ``repr`` of a float round-trips)."""
    return gp.Terminal(float(value), False, float)


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    tokens, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            bad = text[pos:].strip().split()[0][:40]
            raise ValueError(
                f"cannot parse {bad!r} at position {pos} of {text!r}: expected a primitive, "
                "a feature name, True/False, a number, '(', ')' or ','"
            )
        kind = m.lastgroup
        tokens.append((kind, m.group(kind), m.start(kind)))
        pos = m.end()
    return tokens


class _Parser:
    def __init__(self, text: str, pset: gp.PrimitiveSetTyped):
        self.text = text
        self.pset = pset
        self.tokens = _tokenize(text)
        self.i = 0
        self.primitives = {p.name: p for prims in pset.primitives.values() for p in prims}
        self.arg_types = {}
        for typ, terms in pset.terminals.items():
            for term in terms:
                if isinstance(term, gp.Terminal) and isinstance(term.value, str):
                    self.arg_types[term.value] = (typ, term)
        self.bools = {
            t.name: t
            for t in pset.terminals.get(bool, [])
            if isinstance(t, gp.Terminal) and t.name in ("True", "False")
        }

    def accepted(self, want: type) -> str:
        prims = sorted(n for n, p in self.primitives.items() if p.ret is want)
        feats = sorted(n for n, (t, _) in self.arg_types.items() if t is want)
        extra = "True, False" if want is bool else "a number"
        return f"primitives {prims}, features {feats}, {extra}"

    def needed(self, want: type) -> str:
        return f"a {type_name(want)} is needed; accepted: {self.accepted(want)}"

    def error(self, token: str, pos: int, why: str) -> ValueError:
        return ValueError(f"{why}: token {token!r} at position {pos} of {self.text!r}")

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else ("end", "", len(self.text))

    def expect(self, punct: str):
        kind, tok, pos = self.peek()
        if kind != "punct" or tok != punct:
            shown = tok if kind != "end" else "end of input"
            raise self.error(shown, pos, f"expected {punct!r}")
        self.i += 1

    def parse(self, want: type) -> list:
        nodes: list = []
        self._expr(want, nodes, 0)
        kind, tok, pos = self.peek()
        if kind != "end":
            raise self.error(tok, pos, "unexpected text after the end of the expression")
        return nodes

    def _expr(self, want: type, nodes: list, depth: int) -> None:
        if depth > MAX_DEPTH:
            raise ValueError(f"expression nested deeper than {MAX_DEPTH} levels: {self.text[:80]!r}...")
        kind, tok, pos = self.peek()
        if kind == "end":
            raise self.error("end of input", pos, f"expected a {type_name(want)} expression")
        self.i += 1
        if kind == "num":
            value = float(tok)
            if not math.isfinite(value):
                raise self.error(tok, pos, "constants must be finite")
            if want is not float:
                raise self.error(
                    tok, pos, f"a number is a float but a bool is needed here; accepted: {self.accepted(want)}"
                )
            nodes.append(make_constant(value))
            return
        if kind == "punct":
            raise self.error(tok, pos, f"expected a {type_name(want)} expression; accepted: {self.accepted(want)}")
        if tok in self.primitives:
            prim = self.primitives[tok]
            if prim.ret is not want:
                raise self.error(
                    tok,
                    pos,
                    f"{tok} returns {type_name(prim.ret)} but {self.needed(want)}",
                )
            nodes.append(prim)
            self.expect("(")
            for j, arg_type in enumerate(prim.args):
                if j:
                    self.expect(",")
                self._expr(arg_type, nodes, depth + 1)
            self.expect(")")
            return
        if tok in self.arg_types:
            typ, term = self.arg_types[tok]
            if typ is not want:
                raise self.error(
                    tok,
                    pos,
                    f"feature {tok} is {type_name(typ)} but {self.needed(want)}",
                )
            nodes.append(term)
            return
        if tok in self.bools:
            if want is not bool:
                raise self.error(tok, pos, f"{tok} is a bool but a float is needed; accepted: {self.accepted(want)}")
            nodes.append(self.bools[tok])
            return
        raise self.error(tok, pos, f"unknown name; accepted: {self.accepted(want)}")


def parse(text: str, pset: gp.PrimitiveSetTyped) -> list:
    """Parse ``text`` into DEAP nodes (prefix order) whose root returns ``pset.ret``.

    Raises:
        ValueError: one message naming the bad token and what is accepted there.
    """
    if not isinstance(text, str):
        raise ValueError(f"a reward expression must be a string, got {type(text).__name__}")
    if not text.strip():
        raise ValueError("empty reward expression: expected e.g. 'add(x_velocity, -0.5)'")
    return _Parser(text, pset).parse(pset.ret)
