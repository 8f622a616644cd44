"""The stochastic bath in the ESMC: the exact Ornstein-Uhlenbeck step, its bookkeeping, and its refusals.

The homogeneous runs here set the shear rate to zero after ``Simulator.prepare``:
without shear the bath's steady state is the homogeneous one of the theory, and at
alpha = 1 it is the equilibrium at ``T_b`` exactly (the OU map is exact and elastic
collisions leave that Maxwellian invariant), whatever the time step.
"""

import math

import numpy as np
import pytest
from numba import cfunc, types

from kinmix import Mixture, registry
from kinmix.errors import ParameterError, PluginError
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc import kernel as K
from kinmix.esmc.thermostat_step import STEP_SIGNATURE
from kinmix.esmc.timeseries import mean_error, statistical_inefficiency
from kinmix.theory.interfaces import Thermostat

ELASTIC = Mixture.from_ratios(x1=0.4, mass_ratio=3.0, diameter_ratio=1.5, phi=0.15, alpha=1.0)


def bath(**values):
    return registry.get("thermostat", "bath").configured(**values)


def homogeneous_replica(mix, thermostat, particles=1000, seed=3, start=None):
    sim = Simulator(mix, thermostat=thermostat)
    rep = sim.prepare(RunConfig(particles=particles, replicas=1, seed=seed, shear_rates=(0.01,)))[0]
    rep.shear_rate = 0.0
    if start is not None:  # species temperatures away from the steady ones
        now, _ = rep.temperatures()
        for s, lo in enumerate(rep.params.starts):
            rep.state.v[lo : lo + rep.params.counts[s]] *= math.sqrt(start[s] / now[s])
        rep.state.moments[:] = K.exact_moments(rep.state.v, rep.params.masses, rep.params.counts)
    return sim, rep


def species_temperature_series(rep, samples, every=0.5, time_step=0.02):
    """Instantaneous ``T_i`` after each of ``samples`` samples (``(samples, s)``)."""
    out = []
    rep.advance(
        rep.collisions_per_particle + samples * every,
        time_step,
        every,
        on_sample=lambda r: out.append(r.temperatures()[0]),
    )
    return np.array(out)


def mean_and_error(x):
    g = statistical_inefficiency(x)
    return float(np.mean(x)), mean_error(x, g)


@pytest.mark.slow
@pytest.mark.parametrize("dim,time_step", [(3, 0.02), (2, 0.1)])
def test_elastic_mixture_relaxes_to_the_bath_temperature(dim, time_step):
    """Started at 0.4 T_b and 2.5 T_b, both species reach T_b = 1.7: the mean of each, within
    4 calibrated standard errors (each about 0.15 %, so a 1 % bias fails)."""
    mix = Mixture.from_ratios(x1=0.4, mass_ratio=3.0, diameter_ratio=1.5, phi=0.15, alpha=1.0, dim=dim)
    _, rep = homogeneous_replica(mix, bath(friction=1.0, bath_temperature=1.7), particles=2000, start=(0.68, 4.25))
    warm = species_temperature_series(rep, 20, time_step=time_step)
    assert abs(warm[0, 0] / warm[0, 1] - 1) > 0.3  # it did start away
    T = species_temperature_series(rep, 1600, time_step=time_step)
    for i in range(2):
        mean, err = mean_and_error(T[:, i])
        assert err < 0.0025 * 1.7
        assert abs(mean - 1.7) < 4 * err, (i, mean, err)


@pytest.mark.parametrize(
    "mix, friction",
    [
        (Mixture.from_ratios(x1=0.4, mass_ratio=3.0, diameter_ratio=1.5, phi=0.15, alpha=0.7), (0.5, 2.0)),
        (Mixture.from_species([(0.3, 4.0, 1.5), (0.3, 1.0, 1.0), (0.4, 0.5, 0.8)], phi=0.2, alpha=0.8, dim=2), (1.0,)),
    ],
)
def test_energy_injected_is_the_change_less_the_loss(mix, friction):
    """Unsheared: E_end - E_start = injected - inelastic loss, to round-off (the step's bookkeeping);
    a binary in d = 3 with a friction per species, three species in d = 2."""
    sim, rep = homogeneous_replica(mix, bath(friction=friction))
    s, p = rep.state, rep.params

    def energy():
        return 0.5 * float(np.trace(K.physical_moments(s.moments, s.frame), axis1=1, axis2=2).sum())

    e0 = energy()
    acc = K.new_accumulators(mix.n_species)
    spent = np.zeros(4)
    status = K.run_steps(
        s.v, s.frame, s.moments, s.kappa, s.remainder, s.rng, p.masses, p.sigma, p.densities, p.chi, p.alpha,
        0.0, 0.01, 400, 0.0, 0.0, p.nu_coef, p.counts, acc, thermostat=rep.thermostat, energy=spent,
    )  # fmt: skip
    assert status == (K.STATUS_OK, 400)
    loss = acc[K.ACC_LOSS]
    assert loss > 0 and spent[3] > 0
    assert abs(energy() - e0 - (spent[3] - loss)) < 1e-10 * e0
    # the moments the step left are the exact ones of its velocities
    np.testing.assert_allclose(s.moments, K.exact_moments(s.v, p.masses, p.counts), rtol=1e-12, atol=1e-12 * e0)


