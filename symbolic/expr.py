"""Safe parsing of user expressions.

User expressions (costs f_i(x, t), potentials V(r)) are untrusted data.  They are
parsed with Python's :mod:`ast` against a whitelist and turned into a small tree of
frozen dataclasses (:class:`Node`).  Both the SymPy builder (:func:`to_sympy`) and
the CasADi builder (``symbolic.casadi_terms``) consume that tree, so the two
derivations share nothing but the parse.  Nothing here calls ``eval``, ``exec``,
``sympify`` or ``parse_expr``.

Whitelist: numbers, ``+ - * / **``, unary ``+``/``-``, the names the caller
declares (state names, ``t``, ``i``, ...), the constant ``pi`` and the functions
``sin cos tan exp log sqrt tanh atan sinh cosh abs`` of one argument.

Bounds keep a hostile spec from hanging or exhausting memory: source length,
node count, nesting depth, literal size and constant exponents are all capped.
"""

from __future__ import annotations

import ast
import math
import re
from dataclasses import dataclass
from fractions import Fraction
from typing import Mapping, Union

import sympy as sp

FUNCTIONS: tuple[str, ...] = (
    "sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "atan", "sinh", "cosh", "abs",
)
CONSTANTS: tuple[str, ...] = ("pi",)
RESERVED: frozenset[str] = frozenset(FUNCTIONS + CONSTANTS)

MAX_CHARS = 20000
MAX_NODES = 5000
MAX_DEPTH = 64
MAX_LITERAL = Fraction(10) ** 15
MAX_LITERAL_DIGITS = 40
MAX_CONST_EXPONENT = 32
# exact constants (numerator and denominator together) are kept below this many bits:
# without it, nested powers of a number close to 1 such as ((1.0000001**32)**32)**32
# build fractions of millions of digits before any magnitude test can reject them
MAX_CONST_BITS = 4096


class ExprError(ValueError):
    """A rejected expression.  ``token`` and ``col`` (1-based) locate the problem."""

    def __init__(self, message: str, token: str | None = None, col: int | None = None):
        self.reason = message
        self.token = token
        self.col = col
        where = ""
        if token is not None:
            where += f" {token!r}"
        if col is not None:
            where += f" at column {col}"
        super().__init__(f"{message}{where}")


# ---------------------------------------------------------------------------
# The tree
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Num:
    value: Fraction


@dataclass(frozen=True)
class Name:
    id: str


@dataclass(frozen=True)
class Neg:
    arg: "Node"


@dataclass(frozen=True)
class BinOp:
    op: str  # one of + - * / **
    left: "Node"
    right: "Node"


@dataclass(frozen=True)
class Call:
    func: str
    arg: "Node"


Node = Union[Num, Name, Neg, BinOp, Call]

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}


@dataclass(frozen=True)
class Parsed:
    """A parsed expression together with its source and the names it uses."""

    source: str
    tree: Node
    names: frozenset[str]


def _col(node: ast.AST) -> int | None:
    off = getattr(node, "col_offset", None)
    return None if off is None else off + 1


def _describe(node: ast.AST, source: str) -> str:
    seg = ast.get_source_segment(source, node)
    if seg:
        return seg if len(seg) <= 40 else seg[:37] + "..."
    return type(node).__name__


_OPERATOR_TEXT = {ast.BitXor: "^", ast.Mod: "%", ast.FloorDiv: "//", ast.MatMult: "@",
                  ast.BitAnd: "&", ast.BitOr: "|", ast.LShift: "<<", ast.RShift: ">>"}
_OPERATOR_HINT = {ast.BitXor: "use ** for powers, not", ast.FloorDiv: "operator not allowed (use / for division)"}


def _operator_error(node: ast.BinOp, source: str) -> "ExprError":
    """A disallowed binary operator, located at the operator itself: ``x^2`` gives
    "use ** for powers, not '^' at column 2"."""
    text = _OPERATOR_TEXT.get(type(node.op))
    col = _col(node)
    left, right = node.left, node.right
    if text is not None and getattr(left, "end_lineno", None) == getattr(right, "lineno", None) == 1:
        gap = source.splitlines()[0][left.end_col_offset:right.col_offset] if source else ""
        k = gap.find(text)
        if k >= 0:
            col = left.end_col_offset + k + 1
    hint = _OPERATOR_HINT.get(type(node.op))
    if hint is not None:
        return ExprError(hint, text, col)
    if text is not None:
        return ExprError("operator not allowed (only + - * / **)", text, col)
    return ExprError("operator not allowed", _describe(node, source), _col(node))


