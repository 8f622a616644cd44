"""The ESMC kernel and replica layer for more than two species, driven by kernel arrays.

* equilibrium (alpha = 1, a = 0) of a ternary: the collisional pressure of eq. (3.11)
  summed over the s^2 pairs, with BMCSL contact values (d = 3) and arbitrary ones
  (d = 2), to 0.2 %; the pair collision frequencies;
* a ternary whose species 2 and 3 are identical reproduces the binary it splits, in
  the steady sheared state (eta*, eta_k*, eta_c*, zeta*, the partial temperatures);
* a ternary's sample table through the estimators (per-species temperatures and
  kinetic parts with errors), its checkpoint and its stored outcome;
* the simulator's sweep path for a ternary that it sees only through the derived
  species and pair arrays.
"""

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from kinmix.errors import ParameterError
from kinmix.esmc import checkpoint
from kinmix.esmc import kernel as K
from kinmix.esmc import replica as R
from kinmix.esmc import schema as S
from kinmix.esmc.estimate import FOLLOWED, followed, quantities, species_quantities, steady, transient_fit

from .species_arrays import TERNARY, pair_matrix, species_params


def bmcsl_chi(n_dens, diameters):
    """Boublik-Mansoori-Carnahan-Starling-Leland contact values of hard spheres:
    ``chi_ij = 1/(1 - xi3) + 3 xi2 h_ij/(1 - xi3)^2 + 2 xi2^2 h_ij^2/(1 - xi3)^3``,
    ``h_ij = sigma_i sigma_j/(sigma_i + sigma_j)``, ``xi_k = (pi/6) sum_i n_i sigma_i^k``."""
    xi2 = math.pi / 6 * float(np.sum(n_dens * diameters**2))
    xi3 = math.pi / 6 * float(np.sum(n_dens * diameters**3))
    h = diameters[:, None] * diameters[None, :] / (diameters[:, None] + diameters[None, :])
    return 1 / (1 - xi3) + 3 * xi2 * h / (1 - xi3) ** 2 + 2 * xi2**2 * h**2 / (1 - xi3) ** 3


def collisional_pressure(d, x, n_dens, sigma, chi, masses, alpha):
    """``p_c/(n T)`` of eq. (3.11) with ``T_i = T``, summed over the species pairs:
    ``(pi^(d/2)/(d Gamma(d/2))) sum_ij x_i n_j sigma_ij^d chi_ij mu_ji (1 + alpha_ij)``,
    ``mu_ji = m_j/(m_i + m_j)``."""
    s = len(x)
    pref = math.pi ** (d / 2) / (d * math.gamma(d / 2))
    mu = masses[None, :] / (masses[:, None] + masses[None, :])
    pairs = [(i, j) for i in range(s) for j in range(s)]
    return pref * sum(x[i] * n_dens[j] * sigma[i, j] ** d * chi[i, j] * mu[i, j] * (1 + alpha[i, j]) for i, j in pairs)


# --------------------------------------------------------------- equilibrium
EQ_COUNTS = (6000, 8000, 6000)
EQ_REPLICAS, EQ_WARM, EQ_STEPS = 4, 50, 1500


def _eq_params(d):
    """The ternary of TERNARY at alpha = 1: BMCSL at phi = 0.2 (d = 3), or fixed chi_ij (d = 2)."""
    counts = np.array(EQ_COUNTS)
    x = counts / counts.sum()
    sig = np.array(TERNARY["sig"])
    if d == 3:
        n = 0.2 / (math.pi / 6 * float(np.sum(x * sig**3)))
        masses, sigma, n_dens, _, _ = species_params(d, EQ_COUNTS, **TERNARY, n=n)
        chi = bmcsl_chi(n_dens, sig)
    else:
        masses, sigma, n_dens, chi, _ = species_params(d, EQ_COUNTS, **TERNARY, n=0.4)
    return x, masses, sigma, n_dens, chi, np.ones((3, 3))


