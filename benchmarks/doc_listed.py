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

THESIS, CONFIG, EXAMPLE, DEFINITION, REFERENCE, TESTED, NOT_COMPARED, NOT_REGENERATED = (
    "thesis", "config", "example", "definition", "reference", "tested", "not compared",
    "not regenerated")
#: The figures of the zero-rate / reset / start-up change (issue 20), before and after.
REST_CHANGE = ("measured with consistency.monte_carlo and the filter's own error and sigma "
               "(12 runs per seed, the seeds named) when the change was made, before it on "
               "the parent commit; the after-values of the matrix cells are claimed in its "
               "table; no command prints the rest")
#: The figures of the low-pass shift's change (issue 20) before it.
SHIFT_CHANGE = ("measured on the parent commit of the exact low-pass shift (c440238) with "
                "consistency.monte_carlo, 12 runs, the seed named; the test names in the text "
                "fail there with these values; the after-values are claimed (gravity_alone)")
#: The figures of the zero-rate onset test's change (issue 20) before it.
ONSET_CHANGE = ("measured with consistency.monte_carlo (12 runs per seed, the seeds named) on "
                "the parent commit of the zero-rate onset test and after it; no command prints "
                "the before-values")
ONSET_HELDOUT = ("the held-out battery before the zero-rate onset test: python "
                 "benchmarks/bench_heldout_nees.py (seeds 11-15) on its parent commit; the "
                 "after-values are claimed (heldout_forward)")
HELDOUT_SMOOTHED = ("python benchmarks/bench_heldout_nees.py --smoothed (seeds 11-15) prints "
                    "the cells and their ranges; no claim parses it (about 4 minutes on 2 "
                    "cores)")
JOINT_NEES = ("each pass's joint NEES over tilt, bias (and velocity) on Phase I in severe "
              "turbulence with GNSS, 12 runs per seed, measured by hand from the smoother's two "
              "passes at d05f466 when the joint fusion's over-confidence was diagnosed; the "
              "backward pass and its covariance are not returned by smooth() (only by the "
              "private smoother._two_passes, which a benchmark may not import: "
              "tests/test_layering.py), so no command re-measures it without a change of src/")
BACKWARD_ONCE = ("measured with the backward start adding the forward's final tilt covariance "
                 "once (smoother.BACKWARD_TILT_DILUTION = 1, as on the parent commit): "
                 "bench_heldout_nees.py --smoothed and consistency.monte_carlo, 12 runs per "
                 "seed, the seeds named; no command runs that start")
FACTOR = "the as-published criterion: every row within a factor 1.5 (published_search)"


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
        L(r"^0\.025 deg at 10 s with reference aiding", CONFIG, "the time of the figure",
          numbers=r"10"),
        L(r"while the aircraft is banked \(38 deg at 5 s\)", CONFIG, "the time of the figures",
          numbers=r"5"),
        L(r"it printed 2e-5 in", TESTED,
          "printed by python -m pytest -n 0 -s tests/test_design.py -k pcrb ('max relative "
          "difference per state'); the test asserts under 1 %", numbers=r"2e-5"),
        L(r"^reference mode and 0\.8 % in GNSS mode", TESTED,
          "printed by python -m pytest -n 0 -s tests/test_design.py -k pcrb ('max relative "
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
    ]


# --------------------------------------------------------------------------- docs/scale.md
def _scale() -> list[Listed]:
    L = partial(Listed, "docs/scale.md")
    level = "the confidence level of the sweep's intervals (a setting of the summary)"
    busy = ("a run of the benchmark on a busy machine (other jobs' load), kept beside the "
            "quiet-machine figure that is claimed; a rerun measures the load of its day")
    return [
        L(r"95 % confidence interval of the mean\. It resumes", CONFIG, level),
        L(r"lies inside its 95 % bounds", CONFIG, level),
        L(r"95 % interval of k; the thesis pipeline", CONFIG, level),
        L(r"\(Student t with n - 1 degrees of freedom", DEFINITION, "the formula's n - 1"),
        L(r"the rows of a real block of 2 s of Phase I", CONFIG, "the benchmark's workload"),
        L(r"four runs \(each figure the fastest of 3 calls, 5 in one run", CONFIG,
          "the benchmark's repeats"),
        L(r"^\| 1,000 single-bit flips of a block", CONFIG, "the benchmark's flip count",
          numbers=r"1,000"),
        L(r"^\| all 200 blocks \|", CONFIG, "the benchmark's block count", numbers=r"200"),
        L(r"threads on 2 cores ran each block 3x slower than serial", NOT_REGENERATED,
          "measured by hand when single_threaded_blas was added (2 workers x 2 OpenBLAS "
          "threads); no command reruns the oversubscribed case"),
        L(r"It compiles them by running a 1 s,", CONFIG, "the warm-up case's flight time "
          "(scale.warm.WARM_DURATION_S)"),
        L(r"other jobs running, load average 1\.3-1\.8", NOT_REGENERATED,
          "the machine's load average while the cold sweep ran (uptime), not a result"),
        L(r"two cells of one 1 s run on 2 processes", CONFIG, "the test's sweep"),
        L(r"^\| `arc_count` \| `n_per_arc` 3, 5", CONFIG, "the built-in sweeps' cells"),
        L(r"^\| `arc_radius` \| radius 1, 2, 3", CONFIG, "the built-in sweeps' cells"),
        L(r"^\| `array_rate_sensor` \| radius 3 in", CONFIG, "the built-in sweeps' cells"),
        L(r"Per-run RMS error over the 10 s, mean of 100 runs", CONFIG,
          "the flight time and the interval's level"),
        L(r"^\| n per arc \(M\) \|", CONFIG, "the cells: sensors per arc n and M = 2n + 3",
          by="table", numbers=r"5|9|13|17|21|25|29|37|45|53"),
        L(r"the truth it is fed \(errors 3e-15 to 1e-14 deg", DEFINITION,
          "the range of the SD array column of the table above (claimed there)"),
        L(r"sits at 0\.0049 deg pitch for every n from 5 to 25", DEFINITION,
          "the thesis ekf column and its fitted k of the tables above (claimed there), "
          "rounded"),
        L(r"goes as \(q r\)\^\(1/4\): measured k = -0\.28 / -0\.29", DEFINITION,
          "the mekf_reference exponents of the fit table (claimed there), rounded"),
        L(r"Doubling the arcs from the thesis's 13 to 25 sensors each cuts", DEFINITION,
          "arithmetic on the claimed 0.0188 and 0.0159: 1 - 0.0159/0.0188 = 15 %"),
        L(r"deg pitch\); going down to 5 raises it by 26 %", DEFINITION,
          "arithmetic on the claimed 0.0236 and 0.0188: 0.0236/0.0188 - 1 = 26 %",
          numbers=r"26"),
        L(r"errors, 0\.5 / 0\.3 deg pitch / roll with GNSS", DEFINITION,
          "ranges over the cells of the arc-count sweep's rows (the GNSS rows are claimed in "
          "the table; the others are in its summary.csv)"),
        L(r"^\s*2\.1-2\.4 deg with air data, come from", DEFINITION,
          "ranges over the cells of the arc-count sweep's rows (its summary.csv)"),
        L(r"over 1-12 in for any estimator \(k between", DEFINITION,
          "the range of the arc-radius sweep's fitted exponents (dualarc sweep arc_radius "
          "prints them; not claimed one by one)", numbers=r"0\.05|0\.08"),
        L(r"over 1-12 in for any estimator \(k between", CONFIG, "the swept radii",
          numbers=r"12"),
        L(r"deg at 1 in and at 12 in\): the sensing axes", CONFIG, "the swept radii",
          numbers=r"1|12"),
        L(r"weakly \(x 0\.85 for x 1\.8 sensors\)", DEFINITION,
          "arithmetic: 0.0159/0.0188 = 0.85 for 53/29 = 1.8 sensors"),
        L(r"checks that a batch of 3 and each run alone agree to 1e-12", TESTED,
          "tests/test_sweeps.py asserts the batched and one-run paths to 1e-12"),
        L(r"average 1\.3-4\.7 on its 2 cores\), so the process pool", NOT_REGENERATED,
          "the machine's load average during those runs (uptime), not a result"),
        L(r"take the wall times as \+/- 20 %", CONFIG, "the page's stated uncertainty"),
        L(r"^\| process pool, 2 workers \|", NOT_REGENERATED, busy,
          numbers=r"83\.5|1\.47|2\.3"),
        L(r"^\| process pool, 2 workers \|", CONFIG,
          "the pool size and issue 19's target (10,000 runs under 60 s on 2 cores)",
          numbers=r"2|10,000|60"),
        L(r"^\| peak RSS, serial process / largest pool worker", CONFIG,
          "issue 19's memory target", numbers=r"2"),
        L(r"two idle cores would need about 6 ms", DEFINITION,
          "half the claimed 12 ms of CPU a run", numbers=r"6"),
    ]


