"""The speed-class collision majorant (``majorant="classes"``, docs/kernel.md).

* its class structure after collisions: every particle listed once, in the class of its
  stored speed, every class bound above its members' speeds, the cumulative candidate
  weights those of the classes (a white-box check of the kernel's O(1) updates);
* the bound itself: ``B_d |w| + shear <= W_kl`` for every pair under a sheared, rescaled frame,
  and no exceedance in runs whose pair majorant exceeds all the time;
* the collision statistics of sheared, inelastic binaries and a ternary against the pair
  majorant (whose chain is bitwise the eager reference's, ``test_kernel.py``): collision
  rates per species pair, kinetic and collisional stresses, the inelastic loss and the
  temperature ratio, within 3 combined standard errors, each known to better than 1 %
  (the equilibrium rates and pressure of both majorants are checked against Enskog in
  ``test_kernel.py``);
* the run setting: declared, validated, and left out of the keys of runs at its default.
"""

import math

import attrs
import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import ParameterError
from kinmix.esmc import RunConfig
from kinmix.esmc import kernel as K
from kinmix.esmc.identity import RunIdentity

from .species_arrays import TERNARY, species_params

KC = K.CLASSES


def _classes_of(v, counts, masses):
    """The kernel's speed classes of stored velocities ``v`` (:func:`kinmix.esmc.kernel._build_classes`)."""
    moments = K.exact_moments(v, masses, counts)
    perm, pos, built, cls, off, edge, edge2, cum = K._class_arrays(v.shape[0], len(counts), True)
    masses = np.asarray(masses, float)
    K._build_classes(v, moments, masses, K._counts_array(counts), perm, pos, cls, off, edge, edge2)
    return perm, pos, cls, off, edge, edge2, cum


def _check_structure(v, counts, perm, pos, cls, off, edge, edge2):
    starts = K.species_starts(counts)
    speed2 = (v * v).sum(axis=1)
    for s, (lo, n) in enumerate(zip(starts, counts)):
        listed = []
        for A in range(KC):
            rows = perm[off[s, KC + A] : off[s, KC + A] + off[s, A]]
            assert np.all(cls[rows] == A)
            assert np.all(pos[rows] == np.arange(len(rows)))
            # the class of the stored speed, and the bound above it
            assert np.all(speed2[rows] <= edge2[s, A])
            if A > 0:
                assert np.all(speed2[rows] > edge2[s, A - 1])
            assert np.all(np.sqrt(speed2[rows]) <= edge[s, A])
            listed.extend(rows.tolist())
        assert sorted(listed) == list(range(lo, lo + n))


@pytest.mark.parametrize("d", [2, 3])
def test_class_structure_after_collisions(d):
    """Collisions of one ordered pair at a time (each kind: i != j, i == j), then the invariants."""
    counts = (300, 500)
    masses, sigma, n_dens, chi, alpha = species_params(d, counts, (10.0, 1.0), (0.5, 1.0), (1.3, 1.5, 1.8), (0.7,) * 3)
    st = K.init_state(counts, d, masses, 1.0, np.random.SeedSequence([d, 5]))
    perm, pos, cls, off, edge, edge2, cum = _classes_of(st.v, counts, masses)
    _check_structure(st.v, counts, perm, pos, cls, off, edge, edge2)
    starts = K.species_starts(counts)
    bd = K.hemisphere_flux(d)
    c, b = 1.1, 0.3
    beta = bd * c * 0.5 * (abs(b) + math.sqrt(b * b + 4.0)) * (1.0 + 1e-9)
    shear = K.sphere_area(d) * 0.4 * 0.75 / 2
    pc = np.zeros(10)
    ring = np.empty((4, K.AHEAD))
    total = 0
    for i, j in [(0, 1), (1, 1), (1, 0), (0, 0)] * 3:
        nl = counts[i] - 1 if i == j else counts[j]
        Z = K._class_weights(cum, i, j, i == j, counts[i], nl, off, edge, beta, shear)
        acc, ncand, exc, _, rem = K._collide_pair_classes(
            st.v, c, b, st.moments, st.rng, pc, perm, pos, cls, off, edge, edge2, cum, ring, i, j,
            starts[i], counts[i], starts[j], counts[j], 400.0, Z, beta, 0.4, 0.75,
            masses[i], masses[j], 0.7, bd, shear,
        )  # fmt: skip
        assert exc == 0 and ncand >= 300 and acc > 30 and 0.0 <= rem < 1.0
        total += acc
        _check_structure(st.v, counts, perm, pos, cls, off, edge, edge2)
        # the cumulative weights, updated at each move, are those of the classes now
        fresh = np.empty_like(cum)
        K._class_weights(fresh, i, j, i == j, counts[i], nl, off, edge, beta, shear)
        assert np.allclose(cum, fresh, rtol=1e-12, atol=1e-12 * fresh[-1])
    assert total > 1000
    # the moments were kept up to date
    assert np.allclose(st.moments, K.exact_moments(st.v, masses, counts), rtol=1e-10)


