"""The three records of one run pinned byte for byte: a sweep point's definition (``Point.as_dict``, the
``point`` entry of the store's point.json), its identity (``RunIdentity.store_record``, the ``canonical``
entry, which the store key hashes) and a checkpoint's metadata (``RunIdentity.checkpoint_record`` of the
resolved run), for the points of :mod:`tests.sweep.test_pinned_identity`.

The digests were recorded before the records were derived from one declaration.
"""

import hashlib
import json

import pytest

from kinmix.esmc import Simulator
from kinmix.esmc.identity import RunIdentity

from .test_pinned_identity import CONFIGS, MIXTURES, PINNED, Point

DIGESTS = {
    "binary-0-0": "1eff835c81a0615eebce85576b71a9c32d74ced7041e9b8e9820767abaa181a9",
    "binary-0-1": "d2b02966a70517cd1713589a49b78b0f795fbf1be82262af78e27bd955b86195",
    "binary-1-0": "c208de6223715d6ad47017bf10b00d789730f2c4ca5e17c6fca817e59b3589f5",
    "binary-1-1": "314a5d718d7f0d7bb906b913c6a4404a484930c517e6c22552946019f7943ff2",
    "binary-2-0": "763614307b37b5dbb9d913321d94d7682c37b0ea6363850125a50f3ac603d497",
    "binary-2-1": "9df8d2a0153dad5db7a94f5b6e8384d5747a6fb4f7e0346b18287c59c2548441",
    "disks-0-0": "bf12f593a36f80b7a63ede4894adb75750a696fdf378a7fa18cd71dbf2603723",
    "disks-0-1": "d1c9f802180e02ab36a399056836b3ef9016524ee360b0dd1fb51f75372c131e",
    "disks-1-0": "2163a6ed547e348e5603dc6408163d7caa4e61a03f0387e1a2f92ae738fb1452",
    "disks-1-1": "eb240634a5a5d85727eaf237846cc8929df7fe8a9062c6b2bd56557c246b8b24",
    "disks-2-0": "e17f4dab17f4e9cefbc33570d97db1764c77b633917e5754c5438ddc30e771ef",
    "disks-2-1": "6e0c957c7855b6ddddf229691c9461b7e392ca03972c380d4cea19108f3a2e0b",
    "ternary-0-0": "e8278323d75ab910e083cea13590fdedf0fa179d788f474cab511e9c31aa162f",
    "ternary-0-1": "72aeb549838445f118f8504a07cee2824adaac5266e09ff81ddb2417da38103a",
    "ternary-1-0": "df83e4ad5199701018440e0d11309832fded453cee0570bc7891f14e519c0eaa",
    "ternary-1-1": "3df750f56836e831f553206bc1b46a8b88c3f687c2607e9066f63954a754e3a0",
    "ternary-2-0": "35c7af99058673b8f1981b45ea0f0bdc2ec069d6a887cf64c1e3fceee9b4968f",
    "ternary-2-1": "126711902e2aa941a9d46e99903bd8323d0855e49dd46b09fbd0ba78153be3b1",
}


@pytest.mark.parametrize("name", sorted(PINNED))
def test_the_records_of_a_run_are_as_pinned(name):
    mixture, config, theories = name.split("-")
    p = Point(mixture=MIXTURES[mixture], config=CONFIGS[int(config)], theories=("gdh",) if theories == "1" else ())
    resolved = RunIdentity(p.mixture, p.identity.chi, p.thermostat, Simulator(p.mixture).resolve(p.config), p.theories)
    records = [p.as_dict(), p.identity.store_record(), resolved.checkpoint_record(), resolved.store_record()]
    assert hashlib.sha256(json.dumps(records, indent=1).encode()).hexdigest() == DIGESTS[name]
