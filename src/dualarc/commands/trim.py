"""``dualarc trim``: trim the thesis aircraft at a true airspeed (kt) and altitude (ft), with
the ISA or the thesis's air density, and print the result (density, angle of attack, pitch
attitude, elevator, thrust and the residual accelerations) in the user's units.
"""

from __future__ import annotations

import argparse

from .. import __version__
from .common import EXIT_OK, check_float, emit_json

__all__ = ["MAX_ALTITUDE_FT", "add_parser", "run"]

#: The ISA model of the plant covers 0 to 20,000 m.
MAX_ALTITUDE_FT = 65_616.0


def add_parser(subparsers: argparse._SubParsersAction,
               common: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``trim`` sub-command (with the ``common`` options) to ``subparsers``."""
    t = subparsers.add_parser("trim", parents=[common], help="trim the thesis aircraft and "
                                                             "print the result")
    t.add_argument("--airspeed-kt", type=float, default=300.0, help="true airspeed (kt; "
                                                                    "default: 300)")
    t.add_argument("--altitude-ft", type=float, default=20000.0,
                   help=f"altitude (ft, 0 to {MAX_ALTITUDE_FT:,.0f}; default: 20,000)")
    t.add_argument("--density", default="isa", choices=("isa", "thesis"),
                   help="air density model (default: isa)")
    return t


def run(args: argparse.Namespace) -> int:
    """Run ``dualarc trim``; returns the exit code."""
    from ..plant.simulate import FlightCondition, trim
    from ..units import FT, KT

    check_float("--airspeed-kt", args.airspeed_kt, unit="kt")
    check_float("--altitude-ft", args.altitude_ft, positive=False, low=0.0,
                high=MAX_ALTITUDE_FT, unit="ft")
    cond = FlightCondition(airspeed=args.airspeed_kt * KT, altitude=args.altitude_ft * FT,
                           density=args.density)
    try:
        result = trim(condition=cond)
    except (ValueError, RuntimeError) as exc:
        msg = str(exc)
        if "kt" not in msg:
            msg += f" (at {args.airspeed_kt:g} kt, {args.altitude_ft:g} ft)"
        raise RuntimeError(f"no trim: {msg}") from None
    summary = result.summary()
    if args.json:
        emit_json({"command": "trim", "version": __version__,
                   "airspeed_kt": args.airspeed_kt, "altitude_ft": args.altitude_ft,
                   "density": args.density, **summary})
        return EXIT_OK
    for key, value in summary.items():
        print(f"  {key:32s} {value:.6g}")
    return EXIT_OK