@pytest.mark.slow
def test_without_drag_and_noise_the_bath_path_gives_the_elastic_equilibrium():
    """friction = 0 at alpha = 1: the bath's step changes no velocity (injects exactly nothing), the
    energy is conserved to round-off and the species share it equally (equipartition)."""
    _, rep = homogeneous_replica(ELASTIC, bath(friction=0.0), particles=2000, start=(2.0, 0.5))
    s = rep.state
    e0 = float(np.trace(K.physical_moments(s.moments, s.frame), axis1=1, axis2=2).sum())
    species_temperature_series(rep, 30)
    T = species_temperature_series(rep, 800)
    e1 = float(np.trace(K.physical_moments(s.moments, s.frame), axis1=1, axis2=2).sum())
    assert abs(e1 / e0 - 1) < 1e-10
    total = (rep.params.counts[0] * T[:, 0] + rep.params.counts[1] * T[:, 1]) / rep.params.particles
    ratio, err = mean_and_error(T[:, 0] / T[:, 1])
    assert abs(ratio - 1) < 4 * err and err < 0.004
    np.testing.assert_allclose(total, total[0], rtol=1e-10)


def test_a_bath_run_refuses_the_transient_protocol():
    with pytest.raises(ParameterError) as info:
        Simulator(ELASTIC, thermostat=bath()).prepare(RunConfig(particles=400, replicas=1, protocol="transient"))
    assert info.value.field == "protocol"


@cfunc(types.int64(types.int64, types.float64[:, ::1]), cache=False)
def _wrong_signature(stage, v):
    return 0


def _returns_an_array(stage, v, frame, moments, masses, counts, rng, dt, params, energy):
    return v  # not the int64 status: numba refuses to compile it


class _Step(Thermostat):
    name = "test-step"
    description = "a thermostat whose step is given by the test"
    scale_free = True
    make = None

    def zeta_weight(self):
        return 1.0

    def simulation_step(self, mixture, protocol):
        return type(self).make()


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: (lambda *a: 0, [1.0]), "not a compiled function"),
        (lambda: (_wrong_signature, [1.0]), "not a numba.cfunc of the signature"),
        (lambda: (cfunc(STEP_SIGNATURE)(_returns_an_array), [1.0]), "does not build"),
    ],
)
def test_a_step_that_is_not_a_compiled_step_is_a_plugin_error(make, words):
    thermostat = type("Bad", (_Step,), {"make": staticmethod(make)})()
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=2.0, diameter_ratio=1.0, phi=0.1, alpha=0.9)
    with pytest.raises(PluginError, match=f"thermostat 'test-step'.*{words}"):
        Simulator(mix, thermostat=thermostat).prepare(RunConfig(particles=400, replicas=1))


def test_nothing_but_a_finite_step_parameter_is_taken():
    from kinmix.esmc.thermostat_step import rescaling_step

    thermostat = type("Bad", (_Step,), {"make": staticmethod(lambda: (rescaling_step, [1.0, math.nan]))})()
    mix = Mixture.from_ratios(x1=0.5, mass_ratio=2.0, diameter_ratio=1.0, phi=0.1, alpha=0.9)
    with pytest.raises(PluginError, match="not all finite"):
        Simulator(mix, thermostat=thermostat).prepare(RunConfig(particles=400, replicas=1))


def test_a_checkpoint_of_one_friction_does_not_resume_another():
    from kinmix.esmc import checkpoint

    cfg = RunConfig(particles=400, replicas=1, shear_rates=(0.1,))
    one = Simulator(ELASTIC, thermostat=bath(friction=0.5)).metadata(cfg)
    other = Simulator(ELASTIC, thermostat=bath(friction=(0.5, 1.0))).metadata(cfg)
    assert one["thermostat"] == "bath(friction=0.5;bath_temperature=1)"
    with pytest.raises(ParameterError, match="thermostat"):
        checkpoint.check_compatible(one, other, "run.ckpt")
    # the Gaussian family's identity is its name, as before
    assert Simulator(ELASTIC).metadata(cfg)["thermostat"] == "gaussian"