@pytest.mark.parametrize("d", [2, 3])
def test_bound_holds_for_every_pair(d):
    """``B_d |w| + shear <= beta (e_k + e_l) + shear`` for all pairs, with the frame's norm in beta."""
    counts = (60, 90)
    masses = (4.0, 1.0)
    st = K.init_state(counts, d, masses, 1.0, 11)
    v = st.v
    v[:5] *= 4.0  # a few fast particles in the open top class
    perm, pos, cls, off, edge, edge2, cum = _classes_of(v, counts, masses)
    bd = K.hemisphere_flux(d)
    e = np.array([edge[0 if k < counts[0] else 1, cls[k]] for k in range(sum(counts))])
    for c, b in [(1.0, 0.0), (0.5, 0.5), (2.0, -0.5), (1.3, 0.49)]:
        V = K.physical_velocities(v, np.array([c, b]))
        w = np.linalg.norm(V[:, None, :] - V[None, :, :], axis=2)
        beta = bd * c * 0.5 * (abs(b) + math.sqrt(b * b + 4.0)) * (1.0 + 1e-9)
        bound = beta * (e[:, None] + e[None, :])
        assert np.all(bd * w <= bound)
        # and not loose by much for the tightest pairs: the frame norm is attained
        assert np.max(bd * w / bound) > 0.5


@pytest.mark.parametrize("d", [2, 3])
def test_no_exceedance_where_the_pair_majorant_exceeds(d):
    """The case of test_kernel's exceedance test (kappa far too small, few particles, dense):
    the pair majorant exceeds in every block, the class majorant never."""
    n0, n1, a, dt, nsteps = 12, 20, 0.4, 0.3, 40
    masses, sigma, n_dens, chi, alpha = species_params(
        d, (n0, n1), (1.0, 3.0), (1.0, 1.5), (1.3, 1.5, 1.8), (0.8, 0.7, 0.9), 20.0
    )
    slots = K.acc_slots(2)
    out = {}
    for majorant in K.MAJORANTS:
        st = K.init_state((n0, n1), d, masses, 1.0, np.random.SeedSequence([d, 99]), kappa0=0.8)
        acc = K.new_accumulators()
        args = (masses, sigma, n_dens, chi, alpha, a, dt, nsteps, 1.0, 1.0, 0.7, (n0, n1), acc)
        assert K.run_steps(*st, *args, majorant=majorant) == (K.STATUS_OK, nsteps)
        out[majorant] = (acc[slots.exceedances : slots.exceedances + 4].sum(), acc[slots.accepted : slots.accepted + 4])
    assert out["pair"][0] >= 20
    assert out["classes"][0] == 0
    assert out["classes"][1].min() > 0


# --------------------------------------------------- statistics against the pair majorant
STAT_REPLICAS, STAT_WARM, STAT_STEPS = 24, 200, 8000


