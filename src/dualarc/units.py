"""Unit conversions used at the edges of the package (CLI, config files, reports).

Everything inside :mod:`dualarc` is SI with angles in radians.  Published thesis values in
imperial units are converted once, here, and nowhere else.
"""

from __future__ import annotations

import math

#: Standard gravity, m/s^2.  One "g" of accelerometer output is this much specific force.
G0: float = 9.80665
#: Foot in metres.
FT: float = 0.3048
#: International knot in m/s.
KT: float = 1852.0 / 3600.0
#: Slug in kg.
SLUG: float = 14.593902937206364
#: Pound-force in newtons.
LBF: float = 4.4482216152605
#: Slug per cubic foot in kg/m^3.
SLUG_PER_FT3: float = SLUG / FT**3
#: Slug foot squared in kg m^2.
SLUG_FT2: float = SLUG * FT**2
#: Degree in radians.
DEG: float = math.pi / 180.0
#: Inch in metres.
INCH: float = 0.0254
#: Hour in seconds.
HOUR: float = 3600.0


def deg(x):
    """Degrees to radians (works on scalars and arrays)."""
    return x * DEG


def to_deg(x):
    """Radians to degrees (works on scalars and arrays)."""
    return x / DEG


def ft(x):
    """Feet to metres."""
    return x * FT


def to_ft(x):
    """Metres to feet."""
    return x / FT


def kt(x):
    """Knots to m/s."""
    return x * KT


def to_kt(x):
    """m/s to knots."""
    return x / KT


def to_g(x):
    """m/s^2 to g (standard gravity)."""
    return x / G0


def from_g(x):
    """g (standard gravity) to m/s^2."""
    return x * G0
