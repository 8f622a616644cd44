"""The compiled kernels' cache is keyed on every module whose code they compile in (kinmix.theory.kernel_cache).

numba keys its cache on the kernel's own file only; a kernel that inlines a formula from another module
would serve the old compiled formula after only that module changed.  Each case runs in fresh processes
(numba's cache is on disk), with the kernel's own file left untouched between them.
"""

import os
import subprocess
import sys
import textwrap

import pytest

FORMULA = "def term(x):\n    return x + {}\n"
KERNEL = """
from numba import njit

from kinmix.theory.kernel_cache import kernel
from pkg import formula

_term = njit(inline="always", cache=True)(formula.term)


@{decorator}
def run(x):
    return _term(x) * 2.0
"""


def _value(tmp_path) -> float:
    code = "from pkg.kernel_module import run; print(run(1.0))"
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "PYTHONDONTWRITEBYTECODE": "1"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    return float(out.stdout)


def _package(tmp_path, decorator: str):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "formula.py").write_text(FORMULA.format("1.0"))
    (pkg / "kernel_module.py").write_text(textwrap.dedent(KERNEL.format(decorator=decorator)))
    return pkg


@pytest.mark.parametrize(
    "decorator, stale",
    [
        ("kernel(formula)", False),  # kinmix's: the formula module is part of the key
        ("njit(cache=True)", True),  # numba's own cache: the failure the key prevents
    ],
)
def test_a_changed_inlined_formula_compiles_afresh(tmp_path, decorator, stale):
    pkg = _package(tmp_path, decorator)
    kernel_file = pkg / "kernel_module.py"
    assert _value(tmp_path) == 4.0
    stamp = kernel_file.stat()
    (pkg / "formula.py").write_text(FORMULA.format("10.0"))
    os.utime(kernel_file, ns=(stamp.st_atime_ns, stamp.st_mtime_ns))
    assert any((pkg / "__pycache__").glob("kernel_module.run-*.nbi"))
    assert _value(tmp_path) == (4.0 if stale else 22.0)


def test_the_kernel_module_still_keys_the_cache(tmp_path):
    pkg = _package(tmp_path, "kernel(formula)")
    assert _value(tmp_path) == 4.0
    kernel_file = pkg / "kernel_module.py"
    kernel_file.write_text(kernel_file.read_text().replace("* 2.0", "* 3.0"))
    assert _value(tmp_path) == 6.0