# --------------------------------------------------------------------------- docs/study.md
def _study() -> list[Listed]:
    L = partial(Listed, "docs/study.md")
    sensors = ("the thesis's simulated sensors and cases (Section 4.1): 3 in arcs, 0.2 deg/s "
               "bias, 0.05 deg/s/hr slope, variances 0.000015 g^2 and 0.15 (deg/s)^2")
    return [
        L(r"simulates the thesis's sensors \(13 \+ 13 arc accelerometers at 3 in", THESIS,
          sensors),
        L(r"triad and a rate gyro with 0\.2 deg/s bias, 0\.05 deg/s/hr slope", THESIS, sensors),
        L(r"^0\.15 \(deg/s\)\^2\), and runs every estimator", THESIS, sensors),
        L(r"`extended` \(Phase III for 50 s", CONFIG, "the extended study's flight time"),
        L(r"its rows within a factor 1\.5 and its worst", CONFIG, FACTOR),
        L(r"with a badge: within 1\.5, outside 1\.5", CONFIG, FACTOR),
        L(r"^below 1e-10: exactly zero error", CONFIG, "the report's round-off threshold"),
        L(r"^compared and both worst factors \(Table 4\.8 in a Phase I run; 4\.14", REFERENCE,
          "the thesis's table numbers"),
        L(r"names 4\.41, within 1\.5 in the search only", REFERENCE,
          "the thesis's table numbers", numbers=r"4\.41"),
        L(r"^on the fresh seed\)\. Tables 4\.5/4\.6 repeat the rows of 4\.1-4\.4", REFERENCE,
          "the thesis's table numbers"),
        L(r"^\| 4\.8 \| thesis EKF, q-bias max \|", THESIS,
          "the thesis's start of the bias estimate (the reading column)", numbers=r"0\.1"),
        L(r"No tested configuration gets within a factor 1\.5", CONFIG, FACTOR,
          numbers=r"1\.5"),
        L(r"Table 4\.8's 8 rows are within 1\.5, in the search", CONFIG, FACTOR),
        L(r"^\* \*\*The sensitivity tables\*\* \(4\.10-4\.13", REFERENCE,
          "the thesis's table numbers"),
        L(r"^within 1\.5 and no row out of reach of every configuration", CONFIG, FACTOR),
        L(r"Table 4\.41 comes within 1\.5 in the 10-run search", CONFIG, FACTOR,
          numbers=r"1\.5"),
        L(r"Table 4\.39 was within 1\.5 in a 5-run search", CONFIG, FACTOR,
          numbers=r"1\.5"),
        L(r"percent decrease, which the report computes\); 4\.7, 4\.26", REFERENCE,
          "the thesis's table numbers"),
        L(r"when every compared row is within 1\.5 or at round-off", CONFIG, FACTOR),
        L(r"^1\.5 under a named hypothesis\* when the as-published", CONFIG, FACTOR),
        L(r"^10 runs\) brought every row within 1\.5 under one", CONFIG, FACTOR),
        L(r"Table 4\.37-4\.42 names 4\.41, within 1\.5 in the search only", CONFIG, FACTOR,
          numbers=r"1\.5"),
        L(r"^\| table \| quantity \| thesis \| dualarc \| reading \|", THESIS,
          "the thesis's published values (its tables, data/thesis_results.csv)", by="table",
          numbers=r"2\.8e-14|3\.9e-14|3\.42|1\.73|0\.206|0\.050|0\.104|0\.198|4\.06"),
        L(r"^\| table \| quantity \| thesis \| dualarc \| reading \|", REFERENCE,
          "the thesis's table numbers", by="table", numbers=r"4\.3|4\.4|4\.1|4\.2|4\.8|"
          r"4\.37|4\.42|4\.43"),
        L(r"the one filter, gravity with a = 0 \(`mekf_none`\) \|", DEFINITION,
          "the model's assumption a = 0, not a figure", numbers=r"0"),
        L(r"^docs/study\.md\), started from the truth with an alignment error", CONFIG,
          "the prior of the alignment error"),
        L(r"^\(The honest MEKF modes start from an attitude error drawn from P0", CONFIG,
          "the prior of the alignment error"),
        L(r"levels itself from the log's first 0\.1 s", CONFIG, "the levelling window"),
        L(r"^in one 0\.01 s step \([\d.]+ deg\), with the roll error", CONFIG, "the sample step",
          numbers=r"0\.01"),
        L(r"deg against the published 0\.206, is about the largest", THESIS,
          "the published value", numbers=r"0\.206"),
        L(r"with the roll error at the noise \([\d.]+ vs 0\.013 deg\)", THESIS,
          "the published value", numbers=r"0\.013"),
        L(r"^0\.1 deg/s and the thesis's density \(3 switches chosen", CONFIG,
          "the hypothesis: the bias estimate started at 0.1 deg/s"),
        L(r"^rows of Table 4\.8 are within a factor 1\.5 \(largest", CONFIG, FACTOR,
          numbers=r"1\.5"),
        L(r"explain the gap: wings level they change the angles by less than 0\.3 deg", TESTED,
          "tests/test_as_published.py asserts abs(a - b) < 0.3"),
        L(r"^turbulence case \(max 3\.1-4\.2 deg, mean 1\.5-2\.1 deg\)", THESIS,
          "the range of the published values of Tables 4.1/4.2"),
        L(r"the closest configurations also sample at 50 Hz", CONFIG, "the hypothesis' rate"),
        L(r"^published maximum / mean is 1\.98-2\.11 in every row", THESIS,
          "arithmetic on the published values of Tables 4.1/4.2", numbers=r"1\.98|2\.11"),
        L(r"^\* The complementary filter's threshold \(0\.0003 g\) is a tenth", THESIS,
          "the thesis's threshold and sensor noise"),
        L(r"^\| field \| default \| what the alternative reproduces \|", CONFIG,
          "the switches' defaults and alternatives", by="table",
          numbers=r"0|1|100|1e-2"),
        L(r"^\| `density` \| isa \| `thesis`: Table E\.7's 0\.001496", THESIS,
          "the thesis's printed air density (Table E.7)"),
        L(r"^10 runs\), changed the distance by 0\.12 at most", NOT_REGENERATED,
          "a one-off experiment when the sensitivity grid was chosen (density flipped in the "
          "closest configuration of each nominal EKF table); no command reruns it"),
        L(r"within a factor 1\.5 rank first", CONFIG, FACTOR),
        L(r"For every table that misses the factor 1\.5 it tries", CONFIG, FACTOR),
        L(r"^\s*1\.5, and the closest value with its configuration", CONFIG, FACTOR),
        L(r"the rows that no configuration brings within 1\.5", CONFIG, FACTOR),
        L(r"^configuration brings within 1\.5 at once\. A table", CONFIG, FACTOR),
        L(r"a ratio no configuration comes within 1\.5", CONFIG, FACTOR),
        L(r"^1\.5, and the search's coverage\. Before the seed stream", CONFIG, FACTOR),
        L(r"^EKF moved onto the one filter, in 1487 s on the 2-core machine while other jobs",
          NOT_REGENERATED, "the search's run time after issue 19 on a busy machine, kept as "
          "history"),
        L(r"runs the search never drew; 1442 s on the", NOT_REGENERATED,
          "the confirmation's run time on a busy machine, kept as history"),
        L(r"^\| table \| closest configuration \(`ThesisHypotheses` fields\)", CONFIG,
          "the configurations' switch values", by="table",
          numbers=r"50\.0|1|0\.1|10\.0|0\.02|0\.3|3\.0"),
        L(r"^\| table \| closest configuration \(`ThesisHypotheses` fields\)", REFERENCE,
          "the thesis's table numbers", by="table", numbers=r"4\.\d+"),
        L(r"^\s*0\.202-0\.206\), the Phase III roll maxima", THESIS, "the published values",
          numbers=r"0\.202|0\.206|0\.26|0\.36"),
        L(r"^\s*off-axis ones at the noise", THESIS, "the published values",
          numbers=r"0\.013"),
        L(r"^\s*0\.020/0\.051 deg\); with the bias estimate started at 0\.1 deg/s", THESIS,
          "the published values", numbers=r"0\.020|0\.051"),
        L(r"^\s*0\.020/0\.051 deg\); with the bias estimate started at 0\.1 deg/s", CONFIG,
          "the hypothesis' start of the bias estimate", numbers=r"0\.1"),
        L(r"^\s*[\d.]+/[\d.]+ deg \(published 0\.41/0\.46\) and the Phase I turbulent",
          THESIS, "the published values", numbers=r"0\.41|0\.46"),
        L(r"^\s*\(published 0\.24\)\.$", THESIS, "the published value"),
        L(r"^\s*`bias - 0\.1` deg/s at every bias from 1 to 10 deg/s", TESTED,
          "tests/test_as_published.py: the maximum bias error is bias - 0.1 with the bias "
          "estimate started at 0.1 deg/s"),
        L(r"\*\*The Phase II/III bias errors \(1\.8-2\.8 deg/s\)\*\*", THESIS,
          "the published bias errors"),
        L(r"^\s*leaves 0\.1 deg/s \(the initial error\)", CONFIG,
          "the initial bias error of the default (a start at 0 against a 0.1 deg/s bias)"),
        L(r"^\s*of Eq 2\.22, brings them to", THESIS, "the published values",
          numbers=r"1\.92"),
        L(r"^\s*2\.30 deg/s\); no tested configuration gives", THESIS, "the published value"),
        L(r"repeat it: at a true bias of 0\.2 deg/s", CONFIG, "the case's bias"),
        L(r"^\s*\(1\.78 deg/s calm, 2\.20 turbulent\) lie above every", THESIS,
          "the published values", numbers=r"1\.78|2\.20"),
        L(r"roll-bias maxima \(2\.75-2\.77 deg/s at biases 0\.2 and 1\)", THESIS,
          "the published values and their cases' biases"),
        L(r"Euler-axes filter, the bias estimate started at 0\.1 deg/s\) Table 4\.10 has",
          CONFIG, "the hypothesis' start of the bias estimate"),
        L(r"4\.17 roll bias: thesis 0\.21-0\.33, tried", THESIS,
          "arithmetic on the published values of Table 4.17"),
        L(r"^\s*[\d.]+-[\d.]+\) and Phase III \(4\.22 pitch bias", REFERENCE,
          "the thesis's table numbers", numbers=r"4\.22"),
        L(r"is one cell the thesis prints as 0\.00118 where Table 4\.11 prints 0\.01182", THESIS,
          "the thesis's printed cells"),
        L(r"roll maxima at biases of 1-10 deg/s \(0\.015-0\.10 deg\)", THESIS,
          "the published values and their cases' biases"),
        L(r"^\s*bias starting 0\.1 deg/s off, where every filter tried does", CONFIG,
          "the hypothesis' start of the bias estimate"),
        L(r"the published Phase I/II calm errors \(0\.0008 deg of roll in Phase I\)", THESIS,
          "the published value"),
        L(r"^\s*ft/s\^2, variances as noise power, tau 3 s\) but not out of sample", CONFIG,
          "the hypothesis' time constant"),
        L(r"configuration reaches Table 4\.37's 0\.0008 deg of roll", THESIS,
          "the published value"),
        L(r"\*\*Dead reckoning:\*\* the turbulent rows \(50-180 ft\)", THESIS,
          "the published values of Table 4.43"),
        L(r"a few to a few hundred units of 2\^-52", DEFINITION, "the unit of round-off"),
        L(r"^The tables of the thesis not compared in the search: 4\.5/4\.6", REFERENCE,
          "the thesis's table numbers"),
        L(r"^\s*4\.27 and 4\.33 \(they repeat rows of 4\.28 and 4\.34\)", REFERENCE,
          "the thesis's table numbers"),
        L(r"mostly the last digit; Table 4\.13's 0\.00118 for 4\.11's 0\.01182", THESIS,
          "the thesis's printed cells", numbers=r"0\.\d+"),
        L(r"mostly the last digit; Table 4\.13's 0\.00118 for 4\.11's 0\.01182", REFERENCE,
          "the thesis's table numbers", numbers=r"4\.11|4\.24"),
        L(r"^\s*4\.24's 0\.04862\) the note column says so", THESIS,
          "the thesis's printed cells", numbers=r"0\.04862"),
        L(r"^\s*4\.24's 0\.04862\) the note column says so", REFERENCE,
          "the thesis's table numbers", numbers=r"4\.24"),
        L(r"^\| estimator \| built-in calm \| built-in turbulence \| JSBSim calm", DEFINITION,
          "the model's assumption a = 0, not a figure", by="table", numbers=r"0"),
        L(r"the attitude best in manoeuvres and turbulence \(0\.2-0\.4 deg mean\)", DEFINITION,
          "the range of the GNSS row of the table above (claimed there), rounded"),
    ]


# --------------------------------------------------------------------------- README.md
def _readme() -> list[Listed]:
    L = partial(Listed, "README.md")
    review = ("ratios quoted from the independent review of issue 13 (its selection of rows "
              "is not coded; the report's ratio column of dualarc study shows every row)")
    others = ("the CPU time other processes used during the quoted runs (the benchmarks "
              "print it): a condition of that run, not a result")
    amd = ("measured on another kind of 2-core machine (an AMD EPYC KVM guest, sessions of "
           "2026-12-21 and 2026-12-22) by the benchmarks named there (bench_default_job.py "
           "--warm 1 --wait-quiet 30, bench_filter_speed.py, and .ci/run on a clean clone); the "
           "claims re-measure on the development machine, whose figures the README quotes; 45 and "
           "120 s: the default job's targets (bench_default_job.TARGET_WARM_S, TARGET_COLD_S)")
    amd_var = ("timed by hand on that machine: a first estimate of BROAD 02 in a fresh numba "
               "cache (NUMBA_CACHE_DIR a new folder), 8 runs of commit 911217c's code in one "
               "session; no command reruns it")
    return [
        L(r"^(\*\*On another kind of 2-core machine the times vary|KVM guest \(2 vCPUs, 23\.5 "
          r"GiB|sessions\.  On 2026-12-22, commit|callers pass, `dualarc\._jit|cold and 53\.6 s "
          r"warm, then 64\.4|131\.1 s and 65\.4 s; the commit|and `3de08e6`, one after the other: "
          r"139\.7|and 26\.5 s against 60\.0|processes used at most 1\.4 s|`911217c`: 126\.0 "
          r"s cold|15\.6 s\): 244\.5 s and 53\.8 s|and `python "
          r"benchmarks/bench_filter_speed\.py` gave|"
          r"`VQF\.updateBatch`'s 2\.16 M|commit `a34475c`, two runs gave|"
          r"clean clone's `CI=true bash \.ci/run` \(no shared|"
          r"one process in 901\.68 s|session; one test failed at)",
          NOT_COMPARED, amd,
          numbers=r"23\.5|2026|12|22|21|118\.9|53\.6|64\.4|27\.2|120|45|131\.1|65\.4|92\.6|"
                  r"63\.7|139\.7|78\.5|131\.0|52\.0|53\.9|26\.5|60\.0|26\.9|55\.5|40\.3|97\.2|40\.9|"
                  r"1\.4|20|126\.0|28\.6|15\.6|244\.5|53\.8|0\.78|2\.16|1\.26|1\.24|3\.15|3\.19|"
                  r"901\.68|1453\.96|15"),
        L(r"^(runs the test files on up to 4 worker|extra; `pyproject\.toml`'s `addopts`|the "
          r"AMD EPYC guest, a clean clone of|`python -m pytest -p no:cacheprovider`|one process "
          r"and 558\.62 s on two workers|the same hour; both passed 1525|\.ci/run` at "
          r"`98c9b2b`, which runs them so)", NOT_COMPARED,
          "measured by hand on the AMD EPYC guest (2026-12-21), the two suite runs named there, "
          "one after the other, and .ci/run on a clean clone; 4: pyproject.toml's "
          "--maxprocesses; 0: pytest-xdist's one-process setting",
          numbers=r"4|0|910\.38|2|558\.62|1525|39|637\.07"),
        L(r"^(fresh numba cache, the same code each time\) took 59\.3)", NOT_REGENERATED,
          amd_var, numbers=r"59\.3|99\.0|8"),
        L(r"accel_bias_std']`, else 0\.1 m/s\^2; `dualarc estimate", CONFIG,
          "FilterConfig.accel_bias_sigma's default for a log that names no sensor "
          "(filter._UNSPECIFIED)", numbers=r"0\.1"),
        L(r"independent review of issue 13: EKF attitude on the manoeuvre axis 0\.04-0\.08",
          NOT_REGENERATED, review),
        L(r"^\s*errors 0\.03-2; complementary filter \(Tables 4\.37-4\.42\) 0\.26 to 128",
          NOT_REGENERATED, review),
        L(r"^\s*4\.43\) 4-27 in calm air, and in turbulence ours is 2-145 times smaller",
          NOT_REGENERATED, review),
        L(r"`confirmation`\)\. Within a factor 1\.5 on every row compared", CONFIG, FACTOR),
        L(r"the bias estimate started at 0\.1 deg/s\) chosen from 128", CONFIG,
          "the hypothesis: the bias estimate started at 0.1 deg/s"),
        L(r"the noise entered as power, tau 3 s, the", CONFIG, "the hypothesis' time constant"),
        L(r"rows no configuration brings within 1\.5, the most rows", CONFIG, FACTOR),
        L(r"read \+9\.81 on z at rest without it look upside down", DEFINITION,
          "gravity, the reading of a z-up accelerometer at rest"),
        L(r"identical to the batch estimate to 1e-12 for", TESTED,
          "tests/test_streaming.py asserts the streaming filter equal to the batch estimate "
          "to 1e-12"),
        L(r"its output runs 0\.2 s behind the newest sample", CONFIG,
          "the input screening's look-ahead (filter.FROZEN_TIME = 0.2 s)"),
        L(r"note, which keeps the default under 1 GB", CONFIG,
          "the target the smoother's size limit is set for (SMOOTH_MAX_SAMPLES; its memory is "
          "measured in docs/reliability.md, peak memory per path)"),
        L(r"says \"longer than its 49 s estimate\", never \"about 0 s", EXAMPLE,
          "the wording of the progress line (49 s: the filter kernel's 48.5 s, rounded)"),
        L(r"^\s*23\.5 GiB, Linux 6\.18, Python 3\.11\.7", CONFIG,
          "the development machine's memory"),
        L(r"benchmarks report the CPU time other processes used meanwhile: under 1 s",
          NOT_REGENERATED, others),
        L(r"^\s*8\.8 s for the suite\):", NOT_REGENERATED, others),
        L(r"^\| `dualarc` on a fresh install \(compiles the kernels\)", CONFIG,
          "the targets of issue 14", numbers=r"120"),
        L(r"^\| `dualarc` again \(kernels cached\), same commit", CONFIG,
          "the targets of issue 14", numbers=r"45"),
        L(r"^\| the test suite on a fresh install", CONFIG, "CI's bound (the brief's 15 "
          "minutes) and issue 14's target", numbers=r"900|15|240"),
        L(r"^\| the test suite on a fresh install", NOT_REGENERATED, "the suite's cold run at "
          "commit 1836d2e, before issue 20's ten-seed tests (history)", numbers=r"224\.7"),
        L(r"processes used 0\.2 s meanwhile\), the cold one", NOT_REGENERATED, others,
          numbers=r"0\.2"),
        L(r"^\s*52 s of wall time \(every estimator of the study", DEFINITION,
          "the difference of the table's cold and warm wall times (89.2 - 37.6 s), rounded"),
        L(r"^240 s target \(other processes used 8\.8 s of CPU meanwhile\)", NOT_REGENERATED,
          others + "; 240 s: issue 14's target", numbers=r"240|8\.8"),
        L(r"their 99 % bands in level flight", CONFIG, "the consistency test's level"),
    ]


