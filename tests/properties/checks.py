"""What the property tests share: the theories per dimension, the thermostats, a quiet
``evaluate`` and the closeness test."""

import warnings

import numpy as np
from hypothesis import strategies as st

from kinmix import PhysicsWarning, evaluate

THEORIES = {2: ["gdh", "maxwellian"], 3: ["gdh", "sm", "maxwellian"]}
THERMOSTATS = st.sampled_from(["gaussian", "free-cooling"])


def evaluate_quietly(mix, thermostat="gaussian"):
    """Every theory of ``mix.dim`` for ``mix``, without the freezing and PhysicsWarning warnings."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=r"phi above .* \(freezing", category=UserWarning)
        warnings.filterwarnings("ignore", category=PhysicsWarning)
        return evaluate(mix, THEORIES[mix.dim], thermostat=thermostat)


def close(a, b, *, rtol, scale=None, atol=0.0) -> bool:
    """|a - b| <= atol + rtol max(|a|, |b|, scale): a scale guards quantities that pass through
    zero; ``zeta*`` of an elastic mixture is 0 up to the rounding of the cancelling gains and
    losses of eq. (3.7), hence an ``atol`` there."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    bound = np.maximum(np.abs(a), np.abs(b))
    if scale is not None:
        bound = np.maximum(bound, scale)
    return bool(np.all(np.abs(a - b) <= atol + rtol * bound))
