"""Store keys and checkpoint metadata pinned: the points' identities as kinmix 0.2.0.dev0 recorded them.

``data/identities.json`` was written by the code before the package was reorganised into layers (and
checked equal after it): a binary, a ternary and a mixture of disks, each with a steady, a transient and a
target-error configuration, with and without reported theories.  A changed key would orphan every stored
result; a changed checkpoint record would refuse every checkpoint.  Both are plain JSON of the run's
settings, bitwise by construction, so they compare exactly.
"""

import json
from pathlib import Path

import pytest

from kinmix import Mixture
from kinmix.esmc import RunConfig
from kinmix.sweep import Point

PINNED = json.loads((Path(__file__).parent / "data" / "identities.json").read_text())
MIXTURES = {
    "binary": Mixture.from_ratios(x1=0.3, mass_ratio=4.0, diameter_ratio=1.5, phi=0.2, alpha=0.8),
    "ternary": Mixture.from_species([(0.2, 1.0, 1.0), (0.3, 3.0, 1.5), (0.5, 0.5, 0.7)], phi=0.15, alpha=0.9),
    "disks": Mixture.from_ratios(x1=0.5, mass_ratio=0.1, diameter_ratio=2.0, phi=0.3, alpha=0.6, dim=2),
}
CONFIGS = [
    RunConfig(particles=4000, replicas=2, seed=3, shear_rates=(0.1, 0.2), collisions_per_particle=200),
    RunConfig(
        particles=2000, replicas=3, seed=5, protocol="transient", shear_rates=(0.3,), collisions_per_particle=100
    ),
    RunConfig(particles=8000, replicas=4, seed=7, target_error=0.02),
]


@pytest.mark.parametrize("name", sorted(PINNED))
def test_store_key_and_checkpoint_record_are_as_pinned(name):
    mixture, config, theories = name.split("-")
    point = Point(mixture=MIXTURES[mixture], config=CONFIGS[int(config)], theories=("gdh",) if theories == "1" else ())
    key, record = PINNED[name]
    assert point.key == key
    assert json.loads(json.dumps(point.identity.checkpoint_record())) == record