# ------------------------------------------------------- conventions, architecture, sensor log
def _small() -> list[Listed]:
    C = partial(Listed, "docs/conventions.md")
    A = partial(Listed, "docs/architecture.md")
    S = partial(Listed, "docs/sensor-log.md")
    gravity = "gravity: what an accelerometer at rest reads (about 9.81 m/s^2, 1 g)"
    checks = "the log checks' thresholds (dualarc.sensors.log, plausibility)"
    return [
        C(r"^\+9\.81 on z\), `\"RFU\"`", DEFINITION, gravity),
        C(r"checked orthonormal \(1e-6\) with determinant", CONFIG, "the check's tolerance"),
        C(r"pitch 10, yaw 40 deg \(NED/FRD\) is, in ENU/FLU", EXAMPLE,
          "an example attitude and its conversion"),
        C(r"\*\*g\*\* is standard gravity, `G0 = 9\.80665 m/s\^2`\. The thesis uses 32\.17",
          DEFINITION, "standard gravity and the thesis's value in its units"),
        C(r"^0\.01 % apart\); the project uses `G0`", DEFINITION,
          "arithmetic: 9.80665 against 9.8054 m/s^2"),
        C(r"^accelerometer at rest reads exactly 1 g\.", DEFINITION, gravity),
        C(r"^`A = -f / g` \(\+1 g level\)", DEFINITION, gravity),
        C(r"a level IMU reads \(0, 0, -9\.81\)", DEFINITION, gravity),
        C(r"\(sensor 7 of each arc reads \+1 g level", DEFINITION, gravity),
        C(r"^magnitude in m/s\^2, 9\.0-10\.5; default standard gravity\. JSBSim's", CONFIG,
          "the accepted range of local gravity", numbers=r"9\.0|10\.5"),
        C(r"^20,000 ft\.", CONFIG, "the trim altitude"),
        A(r"a tilted sensor turning at 5 deg/s with a 0\.3 deg/s z bias", CONFIG,
          "the test's case (tests/test_models.py)"),
        A(r"^[\d.]+ deg in 60 s, with a 10 Hz compass it stays within 1 deg", CONFIG,
          "the test's case", numbers=r"60|10"),
        A(r"^[\d.]+ deg in 60 s, with a 10 Hz compass it stays within 1 deg", TESTED,
          "tests/test_models.py asserts the aided heading within 1 deg", numbers=r"1"),
        S(r"level\) reads \*\*\(0, 0, -9\.81\)\*\*", DEFINITION, gravity),
        S(r"`sensor_combined` in FRD reads about -9\.8 on z at rest", DEFINITION, gravity),
        S(r"^are the opposite \(load-factor\) convention `A = -f / g`, \+1 g", DEFINITION,
          gravity),
        S(r"mounted x-forward / y-left / z-up \(FLU, common with ENU-based software, reads",
          DEFINITION, gravity),
        S(r"^\| `<name>_saturated` for every sensor \| 0 / 1", DEFINITION, "the flag's values"),
        S(r"sensors point radially \*\*inward\*\* \(sensor 7 of each arc", DEFINITION, gravity),
        S(r"^\| `positions` \| M x 3, m, body axes", DEFINITION, "the array's shape"),
        S(r"^\| `axes` \| M x 3 unit sensing axes, body axes \(norm 1 to 1e-9\)", CONFIG,
          "the geometry check's tolerance"),
        S(r"time: the median step must give 1 Hz - 10 kHz", CONFIG, checks),
        S(r"^like it is in milliseconds \(that would be 100 Hz\)", EXAMPLE,
          "the message's wording, with its example rate and factor"),
        S(r"median `\|accel\|` within 0\.2 of 1\.0 -> ", CONFIG, checks),
        S(r"^convert to m/s\^2 \(multiply by 9\.80665\)", DEFINITION, "standard gravity"),
        S(r"^rad/s turns 57 times as far as the reference attitude", DEFINITION,
          "180/pi, the factor a deg/s gyro read as rad/s turns"),
        S(r"^rad/s; its noise is 20x the sensor spec's; or more than 1 % of the samples exceed",
          CONFIG, checks),
        S(r"^\(about 2000 deg/s\)\. A few samples beyond 35 rad/s", CONFIG, checks),
        S(r"^specific force beyond 1e4 m/s\^2", CONFIG, checks),
        S(r"reader\), must be 9\.0-10\.5 m/s\^2 whatever the checks", CONFIG,
          "the accepted range of local gravity"),
        S(r"^\| key \| meaning \| default when absent \|", CONFIG,
          "the defaults of the metadata keys", by="table"),
        S(r"quaternions; NaN before its first and after its last sample and across its gaps: "
          r"PX4 0\.2 s,", CONFIG, "the readers' gap and hold limits (readers_base)"),
        S(r"^ArduPilot 0\.5 s\);", CONFIG, "the readers' gap and hold limits (readers_base)"),
        S(r"older than its maximum age \(ArduPilot airspeed 1 s, magnetometer 0\.5 s", CONFIG,
          "the readers' gap and hold limits (readers_base)"),
        S(r"^0\.5 s; PX4 holds the magnetometer", CONFIG,
          "the readers' gap and hold limits (readers_base)"),
        S(r"^\| \| BROAD \| PX4 ULog \| ArduPilot DataFlash \| ROS 2 bag \|", DEFINITION,
          "the formats' units, conversion factors, message ids and gravity", by="table"),
        S(r"best of 3, on a machine other jobs shared\): a DataFlash log of 60 s at 400 Hz",
          CONFIG, "the benchmark's logs"),
        S(r"specific force, the gyro from the body rates \(bias 0\.2 deg/s \+ 0\.05 deg/s/hr",
          THESIS, "the thesis's simulated gyro bias and slope"),
    ]


# ------------------------------------------------------------- docs/thesis-deviations.md
def _deviations() -> list[Listed]:
    L = partial(Listed, "docs/thesis-deviations.md")
    eq = "the thesis's equation, table and matrix-entry numbers, and the factors of its formulas"
    return [
        L(r"^\| Eq 2\.37, entry \(2,3\)", REFERENCE, eq),
        L(r"^\| Eqs 2\.46-2\.47 \| divide by `q_0` \| Shepperd's method", DEFINITION,
          "the rotation angle where the printed form fails"),
        L(r"thrust line angle `alpha_T0` of E\.15 taken as 0", CONFIG, "the value assumed"),
        L(r"^\| Table E\.7 \| `rho = 0\.001496 slug/ft\^3`", THESIS, "the thesis's density",
          numbers=r"0\.001496"),
        L(r"^\| Table E\.7 \| `rho = 0\.001496 slug/ft\^3`", CONFIG, "the trim altitude",
          numbers=r"20,000"),
        L(r"^\| Table E\.7 \| `g = 32\.17 ft/s\^2`", DEFINITION,
          "arithmetic: 32.17 ft/s^2 against 9.80665 m/s^2"),
        L(r"^\| Table 3\.1 \| `Phi_u` prefactor", REFERENCE, eq),
        L(r"sensor 7 reads \+1 g level, Eqs 3\.1 and 3\.5", DEFINITION,
          "gravity: what an accelerometer at rest reads"),
        L(r"^\| Eq D\.10 \(2,2\)", REFERENCE, eq),
        L(r"^\| Eq D\.17 rows y, z; D\.3 factor 2", REFERENCE, eq),
        L(r"^\| Eq 4\.5 \| `A_z,cg sin\(theta_i\)`", REFERENCE, eq),
        L(r"^\| Eq 4\.6 \| transverse bracket", REFERENCE, eq),
        L(r"^\| Eqs 4\.24, 4\.33 \|", REFERENCE, eq),
        L(r"^\| Eq 4\.26 \| right side", REFERENCE, eq),
        L(r"^\| Eq 4\.28 \|", REFERENCE, eq),
        L(r"^\| Eqs 4\.30/4\.31 \|", REFERENCE, eq),
        L(r"^\| Eqs 4\.5 \"for i = 2\.\.12\" etc\.", REFERENCE, eq),
        L(r"^\| Table D\.1 \| radian column negative for sensors 8-13", THESIS,
          "the thesis's sensor numbers and printed angles"),
        L(r"^\| Table 4\.32 \| study C gyro 0\.4421 deg/s", THESIS,
          "the thesis's printed values and the arithmetic that shows the misprint"),
        L(r"^\| Table 4\.7 \| sigma_v = 1e-2 rad/s\^0\.5", THESIS,
          "the printed sigma_v, its value per sample (sigma_v / sqrt(dt) in deg/s) and the "
          "thesis's simulated gyro noise (sqrt(0.15) deg/s)"),
        L(r"^\| Table 4\.14 \| pitch row missing", THESIS, "the case of the carried row"),
        L(r"^\| Eq 4\.41 \| time constant not given", CONFIG, "the default time constant"),
        L(r"closed-form `Phi` \(equals `expm\(F dt\)` to 1e-12", TESTED,
          "tests/test_thesis_mekf.py checks the closed-form step against expm(F dt)"),
        L(r"^\| Eqs 2\.66-2\.68 \| one linearised update", CONFIG, "the prior of the case"),
        L(r"^\| Table 4\.7, `P0 = 1e9 rad\^2`", THESIS,
          "the thesis's P0 and observation variance, and the relative precision they leave",
          numbers=r"1e-3|1e-14"),
        L(r"^\| `rate_gyro_printed` \| Eqs 4\.1, 3\.12", REFERENCE, eq),
        L(r"^\| `density = \"thesis\"` \| Table E\.7 \| 0\.001496", THESIS,
          "the thesis's density", numbers=r"0\.001496"),
        L(r"^\| `density = \"thesis\"` \| Table E\.7 \| 0\.001496", CONFIG,
          "the trim altitude", numbers=r"20,000"),
        L(r"^\| `ekf_noise = \"table-4\.7\"`", THESIS, "the printed sigma_v"),
        L(r"^\| `ekf_bias_initial_deg_s` \|", CONFIG, "the hypothesis' start of the bias"),
        L(r"^\| `accel_noise_as_psd`, `gyro_noise_as_psd` \|", DEFINITION,
          "arithmetic: 1/sqrt(dt) = 10 at 100 Hz"),
        L(r"^\| `cf_trigger = \"ft/s\^2\"`", DEFINITION,
          "the ratio of m/s^2 to ft/s^2 readings of 1 g (32.17)"),
    ]


def _long_logs(L) -> list[Listed]:
    """docs/reliability.md's long-log and memory sections."""
    chunk = "the chunked path's settings (estimate_to_disk: chunk, context, dtypes)"
    arithmetic = "arithmetic on the table's figures or on the log's bytes per sample"
    smoothed_400k = ("measured with bench_memory.py --samples 400000 --plot when the default "
                     "smoothed a log of 400,000 samples; it now smooths up to "
                     "SMOOTH_MAX_SAMPLES (300,000) and estimates that log causally, so the "
                     "command no longer measures the smoothed default (at 300,000 samples it "
                     "does: claimed below)")
    return [
        L(r"screens the inputs \(with 0\.2 s of", CONFIG, chunk),
        L(r"on 104 s with chunks", CONFIG, "the test's log (tests/test_long_log.py)"),
        L(r"^to 1e-12, its NIS sums being added in another order", TESTED,
          "tests/test_long_log.py compares the health record to 1e-12"),
        L(r"^\(4 bytes per sample, for the health record\), one chunk of inputs and outputs",
          DEFINITION, arithmetic),
        L(r"^the sample intervals \(8 bytes per sample\)", DEFINITION, arithmetic),
        L(r"measures this path alone \(a synthetic single IMU at 100$", CONFIG,
          "the benchmark's log"),
        L(r"^Hz, seeded, that rests 10 s of every minute", CONFIG, "the benchmark's log"),
        L(r"Measured with `python benchmarks/bench_memory.py` \(default: 10 M samples", CONFIG,
          "the benchmark's sizes"),
        L(r"^the synthetic single IMU of `bench_long_log\.py` \(100 Hz, seeded\)", CONFIG,
          "the benchmark's log"),
        L(r"^\| path \| samples \| peak \| what is left \|", CONFIG,
          "the log's length, and the paths' own limits", by="table", column=1),
        L(r"^\| path \| samples \| peak \| what is left \|", DEFINITION,
          "the log's and the result's bytes per sample (below), times 10 million",
          by="table", column=3),
        L(r"^samples\) under 1 GiB on every CLI path \(862-984 MiB", DEFINITION, arithmetic),
        L(r"^reference on every sample, at 1\.01-1\.03 x 10\^9 bytes\)", DEFINITION, arithmetic),
        L(r"^array of the in-memory causal run, and that a CSV log is held once: 1\.00 times",
          TESTED, "tests/test_long_log_memory.py measures how many times the CSV log's arrays "
          "are held"),
        L(r"the filter took its chi-square quantiles from `scipy\.stats` \(47 MiB", NOT_REGENERATED,
          "what dropping scipy.stats saved when it was dropped (issue 21), measured by hand "
          "then; the filter no longer imports it, so no command measures that saving (importing "
          "scipy.stats after an estimate adds 38 MiB with this machine's scipy 1.17.1)"),
        L(r"^block: 240 bytes per sample beyond the log", NOT_REGENERATED,
          "measured by hand when estimate was trimmed (issue 21); 200 is arithmetic"),
        L(r"^without int64 copies; PX4's ULog headers are walked 4 MiB at a time", CONFIG,
          "the readers' block size"),
        L(r"^Not under 1 GB at 10 M samples, and why", CONFIG, "the target"),
        L(r"^chunk whole for every read in it \(2\.2 s a read of 65,536 rows", NOT_REGENERATED,
          "timed by hand (h5py reading 65,536 rows of a 10 M-row gzip chunk, issue 21); the "
          "code that read such chunks by h5py is gone", numbers=r"2\.2"),
        L(r"^chunk whole for every read in it \(2\.2 s a read of 65,536 rows", CONFIG,
          "the block read and the file's length", numbers=r"10"),
        L(r"^gzip chunk per dataset \(240 MB of the gyro's, 320 MB of the reference's",
          DEFINITION, "10 million rows of 3 and 4 float64 values"),
        L(r"^keeping 8 bytes per sample whose sensors are not all valid", DEFINITION,
          "a float64 trace per such sample (specific_force.SlicedSpecificForce.noise_std)"),
        L(r"`np\.nanmedian` of the whole arrays, 3,437 MiB\)", NOT_REGENERATED,
          "measured by hand at main 78b32be (bench_memory.py --paths api-array --src), before "
          "the unit check's medians were taken in blocks; that code is gone"),
        L(r"^log holds 131 MiB beyond the log \(1,508 against 1,377 MiB\)", DEFINITION,
          arithmetic + " (the array rows' peak less the log's resident memory; both "
          "claimed in the table and the paragraph; 1 GB the target)"),
        L(r"^GB at 10 M samples\.$", CONFIG, "the target"),
        L(r"^array alone 687 MiB\), and building it peaks at", DEFINITION,
          "the array's bytes: 10 million samples x 9 float64 readings", numbers=r"687"),
        *_api_long_log(L, arithmetic),
        L(r"\*\*The smoothed default\*\* \(`dualarc estimate` and `dualarc\.estimate`\): "
          r"about 2 KiB", NOT_REGENERATED, smoothed_400k),
        L(r"^plan, the backward pass its flipped copies\): [\d.]+ GB at 1 M samples, [\d,]+ MiB",
          NOT_REGENERATED, smoothed_400k + "; the 1 M figure from when it smoothed 1 M samples"),
        L(r"^`dualarc\.estimate`: [\d,]+ MiB\) and [\d,]+ MiB \(hdf5\) at 400,000",
          NOT_REGENERATED, smoothed_400k),
    ]


