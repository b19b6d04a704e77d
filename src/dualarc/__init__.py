"""dualarc: attitude and rate-gyro-bias estimation for aircraft.

Data flow: :mod:`dualarc.plant` (truth: 6-DOF aircraft, turbulence, scenarios) ->
sensors -> estimators -> studies -> report.  ``import dualarc`` stays light: only numpy and
scipy are imported; plotting and peer libraries are imported where they are used.

Conventions (SI, radians, body x-forward/y-right/z-down, NED, scalar-first Hamilton
quaternion rotating body vectors into NED, Euler 3-2-1) are documented in
``docs/conventions.md``.
"""

__version__ = "0.1.0"
