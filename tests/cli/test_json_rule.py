"""The one NaN rule of kinmix's JSON: every file a user reads writes a non-finite number as ``null``; kinmix's
own records (the sweep store, checkpoints, store keys) are the one exception and keep it."""

import json
import math

import numpy as np

from kinmix import outputs


def test_user_files_write_non_finite_numbers_as_null():
    payload = {"a": np.float64("nan"), "b": [1.0, math.inf, np.array([2.0, -np.inf])], 3: (np.int64(4),)}
    assert outputs.json_ready(payload) == {"a": None, "b": [1.0, None, [2.0, None]], "3": [4]}
    assert json.loads(outputs.json_bytes(payload)) == outputs.json_ready(payload)
    assert outputs.json_bytes({"x": 1.5}, indent=2) == b'{\n  "x": 1.5\n}\n'


def test_the_records_of_the_store_keep_non_finite_numbers_as_written():
    record = {"err": np.float64("nan"), "rates": (0.1, np.float64(0.2)), "inf": [math.inf]}
    assert outputs.plain(record)["rates"] == [0.1, 0.2]
    text = outputs.record_text(record, sort_keys=True)
    assert text == '{"err": NaN, "inf": [Infinity], "rates": [0.1, 0.2]}'
    back = json.loads(text)
    assert math.isnan(back["err"]) and back["inf"] == [math.inf]
    # the store key's text: what json.dumps wrote before, byte for byte
    plain = {"b": [1, 2.5], "a": {"c": None}}
    assert outputs.record_text(plain, sort_keys=True, separators=(",", ":")) == json.dumps(
        plain, sort_keys=True, separators=(",", ":")
    )