def _api_long_log(L, arithmetic: str) -> list[Listed]:
    """docs/reliability.md's "The API on a long log"."""
    nbytes = ("the bytes of the mapped result (216 a sample) or of the inputs (gyro and "
              "accelerometer float64, 48 a sample; the float64 time base, 8), times 10 million")
    return [
        L(r"^NIS to 1e-12 \(summed chunk by chunk; `tests/test_long_log_api\.py`", TESTED,
          "tests/test_long_log_api.py compares the health record to 1e-12"),
        L(r"^mapping of the folder is left once the last view is collected\)\. The result is 216",
          DEFINITION, nbytes),
        L(r"^sample for a 6-state filter \(2,060 MiB at 10 M samples\) in files", DEFINITION,
          nbytes),
        L(r"the input itself takes 560 MB: the caller's gyro and", DEFINITION, nbytes),
        L(r"^accelerometer arrays \(float64\) 480 MB, the time base the log builds", DEFINITION,
          nbytes),
        L(r"^peak is [\d,]+ MiB \(855 MB\): under 1 GB with 145 MB to spare", DEFINITION,
          arithmetic + " (the peak in bytes, 1 GB less it)", numbers=r"855|1|145"),
        L(r"^0a2b53a\) it took 1,273 MiB", NOT_REGENERATED,
          "measured by bench_memory.py api-top-flu at 0a2b53a (the fields turned and copied "
          "whole), the code since changed"),
    ]


# --------------------------------------------------------------------------- docs/reliability.md
def _reliability() -> list[Listed]:
    L = partial(Listed, "docs/reliability.md")
    bad = ("the bad inputs and the messages that the tests each row of the failure-mode "
           "table names write and assert")
    checks = "the thresholds of the checks (dualarc.sensors.plausibility, sensors.log)"
    limits = "the limits of dualarc.sensors.log (NPZ_MAX_ELEMENTS, NPZ_BYTES_PER_SAMPLE, ...)"
    fault = ("the fault table's thresholds and settings (the filter's screening, models and "
             "FilterConfig)")
    return [
        # the one failure-mode table: the estimator's rows by column (1: the fault, 2: how it
        # is detected, 3: what the filter does, 4: the verdict), the not-detectable rows, the
        # missing-rows row, then every other row (the bad inputs and their messages)
        L(r"^\| estimator \|", CONFIG, fault, column=1),
        L(r"^\| estimator \|", CONFIG, fault, column=2),
        L(r"exactly those 20 flagged, the roll error within 0\.1 deg of the clean run's", TESTED,
          "tests/test_faults.py::test_gyro_spikes_are_screened_held_over_and_named asserts the "
          "roll error within 0.1 deg of the clean run's", numbers=r"0\.1"),
        L(r"bank whose accelerometer starts 0\.5 s late starts at 30 deg", TESTED,
          "the test log's bank, where tests/test_bad_inputs.py::test_an_accelerometer_that_"
          "starts_late_levels_from_its_first_valid_samples asserts the start (within 0.3 deg)",
          numbers=r"30"),
        L(r"\(test: a magnet flagged within 0\.1 s, the heading held within 0\.5 deg", TESTED,
          "tests/test_magnetometer.py::test_disturbance_is_detected_at_once_and_rejected "
          "asserts both bounds", numbers=r"0\.1|0\.5"),
        L(r"its bias NEES is inside its band on 10 of 10 seeds", TESTED,
          "tests/test_consistency.py asserts the band on every seed", numbers=r"10"),
        L(r"where the 10 s test alone left it 15\.2 deg off, 9 sigma", NOT_REGENERATED,
          "python benchmarks/fault_table.py before MagneticRejection.follow_test (its parent "
          "commit); tests/test_faults.py runs the case without the second test and asserts it "
          "unflagged and over 3 deg further off", numbers=r"15\.2|9"),
        L(r"about 30 s in the tumble", NOT_REGENERATED,
          "arithmetic: heading_std^2 2 tau (90 deg^2 s) over the tumble's heading variance "
          "(its sigma about 1.7 deg, fault_table's heading columns); no command prints it",
          numbers=r"30"),
        L(r"^\| estimator \|", CONFIG, "the settings of the tests' scenarios in this column "
          "(durations, amplitudes, rates, counts, the times after a fault) and FilterConfig's "
          "(2 s of spread, 6 s windows); its results are claimed (fault_table, fault_tests)",
          column=3),
        L(r"^\| estimator \|", CONFIG, fault, column=4),
        L(r"^\| not detectable \| \*\*Gyro scale errors other than deg/s\*\*", EXAMPLE,
          "examples of a scale error, and the factor looked for (180 / pi, rounded)"),
        L(r"spec\*\* \(noise below 0\.05 deg/s, calmest stretch below 0\.1 deg/s",
          CONFIG, checks),
        L(r"^\| BROAD \| rows missing from the trial", NOT_REGENERATED, "issue 21's report",
          numbers=r"25"),
        L(r"^\| BROAD \| rows missing from the trial", CONFIG,
          "dualarc.readers_rows.ROWS_FALSE_ALARM", numbers=r"1e-8"),
        L(r"^\| BROAD \| rows missing from the trial", TESTED,
          "the message of tests/test_missing_rows.py's synthetic trial, 30 rows removed (the "
          "test asserts the row and the gap)"),
        L(r"\*\*Time in the wrong unit that still gives 1 Hz - 10 kHz\*\*", CONFIG, checks),
        L(r"\*\*A wrong `gravity_m_s2` inside 9\.0-10\.5\*\*", CONFIG, checks),
        L(r"^\| category \| failure mode \| detected as \|", TESTED, bad, by="table"),
        L(r"value above 35 rad/s\) missed every realistic log", CONFIG, checks,
          numbers=r"35"),
        L(r"over 0\.2 s windows the gyro read as rad/s", CONFIG, checks),
        L(r"\*Accelerometer rotation\*: in 1 s windows where", CONFIG, checks),
        L(r"^`f` is mostly gravity\) and the accelerometer's direction turned by more than 2",
          CONFIG, checks),
        L(r"\*Sensor spec\* \(simulated logs\): the gyro's white noise 20x", CONFIG, checks),
        L(r"^\(0\.3-5x confirms rad/s\)", CONFIG, checks),
        L(r"\*Peak\*: more than 1 % of the samples beyond 35 rad/s", CONFIG, checks),
        L(r"\*Two of three weak signs\*: the white noise", CONFIG, checks),
        L(r"^sample \(3 deg/s as rad/s; MEMS gyros have 0\.01-0\.5 deg/s", CONFIG, checks),
        L(r"^preset has 5\.7\); the calmest tenth", THESIS,
          "the thesis preset's gyro noise per sample (docs/thesis-deviations.md: 5.73 deg/s)"),
        L(r"^at more than 0\.1 \(6 deg/s; `\|mean w\|` over 1 s windows", CONFIG, checks),
        L(r"^where the accelerometer is steady, gravity turned at more than 0\.2 rad/s", CONFIG,
          checks),
        L(r"^\(570 deg/s as rad/s\)", CONFIG, checks),
        L(r"A few samples beyond 35 rad/s in an otherwise plausible log", CONFIG, checks),
        L(r"^\(`table-4\.26`, 0\.03 deg/s of noise\) in the gentle 30 deg turn", CONFIG,
          "the preset's noise and the turn of the one case missed"),
        L(r"an entry declaring more than `NPZ_MAX_ELEMENTS` = 2\*\*31 elements", DEFINITION,
          "arithmetic on the limit: 2**31 float64 values"),
        L(r"^70 times the gyro of a 10-million-sample log\)", DEFINITION,
          "arithmetic on the limit"),
        L(r"an entry inflating to more than `NPZ_BYTES_PER_SAMPLE` = 8 KiB", CONFIG, limits),
        L(r"with a floor of `NPZ_FREE_BYTES` = 64 MiB", CONFIG, limits),
        L(r"an entry over 64 MiB stored at a compression ratio above", CONFIG, limits),
        L(r"A damaged header \(numpy's parser raising", TESTED, bad),
        L(r"^archives that declare 3 GB; `tests/test_npz_limits.py`\)", TESTED,
          "tests/test_npz_limits.py writes the archives"),
        L(r"^long log \(10 million samples is 0\.6 GB\)", DEFINITION,
          "arithmetic: 10 million samples of the log's float64 fields"),
        L(r"a daemon thread polls every 0\.25 s", CONFIG,
          "executors.PARENT_POLL_S, the watchdog's poll"),
        L(r"^SIGKILL and requires both workers gone within 5 s \(measured: at most [\d.]+ s, "
          r"one 0\.25 s poll and the test's 0\.05 s wait\)", CONFIG,
          "executors.PARENT_POLL_S and the test's polling sleep", numbers=r"0\.25|0\.05"),
        L(r"^SIGKILL and requires both workers gone within 5 s", TESTED,
          "tests/test_sweep_integrity.py asserts the workers gone within 5 s", numbers=r"5"),
        L(r"`ok`, the tilt error stays within 3 times the filter's own tilt sigma", CONFIG,
          "the test's bound (3 sigma) and its start (6 s)"),
        L(r"^degraded with its reason named\. 3 sigma: a consistent filter's", DEFINITION,
          "the chi-square(2) tail beyond 3 sigma: exp(-9/2) = 1.1 %"),
        L(r"^beyond it with probability at most 1\.1 % at a sample", DEFINITION,
          "the chi-square(2) tail beyond 3 sigma: exp(-9/2) = 1.1 %"),
        L(r"^the /sigma column of `python benchmarks/fault_table\.py`\)\. The first 6 s", CONFIG,
          "the test's start (SETTLE, tests/test_faults.py)"),
        L(r"^the low-pass starts at the median specific force of the first 0\.1 s", CONFIG,
          "the levelling window"),
        L(r"sigma at most before 6 s on the oscillation; [\d.]+ deg, [\d.]+ sigma, for a tumble",
          CONFIG, "the test's start (6 s) and the tumble's rate", numbers=r"6|17"),
        L(r"^\| case \| tilt \(heading\) max \(largest ratio to sigma\), verdict", CONFIG,
          "the cases' settings", by="table", column=0),
        L(r"^\| case \| tilt \(heading\) max \(largest ratio to sigma\), verdict", CONFIG,
          "the time after the fault of the check", by="table", column=1, numbers=r"5|6"),
        L(r"^north-east attitude covariance\) from 6 s on", CONFIG, "the test's start"),
        L(r"^### Rows missing from a BROAD trial", CONFIG,
          "the test's settings (dualarc.readers_rows: the MAD's Gaussian factor, the tail's "
          "99th percentile, ROWS_FALSE_ALARM, ROWS_ISOLATION) and the benchmark's (20 places, "
          "3, 10 and 30 rows; 22 trials)", by="section",
          numbers=r"1\.4826|99|1e-8|2|3|10|20|22|30|440"),
        L(r"^### Rows missing from a BROAD trial", NOT_REGENERATED,
          "the maxima of z, the tail shapes and the first version's false alarms, measured by "
          "hand when the test was chosen, and the reference's turn across 30 rows before the "
          "test (the thresholds and the gaps found are claimed: rel_broad_benchmark_rows)",
          by="section"),
        L(r"^1\.67 deg, still 16 sigma", DEFINITION,
          "restates the table's bias ramp in motion (claimed there)"),
        *_long_logs(L),
    ]