def test_the_normal_deviates_are_standard_and_independent():
    """Marsaglia's polar pairs of the bath's step: mean 0, variance 1, fourth moment 3, uncorrelated
    (2e5 pairs from a fixed stream; each statistic within 4 of its standard errors)."""
    from numba import njit

    from kinmix_plugins.bath_step import normal_pair

    @njit
    def draw(n, rng):
        out = np.empty((n, 2))
        s0, s1, s2, s3 = rng[0], rng[1], rng[2], rng[3]
        for k in range(n):
            a, b, s0, s1, s2, s3 = normal_pair(s0, s1, s2, s3)
            out[k, 0] = a
            out[k, 1] = b
        return out

    n = 200_000
    z = draw(n, np.array([11, 22, 33, 44], dtype=np.uint64))
    for col in z.T:
        assert abs(col.mean()) < 4 / math.sqrt(n)
        assert abs(col.var() - 1) < 4 * math.sqrt(2 / n)
        assert abs(np.mean(col**4) - 3) < 4 * math.sqrt(96 / n)
    assert abs(np.mean(z[:, 0] * z[:, 1])) < 4 / math.sqrt(n)
    assert abs(np.mean(z[1:, 0] * z[:-1, 0])) < 4 / math.sqrt(n)


def _reference_ou(v, frame, masses, counts, rng, h, tb, gamma):
    """The bath's map written out plainly in Python: every physical V = c (I - b E) v to
    e^(-g h) V + sqrt(T_b/m (1 - e^(-2 g h))) xi, the deviates from the same stream in the same order
    (polar pairs, the spare of d = 3 for the next particle); returns (V, injected energy)."""
    from kinmix.esmc.rng import PyXoshiro256pp

    gen = PyXoshiro256pp(rng)
    spare = []

    def pair():
        while True:
            x, y = 2 * gen.next_double() - 1, 2 * gen.next_double() - 1
            q = x * x + y * y
            if 0 < q < 1:
                f = math.sqrt(-2 * math.log(q) / q)
                return x * f, y * f

    c, b = frame
    V = c * v.copy()
    V[:, 0] -= c * b * v[:, 1]
    out = np.empty_like(V)
    injected = 0.0
    k = 0
    for s, n in enumerate(counts):
        m, g = masses[s], gamma[s]
        for _ in range(n):
            z = list(pair())
            if V.shape[1] == 3:
                z.append(spare.pop() if spare else None)
                if z[2] is None:
                    z[2], extra = pair()
                    spare.append(extra)
            z = np.array(z)
            out[k] = math.exp(-g * h) * V[k] + math.sqrt(tb / m * -math.expm1(-2 * g * h)) * z
            injected += 0.5 * m * (out[k] @ out[k] - V[k] @ V[k])
            k += 1
    return out, injected, gen.to_array()


@pytest.mark.parametrize("dim", [2, 3])
def test_the_compiled_step_is_the_plain_map(dim):
    """One stage of the compiled bath step against :func:`_reference_ou` on a sheared, rescaled frame:
    velocities, moments, injected energy and the stream's state (a stated 1e-13: libm in both)."""
    from numba import njit

    from kinmix_plugins.bath_step import ornstein_uhlenbeck_step

    @njit
    def call(f, v, frame, moments, masses, counts, rng, dt, params, energy):
        return f(1, v, frame, moments, masses, counts, rng, dt, params, energy)

    gen = np.random.default_rng(5)
    counts = np.array([7, 12], dtype=np.int64)
    masses = np.array([3.0, 0.5])
    v = gen.standard_normal((19, dim))
    frame = np.array([1.3, 0.2])
    moments = K.exact_moments(v, masses, counts)
    rng = np.array([9, 8, 7, 6], dtype=np.uint64)
    params = np.array([1.7, 0.4, 2.5])  # T_b, gamma_1, gamma_2
    energy = np.zeros(4)
    expected, injected, stream = _reference_ou(v, frame, masses, counts, rng, 0.05, 1.7, (0.4, 2.5))
    assert call(ornstein_uhlenbeck_step, v, frame, moments, masses, counts, rng, 0.1, params, energy) == 0
    assert frame.tolist() == [1.0, 0.0]
    np.testing.assert_allclose(v, expected, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(moments, K.exact_moments(expected, masses, counts), rtol=1e-13, atol=1e-13)
    assert energy[3] == pytest.approx(injected, rel=1e-12, abs=1e-13)
    assert rng.tolist() == stream.tolist()
