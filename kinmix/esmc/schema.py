"""The sample table: one typed schema that the kernel, replicas, checkpoints, the sweep store and the estimators
share.

A sample row holds time averages over about ``sample_every`` collisions per particle.  Its columns are named by
the table's width alone (:meth:`SampleSchema.of_width`): the current layout is :func:`sample_columns` ``(s)``,
``17 + 2 s`` wide; tables written before ``pc_xy_rb`` are ``16 + 2 s`` wide, and a binary's written before its
species stresses 18 (:data:`LEGACY_BINARY_COLUMNS`).  Stores and checkpoints keep such tables, and they are
read, resumed and estimated as they are (the columns they share are bitwise the same).  No numba.
"""

from __future__ import annotations

import attrs
import numpy as np

_HEAD_COLUMNS = (
    "cpp",
    "duration",
    "T",
    "astar",
    "pk_xx",
    "pk_yy",
    "pk_zz",
    "pk_xy",
    "pc_xx",
    "pc_yy",
    "pc_zz",
    "pc_xy",
)
_TAIL_COLUMNS = ("zeta", "accepted", "candidates", "exceedances")


def sample_columns(s: int) -> tuple:
    """The columns of one sample row for ``s`` species (time averages over the sample).

    ``cpp, duration, T, astar``, the kinetic and collisional stresses ``pk_*``, ``pc_*``
    (reduced by ``n T``), the partial temperatures ``t1 .. ts`` (``T_i/T``), ``zeta,
    accepted, candidates, exceedances``, then the per-species kinetic shear stresses
    ``pk_xy_1 .. pk_xy_s`` (``sum_i pk_xy_i = pk_xy``), then ``pc_xy_rb``, the
    Rao-Blackwellised estimate of ``pc_xy`` (:mod:`kinmix.esmc.rao_blackwell`). Species
    are numbered from 1, as in the paper. A binary's sample tables had the first 18
    alone (:data:`LEGACY_BINARY_COLUMNS`) until they carried the species stresses too,
    and every table lacked ``pc_xy_rb`` until it was added (:func:`columns_of_width`
    names the columns of each width); the columns they share are bitwise the same.
    """
    return columns_without_rb(s) + ("pc_xy_rb",)


def columns_without_rb(s: int) -> tuple:
    """The columns of ``s`` species before ``pc_xy_rb`` was appended (an even width, ``16 + 2 s``)."""
    s = int(s)
    temperatures = tuple(f"t{i + 1}" for i in range(s))
    stresses = tuple(f"pk_xy_{i + 1}" for i in range(s))
    return _HEAD_COLUMNS + temperatures + _TAIL_COLUMNS + stresses


#: the 18 columns of a binary's sample table written before it carried ``pk_xy_1, pk_xy_2``
#: (stores and checkpoints keep such tables; they are read, and resumed, as they are)
LEGACY_BINARY_COLUMNS = columns_without_rb(2)[:-2]


def species_of_columns(ncols: int) -> int:
    """The number of species ``s`` of a sample table ``ncols`` wide (see :func:`columns_of_width`)."""
    if ncols == len(LEGACY_BINARY_COLUMNS):
        return 2
    s, odd = divmod(ncols - len(_HEAD_COLUMNS) - len(_TAIL_COLUMNS), 2)
    if s < 2:
        raise ValueError(f"no sample table of s species has {ncols} columns")
    return s


def columns_of_width(ncols: int) -> tuple:
    """The columns of a sample table ``ncols`` wide: the width names them.

    ``17 + 2 s`` (odd): :func:`sample_columns` ``(s)``; ``16 + 2 s`` (even): the same
    without ``pc_xy_rb``, as tables were written before it; 18:
    :data:`LEGACY_BINARY_COLUMNS` (a binary's, before ``pk_xy_1, pk_xy_2``).
    """
    if ncols == len(LEGACY_BINARY_COLUMNS):
        return LEGACY_BINARY_COLUMNS
    s = species_of_columns(ncols)
    return sample_columns(s) if ncols % 2 else columns_without_rb(s)


def injection_columns(s: int) -> tuple:
    """The columns of the thermostat's energy input, kept beside the sample table (one row per sample):
    ``injected_1 .. injected_s``, the kinetic energy the thermostat put into species ``i`` per unit time,
    reduced as ``zeta`` is, by ``(d/2) N T nu(T)`` (``nu`` of eq. 5.1.2, ``N`` every particle), so that in a
    steady state ``sum_i injected_i = zeta* - heating*`` with the viscous heating ``-(2/d) a* P*_xy``.

    Not columns of the sample table, whose layout (and the Gaussian thermostat's tables, bit for bit) it
    leaves as it was: the kernel writes them after the sample columns where its rows are wide enough, the
    replicas keep them apart (``Replica.injection_table``, ``ReplicaOutcome.injection``).
    """
    return tuple(f"injected_{i + 1}" for i in range(int(s)))


@attrs.frozen
class SampleSchema:
    """The columns of one sample table, and what they tell about it."""

    columns: tuple[str, ...]

    @classmethod
    def of_species(cls, n_species: int) -> SampleSchema:
        """The layout this version writes for ``n_species`` species."""
        return cls(sample_columns(n_species))

    @classmethod
    def of_width(cls, ncols: int) -> SampleSchema:
        """The layout of a table ``ncols`` wide (:func:`columns_of_width`)."""
        return cls(columns_of_width(int(ncols)))

    @classmethod
    def of_table(cls, table) -> SampleSchema:
        """The layout of a sample table (an array ``(rows, columns)``), from its width."""
        return cls.of_width(np.shape(table)[1])

    @property
    def width(self) -> int:
        return len(self.columns)

    @property
    def n_species(self) -> int:
        return species_of_columns(self.width)

    @property
    def index(self) -> dict[str, int]:
        """Column name -> its index in a row."""
        return {name: i for i, name in enumerate(self.columns)}

    @property
    def has_species_stresses(self) -> bool:
        """Whether the table carries each species' kinetic shear stress ``pk_xy_i`` (all but old binary ones)."""
        return "pk_xy_1" in self.columns

    @property
    def has_rao_blackwell(self) -> bool:
        """Whether the table carries the Rao-Blackwellised ``pc_xy_rb``."""
        return "pc_xy_rb" in self.columns


__all__ = [
    "LEGACY_BINARY_COLUMNS",
    "injection_columns",
    "SampleSchema",
    "columns_of_width",
    "columns_without_rb",
    "sample_columns",
    "species_of_columns",
]