# --------------------------------------------------------------------------- docs/estimators.md
def _estimators() -> list[Listed]:
    L = partial(Listed, "docs/estimators.md")
    models = "the models' settings (low-pass, thresholds, windows: their classes' defaults)"
    tuning = "the filter's defaults (FilterConfig, the kernel's rates and gates)"
    limits = "the settings of python benchmarks/bench_limits.py's runs (claimed: their results)"
    bands = "the 99 % chi-square bands of a 12-run average (consistency.band): arithmetic"
    madgwick = ("a computation by hand of ahrs Madgwick.updateIMU's effective gain at one "
                "attitude and one measurement, which the text does not name and which was not "
                "kept, when the BROAD reader's change to z-down body axes moved Madgwick's "
                "column; a property of ahrs, not of this code")
    return [
        L(r"^\| `Gravity` \| gravity from the accelerometer, low-passed \(3 s\)", CONFIG, models),
        L(r"^\| `ZeroRate` \| at rest \(VQF's detector, plus a load factor of 1 g", CONFIG,
          models),
        L(r"^\| `CoordinatedTurn` \|", CONFIG, models),
        L(r"^\| `Magnetometer` \| heading only", CONFIG, models),
        L(r"navigation axes \(tilt 2 deg, heading 10 deg\) and rotated", CONFIG,
          tuning),
        L(r"`R\(q_I\)` \(about the low-pass's group delay, 3 s", CONFIG, models),
        L(r"`update_rate_hz` \(200 Hz by default", CONFIG, tuning),
        L(r"NIS gate; after 2 s of consecutive", CONFIG, tuning),
        L(r"^rejections, or at once for a gross error \(more than 60 deg", CONFIG, tuning),
        L(r"the same compiled step \(equal to 1e-12, tested\)", TESTED,
          "tests/test_streaming.py: streaming equals batch to 1e-12"),
        L(r"consumer-MEMS defaults \(bias walk 1e-4 rad/s\^1\.5", CONFIG, tuning),
        L(r"^factor 2 %, accelerometer bias 0\.1 m/s\^2\)", CONFIG, tuning),
        L(r"unobservable axes stay bounded\) and the estimate clipped at 5 deg/s", CONFIG,
          tuning),
        L(r"^\| (?:02 slow rotation B|15 fast translation A) \|", REFERENCE,
          "the BROAD trial numbers", numbers=r"02|15", column=0),
        L(r"renormalisation, i\.e\. its effective gain, depends on the body axes", NOT_REGENERATED,
          madgwick),
        L(r"^one frame, 0\.984 in the other\)", NOT_REGENERATED, madgwick),
        L(r"^the mean squared errors over 10 s blocks", CONFIG, "the block length",
          numbers=r"10"),
        L(r"trial 15 is 5 % below VQF \(0\.4454", DEFINITION,
          "arithmetic on the claimed 0.4454 and 0.4705", numbers=r"5"),
        L(r"^Both trials are 3 minutes long and undisturbed", CONFIG, "the trials' length"),
        L(r"^longer runs and in turns about the vertical \(`tests/test_magnetometer\.py`: a 23",
          CONFIG, "the test's case"),
        L(r"^2 minutes with a 0\.3 deg/s vertical bias", CONFIG, "the test's case"),
        L(r"^magnetometer holds it within 1\.5 deg; a magnet in the room is flagged within 0\.1 s",
          TESTED, "tests/test_magnetometer.py asserts both"),
        L(r"^and after 60 s of rejection the field is used with twice", CONFIG,
          "MagneticRejection's settings"),
        L(r"^Aircraft, the 100 s banked turn \(`turn60`: 20 s level, 60 deg bank held 60 s\)",
          CONFIG, "the manoeuvre"),
        L(r"^\(gyro bias 0\.2 deg/s per axis unknown to every filter\)", THESIS,
          "the thesis's simulated gyro bias"),
        L(r"^roll / pitch error after 20 s \(deg\), mean of 2 runs", CONFIG,
          "the scoring window"),
        L(r"the roll stays within a degree through the 60 s turn on both", DEFINITION,
          "a range of the table above (claimed there)", numbers=r"60"),
        L(r"^plants, where every accelerometer-aided peer loses 38-68 deg", DEFINITION,
          "a range of the table above (claimed there), rounded"),
        L(r"^does it \(the generic filter, which trusts the low-passed accelerometer, loses 43-73",
          DEFINITION, "a range of the table above (claimed there), rounded"),
        L(r"\*\*Severe turbulence \(MIL-F-8785C, probability 1e-5\)", CONFIG,
          "the turbulence's probability level and the issue's 2 deg target"),
        L(r"^these sources, and 0\.2 deg/s over the 80 s gives the 10 deg of gyro integration",
          DEFINITION, "arithmetic: 0.2 deg/s x 80 s = 16 deg at most, 10 deg in the table"),
        L(r"^true gyro bias \(a TRUTH-FED initialisation, bias variance 1e-12\)", CONFIG,
          "the experiment's setting"),
        L(r"deg roll and air data [\d.]+-[\d.]+ deg \(3 to 30 s low-pass\)", CONFIG,
          limits + ": the low-pass time constants", numbers=r"3|30"),
        L(r"^air data gives [\d.]+-[\d.]+ deg \(3 s low-pass\)", CONFIG,
          limits + ": the low-pass time constant", numbers=r"3"),
        L(r"^median at a 3 s low-pass and [\d.]+ deg at 10 s", CONFIG,
          "the low-pass time constants", numbers=r"3|10"),
        L(r"^the scale of the low-pass; `bench_limits\.py` forms it in NED after 20 s\)", CONFIG,
          "the scoring window of bench_limits.py", numbers=r"20"),
        L(r"^\(`Gravity\(bias_lag=False\)`\) a sensor turning steadily at 23 deg/s", CONFIG,
          "the test's case (tests/test_filter_rotation.py)", numbers=r"23"),
        L(r"^estimate runs into its clip \([\d.]+ deg/s off at the end of 120 s\)", CONFIG,
          "the test's case (tests/test_filter_rotation.py)", numbers=r"120"),
        L(r"^0, after 20 s\)\.", CONFIG, "the test's scoring window"),
        L(r"\*\*GNSS\*\*: 0\.26-0\.32 deg roll, 4-5x the true-acceleration bound", DEFINITION,
          "ranges and ratios of the table above (claimed there)"),
        L(r"^bound is not reachable with 0\.1 m/s fixes at 10 Hz", CONFIG, "the GNSS's settings"),
        L(r"^improves the GNSS and the roll error follows the filter's own sigma", CONFIG,
          limits + ": the GNSS fixes' std and rate", numbers=r"0\.1|10"),
        L(r"^\(sigma [\d.]+\), at 100 Hz [\d.]+ \([\d.]+\), 0\.01 m/s at 10 Hz", CONFIG,
          limits + ": the GNSS fixes' std and rate", numbers=r"100|0\.01|10"),
        L(r"^the true acceleration [\d.]+\. Pitch in the 60 deg bank", CONFIG,
          "the turn's bank", numbers=r"60"),
        L(r"^by 90 and 200 deg gives the same pitch and roll to 1e-6 rad", TESTED,
          "tests/test_filter.py::test_gnss_mode_is_heading_independent asserts atol=1e-6 rad"),
        L(r"^compiled loop [\d.]+, packaging and health record [\d.]+\), diagonal", NOT_COMPARED,
          "the remainder of bench_mekf.py's split (its total less three parts timed apart, "
          "which it prints): -0.03 to 2.6 us over four reruns on the shared machine, so no "
          "claim compares it", numbers=r"1\.3"),
        L(r"^run; timings move by 20-40 % with the load", NOT_REGENERATED,
          "the spread of the speeds on the shared machine, seen over reruns"),
        L(r"while other jobs ran \(load average 1\.8\), one$", NOT_REGENERATED,
          "the machine's load average while bench_filter_speed.py ran (uptime), not a result"),
        L(r"\*\*Covariance\*\*: the fused 6 x 6 block", DEFINITION, "the states' counts"),
        L(r"^Synthetic tumble, 60 s, seeds 0-9", CONFIG, "the test's case"),
        L(r"^seeds of each seed's figure\), forward -> smoothed: tilt RMS", CONFIG,
          "the start's window (the test's)", numbers=r"5"),
        L(r"^-> [\d.]+ deg, bias RMS [\d.]+ -> [\d.]+ deg/s per axis, tilt NEES \(2 dof, "
          r"samples 5 s apart", CONFIG, "the NEES's sample spacing (the test's)", numbers=r"5"),
        L(r"seeds inside the 99 % band, tilt 0\.82-3\.80, bias 1\.49-5\.13\):", DEFINITION,
          bands),
        L(r"^GNSS \(`tests/test_smoother\.py` asserts it on the built-in plant's six 10 s cases\)",
          CONFIG, "the cases' length"),
        L(r"^of 0\.15 deg is not reached: the 10 s manoeuvres start from a 2 deg prior", CONFIG,
          "the issue's target and the cases' settings"),
        L(r"^that 10 s of 0\.1 m/s velocity fixes cannot pin down", CONFIG, "the cases' settings"),
        L(r"^pitch stays at 0\.18-0\.21 deg\.", DEFINITION,
          "a range of the GNSS-aiding table (claimed there)"),
        L(r"^of the 22 trials \(the target, 10 % below on average, is not met\)", CONFIG,
          "the issue's target"),
        L(r"`band\(dof, runs\)` the 99 % chi-square band", CONFIG, "the band's level"),
        L(r"\(`tests/test_consistency\.py`\)\.  What it shows \(12 runs per seed, 99 % bands",
          CONFIG, "the band's level"),
        L(r"^0\.82-3\.80, bias 1\.49-5\.13\):", DEFINITION, bands),
        L(r"the accelerometer's white noise and the gyro's angle random walk over the 3 s",
          CONFIG, models),
        L(r"^pytest tests/test_consistency\.py`, 144 s on the 2-core machine at commit",
          NOT_REGENERATED, "the test file's run time at the commit named"),
        L(r"^time-averaged NEES, their range, and on how many seeds it is inside the 99 % band",
          CONFIG, "the band's level"),
        L(r"^0\.82-3\.80, heading 0\.26-2\.36, bias 1\.49-5\.13\):", DEFINITION, bands),
        L(r"^\| case \| aiding \| tilt \| heading \| bias \|", CONFIG,
          "the cases' settings and the counts below the band", by="table",
          numbers=r"30|100|60|9"),
        L(r"the complementary filter of Eq 4\.41 with dynamic re-initialisation \(thresholds",
          THESIS, "the thesis's thresholds"),
        L(r"^0\.0005 g\), trigger events in the output", THESIS, "the thesis's thresholds"),
        L(r"reproduces Tables 4\.3/4\.4 at round-off: 2\.5e-14 deg here, 2\.8e-14 deg in the",
          THESIS, "the thesis's value", numbers=r"2\.8e-14"),
        L(r"reproduces Tables 4\.3/4\.4 at round-off: 2\.5e-14 deg here", DEFINITION,
          "the study table's SD array figure (claimed in docs/study.md)", numbers=r"2\.5e-14"),
        L(r"^freezes at its initial value \(21\.8 deg pitch and 38\.4 deg roll error", DEFINITION,
          "the closed-loop array's errors claimed in docs/study.md's table"),
        L(r"^With the thesis's sensor noise \(0\.00387 g per sensor, more than ten times the",
          THESIS, "the thesis's noise and threshold"),
        L(r"^threshold\) the two readings of a pair differ by noise of about 0\.0055 g",
          DEFINITION, "arithmetic: sqrt(2) x 0.00387 g"),
        L(r"^it behaves\. Its time constant is not published \(parameter `tau`, default 1 s\)",
          CONFIG, "the default time constant"),
        L(r"checks that this preset \*is\* Table 2\.5: on 10 s of Phase III", CONFIG,
          "the test's case"),
        L(r"^to 1e-9 in the quaternion and 1e-11 rad/s in the bias", TESTED,
          "tests/test_thesis_mekf.py asserts both tolerances"),
        L(r"^the one filter against `expm\(F dt\)` and Van Loan's `Q` \(exact at `w = 0`; a "
          r"relative 1e-7", TESTED, "tests/test_thesis_mekf.py asserts it"),
        L(r"^`Q` at 3\.7 rad/s, where the closed form neglects", CONFIG, "the test's rate"),
        L(r"against a 1e-3 \(m/s\^2\)\^2 observation", THESIS,
          "the thesis's observation variance"),
        L(r"only in its 1e-14 relative digits, and two correct implementations", DEFINITION,
          "arithmetic: 1e-3 against 1e9 x g^2"),
        L(r"Parameters: `MekfParameters\.table_4_7\(\)` \(thesis: P0 = diag\(1e9, 1e-4\)", THESIS,
          "the thesis's parameters (Table 4.7)"),
        L(r"^sigma_v 1e-2 rad/s\^0\.5, which is 5\.73 deg/s per sample", THESIS,
          "the thesis's sigma_v per sample, and its simulated gyro noise"),
        L(r"^the true attitude with an alignment error drawn from P0 = \(1 deg\)\^2", CONFIG,
          "the prior of the alignment"),
        L(r"^excluded\): 0\.0134 / 0\.0134 / 0\.0105 m/s\^2 per axis for the thesis device",
          DEFINITION, "the least-squares specific force's sigma (claimed in docs/design.md) and "
          "one accelerometer's thesis noise"),
        L(r"^inside the 99 % band of the run average \(`chi2\(dof R\) / R`; tilt 0\.82-3\.80",
          DEFINITION, bands),
        L(r"^band 0\.26-2\.36\)\. Earlier, the private MEKF's Monte Carlo tests", DEFINITION,
          bands),
        L(r"^the fraction of samples inside the 95 % bounds is no usable test", CONFIG,
          "the bounds' level"),
        L(r"^\| BROAD 02 slow rotation B: inclination RMSE \| 0\.429 deg \(test bound 0\.71\)",
          CONFIG, "tests/test_readers.py's bound", numbers=r"0\.71", column=1),
        L(r"^\| BROAD 15 fast translation A \| 0\.447 deg \(test bound 0\.47\)", CONFIG,
          "tests/test_readers.py's bound", numbers=r"0\.47", column=1),
        L(r"^\| (?:BROAD 02|BROAD 15) ", REFERENCE, "the BROAD trial numbers",
          numbers=r"02|15", column=0),
        L(r"^own z-up axes, converted back the same way\) scores exactly the published 0\.43 / "
          r"0\.47 deg", TESTED, "tests/test_readers.py asserts VQF's published scores"),
    ]