def _equilibrium_runs(d):
    """``EQ_REPLICAS`` elastic runs at rest: each run's accumulators and final temperature."""
    _, masses, sigma, n_dens, chi, alpha = _eq_params(d)
    args = (masses, sigma, n_dens, chi, alpha, 0.0, 0.05)

    def one(seed):
        st = K.init_state(EQ_COUNTS, d, masses, 1.0, seed)
        K.run_steps(*st, *args, EQ_WARM, 0.0, 0.0, 0.0, EQ_COUNTS, K.new_accumulators(3))
        acc = K.new_accumulators(3)
        assert K.run_steps(*st, *args, EQ_STEPS, 0.0, 0.0, 0.0, EQ_COUNTS, acc)[0] == K.STATUS_OK
        T = np.trace(K.physical_moments(st.moments, st.frame), axis1=1, axis2=2).sum() / (d * sum(EQ_COUNTS))
        return acc, T

    with ThreadPoolExecutor(2) as pool:
        return list(pool.map(one, np.random.SeedSequence(50 + d).spawn(EQ_REPLICAS)))


@pytest.fixture(scope="module", params=[3, 2])
def equilibrium_runs(request):
    return request.param, _equilibrium_runs(request.param)


def _mean_se(samples):
    samples = np.asarray(samples)
    return samples.mean(axis=0), samples.std(axis=0, ddof=1) / math.sqrt(len(samples))


@pytest.mark.slow
def test_ternary_equilibrium_collisional_pressure(equilibrium_runs):
    """Eq. (3.11) for s = 3 at alpha = 1 to 0.2 %: the exact pressure identity of the
    Enskog operator holds for whatever chi_ij it is given."""
    d, runs = equilibrium_runs
    x, masses, sigma, n_dens, chi, alpha = _eq_params(d)
    expected = collisional_pressure(d, x, n_dens, sigma, chi, masses, alpha)
    pc = [np.trace(acc[K.ACC_PC : K.ACC_PC + 9].reshape(3, 3)[:d, :d]) / (d * acc[K.ACC_TIME]) for acc, _ in runs]
    mean, se = _mean_se(pc)
    rel = mean / expected - 1
    assert se < 0.0007 * expected  # three errors below 0.2 %
    assert abs(rel) < 0.002 and abs(rel) < 3.0 * se / expected, (rel, se / expected)


@pytest.mark.slow
def test_ternary_equilibrium_collision_frequencies(equilibrium_runs):
    """nu_ij = n_j chi_ij sigma_ij^(d-1) B_d <|w_ij|> for each of the nine ordered pairs."""
    d, runs = equilibrium_runs
    _, masses, sigma, n_dens, chi, _ = _eq_params(d)
    slots = K.acc_slots(3)
    bd = K.hemisphere_flux(d)
    ratios = []
    for acc, T in runs:
        A = acc[slots.accepted : slots.accepted + 9].reshape(3, 3)
        m_red = masses[:, None] * masses[None, :] / (masses[:, None] + masses[None, :])
        mean_w = np.sqrt(8.0 * T / (math.pi * m_red)) if d == 3 else np.sqrt(math.pi * T / (2.0 * m_red))
        expected = n_dens[None, :] * chi * sigma ** (d - 1) * bd * mean_w
        # pairs (i, j) and (j, i) both produce i-j collisions
        measured = (A + A.T) / (np.array(EQ_COUNTS)[:, None] * acc[K.ACC_TIME])
        ratios.append(measured / expected)
    mean, se = _mean_se(ratios)
    assert np.all(se < 0.005)
    assert np.all(np.abs(mean - 1.0) < 3.0 * se + 1e-3), (mean - 1.0, se)


# --------------------------------------------- a binary split in two species
SPLIT_D, SPLIT_ASTAR, SPLIT_REPLICAS, SPLIT_CPP = 3, 0.3, 4, 1000.0


