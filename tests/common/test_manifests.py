"""The package graph is in the manifests: every ``import wbrd_*`` in a package's modules (at
the top or inside a function) names the package itself or a package its ``package.xml``
declares (``<depend>`` / ``<exec_depend>``: what rosdep and colcon resolve); the declared
graph has no cycle; no two modules of the repository import each other, directly or round
a circle. The checker itself is tested on temporary trees: an undeclared edge, a package
cycle and a module circle each fail it."""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Dict, List, Set, Tuple

import pytest

SRC = Path(__file__).resolve().parents[2] / "src"
RUN_DEPENDS = ("depend", "exec_depend")


def declared(src: Path) -> Dict[str, Set[str]]:
    """Package -> the wbrd_* packages its package.xml declares as run dependencies."""
    out: Dict[str, Set[str]] = {}
    for xml in sorted(src.glob("*/package.xml")):
        root = ET.parse(xml).getroot()
        name = (root.findtext("name") or xml.parent.name).strip()
        out[name] = {(e.text or "").strip() for tag in RUN_DEPENDS for e in root.iter(tag)}
    return out


def module_imports(path: Path) -> Set[str]:
    """Every absolute module an import statement in ``path`` names (also inside functions);
    a relative import is resolved against the module's package."""
    pkg = path.parent.name
    out: Set[str] = set()
    for n in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(n, ast.Import):
            out |= {a.name for a in n.names}
        elif isinstance(n, ast.ImportFrom):
            if n.level == 0 and n.module:
                out.add(n.module)
                out |= {f"{n.module}.{a.name}" for a in n.names}
            elif n.level == 1:
                base = f"{pkg}.{n.module}" if n.module else pkg
                out.add(base)
                out |= {f"{base}.{a.name}" for a in n.names}
    return out


def modules(src: Path) -> Dict[str, Path]:
    """Dotted name -> file of every Python module of the packages (``pkg/pkg/*.py``)."""
    return {f"{p.parent.name}.{p.stem}": p for p in sorted(src.glob("*/wbrd_*/*.py")) if p.stem != "__init__"}


def undeclared_edges(src: Path) -> List[str]:
    """'pkg/module.py imports other (not in pkg/package.xml)' for every undeclared edge."""
    deps = declared(src)
    bad = []
    for name, path in modules(src).items():
        pkg = name.split(".")[0]
        for other in sorted({m.split(".")[0] for m in module_imports(path)}):
            if other.startswith("wbrd_") and other != pkg and other not in deps.get(pkg, set()):
                bad.append(f"{pkg}/{path.name} imports {other} (not in {pkg}/package.xml)")
    return bad


def _cycle(graph: Dict[str, Set[str]]) -> List[str]:
    """One cycle of ``graph`` as [a, b, ..., a], or [] (depth-first, colours)."""
    colour: Dict[str, int] = {}
    stack: List[str] = []

    def visit(n: str) -> List[str]:
        colour[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if colour.get(m) == 1:
                return stack[stack.index(m) :] + [m]
            if m not in colour:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        colour[n] = 2
        return []

    for n in sorted(graph):
        if n not in colour:
            found = visit(n)
            if found:
                return found
    return []


def package_cycle(src: Path) -> List[str]:
    deps = declared(src)
    return _cycle({p: {d for d in ds if d in deps} for p, ds in deps.items()})


def module_circle(src: Path) -> List[str]:
    mods = modules(src)
    return _cycle(
        {name: {m for m in module_imports(p) if m in mods and m != name} for name, p in mods.items()}
    )


# ---------------------------------------------------------------------- the repository


def test_the_scan_sees_every_package():
    deps = declared(SRC)
    assert {"wbrd_common", "wbrd_control", "wbrd_vision", "wbrd_sim", "wbrd_bag", "wbrd_bridge"} <= set(deps)
    assert "wbrd_interfaces" in deps and len(modules(SRC)) > 60


def test_every_cross_package_import_is_declared():
    assert undeclared_edges(SRC) == []


def test_the_package_graph_has_no_cycle():
    assert package_cycle(SRC) == []


def test_no_two_modules_import_each_other():
    assert module_circle(SRC) == []


# ---------------------------------------------------------------------- the checker


def _package(src: Path, name: str, depends: Tuple[str, ...], files: Dict[str, str]) -> None:
    (src / name / name).mkdir(parents=True)
    deps = "".join(f"<exec_depend>{d}</exec_depend>" for d in depends)
    (src / name / "package.xml").write_text(
        f'<?xml version="1.0"?><package format="3"><name>{name}</name>{deps}</package>'
    )
    (src / name / name / "__init__.py").write_text("")
    for fname, text in files.items():
        (src / name / name / fname).write_text(text)


def test_the_checker_fails_on_an_undeclared_edge_even_inside_a_function(tmp_path):
    _package(tmp_path, "wbrd_low", (), {"core.py": "X = 1\n"})
    _package(tmp_path, "wbrd_high", ("wbrd_low",), {"use.py": "from wbrd_low.core import X\n"})
    assert undeclared_edges(tmp_path) == []
    (tmp_path / "wbrd_low" / "wbrd_low" / "late.py").write_text("def f():\n    import wbrd_high.use\n")
    assert undeclared_edges(tmp_path) == ["wbrd_low/late.py imports wbrd_high (not in wbrd_low/package.xml)"]


def test_the_checker_fails_on_a_package_cycle(tmp_path):
    _package(tmp_path, "wbrd_a", ("wbrd_b",), {})
    _package(tmp_path, "wbrd_b", ("wbrd_c",), {})
    _package(tmp_path, "wbrd_c", (), {})
    assert package_cycle(tmp_path) == []
    (tmp_path / "wbrd_c" / "package.xml").write_text(
        '<package format="3"><name>wbrd_c</name><depend>wbrd_a</depend></package>'
    )
    assert package_cycle(tmp_path) == ["wbrd_a", "wbrd_b", "wbrd_c", "wbrd_a"]


@pytest.mark.parametrize("how", ["from . import one", "from .one import X", "from wbrd_p.one import X"])
def test_the_checker_fails_on_a_module_circle(tmp_path, how):
    _package(tmp_path, "wbrd_p", (), {"one.py": "from .two import Y\nX = 1\n", "two.py": "Y = 2\n"})
    assert module_circle(tmp_path) == []
    (tmp_path / "wbrd_p" / "wbrd_p" / "two.py").write_text(f"def f():\n    {how}\nY = 2\n")
    assert module_circle(tmp_path) == ["wbrd_p.one", "wbrd_p.two", "wbrd_p.one"]