# --------------------------------------------------------------------------- docs/plant.md
def _plant() -> list[Listed]:
    L = partial(Listed, "docs/plant.md")
    cond = "the thesis's flight condition and manoeuvres (300 kt, 20,000 ft, 10 s)"
    turn = "the turn manoeuvres' profile and the control laws' gains (plant/scenarios.py)"
    return [
        L(r"^the three 10 s manoeuvres at 300 kt and 20,000 ft", THESIS, cond),
        L(r"^\(a digital flight-control computer at 100 Hz\)", CONFIG, "the control rate"),
        L(r"^identical results \(tested to 1e-12\)", TESTED,
          "tests/test_plant.py compares the numba and Python paths to 1e-12"),
        L(r"^Oracles: constant-rate attitude against Eq 2\.52 \(error 5e-11 rad", TESTED,
          "tests/test_plant.py's oracles (their tolerances)"),
        L(r"^torque-free tumbling with the full inertia tensor conserves NED angular momentum",
          TESTED, "tests/test_plant.py's oracles (their tolerances)"),
        L(r"^kinetic energy \(1e-12\)", TESTED, "tests/test_plant.py's oracles"),
        L(r"^ISA at the current altitude by default \(0\.6527 kg/m\^3, 0\.0012664 slug/ft\^3",
          DEFINITION, "the ISA density at 20,000 ft (claimed in docs/thesis-deviations.md)"),
        L(r"uses the constant 0\.001496 slug/ft\^3 of Table E\.7", THESIS,
          "the thesis's density"),
        L(r"^ISA at about 15,000 ft\)", DEFINITION,
          "the ISA altitude of that density (claimed in docs/thesis-deviations.md)"),
        L(r"^## Trim \(300 kt TAS, 20,000 ft, straight and level\)", THESIS, cond),
        L(r"^\| thesis 0\.001496 slug/ft\^3 \|", THESIS, "the thesis's density",
          numbers=r"0\.001496", column=0),
        L(r"`C_m_alphadot = -11`\)\. The trimmed aircraft holds its state exactly for 10 s",
          TESTED, "tests/test_plant.py holds the trim for 10 s"),
        L(r"^\(light 1e-2, moderate 1e-3, severe 1e-5\)", CONFIG,
          "MIL-F-8785C's probabilities of exceedance"),
        L(r"^1000 ft; exact discretisation \(Van Loan\)", CONFIG,
          "MIL-F-8785C's low-altitude limit"),
        L(r"^The thesis runs severe turbulence \(sigma 21\.05 ft/s at 20,000 ft\)", TESTED,
          "MIL-F-8785C's severe sigma at 20,000 ft and the thesis's scale length "
          "(tests/test_turbulence.py asserts the intensity)"),
        L(r"^peaks are then 2\.0 sigma \(42 ft/s\) in the median and 2\.85 sigma \(60 ft/s\)",
          TESTED, "printed by python -m pytest -n 0 -s tests/test_turbulence.py -k "
          "thesis_condition (200 seeds; it asserts the median within 1.5-3 sigma)"),
        L(r"^matching the 50-60 ft/s of Tables 3\.4-3\.6", THESIS, "the thesis's gust peaks"),
        L(r"\"up to 0\.47 m/s\^2\"; the figure depends on the runs", NOT_REGENERATED,
          "issue 13's review, quoted"),
        L(r"^degree 2 and a slope continuous in time: the per-sample jump falls by about `T/dt`",
          DEFINITION, "arithmetic on the jump table (claimed there): 0.305 / 0.028"),
        L(r"^multiplied by `sqrt\(int Phi/\(1 \+ \(omega T\)\^2\) / int Phi\)`, 0\.992 \(u\)",
          TESTED, "tests/test_turbulence.py checks the intensity ratio against the transfer "
          "function"),
        L(r"^frequency\); the 3 dB point is `1/\(2 pi T\)` \(3\.2 Hz at 0\.05 s\)", DEFINITION,
          "arithmetic: 1/(2 pi 0.05 s)"),
        L(r"^finite size averaging the gust field: the chord over the airspeed is 3\.45 m",
          DEFINITION, "the thesis aircraft's chord over 300 kt"),
        L(r"Tests: `tests/test_turbulence\.py` \(the jump at least 5 times", TESTED,
          "tests/test_turbulence.py asserts it"),
        L(r"^10 s from trim at 300 kt and 20,000 ft; Phase I an elevator", THESIS, cond),
        L(r"^aileron \(asymmetric flap\) and rudder, Phase III both; loads up to 3\.5 g", THESIS,
          "the thesis's envelope (its text)"),
        L(r"^change in one 0\.01 s step 0\.1985 deg in pitch", THESIS,
          "the thesis's envelope (its text)"),
        L(r"^22 deg/s\); turbulence peaks of 50-60 ft/s", THESIS, "the thesis's envelope"),
        L(r"^\| scenario \| peak p \| peak q \| max n_z \| largest change per 0\.01 s \|", CONFIG,
          "the sample step"),
        L(r"^\| phase1 \(elevator\) \|", THESIS, "the thesis's values", numbers=r"0\.1985"),
        L(r"^\| phase2 \(aileron, rudder\) \|", THESIS, "the thesis's values",
          numbers=r"0\.2206"),
        L(r"roll \(the specific force stays on body z while the aircraft is banked\)\. 100 s",
          CONFIG, turn),
        L(r"^from the trim \(300 kt, 20,000 ft\): 20 s straight and level", CONFIG, turn),
        L(r"^60 deg \(`turn30`: 30 deg\), right wing down, over 20-25 s", CONFIG, turn),
        L(r"^roll-out over 85-90 s; wings level to 100 s", CONFIG, turn),
        L(r"the rate of the bank command is the roll-rate feed forward \(peak 19 deg/s\)",
          DEFINITION, "the bank command's largest rate (arithmetic on its profile)"),
        L(r"^aerodynamic model \(per g: alpha \+8\.0 deg, elevator -18\.6 deg, drag \+12\.9 kN",
          DEFINITION, "the feed forwards computed from the linear aerodynamic model "
          "(plant/scenarios.py)"),
        L(r"^Measured over the hold, 30-85 s", CONFIG, "the hold window"),
        L(r"^\| scenario \| bank \(mean, range\) \|", DEFINITION, "1/cos 60 deg, and the scenario",
          by="table", numbers=r"1|60|2\.000|1\.155"),
        L(r"^\| scenario \| bank \(mean, range\) \|", CONFIG, "the seed", by="table",
          numbers=r"0", column=0),
        L(r"^`n_z` is the body-z part of the 2 g \(angle of attack about", DEFINITION,
          "2 g is 1/cos 60 deg", numbers=r"2"),
        L(r"^0\.2 deg above the command in `turn60`", DEFINITION,
          "the table's bank less the command (claimed there)"),
        L(r"^the turn against `k_phi`\)\. Airspeed stays within [\d.]+ kt of 300 kt", CONFIG,
          "the trim airspeed", numbers=r"300"),
        L(r"^re-measured with the machine quiet\): one 10 s Phase III run with severe",
          CONFIG, "the benchmark's case"),
        L(r"^f16 trimmed at the same condition flies 10 s in 10 ms", CONFIG,
          "the JSBSim rate and the benchmark's flight", numbers=r"10|120"),
        L(r"^`fly_jsbsim\(scenario, turbulence=\.\.\., rng=\.\.\., batch=\.\.\.\)` trims JSBSim's",
          THESIS, cond),
        L(r"^20,000 ft, flies the three manoeuvre types", THESIS, cond),
        L(r"returns the same `Trajectory` record at 100 Hz", CONFIG, "the record's rate"),
        L(r"^0\.016 deg over 10 s; its specific force is its forces over its mass", TESTED,
          "printed by python -m pytest -n 0 -s tests/test_jsbsim_plant.py (the test integrates the "
          "record's rates and asserts under 0.03 deg)"),
        L(r"WGS84 Earth: its local gravity at 20,000 ft is", CONFIG, "the trim altitude",
          numbers=r"20,000"),
        L(r"the turns' default `duration` is their 100 s", CONFIG, turn),
        L(r"`F16_ALPHA_PER_G` = 5\.6 deg per g, measured:", CONFIG,
          "jsbsim_plant.F16_ALPHA_PER_G"),
        L(r"^[\d.]+ deg in trim, [\d.]+ deg in the 2 g turn\)", DEFINITION,
          "2 g is 1/cos 60 deg", numbers=r"2"),
        L(r"manoeuvres\)\. Hold 30-85 s", CONFIG, "the hold window"),
        L(r"against JSBSim's local 9\.7615 m/s\^2 the calm `turn60` gives 1\.98 g", DEFINITION,
          "standard gravity, JSBSim's (as above) and the table's n_z rescaled to it"),
    ]