def _stat_case(name):
    if name == "ternary":
        counts = (1000, 1400, 1600)
        return 3, counts, species_params(3, counts, **TERNARY, n=0.1), 0.3
    d = 2 if name == "binary-d2" else 3
    counts = (2000, 2000)
    # m1/m2 = 10 and sigma1/sigma2 = 0.5 as in Fig. 2, unequal alphas, strong shear
    return d, counts, species_params(d, counts, (10.0, 1.0), (0.5, 1.0), (1.3, 1.5, 1.8), (0.7, 0.6, 0.8)), 0.5


def _observables(acc, s, d):
    slots = K.acc_slots(s)
    t = acc[K.ACC_TIME]
    A = acc[slots.accepted : slots.accepted + s * s].reshape(s, s)
    pk = acc[K.ACC_PK : K.ACC_PK + 9].reshape(3, 3)
    pc = acc[K.ACC_PC : K.ACC_PC + 9].reshape(3, 3)
    ts = acc[slots.ts : slots.ts + s] / t
    return np.concatenate(
        [
            (A + A.T)[np.triu_indices(s)] / t,  # collisions per unit time of each species pair
            [pk[0, 1] / t, pk[0, 0] / t, pc[0, 1] / t, np.trace(pc[:d, :d]) / (d * t)],
            [acc[K.ACC_ZETA] / t, acc[slots.pc_rb] / t, ts[0] / ts[-1]],
        ]
    )


def _stat_runs(name, majorant):
    d, counts, (masses, sigma, n_dens, chi, alpha), a = _stat_case(name)
    s = len(counts)
    out = []
    for seed in np.random.SeedSequence([17, len(name), majorant == "pair"]).spawn(STAT_REPLICAS):
        st = K.init_state(counts, d, masses, 1.0, seed)
        args = (masses, sigma, n_dens, chi, alpha, a, 0.04)
        K.run_steps(*st, *args, STAT_WARM, 1.0, 1.0, 0.7, counts, K.new_accumulators(s), majorant=majorant)
        acc = K.new_accumulators(s)
        assert K.run_steps(*st, *args, STAT_STEPS, 1.0, 1.0, 0.7, counts, acc, majorant=majorant)[0] == K.STATUS_OK
        slots = K.acc_slots(s)
        if majorant == "classes":
            assert acc[slots.exceedances : slots.exceedances + s * s].sum() == 0
        out.append(_observables(acc, s, d))
    return np.array(out)


@pytest.mark.parametrize("name", ["binary-d3", "binary-d2", "ternary"])
def test_statistics_agree_with_the_pair_majorant(name):
    pair = _stat_runs(name, "pair")
    classes = _stat_runs(name, "classes")
    m_p, m_c = pair.mean(axis=0), classes.mean(axis=0)
    se = np.sqrt(pair.var(axis=0, ddof=1) / len(pair) + classes.var(axis=0, ddof=1) / len(classes))
    z = np.abs(m_c - m_p) / se
    assert np.all(z < 3.0), (z, m_c / m_p - 1)
    # the collision rates, stresses and loss are each known to 0.4 %, the temperature ratio to 0.5 %,
    # so that a difference of 1.2-1.5 % would be caught (the collisional xy stresses, a small
    # difference: to 1 % of the kinetic one)
    s = 3 if name == "ternary" else 2
    nrate = s * (s + 1) // 2
    sharp = list(range(nrate)) + [nrate, nrate + 1, nrate + 3, nrate + 4]
    assert np.all(se[sharp] < 0.004 * np.abs(m_p[sharp])), se[sharp] / np.abs(m_p[sharp])
    assert se[nrate + 6] < 0.005 * m_p[nrate + 6]  # T1/Ts
    for q in (nrate + 2, nrate + 5):
        assert se[q] < 0.01 * abs(m_p[nrate])
    # and the classes need about half the candidates: checked in the benchmark, not here


