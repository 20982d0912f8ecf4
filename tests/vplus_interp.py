"""A small interpreter of exactly the V+ subset scara-traj's programs use (test code).

No controller is at hand, so the tests run the generated programs here: it parses
``.PROGRAM name(args)`` … ``.END`` blocks, evaluates locations (``SET loc = SHIFT(origin BY
dx, dy, dz)`` adds world-frame offsets), runs the control flow (``IF``/``ELSE``/``END``,
``WHILE``/``DO``, ``FOR``/``TO``, ``CALL``), feeds ``PROMPT`` from a script of answers, and
records every motion (``MOVE``, ``APPRO``, ``DEPART``: the target position in mm, the
effective SPEED and ACCEL of that motion) and every ``SIGNAL`` (and whether the arm was still
moving, i.e. no ``BREAK`` since the last motion). Anything outside the subset is an error.

Semantics taken from Adept's V+ reference: ``APPRO loc, d`` goes to loc shifted by d along
−tool z, which points down on a SCARA, so d up; ``DEPART d`` likewise from where the tool
is; ``SPEED f`` sets the next motion's speed, ``SPEED f ALWAYS`` every motion's; ``ACCEL (p)
a, d`` stays until changed; V+ variables are global unless they are a program's parameters.
Orientation is not modelled (every location keeps origin's).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass, field

Pose = tuple[float, float, float]


class VplusError(Exception):
    """The program left the subset, or failed at run time."""


@dataclass(frozen=True)
class MotionRecord:
    """One motion: instruction, target [mm], effective speed [%] and acceleration [%]."""

    kind: str
    target: Pose
    speed: float
    accel: tuple[int, float, float]
    location: str


@dataclass(frozen=True)
class SignalRecord:
    """One SIGNAL: the signed output, and whether a motion was still unfinished."""

    output: int
    moving: bool


@dataclass(frozen=True)
class WaitRecord:
    seconds: float


_TOKEN = re.compile(
    r'\s*(?:(?P<num>\d+\.\d*|\.\d+|\d+)|(?P<str>"[^"]*")|(?P<name>\$?[A-Za-z][A-Za-z0-9._]*)'
    r"|(?P<op>==|<>|<=|>=|[-+*/()\[\],<>=]))"
)
_KEYWORDS = {"AND", "OR", "NOT"}


def _tokens(text: str) -> list[tuple[str, str]]:
    out, pos = [], 0
    text = text.rstrip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise VplusError(f"cannot read {text[pos:]!r}")
        pos = m.end()
        kind = m.lastgroup
        value = m.group(kind)
        if kind == "name" and value.upper() in _KEYWORDS:
            kind, value = "op", value.upper()
        out.append((kind, value))
    return out


@dataclass
class _Stmt:
    line: str
    number: int
    body: list = field(default_factory=list)
    orelse: list = field(default_factory=list)


def _strip(line: str) -> str:
    """The line without its comment (``;`` outside a string)."""
    quote = False
    for i, ch in enumerate(line):
        if ch == '"':
            quote = not quote
        elif ch == ";" and not quote:
            return line[:i].strip()
    return line.strip()


def _blocks(lines: list[tuple[int, str]]) -> list[_Stmt]:
    root: list[_Stmt] = []
    stack: list[tuple[_Stmt, str]] = []  # (statement, "body"/"orelse")

    def target() -> list:
        if not stack:
            return root
        st, part = stack[-1]
        return st.body if part == "body" else st.orelse

    for number, line in lines:
        word = line.split()[0].upper()
        if word == "END":
            if not stack:
                raise VplusError(f"line {number}: END without a block")
            stack.pop()
            continue
        if word == "ELSE":
            top = stack[-1] if stack else None
            if top is None or not top[0].line.upper().startswith("IF ") or top[1] != "body":
                raise VplusError(f"line {number}: ELSE outside IF")
            stack[-1] = (stack[-1][0], "orelse")
            continue
        st = _Stmt(line, number)
        target().append(st)
        up = line.upper()
        if (
            (word == "IF" and up.endswith(" THEN"))
            or (word == "WHILE" and up.endswith(" DO"))
            or word == "FOR"
        ):
            stack.append((st, "body"))
    if stack:
        raise VplusError(f"block opened at line {stack[-1][0].number} has no END")
    return root


@dataclass
class _Program:
    name: str
    params: tuple[str, ...]
    body: list[_Stmt]


def parse(text: str) -> dict[str, _Program]:
    """The programs of a file by (lower-case) name."""
    programs: dict[str, _Program] = {}
    current: tuple[str, tuple[str, ...]] | None = None
    lines: list[tuple[int, str]] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = _strip(raw)
        if not line:
            continue
        if line.upper().startswith(".PROGRAM "):
            if current:
                raise VplusError(f"line {number}: .PROGRAM inside {current[0]}")
            m = re.fullmatch(r"\.PROGRAM\s+([A-Za-z][A-Za-z0-9._]*)\((.*)\)", line, re.I)
            if not m:
                raise VplusError(f"line {number}: bad .PROGRAM line {line!r}")
            params = tuple(p.strip().lower() for p in m.group(2).split(",") if p.strip())
            current, lines = (m.group(1).lower(), params), []
        elif line.upper() == ".END":
            if not current:
                raise VplusError(f"line {number}: .END outside a program")
            if current[0] in programs:
                raise VplusError(f"program {current[0]} defined twice")
            programs[current[0]] = _Program(current[0], current[1], _blocks(lines))
            current = None
        else:
            if not current:
                raise VplusError(f"line {number}: statement outside a program: {line!r}")
            lines.append((number, line))
    if current:
        raise VplusError(f"program {current[0]} has no .END")
    return programs


class _Expr:
    """Recursive-descent expression evaluator over a token list."""

    def __init__(self, interp: Interpreter, tokens: list[tuple[str, str]]) -> None:
        self.i = interp
        self.t = tokens
        self.p = 0

    def peek(self) -> tuple[str, str] | None:
        return self.t[self.p] if self.p < len(self.t) else None

    def take(self, value: str | None = None) -> tuple[str, str]:
        tok = self.peek()
        if tok is None or (value is not None and tok[1] != value):
            raise VplusError(f"expected {value or 'more'} in {self.t}")
        self.p += 1
        return tok

    def done(self) -> bool:
        return self.p == len(self.t)

    def expr(self):
        left = self.conj()
        while self.peek() == ("op", "OR"):
            self.take()
            right = self.conj()
            left = float(bool(left) or bool(right))
        return left

    def conj(self):
        left = self.neg()
        while self.peek() == ("op", "AND"):
            self.take()
            right = self.neg()
            left = float(bool(left) and bool(right))
        return left

    def neg(self):
        if self.peek() == ("op", "NOT"):
            self.take()
            return float(not self.neg())
        return self.comp()

    def comp(self):
        left = self.add()
        tok = self.peek()
        if tok and tok[1] in ("==", "<>", "<", ">", "<=", ">="):
            self.take()
            right = self.add()
            return float(
                {
                    "==": left == right,
                    "<>": left != right,
                    "<": left < right,
                    ">": left > right,
                    "<=": left <= right,
                    ">=": left >= right,
                }[tok[1]]
            )
        return left

    def add(self):
        left = self.mul()
        while self.peek() in (("op", "+"), ("op", "-")):
            op = self.take()[1]
            right = self.mul()
            left = left + right if op == "+" else left - right
        return left

    def mul(self):
        left = self.unary()
        while self.peek() in (("op", "*"), ("op", "/")):
            op = self.take()[1]
            right = self.unary()
            left = left * right if op == "*" else left / right
        return left

    def unary(self):
        if self.peek() == ("op", "-"):
            self.take()
            return -self.unary()
        return self.primary()

    def args(self) -> list:
        out = [self.expr()]
        while self.peek() == ("op", ","):
            self.take()
            out.append(self.expr())
        return out

    def primary(self):
        kind, value = self.take()
        if kind == "num":
            return float(value)
        if kind == "str":
            return value[1:-1]
        if kind == "op" and value == "(":
            v = self.expr()
            self.take(")")
            return v
        if kind != "name":
            raise VplusError(f"unexpected {value!r}")
        name = value.lower()
        if self.peek() == ("op", "(") and name in _FUNCTIONS:
            self.take("(")
            args = self.args()
            self.take(")")
            return _FUNCTIONS[name](*args)
        if self.peek() == ("op", "["):
            self.take("[")
            idx = tuple(int(_integer(a)) for a in self.args())
            self.take("]")
            return self.i.read((name, idx))
        return self.i.read(name)

    def target(self) -> tuple:
        """An assignable name or array element."""
        kind, value = self.take()
        if kind != "name":
            raise VplusError(f"cannot assign to {value!r}")
        name = value.lower()
        if self.peek() == ("op", "["):
            self.take("[")
            idx = tuple(int(_integer(a)) for a in self.args())
            self.take("]")
            return (name, idx)
        return name


def _integer(x: float) -> float:
    if not isinstance(x, float) or x != int(x):
        raise VplusError(f"array index must be an integer, got {x!r}")
    return x


def _val(s: str) -> float:
    m = re.match(r"\s*[-+]?(\d+\.?\d*|\.\d+)", s)
    return float(m.group(0)) if m else 0.0


def _asc(s: str, index: float) -> float:
    k = int(index)
    if not 1 <= k <= len(s):
        raise VplusError(f"ASC index {k} outside a string of {len(s)}")
    return float(ord(s[k - 1]))


_FUNCTIONS = {
    "val": _val,
    "int": lambda x: float(int(x)),
    "asc": _asc,
    "len": lambda s: float(len(s)),
}


class Interpreter:
    """Runs programs of one file; records motions, signals and waits in :attr:`trace`.

    Args:
        text: The program file.
        origin: The taught location ``origin`` [mm] (world frame).
        answers: What the terminal answers to each PROMPT, in order.
        max_steps: Statements run before giving up (a runaway loop).
    """

    def __init__(
        self, text: str, origin: Pose, answers: Iterable[str] = (), max_steps: int = 10**7
    ) -> None:
        self.programs = parse(text)
        self.vars: dict = {}
        self.locations: dict = {"origin": tuple(float(v) for v in origin)}
        self.frames: list[dict] = []
        self.answers = list(answers)
        self.prompts: list[str] = []
        self.output: list[str] = []
        self.trace: list = []
        self.here: Pose | None = None
        self.moving = False
        self.speed_always = 100.0
        self.speed_next: float | None = None
        self.accel: tuple[int, float, float] = (0, 100.0, 100.0)
        self.scale_accel = False
        self.arm = ""
        self.steps = 0
        self.max_steps = max_steps

    # -- variables
    def read(self, key):
        if self.frames and key in self.frames[-1]:
            return self.frames[-1][key]
        if key in self.vars:
            return self.vars[key]
        raise VplusError(f"undefined value {key!r}")

    def write(self, key, value) -> None:
        if self.frames and key in self.frames[-1]:
            self.frames[-1][key] = value
        else:
            self.vars[key] = value

    def location(self, text: str) -> tuple[Pose, str]:
        ex = _Expr(self, _tokens(text))
        key = ex.target()
        if not ex.done():
            raise VplusError(f"not a location: {text!r}")
        label = key if isinstance(key, str) else f"{key[0]}[{','.join(str(i) for i in key[1])}]"
        if key not in self.locations:
            raise VplusError(f"undefined location {label}")
        return self.locations[key], label

    def eval(self, text: str):
        ex = _Expr(self, _tokens(text))
        v = ex.expr()
        if not ex.done():
            raise VplusError(f"junk after expression: {text!r}")
        return v

    # -- running
    def run(self, name: str = "ttt", args: tuple = ()) -> None:
        """Run program ``name`` with ``args`` (values)."""
        prog = self.programs.get(name.lower())
        if prog is None:
            raise VplusError(f"no program {name}")
        if len(args) != len(prog.params):
            raise VplusError(f"{name} takes {len(prog.params)} arguments, got {len(args)}")
        self.frames.append(dict(zip(prog.params, args, strict=True)))
        try:
            self._block(prog.body)
        finally:
            self.frames.pop()

    def _block(self, body: list[_Stmt]) -> None:
        for st in body:
            self._stmt(st)

    def _motion(self, kind: str, target: Pose, label: str) -> None:
        speed = self.speed_next if self.speed_next is not None else self.speed_always
        self.speed_next = None
        self.trace.append(MotionRecord(kind, target, speed, self.accel, label))
        self.here = target
        self.moving = True

    def _stmt(self, st: _Stmt) -> None:
        self.steps += 1
        if self.steps > self.max_steps:
            raise VplusError("too many steps (a runaway loop?)")
        line = st.line
        word, _, rest = line.partition(" ")
        word = word.upper()
        rest = rest.strip()
        try:
            self._dispatch(st, word, rest)
        except VplusError as err:
            raise VplusError(f"line {st.number} ({line}): {err}") from None

    def _dispatch(self, st: _Stmt, word: str, rest: str) -> None:
        if word == "IF":
            cond = self.eval(rest[: -len("THEN")])
            self._block(st.body if cond else st.orelse)
        elif word == "WHILE":
            while self.eval(rest[: -len("DO")]):
                self._block(st.body)
        elif word == "FOR":
            m = re.fullmatch(r"(.+?)\s*=\s*(.+?)\s+TO\s+(.+)", rest, re.I)
            if not m:
                raise VplusError("bad FOR")
            ex = _Expr(self, _tokens(m.group(1)))
            var = ex.target()
            v, stop = self.eval(m.group(2)), self.eval(m.group(3))
            self.write(var, v)
            while self.read(var) <= stop:
                self._block(st.body)
                self.write(var, self.read(var) + 1.0)
        elif word == "CALL":
            m = re.fullmatch(r"([A-Za-z][A-Za-z0-9._]*)\((.*)\)", rest)
            if not m:
                raise VplusError("bad CALL")
            ex = _Expr(self, _tokens(m.group(2))) if m.group(2).strip() else None
            args = tuple(ex.args()) if ex else ()
            if ex and not ex.done():
                raise VplusError("bad CALL arguments")
            self.run(m.group(1), args)
        elif word == "SET":
            lhs, _, rhs = rest.partition("=")
            key = _Expr(self, _tokens(lhs)).target()
            m = re.fullmatch(r"SHIFT\((.+?)\s+BY\s+(.+)\)", rhs.strip(), re.I)
            if m:
                base, _ = self.location(m.group(1))
                ex = _Expr(self, _tokens(m.group(2)))
                d = ex.args()
                if len(d) != 3 or not ex.done():
                    raise VplusError("SHIFT needs three offsets")
                self.locations[key] = tuple(b + o for b, o in zip(base, d, strict=True))
            else:
                self.locations[key], _ = self.location(rhs)
        elif word == "MOVE":
            pose, label = self.location(rest)
            self._motion("MOVE", pose, label)
        elif word == "APPRO":
            loc, _, dist = rest.rpartition(",")
            (x, y, z), label = self.location(loc)
            self._motion("APPRO", (x, y, z + self.eval(dist)), label)
        elif word == "DEPART":
            if self.here is None:
                raise VplusError("DEPART before any motion")
            x, y, z = self.here
            self._motion("DEPART", (x, y, z + self.eval(rest)), "")
        elif word == "BREAK":
            self.moving = False
        elif word == "SIGNAL":
            self.trace.append(SignalRecord(int(self.eval(rest)), self.moving))
        elif word == "WAIT.EVENT":
            if not rest.startswith(","):
                raise VplusError("only WAIT.EVENT , seconds")
            self.trace.append(WaitRecord(self.eval(rest[1:])))
        elif word == "SPEED":
            always = rest.upper().endswith(" ALWAYS")
            value = self.eval(rest[: -len(" ALWAYS")] if always else rest)
            if always:
                self.speed_always = value
            else:
                self.speed_next = value
        elif word == "ACCEL":
            m = re.fullmatch(r"\((\d+)\)\s*(.+)", rest)
            if not m:
                raise VplusError("only ACCEL (profile) accel, decel")
            ex = _Expr(self, _tokens(m.group(2)))
            a = ex.args()
            if len(a) != 2 or not ex.done():
                raise VplusError("ACCEL needs two values")
            self.accel = (int(m.group(1)), a[0], a[1])
        elif word == "PROMPT":
            m = re.fullmatch(r'("[^"]*")\s*,\s*(\$[A-Za-z][A-Za-z0-9._]*)', rest)
            if not m:
                raise VplusError('only PROMPT "text", $var')
            if not self.answers:
                raise VplusError("PROMPT with no answer left in the script")
            self.prompts.append(m.group(1)[1:-1])
            self.write(m.group(2).lower(), self.answers.pop(0))
        elif word == "TYPE":
            ex = _Expr(self, _tokens(rest))
            parts = ex.args()
            if not ex.done():
                raise VplusError("bad TYPE")
            self.output.append("".join(p if isinstance(p, str) else f"{p:g}" for p in parts))
        elif word == "ENABLE" and rest.upper() == "SCALE.ACCEL":
            self.scale_accel = True
        elif word in ("LEFTY", "RIGHTY") and not rest:
            self.arm = word
        elif "=" in st.line:
            lhs, _, rhs = st.line.partition("=")
            if rhs.startswith("="):
                raise VplusError("comparison is not a statement")
            key = _Expr(self, _tokens(lhs)).target()
            self.write(key, self.eval(rhs))
        else:
            raise VplusError(f"outside the subset: {word}")

    def motions(self) -> list[MotionRecord]:
        """The motions of :attr:`trace`."""
        return [e for e in self.trace if isinstance(e, MotionRecord)]

    def signals(self) -> list[SignalRecord]:
        """The signals of :attr:`trace`."""
        return [e for e in self.trace if isinstance(e, SignalRecord)]