# --------------------------------------------------------------------------- docs/array-rates.md
def _array_rates() -> list[Listed]:
    L = partial(Listed, "docs/array-rates.md")
    study = ("derived from what dualarc design --array-rates --array-rates-full prints "
             "(array_rates.md, claimed where the page quotes it); which cells and axes the "
             "range spans is not stated (1 - arc12 / arc over every bound cell and axis: "
             "1.6-18 %), so it is not compared")
    settings = "the study's settings (baselines, lever-arm errors, vibration levels, rates)"
    model = "the model's settings (ArrayRates, array_rate_estimate, detect_gyro_faults)"
    grades = ("the study's grades: the thesis's noise and Table 4.32 study A's sensors (the "
              "thesis's values)")
    return [
        L(r"^differences_to_the_centre_triad`, to 1e-9\)", TESTED,
          "tests/test_array_rates.py checks the differences to 1e-9"),
        L(r"^Samples whose every axis is less certain than `max_std` \(2 rad/s", CONFIG, model),
        L(r"^array\) carry no observation; an axis above it gets 1000 rad/s", CONFIG, model),
        L(r"^bound by \d+-\d+ % \(mean \d+ %\); combining the very same observations",
          DEFINITION, "the bias observation's full 3 x 3 covariance; the range's low end is "
          "the coning ratio's (claimed below) as an excess, rounded", numbers=r"3|0"),
        L(r"^### The thesis device \(29 sensors, r = 3 in, thesis noise\), Phase III, 10 s",
          THESIS, "the thesis device and the phase's length"),
        L(r"^calm air, the array the only aiding, initial bias error drawn from a 5 deg/s prior",
          CONFIG, "the test's prior"),
        L(r"^\| bias \(deg/s, 1 sigma, at 10 s\) \| x \| y \| z \|", CONFIG,
          "the runs and the time of the rows' labels (the test's settings)", by="table",
          column=0),
        L(r"^\| bias \(deg/s, 1 sigma, at 10 s\) \| x \| y \| z \|", CONFIG, "the time",
          numbers=r"10|1"),
        L(r"^\*\*A stuck axis within 1 s from the innovations alone", CONFIG, "the criterion"),
        L(r"^per cell; `tests/test_sweeps\.py` checks the cells and that on the 4 m arcs", CONFIG,
          "the test's baseline"),
        L(r"^The filter attains the bound \(within 20 %; the sampling error", DEFINITION,
          "the table's ratios and the sampling error of 50 runs, 1/sqrt(2 x 50)"),
        L(r"^10 %\), and the bound is poor: \*\*five to nine times the 0\.2 deg/s bias",
          DEFINITION, "the sampling error and the thesis's bias"),
        L(r"claim; its published bias errors \(Table 4\.20: 0\.48", THESIS, "the published values"),
        L(r"^deg/s pitch, 1\.2 deg/s roll mean abs in Phase III\)", THESIS, "the published values"),
        L(r"^### The chosen geometry: x and y within 0\.02 deg/s after 10 s", CONFIG,
          "the design target"),
        L(r"Chosen from the study: \*\*`airframe` at L = 4 m", CONFIG, "the chosen geometry"),
        L(r"^0\.1407 deg/s, ADXL326 0\.00155 g\): three-axis sensor triads", THESIS, grades),
        L(r"^the wing tips \(y = \+-4 m; the thesis aircraft spans 9\.1 m\), the top of the fin",
          CONFIG, "the chosen geometry and the thesis aircraft's span"),
        L(r"^\| bias at 10 s \(deg/s\) \| x \| y \| z \|", CONFIG,
          "the runs and the prior of the rows' labels (the test's settings)", by="table",
          column=0),
        L(r"^\| bias at 10 s \(deg/s\) \| x \| y \| z \|", CONFIG, "the prior and the count",
          numbers=r"10|30|0\.5"),
        L(r"^The same 4 m lever arm as a dual arc \(`arc`, 29 sensors\) gives", CONFIG,
          "the geometry's baseline", numbers=r"4"),
        L(r"^0\.02 in Phase III \([\d.]+ / [\d.]+ at 4 m\)", CONFIG,
          "the design target (0.02 deg/s) and the baseline", numbers=r"0\.02|4"),
        L(r"^cells: 3 geometry families x 7 baselines from 3 in to 4 m", CONFIG,
          "the study's grid"),
        L(r"^and Tables 4\.30-4\.32 x sustained rates 0\.1 / 0\.3 / 1 rad/s", CONFIG,
          "the study's grid"),
        L(r"^`array_rates\.png`: \(a\) the bias bound after 10 s", CONFIG, "the figure's axes"),
        L(r"^sustained 0\.3 rad/s, the gyro at rest dashed", CONFIG, "the figure's axes"),
        L(r"^error\. Selected numbers \(bias x, deg/s, 1 sigma after 10 s, dual arc\)", CONFIG,
          "the time"),
        L(r"^\| sustained rate \| grade \| 3 in \|", CONFIG, "the rates (the rows' label)",
          by="table", column=0),
        L(r"^\| sustained rate \| grade \| 3 in \|", CONFIG, "the baselines"),
        L(r"gyro's own noise takes over; six more sensors \(rank 12\) gain 5-20 %", NOT_COMPARED,
          study),
        L(r"^and where the bound comes within 10 % of rest", CONFIG, "the criterion"),
        L(r"^\| manoeuvre \| thesis \| Table 4\.32 A \| Table 4\.32 C \|", CONFIG,
          "the manoeuvres (the rows' label) and the 10 % criterion", by="table",
          numbers=r"1|0\.3|0\.1|10"),
        L(r"^sampling error of one cell is 16 %\); on the coning manoeuvre", DEFINITION,
          "the sampling error of a 20-run RMSE, 1/sqrt(2 x 20)", numbers=r"16"),
        L(r"^component \(true geometry in the log\), coning at 0\.3 rad/s, Table 4\.32 A: at 1 m",
          CONFIG, settings),
        L(r"^geometry\), 30 mm doubles the error \(", CONFIG, settings, numbers=r"30|4"),
        L(r"^mean rate\. On the coning \(a steady 0\.15 rad/s on z\) 1 % gives", DEFINITION,
          "the coning's rate on z (0.3 rad/s x sin 30 deg), the errors' sizes and baselines",
          numbers=r"0\.15|1"),
        L(r"^[\d.]+ at 4 m, 3 % [\d.]+ and [\d.]+: against bounds of", CONFIG, settings,
          numbers=r"4|3"),
        L(r"^the error is about `e/2` times the rate\. \*\*A 4 m installation", CONFIG,
          "the baseline"),
        L(r"^few tenths of a percent \(about 10 mm\) to keep its bound\*\* \(0\.3 % costs",
          DEFINITION, "the study's smallest scale error (0.3 %) and a few tenths of a percent of "
          "the 4 m baseline in mm (0.3 % is 12 mm)"),
        L(r"^wing tips of the airframe geometry \(Phase III, Table 4\.32 A, bound\): 0\.01 g rms",
          CONFIG, settings),
        L(r"^x bound from [\d.]+ to [\d.]+ deg/s at 4 m \([\d.]+ to [\d.]+ at 1 m\)", CONFIG,
          settings, numbers=r"4|1|0\.05"),
        L(r"`a \|f\|` of gravity alone \(`perturbed_geometry\(misalignment_std=\)` models it; "
          r"1 mrad", DEFINITION, "arithmetic: 1 mrad x g"),
        L(r"^misalignment is a 0\.01 m/s\^2 bias, a quarter of the thesis sensor's noise",
          DEFINITION, "arithmetic: 1 mrad x g against 0.038 m/s^2"),
        L(r"^checks the 1 m case\):", CONFIG, "the test's baseline"),
        L(r"^thesis sensors, 10 runs, the 3 in arcs also in severe turbulence \(seed 2;", CONFIG,
          "the geometry's arc radius (the table's first row)", numbers=r"3"),
        L(r"^\| geometry \| rate error rms \(deg/s\) \| the filter's std \| wrong-sign samples \|",
          CONFIG, "the geometries (the rows' label: baseline, sensor count)", by="table",
          column=0),
        L(r"^flag\)\. The std is 5-45 % optimistic", NOT_COMPARED,
          "derived from the rms and std that python benchmarks/bench_array_rates.py gyro-free "
          "prints (claimed in the table above); which ratio of them (1 - std / rms per axis "
          "gives 6-41 %, rms / std - 1 gives 6-70 % on a rerun) is not stated: not compared"),
        L(r"^drives a bank of two-sided Page CUSUMs \(shifts 0\.2-25\.6 deg/s, doubling\)", CONFIG,
          model),
        L(r"^log-likelihood ratio; `beta_hat` is the detector's own information-weighted", CONFIG,
          model),
        L(r"^behind, 60 s memory\) or a filter's `est\.bias`", CONFIG, model),
        L(r"^threshold `h` is set by the bound `n exp\(-h\)` on each CUSUM's false-alarm", CONFIG,
          model),
        L(r"^false alarms per hour \(48 CUSUMs at 100 Hz: h = 19\.0\)", DEFINITION,
          "the threshold from the false-alarm bound (arithmetic)"),
        L(r"^gyro alone when its output repeats exactly for 0\.1 s", CONFIG, model),
        L(r"^seeds 21-23, 4 minutes; 40 runs per fault cell, onset uniform in 1-8 s", CONFIG,
          "the experiment's settings"),
        L(r"^\| \| thesis device \| chosen geometry \|", CONFIG,
          "the cases (the rows' label: scenarios, faults, rates and windows)", by="table",
          column=0),
        L(r"^\| (?:bias jump 5 deg/s|drift 0\.5 deg/s per s) \|", CONFIG,
          "the detection window of the cell", numbers=r"1|3"),
        L(r"^Zero false alarms in 3\.1 h on each geometry \(6\.2 h in all\)", DEFINITION,
          "sums of the table's hours (claimed above)"),
        L(r"^95 % confidence \(Poisson: 3 / 3\.1 h = 0\.97 per hour on each\)", DEFINITION,
          "the Poisson bound: arithmetic"),
        L(r"^test_false_alarm_rate_below_one_per_hour` repeats 3 h of it \(1080 runs of 10 s, 19",
          TESTED, "tests/test_array_rates.py (its runs; 19 s was its run time)"),
        L(r"buries a discrepancy of 20 deg/s", CONFIG,
          "the stuck-axis experiment's discrepancy (its setting)", numbers=r"20"),
        L(r"^geometry the innovations flag \d+-\d+ % of the cases", CONFIG,
          "the criterion (the true rate moved by more than 2 deg/s)", numbers=r"2"),
        L(r"^within the second\. The frozen output gives every stuck axis away in 0\.1 s", CONFIG,
          model),
        L(r"^the study's own number of runs and seed \(`StudyRun\.array_rates`, 10 fault runs",
          CONFIG, "the section's settings: the fault runs of a quick run (a count, which the "
          "figure finder reads as inches: \"6 in a quick run\")"),
        L(r"^`ArrayRates`\) over the arc radius \(3 in to 4 m\) by sensor grade", CONFIG,
          "the sweep's cells"),
        L(r"^the array lowers the x and y bias error below 0\.6 of the filter's without it",
          TESTED, "tests/test_sweeps.py asserts it"),
    ]


