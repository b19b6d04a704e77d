"""The ``dualarc`` commands, one module each.

Every command module exposes ``add_parser(subparsers, common) -> argparse.ArgumentParser``
(register the sub-command; ``common`` is the parent parser of -q / -v / --json) and
``run(args) -> int`` (run it; returns the exit code).  :mod:`dualarc.cli` registers them from
one table and maps errors to exit codes; :mod:`dualarc.commands.common` holds what they share.

==========  ==============================================================================
simulate    fly a thesis manoeuvre, write its truth record (.npz)
measure     simulate the sensors along a trajectory: a sensor log (.npz)
trim        trim the thesis aircraft and print the result
study       the feasibility study (Chapter 4) and its report; the as-published path
estimate    attitude and gyro bias from a sensor log (chunked on a long log)
design      array observability and bounds (:mod:`dualarc.design.cli`)
sweep       Monte Carlo sweeps (:mod:`dualarc.scale.cli`)
==========  ==============================================================================
"""
