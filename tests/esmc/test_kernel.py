"""Tests of the ESMC numerical core: generator, optimised kernel, slow reference.

* the jitted xoshiro256++ against a plain integer implementation;
* the lazy-frame kernel against the eager reference (identical trajectories to
  round-off), d = 2 and 3, two species and three (unequal masses, sizes, alphas);
* folding, incremental moments, status codes, thread independence;
* seeded statistical checks at equilibrium (a = 0, alpha = 1), with each collision majorant:
  the collision frequencies and the collisional pressure of eq. (3.11) (errata items 2 and 6).
"""

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from numba import njit

from kinmix.esmc import kernel as K
from kinmix.esmc.reference import reference_run_steps
from kinmix.esmc.rng import PyXoshiro256pp, next_double, next_u64, seed_states

from .species_arrays import TERNARY, species_params

M64 = (1 << 64) - 1
_ACC2 = K.acc_slots(2)  # a binary's accumulator layout


# --------------------------------------------------------------------------- rng
def _xoshiro_ints(state, n):
    """Textbook xoshiro256++ on Python integers (independent of kinmix)."""
    s = [int(x) for x in state]

    def rotl(x, k):
        return ((x << k) | (x >> (64 - k))) & M64

    out = []
    for _ in range(n):
        out.append((rotl((s[0] + s[3]) & M64, 23) + s[0]) & M64)
        t = (s[1] << 17) & M64
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
    return out, s


@njit
def _draw_u64(state, n):
    out = np.empty(n, dtype=np.uint64)
    for i in range(n):
        out[i] = next_u64(state)
    return out


@njit
def _draw_double(state, n):
    out = np.empty(n, dtype=np.float64)
    for i in range(n):
        out[i] = next_double(state)
    return out


def test_rng_matches_integer_implementation():
    st = seed_states(np.random.SeedSequence(2024), 3)
    assert st.shape == (3, 4) and st.dtype == np.uint64
    assert np.all(st.any(axis=1)) and len({tuple(r) for r in st}) == 3
    for row in st:
        expect, final = _xoshiro_ints(row, 1000)
        s = row.copy()
        got = _draw_u64(s, 1000)
        assert [int(x) for x in got] == expect
        assert [int(x) for x in s] == final
        # doubles: top 53 bits
        s = row.copy()
        d = _draw_double(s, 1000)
        assert np.array_equal(d, np.array([(x >> 11) * 2.0**-53 for x in expect]))
        assert d.min() >= 0.0 and d.max() < 1.0
        # pure-Python port and the Python-callable jitted functions
        py = PyXoshiro256pp(row)
        assert [py.next_u64() for _ in range(1000)] == expect
        assert [int(x) for x in py.to_array()] == final
        s = row.copy()
        assert int(next_u64(s)) == expect[0]
    # reproducible from the same seed
    assert np.array_equal(seed_states(np.random.SeedSequence(2024), 3), st)


def test_sincos2pi_accuracy():
    @njit
    def err(us):
        e = 0.0
        for u in us:
            c, s = K.sincos2pi(u)
            e = max(e, abs(c - math.cos(2.0 * math.pi * u)), abs(s - math.sin(2.0 * math.pi * u)))
        return e

    us = np.concatenate([np.random.default_rng(0).random(200000), np.arange(16) / 16.0, [1.0 - 2.0**-53]])
    assert err(us) < 2e-15


# ----------------------------------------------------------- kernel vs reference
def _params(d, n0, n1, chi=(1.3, 1.5, 1.8), alpha=(0.8, 0.7, 0.9), sig=(1.0, 1.5), masses=(1.0, 3.0), n=0.1):
    return species_params(d, (n0, n1), masses, sig, chi, alpha, n)


CASES = [
    # d, counts, a, dt, nsteps, (w_loss, w_heat), alpha
    (3, (150, 250), 0.5, 0.05, 200, (1.0, 0.0), (0.8, 0.7, 0.9)),
    (3, (120, 200), 0.3, 0.25, 60, (1.0, 1.0), (0.6, 0.75, 0.9)),  # several blocks/pair
    (2, (150, 250), 0.5, 0.05, 200, (1.0, 0.0), (0.8, 0.7, 0.9)),
    (2, (200, 120), 0.2, 0.1, 300, (1.0, 1.0), (0.7, 0.5, 0.95)),
    (3, (200, 200), 0.0, 0.1, 120, (1.0, 0.0), (0.5, 0.5, 0.5)),  # a = 0: folds via c
    (3, (150, 100, 200), 0.5, 0.05, 200, (1.0, 0.0), None),  # ternaries
    (3, (90, 160, 120), 0.3, 0.25, 60, (1.0, 1.0), None),
    (2, (150, 100, 200), 0.4, 0.05, 200, (1.0, 1.0), None),
]


