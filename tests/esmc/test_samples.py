"""The in-kernel sample loop (``kernel.run_samples``, used by ``Replica.advance``)
against the Python loop it replaced: the same samples, bit for bit, and the same
final state; the same stops (failed step, non-finite row, exceeded majorant)."""

import math

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.errors import SimulationError
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc import kernel as K
from kinmix.esmc import replica as replica_module
from kinmix.esmc.replica import MAX_EXCEEDANCE_FRACTION, columns

from .species_arrays import TERNARY, species_params


# ------------------------------------------------- the Python loop, as it was
def _python_record(rep, acc):
    s = rep.params.n_species
    slots = K.acc_slots(s)
    time = acc[K.ACC_TIME]
    accepted = acc[slots.accepted : slots.accepted + s * s].sum()
    candidates = acc[slots.candidates : slots.candidates + s * s].sum()
    exceed = acc[slots.exceedances : slots.exceedances + s * s].sum()
    rep.accepted += accepted
    pk = acc[K.ACC_PK : K.ACC_PK + 9].reshape(3, 3) / time
    pc = acc[K.ACC_PC : K.ACC_PC + 9].reshape(3, 3) / time
    ts = acc[slots.ts : slots.ts + s] / time
    pk_species = acc[slots.pk_species : slots.pk_species + 9 * s].reshape(s, 9)[:, 1] / time
    _, T = rep.temperatures()
    row = np.array(
        [
            rep.collisions_per_particle,
            time,
            T,
            acc[K.ACC_ASTAR] / time,
            pk[0, 0],
            pk[1, 1],
            pk[2, 2],
            pk[0, 1],
            pc[0, 0],
            pc[1, 1],
            pc[2, 2],
            pc[0, 1],
            *ts,
            acc[K.ACC_ZETA] / time,
            accepted,
            candidates,
            exceed,
            *pk_species,  # for a binary too (appended after the 18 columns it had)
            acc[slots.pc_rb] / time,  # the Rao-Blackwellised P^c_xy, appended after them
        ]
    )
    if not np.all(np.isfinite(row)):
        bad = [columns(s)[i] for i in np.flatnonzero(~np.isfinite(row))]
        raise SimulationError(f"replica {rep.index}: non-finite {', '.join(bad)} at step {rep.steps}")
    rep.samples.append(row)
    rep.exceedances += exceed
    rep.candidates += candidates
    if rep.exceedances > replica_module.MIN_EXCEEDANCES and rep.exceedances > MAX_EXCEEDANCE_FRACTION * rep.candidates:
        raise SimulationError(
            f"replica {rep.index}: collision majorant exceeded by {int(rep.exceedances)} of "
            f"{int(rep.candidates)} candidates (> {MAX_EXCEEDANCE_FRACTION:g}) "
            f"by step {rep.steps}"
        )


def _python_advance(rep, target_cpp, time_step, sample_every):
    p, s = rep.params, rep.state
    x = p.counts / p.particles
    while rep.collisions_per_particle < target_cpp:
        ts, _ = rep.temperatures()
        rates = p.pair_rates(ts)
        dt = time_step / float(rates.max())
        per_particle = float(np.sum(x[:, None] * rates))
        want = min(sample_every, target_cpp - rep.collisions_per_particle)
        nsteps = max(1, int(math.ceil(want / (per_particle * dt))))
        acc = K.new_accumulators(p.n_species)
        status, step = K.run_steps(
            s.v,
            s.frame,
            s.moments,
            s.kappa,
            s.remainder,
            s.rng,
            p.masses,
            p.sigma,
            p.densities,
            p.chi,
            p.alpha,
            rep.shear_rate,
            dt,
            nsteps,
            rep.weights[0],
            rep.weights[1],
            p.nu_coef,
            p.counts,
            acc,
        )
        if status != K.STATUS_OK:
            raise SimulationError(f"replica {rep.index}: {K.STATUS_NAMES[status]} at step {rep.steps + step}")
        rep.steps += nsteps
        _python_record(rep, acc)