class _ConstTooBig(Exception):
    """An exact constant would exceed MAX_CONST_BITS (turned into an ExprError)."""


def _bits(v: Fraction) -> int:
    return v.numerator.bit_length() + v.denominator.bit_length()


def _const_value(node: Node) -> Fraction | None:
    """Exact value of a constant sub-tree built only from numbers and + - * /,
    integer powers (already bounded); None if it contains names or functions.
    Raises _ConstTooBig before building a value of more than MAX_CONST_BITS bits."""
    v = _const_value_unchecked(node)
    if v is not None and _bits(v) > MAX_CONST_BITS:
        raise _ConstTooBig
    return v


def _const_value_unchecked(node: Node) -> Fraction | None:
    if isinstance(node, Num):
        return node.value
    if isinstance(node, Neg):
        v = _const_value(node.arg)
        return None if v is None else -v
    if isinstance(node, BinOp):
        a, b = _const_value(node.left), _const_value(node.right)
        if a is None or b is None:
            return None
        if node.op == "+":
            return a + b
        if node.op == "-":
            return a - b
        if node.op == "*":
            return a * b
        if node.op == "/":
            return None if b == 0 else a / b
        if node.op == "**" and b.denominator == 1:
            if a == 0 and b < 0:
                return None
            if abs(int(b)) * _bits(a) > 2 * MAX_CONST_BITS:
                raise _ConstTooBig
            return a ** int(b)
        return None
    return None


def _log10(v: Fraction) -> float:
    """log10 of a positive exact value, also where float(v) would under- or overflow."""
    return math.log10(v.numerator) - math.log10(v.denominator)


def _magnitude_ok(v: Fraction) -> bool:
    """Constants must stay well inside double range (|v| < 1e300, |v| > 1e-300 or 0)."""
    if v == 0:
        return True
    num, den = abs(v.numerator), v.denominator
    return abs(num.bit_length() - den.bit_length()) < 990


_LINE = re.compile(r"[^\r\n]*(?:\r\n|\r|\n)|[^\r\n]+")


