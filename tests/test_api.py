"""Tests, benchmarks, studies and workflow scripts use only the public API of sphcore: no attribute or
imported name with a leading underscore (single, not dunder) that the file does not define
itself. The namedtuple methods (`_replace`, `_fields`, `_asdict`, `_make`) are public API."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("tests", "benchmarks", "studies", "workflow/scripts")
NAMEDTUPLE_API = {"_replace", "_fields", "_asdict", "_make", "_field_defaults"}


def _private(name):
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__")) and name not in NAMEDTUPLE_API


def private_uses(source):
    """(line, name) of every private attribute or import from sphcore the source uses but does
    not define (assigned attributes, functions, classes and arguments of its own count as its own)."""
    tree = ast.parse(source)
    own = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            own.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store):
            own.add(node.attr)
        elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
            own.add(node.id)
    uses = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr) and node.attr not in own:
            uses.append((node.lineno, node.attr))
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("sphcore"):
            uses += [(node.lineno, a.name) for a in node.names if _private(a.name)]
        elif isinstance(node, ast.Import):
            uses += [(node.lineno, a.name) for a in node.names
                     if a.name.startswith("sphcore") and any(_private(p) for p in a.name.split("."))]
    return uses


def test_the_check_catches_private_names():
    src = ("import numpy as np\nfrom sphcore.simulation import Simulation, _hidden\n"
           "sim = Simulation()\nsim._outputs_due()\nx = sim.params.visc._replace(bulk=False)\n"
           "class T:\n    def __init__(self):\n        self._own = 1\n    def f(self):\n        return self._own\n")
    assert private_uses(src) == [(2, "_hidden"), (4, "_outputs_due")]


@pytest.mark.parametrize("folder", FOLDERS)
def test_no_private_names_outside_the_package(folder):
    bad = []
    for path in sorted((ROOT / folder).rglob("*.py")):
        for line, name in private_uses(path.read_text()):
            bad.append(f"{path.relative_to(ROOT)}:{line}: {name}")
    assert not bad, "private names used:\n" + "\n".join(bad)
