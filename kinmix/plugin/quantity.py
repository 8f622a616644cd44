"""The public API of a plotted quantity (entry-point group ``kinmix.quantities``).

A :class:`Quantity` checks a scene's draft (:class:`Draft`, :func:`refuse`), plans the ESMC runs it needs
(:class:`PlannedRun` at a :class:`GridPoint`, answered by :class:`SimulatedPoint`), tabulates its rows (:func:`row`,
:class:`TheoryValues`) and may draw its own figure with the figure helpers below (matplotlib is imported only
when a figure is drawn).  :func:`sample_series` and :func:`sample_tail` read a transient run's sample tables
(they load the simulator, and numba with it).
"""

from kinmix.limits import counts_of
from kinmix.plot.figures import (
    DEFAULT_MARKERS,
    SERIES_COLORS,
    SERIES_DASHES,
    errorbars,
    is_unconverged,
    legend,
    number_text,
)
from kinmix.scenes.draft import Draft, refuse
from kinmix.scenes.keys import MISSING
from kinmix.scenes.plan import PlannedRun, SimulatedPoint, StudyResult
from kinmix.scenes.point import GridPoint, SpeciesPoint
from kinmix.scenes.quantity import Quantity
from kinmix.scenes.rows import StudyFailed, TheoryValues, check_finite, elastic, is_elastic, ratio, row
from kinmix.scenes.scene import ALPHAS, Scene
from kinmix.scenes.species import ORDER_AXIS, SizeDistribution, triples


def sample_series(tables: list, dim: int, bin_collisions: float) -> list[dict]:
    """A transient run's eta* binned in collisions per particle (:func:`kinmix.esmc.series.binned_series`)."""
    # the simulator's sample layout imports numba; a theory-only quantity never needs it
    from kinmix.esmc.series import binned_series

    return binned_series(tables, dim, bin_collisions)


def sample_tail(tables: list, dim: int, reference: float, fraction: float = 0.25):
    """The tail average of a transient run's eta* over ``reference`` (:func:`kinmix.esmc.series.tail_ratio`)."""
    from kinmix.esmc.series import tail_ratio  # numba, as above

    return tail_ratio(tables, dim, reference, fraction)


__all__ = [
    "ALPHAS",
    "DEFAULT_MARKERS",
    "MISSING",
    "ORDER_AXIS",
    "SERIES_COLORS",
    "SERIES_DASHES",
    "Draft",
    "GridPoint",
    "PlannedRun",
    "Quantity",
    "Scene",
    "SimulatedPoint",
    "SpeciesPoint",
    "SizeDistribution",
    "StudyFailed",
    "StudyResult",
    "TheoryValues",
    "check_finite",
    "counts_of",
    "elastic",
    "errorbars",
    "is_elastic",
    "is_unconverged",
    "legend",
    "number_text",
    "ratio",
    "refuse",
    "row",
    "sample_series",
    "sample_tail",
    "triples",
]
