"""The structure the docs promise (docs/architecture.md): imports flow one way, and a wheel built
from the tree holds every package, the scenario files and the entry points.

Imports are read from the source (every ``import`` statement, those inside functions too: a
lazy import is still a dependency), resolved to the project's own modules."""

import ast
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("vvlp_sumo", "interaction_import")


def _modules() -> dict[str, Path]:
    out = {}
    for base in PACKAGES:
        for path in (ROOT / base).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _imports(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the project modules it imports."""
    edges = {}
    for mod, path in mods.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            else:
                continue
            for t in targets:
                while t not in mods and "." in t:
                    t = t.rpartition(".")[0]
                if t in mods and t != mod:
                    deps.add(t)
        edges[mod] = deps
    return edges


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan's algorithm)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while not comp or comp[-1] != v:
                comp.append(stack.pop())
                on.discard(comp[-1])
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in list(edges):
        if v not in index:
            visit(v)
    return out


def _package(mod: str) -> str:
    """The subpackage a module belongs to (``vvlp_sumo.cosim``), or the module itself for the
    top-level modules of vvlp_sumo and for interaction_import as a whole."""
    parts = mod.split(".")
    if parts[0] == "interaction_import":
        return parts[0]
    return ".".join(parts[:2]) if len(parts) > 2 or (ROOT / parts[0] / parts[-1]).is_dir() else mod


@pytest.fixture(scope="module")
def edges():
    return _imports(_modules())


def test_no_import_cycles_between_modules_or_packages(edges):
    assert _cycles(edges) == []
    packages = {}
    for mod, deps in edges.items():
        packages.setdefault(_package(mod), set()).update(_package(d) for d in deps if _package(d) != _package(mod))
    assert _cycles(packages) == []


def test_imports_flow_one_way(edges):
    """vvlp_sumo imports nothing of interaction_import (which builds on it); only the CLI and
    the paper experiments (whose outputs are figures) import the report package; nothing
    imports the CLI."""
    upward = {
        (m, d) for m, ds in edges.items() for d in ds if m.startswith("vvlp_sumo") and d.startswith("interaction")
    }
    assert upward == set()
    into_report = {_package(m) for m, ds in edges.items() for d in ds if d.startswith("vvlp_sumo.report")}
    assert into_report - {"vvlp_sumo.report"} <= {"vvlp_sumo.cli", "vvlp_sumo.paper"}
    assert {m for m, ds in edges.items() if "vvlp_sumo.cli" in ds} <= {"vvlp_sumo.__main__"}


def test_a_wheel_holds_every_package_the_scenarios_and_the_entry_points(tmp_path):
    """A wheel built from the tree (as pip installs it outside editable mode; the build backend
    from the package index, as any install gets it): every folder with an __init__.py, the
    shipped scenarios' files and the commands' entry points."""
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    (wheel,) = tmp_path.glob("vvlp_sumo-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for base in PACKAGES:
        for init in (ROOT / base).rglob("__init__.py"):
            assert init.relative_to(ROOT).as_posix() in names, init
    for folder, target in (("networks", "networks"), ("routes", "routes")):
        for f in (ROOT / folder).iterdir():
            if f.suffix in (".xml", ".sumocfg"):
                assert f"vvlp_sumo/scenario_files/{target}/{f.name}" in names, f
    (entry_points,) = [n for n in names if n.endswith(".dist-info/entry_points.txt")]
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "[vvlp_sumo.commands]" in text and "import-interaction = interaction_import.command:add_parser" in text
