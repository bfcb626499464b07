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
