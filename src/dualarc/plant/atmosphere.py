"""Air density models.

* ``"isa"`` (default): International Standard Atmosphere troposphere (valid to 11 km) and the
  isothermal layer to 20 km.
* ``"thesis"``: the constant 0.001496 slug/ft^3 of thesis Table E.7, which is the ISA value at
  about 15,000 ft, not at the 20,000 ft the thesis flies (ISA gives 0.0012664 slug/ft^3 at
  20,000 ft geopotential, the altitude :func:`isa` takes; the tables' 0.0012673 is 20,000 ft
  geometric, 6,090 m geopotential).
"""

from __future__ import annotations

import numpy as np

from ..units import G0, SLUG_PER_FT3
from ..validation import choice, finite_scalar

__all__ = ["DENSITY_MODELS", "THESIS_DENSITY", "air_density", "isa"]

#: Thesis Table E.7 air density, kg/m^3 (0.001496 slug/ft^3).
THESIS_DENSITY: float = 0.001496 * SLUG_PER_FT3
DENSITY_MODELS = ("isa", "thesis")

_T0 = 288.15  # K
_P0 = 101325.0  # Pa
_LAPSE = 0.0065  # K/m
_R = 287.05287  # J/(kg K)
_H_TROPO = 11000.0  # m


def isa(altitude: float) -> tuple[float, float, float]:
    """ISA temperature (K), pressure (Pa) and density (kg/m^3) at geopotential altitude (m).

    Valid from -500 m to 20,000 m; outside that a ``ValueError`` is raised.
    """
    h = finite_scalar("altitude", altitude, unit="m")
    if not -500.0 <= h <= 20000.0:
        raise ValueError(f"argument 'altitude' must be within [-500, 20000] m for ISA; got {h!r}")
    if h <= _H_TROPO:
        T = _T0 - _LAPSE * h
        p = _P0 * (T / _T0) ** (G0 / (_LAPSE * _R))
    else:
        T11 = _T0 - _LAPSE * _H_TROPO
        p11 = _P0 * (T11 / _T0) ** (G0 / (_LAPSE * _R))
        T = T11
        p = p11 * np.exp(-G0 * (h - _H_TROPO) / (_R * T11))
    return float(T), float(p), float(p / (_R * T))


def air_density(altitude: float, model: str = "isa") -> float:
    """Air density (kg/m^3) at ``altitude`` (m) for ``model`` in :data:`DENSITY_MODELS`."""
    model = choice("model", model, DENSITY_MODELS)
    if model == "thesis":
        finite_scalar("altitude", altitude, unit="m")
        return THESIS_DENSITY
    return isa(altitude)[2]
