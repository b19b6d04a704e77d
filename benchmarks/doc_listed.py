"""The figures of README.md and docs/*.md that no claim re-measures, each with its reason
(:data:`LISTED`, reviewed by hand): what ``python benchmarks/refresh_docs.py --coverage``
reports as not a measurement, as asserted by a test, or as **not regenerated**.

Each entry is a :class:`~doc_registry.Listed`: a document, a scope (by default the lines a
regular expression matches), a kind, a reason and, where the scope holds other figures too,
the ``numbers`` it covers (as printed).  Keep scopes narrow: a figure added later to a line
that an entry covers is covered by it only if ``numbers`` lets it through, and an entry that no
longer covers any figure fails ``tests/test_refresh_docs.py`` (the text it pointed at changed).
"""

from __future__ import annotations

from functools import partial

from doc_registry import Listed

__all__ = ["LISTED"]

THESIS, CONFIG, EXAMPLE, DEFINITION, TESTED, NOT_REGENERATED = (
    "thesis", "config", "example", "definition", "tested", "not regenerated")


# --------------------------------------------------------------------------- docs/design.md
def _design() -> list[Listed]:
    L = partial(Listed, "docs/design.md")
    inputs = ("the analysis' inputs: the averaging time and sample rate (10 s at 100 Hz), the "
              "sustained rates (0.1, 0.5, 1.0 rad/s), the arc radii and the sensor counts "
              "swept, the thesis's 0.2 deg/s gyro bias to resolve")
    return [
        L(r"for the thesis's device: 13 radial sensors on each of two 3 in arcs", THESIS,
          "the thesis's device: two 3 in arcs"),
        L(r"white noise 0\.00387 g \(variance 0\.000015 g\^2", THESIS,
          "the thesis's accelerometer noise (Section 4.1: variance 0.000015 g^2), its square "
          "root in g and m/s^2, and its 100 Hz rate"),
        L(r"tested against `AccelerometerArray.readings` to 1e-12", TESTED,
          "tests/test_design.py asserts the design rows against the readings, atol=1e-12"),
        L(r"checks the two agree within 2 %", TESTED,
          "tests/test_design.py, test_rate_bound_reproduces_findings_section_3: rel=0.02"),
        L(r"^\| quantity \| per sample \| after 10 s at 100 Hz", CONFIG, inputs),
        L(r"^\| sustained rate \|", CONFIG, inputs),
        L(r"^\| (?:0\.1|0\.5|1\.0) rad/s \|", CONFIG, inputs, numbers=r"0\.1|0\.5|1\.0"),
        L(r"per sample at q = 0\.5 rad/s", CONFIG, inputs, numbers=r"0\.5"),
        L(r"squares over 10 s has the spread of the bound", NOT_REGENERATED,
          "the spread of a Monte Carlo that tests/test_design.py draws (400 trials) and "
          "checks against the bound within its sampling band; the test does not print it",
          numbers=r"0\.404"),
        L(r"squares over 10 s has the spread of the bound", CONFIG, inputs, numbers=r"10"),
        L(r"So the thesis's 0\.2 deg/s gyro bias is at the edge", CONFIG, inputs),
        L(r"sustained rates of 0\.5 rad/s and more; at 0\.1 rad/s", CONFIG, inputs),
        L(r"^Bound on `q` after 10 s at 0\.5 rad/s pure pitch", CONFIG, inputs),
        L(r"^\| radius \(in\) \|", CONFIG, inputs),
        L(r"A 6 in device reaches", CONFIG, inputs, numbers=r"6|10|0\.5"),
        L(r"errors of every state drawn from it \(1 deg, 1 deg/s; GNSS also 1 m/s", CONFIG,
          "the filter's prior for these sensors (design_config), drawn as the Bayesian bound "
          "assumes"),
        L(r"^Phase III, calm air, built-in plant, 10 s, 50 runs", CONFIG,
          "the Monte Carlo's configuration: 10 s of Phase III"),
        L(r"^about 10 %; 2-core KVM guest", DEFINITION,
          "the sampling error of 50 runs, 1/sqrt(2 x 50), as the report computes it",
          numbers=r"10"),
        L(r"^\| aiding \| quantity \| bound \(time rms\)", CONFIG, "the table's sample time"),
        L(r"^\| GNSS velocity, 10 Hz, 0\.1 m/s \|", CONFIG,
          "the simulated GNSS: 10 Hz, 0.1 m/s", numbers=r"10|0\.1"),
        L(r"The accelerometer bias is barely observable in 10 s", CONFIG,
          "the prior of the accelerometer bias, 0.001 m/s^2 = 0.1 mg (design_config)"),
        L(r"^against 1\.23 deg\) to within 0\.5 %", NOT_REGENERATED,
          "the retired 9-state MEKF's figure (estimators/mekf.py, removed in issue 19): no "
          "command runs it now"),
        L(r"^0\.025 deg at 10 s with reference aiding", CONFIG, "the time of the figure",
          numbers=r"10"),
        L(r"while the aircraft is banked \(38 deg at 5 s\)", CONFIG, "the time of the figures",
          numbers=r"5"),
        L(r"it printed 2e-5 in", TESTED,
          "printed by python -m pytest -s tests/test_design.py -k pcrb ('max relative "
          "difference per state'); the test asserts under 1 %", numbers=r"2e-5"),
        L(r"^reference mode and 0\.8 % in GNSS mode", TESTED,
          "printed by python -m pytest -s tests/test_design.py -k pcrb ('max relative "
          "difference per state'); the test asserts under 1 %"),
        L(r"within 1 % in both modes, which the test asserts", TESTED,
          "tests/test_design.py asserts rel < 0.01 in both modes"),
        L(r"^chi2\(M\)/M \(99 %, Bonferroni", CONFIG,
          "the efficiency test's level (tests/test_design.py: ALPHA = 0.01)", numbers=r"99"),
        L(r"and its own covariance follows the bound to 1 %", DEFINITION,
          "restates the median ratio 0.99-1.00 claimed beside it", numbers=r"1"),
        L(r"the tilt is 0\.025 deg after 10 s of", CONFIG, "the time of the figure",
          numbers=r"10"),
        L(r"the section above \(0\.4 deg/s after 10 s even at a sustained 0\.5 rad/s\)",
          CONFIG, inputs, numbers=r"10|0\.5"),
        L(r"of 50 prior draws as on the built-in plant\. At 10 s", CONFIG,
          "the time of the figures", numbers=r"10"),
        L(r"an earlier run of the one filter gave 0\.404 deg there", NOT_REGENERATED,
          "the JSBSim figure an earlier commit gave (the current one is claimed beside it)"),
        L(r"retired\) had a GNSS-mode model error there \(body x/y 0\.98 deg", NOT_REGENERATED,
          "the retired MEKF's figures (estimators/mekf.py, removed in issue 19)"),
        L(r"^against 0\.39 deg\): its velocity model used", NOT_REGENERATED,
          "the retired MEKF's figures (estimators/mekf.py, removed in issue 19)"),
    ]


LISTED: list[Listed] = [
    *_design(),
]
