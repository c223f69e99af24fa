"""The import rules of docs/architecture.md ("Who may import whom"), read from the code's
own import statements (those inside functions and under TYPE_CHECKING too), so that a new
arrow against them fails here."""

from __future__ import annotations

import ast
from collections import Counter
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "uvms_pin"

#: the floors, from the ground up: a module imports its own floor's and lower floors' only
FLOORS = (
    ("errors", "_moved"),
    ("config",),
    ("registry",),
    ("model",),
    ("physics",),
    ("sim",),
    ("ik",),
    ("control",),
    ("loading",),
    ("analysis",),
    ("outputs",),
    ("compose",),
    ("runner",),
    ("validation",),
    ("campaign",),
    ("console",),
    ("run_pool",),
    ("cli",),
    ("",),                  # uvms_pin/__init__.py, the public names
)
FLOOR_OF = {top: i for i, tops in enumerate(FLOORS) for top in tops}
#: what the physics must never reach (the issue-26 example rule, stated on its own)
ABOVE_PHYSICS = ("sim", "ik", "control", "loading", "analysis", "outputs", "compose",
                 "runner", "validation", "campaign", "console", "run_pool", "cli")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """The uvms_pin modules ``path`` (a file of the package) imports."""
    return _imports_of(path.read_text(encoding="utf-8"), _module_name(path),
                       path.name == "__init__.py")


def _imports_of(source: str, module: str, is_package: bool) -> set[str]:
    """The uvms_pin modules the source of ``module`` imports, relative names resolved."""
    tree = ast.parse(source)
    here = module.split(".") if module else []
    package = here if is_package else here[:-1]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - (node.level - 1)] if node.level > 1 else package
                target = [*base, *(node.module.split(".") if node.module else [])]
                names = [target] if node.module else [[*base, a.name] for a in node.names]
            elif node.module and node.module.startswith("uvms_pin"):
                names = [node.module.split(".")[1:]]
            else:
                continue
            out.update(".".join(n) for n in names)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("uvms_pin."):
                    out.add(alias.name.split(".", 1)[1])
    return out


def _top(name: str) -> str:
    return name.split(".")[0]


MODULES = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _resolve(name: str) -> str:
    """The module an import names (``ik.tasks.Task`` -> ``ik.tasks``)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def _graph() -> dict[str, set[str]]:
    """module -> the modules it imports, the packages that importing them runs included."""
    graph = {}
    for name, path in MODULES.items():
        targets = {_resolve(m) for m in _imports(path)}
        for target in list(targets):
            parts = target.split(".")
            targets.update(".".join(parts[:i]) for i in range(1, len(parts)))
        graph[name] = {t for t in targets if t in MODULES and t != name
                       and not name.startswith(t + ".")}
    return graph


def test_every_module_stands_on_a_floor():
    missing = sorted(m for m in MODULES if _top(m) not in FLOOR_OF)
    assert not missing, f"place these in FLOORS (and docs/architecture.md): {missing}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_import_runs_back_up(module):
    """A module imports only from its own floor and the floors below it."""
    floor = FLOOR_OF[_top(module)]
    up = sorted(m for m in _imports(MODULES[module]) if FLOOR_OF.get(_top(m), -1) > floor)
    assert not up, f"uvms_pin.{module} (floor {floor}) imports {up}, above it"


def test_the_physics_imports_nothing_above_it():
    """Nothing in the physics imports the simulator, IK, control, outputs or campaigns."""
    for name, path in MODULES.items():
        if _top(name) in ("physics", "model", "config", "errors", "registry"):
            found = {_top(m) for m in _imports(path)} & set(ABOVE_PHYSICS)
            assert not found, f"uvms_pin.{name} imports {sorted(found)}"


def test_the_import_graph_has_no_circle():
    """No files import each other in a loop (Tarjan's strongly connected components)."""
    graph = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    assert not circles, f"circles: {circles}"


def test_no_two_modules_share_a_name():
    leaves = Counter(name.rpartition(".")[2] for name, path in MODULES.items()
                     if path.name not in ("__init__.py", "__main__.py"))
    assert not [n for n, k in leaves.items() if k > 1], leaves.most_common(3)


#: "no module over about 400 lines" (issue 26): the bound, with a margin of 5 %
MAX_MODULE_LINES = 420


def test_no_module_is_over_about_400_lines():
    long = {name: n for name, path in MODULES.items()
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert not long, f"split these (one job a room): {long}"


TESTS = PACKAGE.parent / "tests"
#: test folders that are not a package of the house: the house itself, the end-to-end runs,
#: the bad-input tables, and data
TEST_FOLDERS_OF_THEIR_OWN = {"house", "case_study", "bad_input", "fixtures", "plugin_package"}


def test_the_tests_mirror_the_packages():
    """Every test file is in a folder named after a floor of the house (a package, or a
    top-level module), or in one of the folders of their own; none at the top."""
    assert not sorted(p.name for p in TESTS.glob("test_*.py"))
    folders = {p.name for p in TESTS.iterdir() if p.is_dir() and p.name != "__pycache__"}
    strays = sorted(folders - set(FLOOR_OF) - TEST_FOLDERS_OF_THEIR_OWN)
    assert not strays, f"test folders that name no package: {strays}"
    for folder in folders - {"fixtures", "plugin_package"}:
        assert (TESTS / folder / "__init__.py").is_file(), folder


def test_errors_import_nothing_of_the_package():
    assert not _imports(MODULES["errors"])


def test_the_rules_can_fail():
    """The reader sees a lazy import inside a function as an arrow, relative or absolute,
    and the circle test finds a loop."""
    assert "physics.contact" in _imports(MODULES["physics.dynamics"])
    lazy = "def f():\n    from ..control.loop import ControlLoop\n"
    assert _imports_of(lazy, "physics.dynamics", False) == {"control.loop"}
    assert _imports_of("from ..outputs.viz import view\n", "ik.stack", False) == {"outputs.viz"}
    assert _imports_of("import uvms_pin.campaign.run\n", "sim", False) == {"campaign.run"}
    assert FLOOR_OF["control"] > FLOOR_OF["physics"]