def _sheared_params(x, masses, diameters, counts, alpha=0.8, phi=0.15, chi=1.3):
    """Kernel parameters at volume fraction ``phi`` (spheres), common alpha and chi;
    ``nu_coef`` of eq. (5.1.2) from species 1 and 2."""
    x, masses, diameters = (np.asarray(v, dtype=float) for v in (x, masses, diameters))
    s = len(x)
    n = phi / (math.pi / 6 * float(np.sum(x * diameters**3)))
    sigma = 0.5 * (diameters[:, None] + diameters[None, :])
    m12 = masses[0] * masses[1] / (masses[0] + masses[1])
    nu_coef = math.sqrt(math.pi) * n * sigma[0, 1] ** 2 * math.sqrt(2.0 / m12)
    return R.KernelParams(
        dim=SPLIT_D,
        masses=masses,
        sigma=sigma,
        densities=x * n,
        chi=np.full((s, s), chi),
        alpha=np.full((s, s), alpha),
        nu_coef=nu_coef,
        counts=counts,
    )


def _steady_tables(params, astar, replicas, cpp, seed):
    """Sample tables of ``replicas`` steady runs (total energy held) at ``astar``."""

    def one(r):
        st = K.init_state(params.counts, params.dim, params.masses, 1.0, np.random.SeedSequence(seed, spawn_key=(r,)))
        rep = R.Replica(params=params, state=st, shear_rate=astar * params.nu_coef, weights=(1.0, 1.0), astar=astar)
        rep.advance(cpp, 0.02, 0.5)
        return rep.sample_table()

    with ThreadPoolExecutor(2) as pool:
        return list(pool.map(one, range(replicas)))


def _agree(a, b, rel_err_max):
    """``a`` and ``b`` agree within three combined errors, which are small (relative)."""
    err = math.hypot(a.err, b.err)
    assert err < rel_err_max * abs(a.value), (a, b)
    assert abs(a.value - b.value) < 3.0 * err, (a, b)


def _agree_merged(a, b, c, rel_err_max):
    """``a`` and ``b + c`` agree within three combined errors; ``b`` and ``c`` come from one run,
    so their errors add (their correlation is not known)."""
    err = math.hypot(a.err, b.err + c.err)
    assert err < rel_err_max * abs(a.value), (a, b, c)
    assert abs(a.value - (b.value + c.value)) < 3.0 * err, (a, b, c)


@pytest.mark.slow
def test_ternary_with_two_identical_species_matches_the_binary():
    binary = _sheared_params([0.5, 0.5], [1.0, 4.0], [1.0, 1.4], (2000, 2000))
    ternary = _sheared_params([0.5, 0.25, 0.25], [1.0, 4.0, 4.0], [1.0, 1.4, 1.4], (2000, 1000, 1000))
    b = steady(_steady_tables(binary, SPLIT_ASTAR, SPLIT_REPLICAS, SPLIT_CPP, 1), SPLIT_D)
    t = steady(_steady_tables(ternary, SPLIT_ASTAR, SPLIT_REPLICAS, SPLIT_CPP, 2), SPLIT_D)
    assert not b.warnings and not t.warnings
    be, te = b.estimates, t.estimates
    # three combined errors stay below ~1 % for the viscosities, ~0.4 % for the rest
    for q in ("eta", "eta_k", "eta_c"):
        _agree(be[q], te[q], 0.004)
    for q in ("zeta", "temperature_ratio", "temperature_1"):
        _agree(be[q], te[q], 0.0015)
    # the merged species: each half has the binary species' temperature ...
    _agree(be["temperature_2"], te["temperature_2"], 0.0015)
    _agree(be["temperature_2"], te["temperature_3"], 0.0015)
    # ... and half its kinetic part; the kinetic parts add up to eta_k
    _agree(te["eta_k_2"], te["eta_k_3"], 0.01)
    total = sum(te[f"eta_k_{i}"].value for i in (1, 2, 3))
    assert total == pytest.approx(te["eta_k"].value, rel=1e-9)
    # the binary's own kinetic parts: species 1 as the ternary's, species 2 as its two halves
    _agree(be["eta_k_1"], te["eta_k_1"], 0.01)
    _agree_merged(be["eta_k_2"], te["eta_k_2"], te["eta_k_3"], 0.01)
    assert be["eta_k_1"].value + be["eta_k_2"].value == pytest.approx(be["eta_k"].value, rel=1e-9)
    assert set(te) == set(quantities(3)) and set(be) == set(quantities(2))