# ----------------------------------------------------------------------- tests
MIXES = {
    3: Mixture.from_ratios(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7),
    2: Mixture.from_ratios(x1=0.3, mass_ratio=4, diameter_ratio=2, phi=0.3, alpha=0.8, dim=2),
}


def _pair(dim, protocol, shear_rate, **cfg):
    cfg = RunConfig(
        **{"particles": 600, "replicas": 1, "seed": 5, "protocol": protocol, "shear_rates": (shear_rate,), **cfg}
    )
    sim = Simulator(MIXES[dim])
    return sim.prepare(cfg)[0], sim.prepare(cfg)[0], cfg


def _assert_same(old, new):
    assert len(old.samples) == len(new.samples) > 0
    assert np.array_equal(old.sample_table(), new.sample_table())
    for name in K.ReplicaState._fields:
        assert np.array_equal(getattr(old.state, name), getattr(new.state, name)), name
    assert (old.accepted, old.steps, old.candidates, old.exceedances) == (
        new.accepted,
        new.steps,
        new.candidates,
        new.exceedances,
    )


@pytest.mark.parametrize(
    "dim,protocol,shear_rate,sample_every,time_step",
    [
        (3, "steady", 0.1, 0.5, 0.02),
        (3, "transient", 0.3, 0.37, 0.05),
        (2, "steady", 0.2, 0.5, 0.02),
        (2, "transient", 0.0, 0.25, 0.1),
    ],
)
def test_samples_match_the_python_loop_bit_for_bit(dim, protocol, shear_rate, sample_every, time_step):
    old, new, _ = _pair(dim, protocol, shear_rate)
    # in segments, as the simulator calls it, ending on a target that is no multiple
    for target in (3.0, 8.0, 8.6, 19.3):
        _python_advance(old, target, time_step, sample_every)
        new.advance(target, time_step, sample_every)
        _assert_same(old, new)
    assert new.collisions_per_particle >= 19.3 > new.sample_table()[-2, 0]


def test_full_row_buffer_and_on_sample_change_nothing(monkeypatch):
    old, new, _ = _pair(3, "steady", 0.1)
    monkeypatch.setattr(replica_module, "MAX_BATCH", 3)  # several calls into the kernel
    _python_advance(old, 12.0, 0.02, 0.5)
    new.advance(12.0, 0.02, 0.5)
    _assert_same(old, new)
    seen = []
    _python_advance(old, 15.0, 0.02, 0.5)
    new.advance(15.0, 0.02, 0.5, on_sample=lambda r: seen.append((len(r.samples), r.collisions_per_particle)))
    _assert_same(old, new)
    assert [n for n, _ in seen] == list(range(len(new.samples) - len(seen) + 1, len(new.samples) + 1))
    assert [c for _, c in seen] == list(new.sample_table()[-len(seen) :, 0])


def _raised(fn):
    with pytest.raises(SimulationError) as info:
        fn()
    return str(info.value)


def test_exceeded_majorant_stops_at_the_same_sample(monkeypatch):
    monkeypatch.setattr(replica_module, "MIN_EXCEEDANCES", 5)
    old, new, _ = _pair(3, "steady", 0.1)
    old.state.kappa[:] = 0.3
    new.state.kappa[:] = 0.3
    msg_old = _raised(lambda: _python_advance(old, 5.0, 0.02, 0.25))
    msg_new = _raised(lambda: new.advance(5.0, 0.02, 0.25))
    assert msg_new == msg_old and "majorant exceeded" in msg_new
    _assert_same(old, new)