# ------------------------------------------------------------------- the setting
def test_majorant_setting():
    assert RunConfig().majorant == "pair"
    assert RunConfig(majorant="classes").majorant == "classes"
    with pytest.raises(ParameterError, match="majorant"):
        RunConfig(majorant="cells")
    with pytest.raises(ValueError, match="majorant"):
        K._majorant_code("cells", None)


def test_default_majorant_leaves_keys_unchanged():
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7)
    base = RunIdentity(mix, "carnahan_starling", "gaussian", RunConfig())
    assert "majorant" not in base.store_record()["config"]
    assert "majorant" not in base.checkpoint_record()["config"]
    other = attrs.evolve(base, config=RunConfig(majorant="classes"))
    assert other.store_record()["config"]["majorant"] == "classes"
    assert other.checkpoint_record()["config"]["majorant"] == "classes"
    assert other.key != base.key
    # nor the definition a sweep stores of a point
    from kinmix.sweep.run import Point

    assert "majorant" not in Point(mix, config=RunConfig()).as_dict()["config"]
    point = Point(mix, config=RunConfig(majorant="classes"))
    assert Point.from_dict(point.as_dict()).config.majorant == "classes"


def test_classes_chain_does_not_depend_on_batching():
    """Samples run one call each (a progress callback) or in one batch: the same chain, bitwise
    (the classes are built afresh at every sample's start, as a checkpoint's resume needs)."""
    from kinmix.esmc import Simulator

    sim = Simulator(Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7))
    cfg = sim.resolve(RunConfig(particles=600, replicas=1, workers=1, seed=2, majorant="classes"))
    tables = []
    for callback in (None, lambda rep: None):
        rep = sim.prepare(cfg)[0]
        assert rep.majorant == "classes"
        rep.advance(12.0, cfg.time_step, cfg.sample_every, on_sample=callback)
        tables.append((rep.sample_table(), rep.state.v.copy(), rep.exceedances))
    assert np.array_equal(tables[0][0], tables[1][0]) and np.array_equal(tables[0][1], tables[1][1])
    assert tables[0][2] == 0


def test_classes_with_a_thermostat_that_changes_the_velocities():
    """The stochastic bath moves every stored velocity each step: the classes are then rebuilt
    every step, and the bound still holds (no exceedance; unsheared, the energy bookkeeping exact)."""
    from kinmix import registry
    from kinmix.esmc import Simulator

    mix = Mixture.from_ratios(x1=0.4, mass_ratio=3.0, diameter_ratio=1.5, phi=0.15, alpha=0.8)
    sim = Simulator(mix, thermostat=registry.get("thermostat", "bath").configured(friction=1.0))
    rep = sim.prepare(RunConfig(particles=1000, replicas=1, seed=3, shear_rates=(0.01,), majorant="classes"))[0]
    assert K._majorant_code("classes", rep.thermostat[0]) == K.MAJORANT_CLASSES_REBUILD
    s, p = rep.state, rep.params

    def energy():
        return 0.5 * float(np.trace(K.physical_moments(s.moments, s.frame), axis1=1, axis2=2).sum())

    e0 = energy()
    acc = K.new_accumulators(2)
    spent = np.zeros(4)
    status = K.run_steps(
        s.v, s.frame, s.moments, s.kappa, s.remainder, s.rng, p.masses, p.sigma, p.densities, p.chi, p.alpha,
        0.0, 0.01, 400, 0.0, 0.0, p.nu_coef, p.counts, acc, thermostat=rep.thermostat, energy=spent,
        majorant="classes",
    )  # fmt: skip
    assert status == (K.STATUS_OK, 400)
    slots = K.acc_slots(2)
    assert acc[slots.exceedances : slots.exceedances + 4].sum() == 0
    assert 2 * acc[slots.accepted : slots.accepted + 4].sum() > 3 * 1000
    assert abs(energy() - e0 - (spent[3] - acc[K.ACC_LOSS])) < 1e-10 * e0
    np.testing.assert_allclose(s.moments, K.exact_moments(s.v, p.masses, p.counts), rtol=1e-12, atol=1e-12 * e0)
