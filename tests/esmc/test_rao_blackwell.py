"""The Rao-Blackwellised collisional shear stress (kinmix.esmc.rao_blackwell).

Independent routes: the closed form against quadrature over the unit sphere; the band
correction, sampled with an independent numpy implementation of the chain's proposal,
against quadrature of the rest of the integral; in a run, the Rao-Blackwellised
``P^c_xy`` against the sampled transfer of the same run (the same expectation; their
paired difference resolves 0.1-0.5 %), with a variance several times smaller. The
kernel's accumulator is checked against the plain reference in test_kernel.py, and that
the chain is unchanged in test_binary_fingerprint.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from kinmix import Mixture
from kinmix.esmc import RunConfig, Simulator
from kinmix.esmc.estimate import steady
from kinmix.esmc.rao_blackwell import band_correction, expected_shear_transfer, hemisphere_coefficients
from kinmix.esmc.replica import column_index
from kinmix.esmc.timeseries import mean_error, statistical_inefficiency


def _sphere_grid(d: int):
    """Directions and quadrature weights on the unit circle (d = 2) or sphere (d = 3, midpoint in theta, phi)."""
    if d == 2:
        n = 200_000
        t = (np.arange(n) + 0.5) * 2 * np.pi / n
        return np.stack([np.cos(t), np.sin(t), 0 * t], axis=-1), np.full(n, 2 * np.pi / n)
    n = 900
    theta, phi = np.meshgrid((np.arange(n) + 0.5) * np.pi / n, (np.arange(2 * n) + 0.5) * np.pi / n, indexing="ij")
    s = np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)], axis=-1)
    return s.reshape(-1, 3), (np.sin(theta) * (np.pi / n) ** 2).ravel()


def _relative_velocity(rng, d):
    w = rng.normal(size=3) * np.array([1.0, 0.7, 1.3])
    if d == 2:
        w[2] = 0.0
    return w


@pytest.mark.parametrize("d", [2, 3])
def test_the_closed_form_is_the_hemisphere_integral(d):
    """``I~_xy = int_{w.s > 0} (w.s - eps s_x s_y)^2 s_x s_y ds`` by quadrature, for unequal components."""
    s, weight = _sphere_grid(d)
    c_d, beta_d = hemisphere_coefficients(d)
    rng = np.random.default_rng(5)
    for eps in (0.0, 0.3, 1.7):
        for _ in range(3):
            w = _relative_velocity(rng, d)
            ws = s @ w
            gs = ws - eps * s[:, 0] * s[:, 1]
            quad = float(np.sum(weight * (ws > 0) * gs**2 * s[:, 0] * s[:, 1]))
            got = expected_shear_transfer(w[0], w[1], float(w @ w), eps, c_d, beta_d)
            assert got == pytest.approx(quad, rel=1e-5, abs=1e-7 * float(w @ w))
    assert expected_shear_transfer(0.0, 0.0, 0.0, 0.5, c_d, beta_d) == 0.0


def _proposal(rng, w, eps, d, n):
    """``n`` directions with density ``(max(0, w.s) + eps/2) / W`` (numpy; not the kernel's draws)."""
    wn = float(np.linalg.norm(w))
    bd, sd = (math.pi, 4 * math.pi) if d == 3 else (2.0, 2 * math.pi)
    W = bd * wn + sd * eps / 2
    uniform = rng.normal(size=(n, 3))
    if d == 2:
        uniform[:, 2] = 0.0
    uniform /= np.linalg.norm(uniform, axis=1)[:, None]
    # the cosine-weighted hemisphere around w_hat: by rejection from the uniform directions
    cand = rng.normal(size=(8 * n, 3))
    if d == 2:
        cand[:, 2] = 0.0
    cand /= np.linalg.norm(cand, axis=1)[:, None]
    mu = cand @ (w / wn)
    keep = rng.uniform(size=len(mu)) < np.maximum(mu, 0.0)
    hemi = cand[keep][:n]
    assert len(hemi) == n
    pick = rng.uniform(size=n) < bd * wn / W
    return np.where(pick[:, None], hemi, uniform), W


@pytest.mark.parametrize("d", [2, 3])
def test_the_band_correction_gives_the_rest_of_the_integral(d):
    """Over the proposal, ``W`` times the band correction's mean is ``int [Theta(g.s) - Theta(w.s)] (g.s)^2 s_x s_y``,
    so that with the closed form the whole ``int Theta(g.s) (g.s)^2 s_x s_y`` is estimated without bias."""
    grid, weight = _sphere_grid(d)
    c_d, beta_d = hemisphere_coefficients(d)
    rng = np.random.default_rng(11)
    eps = 1.2  # a large band, so that the correction is resolved
    for _ in range(2):
        w = _relative_velocity(rng, d)
        ws = grid @ w
        gs = ws - eps * grid[:, 0] * grid[:, 1]
        exact = float(np.sum(weight * (gs > 0) * gs**2 * grid[:, 0] * grid[:, 1]))
        rest = exact - expected_shear_transfer(w[0], w[1], float(w @ w), eps, c_d, beta_d)
        s, W = _proposal(rng, w, eps, d, 400_000)
        sws = s @ w
        sgs = sws - eps * s[:, 0] * s[:, 1]
        x = np.array([band_correction(a, b, p, q, eps / 2) for a, b, p, q in zip(s[:, 0], s[:, 1], sws, sgs)]) * W
        assert abs(rest) > 10 * x.std() / math.sqrt(len(x))  # the test resolves the correction
        assert abs(x.mean() - rest) < 4 * x.std() / math.sqrt(len(x)), (x.mean(), rest)
    # where w.s and g.s agree in sign (and always at eps = 0) there is nothing to correct
    assert band_correction(0.6, 0.8, 0.5, 0.02, 0.1) == 0.0
    assert band_correction(0.6, 0.8, -0.5, -0.5, 0.0) == 0.0


MIXTURES = {
    "m1/m2 = 10, d = 3": (dict(x1=0.5, mass_ratio=10, diameter_ratio=0.5, phi=0.2, alpha=0.7), 0.2),
    "phi = 0.3, d = 2": (dict(x1=0.3, mass_ratio=4, diameter_ratio=2, phi=0.3, alpha=0.8, dim=2), 0.3),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(MIXTURES))
def test_in_a_run_it_estimates_the_sampled_transfer_with_less_variance(name):
    kwargs, astar = MIXTURES[name]
    mix = Mixture.from_ratios(**kwargs)
    cfg = RunConfig(particles=2000, replicas=4, seed=3, shear_rates=(astar,), collisions_per_particle=900, workers=1)
    res = Simulator(mix).run(cfg)
    assert res.collisional_estimator == "rao-blackwell"  # the default
    tables = res.samples[0][1]
    col = column_index(2)
    # the paired difference of the two estimates of P^c_xy, sample by sample
    diffs, means = [], []
    for table in tables:
        t = table[len(table) // 10 :]
        w = t[:, col["duration"]] / t[:, col["duration"]].mean()
        diffs.append(w * (t[:, col["pc_xy"]] - t[:, col["pc_xy_rb"]]))
        means.append(float(np.mean(w * t[:, col["pc_xy"]])))
    g = statistical_inefficiency(diffs)
    diff = float(np.mean([x.mean() for x in diffs]))
    err = math.sqrt(float(np.mean([mean_error(x, g) ** 2 for x in diffs])) / len(diffs))
    pc = float(np.mean(means))
    assert err < 0.004 * abs(pc)  # the test resolves a 1 % bias at 2.5 errors
    assert abs(diff) < 2.5 * err, (diff, err, pc)
    # same run, same warm-up rule: the Rao-Blackwellised eta_c* has several times less variance
    rb = steady(tables, mix.dim, collisional="rao-blackwell").estimates["eta_c"]
    sampled = steady(tables, mix.dim, collisional="sampled").estimates["eta_c"]
    assert (sampled.err / rb.err) ** 2 > 2.5, (rb, sampled)
    assert abs(rb.value - sampled.value) < 2 * math.hypot(rb.err, sampled.err) + 0.003 * rb.value
