"""The package's shape: a small public API, no import cycle, and a core that imports no
benchmark, peer or plotting code."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
import zipfile
from pathlib import Path

import feedback_ik

PACKAGE = Path(feedback_ik.__file__).parent


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The package's modules that ``path`` imports, anywhere in it: a function's body and
    ``if TYPE_CHECKING:`` too (a cycle of types is a cycle of the design)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                found.update(alias.name for alias in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[: len(base) - (child.level - 1)]
                    stem = ".".join(base + ([child.module] if child.module else []))
                else:
                    stem = child.module or ""
                found.add(stem)
                found.update(f"{stem}.{alias.name}" for alias in child.names)
            visit(child)

    visit(ast.parse(path.read_text(encoding="utf-8")))
    # A module's import of a submodule imports its package's __init__ too; only edges inside
    # the package, and not a package to its own submodules (its __init__ re-exporting them).
    edges = {module for module in found if module in modules and module != name}
    return {module for module in edges if not (path.name == "__init__.py" and module.startswith(name + "."))}


def import_graph() -> dict[str, set[str]]:
    paths = sorted(PACKAGE.rglob("*.py"))
    modules = {_module_name(path) for path in paths}
    return {_module_name(path): _imports(path, modules) for path in paths}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every strongly connected group of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def connect(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for successor in sorted(graph[node]):
            if successor not in index:
                connect(successor)
                low[node] = min(low[node], low[successor])
            elif successor in on_stack:
                low[node] = min(low[node], index[successor])
        if low[node] == index[node]:
            group = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                group.append(member)
                if member == node:
                    break
            if len(group) > 1 or node in graph[node]:
                groups.append(sorted(group))

    for node in sorted(graph):
        if node not in index:
            connect(node)
    return groups


def test_the_import_graph_has_no_cycle() -> None:
    graph = import_graph()
    assert "feedback_ik.stepper" in graph and "feedback_ik.robot" in graph["feedback_ik.stepper"]
    assert _cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle() -> None:
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]


def test_the_public_api_is_small_and_every_name_resolves() -> None:
    names = feedback_ik.__all__
    assert len(names) <= 40, f"{len(names)} names exported: {names}"
    assert len(set(names)) == len(names)
    # The three lists of the lazy package agree: __all__, the names loaded on first use, and
    # the imports the type checkers read (under TYPE_CHECKING).
    assert set(names) == set(feedback_ik._EXPORTS)
    tree = ast.parse((PACKAGE / "__init__.py").read_text(encoding="utf-8"))
    typed = {
        (node.module, alias.name)
        for branch in tree.body
        if isinstance(branch, ast.If) and getattr(branch.test, "id", None) == "TYPE_CHECKING"
        for node in branch.body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    assert typed == {(module, name) for name, module in feedback_ik._EXPORTS.items()}
    for name in names:
        assert getattr(feedback_ik, name) is not None


def test_importing_the_package_imports_no_benchmark_peer_or_plot() -> None:
    code = (
        "import json, sys; import feedback_ik; "
        "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('feedback_ik', 'feedback_ik_bench', 'matplotlib', 'placo', 'pink', 'trac_ik', 'roboticstoolbox', "
        "'torch', 'dask', 'distributed', 'pybullet', 'qpsolvers'))))"
    )
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = json.loads(completed.stdout)
    assert loaded and "feedback_ik" in loaded
    assert [name for name in loaded if not name.startswith("feedback_ik")] == []
    ours = {name.split(".")[1] for name in loaded if name.startswith("feedback_ik.")}
    assert not ours & {"bench", "baselines", "plots", "viewer", "cli", "precompile"}, sorted(ours)


def test_the_package_loads_its_names_on_first_use() -> None:
    """``import feedback_ik`` loads no numerical module (so a command line answers Ctrl-C from
    its first moment); each name loads on first use, and the submodule ``feedback_ik.solve``
    never hides the function ``feedback_ik.solve``."""
    code = (
        "import json, sys; import feedback_ik as fik; before = sorted(sys.modules); "
        "import feedback_ik.solve; import feedback_ik.batch; "
        "print(json.dumps([before, callable(fik.solve), fik.solve.__module__, fik.PoseTask.__module__, "
        "fik.tasks.__name__, 'PoseTask' in dir(fik)]))"
    )
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    before, solve_callable, solve_module, task_module, tasks, listed = json.loads(completed.stdout)
    assert [name for name in before if name.split(".")[0] in ("numpy", "pinocchio", "numba", "coal")] == []
    assert [name for name in before if name.startswith("feedback_ik.")] == []
    assert solve_callable and solve_module == "feedback_ik.solve"
    assert task_module == "feedback_ik.tasks.pose" and tasks == "feedback_ik.tasks" and listed


def test_the_core_never_imports_the_benchmarks() -> None:
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = (
                [alias.name for alias in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom)
                else []
            )
            assert not any(name.split(".")[0] == "feedback_ik_bench" for name in names), path


def test_the_wheel_holds_the_package_and_no_benchmark_code(tmp_path: Path) -> None:
    """The wheel that ``pyproject.toml`` builds (hatchling, offline: the test extra has it)."""
    root = PACKAGE.parent
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            str(root),
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("feedback_ik-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    modules = [name for name in names if name.endswith(".py")]
    assert "feedback_ik/__init__.py" in modules and "feedback_ik/stepper.py" in modules
    assert any(name.startswith("feedback_ik/_data/robots/") for name in names)  # the descriptors ride along
    assert [name for name in modules if not name.startswith("feedback_ik/")] == []
    assert [name for name in modules if "bench" in name or "baselines" in name] == []
