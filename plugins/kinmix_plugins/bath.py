"""The stochastic bath: viscous drag ``-gamma_i m_i V`` and white noise at the bath temperature ``T_b``.

The standard Enskog model of gas-solid suspensions (Gomez Gonzalez, Khalil and
Garzo, Phys. Rev. E 101, 012904 (2020); Khalil and Garzo, J. Chem. Phys. 140,
164901 (2014)): the Fokker-Planck operator
``gamma_i d/dV . (V f_i) + (gamma_i T_b/m_i) (d/dV)^2 f_i`` on the right of each
species' Enskog equation.  ``docs/theory.md``, "The stochastic bath", derives what
it adds at each order; in short:

* zeroth order: ``dT_i/dt = 2 gamma_i (T_b - T_i)``, balanced against ``zeta_i T_i``
  (:mod:`kinmix.theory.driven`); ``T_i = T_b`` when every collision is elastic;
* first order: ``(tau_ij + 2 gamma_i delta_ij) eta_j^k = A_i`` in the steady state, that
  is ``D_i = -2 gamma_i`` in :meth:`~kinmix.theory.interfaces.Thermostat.kinetic_shift`;
* simulation: the exact Ornstein-Uhlenbeck map of :mod:`kinmix_plugins.bath_step`.

Parameters (:data:`kinmix.parameters.THERMOSTAT`): ``friction``, the reduced
``gamma_i* = gamma_i / nu(T_b)`` with ``nu`` of eq. (5.1.2) at the bath temperature
(one number for every species, or one per species), and ``bath_temperature``, ``T_b``
in the simulation's unit of temperature (it sets the scale only: every reduced result
depends on ``gamma*`` alone).
"""

from __future__ import annotations

import numpy as np

from kinmix.plugin import THERMOSTAT, ParameterError, Thermostat, collision_frequency


def _friction(value) -> tuple[float, ...]:
    values = tuple(np.ravel(np.asarray(value, dtype=object))) if not isinstance(value, (int, float)) else (value,)
    if not values:
        raise ParameterError("friction", value, "one number, or one per species")
    return tuple(THERMOSTAT["friction"].check(v) for v in values)


class Bath(Thermostat):
    """Drag and white noise (Langevin) at ``T_b``: the stochastic bath of granular suspensions."""

    name = "bath"
    description = "stochastic bath: drag -gamma_i m_i V plus white noise at T_b (gas-solid suspensions)"
    reference = "R. Gomez Gonzalez, N. Khalil and V. Garzo, Phys. Rev. E 101, 012904 (2020)"
    scale_free = False
    parameters = ("friction", "bath_temperature")
    theories = ("gdh", "maxwellian")

    def __init__(
        self, friction=THERMOSTAT["friction"].default, bath_temperature=THERMOSTAT["bath_temperature"].default
    ):
        self.friction = _friction(friction)
        self.bath_temperature = THERMOSTAT["bath_temperature"].check(bath_temperature)
        #: the bath's unit of temperature in simulation units
        self.temperature_scale = self.bath_temperature

    def __repr__(self) -> str:
        return f"Bath(friction={self.friction}, bath_temperature={self.bath_temperature:g})"

    def parameter_values(self) -> dict:
        return {"friction": self.friction, "bath_temperature": self.bath_temperature}

    def legend(self) -> str:
        """``bath, gamma* = 0.5`` (the bath temperature sets the scale only, so it is left out)."""
        if len(self.friction) == 1:
            return f"bath, $\\gamma^* = {self.friction[0]:g}$"
        return "bath, $\\gamma_i^* = " + ", ".join(f"{g:g}" for g in self.friction) + "$"

    def configured(self, **values) -> Bath:
        super().configured(**values)
        merged = {**self.parameter_values(), **values}
        return Bath(**merged)

    def reduced_friction(self, mixture) -> np.ndarray:
        """``gamma_i* = gamma_i / nu(T_b)``, shape ``(s, ...)``: one number for all, or one per species."""
        s = mixture.n_species
        g = np.asarray(self.friction, dtype=float)
        if g.size not in (1, s):
            raise ParameterError(
                "friction", ",".join(f"{v:g}" for v in self.friction), f"one number, or one per species ({s})"
            )
        g = np.broadcast_to(g if g.size == s else np.full(s, g[0]), (s,))
        return np.broadcast_to(g.reshape((s,) + (1,) * len(mixture.shape)), (s,) + tuple(mixture.shape))

    def rates(self, mixture) -> np.ndarray:
        """``gamma_i`` in the mixture's units at ``T_b = 1``: ``gamma_i* nu(1)``, shape ``(s, ...)``."""
        return self.reduced_friction(mixture) * collision_frequency(mixture, 1.0)

    def energy_input(self, mixture, temperatures):
        """``dT_i/dt = 2 gamma_i (T_b - T_i)`` (``T_b = 1``): gain ``2 gamma_i``, loss ``2 gamma_i T_i``."""
        g = self.rates(mixture)
        return 2.0 * g, 2.0 * g * temperatures

    def kinetic_shift(self, state):
        """``D_i = -2 gamma_i`` at ``T = 1``: ``-2 gamma_i / sqrt(T/T_b)`` (rates scale as ``sqrt(T)``)."""
        return -2.0 * self.rates(state.mixture) / np.sqrt(state.thermostat_temperature)

    def simulation_step(self, mixture, protocol: str):
        if protocol != "steady":
            raise ParameterError(
                "protocol", protocol, "steady for thermostat 'bath' (at a fixed shear rate it reaches a steady state)"
            )
        from .bath_step import ornstein_uhlenbeck_step  # numba: only a simulation compiles the step

        # simulation units: nu(T_b) = nu(1) sqrt(T_b)
        gamma = self.reduced_friction(mixture) * collision_frequency(mixture, self.bath_temperature)
        return ornstein_uhlenbeck_step, np.concatenate([[self.bath_temperature], np.ravel(gamma)])