class _Builder:
    def __init__(self, source: str, allowed: frozenset[str]):
        self.source = source
        self.allowed = allowed
        self.count = 0
        self.names: set[str] = set()
        #: the source's lines as ``ast.get_source_segment`` splits them (at \r\n, \r and
        #: \n only), UTF-8 encoded (column offsets count bytes); split once per parse
        self._lines = [line.encode() for line in _LINE.findall(source)]

    def _segment(self, node: ast.AST) -> str | None:
        """``ast.get_source_segment(self.source, node)`` from the line table: the
        standard function re-splits the whole source on every call, which made a
        parse quadratic in the number of literals."""
        end = getattr(node, "end_lineno", None)
        if end is None or end != node.lineno or getattr(node, "end_col_offset", None) is None:
            return ast.get_source_segment(self.source, node)
        return self._lines[node.lineno - 1][node.col_offset:node.end_col_offset].decode()

    def build(self, node: ast.AST, depth: int) -> Node:
        try:
            return self._build(node, depth)
        except _ConstTooBig:
            raise ExprError(f"constant too large to keep exactly (more than {MAX_CONST_BITS} bits)",
                            _describe(node, self.source), _col(node)) from None

    def _build(self, node: ast.AST, depth: int) -> Node:
        self.count += 1
        if self.count > MAX_NODES:
            raise ExprError(f"expression too large (more than {MAX_NODES} nodes)", col=_col(node))
        if depth > MAX_DEPTH:
            raise ExprError(f"expression nested too deeply (more than {MAX_DEPTH} levels)", col=_col(node))
        method = getattr(self, "_" + type(node).__name__, None)
        if method is None:
            raise ExprError(f"not allowed: {type(node).__name__.lower()}",
                            _describe(node, self.source), _col(node))
        return method(node, depth)

    def _Expression(self, node: ast.Expression, depth: int) -> Node:
        return self.build(node.body, depth)

    def _Constant(self, node: ast.Constant, depth: int) -> Node:
        v = node.value
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ExprError("not a number", _describe(node, self.source), _col(node))
        text = self._segment(node) or repr(v)
        text = text.replace("_", "")
        if len(text) > MAX_LITERAL_DIGITS:
            raise ExprError("number literal too long", text[:20] + "...", _col(node))
        if isinstance(v, float) and not math.isfinite(v):
            raise ExprError("number literal is not finite", text, _col(node))
        try:
            value = Fraction(text)  # exact decimal: "0.2" -> 1/5
        except (ValueError, ZeroDivisionError):
            value = Fraction(v)
        if abs(value) > MAX_LITERAL:
            raise ExprError(f"number literal larger than {float(MAX_LITERAL):.0e}", text, _col(node))
        if not _magnitude_ok(value):
            raise ExprError("number literal below 1e-300 in magnitude (not a normal double)",
                            text, _col(node))
        return Num(value)

    def _Name(self, node: ast.Name, depth: int) -> Node:
        if node.id in CONSTANTS:
            return Name(node.id)
        if node.id not in self.allowed:
            hint = " (it is a function; call it with one argument)" if node.id in FUNCTIONS else ""
            raise ExprError(f"unknown name{hint}", node.id, _col(node))
        self.names.add(node.id)
        return Name(node.id)

    def _UnaryOp(self, node: ast.UnaryOp, depth: int) -> Node:
        arg = self.build(node.operand, depth + 1)
        if isinstance(node.op, ast.UAdd):
            return arg
        if isinstance(node.op, ast.USub):
            return Neg(arg)
        raise ExprError("operator not allowed", _describe(node, self.source), _col(node))

    def _BinOp(self, node: ast.BinOp, depth: int) -> Node:
        op = _BINOPS.get(type(node.op))
        if op is None:
            raise _operator_error(node, self.source)
        if op in ("+", "-", "*", "/"):
            return self._chain(node, depth)
        left = self.build(node.left, depth + 1)
        right = self.build(node.right, depth + 1)
        if op == "/":
            c = _const_value(right)
            if c is not None and c == 0:
                raise ExprError("division by zero", _describe(node, self.source), _col(node))
        if op == "**":
            e = _const_value(right)
            if e is not None:
                if abs(e) > MAX_CONST_EXPONENT:
                    raise ExprError(f"exponent larger than {MAX_CONST_EXPONENT} in magnitude",
                                    _describe(node.right, self.source), _col(node.right))
                b = _const_value(left)
                if b is not None:
                    if b == 0 and e < 0:
                        raise ExprError("division by zero", _describe(node, self.source), _col(node))
                    if b != 0 and abs(_log10(abs(b)) * float(e)) > 300:
                        raise ExprError("constant power too large",
                                        _describe(node, self.source), _col(node))
        result = BinOp(op, left, right)
        c = _const_value(result)
        if c is not None and not _magnitude_ok(c):
            raise ExprError("constant too large", _describe(node, self.source), _col(node))
        return result

    def _chain(self, node: ast.BinOp, depth: int) -> Node:
        """A left-associated chain such as a + b - c + ... or a * b / c * ... is
        collected iteratively and rebuilt as a balanced tree, so long sums (a dense
        quadratic in 24 variables has 300 terms) stay shallow for every consumer."""
        additive = isinstance(node.op, (ast.Add, ast.Sub))
        ops = (ast.Add, ast.Sub) if additive else (ast.Mult, ast.Div)
        items: list[tuple[bool, ast.AST]] = []  # (inverted?, operand)
        cur: ast.AST = node
        while isinstance(cur, ast.BinOp) and isinstance(cur.op, ops):
            items.append((isinstance(cur.op, (ast.Sub, ast.Div)), cur.right))
            cur = cur.left
        items.append((False, cur))
        items.reverse()
        plain, inverted = [], []
        for inv, operand in items:
            built = self.build(operand, depth + 1)
            if additive:
                plain.append(Neg(built) if inv else built)
            else:
                (inverted if inv else plain).append(built)
        if additive:
            result = _balanced("+", plain)
        else:
            result = _balanced("*", plain)
            if inverted:
                den = _balanced("*", inverted)
                c = _const_value(den)
                if c is not None and c == 0:
                    raise ExprError("division by zero", _describe(node, self.source), _col(node))
                result = BinOp("/", result, den)
        c = _const_value(result)
        if c is not None and not _magnitude_ok(c):
            raise ExprError("constant too large", _describe(node, self.source), _col(node))
        return result

    def _Call(self, node: ast.Call, depth: int) -> Node:
        if not isinstance(node.func, ast.Name):
            raise ExprError("only plain function calls are allowed",
                            _describe(node.func, self.source), _col(node))
        fname = node.func.id
        if fname not in FUNCTIONS:
            raise ExprError("unknown function", fname, _col(node))
        if node.keywords or len(node.args) != 1:
            raise ExprError(f"{fname} takes exactly one argument", fname, _col(node))
        return Call(fname, self.build(node.args[0], depth + 1))


