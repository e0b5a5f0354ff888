"""The package's layers import one way: physics below the run's initial conditions, the state
below the analysis layer (docs: "Map of the code" in the README)."""
import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "sphcore"


def _imported_modules(path):
    """The sphcore modules a file imports (relative imports resolved to sphcore.<...>)."""
    tree = ast.parse(path.read_text())
    pkg = ["sphcore", *path.relative_to(PKG).parent.parts]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = pkg[: len(pkg) - node.level + 1] if node.level else []
            mod = ".".join(base + ([node.module] if node.module else []))
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
    return found


def test_physics_does_not_import_initial_conditions():
    for path in (PKG / "physics").glob("*.py"):
        assert "sphcore.initial" not in _imported_modules(path), path.name


def test_state_does_not_import_diagnostics():
    assert "sphcore.diagnostics" not in _imported_modules(PKG / "state.py")


def test_the_checker_sees_relative_imports():
    """The check above can fail: a file of the package that does import diagnostics is seen."""
    assert "sphcore.diagnostics" in _imported_modules(PKG / "recorder.py")
