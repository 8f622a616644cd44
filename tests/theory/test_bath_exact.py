"""GDH with the stochastic bath at alpha = 1 against the exact Enskog route with the drag's terms added.

``tests/data/enskog_bath_reference.json`` (``benchmarks/exact_enskog/bath_reference.py``) holds the revised
Enskog viscosities of elastic binaries in the bath at Sonine orders N = 1..8: the Fokker-Planck operator
is diagonal in the Sonine basis, eigenvalue ``2 (1 + p) gamma_i``.  The first order N = 1 is GDH's first
Sonine with ``tau_ii + 2 gamma_i`` -- equal up to rounding, an independent check of the bath's first-order
terms; the higher orders converge, and say how far the first Sonine is from the exact Enskog value.
"""

import json
from pathlib import Path

import pytest

from kinmix import Mixture, evaluate, registry

REFERENCE = json.loads((Path(__file__).parents[1] / "data" / "enskog_bath_reference.json").read_text())
CASES = {f"{m['name']}-{m['friction'][0]:g}-{m['friction'][1]:g}": m for m in REFERENCE["mixtures"]}


def gdh_in_bath(ref):
    mix = Mixture.from_ratios(
        x1=ref["x1"], mass_ratio=ref["mass_ratio"], diameter_ratio=ref["diameter_ratio"], phi=ref["phi"], alpha=1.0
    )
    bath = registry.get("thermostat", "bath").configured(friction=tuple(ref["friction"]))
    return evaluate(mix, ["gdh"], chi="grundke-henderson", thermostat=bath)[0]


@pytest.mark.parametrize("name", sorted(CASES))
def test_first_sonine_is_the_exact_route_at_first_order(name):
    ref = CASES[name]
    r = gdh_in_bath(ref)
    first = ref["orders"]["1"]
    for q in ("eta", "eta_k", "eta_c"):
        assert float(getattr(r, q)) == pytest.approx(first[q], rel=1e-12), q
    assert [float(v) for v in r.eta_k_species] == pytest.approx(first["eta_k_species"], rel=1e-12)


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_exact_route_converges_in_the_sonine_order(name):
    ref = CASES[name]
    etas = [ref["orders"][str(n)]["eta"] for n in range(1, ref["sonine_order"] + 1)]
    steps = [abs(b - a) / ref["eta"] for a, b in zip(etas, etas[1:])]
    # each order changes eta less than the one before, down to 1e-8 (where one drag-dominated case levels off)
    assert all(later < earlier or later < 1e-8 for earlier, later in zip(steps, steps[1:]))
    assert ref["truncation_error"] < 1e-6 * ref["eta"]
    # the first Sonine is within 2 % of the exact Enskog value, closer the stronger the drag
    assert abs(etas[0] / ref["eta"] - 1) < 0.02


def test_drag_brings_the_first_sonine_closer_to_the_exact_value():
    for name in ("A", "B", "C"):
        weak, strong = CASES[f"{name}-0.1-0.1"], CASES[f"{name}-1-1"]
        gap = [abs(c["orders"]["1"]["eta"] / c["eta"] - 1) for c in (weak, strong)]
        assert gap[1] < gap[0]


def test_a_bath_without_friction_is_the_elastic_gaussian_state():
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4.0, diameter_ratio=2.0, phi=0.1, alpha=1.0)
    (b,) = evaluate(mix, ["gdh"], thermostat=registry.get("thermostat", "bath").configured(friction=0.0))
    (g,) = evaluate(mix, ["gdh"], thermostat="gaussian")
    assert float(b.eta) == pytest.approx(float(g.eta), rel=1e-14)