def _balanced(op: str, items: list) -> Node:
    while len(items) > 1:
        nxt = [BinOp(op, items[k], items[k + 1]) for k in range(0, len(items) - 1, 2)]
        if len(items) % 2:
            nxt.append(items[-1])
        items = nxt
    return items[0]


def parse(source: str, allowed_names: frozenset[str] | set[str] | tuple[str, ...]) -> Parsed:
    """Parse ``source`` into a :class:`Parsed` tree, allowing only ``allowed_names``
    besides the whitelisted functions and constants.  Raises :class:`ExprError`."""
    if not isinstance(source, str):
        raise ExprError(f"expected a string expression, got {type(source).__name__}")
    if len(source) > MAX_CHARS:
        raise ExprError(f"expression longer than {MAX_CHARS} characters")
    if not source.strip():
        raise ExprError("empty expression")
    for k, ch in enumerate(source):
        if not (ch.isascii() and (ch.isprintable() or ch in " \t")):
            raise ExprError("character not allowed (only printable ASCII)", ch, k + 1)
    depth = 0
    for k, ch in enumerate(source):
        depth += ch in "([{"
        depth -= ch in ")]}"
        if depth > MAX_DEPTH:
            raise ExprError(f"brackets nested more than {MAX_DEPTH} deep", ch, k + 1)
    try:
        tree = ast.parse(source.strip(), mode="eval")
    except SyntaxError as exc:
        col = exc.offset if exc.offset else None
        raise ExprError(f"syntax error ({exc.msg})", col=col) from None
    except (RecursionError, MemoryError, ValueError):
        raise ExprError("expression too complex to parse") from None
    b = _Builder(source.strip(), frozenset(allowed_names))
    try:
        node = b.build(tree, 0)
    except RecursionError:
        raise ExprError("expression nested too deeply") from None
    return Parsed(source=source, tree=node, names=frozenset(b.names))


# ---------------------------------------------------------------------------
# SymPy builder
# ---------------------------------------------------------------------------

_SYMPY_FUNCS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "exp": sp.exp, "log": sp.log,
    "sqrt": sp.sqrt, "tanh": sp.tanh, "atan": sp.atan, "sinh": sp.sinh,
    "cosh": sp.cosh, "abs": sp.Abs,
}


def exact_rational(x) -> sp.Expr:
    """A spec number (a float) as the exact rational SymPy's ``nsimplify(x,
    rational=True)`` gives (its shortest decimal, or a simple fraction it is within 15
    digits of: 1/3 for 0.3333333333333333), through :func:`symbolic.guard.nsimplify`
    and exempt from the command's budget (it is part of the derivation, not of a
    check).  Should it still not finish (its own deadline): the decimal of ``repr(x)``,
    exact too.  A SymPy expression (e.g. the symbol tau) gets its floats made rational
    the same way, or is returned as it is."""
    from symbolic import guard
    if isinstance(x, sp.Basic) and not x.is_Float:
        fallback = x
    else:
        x = float(x)
        fallback = sp.Rational(repr(x))
    with guard.exempt():
        return guard.nsimplify(x, rational=True, fallback=fallback)


def to_sympy(node: Node, env: Mapping[str, sp.Expr]) -> sp.Expr:
    """Build the SymPy expression of ``node``; ``env`` maps every name to a SymPy
    object (symbols, or numbers such as the agent index ``i``)."""
    if isinstance(node, Num):
        return sp.Rational(node.value.numerator, node.value.denominator)
    if isinstance(node, Name):
        if node.id == "pi":
            return sp.pi
        return env[node.id]
    if isinstance(node, Neg):
        return -to_sympy(node.arg, env)
    if isinstance(node, Call):
        return _SYMPY_FUNCS[node.func](to_sympy(node.arg, env))
    a, b = to_sympy(node.left, env), to_sympy(node.right, env)
    if node.op == "+":
        return a + b
    if node.op == "-":
        return a - b
    if node.op == "*":
        return a * b
    if node.op == "/":
        return a / b
    return a ** b


def walk(node: Node):
    """Yield every node of the tree (pre-order, iterative)."""
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        if isinstance(n, (Neg, Call)):
            stack.append(n.arg)
        elif isinstance(n, BinOp):
            stack.extend((n.right, n.left))


# ---------------------------------------------------------------------------
# Derivative size estimate (a static bound on the work of differentiating)
# ---------------------------------------------------------------------------

_SIZE_CAP = 10 ** 30   # counts are clipped here; anything near it is rejected anyway


