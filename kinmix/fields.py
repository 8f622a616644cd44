"""The names of the reduced results of one mixture, declared once.

A theory's :class:`~kinmix.theory.interfaces.TheoryResult` has exactly these fields (checked where it is
defined), an ESMC result estimates each of :data:`SCALARS`, a target error is set on one of them, and the
tables, scene rows and stability grids list them from here.
"""

#: the shear viscosity and its kinetic and collisional parts, reduced by eq. (5.1.1)
VISCOSITIES = ("eta", "eta_k", "eta_c")
#: one number per mixture: the viscosities, ``T1/T2`` and the reduced cooling rate ``zeta*``
SCALARS = VISCOSITIES + ("temperature_ratio", "zeta")
#: one number per species: the kinetic parts ``eta_k,i*`` and the partial temperatures ``T_i/T``
PER_SPECIES = ("eta_k_species", "temperatures")
#: every field of a result
ALL = SCALARS + PER_SPECIES

__all__ = ["ALL", "PER_SPECIES", "SCALARS", "VISCOSITIES"]
