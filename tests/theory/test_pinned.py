"""Results pinned to the values the code gave before theories returned their physics only.

``pinned_results.json`` holds every result field of every theory (``as_dict()``,
17 digits) on five unequal mixtures (d = 3 and 2, three different restitution
coefficients, both thermostats), computed when each theory still reduced its own
units and copied ``T1/T2`` and ``zeta*``; the framework's reduction must give
the same numbers.
"""

import json
from pathlib import Path

import numpy as np
import pytest

from kinmix import Mixture, evaluate

CASES = json.loads((Path(__file__).with_name("pinned_results.json")).read_text())["cases"]


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"d{c['mixture']['dim']}-{c['thermostat']}")
def test_results_equal_the_pinned_values(case):
    theories = list(case["results"])
    got = {r.theory: r.as_dict() for r in evaluate(Mixture(**case["mixture"]), theories, thermostat=case["thermostat"])}
    for theory, want in case["results"].items():
        for field, value in want.items():
            if field == "theory":
                assert got[theory][field] == value
            else:
                np.testing.assert_allclose(got[theory][field], value, rtol=1e-12, atol=0, err_msg=f"{theory} {field}")