def derivative_size(node: Node, variables: frozenset[str] | set[str]) -> tuple[int, int, int, int]:
    """Estimated total size (tree nodes) of the 0th to 3rd derivatives of ``node``,
    all ``variables`` merged into one direction and every derivative expanded into a
    sum of products (Leibniz and Faà di Bruno rules, no cancellation).

    With all variables merged, the estimate for order k sums the sizes of all mixed
    partials of order k, so a Hessian of m² dense entries counts m² times, while a
    separable sum counts each of its terms once.  It over-estimates (no like terms are
    collected) and is computed in one pass over the tree, without SymPy: it bounds the
    work of :func:`symbolic.derive.derive` before that work starts."""
    variables = frozenset(variables)
    memo: dict[int, tuple[tuple[int, ...], tuple[int, ...]]] = {}
    stack: list[tuple[Node, bool]] = [(node, False)]
    while stack:
        n, expanded = stack.pop()
        if id(n) in memo:
            continue
        kids = ([n.arg] if isinstance(n, (Neg, Call)) else
                [n.left, n.right] if isinstance(n, BinOp) else [])
        if not expanded and any(id(k) not in memo for k in kids):
            stack.append((n, True))
            stack.extend((k, False) for k in kids)
            continue
        if isinstance(n, Num):
            r = ((1, 0, 0, 0), (1, 0, 0, 0))
        elif isinstance(n, Name):
            r = ((1, 1, 0, 0), (1, 1, 0, 0)) if n.id in variables else ((1, 0, 0, 0), (1, 0, 0, 0))
        elif isinstance(n, Neg):
            r = memo[id(n.arg)]
        elif isinstance(n, Call):
            r = _size_call(memo[id(n.arg)], None)
        else:
            a, b = memo[id(n.left)], memo[id(n.right)]
            if n.op in ("+", "-"):
                r = (tuple(min(x + y, _SIZE_CAP) for x, y in zip(a[0], b[0])),
                     tuple(min(x + y, _SIZE_CAP) for x, y in zip(a[1], b[1])))
            elif n.op == "*":
                r = _size_mul(a, b)
            elif n.op == "/":
                r = _size_mul(a, _size_call(b, Fraction(-1)))
            else:
                try:
                    c = _const_value(n.right)
                except _ConstTooBig:  # pragma: no cover - rejected by the parser
                    c = None
                r = (_size_call(a, c) if c is not None
                     else _size_call(_size_mul(b, _size_call(a, None)), None))  # exp(b log a)
        memo[id(n)] = r
    return memo[id(node)][1]  # type: ignore[return-value]


def _size_mul(a, b):
    (na, za), (nb, zb) = a, b
    N, Z = [1], [za[0] + zb[0] + 1]
    for k in range(1, 4):
        N.append(min(sum(math.comb(k, j) * na[j] * nb[k - j] for j in range(k + 1)), _SIZE_CAP))
        Z.append(min(sum(math.comb(k, j) * (za[j] * nb[k - j] + na[j] * zb[k - j])
                         for j in range(k + 1)), _SIZE_CAP))
    return tuple(N), tuple(Z)


def _size_call(u, c: Fraction | None):
    """f(u) for a function f whose derivatives have the size of u plus a constant;
    f(u) = u**c with a non-negative integer c has f^(j) = 0 for j > c."""
    (_, n1, n2, n3), (z0, z1, z2, z3) = u
    F = z0 + 2
    if not (n1 or n2 or n3):
        return (1, 0, 0, 0), (F, 0, 0, 0)

    def ok(j):
        return not (c is not None and c >= 0 and c.denominator == 1 and j > c)

    N1 = n1 if ok(1) else 0
    Z1 = n1 * F + z1 if ok(1) else 0
    N2 = (n1 * n1 if ok(2) else 0) + (n2 if ok(1) else 0)
    Z2 = (n1 * n1 * F + 2 * n1 * z1 if ok(2) else 0) + (n2 * F + z2 if ok(1) else 0)
    N3 = (n1 ** 3 if ok(3) else 0) + (3 * n1 * n2 if ok(2) else 0) + (n3 if ok(1) else 0)
    Z3 = ((n1 ** 3 * F + 3 * n1 * n1 * z1 if ok(3) else 0)
          + (3 * (n1 * n2 * F + z1 * n2 + n1 * z2) if ok(2) else 0)
          + (n3 * F + z3 if ok(1) else 0))
    cap = lambda v: min(v, _SIZE_CAP)  # noqa: E731
    return (1, cap(N1), cap(N2), cap(N3)), (F, cap(Z1), cap(Z2), cap(Z3))
