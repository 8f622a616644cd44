"""A large array of mixtures of more than two species is evaluated block by block
(:data:`kinmix.theory.evaluation.BLOCK`): the results, the warnings and the errors are those of one call."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from kinmix import ConvergenceError, PhysicsWarning, PointsWarning, evaluate
from kinmix.theory import cooling
from kinmix.theory import evaluation as theory
from kinmix.theory.interfaces import KineticTheory
from kinmix_plugins.gdh import GDH
from support import random_species_mixtures


def mixtures(n, seed, phi_max=0.52):
    """Dense, very inelastic mixtures of 4 species, masses over six decades, in the shape (10, n/10);
    above the freezing point (0.494) with ``phi_max`` above it, where the contact values warn."""
    return random_species_mixtures(
        n, 4, seed=seed, masses=(-3, 3), alpha=(0.05, 0.3), phi=(0.3, phi_max), shape=(10, n // 10)
    )


def _results(mix, monkeypatch, block):
    monkeypatch.setattr(theory, "BLOCK", block)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        results = evaluate(mix, ["gdh", "sm", "maxwellian"], thermostat="free-cooling")
    return results, [(w.category, str(w.message)) for w in seen]


def test_blocks_give_bitwise_the_results_and_the_warnings_of_one_call(monkeypatch):
    """300 mixtures of shape (10, 30) in blocks of 64 (the last one short): every field bitwise equal,
    and each warning once, its count that of the whole array."""
    mix = mixtures(300, seed=4)
    whole, whole_warnings = _results(mix, monkeypatch, 10**9)
    blocked, blocked_warnings = _results(mix, monkeypatch, 64)
    for a, b in zip(whole, blocked):
        assert a.theory == b.theory
        for field in theory.RESULT_FIELDS:
            got, want = np.asarray(getattr(b, field)), np.asarray(getattr(a, field))
            assert got.shape == want.shape and np.array_equal(got, want, equal_nan=True), field
    assert whole_warnings, "the test needs a warning to compare"
    assert sorted(blocked_warnings) == sorted(whole_warnings)


class _Counting(KineticTheory):
    """GDH, warning once about the points with phi above 0.4 (a count) and once plainly."""

    name = "counting"

    def evaluate(self, state):
        high = int(np.count_nonzero(np.asarray(state.mixture.phi) > 0.4))
        if high:
            warnings.warn(PointsWarning("phi above 0.4 at {count} point(s)", high), stacklevel=2)
        warnings.warn("a plain remark", PhysicsWarning, stacklevel=2)
        return GDH().evaluate(state)


def test_the_warnings_of_the_blocks_come_once_with_their_counts_summed(monkeypatch):
    mix = mixtures(300, seed=6, phi_max=0.49)  # no freezing warning: the test theory's alone
    want = int(np.count_nonzero(np.asarray(mix.phi) > 0.4))
    for block in (10**9, 64):
        monkeypatch.setattr(theory, "BLOCK", block)
        with warnings.catch_warnings(record=True) as seen:
            warnings.simplefilter("always")
            evaluate(mix, [_Counting()])
        messages = sorted(str(w.message) for w in seen)
        assert messages == ["a plain remark", f"phi above 0.4 at {want} point(s)"], (block, messages)
        counted = [w.message for w in seen if isinstance(w.message, PointsWarning)]
        assert counted[0].count == want


def test_a_mixture_no_block_can_solve_is_counted_over_every_block(monkeypatch):
    mix = mixtures(300, seed=5)
    monkeypatch.setattr(cooling, "_MAX_NEWTON", 1)
    monkeypatch.setattr(theory, "BLOCK", 64)
    with pytest.raises(ConvergenceError, match="did not converge for 300 mixture") as info:
        evaluate(mix, ["gdh"])
    assert info.value.count == 300 and isinstance(info.value, ArithmeticError)


def test_points_warning_formats_its_count():
    w = PointsWarning("negative at {count} point(s)", 7)
    assert str(w) == "negative at 7 point(s)" and w.count == 7 and w.template == "negative at {count} point(s)"
