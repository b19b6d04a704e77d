"""The thesis aircraft: mass, geometry, inertia and aerodynamic coefficients (Appendix E).

One frozen dataclass, :class:`AircraftParameters`, holds the published set of Tables E.1-E.7.
Fields are SI (kg, m, m^2, kg m^2); the aerodynamic derivatives are dimensionless or per radian,
exactly as published.  The published values in their original units are:

=========  ====================  =================
symbol     published value       field (SI)
=========  ====================  =================
S          300.00 ft^2           ``wing_area``
b          30.00 ft              ``wingspan``
c          11.32 ft              ``chord``
m          756.53 slug           ``mass``
I_xx       8691.46 slug ft^2     ``ixx``
I_yy       70668.58 slug ft^2    ``iyy``
I_zz       70418.67 slug ft^2    ``izz``
I_xy       151.44 slug ft^2      ``ixy`` (published as I_xy; a symmetric aircraft has I_xz)
I_xz       0.0 slug ft^2         ``ixz``
I_yz       0.0 slug ft^2         ``iyz``
rho        0.001496 slug/ft^3    density option ``"thesis"`` (see :mod:`.atmosphere`)
g          32.17 ft/s^2          standard gravity 9.80665 m/s^2 is used instead (0.01 % apart)
=========  ====================  =================

The inertia tensor follows Eq 2.3: ``[[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]]``.

The thesis gives no engine data; ``max_thrust`` (an assumption of this project, 25,000 lbf)
only bounds the thrust command.  Thrust acts along +x body (Eq E.10; Section 2.1.2's "negative
primary axis" is a misprint), with the thrust-line angle ``alpha_T0`` of Eq E.15 taken as zero.

Control surface limits are likewise not published; the defaults (elevator +/-30 deg, aileron
+/-25 deg, rudder +/-30 deg, flap 0..40 deg) are project choices, wide enough that the trim
elevator of the published set (about +16.6 deg at ISA 20,000 ft) is inside them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from ..units import DEG, FT, LBF, SLUG, SLUG_FT2

__all__ = ["THESIS_AIRCRAFT", "AerodynamicCoefficients", "AircraftParameters", "SurfaceLimits"]


@dataclass(frozen=True)
class AerodynamicCoefficients:
    """Stability and control derivatives of Eqs E.17-E.22 (Tables E.1-E.6).

    "Naught" terms are dimensionless; all others are per radian (rate derivatives multiply the
    non-dimensional rates ``c q / (2 V)``, ``b p / (2 V)``...).  ``delta_f`` is the symmetric
    trailing-edge flap, ``delta_a`` the aileron (the thesis's asymmetric flap).
    """

    # Lift, Table E.1
    CL0: float = 0.459069
    CLalpha: float = 4.566721
    CLalphadot: float = 2.420000
    CLq: float = 8.049999
    CLde: float = 0.423988
    CLdf: float = 1.145916
    # Drag, Table E.2
    CD0: float = 0.040905
    CDalpha: float = 0.469378
    CDalphadot: float = 0.0
    CDq: float = 0.0
    CDde: float = 0.017762
    CDdf: float = 0.0
    # Side force, Table E.3
    CY0: float = 0.0
    CYbeta: float = -0.675760
    CYp: float = 0.0
    CYr: float = 0.0
    CYda: float = 0.0
    CYdr: float = -0.658901
    # Rolling moment, Table E.4
    Cl0: float = 0.0
    Clbeta: float = -0.023000
    Clp: float = -0.450000
    Clr: float = 0.2650000
    Clda: float = -0.1719860
    Cldr: float = -0.0022900
    # Pitching moment, Table E.5
    Cm0: float = 0.489826
    Cmalpha: float = -4.585108
    Cmq: float = -0.366000
    Cmalphadot: float = -11.00000
    Cmde: float = -1.972694
    Cmdf: float = 0.0
    # Yawing moment, Table E.6
    Cn0: float = 0.0
    Cnbeta: float = 0.254531
    Cnp: float = -0.11000
    Cnr: float = -0.20000
    Cnda: float = 0.021772
    Cndr: float = -0.107716

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not np.isfinite(v):
                raise ValueError(f"aerodynamic coefficient '{f.name}' must be finite; got {v!r}")


@dataclass(frozen=True)
class SurfaceLimits:
    """Position limits of the control effectors (rad; thrust in N)."""

    elevator: tuple[float, float] = (-30.0 * DEG, 30.0 * DEG)
    aileron: tuple[float, float] = (-25.0 * DEG, 25.0 * DEG)
    rudder: tuple[float, float] = (-30.0 * DEG, 30.0 * DEG)
    flap: tuple[float, float] = (0.0, 40.0 * DEG)
    thrust: tuple[float, float] = (0.0, 25000.0 * LBF)

    def __post_init__(self) -> None:
        for f in fields(self):
            lo, hi = getattr(self, f.name)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
                raise ValueError(
                    f"surface limit '{f.name}' must be a finite (low, high) pair with low < high;"
                    f" got {(lo, hi)!r}"
                )

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds in control-vector order (elevator, aileron, rudder, flap,
        thrust)."""
        pairs = [self.elevator, self.aileron, self.rudder, self.flap, self.thrust]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


@dataclass(frozen=True)
class AircraftParameters:
    """Mass, geometry and aerodynamics of the thesis aircraft (SI; defaults = Table E.7)."""

    wing_area: float = 300.00 * FT**2
    wingspan: float = 30.00 * FT
    chord: float = 11.32 * FT
    mass: float = 756.53 * SLUG
    ixx: float = 8691.46 * SLUG_FT2
    iyy: float = 70668.58 * SLUG_FT2
    izz: float = 70418.67 * SLUG_FT2
    ixy: float = 151.44 * SLUG_FT2
    ixz: float = 0.0
    iyz: float = 0.0
    aero: AerodynamicCoefficients = field(default_factory=AerodynamicCoefficients)
    limits: SurfaceLimits = field(default_factory=SurfaceLimits)

    def __post_init__(self) -> None:
        for name in ("wing_area", "wingspan", "chord", "mass", "ixx", "iyy", "izz"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"aircraft parameter '{name}' must be positive; got {v!r}")
        for name in ("ixy", "ixz", "iyz"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"aircraft parameter '{name}' must be finite")
        eig = np.linalg.eigvalsh(self.inertia)
        if np.any(eig <= 0):
            raise ValueError(
                f"aircraft inertia tensor must be positive definite; eigenvalues {eig!r}"
            )

    @property
    def inertia(self) -> np.ndarray:
        """Inertia tensor of Eq 2.3 (kg m^2), body axes about the CG."""
        return np.array(
            [
                [self.ixx, -self.ixy, -self.ixz],
                [-self.ixy, self.iyy, -self.iyz],
                [-self.ixz, -self.iyz, self.izz],
            ]
        )


#: The thesis's aircraft as published (Appendix E).
THESIS_AIRCRAFT = AircraftParameters()
