"""The package's shape (docs/architecture.md, "Layers"): imports point down the layers and never
close a circle, ``__init__`` modules only re-export, modules and functions stay small.

Every import counts, also one inside a function: an import deferred to run time is still a
dependency of the module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "scara_traj"
DOC = ROOT / "docs" / "architecture.md"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("_version", "errors", "budget", "data", "progress", "executor", "atomic"),
    ("config",),
    ("kinematics", "dynamics", "friction", "urdf"),
    ("cell", "cell_variants"),
    ("game", "game_search", "tasks"),
    ("planner",),
    ("trajectory",),
    ("validation",),
    ("timing",),
    ("bound", "sequencing"),
    (
        "cycle",
        "cycle_legs",
        "carry",
        "pawns",
        "latency",
        "layout",
        "bench_games",
        "identification",
        "standard_cycle",
    ),
    (
        "export",
        "reading",
        "rosbag",
        "record",
        "moveit",
        "check",
        "vplus",
        "plotting",
        "view",
        "sim",
    ),
    ("cli", "__main__"),
)
"""The layers from the ground up: a module imports only from its own layer or below (and,
within one layer, without a circle). A name is a top-level module or package of scara_traj."""

MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 100


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """Every scara_traj module ``name`` imports, at any depth of its code."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            subs = [f"{module}.{a.name}" for a in node.names if f"{module}.{a.name}" in MODULES]
            targets = subs if len(subs) == len(node.names) else [module, *subs]
        else:
            continue
        found |= {t for t in targets if t in MODULES and t != name}
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _layer(module: str) -> int | None:
    """The layer of a module (by its top-level name under scara_traj); None for the package
    itself, whose ``__init__`` re-exports from every layer."""
    parts = module.split(".")
    if len(parts) == 1:
        return None
    for rank, names in enumerate(LAYERS):
        if parts[1] in names:
            return rank
    raise AssertionError(f"{module} is in no layer: add it to LAYERS and docs/architecture.md")


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_closes_a_circle() -> None:
    assert _cycles(GRAPH) == []


def test_the_cycle_finder_finds_a_circle() -> None:
    """The check itself can fail: a ring of three and a pair are found, a chain is not."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"e"}, "e": {"d"}, "f": {"a"}}
    assert sorted(_cycles(graph)) == [["a", "b", "c"], ["d", "e"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_imports_point_down_the_layers() -> None:
    upward = [
        f"{src} (layer {_layer(src)}) imports {dst} (layer {_layer(dst)})"
        for src, targets in sorted(GRAPH.items())
        for dst in sorted(targets)
        if _layer(src) is not None and _layer(dst) is not None and _layer(dst) > _layer(src)
    ]
    assert upward == []


def test_a_module_does_not_import_its_own_package() -> None:
    """A module imports its siblings, not its package's ``__init__`` (which re-exports it)."""
    back = [
        f"{src} imports {dst}"
        for src, targets in sorted(GRAPH.items())
        for dst in targets
        if src.startswith(dst + ".")
    ]
    assert back == []


def test_init_modules_only_re_export() -> None:
    """No function or class is defined in an ``__init__.py``."""
    defined = []
    for path in PACKAGE.rglob("__init__.py"):
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                defined.append(f"{path.relative_to(ROOT)}: {node.name}")
    assert defined == []


def _says_why(path: Path) -> bool:
    """A long module or function is allowed when the module's first lines say why."""
    head = "\n".join(path.read_text(encoding="utf-8").splitlines()[:30]).lower()
    return "long on purpose" in head


@pytest.mark.parametrize("path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: p.name)
def test_modules_and_functions_stay_small(path: Path) -> None:
    if _says_why(path):
        return
    lines = path.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= MAX_MODULE_LINES, f"{len(lines)} lines"
    for node in ast.walk(ast.parse("\n".join(lines))):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = node.end_lineno - node.lineno + 1
            assert n <= MAX_FUNCTION_LINES, f"{node.name}: {n} lines"


def test_the_layers_are_documented() -> None:
    """docs/architecture.md lists the same layers, in the same order."""
    text = DOC.read_text(encoding="utf-8")
    section = text.split("## Layers")[1].split("\n## ")[0]
    listed = [
        tuple(part.strip(" `") for part in line.split(":", 1)[1].split(","))
        for line in section.splitlines()
        if line.startswith(tuple(f"{i}. " for i in range(len(LAYERS))))
    ]
    assert listed == list(LAYERS)


GAME_INPUT_MODULES = (
    "game",
    "game_search",
    "tasks",
    "cell",
    "planner",
    "pawns",
    "cycle",
    "sequencing",
    "latency",
    "bound.result",
    "vplus.program",
    "cli.sort",
)
"""The modules that judge a game's input (moves, transcripts, boards, jobs, locations, the slots
a sort fills): the only ones that raise InvalidMoveError."""


def _raised(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Raise) and node.exc is not None:
            exc = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
            if isinstance(exc, ast.Name):
                names.add(exc.id)
    return names


def test_invalid_move_error_is_for_games_only() -> None:
    """A bad rate, tolerance, solver option or warm start is a ParameterError, not a bad move."""
    raising = {
        name.removeprefix("scara_traj.")
        for name, path in MODULES.items()
        if "InvalidMoveError" in _raised(path)
    }
    stray = {
        m for m in raising if not any(m == g or m.startswith(g + ".") for g in GAME_INPUT_MODULES)
    }
    assert not stray, f"InvalidMoveError raised outside the game's input: {sorted(stray)}"
    assert "export" not in raising and "bound.build" not in raising


def test_every_exception_class_lives_in_errors() -> None:
    """One hierarchy: no module but errors.py defines an exception class."""
    bases = {"Exception", "ScaraTrajError", "ValueError", "RuntimeError", "KeyError"}
    found = []
    for name, path in MODULES.items():
        if name == "scara_traj.errors":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                ids = {b.id for b in node.bases if isinstance(b, ast.Name)}
                if ids & bases or any(i.endswith("Error") for i in ids):
                    found.append(f"{name}.{node.name}")
    assert not found, found


def test_no_module_level_getattr() -> None:
    """A module's names are what it defines: no module ``__getattr__`` computing them."""
    found = [
        name
        for name, path in MODULES.items()
        for node in ast.parse(path.read_text(encoding="utf-8")).body
        if isinstance(node, ast.FunctionDef) and node.name == "__getattr__"
    ]
    assert not found, found


def test_the_command_line_starts_without_the_heavy_extras() -> None:
    """Building the parser (every ``scara-traj`` command, ``--version`` too) imports neither
    plotly (the replay page), scipy.signal/optimize (identification), mujoco (the twin),
    pinocchio (the closed forms serve validation and the collocation) nor rosbags (a bag
    written): each is imported where it is used."""
    import subprocess
    import sys

    code = (
        "import sys; from scara_traj.cli import build_parser; build_parser(); "
        "print(','.join(m for m in ('plotly', 'scipy.signal', 'scipy.optimize', 'mujoco', "
        "'pinocchio', 'rosbags') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
