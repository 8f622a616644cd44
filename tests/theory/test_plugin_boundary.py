"""kinmix reaches its plugins through the registry only: no module of ``kinmix/`` imports ``kinmix_plugins``."""

import ast
from pathlib import Path

import kinmix

SOURCES = sorted(Path(kinmix.__file__).parent.rglob("*.py"))


def _imports(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) in (
            "import_module",
            "__import__",
        ):
            yield from (a.value for a in node.args[:1] if isinstance(a, ast.Constant) and isinstance(a.value, str))


def test_kinmix_never_imports_the_built_in_plugins():
    assert len(SOURCES) > 20
    found = [
        f"{path.relative_to(path.parents[1])}: {name}"
        for path in SOURCES
        for name in _imports(ast.parse(path.read_text(), filename=str(path)))
        if name == "kinmix_plugins" or name.startswith("kinmix_plugins.")
    ]
    assert found == []


def test_the_scan_sees_every_kind_of_import():
    source = "import kinmix_plugins\nfrom kinmix_plugins.gdh import GDH\nimportlib.import_module('kinmix_plugins.sm')\n"
    assert list(_imports(ast.parse(source))) == ["kinmix_plugins", "kinmix_plugins.gdh", "kinmix_plugins.sm"]