# ------------------------------------------------ estimates, checkpoints, outcomes
def _ternary_replica(dim=3, astar=0.3, weights=(1.0, 1.0), seed=9):
    counts = (120, 200, 160)
    masses, sigma, n_dens, chi, alpha = species_params(dim, counts, **TERNARY, n=0.1 if dim == 3 else 0.4)
    params = R.KernelParams(
        dim=dim, masses=masses, sigma=sigma, densities=n_dens, chi=chi, alpha=alpha, nu_coef=0.7, counts=counts
    )
    state = K.init_state(counts, dim, masses, 1.0, seed)
    return R.Replica(params=params, state=state, shear_rate=astar * 0.7, weights=weights, astar=astar)


def test_ternary_estimates_have_per_species_quantities_with_errors():
    tables = []
    for seed in (1, 2):
        rep = _ternary_replica(seed=seed)
        rep.advance(80.0, 0.02, 0.5)
        tables.append(rep.sample_table())
    assert R.table_species(tables[0]) == 3 and tables[0].shape[1] == len(R.columns(3))
    est = steady(tables, 3).estimates
    assert species_quantities(3) == (
        "temperature_1",
        "temperature_2",
        "temperature_3",
        "eta_k_1",
        "eta_k_2",
        "eta_k_3",
    )
    # the warm-up follows species 3 too; a binary's is unchanged
    assert followed(3) == FOLLOWED + ("temperature_3",) and followed(2) == FOLLOWED
    for q in quantities(3):
        assert est[q].value is not None and math.isfinite(est[q].value), q
        assert est[q].err is not None and est[q].err > 0, q
    x = np.array([120, 200, 160]) / 480
    assert sum(x[i] * est[f"temperature_{i + 1}"].value for i in range(3)) == pytest.approx(1.0, rel=1e-9)
    # the transient fit reads the same columns
    assert transient_fit(tables[0], 3, "eta_k_2") is not None
    assert transient_fit(tables[0], 3, "eta_k_1") != transient_fit(tables[0], 3, "eta_k_2")


def test_ternary_checkpoint_and_outcome_round_trip(tmp_path):
    """Saved and restored part-way, a ternary replica goes on bit for bit as one never
    interrupted; its outcome arrays load back unchanged."""
    whole = _ternary_replica()
    whole.advance(12.0, 0.02, 0.5)
    part = _ternary_replica()
    part.advance(5.0, 0.02, 0.5)
    path = tmp_path / "ternary.npz"
    checkpoint.save(path, {"run": "ternary"}, [part])
    restored = checkpoint.load(path, {"run": "ternary"}, [_ternary_replica()])[0]
    assert (restored.candidates, restored.exceedances) == (part.candidates, part.exceedances)
    restored.advance(12.0, 0.02, 0.5)
    assert np.array_equal(restored.sample_table(), whole.sample_table())
    for name in K.ReplicaState._fields:
        assert np.array_equal(getattr(restored.state, name), getattr(whole.state, name)), name
    done = R.outcome(whole)
    again = R.ReplicaOutcome.from_arrays(done.as_arrays(prefix="r0_"), prefix="r0_")
    assert np.array_equal(again.samples, done.samples) and again.accepted == done.accepted


