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
