"""Conditions, not sleeps: no ``time.sleep`` used as synchronisation and no wall-clock
assertion anywhere in tests/ (speed is measured in benchmarks/, never asserted in a test).

Read from the files' syntax trees (a sleep inside a child program's source string is that
program's idling, not the test's synchronisation):
- a sleep is any call of ``time.sleep`` / ``sleep``;
- a wall-clock assertion is an ``assert`` comparing a clock reading (``time.monotonic()``,
  ``time.perf_counter()``, ``time.time()``), a name computed from one in the same function, or
  the result of a function that returns one (``elapsed = done() - t0``; ``assert elapsed < 5``).
  A clock reading passed to a call (``rig.error_since(t0)``: what came after t0) is ordering,
  not a duration, and is not flagged.
ALLOWED lists the justified exceptions by file name and source line."""

from __future__ import annotations

import ast
from typing import Dict, List, Set, Tuple

from graph_util import ROOT

TESTS = ROOT / "tests"
CLOCKS = {"monotonic", "perf_counter", "time", "monotonic_ns", "perf_counter_ns", "time_ns"}

# (file name, stripped source line) -> why it is not synchronisation / not a speed check
ALLOWED: Dict[Tuple[str, str], str] = {
    ("graph_util.py", "time.sleep(0.05)"): "wait_for's own poll interval between looks at its condition",
    ("test_sim_lockstep.py", "time.sleep(self.delay)"): (
        "the behaviour under test: a controller that answers 0.15 s late (the twin must wait)"
    ),
}
# whole files, with the reason (none: the firmware suite waits on the board's answers and
# bounds its times in board time)
ALLOWED_FILES: Dict[str, str] = {}


def _is_clock_call(node: ast.AST) -> bool:
    if not isinstance(node, ast.Call):
        return False
    f = node.func
    if isinstance(f, ast.Attribute) and f.attr in CLOCKS and isinstance(f.value, ast.Name):
        return f.value.id == "time"
    return False


def _call_name(node: ast.Call) -> str:
    f = node.func
    return f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""


def _tainted(e: ast.AST, names: Set[str], clock_funcs: Set[str]) -> bool:
    """A duration or instant read off the wall clock (not through a call's arguments)."""
    if isinstance(e, ast.Name):
        return e.id in names
    if isinstance(e, ast.Call):  # a clock, or a plain function of this suite that returns one
        return _is_clock_call(e) or (isinstance(e.func, ast.Name) and e.func.id in clock_funcs)
    if isinstance(e, ast.BinOp):
        return _tainted(e.left, names, clock_funcs) or _tainted(e.right, names, clock_funcs)
    if isinstance(e, ast.UnaryOp):
        return _tainted(e.operand, names, clock_funcs)
    if isinstance(e, (ast.Tuple, ast.List)):
        return any(_tainted(x, names, clock_funcs) for x in e.elts)
    return False


def _targets(t: ast.AST) -> List[str]:
    if isinstance(t, ast.Name):
        return [t.id]
    if isinstance(t, (ast.Tuple, ast.List)):
        return [n for x in t.elts for n in _targets(x)]
    return []


def _function_taint(fn: ast.AST, clock_funcs: Set[str]) -> Set[str]:
    names: Set[str] = set()
    for _ in range(5):  # to a fixed point (a name from a name from a clock)
        before = len(names)
        for node in ast.walk(fn):
            if isinstance(node, ast.Assign):
                for t in node.targets:
                    pairs = (
                        zip(t.elts, node.value.elts)  # a, b = x, y: element by element
                        if isinstance(t, ast.Tuple)
                        and isinstance(node.value, ast.Tuple)
                        and len(t.elts) == len(node.value.elts)
                        else [(t, node.value)]
                    )
                    for tt, v in pairs:
                        if _tainted(v, names, clock_funcs):
                            names.update(_targets(tt))
            elif isinstance(node, ast.AugAssign) and _tainted(node.value, names, clock_funcs):
                names.update(_targets(node.target))
        if len(names) == before:
            break
    return names


def _functions(tree: ast.AST):
    return [n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))]


def _clock_funcs(trees) -> Set[str]:
    """Names of functions (and methods) that return a clock reading or a duration."""
    found: Set[str] = set()
    for _ in range(3):
        for tree in trees:
            for fn in _functions(tree):
                names = _function_taint(fn, found)
                for node in ast.walk(fn):
                    if isinstance(node, ast.Return) and node.value is not None:
                        if _tainted(node.value, names, found):
                            found.add(fn.name)
    return found


def findings() -> List[Tuple[str, int, str, str]]:
    """(file, line, kind, source line) for every sleep and wall-clock assertion in tests/."""
    files = sorted(TESTS.rglob("*.py"))
    trees = {f: ast.parse(f.read_text(), str(f)) for f in files}
    clock_funcs = _clock_funcs(trees.values())
    out = []
    for f, tree in trees.items():
        lines = f.read_text().splitlines()
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and _call_name(node) == "sleep":
                out.append((f, node.lineno, "sleep", lines[node.lineno - 1].strip()))
        for fn in _functions(tree):
            names = _function_taint(fn, clock_funcs)
            for node in ast.walk(fn):
                if not isinstance(node, ast.Assert):
                    continue
                for cmp in (c for c in ast.walk(node.test) if isinstance(c, ast.Compare)):
                    if any(_tainted(x, names, clock_funcs) for x in [cmp.left, *cmp.comparators]):
                        out.append((f, node.lineno, "wall-clock assertion", lines[node.lineno - 1].strip()))
                        break
    return sorted(set(out))


def test_no_sleep_and_no_wall_clock_assertion_in_tests():
    bad = [
        f"{f.relative_to(ROOT)}:{n}: {kind}: {src}"
        for f, n, kind, src in findings()
        if (f.name, src) not in ALLOWED and str(f.relative_to(ROOT)) not in ALLOWED_FILES
    ]
    assert not bad, (
        "wait on a condition instead (graph_util.wait_for), speed goes to benchmarks/:\n" + "\n".join(bad)
    )


def test_the_checker_finds_what_it_forbids(tmp_path):
    """The rule on a sample: a sleep, an elapsed-time assertion through a helper, a direct
    clock comparison; not a clock reading used to filter what came after it."""
    sample = tmp_path / "tests"
    sample.mkdir()
    (sample / "test_sample.py").write_text(
        "import time\n"
        "def _done(p):\n"
        "    t0 = time.monotonic()\n"
        "    p.wait()\n"
        "    return time.monotonic() - t0\n"
        "def test_a(p, rig):\n"
        "    time.sleep(0.5)\n"
        "    assert _done(p) < 1.0\n"
        "    t0, k0 = time.monotonic(), rig.k\n"
        "    elapsed = time.monotonic() - t0\n"
        "    assert rig.k - k0 < 10\n"
        "    assert elapsed < 20, elapsed\n"
        "    assert rig.error_since(t0)\n"
    )
    globals()["TESTS"] = sample
    try:
        got = [(n, kind) for _, n, kind, _ in findings()]
    finally:
        globals()["TESTS"] = ROOT / "tests"
    assert got == [(7, "sleep"), (8, "wall-clock assertion"), (12, "wall-clock assertion")]