# ------------------------------------------- the turning air-data Jacobian, block-read logs
def _air_turn_and_blocks() -> list[Listed]:
    E = partial(Listed, "docs/estimators.md")
    R = partial(Listed, "docs/reliability.md")
    air_turn = r"^The calm turn with air data was over-confident in the smoothed bias"
    steps = ("the per-step VmRSS of the block-read CLI cases, measured once by the helper "
             "that wrote them (issue 21); no command prints it")
    return [
        E(r"asserted to 1e-12 on the bias, the quaternion and the", TESTED,
          "tests/test_bias_instances.py asserts both orders and the stacked measurement to "
          "1e-12"),
        E(air_turn, DEFINITION, "the 99 % chi-square band of the 10-run average "
          "(consistency.band(3, 10))", numbers=r"1\.38|5\.37"),
        E(air_turn, CONFIG, "the benchmark's segments of 20 s", numbers=r"20"),
        E(r"^whole record\) gives the per-axis tilt error, time RMS / largest over the 10 s",
          CONFIG, "the manoeuvres' length"),
        E(r"^The forward filter is at its bound\.  The smoothing bound itself rises to",
          DEFINITION, "the smoothing bound's largest values of the table above (claimed "
          "there), rounded"),
        E(r"^sigma per axis\) within the 10 s, so the target of a largest error of 0\.15",
          CONFIG, "the manoeuvres' length and issue 20's target"),
        E(r"^1\.04-1\.38 times its bound in time RMS", DEFINITION,
          "the range of the table's last column (claimed there)"),
        E(air_turn, DEFINITION, "counts and differences read off the smoothed NEES table above "
          "(claimed there), its band's top and commit 2adf17a's",
          numbers=r"10|0\.06|3\.91|3\.80"),
        E(r"^\| level-light \| gnss \| 1\.91 \[1\.61-2\.27\] 10/10 \| 3\.34 ", DEFINITION,
          "the count of the ten seeds above the band (the smoothed table; the mean, range and "
          "seeds inside are claimed)", numbers=r"^1$"),
        E(r"^\| (?:level|turn60)-calm \| (?:none|gnss|air-data) \| 0\.\d\d \[0\.\d\d-\d\.\d\d\] "
          r"\d+/10 \(\d+ below\)", DEFINITION,
          "the count of the ten seeds below the band (the smoothed table; the mean, range and "
          "seeds inside are claimed)", numbers=r"6|8|10"),
        E(r"^forward filter in 2 of the 16 cases \(roll or pitch\), by up to 0\.11 deg",
          DEFINITION, "arithmetic on the GNSS-aiding table (claimed there)"),
        E(r"^running means, 7 of the 16, by up to 0\.72 deg; in the 10 s manoeuvres the air",
          NOT_REGENERATED, "the table before the air-data variances became running means "
          "(commit 1134685's docs/estimators.md)", numbers=r"7|16|0\.72"),
        E(r"^running means, 7 of the 16, by up to 0\.72 deg; in the 10 s manoeuvres the air",
          CONFIG, "the manoeuvres' length", numbers=r"10"),
        E(r"^gravity alone differ by 0\.46 deg at most there", DEFINITION,
          "arithmetic on the GNSS-aiding table (claimed there)"),
        E(r"^in the 10 s manoeuvres each filter is told its default 2 deg attitude prior",
          CONFIG, "the cases' 10 s and FilterConfig's default 2 deg attitude prior"),
        E(r"^calm turn, smoothed pitch 0\.38 deg\)\.", DEFINITION,
          "a cell of the GNSS-aiding table (claimed there)"),
        E(r"^\|(?: [^|]*)? \| (?:none|air data) \| 0\.\d\d \[0\.\d\d-\d\.\d\d\] \d+/10, "
          r"conservative \(\d+ below\)", DEFINITION,
          "the count of the ten seeds below the band (the mean, range and seeds inside are "
          "claimed)", numbers=r"4|6|7|9|10"),
        E(r"of Simon 2006, sec\. 7\.1\)", REFERENCE, "the section of Simon (2006) cited",
          numbers=r"7\.1"),
        E(r"^sec\. 7\.2; `FilterConfig\.error_reset`", REFERENCE,
          "the section of Sola (2017) cited", numbers=r"7\.2"),
        E(r"^zero there\)\.  Calm level flight with GNSS: bias NEES 4\.15 -> 2\.90",
          NOT_REGENERATED, REST_CHANGE, numbers=r"4\.15|2\.90|10"),
        E(r"^was 9\), the tilt error after 10 s 0\.065 -> 0\.013 deg rms", NOT_REGENERATED,
          REST_CHANGE + "; tests/test_error_state.py asserts the error under 0.03 deg and "
          "within 0.5-1.5 of the sigma (seeds 1, 2)"),
        E(r"^1-3\); the calm turn with GNSS: bias 4\.14 -> 3\.07", NOT_REGENERATED, REST_CHANGE,
          numbers=r"4\.14|3\.07|1|3|10"),
        E(r"^detector still reports rest for 0\.14-0\.27 s into a roll-in", NOT_REGENERATED,
          REST_CHANGE),
        E(r"^without aiding, seeds 11-15: tilt NEES 3\.73-5\.00 ungated, 3\.17-3\.81 gated",
          NOT_REGENERATED, REST_CHANGE + "; python benchmarks/bench_heldout_nees.py prints "
          "the gated range (its turn30 calm row)"),
        E(r"^tilt was: calm GNSS-aided flight had a heading NEES of 2\.59", NOT_REGENERATED,
          REST_CHANGE),
        E(r"^the first change alone, 1\.77 \(2 above\) with the half turn too, and 1\.31",
          NOT_REGENERATED, REST_CHANGE),
        E(r"^0\.10 deg of tilt error 3 s on where the filter said 0\.04", NOT_REGENERATED,
          REST_CHANGE + "; tests/test_faults.py asserts the clean still sensor within 3 sigma",
          numbers=r"0\.04"),
        E(r"^0\.10 deg of tilt error 3 s on where the filter said", CONFIG, "the time of the "
          "figures", numbers=r"3"),
        E(r"^tumble's tilt NEES had a start-up spike of 18\.5", NOT_REGENERATED, REST_CHANGE),
        E(r"^without it the tumble is conservative in tilt \(0\.34", DEFINITION,
          "the handheld row's tilt mean (claimed in the table above)"),
        E(r"^the true attitude, 12 runs, seed 1: 3\.6 deg rms after 30 s", NOT_REGENERATED,
          REST_CHANGE),
        E(r"^0\.2 deg; 3\.1 before these changes\) while its sigma stays near its 10 deg",
          NOT_REGENERATED, REST_CHANGE),
        E(r"^detection was over-confident in calm level flight \(tilt 4\.5 against 3\.80",
          NOT_REGENERATED, SHIFT_CHANGE + "; the band is consistency.band(2, 12)"),
        E(r"^against 5\.13; seed 1, 60 s\), and far more with a low-noise sensor", NOT_REGENERATED,
          SHIFT_CHANGE + "; the band is consistency.band(3, 12)", numbers=r"5\.13|60"),
        E(r"^47\.8, bias 118\.7\): its tilt stayed up to 0\.7 deg off", NOT_REGENERATED,
          SHIFT_CHANGE),
        E(r"^for a moment into a motion \(0\.14-0\.27 s into a roll-in\)", NOT_REGENERATED,
          REST_CHANGE),
        E(r"^rotation: in the calm 30-deg turn without aiding the roll error grew from 0\.04",
          NOT_REGENERATED, ONSET_CHANGE),
        E(r"^exponential mean over `ZeroRate\.onset_window` \(0\.1 s\)", CONFIG,
          "ZeroRate.onset_window's default"),
        E(r"^chi-square\(3\) quantile for a false-alarm probability of 1e-6", CONFIG,
          "ZeroRate.onset_false_alarm's default"),
        E(r"^test off; windows of 0\.05-0\.2 s give", CONFIG, "the windows tried",
          numbers=r"0\.05|0\.2"),
        E(r"^without aiding 3\.51 \[3\.19-3\.81\] -> 1\.91", NOT_REGENERATED, ONSET_HELDOUT,
          numbers=r"3\.51|3\.19|3\.81"),
        E(r"^GNSS 2\.94 -> 2\.09, its bias 3\.91 -> 3\.00 without aiding", NOT_REGENERATED,
          ONSET_HELDOUT, numbers=r"2\.94|3\.91"),
        E(r"^five, each within 1 % of the band's top: the calm 30-deg turn's tilt without aiding "
          r"\(3\.81", NOT_REGENERATED, ONSET_HELDOUT, numbers=r"3\.81"),
        E(r"^five, each within 1 % of the band's top", DEFINITION,
          "arithmetic on the claimed cells and bands (3.81 / 3.80, 5.15 / 5.13)", numbers=r"1"),
        E(r"^5\.33-5\.50 against the band's 5\.13\)\.", DEFINITION,
          "the 99 % band's top for the bias (consistency.band(3, 12))", numbers=r"5\.13"),
        E(r"^only\): Phase I in severe turbulence had a smoothed tilt NEES up to 6\.29 on 2",
          NOT_REGENERATED, "the held-out battery (bench_heldout_nees.py --smoothed) on the "
          "parent commit, before the heading was fused", numbers=r"6\.29"),
        E(r"^10 s manoeuvre the forward INS is still finding its heading from the 10-deg prior",
          CONFIG, "the manoeuvre's length and FilterConfig.attitude_sigma's heading; the 12 "
          "deg is the diagnosed run's heading error, by hand (seed 14, run 4)",
          numbers=r"10|12"),
        E(r"^off at 3\.7 s on one run of seed 14, within 2\.5 of its sigma\)", NOT_REGENERATED,
          "the diagnosis by hand of the run that failed (smoother._two_passes' forward pass, "
          "seed 14, run 4); no command prints one run"),
        E(r"^flight's bias reached 5\.34 on seed 2 \([\d.]+ with the condition, 5\.00 without",
          NOT_REGENERATED, "the heading fused on every sample and not at all: two fusions "
          "not kept, measured with consistency.monte_carlo (12 runs, seed 2); no command "
          "runs them", numbers=r"5\.34|5\.00"),
        E(r"^its column in the aircraft table above, 24 went down, 6 stayed and 2 rose by 0\.01",
          NOT_REGENERATED, "bench_gnss_aiding.py's table before the heading was fused (its "
          "parent commit) against after", numbers=r"24|6|2|0\.01|32"),
        E(r"^\(built-in Phase I calm: roll 0\.31 -> 0\.18 deg\)", NOT_REGENERATED,
          "one cell of bench_gnss_aiding.py's table before (its parent commit) and after "
          "(claimed in the table)"),
        E(r"^consistent filter's expectation: 1\.6\), all of them the bias with GNSS", DEFINITION,
          "0.5 % of the battery's 315 tests: arithmetic"),
        E(r"^it: the 10 s manoeuvres without aiding \(Phase II calm: tilt NEES up to 3\.85",
          NOT_REGENERATED, BACKWARD_ONCE),
        E(r"^seeds, 4\.24 on seed 1 of `tests/test_consistency\.py`\)", NOT_REGENERATED,
          BACKWARD_ONCE + "; the test named below fails there with it"),
        E(r"^turbulence \(tilt up to 4\.69\)\.", NOT_REGENERATED, BACKWARD_ONCE),
        E(r"^`smoother\.BACKWARD_TILT_DILUTION` \(100\) times, so it holds at most 1 %",
          CONFIG, "smoother.BACKWARD_TILT_DILUTION and its reciprocal"),
        E(r"^at most [\d.]+, the severe turn [\d.]+\); 10 and 1000 in place of 100",
          CONFIG, "the dilutions tried (smoother.BACKWARD_TILT_DILUTION's default 100)",
          numbers=r"10|1000|100"),
        E(r"^with GNSS worse \(6\.29 -> 6\.88\) and diverged", NOT_REGENERATED,
          "an experiment by hand (the backward start's attitude covariance times 100, "
          "seeds 11-15), not kept"),
        E(r"^lands above a 99 % band on 0\.5 % of its tests by chance", DEFINITION,
          "the upper tail of a two-sided 99 % band (consistency.band): arithmetic"),
        E(r"^quantities and 5 seeds are 315 tests, about 1\.6 of them expected above",
          DEFINITION, "0.5 % of the battery's 315 tests (bench_heldout_nees.py: 7 cases x 3 "
          "aidings, tilt/heading/bias, seeds 11-15): arithmetic"),
        E(r"^more conservative \(tilt 0\.24 -> 0\.23, bias 0\.60 -> 0\.55", NOT_REGENERATED,
          ONSET_CHANGE + "; the after-values are the handheld row of the matrix (claimed)"),
        E(r"^22 trials moved by at most 0\.003 deg \(trials 12, 24, 35\)", NOT_REGENERATED,
          "the 20 BROAD trials outside the shared data, before and after (not here)"),
        E(r"^(1\.682 causal 6-axis, 1\.914|with it \(1\.415 with the heading fused)",
          NOT_REGENERATED, "the magnetometer read as logged (no delay), measured with "
          "bench_accuracy.py --no-aircraft on the 22 BROAD trials on the parent commit of the "
          "delay fit (e5497db); no command reads it as logged now (the means beside them are "
          "claimed)", numbers=r"2\.024|1\.415"),
        E(r"over the samples turning faster than 0\.5 rad/s", CONFIG,
          "reference_delay's min_rate (its default)", numbers=r"0\.5"),
        E(r"about 2 ms at 285\.7 Hz; an IMU's internal low-pass", REFERENCE,
          "the BROAD trials' rate", numbers=r"285\.7"),
        E(r"(cannot tell which\)\.  At 20 rad/s,|^2 ms is 2\.3 deg of rotation)", DEFINITION,
          "arithmetic: 20 rad/s for 2 ms turns 0.04 rad, 2.3 deg", numbers=r"20|2|2\.3"),
        E(r"inside the 1\.1 % a consistent error allows on every trial", DEFINITION,
          "exp(-4.5): a 2-dof Gaussian error beyond 3 sigmas of its larger axis",
          numbers=r"1\.1"),
        E(r"their inclination RMSE from 10 s on falls from", CONFIG,
          "the measure's start (after the start-up)", numbers=r"10"),
        E(r"^causal default, from 10 s on; `python benchmarks/refresh_docs\.py --only", CONFIG,
          "the measure's start (after the start-up)", numbers=r"10"),
        E(r"a bias of 0\.04 m/s\^2 tilts by 0\.23", DEFINITION,
          "arithmetic: atan(0.04 / 9.81) = 0.23 deg", numbers=r"0\.04|0\.23"),
        E(r"else 0\.1 m/s\^2 \(about 10 mg, a calibrated consumer MEMS", CONFIG,
          "FilterConfig.accel_bias_sigma's default for a log that names no sensor "
          "(filter._UNSPECIFIED); 0.1 m/s^2 / 9.81 m/s^2 per g = 10 mg", numbers=r"0\.1|10"),
        E(r"^0\.1 m/s\^2 is larger than these sensors' bias", CONFIG,
          "the same default", numbers=r"0\.1"),
        E(r"calm level flight with the accelerometers biased by 0\.05", TESTED,
          "tests/test_considered.py::test_an_accelerometer_bias_or_misalignment_keeps_the_tilt_"
          "nees_in_its_band: the simulated bias std, and the band asserted on each of 10 seeds",
          numbers=r"0\.05"),
        E(r"^m/s\^2 each, and again with their axes misaligned by 0\.005 rad", TESTED,
          "the same test's simulated misalignment, its band asserted on each of 10 seeds",
          numbers=r"0\.005|10"),
        E(r"^29-30 % of its samples on each of the 22 trials \(a sensor read at about 200 Hz",
          DEFINITION, "arithmetic: a sensor whose rows repeat 30 % of the time is read at "
          "about 70 % of the log's 285.7 Hz, 200 Hz", numbers=r"200|285\.7"),
        E(r"^285\.7 Hz log\) and lags the gyro: the fit", REFERENCE, "the BROAD trials' rate",
          numbers=r"285\.7"),
        E(r"^0\.1 s windows, the hard iron fitted with it", CONFIG,
          "magnetometer_delay's window (its default)", numbers=r"0\.1"),
        E(r"ms at 285\.7 Hz; `tests/test_timing\.py` holds them within 3\.3-4\.0", TESTED,
          "tests/test_timing.py::test_the_shared_real_trials_magnetometer_is_late asserts the "
          "range; 285.7 Hz is the trials' rate", numbers=r"285\.7|3\.3|4\.0"),
        E(r"^before\)\.  BROAD's 22 trials: the means in the table above \(0\.602 and 0\.499",
          NOT_REGENERATED, "the 22-trial means before the change, measured on its parent "
          "commit with the 20 trials outside the shared data (not here)"),
        E(r"in light turbulence with air data \(seeds 11-15\), had tilt NEES 5\.97",
          NOT_REGENERATED, "measured with the model before its variances became running "
          "means (commit 2d704b9's message); no command runs the old model",
          numbers=r"5\.97|27\.6"),
        E(r"A rest stretch there \(0\.3 s in light turbulence", NOT_REGENERATED,
          "the one run (seed 15) diagnosed when the air-data test of rest was added; "
          "tests/test_signals.py tests the test itself"),
        R(r"^`VmHWM`, started after its parent had held 527 MiB", NOT_REGENERATED,
          "a one-off experiment on how ru_maxrss carries a parent's high-water mark across "
          "fork and exec (issue 21's helper); no command reruns it"),
        R(r"^Writing the 10 M sample files takes the benchmark to 535 MiB", CONFIG,
          "the benchmark's log length", numbers=r"10"),
        R(r"^1 GB \(418-890 MiB: 0\.44-0\.93 x 10\^9 bytes\)", DEFINITION,
          "the table's range above, and the same in bytes", numbers=r"418|890|0\.44|0\.93|1"),
        R(r"^1 GB \(418-890 MiB: 0\.44-0\.93 x 10\^9 bytes\)", CONFIG,
          "LONG_LOG_SAMPLES, the CLI's limit of a log estimated in one go", numbers=r"2"),
        R(r"^held: the time base and the movement mask \(9 bytes a sample\)", DEFINITION,
          "the bytes of what is held: a float64 time and a bool mask"),
        R(r"^outside the movement phase is read whole for the noise estimate \(48 bytes",
          DEFINITION, "six float64 per sample (gyro and accelerometer)"),
        R(r"^the synthetic log's is 10 s\)\.", CONFIG, "the synthetic log's rest stretch"),
        R(r"A walk over the file's messages \(4 MiB at a time", CONFIG,
          "walk_ulog's read size"),
        R(r"base \(16 bytes a sensor sample\)", DEFINITION,
          "an int64 offset and a float64 time per sample"),
        R(r"hemisphere components, 40 bytes per attitude", DEFINITION,
          "four float64 components and a float64 time per attitude sample"),
        R(r"datasets in gzip chunks of 2,097,152 rows \|", CONFIG,
          "bench_memory.py's BIG_CHUNK_ROWS, the cli-hdf5-big-chunks case's chunks",
          numbers=r"2,097,152"),
        R(r"`ULog` has no `_MessageAddLogged` subscription class, as 1\.3's has", REFERENCE,
          "the pyulog version whose parse the block reader follows"),
        R(r"cache \(8 MiB by default with HDF5 2\.0\)", CONFIG,
          "HDF5 2.0's default chunk cache per dataset (the file's access list, as h5py opens "
          "it), and the library's version"),
        R(r"inflated its whole chunk again, and the 10 M case did not finish", CONFIG,
          "the benchmark's log length"),
        R(r"was fast but held more than 1 GB at 10 M", NOT_REGENERATED,
          "bench_memory.py --paths cli-hdf5-big-chunks at 8a182bf (1,218 MiB), run once; "
          "that code is gone", numbers=r"1"),
        R(r"was fast but held more than 1 GB at 10 M", CONFIG, "the benchmark's log length",
          numbers=r"10"),
        R(r"pyulog parsed the file with no topic, the same peak and 48\.3 s", NOT_REGENERATED,
          "bench_memory.py --paths cli-hdf5 cli-ulog at ae39eba, whose ULog walk is gone"),
        R(r"`H5_CHUNK_CACHE_MAX` \(128 MiB as float64\)", CONFIG,
          "readers_blocks.H5_CHUNK_CACHE_MAX"),
        R(r"^files, a process of its own\): 115 MiB before the log", NOT_REGENERATED, steps),
        R(r"^15 M messages\), 464 MiB with the log read", NOT_REGENERATED, steps),
        R(r"^the peak while it is read \(the time steps' median\), 672 MiB", NOT_REGENERATED,
          steps),
        R(r"^HDF5 case holds 254 MiB with the log read, 395 MiB", NOT_REGENERATED, steps),
        Listed("docs/scale.md", r"^by 0\.001\):", DEFINITION,
               "the change of one interval end, -0.041 -> -0.042"),
    ]


LISTED: list[Listed] = [
    *_air_turn_and_blocks(),
    *_array_rates(),
    *_plant(),
    *_estimators(),
    *_reliability(),
    *_deviations(),
    *_small(),
    *_readme(),
    *_design(),
    *_scale(),
    *_study(),
]
