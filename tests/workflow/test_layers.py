"""The layout's promise: imports point one way (io, config -> data -> rom -> simulation -> workflow -> apps), and
the package list in pyproject.toml ships every package (so a non-editable install is complete)."""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "src" / "aerorom"
ORDER = ["base", "data", "rom", "simulation", "workflow", "apps"]  # base = io, config, the package root


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in ORDER else "base"


def _imports(path: Path) -> set[str]:
    """aerorom modules imported anywhere in a file (module level and inside functions)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("aerorom"):
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith("aerorom"))
    return out


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=lambda p: str(p.relative_to(SRC)))
def test_no_module_imports_a_higher_layer(path):
    module = "aerorom." + ".".join(path.relative_to(SRC).with_suffix("").parts)
    if module == "aerorom.__init__":  # the public API re-exports
        return
    mine = ORDER.index(_layer(module))
    for imported in _imports(path):
        assert ORDER.index(_layer(imported)) <= mine, f"{module} ({_layer(module)}) imports {imported}"


def test_pyproject_lists_every_package():
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {
        "aerorom." + ".".join(p.parent.relative_to(SRC).parts) if p.parent != SRC else "aerorom"
        for p in SRC.rglob("__init__.py")
    }
    assert found | {"aerorom.conf"} == listed


@pytest.mark.slow
def test_a_plain_install_runs_the_apps_with_its_packaged_configs(tmp_path):
    """A wheel (not an editable checkout) ships conf/ as ``aerorom.conf``; its apps compose and run from there."""
    import os
    import shutil
    import subprocess
    import sys

    # built from a copy: setuptools writes build/ and *.egg-info into the source tree it builds
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, source / name)
    for name in ("src", "conf"):
        shutil.copytree(REPO / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    pip = [sys.executable, "-m", "pip"]
    subprocess.run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp_path / "dist"), str(source)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (wheel,) = (tmp_path / "dist").glob("aerorom-*.whl")
    subprocess.run(
        [*pip, "install", "-q", "--no-deps", "--target", str(tmp_path / "site"), str(wheel)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    env.pop("AEROROM_CONF", None)
    probe = (
        "import aerorom, aerorom.apps as a; cfg = a.compose('experiment=iteration3'); "
        "print(aerorom.__file__, a.conf_dir(), cfg.controller.kind)"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120, check=True
    ).stdout.split()
    assert out[0].startswith(str(tmp_path / "site")) and out[1:] == ["pkg://aerorom.conf", "objective"]
    helped = subprocess.run(
        [sys.executable, "-m", "aerorom.apps.train", "--help"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert helped.returncode == 0 and helped.stdout.startswith("aerorom-train: ")


def _module_of(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(("aerorom", *parts[:-1])) if parts[-1] == "__init__" else ".".join(("aerorom", *parts))


def _import_graph() -> dict[str, set[str]]:
    """aerorom module -> the aerorom modules it imports (module level and inside functions); ``from package import
    name`` points at the submodule ``package.name`` when there is one, else at the package."""
    modules = {_module_of(p): p for p in SRC.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for module, path in modules.items():
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("aerorom"):
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    edges.add(sub if sub in modules else node.module)
            elif isinstance(node, ast.Import):
                edges.update(a.name for a in node.names if a.name.startswith("aerorom"))
        graph[module] = {m for m in edges if m in modules and m != module}
    return graph


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle (its modules in order, the first repeated at the end), or None: depth-first search."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        state[module] = 1
        path.append(module)
        for nxt in sorted(graph[module]):
            if state.get(nxt) == 1:
                return path[path.index(nxt) :] + [nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        path.pop()
        state[module] = 2
        return None

    for module in sorted(graph):
        if module not in state:
            found = visit(module)
            if found:
                return found
    return None


def test_the_cycle_finder_reports_a_cycle():
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set(), "c": {"a", "b"}}) is None


def test_no_import_cycle_between_modules():
    """Imports never go round in a circle, inside a layer or across (a module is read without first reading
    itself): following a lap through the code never bounces back to where it started."""
    cycle = _find_cycle(_import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])
