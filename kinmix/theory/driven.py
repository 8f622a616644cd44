"""Zeroth order with a thermostat of its own temperature scale: the homogeneous steady state of a bath.

A thermostat that is not scale free (``Thermostat.scale_free = False``, e.g. the
stochastic bath) heats species ``i`` at ``dT_i/dt = g_i - l_i`` (its
:meth:`~kinmix.theory.interfaces.Thermostat.energy_input`, both parts ``>= 0``); the
collisions cool it at ``dT_i/dt = -zeta_i T_i`` with the Maxwellian partial
cooling rates of eq. (3.7), ``zeta_i = zeta_i^+ - zeta_i^-``
(:class:`kinmix.theory.cooling._PairRates`).  The steady state balances each species,

    zeta_i^- T_i + g_i = zeta_i^+ T_i + l_i,        i = 1..s,

``s`` equations for the ``s`` temperatures in the thermostat's own unit (no
normalisation: the thermostat sets the scale).  Solved here for
``y_i = ln T_i`` from ``T_i = 1``, on the residual

    G_i = ln(zeta_i^- T_i + g_i) - ln(zeta_i^+ T_i + l_i),

by Newton's method with a central-difference Jacobian, each step bounded by
:data:`MAX_STEP` in every ``y_i`` and halved until ``sum G_i^2`` decreases.  The
state then holds ``T_i/T`` (``T = sum_i x_i T_i``), the mixture's collisional
cooling rate ``zeta^(0) = sum_i x_i T_i zeta_i / T`` at ``T = 1`` and
``T`` itself in the thermostat's unit (``thermostat_temperature``).
"""

from __future__ import annotations

import numpy as np

from kinmix.errors import ConvergenceError
from kinmix.theory.cooling import HomogeneousState, _PairRates, partial_cooling_rates

#: Newton iterations allowed, the largest step in any ln T_i, the halvings tried per step
MAX_ITER = 200
MAX_STEP = 2.0
MAX_HALVINGS = 60
#: converged: every |G_i| below this (G is a relative imbalance)
TOLERANCE = 1e-13
#: the central-difference step in ln T
FD_STEP = 1e-6


def balance_residual(rates: _PairRates, thermostat, mixture, y):
    """``G_i`` at ``T_i = e^(y_i)`` (shape ``(s, ...)``); zero where the thermostat balances the cooling."""
    T = np.exp(y)
    plus, minus = rates.parts(T)
    gain, loss = thermostat.energy_input(mixture, T)
    return np.log(minus * T + gain) - np.log(plus * T + loss)


def solve_driven(mixture, chi, thermostat):
    """``(T_i, iterations)``: the partial temperatures (thermostat's unit, ``(s, ...)``) balancing the
    thermostat's heating and the collisional cooling of every species."""
    s = mixture.n_species
    shape = tuple(mixture.shape)
    rates = _PairRates.of(mixture, chi)
    y = np.zeros((s,) + shape)
    iterations = np.zeros(shape, dtype=int)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        G = balance_residual(rates, thermostat, mixture, y)
        done = np.all(np.abs(G) < TOLERANCE, axis=0)
        for it in range(1, MAX_ITER + 1):
            if np.all(done):
                break
            J = np.empty((s, s) + shape)
            for k in range(s):
                step = np.zeros_like(y)
                step[k] = FD_STEP
                up = balance_residual(rates, thermostat, mixture, y + step)
                down = balance_residual(rates, thermostat, mixture, y - step)
                J[:, k] = (up - down) / (2 * FD_STEP)
            Jm = np.moveaxis(J, (0, 1), (-2, -1))
            Gm = np.moveaxis(G, 0, -1)[..., None]
            try:
                delta = -np.moveaxis(np.linalg.solve(Jm, Gm)[..., 0], -1, 0)
            except np.linalg.LinAlgError:
                delta = -G  # a singular Jacobian somewhere: a damped fixed-point step there and everywhere
            delta = np.where(np.isfinite(delta), delta, 0.0)
            big = np.max(np.abs(delta), axis=0)
            delta = delta * np.where(big > MAX_STEP, MAX_STEP / np.maximum(big, MAX_STEP), 1.0)
            merit = np.sum(G * G, axis=0)
            scale = np.ones(shape)
            moving = ~done
            for _ in range(MAX_HALVINGS):
                trial = y + np.where(moving, scale, 0.0) * delta
                G_trial = balance_residual(rates, thermostat, mixture, trial)
                better = np.sum(G_trial * G_trial, axis=0) < merit
                accept = moving & (better | np.all(np.abs(G_trial) < TOLERANCE, axis=0))
                y = np.where(accept, trial, y)
                G = np.where(accept, G_trial, G)
                moving = moving & ~accept
                if not moving.any():
                    break
                scale = scale * 0.5
            iterations = np.where(done, iterations, it)
            stuck = moving  # no halving helped: a minimum of the merit, solved if it is zero
            done = done | np.all(np.abs(G) < TOLERANCE, axis=0) | (stuck & np.all(np.abs(G) < 1e3 * TOLERANCE, axis=0))
    failed = int(np.count_nonzero(~done))
    if failed:
        raise ConvergenceError("bath temperature balance did not converge for {count} mixture(s)", failed)
    return np.exp(y), iterations


def driven_state(mixture, pair_correlation, thermostat, chi) -> HomogeneousState:
    """The :class:`~kinmix.theory.cooling.HomogeneousState` of a thermostat with an energy input of its own."""
    T_abs, iterations = solve_driven(mixture, chi, thermostat)
    x = mixture.x
    T = np.sum(x * T_abs, axis=0)
    temperatures = T_abs / T
    zeta_i = partial_cooling_rates(mixture, chi, temperatures)
    zeta = np.sum(x * temperatures * zeta_i, axis=0)
    return HomogeneousState(
        mixture=mixture,
        pair_correlation=pair_correlation,
        thermostat=thermostat,
        chi=chi,
        temperature_ratio=temperatures[0] / temperatures[1],
        temperatures=temperatures,
        zeta=zeta,
        iterations=iterations,
        thermostat_temperature=T,
    )