def test_sample_columns():
    assert S.sample_columns(2) == R.COLUMNS and len(R.COLUMNS) == 21
    assert R.COLUMNS[12:14] == ("t1", "t2") and R.COLUMNS[-3:] == ("pk_xy_1", "pk_xy_2", "pc_xy_rb")
    # an old binary table: the first 18, read by its width
    assert S.LEGACY_BINARY_COLUMNS == R.COLUMNS[:18] and S.species_of_columns(18) == 2
    assert S.columns_of_width(18) == S.LEGACY_BINARY_COLUMNS and S.columns_of_width(21) == R.COLUMNS
    # a table written before pc_xy_rb: all but the last, read by its (even) width
    assert S.columns_of_width(20) == S.columns_without_rb(2) == R.COLUMNS[:20] and S.species_of_columns(20) == 2
    five = S.sample_columns(5)
    assert five[12:17] == ("t1", "t2", "t3", "t4", "t5")
    assert five[-6:] == tuple(f"pk_xy_{i}" for i in range(1, 6)) + ("pc_xy_rb",)
    assert S.columns_of_width(len(five) - 1) == five[:-1] and S.species_of_columns(len(five) - 1) == 5
    # the shared columns sit where the binary has them
    for name in R.COLUMNS[:12]:
        assert five.index(name) == R.COL[name]
    for s in (2, 3, 4, 5, 10):
        assert S.species_of_columns(len(S.sample_columns(s))) == s
    for ncols in (15, 16, 17, 19):
        with pytest.raises(ValueError):
            S.species_of_columns(ncols)
    # the pair blocks of the accumulators do not overlap
    slots = K.acc_slots(4)
    assert slots.pk_species - slots.ts == 4 and slots.accepted - slots.pk_species == 36
    assert slots.pc_rb - slots.exceedances == 16 and slots.injected - slots.pc_rb == 1
    assert slots.size - slots.injected == 4
    assert np.array_equal(pair_matrix((1, 2, 3), 2), [[1, 2], [2, 3]])


class _FixedChi:
    """Contact values given, not computed (BMCSL of the mixture)."""

    name = "fixed"

    def chi(self, mixture):
        return bmcsl_chi(mixture.x * mixture.number_density, mixture.diameters)


def test_simulator_runs_a_ternary_task_by_task():
    """The task path (run_replica, then estimate) for s = 3: the species counts, the
    kernel parameters and the per-species estimates come from the derived arrays."""
    from kinmix import Mixture
    from kinmix.esmc import RunConfig, Simulator

    mix = Mixture.from_species([(0.3, 1.0, 1.0), (0.5, 2.0, 1.3), (0.2, 0.5, 0.8)], phi=0.1, alpha=0.85)
    sim = Simulator(mix, chi=_FixedChi())
    cfg = RunConfig(particles=901, replicas=2, seed=3, shear_rates=(0.2,), collisions_per_particle=40.0)
    assert sim.species_counts(cfg) == (270, 451, 180)
    outcomes = [sim.run_replica(cfg, 0, r) for r in range(2)]
    again = sim.run_replica(cfg, 0, 1)
    assert np.array_equal(again.samples, outcomes[1].samples)  # deterministic
    params = sim.prepare(cfg, only=(0, 0))[0].params
    assert np.array_equal(params.counts, (270, 451, 180))
    assert np.allclose(params.densities, mix.x * mix.number_density) and np.allclose(params.chi, _FixedChi().chi(mix))
    result = sim.estimate(cfg, outcomes, theories=False)
    assert set(result.estimates) == set(quantities(3))
    for q in species_quantities(3):
        assert result.estimates[q].value is not None and result.estimates[q].err is not None, q
    with pytest.raises(ParameterError) as info:  # 60 particles of species 3
        sim.species_counts(RunConfig(particles=300, replicas=1, shear_rates=(0.2,)))
    assert info.value.field == "particles"


@pytest.mark.parametrize("s", [2, 3, 5])
def test_the_sample_schema_names_every_width_it_reads(s):
    now = S.SampleSchema.of_species(s)
    assert now.width == 17 + 2 * s and now.n_species == s and now.has_species_stresses and now.has_rao_blackwell
    before_rb = S.SampleSchema.of_width(now.width - 1)
    assert before_rb.columns == now.columns[:-1] and before_rb.n_species == s and not before_rb.has_rao_blackwell
    assert now.index["pc_xy_rb"] == now.width - 1 and now.index["pk_xy_1"] == 16 + s
    table = np.zeros((3, now.width))
    assert S.SampleSchema.of_table(table) == now
    if s == 2:
        legacy = S.SampleSchema.of_width(18)
        assert legacy.columns == S.LEGACY_BINARY_COLUMNS and not legacy.has_species_stresses
