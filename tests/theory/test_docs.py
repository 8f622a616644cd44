"""The `>>>` examples of the theory documentation run and print what they show."""

import doctest
import pathlib
import warnings

import pytest

DOCS = pathlib.Path(__file__).resolve().parents[2] / "docs"


@pytest.mark.parametrize("name", ["theory.md", "units.md", "plugins.md"])
def test_doc_examples(name):
    path = DOCS / name
    assert path.exists(), path
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the examples are warning-free
        result = doctest.testfile(
            str(path), module_relative=False, optionflags=doctest.ELLIPSIS, raise_on_error=False, verbose=False
        )
    assert result.attempted > 5
    assert result.failed == 0


def test_docstrings_follow_the_declared_numpy_style():
    """mkdocs.yml declares numpy docstrings: sections are numpy's (``Parameters`` underlined), never Google's
    (``Args:``) or Sphinx's (``:param x:``); a docstring without sections is plain prose, valid numpy style."""
    import ast
    import re

    import kinmix
    import kinmix_plugins

    foreign = re.compile(
        r"^\s*(Args|Arguments|Returns|Raises|Yields|Attributes|Examples?):\s*$|:param \w|:returns?:", re.M
    )
    found = []
    for package in (kinmix, kinmix_plugins):
        for path in sorted(pathlib.Path(package.__file__).parent.rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                    doc = ast.get_docstring(node)
                    if doc and foreign.search(doc):
                        found.append(f"{path.name}:{getattr(node, 'name', '<module>')}")
    assert found == []
