"""What a quantity checks of a scene before the :class:`~kinmix.scenes.scene.Scene` is built (:class:`Draft`),
and its one-line refusal (:func:`refuse`).
"""

from __future__ import annotations

from typing import NoReturn

import attrs

from kinmix.errors import ParameterError
from kinmix.scenes import keys
from kinmix.scenes.species import SceneSpecies


@attrs.define
class Draft:
    """The validated tables of a scene a quantity checks, before the :class:`~kinmix.scenes.scene.Scene` is built.

    ``plot`` may be completed in place (a default the quantity gives).
    """

    dim: int
    mixture: dict  # {axis: [values]}
    theories: tuple
    curve: dict | None  # [theory.curve] as given
    simulation: dict | None
    plot: dict
    species: SceneSpecies | None = None  # [[species]] or [size_distribution]; None: a binary of ratios

    @property
    def varied(self) -> list:
        """The mixture axes with more than one value, in grid order."""
        return [a for a in self.mixture if len(self.mixture[a]) > 1]


def refuse(path: str, value, allowed: str) -> NoReturn:
    """Refuse a scene value: a one-line :class:`~kinmix.errors.ParameterError` on its key path."""
    raise ParameterError(path, keys.shown(value), allowed)
