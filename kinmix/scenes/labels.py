"""The axis labels of a scene's grid axes (mathtext), shared by the quantities and the figures."""

from __future__ import annotations

AXIS_LABELS = {
    "alpha": r"$\alpha$",
    "alpha11": r"$\alpha_{11}$",
    "alpha22": r"$\alpha_{22}$",
    "alpha12": r"$\alpha_{12}$",
    "phi": r"$\phi$",
    "mass_ratio": r"$m_1/m_2$",
    "diameter_ratio": r"$\sigma_1/\sigma_2$",
    "x1": r"$x_1$",
}


def axis_label(axis: str) -> str:
    """The axis label of a grid axis (a species scene's ``m_3`` is ``$m_3$``)."""
    if axis in AXIS_LABELS:
        return AXIS_LABELS[axis]
    if axis == "n_species":
        return "number of species $s$"
    prop, number = axis.rsplit("_", 1)
    return f"$\\{prop}_{{{number}}}$" if prop == "sigma" else f"${prop}_{{{number}}}$"


__all__ = ["AXIS_LABELS", "axis_label"]