def _case_params(d, counts, alpha):
    if len(counts) == 2:
        return _params(d, *counts, alpha=alpha)
    return species_params(d, counts, **TERNARY, n=0.1 if d == 3 else 0.4)


def _assert_same_chain(st, V, kappa, rem, rng, acc_k, acc_r, s):
    """Kernel and reference made the same draws and decisions, and agree to round-off."""
    slots = K.acc_slots(s)
    assert np.array_equal(st.rng, rng)
    for slot in (slots.accepted, slots.candidates, slots.exceedances):
        assert np.array_equal(acc_k[slot : slot + s * s], acc_r[slot : slot + s * s])
    Vk = K.physical_velocities(st.v, st.frame)
    assert np.allclose(Vk, V, rtol=0, atol=1e-10 * np.abs(V).max())
    assert np.allclose(st.kappa, kappa, rtol=1e-12)
    assert np.allclose(st.remainder, rem, rtol=0, atol=1e-9)
    mask = np.ones(slots.size, bool)
    mask[K.ACC_FOLDS] = False
    scale = np.maximum(np.abs(acc_r), 1e-300)
    assert np.all(np.abs(acc_k - acc_r)[mask] <= 1e-10 * scale[mask] + 1e-14)


@pytest.mark.parametrize("d,counts,a,dt,nsteps,weights,alpha", CASES)
def test_kernel_matches_reference(d, counts, a, dt, nsteps, weights, alpha):
    s = len(counts)
    masses, sigma, n_dens, chi, alpha = _case_params(d, counts, alpha)
    st = K.init_state(counts, d, masses, 1.0, np.random.SeedSequence([d, *counts, 7]))
    V = K.physical_velocities(st.v, st.frame)
    kappa, rem, rng = st.kappa.copy(), st.remainder.copy(), st.rng.copy()
    args = (masses, sigma, n_dens, chi, alpha, a, dt, nsteps, weights[0], weights[1], 0.7, counts)
    acc_k = K.new_accumulators(s)
    acc_r = K.new_accumulators(s)
    assert K.run_steps(*st, *args, acc_k) == (K.STATUS_OK, nsteps)
    assert reference_run_steps(V, kappa, rem, rng, *args, acc_r) == (K.STATUS_OK, nsteps)
    slots = K.acc_slots(s)
    # at least ~10 collisions per particle, in every ordered pair
    accepted = acc_k[slots.accepted : slots.accepted + s * s]
    assert 2 * accepted.sum() > 10 * sum(counts) and accepted.min() > 0
    assert acc_k[K.ACC_FOLDS] >= 1  # the fold and the recentering were exercised
    _assert_same_chain(st, V, kappa, rem, rng, acc_k, acc_r, s)
    # the per-species kinetic tensors add up to the total
    pk_species = acc_k[slots.pk_species : slots.pk_species + 9 * s].reshape(s, 9).sum(axis=0)
    assert np.allclose(pk_species, acc_k[K.ACC_PK : K.ACC_PK + 9], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("d", [2, 3])
def test_kernel_matches_reference_with_repeated_particles_and_exceedances(d):
    """Few particles (a block's candidates share particles all the time, so the kernel's
    sub-blocks end early) and a majorant far too small (exceedances in every block)."""
    # (the dense disks amplify the round-off difference of kernel and reference ~1e5-fold
    # in 10 steps, and by ~20 steps a decision differs: d = 2 runs fewer steps)
    n0, n1, a, dt, nsteps = 12, 20, 0.4, 0.3, 40 if d == 3 else 8
    masses, sigma, n_dens, chi, alpha = _params(d, n0, n1, n=20.0)  # ~ BLOCK candidates a stage
    st = K.init_state((n0, n1), d, masses, 1.0, np.random.SeedSequence([d, 99]), kappa0=0.8)
    V = K.physical_velocities(st.v, st.frame)
    kappa, rem, rng = st.kappa.copy(), st.remainder.copy(), st.rng.copy()
    args = (masses, sigma, n_dens, chi, alpha, a, dt, nsteps, 1.0, 1.0, 0.7, (n0, n1))
    acc_k = K.new_accumulators()
    acc_r = K.new_accumulators()
    assert K.run_steps(*st, *args, acc_k) == (K.STATUS_OK, nsteps)
    assert reference_run_steps(V, kappa, rem, rng, *args, acc_r) == (K.STATUS_OK, nsteps)
    slots = K.acc_slots(2)
    assert acc_k[slots.exceedances : slots.exceedances + 4].sum() >= 20
    assert acc_k[slots.candidates : slots.candidates + 4].sum() >= 8 * nsteps * K.BLOCK
    _assert_same_chain(st, V, kappa, rem, rng, acc_k, acc_r, 2)


# ------------------------------------------------------------ frame and moments
def test_fold_keeps_physical_velocities():
    d, n0, n1 = 3, 300, 500
    masses, sigma, n_dens, chi, alpha = _params(d, n0, n1)
    st = K.init_state((n0, n1), d, masses, 1.0, 11)
    acc = K.new_accumulators()
    # a few steps: b = 0.3, c != 1, no fold yet
    assert (
        K.run_steps(*st, masses, sigma, n_dens, chi, alpha, 1.0, 0.05, 6, 1.0, 0.0, 0.7, (n0, n1), acc)[0]
        == K.STATUS_OK
    )
    assert acc[K.ACC_FOLDS] == 0 and st.frame[1] > 0.25 and st.frame[0] != 1.0
    V0 = K.physical_velocities(st.v, st.frame)
    v, frame, mom = st.v.copy(), st.frame.copy(), st.moments.copy()
    K.fold(v, frame, mom, masses, (n0, n1), recenter=False)
    assert np.array_equal(frame, [1.0, 0.0])
    assert np.allclose(v, V0, rtol=0, atol=1e-12 * np.abs(V0).max())
    assert np.allclose(mom, K.exact_moments(V0, masses, (n0, n1)), rtol=1e-12)
    # recentering removes only the (round-off) centre-of-mass velocity
    K.fold(st.v, st.frame, st.moments, masses, (n0, n1))
    assert np.allclose(st.v, V0, rtol=0, atol=1e-12 * np.abs(V0).max())
    mv = masses[0] * st.v[:n0].sum(0) + masses[1] * st.v[n0:].sum(0)
    assert np.abs(mv).max() < 1e-12 * np.abs(V0).max() * (n0 + n1)


@pytest.mark.parametrize("a,weights,nsteps", [(0.0, (0.0, 0.0), 400), (0.1, (1.0, 1.0), 80)])
def test_incremental_moments_match_exact(a, weights, nsteps):
    d, n0, n1 = 3, 2000, 3000
    masses, sigma, n_dens, chi, alpha = _params(d, n0, n1)
    st = K.init_state((n0, n1), d, masses, 1.0, 5)
    acc = K.new_accumulators()
    assert (
        K.run_steps(*st, masses, sigma, n_dens, chi, alpha, a, 0.06, nsteps, *weights, 0.7, (n0, n1), acc)[0]
        == K.STATUS_OK
    )
    assert acc[K.ACC_FOLDS] == 0  # all updates were incremental
    assert 2 * acc[_ACC2.accepted : _ACC2.accepted + 4].sum() > 5 * (n0 + n1)
    V = K.physical_velocities(st.v, st.frame)
    exact = K.exact_moments(V, masses, (n0, n1))
    lazy = K.physical_moments(st.moments, st.frame)
    assert np.allclose(lazy, exact, rtol=1e-9, atol=1e-9 * np.abs(exact).max())


def test_status_codes():
    d, n0, n1 = 3, 100, 100
    masses, sigma, n_dens, chi, alpha = _params(d, n0, n1)
    args = (masses, sigma, n_dens, chi, alpha, 0.1, 0.05)
    st = K.init_state((n0, n1), d, masses, 1.0, 3)
    st.v[7, 1] = np.nan
    st.moments[:] = K.exact_moments(st.v, masses, (n0, n1))
    assert K.run_steps(*st, *args, 5, 1.0, 0.0, 1.0, (n0, n1), K.new_accumulators()) == (K.STATUS_BAD_ENERGY, 0)
    st = K.init_state((n0, n1), d, masses, 1.0, 3)
    assert K.run_steps(*st, *args, 5, -1e6, 0.0, 1.0, (n0, n1), K.new_accumulators()) == (K.STATUS_BAD_TARGET, 0)
    st = K.init_state((n0, n1), d, masses, 1.0, 3)
    st.kappa[1, 0] = np.inf
    assert K.run_steps(*st, *args, 5, 1.0, 0.0, 1.0, (n0, n1), K.new_accumulators()) == (K.STATUS_BAD_CANDIDATES, 0)
    assert set(K.STATUS_NAMES) == {0, 1, 2, 3, 4}


def test_init_state():
    st = K.init_state((400, 600), 2, [2.0, 1.0], 1.5, 9)
    assert st.v.shape == (1000, 2) and st.rng.dtype == np.uint64 and st.rng.any()
    assert np.abs(st.v[:400].mean(0)).max() < 1e-14 and np.abs(st.v[400:].mean(0)).max() < 1e-14
    assert np.allclose(st.moments, K.exact_moments(st.v, [2.0, 1.0], (400, 600)))
    assert np.array_equal(st.kappa, np.full((2, 2), 5.0)) and not st.remainder.any()
    T = np.trace(st.moments, axis1=1, axis2=2) / (2 * np.array([400, 600]))
    assert np.allclose(T, 1.5, rtol=0.1)
    again = K.init_state((400, 600), 2, [2.0, 1.0], 1.5, 9)
    assert np.array_equal(again.v, st.v) and np.array_equal(again.rng, st.rng)


def test_threads_do_not_interfere():
    d, n0, n1 = 3, 3000, 3000
    masses, sigma, n_dens, chi, alpha = _params(d, n0, n1)
    seeds = np.random.SeedSequence(77).spawn(2)

    def run(seed):
        st = K.init_state((n0, n1), d, masses, 1.0, seed)
        acc = K.new_accumulators()
        K.run_steps(*st, masses, sigma, n_dens, chi, alpha, 0.2, 0.05, 60, 1.0, 1.0, 0.7, (n0, n1), acc)
        return st.v, acc

    serial = [run(s) for s in np.random.SeedSequence(77).spawn(2)]
    with ThreadPoolExecutor(2) as ex:
        threaded = list(ex.map(run, seeds))
    for (v1, a1), (v2, a2) in zip(serial, threaded):
        assert np.array_equal(v1, v2) and np.array_equal(a1, a2)


# ------------------------------------------------------- equilibrium statistics
EQ_N0, EQ_N1, EQ_REPLICAS, EQ_WARM, EQ_STEPS = 1600, 2400, 8, 100, 600


def _eq_params(d):
    # sigma1 != sigma2, unequal masses, arbitrary chi (the rate must carry chi_ij)
    return _params(
        d, EQ_N0, EQ_N1, chi=(1.3, 1.5, 1.8), alpha=(1.0, 1.0, 1.0), sig=(1.0, 1.6), masses=(1.0, 3.0), n=0.12
    )


@pytest.fixture(scope="module", params=[(d, m) for d in (2, 3) for m in K.MAJORANTS], ids=lambda p: f"d{p[0]}-{p[1]}")
def equilibrium_runs(request):
    """Equilibrium runs of each dimension, with each collision majorant (both must give the
    Enskog collision rates and pressure exactly: the acceptance is a rejection sampling)."""
    d, majorant = request.param
    masses, sigma, n_dens, chi, alpha = _eq_params(d)
    out = []
    # (the pair majorant's seeds as they always were; the classes' chain is another, with its own seeds)
    root = np.random.SeedSequence(31 + d) if majorant == "pair" else np.random.SeedSequence([31 + d, 1])
    for seed in root.spawn(EQ_REPLICAS):
        st = K.init_state((EQ_N0, EQ_N1), d, masses, 1.0, seed)
        args = (masses, sigma, n_dens, chi, alpha, 0.0, 0.05)
        K.run_steps(*st, *args, EQ_WARM, 0.0, 0.0, 0.0, (EQ_N0, EQ_N1), K.new_accumulators(), majorant=majorant)
        e0 = (
            0.5
            * np.trace(
                K.exact_moments(K.physical_velocities(st.v, st.frame), masses, (EQ_N0, EQ_N1)), axis1=1, axis2=2
            ).sum()
        )
        acc = K.new_accumulators()
        assert K.run_steps(*st, *args, EQ_STEPS, 0.0, 0.0, 0.0, (EQ_N0, EQ_N1), acc, majorant=majorant)[0] == 0
        e1 = (
            0.5
            * np.trace(
                K.exact_moments(K.physical_velocities(st.v, st.frame), masses, (EQ_N0, EQ_N1)), axis1=1, axis2=2
            ).sum()
        )
        out.append((acc, e0, e1))
    return d, out


def _mean_se(samples):
    samples = np.asarray(samples)
    return samples.mean(axis=0), samples.std(axis=0, ddof=1) / math.sqrt(len(samples))


def test_equilibrium_energy_conserved(equilibrium_runs):
    _, runs = equilibrium_runs
    for acc, e0, e1 in runs:
        assert abs(e1 - e0) <= 1e-10 * e0
        assert acc[K.ACC_LOSS] == 0.0
        assert 2 * acc[_ACC2.accepted : _ACC2.accepted + 4].sum() > 10 * (EQ_N0 + EQ_N1)


def test_equilibrium_collision_frequencies(equilibrium_runs):
    """nu_ij = n_j chi_ij sigma_ij^(d-1) B_d <|w|>, <|w|> of a Maxwellian at T."""
    d, runs = equilibrium_runs
    masses, sigma, n_dens, chi, _ = _eq_params(d)
    counts = (EQ_N0, EQ_N1)
    bd = K.hemisphere_flux(d)
    ratios = []
    for acc, e0, _ in runs:
        T = 2.0 * e0 / (d * (EQ_N0 + EQ_N1))  # conserved, and T_i = T at equilibrium
        A = acc[_ACC2.accepted : _ACC2.accepted + 4].reshape(2, 2)
        ratio = np.empty((2, 2))
        for i in range(2):
            for j in range(2):
                m_red = masses[i] * masses[j] / (masses[i] + masses[j])
                mean_w = math.sqrt(8.0 * T / (math.pi * m_red)) if d == 3 else math.sqrt(math.pi * T / (2.0 * m_red))
                expected = n_dens[j] * chi[i, j] * sigma[i, j] ** (d - 1) * bd * mean_w
                # collisions of one i particle with j particles per unit time; pair (i, j)
                # and pair (j, i) both produce i-j collisions
                measured = (A[i, j] + A[j, i]) / (counts[i] * acc[K.ACC_TIME])
                ratio[i, j] = measured / expected
        ratios.append(ratio)
    mean, se = _mean_se(ratios)
    assert np.all(se < 0.01)
    assert np.all(np.abs(mean - 1.0) < 3.0 * se), (mean - 1.0, se)


def test_equilibrium_collisional_pressure(equilibrium_runs):
    """p_c/(nT) of eq. (3.11) at alpha = 1, T_i = T: (pi^(d/2)/(d Gamma(d/2)))
    sum_ij sigma_ij^d chi_ij x_i n_j mu_ji (1 + alpha_ij), mu_ji = m_j/(m_i + m_j)."""
    d, runs = equilibrium_runs
    masses, sigma, n_dens, chi, alpha = _eq_params(d)
    x = np.array([EQ_N0, EQ_N1]) / (EQ_N0 + EQ_N1)
    pref = math.pi ** (d / 2) / (d * math.gamma(d / 2))
    expected = pref * sum(
        sigma[i, j] ** d * chi[i, j] * x[i] * n_dens[j] * masses[j] / (masses[i] + masses[j]) * (1.0 + alpha[i, j])
        for i in range(2)
        for j in range(2)
    )
    pc = []
    pk = []
    for acc, _, _ in runs:
        P = acc[K.ACC_PC : K.ACC_PC + 9].reshape(3, 3)[:d, :d] / acc[K.ACC_TIME]
        pc.append(np.trace(P) / d)
        pk.append(np.trace(acc[K.ACC_PK : K.ACC_PK + 9].reshape(3, 3)) / (d * acc[K.ACC_TIME]))
    mean, se = _mean_se(pc)
    assert se < 0.01 * mean
    assert abs(mean - expected) < 3.0 * se, (mean / expected - 1, se / mean)
    assert np.allclose(pk, 1.0, rtol=1e-12)  # P^k/(nT) has trace d by definition of T
