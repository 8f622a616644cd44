"""Binaries through the s-species kernel, replica and estimators give what they gave
before the generalisation, bit for bit.

``data/binary_fingerprint.npz`` holds sample tables and SHA-256 hashes of the final
kernel state of four binary replicas (d = 2, 3; steady, transient), and
``data/binary_estimates.json`` the estimates of two small binary runs, both recorded
with the binary-only code (commit 6f7b1f5) before any of it changed.

Binary tables have since gained two columns at the end, the species' kinetic shear
stresses ``pk_xy_1, pk_xy_2``: the recorded 18 columns are compared bit for bit as
before, and the new ones only for what they are (they sum to ``pk_xy``); the recorded
estimates and warnings are compared exactly, the new ``eta_k_i`` being extra keys.
Then a third, the Rao-Blackwellised ``pc_xy_rb``, which takes no random draw (the
chain, the recorded columns and the final states, is unchanged) and which the default
estimator does not use.
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc.kernel import LEGACY_BINARY_COLUMNS
from kinmix.esmc.replica import COL, COLUMNS, ReplicaOutcome

DATA = Path(__file__).parent / "data"
MIXES = {
    3: Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7),
    2: Mixture.from_ratios(x1=0.3, mass_ratio=4, diameter_ratio=2, phi=0.3, alpha=0.8, dim=2),
}


def _state_hash(state) -> str:
    h = hashlib.sha256()
    for name in ("v", "frame", "moments", "kappa", "remainder", "rng"):
        h.update(np.ascontiguousarray(getattr(state, name)).tobytes())
    return h.hexdigest()


@pytest.mark.parametrize(
    "dim,protocol,shear_rate", [(3, "steady", 0.1), (3, "transient", 0.3), (2, "steady", 0.2), (2, "transient", 0.0)]
)
def test_binary_sample_tables_and_states_unchanged(dim, protocol, shear_rate):
    cfg = RunConfig(particles=600, replicas=1, seed=5, protocol=protocol, shear_rates=(shear_rate,))
    rep = Simulator(MIXES[dim]).prepare(cfg)[0]
    rep.advance(25.0, 0.02, 0.5)
    key = f"d{dim}_{protocol}"
    with np.load(DATA / "binary_fingerprint.npz") as data:
        expected = data[key + "_samples"]
        expected_hash = str(data[key + "_state_sha256"])
    table = rep.sample_table()
    old = len(LEGACY_BINARY_COLUMNS)
    assert expected.shape[1] == old == 18 and COLUMNS[:old] == LEGACY_BINARY_COLUMNS
    assert table.shape == (expected.shape[0], 21) and table.shape[1] == len(COLUMNS)
    assert np.array_equal(table[:, :old], expected)  # bit for bit
    assert COLUMNS[old:] == ("pk_xy_1", "pk_xy_2", "pc_xy_rb")
    np.testing.assert_allclose(table[:, old] + table[:, old + 1], table[:, COL["pk_xy"]], rtol=1e-12, atol=1e-15)
    assert _state_hash(rep.state) == expected_hash


def test_binary_estimates_unchanged():
    expected = json.loads((DATA / "binary_estimates.json").read_text())
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=4, diameter_ratio=1.5, phi=0.1, alpha=0.8)
    for protocol, rates in (("steady", (0.1, 0.2)), ("transient", (0.3,))):
        cfg = RunConfig(
            particles=600,
            replicas=2,
            seed=11,
            protocol=protocol,
            shear_rates=rates,
            collisions_per_particle=60,
            workers=1,
        )
        sim = Simulator(mix)
        res = sim.run(cfg)
        assert res.collisional_estimator == "rao-blackwell" and res.as_dict()["eta_c_estimator"] == "rao-blackwell"
        # the pinned estimates are those of the sampled P^c_xy (the default when they were recorded): the
        # same samples estimated with it
        outcomes = [ReplicaOutcome(a, r, 0.0, t) for a, tables in res.samples for r, t in enumerate(tables)]
        sampled = sim.estimate(res.config, outcomes, collisional="sampled")
        assert sampled.as_dict()["eta_c_estimator"] == "sampled"
        # the sample tables are bitwise by construction (test above); the estimates pass through numpy's
        # reductions and FFTs, whose last digits depend on the CPU's SIMD paths: equal to 1e-12
        for q, (value, err) in expected[protocol].items():
            got = [sampled.estimates[q].value, sampled.estimates[q].err]
            assert got == pytest.approx([value, err], rel=1e-12, abs=0.0, nan_ok=True), q
        assert list(sampled.warnings) == expected[protocol + "_warnings"]
        # the binary's per-species temperatures and kinetic parts are estimated besides
        t1, t2 = res.estimates["temperature_1"].value, res.estimates["temperature_2"].value
        # a ratio of two time averages against the time average of the ratio: they differ by
        # less than the ratio's standard error (0.15 % and 0.56 % here, errors 1.2 % and 2.8 %)
        ratio = res.estimates["temperature_ratio"]
        assert abs(t1 / t2 - ratio.value) <= ratio.err
        k1, k2 = res.estimates["eta_k_1"].value, res.estimates["eta_k_2"].value
        assert k1 + k2 == pytest.approx(res.estimates["eta_k"].value, rel=1e-12)
        assert set(res.estimates) - set(expected[protocol]) == {"temperature_1", "temperature_2", "eta_k_1", "eta_k_2"}