def test_failed_step_and_non_finite_row_stop_with_the_same_message():
    # a thermostat asked to remove more energy than there is: the kernel's status
    old, new, _ = _pair(3, "steady", 0.1)
    old.weights = new.weights = (-1e9, 0.0)
    msg = _raised(lambda: new.advance(5.0, 0.02, 0.25))
    assert msg == _raised(lambda: _python_advance(old, 5.0, 0.02, 0.25))
    assert "thermostat target energy at step" in msg
    # an infinite mass ratio in the reduced shear rate: the sample row is not finite
    old, new, _ = _pair(3, "steady", 0.1)
    _python_advance(old, 2.0, 0.02, 0.5)
    new.advance(2.0, 0.02, 0.5)
    for rep in (old, new):
        rep.params = replica_module.KernelParams(
            **{
                **{
                    f: getattr(rep.params, f) for f in ("dim", "masses", "sigma", "densities", "chi", "alpha", "counts")
                },
                "nu_coef": 1e-320,
            }
        )
    msg = _raised(lambda: new.advance(5.0, 0.02, 0.5))
    assert msg == _raised(lambda: _python_advance(old, 5.0, 0.02, 0.5))
    assert "non-finite" in msg and "astar" in msg
    _assert_same(old, new)


def _ternary_pair(dim, shear_rate, weights):
    """Two identical replicas of a ternary (unequal masses, sizes, contact values and
    alphas), built from kernel arrays alone."""
    counts = (150, 250, 200)
    masses, sigma, n_dens, chi, alpha = species_params(dim, counts, **TERNARY, n=0.1 if dim == 3 else 0.4)
    params = replica_module.KernelParams(
        dim=dim, masses=masses, sigma=sigma, densities=n_dens, chi=chi, alpha=alpha, nu_coef=0.7, counts=counts
    )

    def make():
        state = K.init_state(counts, dim, masses, 1.0, np.random.SeedSequence([dim, 3]))
        return replica_module.Replica(params=params, state=state, shear_rate=shear_rate, weights=weights)

    return make(), make()


@pytest.mark.parametrize("dim,shear_rate,weights", [(3, 0.3, (1.0, 1.0)), (2, 0.2, (1.0, 0.0))])
def test_ternary_samples_match_the_python_loop_bit_for_bit(dim, shear_rate, weights):
    old, new = _ternary_pair(dim, shear_rate, weights)
    for target in (3.0, 8.6):
        _python_advance(old, target, 0.02, 0.5)
        new.advance(target, 0.02, 0.5)
        _assert_same(old, new)
    table = new.sample_table()
    assert table.shape[1] == len(columns(3)) == 23
    col = replica_module.column_index(3)
    # the species' kinetic shear stresses add up to the total; sum_i x_i T_i/T = 1
    pk_species = table[:, [col[f"pk_xy_{i}"] for i in (1, 2, 3)]]
    assert np.allclose(pk_species.sum(axis=1), table[:, col["pk_xy"]], rtol=1e-10, atol=1e-14)
    x = np.array([150, 250, 200]) / 600
    t = table[:, [col[f"t{i}"] for i in (1, 2, 3)]]
    assert np.allclose(t @ x, 1.0, rtol=1e-10)


def test_kernel_params_refuse_bad_arrays():
    from kinmix.errors import ParameterError

    masses, sigma, n_dens, chi, alpha = species_params(3, (10, 10, 10), **TERNARY)
    good = dict(dim=3, masses=masses, sigma=sigma, densities=n_dens, chi=chi, alpha=alpha, nu_coef=0.7)
    replica_module.KernelParams(**good, counts=(10, 10, 10))
    bad = [
        ({"counts": (10, 10)}, "masses"),
        ({"counts": (10, 1, 10)}, "counts"),
        ({"counts": (10, 10, 10), "chi": chi * np.nan}, "chi"),
        ({"counts": (10, 10, 10), "alpha": alpha + 0.5}, "alpha"),
        ({"counts": (10, 10, 10), "sigma": sigma[:2]}, "sigma"),
    ]
    for change, field in bad:
        with pytest.raises(ParameterError) as info:
            replica_module.KernelParams(**{**good, **change})
        assert info.value.field == field
